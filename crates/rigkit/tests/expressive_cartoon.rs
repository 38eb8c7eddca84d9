//! The cartoon animation filter on a real jump (CMU 01_01, jumps and turns): the root dips before
//! each take-off and overshoots after each landing, and foot IK after the filter keeps the
//! contact frames planted. Take-offs, landings and contacts come from the unfiltered clip; the
//! feet are measured by forward kinematics of the output poses.

mod common;

use glam::Vec3;
use rigkit::expressive::cartoon_filter::{self, CartoonFilter, Selection};
use rigkit::expressive::Frames;
use rigkit::ik::foot_planting::{
    detect_contacts, estimate_knee_axis, plant_targets, runs, ContactSettings, FootPlanter, Leg,
};
use rigkit::io::{load, LoadOptions};

const CMU_TO_METRES: f32 = 0.056444;

fn ankle_paths(s: &rigkit::Skeleton, frames: &Frames, legs: &[Leg]) -> Vec<Vec<Vec3>> {
    let model = frames.model(s).unwrap();
    legs.iter()
        .map(|l| {
            (0..frames.len())
                .map(|k| Vec3::from(model[k * s.len() + l.ankle].translation))
                .collect()
        })
        .collect()
}

#[test]
fn jumps_gain_anticipation_and_overshoot_and_feet_stay_planted() {
    let Some(path) = common::data_file("bvh/cmu_01_01_jumps_turn_around.bvh") else {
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
    let original = Frames::from_clip(s, clip, 120.0).unwrap();
    let dt = original.frame_time;
    let hips = s.find("Hips").unwrap();
    let legs: Vec<Leg> = ["Left", "Right"]
        .iter()
        .map(|side| Leg {
            hip: s.find(&format!("{side}UpLeg")).unwrap(),
            knee: s.find(&format!("{side}Leg")).unwrap(),
            ankle: s.find(&format!("{side}Foot")).unwrap(),
        })
        .collect();
    let settings = ContactSettings {
        height: 0.06,
        speed: 0.4,
        min_frames: 6,
    };
    let paths = ankle_paths(s, &original, &legs);
    let contacts: Vec<Vec<bool>> = paths
        .iter()
        .map(|p| detect_contacts(p, dt, &settings).unwrap())
        .collect();
    // Airborne: neither foot in contact, for at least 0.1 s.
    let airborne: Vec<bool> = (0..original.len())
        .map(|k| !contacts[0][k] && !contacts[1][k])
        .collect();
    let flights: Vec<(usize, usize)> = runs(&airborne)
        .into_iter()
        .filter(|&(a, b)| b - a >= 12 && a > 60 && b + 60 < original.len())
        .collect();
    assert!(flights.len() >= 3, "found {} jumps", flights.len());

    let filter = CartoonFilter {
        sigma: 0.1,
        amplitude: 1.0,
    };
    let mut filtered = original.clone();
    cartoon_filter::apply(&mut filtered, &Selection::all(s, hips), &filter).unwrap();
    let root_y = |f: &Frames, k: usize| f.pose(k)[hips].translation.y;
    let window = 36; // 0.3 s
    for &(take_off, landing) in &flights {
        let before = |f: &Frames| {
            (take_off - window..=take_off)
                .map(|k| root_y(f, k))
                .fold(f32::INFINITY, f32::min)
        };
        let after = |f: &Frames| {
            (landing..=landing + window)
                .map(|k| root_y(f, k))
                .fold(f32::INFINITY, f32::min)
        };
        let dip = before(&original) - before(&filtered);
        let overshoot = after(&original) - after(&filtered);
        eprintln!(
            "jump {:.2}-{:.2} s: root dips {:.1} mm lower before take-off, {:.1} mm lower after landing",
            take_off as f32 * dt,
            landing as f32 * dt,
            dip * 1e3,
            overshoot * 1e3
        );
        assert!(
            dip > 0.005,
            "no anticipation before the take-off at frame {take_off}: {dip}"
        );
        assert!(
            overshoot > 0.005,
            "no overshoot after the landing at frame {landing}: {overshoot}"
        );
    }

    // Foot IK after the filter: hold the original contacts.
    let targets: Vec<_> = paths
        .iter()
        .zip(&contacts)
        .map(|(p, c)| plant_targets(p, c, 6))
        .collect();
    let times: Vec<f32> = (0..original.len())
        .map(|k| clip.start() + k as f32 * dt)
        .collect();
    let mut planter = FootPlanter::new(s, &legs).unwrap();
    for (i, leg) in legs.iter().enumerate() {
        let axis = estimate_knee_axis(s, clip, leg.knee, &times).unwrap();
        planter.set_knee_hinge(i, axis, 2.6).unwrap();
    }
    let unplanted = ankle_paths(s, &filtered, &legs);
    for k in 0..filtered.len() {
        let t: Vec<_> = targets.iter().map(|t| t[k]).collect();
        planter.apply(s, filtered.pose_mut(k), &t).unwrap();
    }
    let planted = ankle_paths(s, &filtered, &legs);
    let slide = |p: &[Vec<Vec3>]| {
        let (mut worst, mut sum, mut n) = (0.0f32, 0.0f32, 0usize);
        for (leg, c) in contacts.iter().enumerate() {
            for (a, b) in runs(c) {
                for k in a + 1..b {
                    let d = p[leg][k] - p[leg][k - 1];
                    let d = Vec3::new(d.x, 0.0, d.z).length();
                    worst = worst.max(d);
                    sum += d;
                    n += 1;
                }
            }
        }
        (worst, sum / n.max(1) as f32)
    };
    let (w0, m0) = slide(&unplanted);
    let (w1, m1) = slide(&planted);
    eprintln!(
        "sliding over contact frames: filtered {:.2} mm/frame max {:.2}; after foot IK {:.3} mm/frame max {:.3}",
        m0 * 1e3, w0 * 1e3, m1 * 1e3, w1 * 1e3
    );
    assert!(w1 <= 0.01, "a planted foot slides {w1} m in a frame");
    // The filter alone moves the feet on the ground (otherwise this test would prove nothing).
    assert!(w0 > w1);
}
