//! Foot planting on a real walk (CMU 131_01, start–walk–stop): contacts found by height and speed,
//! held with two-bone IK. Sliding is measured independently of the planter: the ankle's model
//! position by forward kinematics of the output poses.

mod common;

use glam::{Affine3A, Vec3};
use rigkit::ik::foot_planting::{
    detect_contacts, estimate_knee_axis, foot_sliding, joint_trajectory, plant_targets,
    ContactSettings, FootPlanter, Leg,
};
use rigkit::io::{load, LoadOptions};
use rigkit::pose::local_to_model;

/// CMU BVH units: 1/0.45 inch.
const CMU_TO_METRES: f32 = 0.0254 / 0.45;

#[test]
fn planted_feet_stop_sliding_and_knees_never_hyperextend() {
    let Some(path) = common::data_file("bvh/cmu_131_01_start_walk_stop.bvh") else {
        return;
    };
    let asset = load(
        &path,
        &LoadOptions {
            bvh_scale: CMU_TO_METRES,
            ..Default::default()
        },
    )
    .unwrap();
    let s = &asset.skeleton;
    let clip = &asset.clips[0];
    let layout = asset.bvh.as_ref().unwrap();
    let dt = layout.frame_time;
    let times: Vec<f32> = (0..layout.frame_count)
        .map(|f| clip.start() + layout.time_of_frame(f))
        .collect();
    let legs: Vec<Leg> = ["Left", "Right"]
        .iter()
        .map(|side| Leg {
            hip: s.find(&format!("{side}Hip")).unwrap(),
            knee: s.find(&format!("{side}Knee")).unwrap(),
            ankle: s.find(&format!("{side}Ankle")).unwrap(),
        })
        .collect();
    let settings = ContactSettings {
        height: 0.05,
        speed: 0.5,
        min_frames: 6,
    };
    let mut before = Vec::new();
    let mut contacts = Vec::new();
    for leg in &legs {
        let path = joint_trajectory(s, clip, leg.ankle, &times).unwrap();
        contacts.push(detect_contacts(&path, dt, &settings).unwrap());
        before.push(path);
    }
    let targets: Vec<_> = before
        .iter()
        .zip(&contacts)
        .map(|(p, c)| plant_targets(p, c, 6))
        .collect();

    let mut planter = FootPlanter::new(s, &legs).unwrap();
    for (i, leg) in legs.iter().enumerate() {
        let axis = estimate_knee_axis(s, clip, leg.knee, &times).unwrap();
        planter.set_knee_hinge(i, axis, 2.6).unwrap();
    }
    // Independent reference for "forward": the animation's mean bend axis in the thigh's frame.
    let thigh_axes: Vec<Vec3> = legs
        .iter()
        .map(|l| mean_bend_axis_in_thigh(s, clip, l, &times))
        .collect();
    let mut after = vec![Vec::with_capacity(times.len()); legs.len()];
    let mut model = vec![Affine3A::IDENTITY; s.len()];
    let mut worst_flexion = f32::INFINITY;
    for (f, &t) in times.iter().enumerate() {
        let mut pose = clip.sample_pose(s.rest_pose(), t).unwrap();
        let frame_targets: Vec<_> = targets.iter().map(|t| t[f]).collect();
        planter.apply(s, &mut pose, &frame_targets).unwrap();
        local_to_model(s, &pose, &mut model).unwrap();
        for (i, leg) in legs.iter().enumerate() {
            after[i].push(Vec3::from(model[leg.ankle].translation));
            let axis = model[leg.hip].matrix3 * glam::Vec3A::from(thigh_axes[i]);
            worst_flexion = worst_flexion.min(flexion(&model, leg, Vec3::from(axis).normalize()));
        }
    }
    for (i, side) in ["left", "right"].iter().enumerate() {
        let frames = contacts[i].iter().filter(|&&c| c).count();
        let (b, a) = (
            foot_sliding(&before[i], &contacts[i], dt),
            foot_sliding(&after[i], &contacts[i], dt),
        );
        let reduction = 1.0 - a / b;
        println!(
            "{side} foot: {frames} contact frames, sliding {:.4} m/s before, {:.5} m/s after ({:.1}% less)",
            b,
            a,
            100.0 * reduction
        );
        assert!(frames > 100, "too few contact frames detected: {frames}");
        assert!(
            reduction >= 0.9,
            "{side}: sliding reduced by only {:.1}%",
            100.0 * reduction
        );
    }
    println!(
        "smallest knee flexion over the clip: {:.4} rad (negative would be hyperextension)",
        worst_flexion
    );
    assert!(
        worst_flexion >= -1e-4,
        "a knee hyperextends by {} rad",
        -worst_flexion
    );
}

/// Thigh × shin in the thigh's frame, averaged over the frames where the input knee bends more
/// than 20°: the direction the knee bends in this animation.
fn mean_bend_axis_in_thigh(
    s: &rigkit::Skeleton,
    clip: &rigkit::anim::Clip,
    leg: &Leg,
    times: &[f32],
) -> Vec3 {
    let mut model = vec![Affine3A::IDENTITY; s.len()];
    let mut sum = Vec3::ZERO;
    for &t in times {
        local_to_model(s, &clip.sample_pose(s.rest_pose(), t).unwrap(), &mut model).unwrap();
        let [h, k, a] = [leg.hip, leg.knee, leg.ankle].map(|j| Vec3::from(model[j].translation));
        let c = (k - h).normalize().cross((a - k).normalize());
        if c.length() > 20f32.to_radians().sin() {
            sum += Vec3::from(model[leg.hip].matrix3.inverse() * glam::Vec3A::from(c)).normalize();
        }
    }
    sum.normalize()
}

/// Signed knee flexion: the angle from the thigh's direction to the shin's about the animated
/// bend axis; negative means the knee bent backwards.
fn flexion(model: &[Affine3A], leg: &Leg, axis: Vec3) -> f32 {
    let [h, k, a] = [leg.hip, leg.knee, leg.ankle].map(|j| Vec3::from(model[j].translation));
    let (thigh, shin) = ((k - h).normalize(), (a - k).normalize());
    thigh.cross(shin).dot(axis).atan2(thigh.dot(shin))
}
