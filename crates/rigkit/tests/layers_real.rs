//! Animation layers on real loops and mocap: crossfades with and without phase sync (foot height
//! continuity), root motion on a start-walk-stop capture (key reduction: tests/key_reduction.rs).

mod common;

use glam::{Affine3A, DVec2};
use rigkit::anim::{
    blend, touch_downs, Clip, Crossfade, CrossfadeOptions, Easing, JointMask, Layer, PhaseMap,
    Planar, RootMotion, SamplingCache, StateMachine, DEFAULT_THRESHOLD,
};
use rigkit::io::{load, Asset, LoadOptions};
use rigkit::pose::local_to_model;
use rigkit::Transform;

/// CMU's length unit: 1/0.45 inch.
const CMU_METRES: f32 = 0.0254 / 0.45;

fn asset(relative: &str, bvh_scale: f32) -> Option<Asset> {
    let path = common::data_file(relative)?;
    Some(
        load(
            &path,
            &LoadOptions {
                bvh_scale,
                ..Default::default()
            },
        )
        .unwrap(),
    )
}

/// Model-space heights of `feet` for a local pose.
fn heights(
    asset: &Asset,
    pose: &[Transform],
    feet: [usize; 2],
    model: &mut [Affine3A],
) -> [f32; 2] {
    local_to_model(&asset.skeleton, pose, model).unwrap();
    feet.map(|f| model[f].translation.y)
}

struct Character<'a> {
    asset: &'a Asset,
    feet: [usize; 2],
}

impl Character<'_> {
    fn pose(&self, clip: &Clip, t: f32) -> Vec<Transform> {
        clip.sample_pose(self.asset.skeleton.rest_pose(), t)
            .unwrap()
    }

    /// One loop's foot heights sampled at 240 Hz, and the touch-down markers (left then right).
    fn markers(&self, clip: &Clip) -> Option<[f32; 2]> {
        let n = (clip.duration() * 240.0).round() as usize;
        let times: Vec<f32> = (0..n)
            .map(|k| clip.start() + k as f32 * clip.duration() / n as f32)
            .collect();
        let mut model = vec![Affine3A::IDENTITY; self.asset.skeleton.len()];
        let h: Vec<[f32; 2]> = times
            .iter()
            .map(|&t| heights(self.asset, &self.pose(clip, t), self.feet, &mut model))
            .collect();
        let left = touch_downs(&times, &h.iter().map(|h| h[0]).collect::<Vec<_>>());
        let right = touch_downs(&times, &h.iter().map(|h| h[1]).collect::<Vec<_>>());
        if left.len() != 1 || right.len() != 1 {
            eprintln!(
                "  {}: {} left and {} right touch-downs; no markers",
                clip.name,
                left.len(),
                right.len()
            );
            return None;
        }
        Some([left[0], right[0]])
    }

    /// Largest per-frame (60 Hz) jump in either foot's height during a crossfade that the two
    /// clips' own motion does not explain: |Δh_blend| − max(|Δh_from|, |Δh_to|), each source
    /// sampled at the times the crossfade plays it.
    fn crossfade_jump(
        &self,
        from: &Clip,
        to: &Clip,
        maps: (PhaseMap, PhaseMap),
        start: f64,
        options: CrossfadeOptions,
    ) -> f32 {
        let rest = self.asset.skeleton.rest_pose();
        let n = rest.len();
        let mut x = Crossfade::new(maps.0, start, maps.1, options).unwrap();
        let (mut ca, mut cb) = (SamplingCache::new(from), SamplingCache::new(to));
        let (mut pa, mut pb, mut out) = (rest.to_vec(), rest.to_vec(), rest.to_vec());
        let mut model = vec![Affine3A::IDENTITY; n];
        let mut prev: Option<[[f32; 2]; 3]> = None;
        let mut worst = 0.0f32;
        loop {
            let (ta, tb) = x.times();
            pa.copy_from_slice(rest);
            pb.copy_from_slice(rest);
            from.sample(ta, &mut ca, &mut pa).unwrap();
            to.sample(tb, &mut cb, &mut pb).unwrap();
            let w = x.weight();
            blend(
                rest,
                &[Layer::new(&pa, 1.0 - w), Layer::new(&pb, w)],
                DEFAULT_THRESHOLD,
                &mut out,
            )
            .unwrap();
            let now = [
                heights(self.asset, &out, self.feet, &mut model),
                heights(self.asset, &pa, self.feet, &mut model),
                heights(self.asset, &pb, self.feet, &mut model),
            ];
            if let Some(p) = prev {
                for f in 0..2 {
                    let own = (now[1][f] - p[1][f]).abs().max((now[2][f] - p[2][f]).abs());
                    worst = worst.max((now[0][f] - p[0][f]).abs() - own);
                }
            }
            prev = Some(now);
            if x.finished() {
                return worst;
            }
            x.advance(1.0 / 60.0);
        }
    }
}

/// Worst unexplained foot jump (metres) over 16 start phases for: no sync, normalised-time sync,
/// left+right touch-down markers, left touch-down only (warped while blending).
fn crossfade_case(
    asset: &Asset,
    feet: [&str; 2],
    from: &str,
    to: &str,
    units_per_metre: f32,
    duration: f32,
) -> [f32; 4] {
    let feet = feet.map(|f| asset.skeleton.find(f).unwrap());
    let c = Character { asset, feet };
    let (a, b) = (asset.clip(from).unwrap(), asset.clip(to).unwrap());
    let (ma, mb) = (c.markers(a).unwrap(), c.markers(b).unwrap());
    let options = CrossfadeOptions {
        duration,
        sync: false,
        warp: false,
        easing: Easing::Linear,
    };
    let synced = CrossfadeOptions {
        sync: true,
        warp: true,
        ..options
    };
    let starts: Vec<f64> = (0..16)
        .map(|k| a.start() as f64 + a.duration() as f64 * k as f64 / 16.0)
        .collect();
    let worst = |maps: &dyn Fn() -> (PhaseMap, PhaseMap), o: CrossfadeOptions| {
        starts
            .iter()
            .map(|&s| c.crossfade_jump(a, b, maps(), s, o))
            .fold(0.0f32, f32::max)
            / units_per_metre
    };
    let normal = || (PhaseMap::normalized(a), PhaseMap::normalized(b));
    let both = || {
        (
            PhaseMap::markers(a, &ma).unwrap(),
            PhaseMap::markers(b, &mb).unwrap(),
        )
    };
    let left = || {
        (
            PhaseMap::markers(a, &ma[..1]).unwrap(),
            PhaseMap::markers(b, &mb[..1]).unwrap(),
        )
    };
    let r = [
        worst(&normal, options),
        worst(&normal, synced),
        worst(&both, synced),
        worst(&left, synced),
    ];
    println!(
        "{} {from} -> {to}, {duration} s linear crossfade, worst unexplained foot-height jump per 60 Hz frame: \
         unsynced {:.2} cm | normalised-time sync {:.2} cm | L+R touch-down markers {:.2} cm | L touch-down {:.2} cm \
         (touch-downs {ma:?} / {mb:?})",
        asset.source, r[0] * 100.0, r[1] * 100.0, r[2] * 100.0, r[3] * 100.0
    );
    r
}

/// The jump measured is the part of a foot's frame-to-frame height change that neither clip's
/// own motion explains (a blend of two continuous clips is continuous; what a crossfade adds is
/// the weight's rate times the height difference of the two poses, through FK).
#[test]
fn synced_crossfades_keep_feet_continuous() {
    const CM: f32 = 0.01;
    if let Some(knight) = asset("gltf/KayKit_Knight.glb", 1.0) {
        for (from, to) in [("Walking_A", "Running_A"), ("Running_A", "Walking_A")] {
            let r = crossfade_case(&knight, ["foot.l", "foot.r"], from, to, 1.0, 0.8);
            assert!(r[0] > CM, "unsynced {from} -> {to} should jump: {r:?}");
            assert!(
                r[2] <= CM,
                "touch-down sync {from} -> {to} should not jump: {r:?}"
            );
        }
    }
    // The fox's glTF units are centimetres; its gallop and walk differ in hind-leg timing, so
    // touch-downs are a poorer match than normalised time (all four measured and printed).
    if let Some(fox) = asset("gltf/Fox.glb", 1.0) {
        let r = crossfade_case(
            &fox,
            ["b_LeftFoot01_017", "b_RightFoot01_021"],
            "Walk",
            "Run",
            100.0,
            0.8,
        );
        assert!(r[0] > CM && r[1] <= CM, "fox walk -> run: {r:?}");
        crossfade_case(
            &fox,
            ["b_LeftFoot01_017", "b_RightFoot01_021"],
            "Run",
            "Walk",
            100.0,
            0.8,
        );
    }
}

/// The start-walk-stop capture: in place, the hips stay put horizontally; the per-frame deltas,
/// accumulated, rebuild the hips' path.
#[test]
fn root_motion_of_a_start_walk_stop_capture() {
    let Some(asset) = asset("bvh/cmu_131_01_start_walk_stop.bvh", CMU_METRES) else {
        return;
    };
    let clip = &asset.clips[0];
    let rest = asset.skeleton.rest_pose();
    let hips = asset.skeleton.find("Hips").unwrap();
    let fps = 1.0 / asset.bvh.as_ref().unwrap().frame_time;
    let (in_place, motion) = RootMotion::extract(clip, rest, hips, fps).unwrap();
    let frames = (clip.duration() * fps).round() as usize;
    let time = |k: usize| clip.start() + clip.duration() * k as f32 / frames as f32;
    let planar = |t: &Transform| DVec2::new(t.translation.x as f64, t.translation.z as f64);
    let start = planar(&in_place.sample_pose(rest, clip.start()).unwrap()[hips]);
    let mut drift = 0.0f64;
    let (mut mover, mut path, mut rebuild_error) = (motion.origin(), 0.0f64, 0.0f64);
    let mut previous = planar(&clip.sample_pose(rest, clip.start()).unwrap()[hips]);
    for (k, delta) in std::iter::once(Planar::IDENTITY)
        .chain(motion.frame_deltas())
        .enumerate()
    {
        mover = mover.then(&delta);
        drift = drift
            .max((planar(&in_place.sample_pose(rest, time(k)).unwrap()[hips]) - start).length());
        let original = planar(&clip.sample_pose(rest, time(k)).unwrap()[hips]);
        path += (original - previous).length();
        previous = original;
        rebuild_error = rebuild_error.max((mover.position - original).length());
    }
    println!(
        "cmu_131_01: {frames} frames, hips path {path:.3} m; in place the hips stray {:.2e} m horizontally; \
         accumulated deltas rebuild the path to {rebuild_error:.2e} m ({:.2e} of its length)",
        drift,
        rebuild_error / path
    );
    assert!(path > 3.0, "the capture walks metres, got {path}");
    assert!(drift <= 0.01);
    assert!(rebuild_error <= 1e-4 * path);
}

/// The example state machine (examples/layers/knight_locomotion.json) on the Knight's clips:
/// speed ramps from 0 to 4.5 m/s and back; weights always sum to 1 and follow the blend space.
#[test]
fn knight_locomotion_state_machine() {
    let Some(knight) = asset("gltf/KayKit_Knight.glb", 1.0) else {
        return;
    };
    let path = common::project_root().join("examples/layers/knight_locomotion.json");
    let mut m = StateMachine::load(&path, &knight.clips).unwrap();
    let clip = |name: &str| knight.clips.iter().position(|c| c.name == name).unwrap();
    let (idle, walk, run) = (clip("Idle"), clip("Walking_A"), clip("Running_A"));
    let mut out = Vec::new();
    let rest = knight.skeleton.rest_pose();
    let mut poses = vec![rest.to_vec(); 4];
    let mut blended = rest.to_vec();
    for frame in 0..600 {
        let t = frame as f32 / 60.0;
        let speed = if t < 5.0 {
            0.9 * t
        } else {
            (4.5 - 1.5 * (t - 5.0)).max(0.0)
        };
        m.set("speed", speed).unwrap();
        m.update(1.0 / 60.0);
        m.contributions(&mut out);
        let total: f32 = out.iter().map(|c| c.weight).sum();
        assert!((total - 1.0).abs() < 1e-5, "frame {frame}: {out:?}");
        let weight = |c: usize| {
            out.iter()
                .filter(|x| x.clip == c)
                .map(|x| x.weight)
                .sum::<f32>()
        };
        if (1.0..5.0).contains(&t) {
            // Past the first transition: the 1D blend space's closed form.
            let expect_walk = if speed <= 1.5 {
                speed / 1.5
            } else {
                1.0 - (speed - 1.5) / 3.0
            };
            assert!(
                (weight(walk) - expect_walk).abs() < 0.02,
                "t {t} speed {speed}: {out:?}"
            );
            assert!(speed < 1.5 || (weight(run) - (speed - 1.5) / 3.0).abs() < 0.02);
        }
        for (c, p) in out.iter().zip(poses.iter_mut()) {
            p.copy_from_slice(rest);
            let clip = &knight.clips[c.clip];
            clip.sample(c.time, &mut SamplingCache::new(clip), p)
                .unwrap();
        }
        let layers: Vec<Layer> = out
            .iter()
            .zip(&poses)
            .map(|(c, p)| Layer::new(p, c.weight))
            .collect();
        blend(rest, &layers, DEFAULT_THRESHOLD, &mut blended).unwrap();
        assert!(blended.iter().all(|t| t.is_finite()));
    }
    assert_eq!(m.state(), "idle");
    assert!(weight_of(&out, idle) > 0.99);
}

fn weight_of(out: &[rigkit::anim::Contribution], clip: usize) -> f32 {
    out.iter()
        .filter(|x| x.clip == clip)
        .map(|x| x.weight)
        .sum()
}

/// An upper-body layer over a walk: Cheer masked to the spine and below it, over Walking_A.
/// Outside the mask the result is the walk, inside it the cheer, in model space too (the legs'
/// world positions are the walk's, because the hips are outside the mask).
#[test]
fn masked_upper_body_layer_over_a_walk() {
    let Some(knight) = asset("gltf/KayKit_Knight.glb", 1.0) else {
        return;
    };
    let s = &knight.skeleton;
    let mask = JointMask::subtree(s, "spine").unwrap();
    let (walk, cheer) = (
        knight.clip("Walking_A").unwrap(),
        knight.clip("Cheer").unwrap(),
    );
    let rest = s.rest_pose();
    let (foot, hand) = (s.find("foot.l").unwrap(), s.find("hand.r").unwrap());
    let (mut m_walk, mut m_cheer, mut m_out) = (
        vec![Affine3A::IDENTITY; s.len()],
        vec![Affine3A::IDENTITY; s.len()],
        vec![Affine3A::IDENTITY; s.len()],
    );
    for k in 0..20 {
        let t = k as f32 * 0.05;
        let (w, c) = (
            walk.sample_pose(rest, t).unwrap(),
            cheer.sample_pose(rest, t).unwrap(),
        );
        // The walk where the mask is 0, the cheer where it is 1.
        let mut layered = rest.to_vec();
        blend(
            rest,
            &[
                Layer::masked(&w, 1.0, mask.inverted().weights()),
                Layer::masked(&c, 1.0, mask.weights()),
            ],
            DEFAULT_THRESHOLD,
            &mut layered,
        )
        .unwrap();
        for j in 0..s.len() {
            let expect = if mask.weights()[j] > 0.0 { c[j] } else { w[j] };
            assert!(
                layered[j].translation.abs_diff_eq(expect.translation, 1e-6)
                    && layered[j].rotation.dot(expect.rotation).abs() > 1.0 - 1e-6,
                "joint {}",
                s.name(j)
            );
        }
        local_to_model(s, &w, &mut m_walk).unwrap();
        local_to_model(s, &c, &mut m_cheer).unwrap();
        local_to_model(s, &layered, &mut m_out).unwrap();
        assert!(m_out[foot]
            .translation
            .abs_diff_eq(m_walk[foot].translation, 1e-5));
        // The hand follows the cheer's arm from the walking hips: same position relative to the hips.
        let hips = s.find("hips").unwrap();
        let rel = |m: &[Affine3A]| m[hips].inverse().transform_point3a(m[hand].translation);
        assert!(rel(&m_out).abs_diff_eq(rel(&m_cheer), 1e-4));
    }
}

/// Root motion blends with the clips: crossfading from a 1 m/s walk to a 3 m/s run over 1 s
/// (linear weight, no sync), blending each frame's deltas by the crossfade weight, covers
/// ∫₀¹ (1 + 2t) dt = 2 m.
#[test]
fn root_motion_blends_with_the_crossfade() {
    let straight = |speed: f32, duration: f32| {
        let times: Vec<f32> = (0..=30).map(|k| k as f32 * duration / 30.0).collect();
        let values = times
            .iter()
            .map(|&t| glam::Vec3::new(0.0, 1.0, speed * t))
            .collect();
        let track = rigkit::anim::Track::new(0, rigkit::anim::Interpolation::Linear, times, values)
            .unwrap();
        Clip::new("straight", 1, vec![track], vec![], vec![]).unwrap()
    };
    let (walk, run) = (straight(1.0, 1.1), straight(3.0, 0.7));
    let rest = [Transform::IDENTITY];
    let (_, walk_motion) = RootMotion::extract(&walk, &rest, 0, 30.0).unwrap();
    let (_, run_motion) = RootMotion::extract(&run, &rest, 0, 30.0).unwrap();
    let options = CrossfadeOptions {
        duration: 1.0,
        sync: false,
        warp: false,
        easing: Easing::Linear,
    };
    let mut x = Crossfade::new(
        PhaseMap::normalized(&walk),
        0.3,
        PhaseMap::normalized(&run),
        options,
    )
    .unwrap();
    let mut mover = Planar::IDENTITY;
    let steps = 600;
    for _ in 0..steps {
        let (a0, b0) = x.clocks();
        let w = x.weight();
        x.advance(1.0 / steps as f32);
        let (a1, b1) = x.clocks();
        let w = 0.5 * (w + x.weight());
        let delta = Planar::blend(&[
            (walk_motion.delta(a0, a1), 1.0 - w),
            (run_motion.delta(b0, b1), w),
        ]);
        mover = mover.then(&delta);
    }
    assert!(
        (mover.position.y - 2.0).abs() < 1e-3 && mover.position.x.abs() < 1e-6,
        "{mover:?}"
    );
}
