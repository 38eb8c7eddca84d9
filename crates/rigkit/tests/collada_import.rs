//! Collada import against the shared files and an independent reader (pycollada + numpy LBS,
//! `reference/collada/make_reference.py`), and on corrupted copies of the shared files.

mod common;

use glam::{Affine3A, Mat4, Vec3};
use rigkit::io::collada;
use rigkit::pose::local_to_model;
use rigkit::skin::Method;
use serde_json::Value;

fn reference(name: &str) -> Value {
    let path = common::project_root().join("reference/collada").join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

fn floats(v: &Value) -> Vec<f32> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() as f32)
        .collect()
}

/// World matrices of the whole hierarchy at `time` of clip 0.
fn model_pose(asset: &rigkit::io::Asset, time: f32) -> Vec<Affine3A> {
    let s = &asset.skeleton;
    let pose = asset.clips[0].sample_pose(s.rest_pose(), time).unwrap();
    let mut model = vec![Affine3A::IDENTITY; s.len()];
    local_to_model(s, &pose, &mut model).unwrap();
    model
}

/// Compares joint world matrices and skinned positions with the reference at its key times.
fn compare_with_reference(data: &str, reference_json: &str) {
    let Some(path) = common::data_file(data) else {
        return;
    };
    let import = collada::import(&path).unwrap();
    let asset = &import.asset;
    let r = reference(reference_json);
    let times = floats(&r["times"]);
    let key_time: Vec<bool> = r["key_time"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b.as_bool().unwrap())
        .collect();
    let diagonal = r["bind_pose_bbox_diagonal"].as_f64().unwrap() as f32;
    let skin = &asset.skins[0];
    let names = r["skin_joints"].as_array().unwrap();
    assert_eq!(names.len(), skin.len());
    let mut worst_joint = 0.0f32;
    let mut worst_vertex = 0.0f32;
    // Between keys Collada lerps matrices element-wise, rigkit (like glTF) lerps/slerps TRS.
    let mut worst_between = 0.0f32;
    let mut compared = 0;
    for (t, &time) in times.iter().enumerate() {
        let model = model_pose(asset, time);
        for (i, per_time) in r["joint_world_row_major"]
            .as_array()
            .unwrap()
            .iter()
            .enumerate()
        {
            let m = floats(&per_time[t]);
            let expect = Mat4::from_cols_slice(&m).transpose();
            let got = Mat4::from(model[skin.joints[i] as usize]);
            let err = (got - expect)
                .to_cols_array()
                .iter()
                .fold(0.0f32, |a, &d| a.max(d.abs()));
            if key_time[t] {
                worst_joint = worst_joint.max(err);
            }
        }
        let pose = asset.clips[0]
            .sample_pose(asset.skeleton.rest_pose(), time)
            .unwrap();
        let skinned = asset.skin_meshes(&pose, Method::Linear).unwrap();
        assert_eq!(
            skinned.len(),
            asset.meshes.len(),
            "every primitive is skinned"
        );
        let by_index = r["positions_by_collada_index"].as_object().unwrap();
        for out in &skinned {
            let sources = &import.source_positions[out.mesh];
            for (v, &p) in sources.iter().enumerate() {
                let Some(expect) = by_index.get(&p.to_string()) else {
                    continue;
                };
                let e = floats(&expect[t]);
                let err = out.positions[v].distance(Vec3::new(e[0], e[1], e[2]));
                if key_time[t] {
                    worst_vertex = worst_vertex.max(err);
                    compared += 1;
                } else {
                    worst_between = worst_between.max(err);
                }
            }
        }
    }
    let keys = key_time.iter().filter(|&&k| k).count();
    eprintln!(
        "{data}: {compared} vertex samples at {keys} key times; worst joint-matrix entry error {worst_joint:.2e}, \
         worst vertex error {worst_vertex:.2e} m = {:.2e} of the {diagonal:.3} m diagonal; \
         between keys (TRS vs element-wise matrix interpolation) {worst_between:.2e} m = {:.2e}",
        worst_vertex / diagonal,
        worst_between / diagonal
    );
    assert!(
        compared >= by_count(&r) * keys,
        "every reference position is compared at least once"
    );
    assert!(
        worst_between <= 1e-4 * diagonal,
        "between keys the two interpolations differ by {worst_between} m"
    );
    assert!(
        worst_joint < 1e-4,
        "joint world matrices differ by {worst_joint}"
    );
    assert!(
        worst_vertex <= 1e-4 * diagonal,
        "skinned positions differ by {worst_vertex} m"
    );
}

fn by_count(r: &Value) -> usize {
    r["positions_by_collada_index"].as_object().unwrap().len()
}

#[test]
fn walk_human_imports_31_joints_and_its_walk() {
    let Some(path) = common::data_file("collada/gz_walk_human.dae") else {
        return;
    };
    let asset = rigkit::io::load(&path, &Default::default()).unwrap();
    // 31 JOINT nodes under two NODE nodes (the armature object and the mesh object).
    assert_eq!(asset.skeleton.len(), 33);
    assert_eq!(asset.skins.len(), 1);
    let skin = &asset.skins[0];
    assert_eq!(skin.len(), 31);
    for name in [
        "Hips",
        "LeftUpLeg",
        "RightFoot",
        "Head",
        "LThumb",
        "RightHandIndex1",
    ] {
        let j = asset
            .skeleton
            .find(name)
            .unwrap_or_else(|| panic!("joint {name}"));
        assert!(skin.joints.contains(&(j as u32)), "{name} is a skin joint");
    }
    assert_eq!(
        asset
            .skeleton
            .parent(asset.skeleton.find("LeftUpLeg").unwrap()),
        asset.skeleton.find("LHipJoint")
    );
    // Six polylists of quads and triangles: a fan of an n-gon has n - 2 triangles.
    assert_eq!(asset.meshes.len(), 6);
    let text = std::fs::read_to_string(&path).unwrap();
    let fans: Vec<usize> = text
        .split("<vcount>")
        .skip(1)
        .take(6)
        .map(|v| {
            v[..v.find('<').unwrap()]
                .split_whitespace()
                .map(|n| n.parse::<usize>().unwrap() - 2)
                .sum()
        })
        .collect();
    let triangles: Vec<usize> = asset.meshes.iter().map(|m| m.indices.len() / 3).collect();
    assert_eq!(triangles, fans);
    // One clip of 139 keys at 24 fps, every joint animated (matrix keys become T, R and S tracks).
    assert_eq!(asset.clips.len(), 1);
    let walk = &asset.clips[0];
    assert!(
        (walk.start() - 1.0 / 24.0).abs() < 1e-5 && (walk.end() - 139.0 / 24.0).abs() < 1e-4,
        "{walk:?}"
    );
    assert_eq!(walk.track_count(), 3 * 31);
    // Y up: the rest pose stands on the ground, the head above the hips, about a human's height.
    let model = model_pose(&asset, walk.start());
    let y = |n: &str| model[asset.skeleton.find(n).unwrap()].translation.y;
    assert!(
        y("Head") > y("Hips") + 0.4 && y("Hips") > y("LeftFoot") + 0.6,
        "Y is up"
    );
    // The walk moves the hips forward by metres, not millimetres or kilometres.
    let end = model_pose(&asset, walk.end());
    let travelled = (end[asset.skeleton.find("Hips").unwrap()].translation
        - model[asset.skeleton.find("Hips").unwrap()].translation)
        .length();
    assert!(
        travelled > 1.0 && travelled < 20.0,
        "hips travel {travelled} m"
    );
}

#[test]
fn box_with_two_skeleton_roots_imports() {
    let Some(path) = common::data_file("collada/gz_box_with_double_skeleton.dae") else {
        return;
    };
    let asset = rigkit::io::load(&path, &Default::default()).unwrap();
    let s = &asset.skeleton;
    let skin = &asset.skins[0];
    assert_eq!(skin.len(), 4);
    // Bone and Bone.003 are both roots of the skin, siblings under the Armature node.
    let (a, b) = (s.find("Bone").unwrap(), s.find("Bone.003").unwrap());
    assert_eq!(s.parent(a), s.find("Armature"));
    assert_eq!(s.parent(b), s.find("Armature"));
    assert_eq!(
        skin.joints,
        [
            a,
            s.find("Bone.001").unwrap(),
            b,
            s.find("Bone.004").unwrap()
        ]
        .map(|j| j as u32)
    );
    // Eight positions with per-face normals: 24 vertices, 12 triangles, up to 4 influences.
    assert_eq!(asset.meshes[0].positions.len(), 24);
    assert_eq!(asset.meshes[0].indices.len(), 36);
    assert_eq!(asset.meshes[0].influences.width(), 4);
    // The four bone matrix channels are read; the Armature's location.X/Y/Z channels target a
    // sid the node does not have and are skipped.
    assert_eq!(asset.clips.len(), 1);
    assert_eq!(asset.clips[0].track_count(), 3 * 4);
}

#[test]
fn walk_human_matches_pycollada_reference() {
    compare_with_reference("collada/gz_walk_human.dae", "gz_walk_human.json");
}

#[test]
fn box_matches_pycollada_reference() {
    compare_with_reference(
        "collada/gz_box_with_double_skeleton.dae",
        "gz_box_with_double_skeleton.json",
    );
}

/// Corrupted copies of the box file: each error names the file, the element and the problem.
#[test]
fn corrupted_files_give_errors_naming_element_and_problem() {
    let Some(path) = common::data_file("collada/gz_box_with_double_skeleton.dae") else {
        return;
    };
    let good = std::fs::read_to_string(&path).unwrap();
    let cases: &[(&str, &str, &str, &str)] = &[
        // (replace, with, element mentioned, problem mentioned)
        ("</COLLADA>", "", "XML", ""),
        (
            "<skin source=\"#Cube_001-mesh\">",
            "<skin source=\"#missing\">",
            "controller[@id='Armature_Cube-skin']/skin",
            "'#missing' names no element",
        ),
        (
            "<skeleton>#Armature_Bone</skeleton>",
            "<skeleton>#Nowhere</skeleton>",
            "instance_controller/skeleton[1]",
            "names no element",
        ),
        (
            "Bone Bone_001 Bone_003 Bone_004",
            "Bone Bone_001 Bone_003 Elbow",
            "instance_controller",
            "skin joint 'Elbow' is not found",
        ),
        (
            "<vcount>3 4 3 3 1 3 3 4 </vcount>",
            "<vcount>3 4 3 3 1 3 3 9 </vcount>",
            "vertex_weights/v",
            "<vcount> needs",
        ),
        (
            "3 23</v>",
            "7 23</v>",
            "vertex_weights/v",
            "joint index 7 is out of range",
        ),
        (
            "<p>1 0 2 0 0 0",
            "<p>1 0 2 0 99 0",
            "geometry[@id='Cube_001-mesh']/mesh/triangles",
            "position index 99 is out of range",
        ),
        (
            "-1 -1 -1 -1 -1 1",
            "-1 -1 -1 -1 oops 1",
            "float_array[@id='Cube_001-mesh-positions-array']",
            "value 4 'oops' is not a number",
        ),
        (
            "<accessor source=\"#Armature_Cube-skin-bind_poses-array\" count=\"4\"",
            "<accessor source=\"#Armature_Cube-skin-bind_poses-array\" count=\"5\"",
            "source[@id='Armature_Cube-skin-bind_poses']/technique_common/accessor",
            "reads 5 elements of stride 16",
        ),
        (
            "<channel source=\"#Armature_Bone_pose_matrix-sampler\"",
            "<channel source=\"#gone\"",
            "animation[@id='Armature_Bone_pose_matrix']/channel",
            "'#gone' names no element",
        ),
        (
            "count=\"2\">0.04166662 0.8333333</float_array>",
            "count=\"2\">0.8333333 0.04166662</float_array>",
            "Armature_Bone_pose_matrix-input",
            "key times decrease",
        ),
        (
            "<up_axis>Z_UP</up_axis>",
            "<up_axis>W_UP</up_axis>",
            "asset/up_axis",
            "'W_UP' is not X_UP, Y_UP or Z_UP",
        ),
        (
            "<unit name=\"meter\" meter=\"1\"/>",
            "<unit name=\"meter\" meter=\"-2\"/>",
            "asset/unit",
            "not a positive number",
        ),
        (
            "0 0 1 0.9466415 0 0 0 1</bind_shape_matrix>",
            "0 0 1 0.9466415 0 0 1</bind_shape_matrix>",
            "bind_shape_matrix",
            "has 15 numbers, expected 16",
        ),
        (
            "<instance_visual_scene url=\"#Scene\"/>",
            "<instance_visual_scene url=\"#Camera-camera\"/>",
            "scene/instance_visual_scene",
            "names a <camera>, expected a <visual_scene>",
        ),
    ];
    for (from, to, element, problem) in cases {
        assert!(good.contains(from), "the case text '{from}' is in the file");
        let bad = good.replacen(from, to, 1);
        let err = match collada::parse("box.dae", &bad, "box") {
            Ok(_) => panic!("'{from}' -> '{to}' was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(err.starts_with("box.dae: "), "{err}");
        assert!(
            err.contains(element) && err.contains(problem),
            "'{from}' -> '{to}': {err}"
        );
    }
}

/// Corrupted copies of the walk file (a dangling skeleton root, a cut-off file, a skin weight
/// index past its source).
#[test]
fn corrupted_walk_gives_errors() {
    let Some(path) = common::data_file("collada/gz_walk_human.dae") else {
        return;
    };
    let good = std::fs::read_to_string(&path).unwrap();
    let cases = [
        (
            good.replacen("<skeleton>#Hips</skeleton>", "<skeleton>#Hip</skeleton>", 1),
            "instance_controller/skeleton: reference '#Hip' names no element",
        ),
        (good[..good.len() / 2].to_string(), "gz_walk.dae: XML: "),
        (
            good.replacen("<v>17 0 24 1", "<v>17 9000 24 1", 1),
            "vertex_weights/v: position 0: weight index 9000 is out of range (8577 weights)",
        ),
    ];
    for (bad, expect) in cases {
        let err = collada::parse("gz_walk.dae", &bad, "walk")
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("gz_walk.dae: ") && err.contains(expect),
            "{err}"
        );
    }
}

/// Truncations and byte-level damage anywhere in the box file: errors, never panics.
#[test]
fn damaged_files_never_panic() {
    let Some(path) = common::data_file("collada/gz_box_with_double_skeleton.dae") else {
        return;
    };
    let good = std::fs::read_to_string(&path).unwrap();
    let bytes = good.as_bytes();
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = |n: usize| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 33) as usize % n
    };
    let mut errors = 0;
    for k in 0..400 {
        let mut b = bytes.to_vec();
        match k % 4 {
            0 => b.truncate(next(b.len())),
            1 => {
                let at = next(b.len());
                b[at] = b"0123456789 -.e<>/\"#x"[next(20)];
            }
            2 => {
                let at = next(b.len());
                let len = next(64).min(b.len() - at);
                b.drain(at..at + len);
            }
            _ => {
                // Swap two digits runs' worth of text to scramble indices and counts.
                let at = next(b.len());
                if b[at].is_ascii_digit() {
                    b[at] = b'9';
                    b.insert(at, b'9');
                }
            }
        }
        let Ok(text) = String::from_utf8(b) else {
            continue;
        };
        if collada::parse("damaged.dae", &text, "x").is_err() {
            errors += 1;
        }
    }
    assert!(errors > 100, "most damage is detected ({errors} of 400)");
}

const HEAD: &str = r#"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">"#;

fn translation_of(
    asset: &rigkit::io::Asset,
    clip: usize,
    time: f32,
    joint: &str,
) -> (Vec3, glam::Quat) {
    let s = &asset.skeleton;
    let pose = asset.clips[clip].sample_pose(s.rest_pose(), time).unwrap();
    let mut model = vec![Affine3A::IDENTITY; s.len()];
    local_to_model(s, &pose, &mut model).unwrap();
    let (_, r, t) = model[s.find(joint).unwrap()].to_scale_rotation_translation();
    (t, r)
}

/// translate, rotate, scale and matrix elements compose in document order; Z_UP and centimetres
/// become Y-up metres. Expected values worked out by hand.
#[test]
fn transform_elements_up_axis_and_unit() {
    let text = format!(
        r##"{HEAD}
  <asset><unit name="centimeter" meter="0.01"/><up_axis>Z_UP</up_axis></asset>
  <library_visual_scenes><visual_scene id="S">
    <node id="root" name="root" type="NODE">
      <translate sid="t">100 200 300</translate>
      <rotate sid="rz">0 0 1 90</rotate>
      <scale sid="s">2 2 2</scale>
      <node id="child" name="child" sid="c" type="JOINT">
        <matrix sid="m">1 0 0 10  0 1 0 0  0 0 1 0  0 0 0 1</matrix>
      </node>
    </node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#S"/></scene>
</COLLADA>"##
    );
    let asset = collada::parse("t.dae", &text, "x").unwrap().asset;
    let model = rigkit::pose::rest_model_pose(&asset.skeleton);
    let child = model[asset.skeleton.find("child").unwrap()];
    // File space: (100, 200, 300) + Rz(90°)·(2·10, 0, 0) = (100, 220, 300) cm = (1, 2.2, 3) m;
    // Z-up to Y-up maps (x, y, z) to (x, z, -y).
    assert!(
        Vec3::from(child.translation).abs_diff_eq(Vec3::new(1.0, 3.0, -2.2), 1e-5),
        "{child:?}"
    );
    // Rigkit's x is file x, which Rz(90°) turns to file y = rigkit -z; rigkit's y is file z (kept
    // by Rz); rigkit's z is file -y, turned to file x. Scale 2 is kept.
    let axes = [
        child.matrix3.x_axis,
        child.matrix3.y_axis,
        child.matrix3.z_axis,
    ]
    .map(Vec3::from);
    let expect = [
        Vec3::new(0.0, 0.0, -2.0),
        Vec3::new(0.0, 2.0, 0.0),
        Vec3::new(2.0, 0.0, 0.0),
    ];
    for (a, e) in axes.iter().zip(expect) {
        assert!(a.abs_diff_eq(e, 1e-5), "{child:?}");
    }
}

/// Per-number channels (STEP angle, LINEAR x, BEZIER y) on TRS elements, nested animations and
/// clips with a time range, `<instance_node>`, polygons and polylists, five influences per vertex.
#[test]
fn channels_clips_polygons_and_wide_influences() {
    let text = format!(
        r##"{HEAD}
  <library_geometries><geometry id="g"><mesh>
    <source id="pos"><float_array id="pos-a" count="18">0 0 0  1 0 0  1 1 0  0 1 0  -1 0.5 0  2 2 2</float_array>
      <technique_common><accessor source="#pos-a" count="6" stride="3"><param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#pos"/></vertices>
    <polygons count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2 3 4</p></polygons>
    <polylist count="1"><input semantic="VERTEX" source="#v" offset="0"/><vcount>3</vcount><p>0 1 5</p></polylist>
  </mesh></geometry></library_geometries>
  <library_controllers><controller id="ctrl" name="rig"><skin source="#g">
    <bind_shape_matrix>1 0 0 0  0 1 0 0  0 0 1 0.5  0 0 0 1</bind_shape_matrix>
    <source id="jn"><Name_array id="jn-a" count="2">arm hand</Name_array>
      <technique_common><accessor source="#jn-a" count="2"><param name="JOINT" type="name"/></accessor></technique_common></source>
    <source id="ib"><float_array id="ib-a" count="32">1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1  1 0 0 -1 0 1 0 0 0 0 1 0 0 0 0 1</float_array>
      <technique_common><accessor source="#ib-a" count="2" stride="16"><param name="TRANSFORM" type="float4x4"/></accessor></technique_common></source>
    <source id="w"><float_array id="w-a" count="3">1 0.25 0.75</float_array>
      <technique_common><accessor source="#w-a" count="3"><param name="WEIGHT" type="float"/></accessor></technique_common></source>
    <joints><input semantic="JOINT" source="#jn"/><input semantic="INV_BIND_MATRIX" source="#ib"/></joints>
    <vertex_weights count="6"><input semantic="JOINT" source="#jn" offset="0"/><input semantic="WEIGHT" source="#w" offset="1"/>
      <vcount>1 2 5 1 1 1</vcount>
      <v>0 0  0 1 1 2  0 1 1 1 0 1 1 1 0 1  1 0  1 0  1 0</v>
    </vertex_weights>
  </skin></controller></library_controllers>
  <library_animations><animation id="all">
    <animation id="turn">
      <source id="t1"><float_array id="t1-a" count="2">0 1</float_array><technique_common><accessor source="#t1-a" count="2"><param name="TIME" type="float"/></accessor></technique_common></source>
      <source id="a1"><float_array id="a1-a" count="2">0 90</float_array><technique_common><accessor source="#a1-a" count="2"><param name="ANGLE" type="float"/></accessor></technique_common></source>
      <source id="i1"><Name_array id="i1-a" count="2">STEP STEP</Name_array><technique_common><accessor source="#i1-a" count="2"><param name="INTERPOLATION" type="name"/></accessor></technique_common></source>
      <sampler id="s1"><input semantic="INPUT" source="#t1"/><input semantic="OUTPUT" source="#a1"/><input semantic="INTERPOLATION" source="#i1"/></sampler>
      <channel source="#s1" target="arm_id/rotZ.ANGLE"/>
    </animation>
    <animation id="slide">
      <source id="t2"><float_array id="t2-a" count="2">0 1</float_array><technique_common><accessor source="#t2-a" count="2"><param name="TIME" type="float"/></accessor></technique_common></source>
      <source id="a2"><float_array id="a2-a" count="2">0 2</float_array><technique_common><accessor source="#a2-a" count="2"><param name="X" type="float"/></accessor></technique_common></source>
      <sampler id="s2"><input semantic="INPUT" source="#t2"/><input semantic="OUTPUT" source="#a2"/></sampler>
      <channel source="#s2" target="arm_id/location.X"/>
    </animation>
    <animation id="lift">
      <source id="t3"><float_array id="t3-a" count="2">0 1</float_array><technique_common><accessor source="#t3-a" count="2"><param name="TIME" type="float"/></accessor></technique_common></source>
      <source id="a3"><float_array id="a3-a" count="2">0 1</float_array><technique_common><accessor source="#a3-a" count="2"><param name="Y" type="float"/></accessor></technique_common></source>
      <source id="i3"><Name_array id="i3-a" count="2">BEZIER BEZIER</Name_array><technique_common><accessor source="#i3-a" count="2"><param name="INTERPOLATION" type="name"/></accessor></technique_common></source>
      <source id="in3"><float_array id="in3-a" count="4">-0.333333 0  0.666667 1</float_array><technique_common><accessor source="#in3-a" count="2" stride="2"><param name="X" type="float"/><param name="Y" type="float"/></accessor></technique_common></source>
      <source id="out3"><float_array id="out3-a" count="4">0.333333 0  1.333333 1</float_array><technique_common><accessor source="#out3-a" count="2" stride="2"><param name="X" type="float"/><param name="Y" type="float"/></accessor></technique_common></source>
      <sampler id="s3"><input semantic="INPUT" source="#t3"/><input semantic="OUTPUT" source="#a3"/><input semantic="INTERPOLATION" source="#i3"/><input semantic="IN_TANGENT" source="#in3"/><input semantic="OUT_TANGENT" source="#out3"/></sampler>
      <channel source="#s3" target="hand_lib/loc.Y"/>
    </animation>
  </animation></library_animations>
  <library_animation_clips>
    <animation_clip id="whole" name="whole" start="0"><instance_animation url="#all"/></animation_clip>
    <animation_clip id="half" start="0" end="0.5"><instance_animation url="#slide"/></animation_clip>
  </library_animation_clips>
  <library_nodes><node id="hand_lib" name="hand" sid="hand" type="JOINT"><translate sid="loc">1 0 0</translate></node></library_nodes>
  <library_visual_scenes><visual_scene id="S">
    <node id="arm_id" name="arm" sid="arm" type="JOINT">
      <translate sid="location">0 0 0</translate><rotate sid="rotZ">0 0 1 0</rotate>
      <instance_node url="#hand_lib"/>
    </node>
    <node id="body" name="body" type="NODE"><instance_controller url="#ctrl"><skeleton>#arm_id</skeleton></instance_controller></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#S"/></scene>
</COLLADA>"##
    );
    let import = collada::parse("c.dae", &text, "x").unwrap();
    let asset = &import.asset;
    assert_eq!(asset.skeleton.names(), ["arm", "hand", "body"]);
    assert_eq!(asset.skins[0].joints, [0, 1]);
    // A pentagon is a fan of three triangles from its first corner; the polylist triangle follows.
    let fan = &asset.meshes[0];
    let corners: Vec<u32> = fan
        .indices
        .iter()
        .map(|&v| import.source_positions[0][v as usize])
        .collect();
    assert_eq!(corners, [0, 1, 2, 0, 2, 3, 0, 3, 4]);
    assert_eq!(asset.meshes[1].indices.len(), 3);
    // Position 2 has five influences: width 5, weights 3×arm + 2×hand of 0.25 each, normalised.
    assert_eq!(fan.influences.width(), 5);
    // Bind shape folded into the vertices: z + 0.5.
    assert!(fan.positions[1].abs_diff_eq(Vec3::new(1.0, 0.0, 0.5), 1e-6));

    assert_eq!(asset.clips.len(), 2);
    let half = &asset.clips[1];
    assert_eq!(
        (half.name.as_str(), half.start(), half.end()),
        ("half", 0.0, 0.5)
    );
    assert_eq!(
        half.track_count(),
        3,
        "only the arm's slide is in the half clip"
    );
    // STEP holds 0° until t = 1; x slides linearly 0 → 2; the hand's y follows the Bézier with
    // controls at thirds and values 0, 0, 1, 1: y = 3s² − 2s³ with s = t.
    let smooth = |s: f32| 3.0 * s * s - 2.0 * s * s * s;
    for t in [0.25f32, 0.5, 0.9] {
        let (arm, arm_rot) = translation_of(asset, 0, t, "arm");
        assert!(
            arm.abs_diff_eq(Vec3::new(2.0 * t, 0.0, 0.0), 1e-5),
            "t={t}: {arm}"
        );
        assert!(
            arm_rot.angle_between(glam::Quat::IDENTITY) < 1e-5,
            "t={t}: still unturned"
        );
        let (hand, _) = translation_of(asset, 0, t, "hand");
        assert!(
            hand.abs_diff_eq(Vec3::new(2.0 * t + 1.0, smooth(t), 0.0), 3e-4),
            "t={t}: {hand} vs {}",
            smooth(t)
        );
    }
    let (hand, _) = translation_of(asset, 0, 1.0, "hand");
    // At t = 1 the arm stands at x = 2 turned 90° about z: the hand's (1, 1, 0) becomes (-1, 1, 0).
    assert!(hand.abs_diff_eq(Vec3::new(1.0, 1.0, 0.0), 1e-5), "{hand}");
    // The half clip only slides: at its end the arm is at x = 1.
    let (arm, _) = translation_of(asset, 1, 0.5, "arm");
    assert!(arm.abs_diff_eq(Vec3::new(1.0, 0.0, 0.0), 1e-6), "{arm}");
}
