//! rigkit's FBX import against Blender 5.0.1's FBX importer (default options): bone head world
//! positions and skinned vertices at the file's default pose and at the first, middle and last
//! key of every animation stack. The reference JSON is written by
//! `reference/blender/fbx_reference.py` (Blender works in Z-up metres; rigkit in Y-up metres:
//! Blender's (x, y, z) is rigkit's (x, z, -y)). Blender reads no ASCII FBX, so the Maya sausage
//! is not covered here (the three.js test covers it).
//!
//! Tolerances (the issue's): joints within 1e-5 of the height (the Y extent of Blender's rest bone
//! heads, in rigkit's Y-up frame), vertices within 1e-5 of the bounding-box diagonal of the rest
//! vertices.

mod common;

use std::path::Path;

use glam::{Affine3A, Vec3};
use rigkit::io::fbx::{self, FbxOptions};
use rigkit::skin::Method;
use serde_json::Value;

const TOLERANCE: f32 = 1e-5;

/// Files whose joints miss the 1e-5 of the height against Blender, with the bound they
/// are held to instead. CMU 08_02: 1.20e-5 at its middle key (t 1.2917 s, RightHandIndex1_end, the
/// end of a 10-bone chain on a skeleton 25 m tall in the file's frame); at that key rigkit agrees
/// with ufbx's direct evaluation to 3.7e-7 (`fbx_ufbx_eval`), so the gap is taken to be Blender's
/// float32 conversion to its own bones and f-curves (not traced further; docs/bench/fbx.md).
const KNOWN_BLENDER_JOINT_GAPS: [(&str, f32); 1] =
    [("cmu_08_02_walk_isaacgymenvs_fbx7400_binary", 1.3e-5)];

fn blender_point(v: &Value) -> Vec3 {
    let c: Vec<f32> = v
        .as_array()
        .expect("point")
        .iter()
        .map(|x| x.as_f64().expect("number") as f32)
        .collect();
    Vec3::new(c[0], c[2], -c[1])
}

fn diagonal(points: impl Iterator<Item = Vec3>) -> f32 {
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for p in points {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    (hi - lo).length()
}

struct Worst {
    joints: f32,
    vertices: f32,
    joint_where: String,
    vertex_where: String,
}

/// Compares one sample; returns the worst joint and vertex errors relative to the diagonals.
fn compare(
    import: &fbx::FbxImport,
    pose: &[rigkit::math::Transform],
    sample: &Value,
    diag_joints: f32,
    diag_vertices: f32,
    label: &str,
    worst: &mut Worst,
) {
    let asset = &import.asset;
    let mut world = vec![Affine3A::IDENTITY; asset.skeleton.len()];
    rigkit::pose::local_to_model(&asset.skeleton, pose, &mut world).expect("FK");
    let bones = sample["bones"].as_object().expect("bones");
    let mut compared = 0;
    for (name, p) in bones {
        let Some(j) = asset.skeleton.find(name) else {
            continue;
        };
        compared += 1;
        let e = (Vec3::from(world[j].translation) - blender_point(p)).length() / diag_joints;
        if e > worst.joints {
            worst.joints = e;
            worst.joint_where = format!("{label} joint {name}");
        }
    }
    assert!(
        compared * 2 >= bones.len(),
        "{label}: only {compared} of Blender's {} bones are rigkit joints",
        bones.len()
    );
    let skinned = asset.skin_meshes(pose, Method::Linear).expect("skin");
    let verts = sample["vertices"].as_object().expect("vertices");
    for out in &skinned {
        let mesh = &asset.meshes[out.mesh];
        let Some(reference) = verts.get(&mesh.name).and_then(Value::as_array) else {
            panic!("{label}: Blender has no skinned mesh '{}'", mesh.name);
        };
        for (v, &cp) in import.source_positions[out.mesh].iter().enumerate() {
            let r = blender_point(&reference[cp as usize]);
            let e = (out.positions[v] - r).length() / diag_vertices;
            if e > worst.vertices {
                worst.vertices = e;
                worst.vertex_where = format!("{label} mesh {} control point {cp}", mesh.name);
            }
        }
    }
}

fn check_file(stem: &str) -> Option<Worst> {
    let path = common::data_file(&format!("fbx/{stem}.fbx"))?;
    let reference = common::project_root().join(format!("reference/blender/fbx_{stem}.json"));
    let text = std::fs::read_to_string(&reference).expect("reference JSON (run fbx_reference.py)");
    let reference: Value = serde_json::from_str(&text).expect("JSON");
    let import = fbx::import(Path::new(&path), &FbxOptions::default()).expect("load");
    let asset = &import.asset;
    let rest = asset.skeleton.rest_pose().to_vec();
    let rest_ref = &reference["rest"];
    let ys = || {
        rest_ref["bones"]
            .as_object()
            .expect("bones")
            .values()
            .map(|p| blender_point(p).y)
    };
    let diag_joints = ys().fold(f32::MIN, f32::max) - ys().fold(f32::MAX, f32::min);
    let diag_vertices = diagonal(
        rest_ref["vertices"]
            .as_object()
            .expect("vertices")
            .values()
            .flat_map(|m| m.as_array().expect("mesh").iter().map(blender_point)),
    )
    .max(f32::MIN_POSITIVE);
    let mut worst = Worst {
        joints: 0.0,
        vertices: 0.0,
        joint_where: String::new(),
        vertex_where: String::new(),
    };
    compare(
        &import,
        &rest,
        rest_ref,
        diag_joints,
        diag_vertices,
        "rest",
        &mut worst,
    );
    let fps = reference["fps"].as_f64().expect("fps") as f32;
    let stacks = reference["stacks"].as_array().expect("stacks");
    assert_eq!(
        stacks.len(),
        asset.clips.len(),
        "{stem}: Blender made {} actions, rigkit {} clips",
        stacks.len(),
        asset.clips.len()
    );
    for stack in stacks {
        let action = stack["action"].as_str().expect("action");
        let clip = asset
            .clips
            .iter()
            .find(|c| action == c.name || action.ends_with(&format!("|{}", c.name)))
            .unwrap_or_else(|| panic!("{stem}: no clip for Blender's action '{action}'"));
        let first = stack["first_key_frame"].as_f64().expect("frame") as f32;
        for sample in stack["samples"].as_array().expect("samples") {
            let frame = sample["frame"].as_f64().expect("frame") as f32;
            let t = clip.start() + (frame - first) / fps;
            let pose = clip.sample_pose(&rest, t).expect("sample");
            let label = format!("'{}' frame {frame} (t {t:.4} s)", clip.name);
            compare(
                &import,
                &pose,
                sample,
                diag_joints,
                diag_vertices,
                &label,
                &mut worst,
            );
        }
    }
    println!(
        "{stem}: joints {:.2e} of the height ({}), vertices {:.2e} of the vertex diagonal ({})",
        worst.joints, worst.joint_where, worst.vertices, worst.vertex_where
    );
    Some(worst)
}

/// The shared binary FBX files both Blender checks read (reference/blender/fbx_reference.py).
const STEMS: [&str; 5] = [
    "assimp_animation_with_skeleton_fbx7400_binary",
    "quaternius_male_casual_11stacks_fbx7400_binary",
    "cmu_07_01_walk_isaacgymenvs_fbx7400_binary",
    "cmu_08_02_walk_isaacgymenvs_fbx7400_binary",
    "cmu_09_11_run_isaacgymenvs_fbx7400_binary",
];

#[test]
fn fbx_matches_blender_importer() {
    let mut failures = Vec::new();
    for stem in STEMS {
        let Some(w) = check_file(stem) else {
            println!("SKIP: {stem}: shared data missing");
            continue;
        };
        let joint_bound = KNOWN_BLENDER_JOINT_GAPS
            .iter()
            .find(|(s, _)| *s == stem)
            .map_or(TOLERANCE, |&(_, b)| b);
        if w.joints > joint_bound || w.vertices > TOLERANCE {
            failures.push(format!(
                "{stem}: joints {:.2e} at {}, vertices {:.2e} at {}",
                w.joints, w.joint_where, w.vertices, w.vertex_where
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "beyond {TOLERANCE}:\n{}",
        failures.join("\n")
    );
}

/// Worst joint distances from an f64 evaluation of a file, relative to the height.
#[derive(Default)]
struct FromF64 {
    /// rigkit's f32 joints.
    rigkit: f64,
    /// Blender's evaluated bone heads (`fbx_<stem>.json`).
    blender: f64,
    /// Where Blender's worst is.
    blender_where: String,
    /// With `fbx_gap_trace_<stem>.json` (`reference/blender/fbx_gap_trace.py`), on its samples:
    /// Blender's evaluated heads from the same pose recomposed in f64 from Blender's stored data
    /// (f32 evaluation), and that recomposition from the f64 evaluation (f32 stored data).
    trace: Option<(f64, f64)>,
}

/// rigkit (f32) and Blender against an f64 evaluation of the same file at the same times:
/// ufbx's `evaluate_scene` (curves, pre/post rotations, pivots and inheritance in double
/// precision), taken to rigkit's Y-up metres in f64.
fn against_f64(stem: &str) -> Option<FromF64> {
    use glam::DVec3;
    let path = common::data_file(&format!("fbx/{stem}.fbx"))?;
    let read = |name: String| -> Option<Value> {
        let text = std::fs::read_to_string(common::project_root().join(name)).ok()?;
        Some(serde_json::from_str(&text).expect("JSON"))
    };
    let reference = read(format!("reference/blender/fbx_{stem}.json")).expect("reference JSON");
    let trace = read(format!("reference/blender/fbx_gap_trace_{stem}.json"));
    let import = fbx::import(Path::new(&path), &FbxOptions::default()).expect("load");
    let asset = &import.asset;
    let opts = ufbx::LoadOpts {
        connect_broken_elements: true,
        inherit_mode_handling: ufbx::InheritModeHandling::Compensate,
        scale_helper_name: "_scale_helper".into(),
        ..Default::default()
    };
    let scene = ufbx::load_file(path.to_str().expect("path"), opts).expect("ufbx");
    // File → rigkit: a signed permutation times the unit, both exact in f64 here.
    let unit = scene.settings.unit_meters;
    let axis = |v: Vec3| (import.frame.point(v) / import.frame.unit_meters).as_dvec3();
    let (ax, ay, az) = (axis(Vec3::X), axis(Vec3::Y), axis(Vec3::Z));
    let to_rigkit = |p: DVec3| (ax * p.x + ay * p.y + az * p.z) * unit;
    let blender = |v: &Value| {
        let c: Vec<f64> = v
            .as_array()
            .expect("point")
            .iter()
            .map(|x| x.as_f64().expect("number"))
            .collect();
        DVec3::new(c[0], c[2], -c[1])
    };
    let rest_bones = reference["rest"]["bones"].as_object().expect("bones");
    let ys = || rest_bones.values().map(|p| blender(p).y);
    let height = ys().fold(f64::MIN, f64::max) - ys().fold(f64::MAX, f64::min);
    let fps = reference["fps"].as_f64().expect("fps");
    let rest = asset.skeleton.rest_pose().to_vec();
    let mut world = vec![Affine3A::IDENTITY; asset.skeleton.len()];
    let mut out = FromF64::default();
    let (mut eval_rounding, mut data_rounding, mut traced) = (0.0f64, 0.0f64, false);
    for stack in reference["stacks"].as_array().expect("stacks") {
        let action = stack["action"].as_str().expect("action");
        let (ci, clip) = asset
            .clips
            .iter()
            .enumerate()
            .find(|(_, c)| action == c.name || action.ends_with(&format!("|{}", c.name)))
            .expect("clip");
        let anim = &scene.anim_stacks[ci].anim;
        let first = stack["first_key_frame"].as_f64().expect("frame");
        for sample in stack["samples"].as_array().expect("samples") {
            let frame = sample["frame"].as_f64().expect("frame");
            let t = clip.start() as f64 + (frame - first) / fps;
            let pose = clip.sample_pose(&rest, t as f32).expect("sample");
            rigkit::pose::local_to_model(&asset.skeleton, &pose, &mut world).expect("FK");
            let eval = ufbx::evaluate_scene(&scene, anim, t, ufbx::EvaluateOpts::default())
                .expect("evaluate");
            let traced_sample = trace.as_ref().and_then(|tr| {
                tr["samples"].as_array().expect("samples").iter().find(|s| {
                    s["action"].as_str() == Some(action) && s["frame"].as_f64() == Some(frame)
                })
            });
            traced |= traced_sample.is_some();
            for (name, p) in sample["bones"].as_object().expect("bones") {
                let Some(j) = asset.skeleton.find(name) else {
                    continue;
                };
                let Some(node) = eval
                    .nodes
                    .iter()
                    .find(|n| n.element.name.to_string() == *name)
                else {
                    continue;
                };
                let m = &node.node_to_world;
                let exact = to_rigkit(DVec3::new(m.m03, m.m13, m.m23));
                let ours = (Vec3::from(world[j].translation).as_dvec3() - exact).length();
                out.rigkit = out.rigkit.max(ours / height);
                let theirs = (blender(p) - exact).length() / height;
                if theirs > out.blender {
                    out.blender = theirs;
                    out.blender_where = format!("'{}' frame {frame} joint {name}", clip.name);
                }
                if let Some(s) = traced_sample {
                    let recomposed = blender(&s["recomposed"][name]);
                    let evaluated = blender(&s["evaluated"][name]);
                    eval_rounding = eval_rounding.max((evaluated - recomposed).length() / height);
                    data_rounding = data_rounding.max((recomposed - exact).length() / height);
                }
            }
        }
    }
    out.trace = traced.then_some((eval_rounding, data_rounding));
    Some(out)
}

/// Where the Blender gap comes from. Against an f64 evaluation of each file at Blender's sample
/// times, rigkit's f32 joints are within 2e-6 of the height on every file (4.5e-7 but on the
/// small assimp rig, 1.7e-6), so the distance rigkit–Blender is Blender's distance from the f64
/// evaluation (CMU 08_02: 1.2e-5, the gap held above). `fbx_gap_trace.py` splits Blender's part
/// on CMU 08_02 into the rounding of its f32 pose evaluation and that of the f32 data its
/// importer stored (rest matrices, f-curve keys): the test requires the stored data to carry the
/// gap (at least 90 % of Blender's distance) and the evaluation to add at most 1e-6.
const RIGKIT_FROM_F64: f64 = 2e-6;

#[test]
fn blender_gap_is_blenders_against_an_f64_evaluation() {
    let mut failures = Vec::new();
    for stem in STEMS {
        let Some(r) = against_f64(stem) else {
            println!("SKIP: {stem}: shared data missing");
            continue;
        };
        println!(
            "{stem}: from f64, rigkit {:.2e}, Blender {:.2e} of the height ({})",
            r.rigkit, r.blender, r.blender_where
        );
        if let Some((eval, data)) = r.trace {
            println!("  Blender's part: f32 evaluation {eval:.2e}, f32 stored data {data:.2e}");
            if eval > 1e-6 || data < 0.9 * r.blender {
                failures.push(format!(
                    "{stem}: the trace does not put the gap in Blender's stored data \
                     (evaluation {eval:e}, data {data:e}, Blender {:e})",
                    r.blender
                ));
            }
        } else if stem.starts_with("cmu_08_02") {
            failures.push(format!(
                "{stem}: no fbx_gap_trace_{stem}.json (fbx_gap_trace.py)"
            ));
        }
        if r.rigkit > RIGKIT_FROM_F64 {
            failures.push(format!(
                "{stem}: rigkit {:e} from the f64 evaluation",
                r.rigkit
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
