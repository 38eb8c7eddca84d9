//! The viewer's `MotionMatcher`, run natively: stepped once per frame with a stick script's
//! velocities, it must give `rigkit motion match`'s run (`Matcher::run`) on the same database and
//! input, frame for frame, and write finite features of the query and the best match.

#[path = "../../rigkit/tests/common/mod.rs"]
mod common;

use rigkit::motion::controller::{ControllerSettings, Input, Matcher};
use rigkit::motion::{rkm, BoxIndex, FeatureSet, Features};
use rigkit_wasm::MotionMatcher;

#[test]
fn stepping_the_matcher_is_the_batch_run() {
    let Some(dir) = common::data_dir() else {
        println!("SKIP: no shared data (RIGKIT_DATA)");
        return;
    };
    let mut clips: Vec<_> = std::fs::read_dir(dir.join("bvh"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
        .collect();
    clips.sort();
    let assets: Vec<_> = clips
        .iter()
        .map(|p| {
            rigkit::io::load(
                p,
                &rigkit::io::LoadOptions {
                    bvh_scale: 0.056444,
                    ..Default::default()
                },
            )
            .unwrap()
        })
        .collect();
    let db = rigkit::convert::motion_db(&assets, &clips, &[], true, 60.0).unwrap();
    let bytes = rkm::to_bytes(&db);
    let text = std::fs::read_to_string(
        common::project_root().join("reference/motion/inputs/turns_90.json"),
    )
    .unwrap();
    let input = Input::from_json(&text, "turns_90.json").unwrap();
    let Input::Stick { dt, velocity } = &input else {
        panic!()
    };
    for tags in ["", "walk"] {
        let mut f = Features::new(&db, FeatureSet::holden(&db), 20).unwrap();
        let list: Vec<String> = tags
            .split(',')
            .filter(|t| !t.is_empty())
            .map(String::from)
            .collect();
        f.restrict_to_tags(&db, &list).unwrap();
        let ix = BoxIndex::new(&f);
        let m = Matcher {
            db: &db,
            features: &f,
            index: &ix,
        };
        let run = m.run(&input, 60.0, &ControllerSettings::default()).unwrap();
        let mut mm = MotionMatcher::new(&bytes, "cmu.rkm", tags).unwrap();
        let (p0, facing) = input.start();
        mm.reset(
            p0.x,
            p0.y,
            facing.x,
            facing.y,
            MotionMatcher::default_position_gain(),
            true,
        )
        .unwrap();
        let mut joints = vec![0.0; 3 * db.joints()];
        let mut query = vec![0.0; mm.feature_floats()];
        let mut best = query.clone();
        let step_dt = 1.0 / 60.0f32;
        let mut worst = 0.0f32;
        for k in 0..run.root.len() {
            let t = k as f32 * step_dt;
            let v = velocity[((t / dt) as usize).min(velocity.len() - 1)];
            mm.step(v.x, v.y, &mut joints, &mut query, &mut best)
                .unwrap();
            let r = mm.root();
            worst = worst.max((glam::Vec2::new(r[0], r[1]) - run.root[k]).length());
            assert_eq!(mm.frame(), run.played[k], "tags '{tags}', step {k}");
            assert!(joints
                .iter()
                .chain(&query)
                .chain(&best)
                .all(|x| x.is_finite()));
        }
        println!(
            "tags '{tags}': {} steps, worst root gap {worst:e} m",
            run.root.len()
        );
        assert_eq!(worst, 0.0, "tags '{tags}'");
        // The features drawn: 3 trajectory points, 3 directions (unit, on the ground), 2 feet.
        assert_eq!(query.len(), 3 * 8);
        for d in query[9..18].chunks(3).chain(best[9..18].chunks(3)) {
            let n = (d[0] * d[0] + d[2] * d[2]).sqrt();
            assert!(d[1] == 0.0 && (n - 1.0).abs() < 0.2, "{d:?}");
        }
    }
}
