//! Motion matching on the shared CMU clips: the database, its file, features, the box search
//! against brute force, inertialization against the closed form, and the named errors.

mod common;

use std::time::Instant;

use rigkit::io::{self, Asset, LoadOptions};
use rigkit::motion::database::{tags_from_name, BuildOptions, ClipSource, Database};
use rigkit::motion::search::{brute_force, BoxIndex};
use rigkit::motion::{rkm, FeatureSet, Features};
use rigkit::rng::Rng;

const CMU_SCALE: f32 = 0.056444;

fn cmu_assets() -> Option<Vec<(String, Asset)>> {
    let dir = common::data_dir()?.join("bvh");
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
        .collect();
    paths.sort();
    let opts = LoadOptions {
        bvh_scale: CMU_SCALE,
    };
    Some(
        paths
            .iter()
            .map(|p| {
                let stem = p.file_stem().unwrap().to_string_lossy().to_string();
                (stem, io::load(p, &opts).unwrap())
            })
            .collect(),
    )
}

fn build(assets: &[(String, Asset)], mirror: bool) -> Database {
    let tags: Vec<Vec<String>> = assets.iter().map(|(n, _)| tags_from_name(n)).collect();
    let sources: Vec<ClipSource> = assets
        .iter()
        .zip(&tags)
        .map(|((name, a), t)| ClipSource {
            name,
            skeleton: &a.skeleton,
            clip: &a.clips[0],
            tags: t,
        })
        .collect();
    Database::build(
        &sources,
        &BuildOptions {
            mirror,
            ..Default::default()
        },
    )
    .unwrap()
}

#[test]
fn database_of_the_cmu_clips() {
    let Some(assets) = cmu_assets() else {
        println!("SKIP: no CMU clips");
        return;
    };
    let t = Instant::now();
    let db = build(&assets, true);
    let took = t.elapsed();
    println!(
        "database: {} frames, {} joints, {} ranges, built in {:?}",
        db.frames(),
        db.joints(),
        db.ranges.len(),
        took
    );
    assert_eq!(db.ranges.len(), 20);
    assert!(db.frames() > 7000);
    // The round trip through the file is exact.
    let bytes = rkm::to_bytes(&db);
    let back = rkm::from_bytes(&bytes, "memory").unwrap();
    assert_eq!(back.frames(), db.frames());
    assert_eq!(back.ranges, db.ranges);
    assert_eq!(back.roles, db.roles);
    assert!(back.local.iter().zip(&db.local).all(|(a, b)| a == b));
    assert!(
        back.positions == db.positions
            && back.velocities == db.velocities
            && back.contacts == db.contacts
    );
    // Contacts: walking feet touch the ground a good part of the time, not always.
    let on = db.contacts.iter().filter(|c| c[0]).count() as f32 / db.frames() as f32;
    println!("left contact fraction {on:.2}");
    assert!(on > 0.2 && on < 0.8, "left contact fraction {on}");
    // The simulation bone stays on the ground, under the hips (within 0.35 m horizontally).
    let n = db.joints();
    let worst = (0..db.frames())
        .map(|f| {
            let s = db.positions[f * n];
            let h = db.positions[f * n + db.roles.hips];
            assert_eq!(s.y, 0.0);
            ((h.x - s.x).powi(2) + (h.z - s.z).powi(2)).sqrt()
        })
        .fold(0.0f32, f32::max);
    println!("worst simulation-bone distance from the hips: {worst:.3} m");
    assert!(worst < 0.35);
    // Mirroring: the mirrored range's left foot is the original's right foot reflected.
    let (r0, r1) = (&db.ranges[0], &db.ranges[1]);
    assert!(r1.mirrored && r0.len() == r1.len());
    let [l, r] = [db.roles.legs[0][2], db.roles.legs[1][2]];
    for k in [0, r0.len() / 2] {
        let a = db.positions[(r0.start + k) * n + r];
        let b = db.positions[(r1.start + k) * n + l];
        assert!(
            (a.x + b.x).abs() < 1e-3 && (a.y - b.y).abs() < 1e-3 && (a.z - b.z).abs() < 1e-3,
            "{a} vs {b}"
        );
    }
}

#[test]
fn box_search_equals_brute_force_on_10000_queries() {
    let Some(assets) = cmu_assets() else {
        println!("SKIP: no CMU clips");
        return;
    };
    let db = build(&assets, true);
    let f = Features::new(&db, FeatureSet::holden(&db), 20).unwrap();
    assert_eq!(f.dims, 27);
    let ix = BoxIndex::new(&f);
    let mut rng = Rng(7);
    let mut q = vec![0.0f32; f.dims];
    for i in 0..10_000 {
        // Half near recorded frames, half anywhere in the normalised range.
        if i % 2 == 0 {
            let frame = (rng.next_u64() % f.frames() as u64) as usize;
            for (k, x) in q.iter_mut().enumerate() {
                *x = f.row(frame)[k] + 0.3 * rng.symmetric();
            }
        } else {
            for x in q.iter_mut() {
                *x = 3.0 * rng.symmetric();
            }
        }
        let a = brute_force(&f, &q, None).unwrap().unwrap();
        let b = ix.search(&f, &q, None).unwrap().unwrap();
        assert_eq!(a, b, "query {i}");
    }
}
