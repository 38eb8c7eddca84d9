//! Retargeting a clip from one skeleton to another.
//!
//! 1. **Joint mapping** ([`auto_map`]): each skeleton's joints get humanoid roles from their
//!    names (CMU/MotionBuilder, 3ds Max Biped, Mixamo, Rigify, KayKit-like game rigs), with the
//!    structure filling in what names leave open (hips = common ancestor of the thighs, chest =
//!    of the upper arms; numbered limb joints such as `leg_joint_L_1` in depth order). A user
//!    map ([`JointMap::overrides`]) replaces or completes it.
//! 2. **Rest-pose alignment**: rotations move as world-space deltas from each skeleton's rest,
//!    `R_t = (R_s R_s0⁻¹) A R_t0`, where `A` turns the target's rest bone onto the source's rest
//!    bone (a facing rotation from the hip frames, then the shortest arc per bone). T-pose
//!    against A-pose and different bone axes therefore do not matter.
//! 3. **Root translation**: the source hips path times the leg-length ratio (or a given scale),
//!    lifted so that the flat-foot ankle heights match; or kept at rest (rotation only).
//!
//! Unmapped target joints keep their rest rotation.

use std::collections::HashMap;

use glam::{Affine3A, Mat3, Quat, Vec3};

use crate::anim::{Clip, Interpolation, SamplingCache, Track};
use crate::error::{Error, Result};
use crate::pose::{local_to_model, rest_model_pose};
use crate::skeleton::Skeleton;

/// Humanoid roles a joint can be mapped by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Role {
    Hips,
    Spine,
    Chest,
    Neck,
    Head,
    Shoulder(Side),
    UpperArm(Side),
    LowerArm(Side),
    Hand(Side),
    UpperLeg(Side),
    LowerLeg(Side),
    Foot(Side),
    Toes(Side),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Side {
    Left,
    Right,
}

impl Role {
    /// The role whose joint gives this one's bone direction (`None`: it inherits its parent's
    /// alignment: hands, toes, head).
    fn child(self) -> Option<Role> {
        use Role::*;
        Some(match self {
            Spine => Chest,
            Chest => Neck,
            Neck => Head,
            Shoulder(s) => UpperArm(s),
            UpperArm(s) => LowerArm(s),
            LowerArm(s) => Hand(s),
            UpperLeg(s) => LowerLeg(s),
            LowerLeg(s) => Foot(s),
            Foot(s) => Toes(s),
            Hips | Head | Hand(_) | Toes(_) => return None,
        })
    }

    fn parent(self) -> Option<Role> {
        use Role::*;
        Some(match self {
            Hips => return None,
            Spine | UpperLeg(_) => Hips,
            Chest => Spine,
            Neck | Shoulder(_) => Chest,
            Head => Neck,
            UpperArm(s) => Shoulder(s),
            LowerArm(s) => UpperArm(s),
            Hand(s) => LowerArm(s),
            LowerLeg(s) => UpperLeg(s),
            Foot(s) => LowerLeg(s),
            Toes(s) => Foot(s),
        })
    }

    pub fn name(self) -> String {
        let side = |s: Side| if s == Side::Left { "left" } else { "right" };
        match self {
            Role::Hips => "hips".into(),
            Role::Spine => "spine".into(),
            Role::Chest => "chest".into(),
            Role::Neck => "neck".into(),
            Role::Head => "head".into(),
            Role::Shoulder(s) => format!("{}_shoulder", side(s)),
            Role::UpperArm(s) => format!("{}_upper_arm", side(s)),
            Role::LowerArm(s) => format!("{}_lower_arm", side(s)),
            Role::Hand(s) => format!("{}_hand", side(s)),
            Role::UpperLeg(s) => format!("{}_upper_leg", side(s)),
            Role::LowerLeg(s) => format!("{}_lower_leg", side(s)),
            Role::Foot(s) => format!("{}_foot", side(s)),
            Role::Toes(s) => format!("{}_toes", side(s)),
        }
    }
}

/// Words that carry no meaning for the role (rig prefixes, "joint", "skeleton").
const NOISE: [&str; 8] = [
    "bip",
    "def",
    "org",
    "mixamorig",
    "skeleton",
    "joint",
    "b",
    "jnt",
];

/// Lower-case words of a name: camelCase, digits and punctuation split; namespace (`a:b`) dropped.
fn words(name: &str) -> (Option<Side>, Vec<String>, bool) {
    let name = name.rsplit(':').next().unwrap_or(name);
    let mut out: Vec<String> = Vec::new();
    let mut cur = String::new();
    let chars: Vec<char> = name.chars().collect();
    for (i, &c) in chars.iter().enumerate() {
        let boundary = if !c.is_alphanumeric() {
            true
        } else if let Some(&p) = i.checked_sub(1).and_then(|k| chars.get(k)) {
            let next_lower = chars.get(i + 1).is_some_and(|n| n.is_lowercase());
            (p.is_lowercase() && c.is_uppercase())
                || (p.is_ascii_digit() != c.is_ascii_digit())
                || (p.is_uppercase() && c.is_uppercase() && next_lower)
        } else {
            false
        };
        if boundary && !cur.is_empty() {
            out.push(std::mem::take(&mut cur).to_lowercase());
        }
        if c.is_alphanumeric() {
            cur.push(c);
        }
    }
    if !cur.is_empty() {
        out.push(cur.to_lowercase());
    }
    let mut side = None;
    let mut numbered = false;
    let mut kept = Vec::new();
    for w in out {
        match w.as_str() {
            "l" | "left" => side = Some(Side::Left),
            "r" | "right" => side = Some(Side::Right),
            _ if w.chars().all(|c| c.is_ascii_digit()) => numbered = true,
            _ if NOISE.contains(&w.as_str()) => {}
            _ => {
                // "lhand", "rfingers": a side letter glued to a part word.
                let glued = [
                    "hand", "fingers", "thumb", "hipjoint", "foot", "toe", "arm", "leg",
                ];
                match w.split_at(1) {
                    ("l", rest) if glued.contains(&rest) => {
                        side = Some(Side::Left);
                        kept.push(rest.to_string())
                    }
                    ("r", rest) if glued.contains(&rest) => {
                        side = Some(Side::Right);
                        kept.push(rest.to_string())
                    }
                    _ => kept.push(w),
                }
            }
        }
    }
    (side, kept, numbered)
}

#[derive(Clone, Copy, PartialEq)]
enum Limb {
    Leg,
    Arm,
}

/// What a name alone says: a role, or membership of a numbered limb chain (`leg_joint_L_2`).
#[derive(Clone, Copy)]
enum Guess {
    Role(Role),
    Chain(Limb, Side),
    Spine,
}

fn guess(name: &str, has_collar: &dyn Fn(Side) -> bool) -> Option<Guess> {
    let lower = name.to_ascii_lowercase();
    if lower.contains("hipjoint")
        || lower.contains("ik")
        || lower.contains("control")
        || lower.contains("slot")
    {
        return None;
    }
    let (side, w, numbered) = words(name);
    let key = w.join("");
    use Role::*;
    let Some(s) = side else {
        return match key.as_str() {
            "hips" | "pelvis" | "hip" => Some(Guess::Role(Hips)),
            "head" => Some(Guess::Role(Head)),
            "neck" if !numbered => Some(Guess::Role(Neck)),
            "spine" | "lowerback" | "torso" | "chest" | "neck" | "upperchest" => Some(Guess::Spine),
            _ => None,
        };
    };
    let role = match key.as_str() {
        "upleg" | "upperleg" | "thigh" | "hip" => UpperLeg(s),
        "leg" | "arm" if numbered => {
            return Some(Guess::Chain(
                if key == "leg" { Limb::Leg } else { Limb::Arm },
                s,
            ))
        }
        "leg" | "knee" | "lowerleg" | "calf" | "shin" => LowerLeg(s),
        "foot" | "ankle" => Foot(s),
        "toebase" | "toe" | "toes" | "ball" => Toes(s),
        "collar" | "clavicle" => Shoulder(s),
        "shoulder" if has_collar(s) => UpperArm(s),
        "shoulder" => Shoulder(s),
        "arm" | "upperarm" => UpperArm(s),
        "forearm" | "lowerarm" | "elbow" => LowerArm(s),
        "hand" | "wrist" => Hand(s),
        _ => return None,
    };
    Some(Guess::Role(role))
}

/// Roles found on one skeleton, role → joint.
pub fn roles(skeleton: &Skeleton) -> HashMap<Role, usize> {
    let n = skeleton.len();
    let depth: Vec<usize> = (0..n)
        .scan(Vec::new(), |d: &mut Vec<usize>, j| {
            let v = skeleton.parent(j).map_or(0, |p| d[p] + 1);
            d.push(v);
            Some(v)
        })
        .collect();
    let collar = |s: Side| {
        skeleton.names().iter().any(|nm| {
            let (side, w, _) = words(nm);
            side == Some(s) && matches!(w.join("").as_str(), "collar" | "clavicle")
        })
    };
    let mut out: HashMap<Role, usize> = HashMap::new();
    let mut chains: HashMap<(u8, Side), Vec<usize>> = HashMap::new();
    let mut spine = Vec::new();
    // Shallower joints first, so that a second joint claiming a role (KayKit's hand under its
    // wrist, Fox's second foot bone) moves to the next role down the chain or is left out.
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&j| (depth[j], j));
    for j in order {
        match guess(skeleton.name(j), &collar) {
            Some(Guess::Role(r)) => {
                let r = if out.contains_key(&r) {
                    r.child()
                        .filter(|c| c.child().is_none() && !out.contains_key(c))
                } else {
                    Some(r)
                };
                if let Some(r) = r {
                    out.insert(r, j);
                }
            }
            Some(Guess::Chain(limb, s)) => chains.entry((limb as u8, s)).or_default().push(j),
            Some(Guess::Spine) => spine.push(j),
            None => {}
        }
    }
    for ((limb, s), joints) in chains {
        use Role::*;
        let seq: &[Role] = if limb == Limb::Leg as u8 {
            &[UpperLeg(s), LowerLeg(s), Foot(s), Toes(s)]
        } else if joints.len() >= 4 {
            &[Shoulder(s), UpperArm(s), LowerArm(s), Hand(s)]
        } else {
            &[UpperArm(s), LowerArm(s), Hand(s)]
        };
        let free: Vec<Role> = seq
            .iter()
            .filter(|r| !out.contains_key(r))
            .copied()
            .collect();
        let mut free = free.into_iter();
        for j in joints {
            if let Some(r) = free.next() {
                out.insert(r, j);
            }
        }
    }
    // Lowest common ancestor: walk up from `a` until `b` is below.
    let lca = |a: usize, b: usize| {
        let mut x = a;
        while skeleton.chain(x, b).is_none() {
            x = skeleton.parent(x)?;
        }
        Some(x)
    };
    let pair = |out: &HashMap<Role, usize>, f: fn(Side) -> Role| {
        Some((*out.get(&f(Side::Left))?, *out.get(&f(Side::Right))?))
    };
    if !out.contains_key(&Role::Hips) {
        if let Some(h) = pair(&out, Role::UpperLeg).and_then(|(a, b)| lca(a, b)) {
            out.insert(Role::Hips, h);
        }
    }
    let top = pair(&out, Role::Shoulder).or_else(|| pair(&out, Role::UpperArm));
    if let Some(c) = top.and_then(|(a, b)| lca(a, b)) {
        out.insert(Role::Chest, c);
    }
    if !out.contains_key(&Role::Head) {
        if let Some(&h) = spine
            .iter()
            .filter(|&&j| out.get(&Role::Chest).is_some_and(|&c| depth[j] > depth[c]))
            .max_by_key(|&&j| depth[j])
        {
            out.insert(Role::Head, h);
        }
    }
    // Spine and neck: the first joint below hips (chest) on the way to chest (head).
    let below = |from: Option<&usize>, to: Option<&usize>| {
        let chain = skeleton.chain(*from?, *to?)?;
        (chain.len() > 2).then(|| chain[1])
    };
    if let Some(s) = below(out.get(&Role::Hips), out.get(&Role::Chest)) {
        out.insert(Role::Spine, s);
    }
    if let Some(nk) = below(out.get(&Role::Chest), out.get(&Role::Head)) {
        out.insert(Role::Neck, nk);
    }
    out
}

/// How source joints map onto target joints.
#[derive(Clone, Debug, Default)]
pub struct JointMap {
    /// Target joint name → source joint name; `None` unmaps a target joint. Applied after the
    /// automatic mapping.
    pub overrides: Vec<(String, Option<String>)>,
    /// Skip the automatic mapping (only `overrides` count).
    pub manual_only: bool,
}

impl JointMap {
    /// Reads `{"TARGET": "SOURCE", "OTHER_TARGET": null, ...}`.
    pub fn from_json(text: &str, file: &str) -> Result<JointMap> {
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| Error::format(file, "JSON", e.to_string()))?;
        let obj = v.as_object().ok_or_else(|| {
            Error::format(
                file,
                "map",
                "must be an object of target joint → source joint",
            )
        })?;
        let mut overrides = Vec::new();
        for (k, v) in obj {
            match v {
                serde_json::Value::String(s) => overrides.push((k.clone(), Some(s.clone()))),
                serde_json::Value::Null => overrides.push((k.clone(), None)),
                _ => {
                    return Err(Error::format(
                        file,
                        format!("entry '{k}'"),
                        "must be a source joint name or null",
                    ))
                }
            }
        }
        Ok(JointMap {
            overrides,
            manual_only: false,
        })
    }
}

/// One mapped joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Pair {
    pub role: Option<Role>,
    pub source: usize,
    pub target: usize,
}

/// The joints paired source → target (automatic, then overrides).
pub fn auto_map(source: &Skeleton, target: &Skeleton, map: &JointMap) -> Result<Vec<Pair>> {
    let mut pairs: Vec<Pair> = Vec::new();
    if !map.manual_only {
        let (rs, rt) = (roles(source), roles(target));
        let mut keys: Vec<&Role> = rt.keys().collect();
        keys.sort();
        for r in keys {
            if let Some(&s) = rs.get(r) {
                pairs.push(Pair {
                    role: Some(*r),
                    source: s,
                    target: rt[r],
                });
            }
        }
    }
    for (t, s) in &map.overrides {
        let tj = target.find(t).ok_or_else(|| {
            Error::invalid(
                format!("joint map entry '{t}'"),
                "no target joint has this name",
            )
        })?;
        pairs.retain(|p| p.target != tj);
        if let Some(s) = s {
            let sj = source.find(s).ok_or_else(|| {
                Error::invalid(
                    format!("joint map entry '{t}'"),
                    format!("no source joint is called '{s}'"),
                )
            })?;
            pairs.push(Pair {
                role: None,
                source: sj,
                target: tj,
            });
        }
    }
    pairs.sort_by_key(|p| p.target);
    Ok(pairs)
}

/// What happens to the root (hips) translation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RootMotion {
    /// The source path times the leg-length ratio (`scale` overrides the ratio).
    Scaled,
    /// The source path as it is (source already in target units), ankles still aligned.
    Full,
    /// Hips stay at their rest translation; only rotations move.
    RotationOnly,
}

#[derive(Clone, Debug)]
pub struct Options {
    pub root: RootMotion,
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
            root: RootMotion::Scaled,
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
    pub pairs: Vec<Pair>,
    /// Source → target units factor applied to the root path.
    pub scale: f32,
    /// Added to the scaled root height so that standing on flat feet maps onto the target's rest.
    pub lift: f32,
    /// Target joint names that kept their rest pose.
    pub unmapped: Vec<String>,
}

impl Retargeted {
    /// A human-readable account: pairs, scale, unmapped joints (as JSON).
    pub fn report(&self, source: &Skeleton, target: &Skeleton) -> serde_json::Value {
        let pairs: Vec<serde_json::Value> = self
            .pairs
            .iter()
            .map(|p| serde_json::json!({"role": p.role.map(Role::name), "source": source.name(p.source), "target": target.name(p.target)}))
            .collect();
        serde_json::json!({"scale": self.scale, "lift": self.lift, "mapped": pairs, "unmapped_target_joints": self.unmapped})
    }
}

fn rotation_of(m: &Affine3A) -> Quat {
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

/// Key times of all tracks, sorted and without repeats.
fn key_times(clip: &Clip) -> Vec<f32> {
    let mut t: Vec<f32> = clip
        .translations()
        .iter()
        .flat_map(|k| k.times.iter().copied())
        .chain(
            clip.rotations()
                .iter()
                .flat_map(|k| k.times.iter().copied()),
        )
        .chain(clip.scales().iter().flat_map(|k| k.times.iter().copied()))
        .collect();
    t.sort_by(f32::total_cmp);
    t.dedup();
    t
}

/// Retargets `clip` (over `source`) onto `target`.
pub fn retarget(
    source: &Skeleton,
    clip: &Clip,
    target: &Skeleton,
    map: &JointMap,
    options: &Options,
) -> Result<Retargeted> {
    clip.check_joint_count(source.len())?;
    let pairs = auto_map(source, target, map)?;
    if pairs.is_empty() {
        return Err(Error::invalid(
            "retarget",
            "no joint of the target maps to the source (give a joint map)",
        ));
    }
    let (rs, rt) = (roles(source), roles(target));
    let (rest_s, rest_t) = (rest_model_pose(source), rest_model_pose(target));
    let scale = match (options.root, options.scale) {
        (_, Some(s)) if s.is_finite() && s > 0.0 => s,
        (_, Some(s)) => {
            return Err(Error::invalid(
                "retarget scale",
                format!("{s} is not a positive number"),
            ))
        }
        (RootMotion::Full, None) => 1.0,
        (_, None) => match (leg_length(&rt, &rest_t), leg_length(&rs, &rest_s)) {
            (Some(a), Some(b)) => a / b,
            _ => {
                return Err(Error::invalid(
                    "retarget",
                    "legs not found on both skeletons: give a scale",
                ))
            }
        },
    };
    // Facing: the rotation taking the target's hip frame onto the source's.
    let facing = match (hip_frame(&rs, &rest_s), hip_frame(&rt, &rest_t)) {
        (Some(fs), Some(ft)) => Quat::from_mat3(&(fs * ft.transpose())).normalize(),
        _ => Quat::IDENTITY,
    };
    // Per target joint: source joint and alignment A (see the module docs).
    let role_of_target: HashMap<usize, Role> = rt.iter().map(|(r, j)| (*j, *r)).collect();
    let mut align: HashMap<Role, Quat> = HashMap::new();
    let mut aligned = Vec::with_capacity(pairs.len());
    for p in &pairs {
        let role = p.role.or_else(|| role_of_target.get(&p.target).copied());
        let a = role.map_or(facing, |r| {
            alignment(r, &rs, &rt, &rest_s, &rest_t, facing, &mut align)
        });
        aligned.push((p.source, p.target, a));
    }
    let hips_t = rt
        .get(&Role::Hips)
        .copied()
        .filter(|h| pairs.iter().any(|p| p.target == *h));
    let hips_s = hips_t
        .and_then(|h| pairs.iter().find(|p| p.target == h))
        .map(|p| p.source);

    let times = key_times(clip);
    let mut pose_s = source.rest_pose().to_vec();
    let mut world_s = vec![Affine3A::IDENTITY; source.len()];
    let mut cache = SamplingCache::new(clip);
    let rest_rot_s: Vec<Quat> = rest_s.iter().map(rotation_of).collect();
    let rest_rot_t: Vec<Quat> = rest_t.iter().map(rotation_of).collect();
    let mut src_world: Vec<Vec<Quat>> = Vec::with_capacity(times.len());
    let mut hips_path = Vec::with_capacity(times.len());
    let mut lowest_ankle = f32::INFINITY;
    let ankles_s: Vec<usize> = [Side::Left, Side::Right]
        .iter()
        .filter_map(|&s| rs.get(&Role::Foot(s)).copied())
        .collect();
    for &t in &times {
        clip.sample(t, &mut cache, &mut pose_s)?;
        local_to_model(source, &pose_s, &mut world_s)?;
        src_world.push(
            aligned
                .iter()
                .map(|&(s, _, _)| rotation_of(&world_s[s]))
                .collect(),
        );
        hips_path.push(hips_s.map_or(Vec3::ZERO, |h| pos(&world_s[h])));
        for &a in &ankles_s {
            lowest_ankle = lowest_ankle.min(world_s[a].translation.y);
        }
    }
    // Lift: the source's standing hips height (flat-foot ankle height plus the rest hips-to-ankle
    // drop) maps onto the target's rest hips height; displacements from it scale by `scale`.
    let ankles_t: Vec<usize> = [Side::Left, Side::Right]
        .iter()
        .filter_map(|&s| rt.get(&Role::Foot(s)).copied())
        .collect();
    let drop = |rest: &[Affine3A], hips: usize, ankles: &[usize]| {
        rest[hips].translation.y
            - ankles.iter().map(|&a| rest[a].translation.y).sum::<f32>() / ankles.len() as f32
    };
    let lift = match (hips_t, hips_s) {
        (Some(ht), Some(hs))
            if !ankles_t.is_empty() && !ankles_s.is_empty() && lowest_ankle.is_finite() =>
        {
            rest_t[ht].translation.y - scale * (lowest_ankle + drop(&rest_s, hs, &ankles_s))
        }
        _ => 0.0,
    };
    // Legs for the foot clean-up: (upper leg, foot) of the target, source ankle, target rest height.
    let mut legs = Vec::new();
    if options.foot_ik && options.root != RootMotion::RotationOnly && lowest_ankle.is_finite() {
        for side in [Side::Left, Side::Right] {
            let (Some(&up), Some(&foot), Some(&src)) = (
                rt.get(&Role::UpperLeg(side)),
                rt.get(&Role::Foot(side)),
                rs.get(&Role::Foot(side)),
            ) else {
                continue;
            };
            if let Ok(chain) = crate::ik::Chain::new(target, up, foot) {
                if chain.len() == 3 {
                    legs.push((chain, foot, src, rest_t[foot].translation.y));
                }
            }
        }
    }
    // Upper-leg joint and straight-leg reach (slightly short of full, so the knee keeps a bend).
    let leg_reach: Vec<(usize, f32)> = legs
        .iter()
        .map(|(chain, foot, _, _)| {
            let j = chain.joints();
            let reach = pos(&rest_t[j[0]]).distance(pos(&rest_t[j[1]]))
                + pos(&rest_t[j[1]]).distance(pos(&rest_t[*foot]));
            (j[0], 0.995 * reach)
        })
        .collect();
    let mut src_ankles: Vec<Vec<f32>> = Vec::new();
    if !legs.is_empty() {
        cache = SamplingCache::new(clip);
        for &t in &times {
            clip.sample(t, &mut cache, &mut pose_s)?;
            local_to_model(source, &pose_s, &mut world_s)?;
            src_ankles.push(legs.iter().map(|l| world_s[l.2].translation.y).collect());
        }
    }
    let mut target_index = vec![usize::MAX; target.len()];
    for (k, &(_, t, _)) in aligned.iter().enumerate() {
        target_index[t] = k;
    }
    let n = times.len();
    let mut rot_keys: Vec<Vec<Quat>> = vec![Vec::with_capacity(n); aligned.len()];
    let mut hips_keys = Vec::with_capacity(n);
    let mut world_rot = vec![Quat::IDENTITY; target.len()];
    let mut local = target.rest_pose().to_vec();
    let mut world_t = vec![Affine3A::IDENTITY; target.len()];
    for f in 0..n {
        for j in 0..target.len() {
            let parent_rot = target.parent(j).map_or(Quat::IDENTITY, |p| world_rot[p]);
            let k = target_index[j];
            if k == usize::MAX {
                world_rot[j] = (parent_rot * target.rest_pose()[j].rotation).normalize();
                continue;
            }
            let (s, _, a) = aligned[k];
            let delta = src_world[f][k] * rest_rot_s[s].conjugate();
            world_rot[j] = (delta * a * rest_rot_t[j]).normalize();
            let mut q = (parent_rot.conjugate() * world_rot[j]).normalize();
            // Keep consecutive keys in one hemisphere so that linear keys never take the long way.
            if let Some(prev) = rot_keys[k].last() {
                if prev.dot(q) < 0.0 {
                    q = -q;
                }
            }
            rot_keys[k].push(q);
            local[j].rotation = q;
        }
        if let Some(h) = hips_t {
            let wanted = match options.root {
                RootMotion::RotationOnly => None,
                _ => Some(hips_path[f] * scale + Vec3::Y * lift),
            };
            let translation = match (wanted, target.parent(h)) {
                (None, _) => target.rest_pose()[h].translation,
                (Some(w), None) => w,
                (Some(w), Some(p)) => {
                    local_to_model(target, &local, &mut world_t)?;
                    world_t[p].inverse().transform_point3(w)
                }
            };
            hips_keys.push(translation);
            local[h].translation = translation;
        }
        if !legs.is_empty() {
            local_to_model(target, &local, &mut world_t)?;
            let goals: Vec<Vec3> = legs
                .iter()
                .enumerate()
                .map(|(l, (_, foot, _, rest_y))| {
                    let p = pos(&world_t[*foot]);
                    Vec3::new(
                        p.x,
                        *rest_y + scale * (src_ankles[f][l] - lowest_ankle),
                        p.z,
                    )
                })
                .collect();
            // A goal beyond the straight leg's reach lowers the hips until it is within reach.
            let mut drop = 0.0f32;
            for ((_, _, _, _), (&(up, reach), goal)) in
                legs.iter().zip(leg_reach.iter().zip(&goals))
            {
                let u = pos(&world_t[up]);
                let h = Vec3::new(goal.x - u.x, 0.0, goal.z - u.z).length();
                if u.distance(*goal) > reach && h < reach {
                    drop = drop.min(goal.y + (reach * reach - h * h).sqrt() - u.y);
                }
            }
            if let (Some(h), true) = (hips_t, drop < 0.0) {
                let lowered = pos(&world_t[h]) + Vec3::Y * drop;
                local[h].translation = match target.parent(h) {
                    Some(p) => world_t[p].inverse().transform_point3(lowered),
                    None => lowered,
                };
                if let Some(last) = hips_keys.last_mut() {
                    *last = local[h].translation;
                }
            }
            // Soft reach: near full extension the knee angle changes fast with the distance.
            let mut settings = crate::ik::Settings::default();
            settings.two_bone.soft_start = 0.97;
            for ((chain, foot, _, _), goal) in legs.iter_mut().zip(goals) {
                let aim = crate::ik::Target::pose(goal, rotation_of(&world_t[*foot]));
                crate::ik::solve(
                    chain,
                    target,
                    &mut local,
                    &aim,
                    crate::ik::Solver::TwoBone,
                    &settings,
                )?;
                for &j in chain.joints() {
                    let k = target_index[j];
                    if let Some(last) = rot_keys.get_mut(k).and_then(|keys| keys.last_mut()) {
                        *last = if last.dot(local[j].rotation) < 0.0 {
                            -local[j].rotation
                        } else {
                            local[j].rotation
                        };
                    }
                }
            }
        }
    }
    let rotations = aligned
        .iter()
        .zip(rot_keys)
        .map(|(&(_, t, _), keys)| Track::new(t as u32, Interpolation::Linear, times.clone(), keys))
        .collect::<Result<Vec<_>>>()?;
    let translations = match hips_t {
        Some(h) => vec![Track::new(
            h as u32,
            Interpolation::Linear,
            times.clone(),
            hips_keys,
        )?],
        None => Vec::new(),
    };
    let clip = Clip::new(
        clip.name.clone(),
        target.len(),
        translations,
        rotations,
        Vec::new(),
    )?;
    let mapped: Vec<bool> = (0..target.len())
        .map(|j| target_index[j] != usize::MAX)
        .collect();
    let unmapped = (0..target.len())
        .filter(|&j| !mapped[j])
        .map(|j| target.name(j).to_string())
        .collect();
    Ok(Retargeted {
        clip,
        pairs,
        scale,
        lift,
        unmapped,
    })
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_of_common_rigs_get_roles() {
        let collar = |_: Side| false;
        let role = |n: &str| match guess(n, &collar) {
            Some(Guess::Role(r)) => Some(r),
            _ => None,
        };
        use Role::*;
        use Side::*;
        assert_eq!(role("LeftUpLeg"), Some(UpperLeg(Left)));
        assert_eq!(role("mixamorig:RightForeArm"), Some(LowerArm(Right)));
        assert_eq!(role("Bip01 L Thigh"), Some(UpperLeg(Left)));
        assert_eq!(role("Bip01 R Toe0"), Some(Toes(Right)));
        assert_eq!(role("DEF-upper_arm.L"), Some(UpperArm(Left)));
        assert_eq!(role("upperleg.r"), Some(UpperLeg(Right)));
        assert_eq!(role("LeftShoulder"), Some(Shoulder(Left)));
        assert_eq!(role("LHipJoint"), None);
        assert_eq!(role("kneeIK.l"), None);
        assert_eq!(role("lhand"), Some(Hand(Left)));
        assert!(matches!(
            guess("leg_joint_L_2", &collar),
            Some(Guess::Chain(Limb::Leg, Left))
        ));
        let with_collar = |_: Side| true;
        assert!(matches!(
            guess("LeftShoulder", &with_collar),
            Some(Guess::Role(UpperArm(Left)))
        ));
    }
}

/// Retargets `clip` of `motion` onto `character`: the character's asset (meshes, skins,
/// materials) with the retargeted clip as its only animation, and how it was made.
pub fn retarget_onto(
    motion: &crate::io::Asset,
    clip: &Clip,
    character: &crate::io::Asset,
    map: &JointMap,
    options: &Options,
) -> Result<(crate::io::Asset, Retargeted)> {
    let result = retarget(&motion.skeleton, clip, &character.skeleton, map, options)?;
    let mut out = character.clone();
    out.clips = vec![result.clip.clone()];
    Ok((out, result))
}
