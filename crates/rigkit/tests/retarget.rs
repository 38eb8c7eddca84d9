//! Retargeting two CMU clips onto KayKit_Knight and CesiumMan, checked against the source motion:
//! mapped bones point where the source's point (the defining property of world-delta transfer
//! with rest alignment), feet keep the source's height above the floor (scaled, within 2 cm),
//! the root path is the source's scaled by the leg-length ratio (1%), no rotation jumps by more
//! than 30° between frames unless the source's does, and the exported GLB reads back.

mod common;

use glam::{Affine3A, Quat, Vec3};
use rigkit::io::{self, gltf, LoadOptions};
use rigkit::pose::{local_to_model, rest_model_pose};
use rigkit::retarget::{
    retarget, roles, JointMap, Options, Rig, Role, RootTranslation as RootMotion, Side,
};

const MOTIONS: [&str; 2] = [
    "cmu_131_01_start_walk_stop.bvh",
    "cmu_01_01_jumps_turn_around.bvh",
];
const CHARACTERS: [&str; 2] = ["KayKit_Knight.glb", "CesiumMan.glb"];

/// The issue's limit on a limb bone's deviation from the source's (degrees), also after the
/// foot clean-up.
const LIMB_LIMIT: f32 = 5.0;

/// What [`check`] measured on one pair, for the summary over all pairs.
struct Stats {
    /// Largest leg bone direction error after the foot clean-up (degrees).
    leg: f32,
    /// Largest contact-frame ankle step beyond the source's (m).
    slide: f32,
    /// Deepest contact-frame ankle below the source's (m).
    sink: f32,
}

fn pos(m: &Affine3A) -> Vec3 {
    m.translation.into()
}

fn rot(m: &Affine3A) -> Quat {
    let c = glam::Mat3::from(m.matrix3);
    Quat::from_mat3(&glam::Mat3::from_cols(
        c.x_axis.normalize(),
        c.y_axis.normalize(),
        c.z_axis.normalize(),
    ))
}

fn angle(a: Quat, b: Quat) -> f32 {
    2.0 * a.dot(b).abs().min(1.0).acos()
}

#[test]
fn cmu_clips_onto_knight_and_cesium_man() {
    for motion in MOTIONS {
        let Some(mpath) = common::data_file(&format!("bvh/{motion}")) else {
            return;
        };
        let source = io::load(&mpath, &LoadOptions::default()).unwrap();
        for character in CHARACTERS {
            let cpath = common::data_file(&format!("gltf/{character}")).unwrap();
            let target = io::load(&cpath, &LoadOptions::default()).unwrap();
            let (_, failures, _) = check(
                &source,
                0,
                &target,
                &format!("{motion} onto {character}"),
                true,
            );
            assert!(failures.is_empty(), "{failures:?}");
        }
    }
}

/// Retargets clip `clip` of `source` onto `target` and measures it against the source: a
/// table row (markdown), the thresholds it misses and the figures summed up over pairs.
fn check(
    source: &io::Asset,
    clip_index: usize,
    target: &io::Asset,
    name: &str,
    strict_jumps: bool,
) -> (String, Vec<String>, Stats) {
    let (ss, ts) = (&source.skeleton, &target.skeleton);
    let source_rig = Rig::of_asset(source).unwrap();
    let (out, r) = rigkit::retarget::retarget_onto(
        source,
        &source.clips[clip_index],
        target,
        &JointMap::default(),
        &Options::default(),
    )
    .unwrap();
    // The same retargeting without the foot clean-up: every limb (arms and legs) must point
    // where the source's does; the clean-up then bends the legs, measured separately below.
    let (_, r_no_ik) = rigkit::retarget::retarget_onto(
        source,
        &source.clips[clip_index],
        target,
        &JointMap::default(),
        &Options {
            foot_ik: false,
            ..Options::default()
        },
    )
    .unwrap();
    let expected = rigkit::retarget::check::foot_clearance(source, &source.clips[clip_index])
        .unwrap()
        .map(|c| c * r.scale);
    let not_upright = rigkit::retarget::check::upright(&out, &out.clips[0], expected).unwrap();
    // The clip is checked as a GLB reader sees it.
    let mut out = out;
    out.clips = vec![r.clip.clone()];
    let back = gltf::load_slice(&gltf::to_glb(&out).unwrap(), name, None).unwrap();
    let clip = &back.clips[0];
    let (rs, rt) = (
        roles(ss, &rigkit::retarget::deforming_joints(source)),
        roles(ts, &rigkit::retarget::deforming_joints(target)),
    );
    common::assert_core_roles_mapped(name, &r.pairs, &rs, &rt);
    let k = r.scale;
    let rest_t = rest_model_pose(ts);
    let ankles: Vec<(usize, usize)> = [Side::Left, Side::Right]
        .iter()
        .map(|&s| (rs[&Role::Foot(s)], rt[&Role::Foot(s)]))
        .collect();
    // Upper and lower arms and legs, source bone and target bone (joint, child joint).
    let bones = common::limb_bones(&rs, &rt);
    let src_clip = &source.clips[clip_index];
    let mut times: Vec<f32> = src_clip
        .rotations()
        .iter()
        .flat_map(|t| t.times.iter().copied())
        .collect();
    times.sort_by(f32::total_cmp);
    times.dedup();
    let (mut ws, mut wt) = (
        vec![Affine3A::IDENTITY; ss.len()],
        vec![Affine3A::IDENTITY; ts.len()],
    );
    let (hs, ht) = (rs[&Role::Hips], rt[&Role::Hips]);
    let mut frames = Vec::with_capacity(times.len());
    let mut wt0 = vec![Affine3A::IDENTITY; ts.len()];
    let mut frames_no_ik = Vec::with_capacity(times.len());
    for &t in &times {
        local_to_model(
            ts,
            &r_no_ik.clip.sample_pose(ts.rest_pose(), t).unwrap(),
            &mut wt0,
        )
        .unwrap();
        frames_no_ik.push(wt0.clone());
        local_to_model(
            ss,
            &src_clip.sample_pose(ss.rest_pose(), t).unwrap(),
            &mut ws,
        )
        .unwrap();
        local_to_model(ts, &clip.sample_pose(ts.rest_pose(), t).unwrap(), &mut wt).unwrap();
        frames.push((ws.clone(), wt.clone()));
    }
    // Bone directions in world space: every limb before the foot clean-up (arms, legs), then
    // after it the arms (untouched by it) and the legs (bent by it) apart.
    let is_leg = |c: usize| {
        [Side::Left, Side::Right].iter().any(|&s| {
            rt.get(&Role::UpperLeg(s)) == Some(&c) || rt.get(&Role::LowerLeg(s)) == Some(&c)
        })
    };
    let dir_error =
        |s: &[Affine3A], t: &[Affine3A], (a, b): (usize, usize), (c, d): (usize, usize)| {
            let ds = (pos(&s[b]) - pos(&s[a])).normalize();
            let dt = (pos(&t[d]) - pos(&t[c])).normalize();
            ds.angle_between(dt).to_degrees()
        };
    let (mut worst_dir, mut worst_bone) = (0.0f32, String::new());
    let (mut worst_arm_before, mut worst_leg_before) = (0.0f32, 0.0f32);
    for ((s, _), t) in frames.iter().zip(&frames_no_ik) {
        for &(sb, tb) in &bones {
            let e = dir_error(s, t, sb, tb);
            if is_leg(tb.0) {
                worst_leg_before = worst_leg_before.max(e);
            } else {
                worst_arm_before = worst_arm_before.max(e);
            }
            if e > worst_dir {
                worst_dir = e;
                worst_bone = ts.name(tb.0).to_string();
            }
        }
    }
    let (mut worst_arm, mut worst_leg, mut worst_leg_bone) = (0.0f32, 0.0f32, String::new());
    for (s, t) in &frames {
        for &(sb, tb) in &bones {
            let e = dir_error(s, t, sb, tb);
            if !is_leg(tb.0) {
                worst_arm = worst_arm.max(e);
            } else if e > worst_leg {
                worst_leg = e;
                worst_leg_bone = ts.name(tb.0).to_string();
            }
        }
    }
    // Feet: height above standing height (flat-foot ankle height subtracted), source scaled by k.
    let (mut worst_foot, mut lowest, mut lowest_expected) = (0.0f32, f32::INFINITY, f32::INFINITY);
    // Sinking: how far an ankle goes below its standing height (the floor) where the source's
    // (scaled) does not, in contact frames (the source ankle within 2 cm, scaled, of its
    // standing height).
    let (mut sink, mut worst_contact) = (0.0f32, 0.0f32);
    let contact =
        |s: &[Affine3A], a: usize| k * (s[a].translation.y - source_rig.standing[a]) <= 0.02;
    for (s, t) in &frames {
        for &(a, b) in &ankles {
            let expected = k * (s[a].translation.y - source_rig.standing[a]);
            let got = t[b].translation.y - rest_t[b].translation.y;
            worst_foot = worst_foot.max((got - expected).abs());
            if contact(s, a) {
                worst_contact = worst_contact.max((got - expected).abs());
            }
            lowest = lowest.min(got);
            lowest_expected = lowest_expected.min(expected);
            // Below the floor (standing height) where the source's is not.
            if contact(s, a) {
                sink = sink.max(expected.min(0.0) - got);
            }
        }
    }
    // Sliding: the ground-plane step of a target ankle between two contact frames, beyond the
    // source ankle's step (scaled).
    let flat = |v: Vec3| Vec3::new(v.x, 0.0, v.z);
    let mut slide = 0.0f32;
    for w in frames.windows(2) {
        for &(a, b) in &ankles {
            if contact(&w[0].0, a) && contact(&w[1].0, a) {
                let ds = k * flat(pos(&w[1].0[a]) - pos(&w[0].0[a])).length();
                let dt = flat(pos(&w[1].1[b]) - pos(&w[0].1[b])).length();
                slide = slide.max(dt - ds);
            }
        }
    }
    // Root path over the ground, relative to the first frame (the height may move where the
    // foot clean-up raises or lowers the hips onto the support foot; that is reported).
    let (s0, t0) = (pos(&frames[0].0[hs]), pos(&frames[0].1[ht]));
    let extent = frames
        .iter()
        .map(|(s, _)| flat(k * (pos(&s[hs]) - s0)).length())
        .fold(0.0f32, f32::max);
    let path_err = frames
        .iter()
        .map(|(s, t)| flat((pos(&t[ht]) - t0) - k * (pos(&s[hs]) - s0)).length())
        .fold(0.0f32, f32::max);
    let height_err = frames
        .iter()
        .map(|(s, t)| ((pos(&t[ht]) - t0) - k * (pos(&s[hs]) - s0)).y.abs())
        .fold(0.0f32, f32::max);
    // Rotation jumps between frames, target joint against its source joint.
    let mut bad_jumps = 0;
    let mut worst_jump = 0.0f32;
    // A frame pair counts when no source joint turns by more than 30° in it (the CMU files'
    // frame 0 is a T-pose, one frame away from the motion).
    let mut skipped = 0;
    for (f, w) in frames.windows(2).enumerate() {
        let source_jump = r
            .pairs
            .iter()
            .map(|p| angle(rot(&w[0].0[p.source]), rot(&w[1].0[p.source])).to_degrees())
            .fold(0.0f32, f32::max);
        if source_jump > 30.0 {
            skipped += 1;
            continue;
        }
        for p in &r.pairs {
            let jt = angle(rot(&w[0].1[p.target]), rot(&w[1].1[p.target])).to_degrees();
            worst_jump = worst_jump.max(jt);
            if jt > 30.0 {
                eprintln!(
                    "  jump of {jt:.1}° at {} frame {f} (source at most {source_jump:.1}°)",
                    ts.name(p.target)
                );
                bad_jumps += 1;
            }
        }
    }
    eprintln!(
        "{name}: scale {k:.5}, {} frames; limb direction error before foot IK max {worst_dir:.3}° ({worst_bone}; arms {worst_arm_before:.3}°, legs {worst_leg_before:.3}°), after foot IK arms {worst_arm:.3}°, legs {worst_leg:.2}° ({worst_leg_bone}); foot height error max {:.2} cm in contact frames, {:.2} cm in all (lowest {:.2} cm); contact feet: slide {:.2} cm/frame, sink {:.2} cm; root path error {:.3}% of {extent:.2} m (height {:.2} cm); largest frame-to-frame rotation {worst_jump:.1}° ({skipped} frame pairs where the source jumps skipped)",
        frames.len(),
        worst_contact * 100.0,
        worst_foot * 100.0,
        lowest * 100.0,
        slide * 100.0,
        sink * 100.0,
        100.0 * path_err / extent.max(1e-6),
        height_err * 100.0
    );
    let mut failures = Vec::new();
    if !not_upright.is_empty() {
        failures.push(format!("{name}: not upright: {not_upright:?}"));
    }
    if worst_dir >= LIMB_LIMIT {
        failures.push(format!(
            "{name}: limb direction before foot IK off by {worst_dir}° ({worst_bone})"
        ));
    }
    if worst_arm >= LIMB_LIMIT {
        failures.push(format!(
            "{name}: arm direction after foot IK off by {worst_arm}°"
        ));
    }
    if worst_leg >= LIMB_LIMIT {
        failures.push(format!(
            "{name}: leg direction after foot IK off by {worst_leg:.1}° ({worst_leg_bone})"
        ));
    }
    let (height_limit, sink_limit) = (0.02, 0.02);
    if worst_contact >= height_limit {
        failures.push(format!(
            "{name}: foot height off by {worst_contact} m in a contact frame"
        ));
    }
    if sink >= sink_limit {
        failures.push(format!("{name}: a contact ankle {sink} m below the floor"));
    }
    if lowest <= lowest_expected - sink_limit {
        failures.push(format!(
            "{name}: a foot goes {lowest} m below its standing height (the source's, scaled: {lowest_expected})"
        ));
    }
    if path_err > 0.01 * extent.max(0.05) {
        failures.push(format!(
            "{name}: root path off by {path_err} m of {extent} m"
        ));
    }
    // Jumps are reported in the table (the issue's limits do not include them).
    if bad_jumps > 0 && strict_jumps {
        failures.push(format!(
            "{name}: {bad_jumps} rotation jumps > 30° where the source has none"
        ));
    }
    let row = format!(
        "| {name} | {} | {} | {:.3} | {worst_arm_before:.2} | {worst_leg_before:.2} | {worst_leg:.2} | {:.2} ({:.2}) | {:.2} | {:.2} | {:.3} | {extent:.2} | {worst_jump:.0} ({bad_jumps}) | {} |",
        frames.len(),
        if not_upright.is_empty() { "yes" } else { "NO" },
        k,
        worst_contact * 100.0,
        worst_foot * 100.0,
        slide * 100.0,
        sink * 100.0,
        100.0 * path_err / extent.max(1e-6),
        r.foot_ik
    );
    (
        row,
        failures,
        Stats {
            leg: worst_leg,
            slide,
            sink,
        },
    )
}

/// Every shared BVH and humanoid glTF clip onto every humanoid character (shared and test
/// rigs): the table of `docs/bench/retarget.md` (printed), and every pair within the limits.
#[test]
fn every_pair() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    let load = |f: &str| io::load(dir.join(f), &LoadOptions::default()).unwrap();
    let rigs_dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/rigs");
    let rig = |f: &str| io::load(rigs_dir.join(f), &LoadOptions::default()).unwrap();
    let mut motions: Vec<(String, io::Asset, usize)> = Vec::new();
    let mut bvh: Vec<_> = std::fs::read_dir(dir.join("bvh"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    bvh.sort();
    for p in bvh {
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        motions.push((name, io::load(&p, &LoadOptions::default()).unwrap(), 0));
    }
    for (f, clip) in [
        ("gltf/CesiumMan.glb", 0),
        ("gltf/RiggedFigure.glb", 0),
        ("gltf/KayKit_Knight.glb", usize::MAX),
    ] {
        let a = load(f);
        let c = if clip == usize::MAX {
            a.clips.iter().position(|c| c.name == "Walking_A").unwrap()
        } else {
            clip
        };
        motions.push((
            format!("{} {}", f.trim_start_matches("gltf/"), a.clips[c].name),
            a,
            c,
        ));
    }
    let mut characters: Vec<(String, io::Asset)> = [
        "gltf/KayKit_Knight.glb",
        "gltf/CesiumMan.glb",
        "gltf/RiggedFigure.glb",
        "collada/gz_walk_human.dae",
    ]
    .iter()
    .map(|f| (f.rsplit('/').next().unwrap().to_string(), load(f)))
    .collect();
    for f in [
        "t_pose.glb",
        "a_pose.glb",
        "z_up_rolled.glb",
        "mixamo.glb",
        "kit.glb",
        "low_poly.glb",
    ] {
        characters.push((format!("rigs/{f}"), rig(f)));
    }
    println!("| motion onto character | frames | upright | scale | arm direction error max (°) | leg direction error before foot IK max (°) | leg direction error after foot IK max (°) | ankle height error max, contact frames (all frames) (cm) | contact ankle slide max (cm/frame) | contact ankle sink max (cm) | root path error (%) | path (m) | largest step (°) (steps > 30° where the source has none) | foot IK |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut all = Vec::new();
    let mut stats = Vec::new();
    for (mname, m, clip) in &motions {
        for (cname, c) in &characters {
            let (row, failures, s) = check(m, *clip, c, &format!("{mname} onto {cname}"), false);
            println!("{row}");
            all.extend(failures);
            stats.push(s);
        }
    }
    let median = |f: fn(&Stats) -> f32| {
        let mut v: Vec<f32> = stats.iter().map(f).collect();
        v.sort_by(f32::total_cmp);
        (v[v.len() / 2], v[v.len() - 1])
    };
    let ((leg_med, leg_max), (slide_med, slide_max), (sink_med, sink_max)) =
        (median(|s| s.leg), median(|s| s.slide), median(|s| s.sink));
    eprintln!(
        "over {} pairs: leg direction after foot IK max {leg_max:.2}°, median {leg_med:.2}°, {} over {LIMB_LIMIT}°; contact ankle slide max {:.2} cm/frame (median {:.2}); sink max {:.2} cm (median {:.2})",
        stats.len(),
        stats.iter().filter(|s| s.leg >= LIMB_LIMIT).count(),
        slide_max * 100.0,
        slide_med * 100.0,
        sink_max * 100.0,
        sink_med * 100.0
    );
    for f in &all {
        eprintln!("FAIL {f}");
    }
    assert!(all.is_empty(), "{} pairs out of limits", all.len());
}

#[test]
fn rotation_only_keeps_the_hips_in_place_and_a_map_overrides() {
    let Some(mpath) = common::data_file("bvh/cmu_09_01_run.bvh") else {
        return;
    };
    let source = io::load(&mpath, &LoadOptions::default()).unwrap();
    let target = io::load(
        common::data_file("gltf/CesiumMan.glb").unwrap(),
        &LoadOptions::default(),
    )
    .unwrap();
    let options = Options {
        root: RootMotion::RotationOnly,
        ..Options::default()
    };
    let map = JointMap::from_json(
        r#"{"Skeleton_neck_joint_2": null, "Skeleton_neck_joint_1": "Head"}"#,
        "map.json",
    )
    .unwrap();
    let r = retarget(
        &Rig::of_asset(&source).unwrap(),
        &source.clips[0],
        &Rig::of_asset(&target).unwrap(),
        &map,
        &options,
    )
    .unwrap();
    let head = target.skeleton.find("Skeleton_neck_joint_2").unwrap();
    let neck = target.skeleton.find("Skeleton_neck_joint_1").unwrap();
    assert!(r.unmapped.iter().any(|n| n == "Skeleton_neck_joint_2"));
    assert!(r
        .pairs
        .iter()
        .any(|p| p.target == neck && source.skeleton.name(p.source) == "Head"));
    assert!(r.clip.rotations().iter().all(|t| t.joint as usize != head));
    let hips = target.skeleton.find("Skeleton_torso_joint_1").unwrap();
    let rest = target.skeleton.rest_pose()[hips].translation;
    assert!(r.clip.translations()[0].values.iter().all(|v| *v == rest));
    let bad = JointMap::from_json(r#"{"nope": "Hips"}"#, "map.json").unwrap();
    let e = retarget(
        &Rig::of_asset(&source).unwrap(),
        &source.clips[0],
        &Rig::of_asset(&target).unwrap(),
        &bad,
        &options,
    )
    .unwrap_err();
    assert!(e.to_string().contains("nope"), "{e}");
}
