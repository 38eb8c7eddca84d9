//! Retargeting: a clip of one character played by another.
//!
//! [`retarget`] runs five steps, one function each:
//! 1. **Joint map** ([`map`]): only deforming joints take part (skin joints with weight, bones
//!    that carry rigid mesh nodes, and the joints between them); each skeleton's joints get
//!    humanoid roles by name ([`names`]), then by structure; roles pair up, then deforming
//!    joints of equal names, then a user's [`JointMap`].
//! 2. **Rest alignment** (`align`): rotations move as world-space deltas from each
//!    skeleton's rest, `R_t = (R_s R_s0⁻¹) A R_t0`, where `A` turns the target's rest bone onto
//!    the source's rest bone (a facing rotation from the hip frames, then the shortest arc per
//!    bone; joints without a role take their nearest mapped ancestor's). T-pose against A-pose
//!    and different bone axes therefore do not matter.
//! 3. **Sampling** (`sample_source`): the source clip is sampled once, at the union of its
//!    key times: world rotations of the mapped joints, the root's world position, ankle heights,
//!    and the local translations and scales that are carried over.
//! 4. **Transfer** (`transfer_frame`): per key time, target rotations from step 2; the root's
//!    world position is the source's with heights measured from each character's standing
//!    ankles and everything scaled by the leg-length ratio; joints of equal rest proportions also take the
//!    source's local translation and scale, so a character onto itself is the identity.
//! 5. **Feet** (`plant_feet`): each ankle's goal is the source's height above its standing
//!    height (scaled). The hips first move vertically by the contact-weighted mean of the
//!    ankles' errors, so the support foot lands on its goal with its leg as transferred; then
//!    two-bone IK takes up only what remains on feet near the floor (beyond 1% of the leg's
//!    length, never leaving an ankle below the floor), each leg bone turning at most 4° from
//!    the transferred direction. Where that is not enough (legs of other proportions than the
//!    source's, whose two ankles end up at different heights in double support), the hips
//!    move instead to the height where the feet miss their goals least, and each leg's two
//!    bones tilt in their vertical planes by up to 4.9° (the least turn for a height change).
//!    Swinging feet keep the source's leg directions. When it cannot run,
//!    [`Retargeted::foot_ik`] says why.
//!
//! [`check`] then refuses results that are not a standing biped (see `rigkit retarget`).
//! Unmapped target joints keep their rest pose.

pub mod check;
pub mod map;
pub mod names;

use std::collections::HashMap;

use glam::{Affine3A, Mat3, Quat, Vec3};

pub use map::{auto_map, deforming_joints, map_json, roles, JointMap, Pair, Role, Side};

use crate::anim::{Clip, Interpolation, SamplingCache, Track};
use crate::error::{Error, Result};
use crate::io::Asset;
use crate::pose::{local_to_model, rest_model_pose};
use crate::skeleton::Skeleton;
use crate::Transform;

/// A skeleton as retargeting sees it: which joints may be mapped, and where its ground is.
#[derive(Clone, Debug)]
pub struct Rig<'a> {
    /// The joints.
    pub skeleton: &'a Skeleton,
    /// Per joint: may be mapped ([`deforming_joints`]).
    pub candidates: Vec<bool>,
    /// Height (model y) of the floor the character stands on.
    pub ground: f32,
    /// Per joint: its height when standing (the rest pose for characters with meshes; the
    /// lowest height over the first clip for skeleton-only files such as BVH, whose rest pose
    /// need not stand on anything).
    pub standing: Vec<f32>,
    /// The ground was measured under meshes (else under joints).
    pub ground_from_meshes: bool,
}

impl<'a> Rig<'a> {
    /// A skeleton alone: every joint may be mapped, standing as in its rest pose.
    pub fn new(skeleton: &'a Skeleton) -> Rig<'a> {
        let rest = rest_model_pose(skeleton);
        let standing: Vec<f32> = rest.iter().map(|m| m.translation.y).collect();
        Rig {
            skeleton,
            candidates: vec![true; skeleton.len()],
            ground: standing
                .iter()
                .copied()
                .fold(f32::INFINITY, f32::min)
                .min(0.0),
            standing,
            ground_from_meshes: false,
        }
    }

    /// A loaded file: deforming joints as candidates; the ground under the rest-pose meshes, or
    /// for files without meshes the lowest joint over the first clip.
    pub fn of_asset(asset: &'a Asset) -> Result<Rig<'a>> {
        let sk = &asset.skeleton;
        let mut rig = Rig::new(sk);
        rig.candidates = deforming_joints(asset);
        let rest = rest_model_pose(sk);
        if !asset.meshes.is_empty() {
            let mut low = f32::INFINITY;
            for s in asset.skin_meshes(sk.rest_pose(), crate::skin::Method::Linear)? {
                for p in &s.positions {
                    low = low.min(p.y);
                }
            }
            for m in asset.meshes.iter().filter(|m| m.skin.is_none()) {
                for p in &m.positions {
                    low = low.min(rest[m.node].transform_point3(*p).y);
                }
            }
            if low.is_finite() {
                rig.ground = low;
                rig.ground_from_meshes = true;
            }
        } else if let Some(clip) = asset.clips.first() {
            let times = key_times(clip);
            let mut pose = sk.rest_pose().to_vec();
            let mut world = vec![Affine3A::IDENTITY; sk.len()];
            let mut cache = SamplingCache::new(clip);
            let mut low = vec![f32::INFINITY; sk.len()];
            for &t in &times {
                clip.sample(t, &mut cache, &mut pose)?;
                local_to_model(sk, &pose, &mut world)?;
                for (l, m) in low.iter_mut().zip(&world) {
                    *l = l.min(m.translation.y);
                }
            }
            if !times.is_empty() {
                rig.ground = low.iter().copied().fold(f32::INFINITY, f32::min);
                rig.standing = low;
            }
        }
        Ok(rig)
    }

    /// Rest-pose height of the candidate joints (their y extent), for tolerances.
    pub fn height(&self) -> f32 {
        let rest = rest_model_pose(self.skeleton);
        let (lo, hi) = rest
            .iter()
            .zip(&self.candidates)
            .filter(|(_, &c)| c)
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), (m, _)| {
                (a.min(m.translation.y), b.max(m.translation.y))
            });
        (hi - lo).max(1e-6)
    }
}

/// What happens to the root (hips) translation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RootTranslation {
    /// The source path times the leg-length ratio (`scale` overrides the ratio).
    Scaled,
    /// The source path as it is (source already in target units), grounds still aligned.
    Full,
    /// Hips stay at their rest translation; only rotations move.
    RotationOnly,
}

/// How to retarget.
#[derive(Clone, Debug)]
pub struct Options {
    /// What the root translation does.
    pub root: RootTranslation,
    /// Factor from source units to target units; `None`: target leg length / source leg length.
    pub scale: Option<f32>,
    /// Foot clean-up: two-bone IK on each leg puts the ankle at the source's height above the
    /// floor (scaled), keeping the foot's orientation; legs of different proportions otherwise
    /// float or sink when the knees bend.
    pub foot_ik: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            root: RootTranslation::Scaled,
            scale: None,
            foot_ik: true,
        }
    }
}

/// A retargeted clip and how it was made.
#[derive(Clone, Debug)]
pub struct Retargeted {
    /// Over the target skeleton; one key per source key time, linear.
    pub clip: Clip,
    /// The joints paired.
    pub pairs: Vec<Pair>,
    /// Source → target units factor applied to the root path.
    pub scale: f32,
    /// Added to the scaled root height: target standing ankle height − scale × the source's
    /// (grounds where there are no feet).
    pub lift: f32,
    /// Target candidate joint names that kept their rest pose.
    pub unmapped: Vec<String>,
    /// What the foot clean-up did, or why it did not run.
    pub foot_ik: String,
}

impl Retargeted {
    /// A human-readable account: pairs, scale, unmapped joints, foot IK (as JSON).
    pub fn report(&self, source: &Skeleton, target: &Skeleton) -> serde_json::Value {
        let pairs: Vec<serde_json::Value> = self
            .pairs
            .iter()
            .map(|p| serde_json::json!({"role": p.role.map(Role::name), "source": source.name(p.source), "target": target.name(p.target)}))
            .collect();
        serde_json::json!({
            "scale": self.scale,
            "lift": self.lift,
            "foot_ik": self.foot_ik,
            "mapped": pairs,
            "unmapped_target_joints": self.unmapped,
        })
    }
}

pub(crate) fn rotation_of(m: &Affine3A) -> Quat {
    let m3 = Mat3::from(m.matrix3);
    let (x, y, z) = (
        m3.x_axis.normalize_or_zero(),
        m3.y_axis.normalize_or_zero(),
        m3.z_axis.normalize_or_zero(),
    );
    Quat::from_mat3(&Mat3::from_cols(x, y, z)).normalize()
}

fn pos(m: &Affine3A) -> Vec3 {
    m.translation.into()
}

/// Leg length (upper leg → lower leg → foot at rest), averaged over the sides found.
fn leg_length(roles: &HashMap<Role, usize>, rest: &[Affine3A]) -> Option<f32> {
    let mut sum = 0.0;
    let mut sides = 0;
    for s in [Side::Left, Side::Right] {
        if let (Some(&a), Some(&b), Some(&c)) = (
            roles.get(&Role::UpperLeg(s)),
            roles.get(&Role::LowerLeg(s)),
            roles.get(&Role::Foot(s)),
        ) {
            sum += pos(&rest[a]).distance(pos(&rest[b])) + pos(&rest[b]).distance(pos(&rest[c]));
            sides += 1;
        }
    }
    (sides > 0 && sum > 0.0).then(|| sum / sides as f32)
}

/// A right-handed frame from the hips: x from the right thigh to the left, y up the spine.
fn hip_frame(roles: &HashMap<Role, usize>, rest: &[Affine3A]) -> Option<Mat3> {
    let p = |r: Role| roles.get(&r).map(|&j| pos(&rest[j]));
    let x = (p(Role::UpperLeg(Side::Left))? - p(Role::UpperLeg(Side::Right))?).normalize_or_zero();
    let up = p(Role::Chest).or(p(Role::Spine)).or(p(Role::Head))? - p(Role::Hips)?;
    let z = x.cross(up).normalize_or_zero();
    let y = z.cross(x);
    (x != Vec3::ZERO && z != Vec3::ZERO).then(|| Mat3::from_cols(x, y, z))
}

/// Key times of all tracks, sorted and without repeats. Tracks usually share one time
/// vector (a BVH's every channel, a glTF sampler's): those are merged once, not per track.
fn key_times(clip: &Clip) -> Vec<f32> {
    let mut distinct: Vec<&[f32]> = Vec::new();
    let all = clip
        .translations()
        .iter()
        .map(|k| &k.times[..])
        .chain(clip.rotations().iter().map(|k| &k.times[..]))
        .chain(clip.scales().iter().map(|k| &k.times[..]));
    for times in all {
        if !distinct.contains(&times) {
            distinct.push(times);
        }
    }
    let mut t: Vec<f32> = distinct.concat();
    if distinct.len() > 1 || !t.windows(2).all(|w| w[0] < w[1]) {
        t.sort_by(f32::total_cmp);
        t.dedup();
    }
    t
}

/// One mapped joint after step 2.
#[derive(Clone, Copy, Debug)]
struct Aligned {
    source: usize,
    target: usize,
    /// `A` of the module docs.
    align: Quat,
    /// The source animates this joint's translation (scale) and the rest proportions agree:
    /// carry it over.
    translation: bool,
    scale: bool,
    /// The source joint's rest translation (carried translations move by the difference).
    source_rest_translation: Vec3,
}

/// One leg for step 5.
struct Leg {
    chain: crate::ik::Chain,
    foot: usize,
    /// Index of the source ankle in [`SourceFrames::ankles`].
    source_foot: usize,
    /// Target ankle standing height, source ankle standing height.
    standing_t: f32,
    standing_s: f32,
    /// Straight-leg reach, slightly short of full so the knee keeps a bend (unless the
    /// transfer left the leg straighter).
    reach: f32,
}

/// Everything steps 1 and 2 decide before any frame.
struct Plan {
    pairs: Vec<Pair>,
    aligned: Vec<Aligned>,
    /// Position in `aligned` per target joint (`usize::MAX`: unmapped).
    index: Vec<usize>,
    /// (source, target) joint whose world position carries the root translation.
    root: Option<(usize, usize)>,
    scale: f32,
    lift: f32,
    legs: Vec<Leg>,
    foot_ik: String,
}

/// Step 3's output: per key time, what the transfer needs from the source.
struct SourceFrames {
    times: Vec<f32>,
    /// `aligned.len()` world rotations per frame.
    rotations: Vec<Quat>,
    /// `aligned.len()` local translations and scales per frame (only carried ones are read).
    translations: Vec<Vec3>,
    scales: Vec<Vec3>,
    /// Root world position per frame.
    root: Vec<Vec3>,
    /// Source ankle heights per frame, one per leg.
    ankles: Vec<f32>,
}

/// Retargets `clip` (over `source`) onto `target`: the five steps of the module docs.
pub fn retarget(
    source: &Rig,
    clip: &Clip,
    target: &Rig,
    map: &JointMap,
    options: &Options,
) -> Result<Retargeted> {
    clip.check_joint_count(source.skeleton.len())?;
    let mut plan = align(source, clip, target, map, options)?;
    let frames = sample_source(source, clip, &plan)?;
    let n = frames.times.len();
    let k = plan.aligned.len();
    let mut rot_keys: Vec<Vec<Quat>> = vec![Vec::with_capacity(n); k];
    let mut tr_keys: Vec<Vec<Vec3>> = vec![Vec::new(); k];
    let mut sc_keys: Vec<Vec<Vec3>> = vec![Vec::new(); k];
    let mut root_keys = Vec::with_capacity(n);
    let ts = target.skeleton;
    let mut local = ts.rest_pose().to_vec();
    let mut world = vec![Affine3A::IDENTITY; ts.len()];
    let mut world_rot = vec![Quat::IDENTITY; ts.len()];
    let rest_rot_t: Vec<Quat> = rest_model_pose(ts).iter().map(rotation_of).collect();
    let rest_rot_s: Vec<Quat> = rest_model_pose(source.skeleton)
        .iter()
        .map(rotation_of)
        .collect();
    // No soft reach: it would bend a leg the transfer left straight even at its own length;
    // `plant_feet` keeps goals within reach and limits how far the bones turn instead.
    let settings = crate::ik::Settings::default();
    for f in 0..n {
        transfer_frame(
            target,
            &plan,
            &frames,
            f,
            (&rest_rot_s, &rest_rot_t),
            options,
            (&mut local, &mut world, &mut world_rot),
        )?;
        plant_feet(
            target, &mut plan, &frames, f, &settings, &mut local, &mut world,
        )?;
        for (a, ((r, t), s)) in plan
            .aligned
            .iter()
            .zip(rot_keys.iter_mut().zip(&mut tr_keys).zip(&mut sc_keys))
        {
            let mut q = local[a.target].rotation;
            // Keep consecutive keys in one hemisphere so that linear keys never take the long way.
            if r.last().is_some_and(|p: &Quat| p.dot(q) < 0.0) {
                q = -q;
            }
            r.push(q);
            if a.translation && Some(a.target) != plan.root.map(|r| r.1) {
                t.push(local[a.target].translation);
            }
            if a.scale {
                s.push(local[a.target].scale);
            }
        }
        if let Some((_, h)) = plan.root {
            root_keys.push(local[h].translation);
        }
    }
    let times = frames.times;
    let lin = Interpolation::Linear;
    let mut rotations = Vec::with_capacity(k);
    let mut translations = Vec::new();
    let mut scales = Vec::new();
    for (a, ((r, t), s)) in plan
        .aligned
        .iter()
        .zip(rot_keys.into_iter().zip(tr_keys).zip(sc_keys))
    {
        let j = a.target as u32;
        if !r.is_empty() {
            rotations.push(Track::new(j, lin, times.clone(), r)?);
        }
        if !t.is_empty() {
            translations.push(Track::new(j, lin, times.clone(), t)?);
        }
        if !s.is_empty() {
            scales.push(Track::new(j, lin, times.clone(), s)?);
        }
    }
    if let (Some((_, h)), false) = (plan.root, root_keys.is_empty()) {
        translations.push(Track::new(h as u32, lin, times.clone(), root_keys)?);
    }
    let clip = Clip::new(clip.name.clone(), ts.len(), translations, rotations, scales)?;
    let unmapped = (0..ts.len())
        .filter(|&j| plan.index[j] == usize::MAX && target.candidates[j])
        .map(|j| ts.name(j).to_string())
        .collect();
    Ok(Retargeted {
        clip,
        pairs: plan.pairs,
        scale: plan.scale,
        lift: plan.lift,
        unmapped,
        foot_ik: plan.foot_ik,
    })
}

/// Steps 1 and 2: the pairs, the scale, the alignment of each pair, the legs.
fn align(
    source: &Rig,
    clip: &Clip,
    target: &Rig,
    map: &JointMap,
    options: &Options,
) -> Result<Plan> {
    let (ss, ts) = (source.skeleton, target.skeleton);
    let pairs = auto_map(ss, &source.candidates, ts, &target.candidates, map)?;
    if pairs.is_empty() {
        return Err(Error::invalid(
            "retarget",
            "no joint of the target maps to the source (give a joint map with --map)",
        ));
    }
    let (rs, rt) = (roles(ss, &source.candidates), roles(ts, &target.candidates));
    let (rest_s, rest_t) = (rest_model_pose(ss), rest_model_pose(ts));
    let scale = match (options.root, options.scale) {
        (_, Some(s)) if s.is_finite() && s > 0.0 => s,
        (_, Some(s)) => {
            return Err(Error::invalid(
                "--scale",
                format!("{s} is not a positive number"),
            ))
        }
        (RootTranslation::Full, None) => 1.0,
        (_, None) => match (leg_length(&rt, &rest_t), leg_length(&rs, &rest_s)) {
            (Some(a), Some(b)) => a / b,
            // Without legs, the heights of the deforming joints give the ratio.
            _ => target.height() / source.height(),
        },
    };
    // Facing: the rotation taking the target's hip frame onto the source's.
    let facing = match (hip_frame(&rs, &rest_s), hip_frame(&rt, &rest_t)) {
        (Some(fs), Some(ft)) => Quat::from_mat3(&(fs * ft.transpose())).normalize(),
        _ => Quat::IDENTITY,
    };
    let role_of_target: HashMap<usize, Role> = rt.iter().map(|(r, j)| (*j, *r)).collect();
    let mut memo: HashMap<Role, Quat> = HashMap::new();
    let mut by_target: Vec<Option<Quat>> = vec![None; ts.len()];
    let mut index = vec![usize::MAX; ts.len()];
    let mut aligned = Vec::with_capacity(pairs.len());
    for p in &pairs {
        let role = p
            .role
            .or_else(|| role_of_target.get(&p.target).copied())
            .filter(|r| rs.get(r) == Some(&p.source));
        let a = match role {
            Some(r) => alignment(r, &rs, &rt, &rest_s, &rest_t, facing, &mut memo),
            None => {
                // The nearest mapped ancestor's alignment.
                let mut x = ts.parent(p.target);
                loop {
                    match x {
                        Some(j) => match by_target[j] {
                            Some(a) => break a,
                            None => x = ts.parent(j),
                        },
                        None => break facing,
                    }
                }
            }
        };
        by_target[p.target] = Some(a);
        let (rs0, rt0) = (&ss.rest_pose()[p.source], &ts.rest_pose()[p.target]);
        let close = |a: Vec3, b: Vec3| (a - b).length() <= 1e-4 * b.length().max(1e-3 * scale);
        let translation = clip
            .translations()
            .iter()
            .any(|t| t.joint as usize == p.source)
            && close(rs0.translation * scale, rt0.translation);
        let scale_track = clip.scales().iter().any(|t| t.joint as usize == p.source)
            && close(rs0.scale, rt0.scale);
        index[p.target] = aligned.len();
        aligned.push(Aligned {
            source: p.source,
            target: p.target,
            align: a,
            translation,
            scale: scale_track,
            source_rest_translation: rs0.translation,
        });
    }
    // The root: the hips if mapped, else the shallowest mapped target joint.
    let depth = |j: usize| std::iter::successors(Some(j), |&x| ts.parent(x)).count();
    let root = rt
        .get(&Role::Hips)
        .and_then(|&h| pairs.iter().find(|p| p.target == h))
        .or_else(|| pairs.iter().min_by_key(|p| (depth(p.target), p.target)))
        .map(|p| (p.source, p.target));
    // The standing ankles map onto each other (a BVH's ankle onto a character's ankle, not
    // onto its soles, whatever each mesh has under its feet); without feet, the grounds.
    let feet_ground = |rig: &Rig, r: &HashMap<Role, usize>| {
        [Side::Left, Side::Right]
            .iter()
            .filter_map(|&s| r.get(&Role::Foot(s)).map(|&j| rig.standing[j]))
            .reduce(f32::min)
    };
    let lift = match (feet_ground(source, &rs), feet_ground(target, &rt)) {
        (Some(gs), Some(gt)) => gt - scale * gs,
        _ => target.ground - scale * source.ground,
    };
    let (legs, foot_ik) = legs(source, target, &rs, &rt, &rest_t, &index, options);
    Ok(Plan {
        pairs,
        aligned,
        index,
        root,
        scale,
        lift,
        legs,
        foot_ik,
    })
}

/// The legs step 5 can solve, and what it will do (or why not).
fn legs(
    source: &Rig,
    target: &Rig,
    rs: &HashMap<Role, usize>,
    rt: &HashMap<Role, usize>,
    rest_t: &[Affine3A],
    index: &[usize],
    options: &Options,
) -> (Vec<Leg>, String) {
    if !options.foot_ik {
        return (Vec::new(), "off (asked)".into());
    }
    if options.root == RootTranslation::RotationOnly {
        return (
            Vec::new(),
            "skipped: the root keeps its rest translation".into(),
        );
    }
    let mut legs = Vec::new();
    let mut why = Vec::new();
    for side in [Side::Left, Side::Right] {
        let name = if side == Side::Left { "left" } else { "right" };
        let (Some(&up), Some(&foot), Some(&src)) = (
            rt.get(&Role::UpperLeg(side)),
            rt.get(&Role::Foot(side)),
            rs.get(&Role::Foot(side)),
        ) else {
            why.push(format!(
                "{name} leg: upper leg or foot not found on both skeletons"
            ));
            continue;
        };
        if index[foot] == usize::MAX || index[up] == usize::MAX {
            why.push(format!("{name} leg: not mapped"));
            continue;
        }
        match crate::ik::Chain::new(target.skeleton, up, foot) {
            Ok(chain) if chain.len() == 3 => {
                let j = chain.joints();
                let reach = pos(&rest_t[j[0]]).distance(pos(&rest_t[j[1]]))
                    + pos(&rest_t[j[1]]).distance(pos(&rest_t[foot]));
                legs.push(Leg {
                    source_foot: src,
                    standing_t: target.standing[foot],
                    standing_s: source.standing[src],
                    reach: 0.995 * reach,
                    chain,
                    foot,
                });
            }
            Ok(chain) => why.push(format!(
                "{name} leg: {} joints from upper leg to foot (two-bone IK needs 3)",
                chain.len()
            )),
            Err(e) => why.push(format!("{name} leg: {e}")),
        }
    }
    let done = match legs.len() {
        2 => "both legs".to_string(),
        1 => "one leg".to_string(),
        _ => "skipped".to_string(),
    };
    if why.is_empty() {
        (legs, done)
    } else {
        (legs, format!("{done}; {}", why.join("; ")))
    }
}

/// Step 3: samples the source once at its key times.
fn sample_source(source: &Rig, clip: &Clip, plan: &Plan) -> Result<SourceFrames> {
    let ss = source.skeleton;
    let times = key_times(clip);
    let n = times.len();
    let k = plan.aligned.len();
    let mut out = SourceFrames {
        rotations: Vec::with_capacity(n * k),
        translations: Vec::with_capacity(n * k),
        scales: Vec::with_capacity(n * k),
        root: Vec::with_capacity(n),
        ankles: Vec::with_capacity(n * plan.legs.len()),
        times: Vec::new(),
    };
    let mut pose = ss.rest_pose().to_vec();
    let mut world = vec![Affine3A::IDENTITY; ss.len()];
    let mut cache = SamplingCache::new(clip);
    for &t in &times {
        clip.sample(t, &mut cache, &mut pose)?;
        local_to_model(ss, &pose, &mut world)?;
        for a in &plan.aligned {
            out.rotations.push(rotation_of(&world[a.source]));
            out.translations.push(pose[a.source].translation);
            out.scales.push(pose[a.source].scale);
        }
        out.root
            .push(plan.root.map_or(Vec3::ZERO, |(s, _)| pos(&world[s])));
        for leg in &plan.legs {
            out.ankles.push(world[leg.source_foot].translation.y);
        }
    }
    out.times = times;
    Ok(out)
}

/// Step 4 for frame `f`: rotations, carried translations and scales, the root's position.
fn transfer_frame(
    target: &Rig,
    plan: &Plan,
    frames: &SourceFrames,
    f: usize,
    (rest_rot_s, rest_rot_t): (&[Quat], &[Quat]),
    options: &Options,
    (local, world, world_rot): (&mut [Transform], &mut [Affine3A], &mut [Quat]),
) -> Result<()> {
    let ts = target.skeleton;
    let k = plan.aligned.len();
    let src_rot = &frames.rotations[f * k..(f + 1) * k];
    for j in 0..ts.len() {
        let parent_rot = ts.parent(j).map_or(Quat::IDENTITY, |p| world_rot[p]);
        let i = plan.index[j];
        if i == usize::MAX {
            world_rot[j] = (parent_rot * ts.rest_pose()[j].rotation).normalize();
            continue;
        }
        let a = &plan.aligned[i];
        let delta = src_rot[i] * rest_rot_s[a.source].conjugate();
        world_rot[j] = (delta * a.align * rest_rot_t[j]).normalize();
        local[j].rotation = (parent_rot.conjugate() * world_rot[j]).normalize();
        if a.translation {
            let rest = ts.rest_pose()[j].translation;
            let moved = frames.translations[f * k + i] - a.source_rest_translation;
            local[j].translation = rest + plan.scale * moved;
        }
        if a.scale {
            local[j].scale = frames.scales[f * k + i];
        }
    }
    if let Some((_, h)) = plan.root {
        let translation = match options.root {
            RootTranslation::RotationOnly => ts.rest_pose()[h].translation,
            _ => {
                let p = frames.root[f];
                let wanted = Vec3::new(
                    p.x * plan.scale,
                    p.y * plan.scale + plan.lift,
                    p.z * plan.scale,
                );
                match ts.parent(h) {
                    None => wanted,
                    Some(parent) => {
                        local_to_model(ts, local, world)?;
                        world[parent].inverse().transform_point3(wanted)
                    }
                }
            }
        };
        local[h].translation = translation;
    }
    Ok(())
}

/// Largest turn of a leg bone by the foot clean-up (4°, radians): the issue asks for 5° from
/// the source's direction, and the transfer itself is within 0.03°.
const TURN_BUDGET: f32 = 4.0 * std::f32::consts::PI / 180.0;

/// The most a leg bone may turn where the hips cannot bring the feet within [`TURN_BUDGET`]
/// (4.9°, radians; the limit is 5° from the source's direction, and the transfer
/// itself is within 0.03°).
const TURN_LIMIT: f32 = 4.9 * std::f32::consts::PI / 180.0;

/// How far (in leg lengths) either way the hips may move from the support offset where the
/// feet cannot reach within [`TURN_BUDGET`].
const SEARCH_SPAN: f32 = 0.1;

/// Golden-section steps of that search (the interval shrinks to 0.618²⁰ ≈ 7e-5 of its span).
const SEARCH_STEPS: usize = 20;

/// The largest turn (radians) of a leg's two bones, `[upper leg, knee, ankle]` at `p`, when
/// two-bone IK puts the ankle at height `aim` after the hips move up by `drop`, as
/// `ik::two_bone` solves it without a pole (the knee bends about its current axis, then the leg
/// turns onto the goal), without building the pose.
fn leg_turn(p: [Vec3; 3], drop: f32, aim: f32) -> f32 {
    let [u, k, a] = p;
    let (v1, v2) = (u - k, a - k);
    let (la, lb) = (v1.length(), v2.length());
    if la < 1e-9 || lb < 1e-9 {
        return 0.0;
    }
    let goal = Vec3::new(a.x - u.x, aim - u.y - drop, a.z - u.z);
    let d = goal.length().clamp((la - lb).abs(), la + lb);
    let now = (v1.dot(v2) / (la * lb)).clamp(-1.0, 1.0).acos();
    let wanted = ((la * la + lb * lb - d * d) / (2.0 * la * lb))
        .clamp(-1.0, 1.0)
        .acos();
    let axis = v1
        .cross(v2)
        .try_normalize()
        .unwrap_or_else(|| v1.any_orthonormal_vector());
    let bent = Quat::from_axis_angle(axis, wanted - now) * v2;
    let (Some(end), Some(dir)) = ((k + bent - u).try_normalize(), goal.try_normalize()) else {
        return 0.0;
    };
    let arc = Quat::from_rotation_arc(end, dir);
    (-v1)
        .angle_between(arc * -v1)
        .max(v2.angle_between(arc * bent))
}

/// A leg, `[upper leg, knee, ankle]` at `p`, with the hips moved up by `drop` and its two
/// bones each tilted by the same angle (at most `limit`) in its own vertical plane, away from
/// straight down (the ankle rises) or toward it (it drops), so that the ankle comes to height
/// `aim`: the angle, and the height reached. Each bone turns by exactly the angle, the least
/// any pair of bone turns can be for that height change (closed form: the leg's height is
/// `A cos α − B sin α`).
fn leg_tilt(p: [Vec3; 3], drop: f32, aim: f32, limit: f32) -> (f32, f32) {
    let [u, k, a] = p;
    let (d1, d2) = (k - u, a - k);
    let top = u.y + drop;
    // Height below the hips as `A cos α − B sin α`: A the current, B its rate.
    let flat = |d: Vec3| Vec3::new(d.x, 0.0, d.z).length();
    let (ca, cb) = (-(d1.y + d2.y), flat(d1) + flat(d2));
    let r = ca.hypot(cb);
    if r < 1e-9 {
        return (0.0, top - ca);
    }
    let phi = cb.atan2(ca);
    let alpha = (((top - aim) / r).clamp(-1.0, 1.0).acos() - phi).clamp(-limit, limit);
    (alpha, top - (ca * alpha.cos() - cb * alpha.sin()))
}

/// The axis that tilts `bone` away from straight down (`other`, the leg's other bone, picks
/// the plane of a bone that points straight down).
fn tilt_axis(bone: Vec3, other: Vec3) -> Vec3 {
    Vec3::NEG_Y
        .cross(bone)
        .try_normalize()
        .or_else(|| Vec3::NEG_Y.cross(bone + other).try_normalize())
        .unwrap_or(Vec3::X)
}

/// The minimum of `f` on `[lo, hi]` by golden-section search (`f` taken as unimodal there).
fn golden_min(f: &impl Fn(f32) -> f32, mut lo: f32, mut hi: f32) -> f32 {
    const R: f32 = 0.618_034;
    let (mut x1, mut x2) = (hi - R * (hi - lo), lo + R * (hi - lo));
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..SEARCH_STEPS {
        if f1 <= f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - R * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + R * (hi - lo);
            f2 = f(x2);
        }
    }
    if f1 <= f2 {
        x1
    } else {
        x2
    }
}

/// Height errors below this fraction of the leg's reach are left to the hips, not to the knee
/// (a near-straight knee turns by degrees for millimetres).
const DEAD_ZONE: f32 = 0.01;

/// Step 5 for frame `f`: ankles to the source's height above standing, scaled.
fn plant_feet(
    target: &Rig,
    plan: &mut Plan,
    frames: &SourceFrames,
    f: usize,
    settings: &crate::ik::Settings,
    local: &mut [Transform],
    world: &mut [Affine3A],
) -> Result<()> {
    if plan.legs.is_empty() {
        return Ok(());
    }
    let ts = target.skeleton;
    local_to_model(ts, local, world)?;
    let nl = plan.legs.len();
    // Per leg: goal height, ankle height, contact weight.
    let mut goal = [0.0f32; 2];
    let mut ankle = [0.0f32; 2];
    let mut contact = [0.0f32; 2];
    for (l, leg) in plan.legs.iter().enumerate() {
        let above = plan.scale * (frames.ankles[f * nl + l] - leg.standing_s);
        goal[l] = leg.standing_t + above;
        ankle[l] = pos(&world[leg.foot]).y;
        contact[l] = contact_weight(above, leg.reach);
    }
    let (goal, ankle, contact) = (&goal[..nl], &ankle[..nl], &contact[..nl]);
    // Already there (a character onto itself): nothing to do.
    if plan
        .legs
        .iter()
        .enumerate()
        .all(|(l, leg)| (ankle[l] - goal[l]).abs() <= 1e-5 * leg.reach)
    {
        return Ok(());
    }
    let mut drop = support_offset(goal, ankle, contact);
    // Per leg: the IK's goal height with the hips moved by `drop`.
    let aim_at = |drop: f32| {
        let mut aim = [0.0f32; 2];
        for (l, leg) in plan.legs.iter().enumerate() {
            let moved = ankle[l] + drop;
            let r = goal[l] - moved;
            let shrunk = r.signum() * (r.abs() - DEAD_ZONE * leg.reach).max(0.0);
            // Never below the floor where the goal is not.
            aim[l] = (moved + contact[l] * shrunk).max(goal[l].min(leg.standing_t));
        }
        aim
    };
    let mut aim = aim_at(drop);
    // A goal still beyond the leg's reach (0.995 of the straight leg, or as straight as the
    // transfer left it) lowers the hips until it is within reach.
    let mut extra = 0.0f32;
    for (l, leg) in plan.legs.iter().enumerate() {
        let (u, a) = (pos(&world[leg.chain.joints()[0]]), pos(&world[leg.foot]));
        let reach = leg.reach.max(u.distance(a));
        let u = u + Vec3::Y * drop;
        let g = Vec3::new(a.x, aim[l], a.z);
        let h = Vec3::new(g.x - u.x, 0.0, g.z - u.z).length();
        if u.distance(g) > reach && h < reach {
            extra = extra.min(g.y + (reach * reach - h * h).sqrt() - u.y);
        }
    }
    drop += extra;
    // Where the legs cannot take up what the hips leave within `TURN_BUDGET` (legs of other
    // proportions than the source's, whose two ankles end up at different heights in double
    // support), the hips move instead to where the feet miss their goals least with each leg's
    // bones tilted by up to `TURN_LIMIT` (`leg_tilt`).
    let bones = |l: usize| {
        let j = plan.legs[l].chain.joints();
        [j[0], j[1], plan.legs[l].foot].map(|j| pos(&world[j]))
    };
    let leg_bones = [bones(0), bones(nl - 1)];
    let turn_at = |drop: f32, aim: &[f32; 2]| {
        (0..nl)
            .map(|l| leg_turn(leg_bones[l], drop, aim[l]))
            .fold(0.0f32, f32::max)
    };
    let mut tilt = false;
    if turn_at(drop, &aim) > TURN_BUDGET {
        // The largest miss of a goal with the bones turning at most `TURN_LIMIT` (weighted by
        // the fourth power of the contact weight, so that a foot on the floor comes before one
        // lifting off), or depth below the floor (unweighted), and a little for moving away
        // from the support offset.
        let from = drop;
        let cost = |d: f32| {
            let aim = aim_at(d);
            let miss = (0..nl)
                .map(|l| {
                    let reached = leg_tilt(leg_bones[l], d, aim[l], TURN_LIMIT).1;
                    let below = (goal[l].min(plan.legs[l].standing_t) - reached).max(0.0);
                    (contact[l].powi(4) * (reached - goal[l]).abs()).max(below)
                })
                .fold(0.0f32, f32::max);
            miss + 1e-3 * (d - from).abs()
        };
        let span = SEARCH_SPAN * plan.legs.iter().map(|l| l.reach).fold(0.0f32, f32::max);
        drop = golden_min(&cost, drop - span, drop + span);
        tilt = true;
        aim = aim_at(drop);
    }
    if let (Some((_, h)), true) = (plan.root, drop != 0.0) {
        let lowered = pos(&world[h]) + Vec3::Y * drop;
        local[h].translation = match ts.parent(h) {
            Some(p) => world[p].inverse().transform_point3(lowered),
            None => lowered,
        };
        local_to_model(ts, local, world)?;
    }
    if tilt {
        for (l, leg) in plan.legs.iter().enumerate() {
            let j = leg.chain.joints();
            let j = [j[0], j[1], leg.foot];
            let p = j.map(|j| pos(&world[j]));
            let (alpha, _) = leg_tilt(p, 0.0, aim[l], TURN_LIMIT);
            if alpha == 0.0 {
                continue;
            }
            let q = [
                tilt_axis(p[1] - p[0], p[2] - p[1]),
                tilt_axis(p[2] - p[1], p[1] - p[0]),
            ]
            .map(|axis| Quat::from_axis_angle(axis, alpha));
            let w = j.map(|j| rotation_of(&world[j]));
            // Corrections in each joint's frame: the upper leg turns by q0, the knee by q1
            // (undoing q0), the foot keeps its world rotation (undoing q1).
            let fix = [q[0], q[0].conjugate() * q[1], q[1].conjugate()];
            for ((&j, w), fix) in j.iter().zip(w).zip(fix) {
                local[j].rotation = (local[j].rotation * (w.conjugate() * fix * w)).normalize();
            }
        }
    } else {
        for (l, leg) in plan.legs.iter_mut().enumerate() {
            let a = pos(&world[leg.foot]);
            // A leg already at its goal keeps the transferred rotations.
            if (a.y - aim[l]).abs() <= 1e-5 * leg.reach {
                continue;
            }
            let target =
                crate::ik::Target::pose(Vec3::new(a.x, aim[l], a.z), rotation_of(&world[leg.foot]));
            let j = [leg.chain.joints()[0], leg.chain.joints()[1], leg.foot];
            let saved = j.map(|j| local[j].rotation);
            let two_bone = crate::ik::Solver::TwoBone;
            crate::ik::solve(&mut leg.chain, ts, local, &target, two_bone, settings)?;
            // The bones may turn by at most `TURN_BUDGET` from the transfer (which points them
            // where the source's point): past it the correction is scaled down, the foot then
            // missing its goal by what the rest would have taken.
            let turned = (0..2)
                .map(|b| {
                    let before = pos(&world[j[b + 1]]) - pos(&world[j[b]]);
                    let after = leg.chain.model_position(b + 1) - leg.chain.model_position(b);
                    before.angle_between(after)
                })
                .fold(0.0f32, f32::max);
            if turned > TURN_BUDGET {
                for (&j, r) in j.iter().zip(saved) {
                    local[j].rotation = r;
                }
                let mut scaled = *settings;
                scaled.two_bone.weight = TURN_BUDGET / turned;
                crate::ik::solve(&mut leg.chain, ts, local, &target, two_bone, &scaled)?;
            }
        }
    }
    Ok(())
}

/// How much of its goal a foot `above` its standing height gets, for a leg of `reach`: all of
/// it up to 5% of the leg's length off the floor, none from 10%, smooth between (a swinging
/// leg keeps the source's directions).
fn contact_weight(above: f32, reach: f32) -> f32 {
    let t = ((above / reach - 0.05) / 0.05).clamp(0.0, 1.0);
    1.0 - t * t * (3.0 - 2.0 * t)
}

/// The vertical hip offset: the contact-weighted mean of the legs' errors (`goal − ankle`), so
/// that the hips carry the support foot to its goal with its leg unchanged (both feet share the
/// difference in double support); with no foot in contact, the lowest ankle goes to the lowest
/// goal. Continuous in the heights, so the offset does not jump when the support passes from
/// one foot to the other.
fn support_offset(goal: &[f32], ankle: &[f32], contact: &[f32]) -> f32 {
    let low = goal.iter().copied().fold(f32::INFINITY, f32::min);
    let lowest = ankle.iter().copied().fold(f32::INFINITY, f32::min);
    // The lowest-ankle term, weighted 0.01, takes over smoothly as the contact weights vanish.
    let mut sum = 0.01 * (low - lowest);
    let mut weight = 0.01;
    for ((g, a), c) in goal.iter().zip(ankle).zip(contact) {
        sum += c * (g - a);
        weight += c;
    }
    let d = sum / weight;
    if d.is_finite() {
        d
    } else {
        0.0
    }
}

/// `A` for a target joint of role `r`: facing, then the shortest arc from the target's rest bone
/// to the source's; roles without a bone direction take their parent role's.
fn alignment(
    r: Role,
    rs: &HashMap<Role, usize>,
    rt: &HashMap<Role, usize>,
    rest_s: &[Affine3A],
    rest_t: &[Affine3A],
    facing: Quat,
    memo: &mut HashMap<Role, Quat>,
) -> Quat {
    if let Some(&a) = memo.get(&r) {
        return a;
    }
    let dir = |roles: &HashMap<Role, usize>, rest: &[Affine3A], c: Role| -> Option<Vec3> {
        let d = pos(&rest[*roles.get(&c)?]) - pos(&rest[*roles.get(&r)?]);
        (d.length() > 1e-6).then(|| d.normalize())
    };
    let from_child = r
        .child()
        .and_then(|c| Some((dir(rt, rest_t, c)?, dir(rs, rest_s, c)?)));
    let a = match (r, from_child) {
        (Role::Hips, _) => facing,
        (_, Some((dt, ds))) => Quat::from_rotation_arc(facing * dt, ds) * facing,
        (_, None) => match r.parent() {
            Some(p) => alignment(p, rs, rt, rest_s, rest_t, facing, memo),
            None => facing,
        },
    };
    memo.insert(r, a);
    a
}

/// Retargets `clip` of `motion` onto `character`: the character's asset (meshes, skins,
/// materials) with the retargeted clip as its only animation, and how it was made. Refuses
/// (naming the file and what is missing) a character or motion that is not a biped, unless
/// `map` gives pairs or every deforming joint of the character maps by name.
pub fn retarget_onto(
    motion: &Asset,
    clip: &Clip,
    character: &Asset,
    map: &JointMap,
    options: &Options,
) -> Result<(Asset, Retargeted)> {
    let (source, target) = (Rig::of_asset(motion)?, Rig::of_asset(character)?);
    retarget_rigs((motion, &source), clip, (character, &target), map, options)
}

/// [`retarget_onto`] with the two rigs already built (so that callers can time the
/// retargeting alone).
pub fn retarget_rigs(
    (motion, source): (&Asset, &Rig),
    clip: &Clip,
    (character, target): (&Asset, &Rig),
    map: &JointMap,
    options: &Options,
) -> Result<(Asset, Retargeted)> {
    let result = retarget(source, clip, target, map, options)?;
    if !map.is_given() && !result.unmapped.is_empty() {
        for (asset, rig) in [(character, target), (motion, source)] {
            let missing = check::missing_biped_parts(rig);
            if !missing.is_empty() {
                return Err(Error::format(
                    &asset.source,
                    "skeleton",
                    format!(
                        "not a biped: {} (give a joint map with --map; --print-map writes one to edit)",
                        missing.join(", ")
                    ),
                ));
            }
        }
    }
    let mut out = character.clone();
    out.clips = vec![result.clip.clone()];
    Ok((out, result))
}
