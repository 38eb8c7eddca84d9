//! Step 1, the joint map: which joints may be mapped (the deforming ones), their humanoid
//! roles (by name, then by structure), and the pairs source → target with a user's overrides.

use std::collections::HashMap;

use glam::Vec3;

use super::names::{guess, words, Guess, Limb};
use crate::error::{Error, Result};
use crate::io::Asset;
use crate::pose::rest_model_pose;
use crate::skeleton::Skeleton;

/// Humanoid roles a joint can be mapped by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Role {
    /// The hips (the root of the body).
    Hips,
    /// The lower spine.
    Spine,
    /// The chest.
    Chest,
    /// The neck.
    Neck,
    /// The head.
    Head,
    /// The shoulder (clavicle).
    Shoulder(Side),
    /// The upper arm.
    UpperArm(Side),
    /// The forearm.
    LowerArm(Side),
    /// The hand.
    Hand(Side),
    /// The thigh.
    UpperLeg(Side),
    /// The shin.
    LowerLeg(Side),
    /// The foot.
    Foot(Side),
    /// The toes.
    Toes(Side),
}

/// The character's left or right.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Side {
    /// The character's left.
    Left,
    /// The character's right.
    Right,
}

impl Role {
    /// The role whose joint gives this one's bone direction (`None`: it inherits its parent's
    /// alignment: hands, toes, head).
    pub(crate) fn child(self) -> Option<Role> {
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

    pub(crate) fn parent(self) -> Option<Role> {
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

    /// The role's name, as in a joint map file.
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

impl Role {
    /// The roles a skeleton needs to be retargeted as a biped.
    pub const BIPED: [Role; 11] = {
        use Role::*;
        use Side::*;
        [
            Hips,
            Head,
            UpperArm(Left),
            LowerArm(Left),
            UpperArm(Right),
            LowerArm(Right),
            UpperLeg(Left),
            LowerLeg(Left),
            Foot(Left),
            UpperLeg(Right),
            LowerLeg(Right),
        ]
    };
}

/// The joints a mapper may use: those that deform a mesh (a skin joint with weight on some
/// vertex, or the bone a rigid mesh node hangs under), plus the joints on the way between them
/// (up to the deepest joint that is an ancestor of all). Mesh nodes, armature nodes above the
/// deforming root and control bones that carry no weight are left out. A file without meshes
/// (BVH) has every joint deforming.
pub fn deforming_joints(asset: &Asset) -> Vec<bool> {
    let sk = &asset.skeleton;
    let n = sk.len();
    if asset.meshes.is_empty() {
        return vec![true; n];
    }
    let mut weighted = vec![false; n];
    let mut mesh_node = vec![false; n];
    for m in &asset.meshes {
        mesh_node[m.node] = true;
        match m.skin.and_then(|s| asset.skins.get(s)) {
            Some(skin) => {
                let inf = &m.influences;
                for (j, w) in inf.joints().iter().zip(inf.weights()) {
                    if *w > 0.0 {
                        if let Some(&joint) = skin.joints.get(*j as usize) {
                            weighted[joint as usize] = true;
                        }
                    }
                }
            }
            None => {
                if let Some(p) = sk.parent(m.node) {
                    weighted[p] = true;
                }
            }
        }
    }
    for j in 0..n {
        weighted[j] &= !mesh_node[j];
    }
    let marked: Vec<usize> = (0..n).filter(|&j| weighted[j]).collect();
    let Some(&first) = marked.first() else {
        return vec![false; n];
    };
    // The deepest common ancestor of all weighted joints.
    let mut root = first;
    for &j in &marked[1..] {
        while sk.chain(root, j).is_none() {
            match sk.parent(root) {
                Some(p) => root = p,
                None => break,
            }
        }
    }
    let mut out = vec![false; n];
    for &j in &marked {
        let mut x = j;
        loop {
            out[x] = true;
            if x == root {
                break;
            }
            match sk.parent(x) {
                Some(p) => x = p,
                None => break,
            }
        }
    }
    for j in 0..n {
        out[j] &= !mesh_node[j];
    }
    out
}

/// Roles found on one skeleton among the `candidates` (role → joint): names first, then the
/// structure for what names leave open (hips = common ancestor of the thighs, chest = of the
/// upper arms; numbered limb joints in depth order), then, if legs or arms are still missing,
/// chains from the hips by topology and rest directions ([`structural_roles`]).
pub fn roles(skeleton: &Skeleton, candidates: &[bool]) -> HashMap<Role, usize> {
    let mut out = roles_by_name(skeleton, candidates);
    if Role::BIPED.iter().any(|r| !out.contains_key(r)) {
        for (r, j) in structural_roles(skeleton, candidates) {
            let taken = out.values().any(|&k| k == j);
            if !taken {
                out.entry(r).or_insert(j);
            }
        }
    }
    out
}

fn depths(skeleton: &Skeleton) -> Vec<usize> {
    let mut d = Vec::with_capacity(skeleton.len());
    for j in 0..skeleton.len() {
        let v = skeleton.parent(j).map_or(0, |p: usize| d[p] + 1);
        d.push(v);
    }
    d
}

fn roles_by_name(skeleton: &Skeleton, candidates: &[bool]) -> HashMap<Role, usize> {
    let n = skeleton.len();
    let depth = depths(skeleton);
    let ok = |j: usize| candidates.get(j).copied().unwrap_or(false);
    let collar = |s: Side| {
        (0..n).any(|j| {
            let (side, w, _) = words(skeleton.name(j));
            ok(j) && side == Some(s) && matches!(w.join("").as_str(), "collar" | "clavicle")
        })
    };
    let mut out: HashMap<Role, usize> = HashMap::new();
    let mut chains: HashMap<(Limb, Side), Vec<usize>> = HashMap::new();
    let mut spine = Vec::new();
    // Shallower joints first, so that a second joint claiming a role (KayKit's hand under its
    // wrist, Fox's second foot bone) moves to the next role down the chain or is left out.
    let mut order: Vec<usize> = (0..n).filter(|&j| ok(j)).collect();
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
            Some(Guess::Chain(limb, s)) => chains.entry((limb, s)).or_default().push(j),
            Some(Guess::Spine) => spine.push(j),
            None => {}
        }
    }
    let mut chain_keys: Vec<(Limb, Side)> = chains.keys().copied().collect();
    chain_keys.sort_by_key(|(l, s)| (*l as u8, *s));
    for key in chain_keys {
        let (limb, s) = key;
        let joints = &chains[&key];
        use Role::*;
        let seq: &[Role] = if limb == Limb::Leg {
            &[UpperLeg(s), LowerLeg(s), Foot(s), Toes(s)]
        } else if joints.len() >= 4 {
            &[Shoulder(s), UpperArm(s), LowerArm(s), Hand(s)]
        } else {
            &[UpperArm(s), LowerArm(s), Hand(s)]
        };
        let mut free = seq
            .iter()
            .filter(|r| !out.contains_key(r))
            .copied()
            .collect::<Vec<_>>()
            .into_iter();
        for &j in joints {
            if let Some(r) = free.next() {
                out.insert(r, j);
            }
        }
    }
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

/// Roles from structure alone: the hips are the shallowest candidate with three branches, one
/// going up (the spine) and two going down (the legs, left at +x as glTF characters face +z);
/// the chest is where the spine splits into two sideways branches (the arms) and one up (neck
/// and head). Limb joints go down each branch: a short first bone (under 20% of the chain) is a
/// hip or collar offset; then upper, lower, end (foot or hand) and, on legs, toes.
pub fn structural_roles(skeleton: &Skeleton, candidates: &[bool]) -> HashMap<Role, usize> {
    let n = skeleton.len();
    let ok = |j: usize| candidates.get(j).copied().unwrap_or(false);
    let rest = rest_model_pose(skeleton);
    let p = |j: usize| Vec3::from(rest[j].translation);
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    for j in 0..n {
        if let Some(pa) = skeleton.parent(j) {
            if ok(j) && ok(pa) {
                children[pa].push(j);
            }
        }
    }
    // The branch from `j` down its largest subtree, as a list of joints.
    let size = {
        let mut s = vec![1usize; n];
        for j in (0..n).rev() {
            if let Some(pa) = skeleton.parent(j) {
                s[pa] += s[j];
            }
        }
        s
    };
    let follow = |mut j: usize| {
        let mut out = vec![j];
        while let Some(&c) = children[j]
            .iter()
            .max_by_key(|&&c| (size[c], std::cmp::Reverse(c)))
        {
            out.push(c);
            j = c;
        }
        out
    };
    let mut out = HashMap::new();
    let depth = depths(skeleton);
    let mut order: Vec<usize> = (0..n)
        .filter(|&j| ok(j) && children[j].len() >= 3)
        .collect();
    order.sort_by_key(|&j| (depth[j], j));
    let Some(&hips) = order.first() else {
        return out;
    };
    let height = |branch: &[usize]| {
        branch
            .iter()
            .map(|&j| p(j).y)
            .fold(f32::NEG_INFINITY, f32::max)
    };
    let mut branches: Vec<Vec<usize>> = children[hips].iter().map(|&c| follow(c)).collect();
    branches.sort_by(|a, b| height(b).total_cmp(&height(a)));
    if branches.len() < 3 {
        return out;
    }
    out.insert(Role::Hips, hips);
    let limb = |chain: &[usize], with_end_child: bool| -> Vec<usize> {
        let total: f32 = chain.windows(2).map(|w| p(w[0]).distance(p(w[1]))).sum();
        let mut c = chain.to_vec();
        if c.len() > 3 && p(c[0]).distance(p(c[1])) < 0.2 * total && !with_end_child {
            c.remove(0);
        }
        c
    };
    let (la, lb) = (&branches[branches.len() - 2], &branches[branches.len() - 1]);
    // The character's left is up × forward, forward the feet's way to the toes over the
    // ground (by default +z: glTF characters face +z, their left at +x). A side is the one
    // its branch lies on, on average (a collar or hip joint may start on the midline).
    let forward = {
        let mut f = Vec3::ZERO;
        for chain in [la, lb] {
            let c = limb(chain, false);
            if c.len() >= 4 {
                f += p(c[3]) - p(c[2]);
            }
        }
        let f = Vec3::new(f.x, 0.0, f.z);
        if f.length() > 1e-6 {
            f.normalize()
        } else {
            Vec3::Z
        }
    };
    let left = Vec3::Y.cross(forward);
    let lateral =
        |c: &[usize]| c.iter().map(|&j| p(j).dot(left)).sum::<f32>() / c.len().max(1) as f32;
    let sided = |a: &[usize], b: &[usize]| {
        if lateral(a) >= lateral(b) {
            (Side::Left, Side::Right)
        } else {
            (Side::Right, Side::Left)
        }
    };
    let (sa, sb) = sided(la, lb);
    for (chain, s) in [(la, sa), (lb, sb)] {
        let c = limb(chain, false);
        for (r, &j) in [
            Role::UpperLeg(s),
            Role::LowerLeg(s),
            Role::Foot(s),
            Role::Toes(s),
        ]
        .iter()
        .zip(&c)
        {
            out.insert(*r, j);
        }
    }
    // Up the spine to the first joint with two sideways branches.
    let spine = &branches[0];
    let Some(&chest) = spine.iter().find(|&&j| children[j].len() >= 3) else {
        return out;
    };
    out.insert(Role::Chest, chest);
    if spine[0] != chest {
        out.insert(Role::Spine, spine[0]);
    }
    let mut up: Vec<Vec<usize>> = children[chest].iter().map(|&c| follow(c)).collect();
    up.sort_by(|a, b| height(b).total_cmp(&height(a)));
    // Neck and head going up: at most two neck joints (CMU's Neck, Neck1, then Head and its
    // end site).
    let neck = &up[0];
    if neck.len() >= 2 {
        out.insert(Role::Neck, neck[0]);
    }
    out.insert(Role::Head, neck[(neck.len() - 1).min(2)]);
    let mut arms: Vec<&Vec<usize>> = up[1..].iter().collect();
    arms.sort_by(|a, b| {
        let da = (p(a[0]).x - p(chest).x)
            .abs()
            .max((p(*a.last().unwrap_or(&a[0])).x - p(chest).x).abs());
        let db = (p(b[0]).x - p(chest).x)
            .abs()
            .max((p(*b.last().unwrap_or(&b[0])).x - p(chest).x).abs());
        db.total_cmp(&da)
    });
    if arms.len() >= 2 {
        let (sa, sb) = sided(arms[0], arms[1]);
        for (chain, s) in [(arms[0], sa), (arms[1], sb)] {
            // A collar (shoulder) starts near the midline: less than 40% as far to the side
            // of the chest as the next joint. Otherwise the chain starts at the upper arm
            // (KayKit's upperarm, lowerarm, wrist, hand: the wrist is the hand, as the names
            // map it).
            let d = |k: usize| {
                chain
                    .get(k)
                    .map_or(0.0, |&j| (p(j) - p(chest)).dot(left).abs())
            };
            let collar = chain.len() >= 4 && d(0) < 0.4 * d(1);
            let roles: &[Role] = if collar {
                &[
                    Role::Shoulder(s),
                    Role::UpperArm(s),
                    Role::LowerArm(s),
                    Role::Hand(s),
                ]
            } else {
                &[Role::UpperArm(s), Role::LowerArm(s), Role::Hand(s)]
            };
            for (r, &j) in roles.iter().zip(chain.iter()) {
                out.insert(*r, j);
            }
        }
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
    /// Reads `{"TARGET": "SOURCE", "OTHER_TARGET": null, ...}` (what `--print-map` writes).
    pub fn from_json(text: &str, file: &str) -> Result<JointMap> {
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| Error::format(file, "JSON", e.to_string()))?;
        JointMap::from_value(&v).map_err(|e| e.in_file(file))
    }

    /// The same from a parsed JSON value (an object of target name → source name or null).
    pub fn from_value(v: &serde_json::Value) -> Result<JointMap> {
        let obj = v.as_object().ok_or_else(|| {
            Error::invalid("map", "must be an object of target joint → source joint")
        })?;
        let mut overrides = Vec::new();
        for (k, v) in obj {
            match v {
                serde_json::Value::String(s) => overrides.push((k.clone(), Some(s.clone()))),
                serde_json::Value::Null => overrides.push((k.clone(), None)),
                _ => {
                    return Err(Error::invalid(
                        format!("map entry '{k}'"),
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

    /// Whether the user gave any entry.
    pub fn is_given(&self) -> bool {
        !self.overrides.is_empty() || self.manual_only
    }
}

/// One mapped joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Pair {
    /// The humanoid role both joints play (`None`: paired by an override or by equal names).
    pub role: Option<Role>,
    /// Joint of the source skeleton.
    pub source: usize,
    /// Joint of the target skeleton.
    pub target: usize,
}

/// The joints paired source → target: by role, then joints of equal names that no role took
/// among the deforming joints and the joints above them (never mesh nodes or control bones),
/// then the overrides. `source_ok`/`target_ok` are the candidates
/// ([`deforming_joints`]).
pub fn auto_map(
    source: &Skeleton,
    source_ok: &[bool],
    target: &Skeleton,
    target_ok: &[bool],
    map: &JointMap,
) -> Result<Vec<Pair>> {
    let mut pairs: Vec<Pair> = Vec::new();
    if !map.manual_only {
        let (rs, rt) = (roles(source, source_ok), roles(target, target_ok));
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
        let mut used_s = vec![false; source.len()];
        let mut used_t = vec![false; target.len()];
        for p in &pairs {
            used_s[p.source] = true;
            used_t[p.target] = true;
        }
        let (above_s, above_t) = (above(source, source_ok), above(target, target_ok));
        for t in 0..target.len() {
            if used_t[t] || !above_t[t] {
                continue;
            }
            if let Some(s) = source.find(target.name(t)) {
                // Above the deforming joints, only the same node of the same rig (equal rest).
                let candidate = target_ok.get(t).copied().unwrap_or(false)
                    && source_ok.get(s).copied().unwrap_or(false);
                let (a, b) = (&source.rest_pose()[s], &target.rest_pose()[t]);
                let same = a.translation.abs_diff_eq(b.translation, 1e-6)
                    && a.rotation.abs_diff_eq(b.rotation, 1e-6)
                    && a.scale.abs_diff_eq(b.scale, 1e-6);
                if !used_s[s] && above_s[s] && (candidate || same) {
                    used_s[s] = true;
                    pairs.push(Pair {
                        role: None,
                        source: s,
                        target: t,
                    });
                }
            }
        }
    }
    for (t, s) in &map.overrides {
        let tj = target.find(t).ok_or_else(|| {
            Error::invalid(format!("map entry '{t}'"), "no target joint has this name")
        })?;
        pairs.retain(|p| p.target != tj);
        if let Some(s) = s {
            let sj = source.find(s).ok_or_else(|| {
                Error::invalid(
                    format!("map entry '{t}'"),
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

/// Candidates and the joints above them (armature and root nodes over the deforming root):
/// those may pair by equal names, so that their own motion carries over exactly.
fn above(skeleton: &Skeleton, ok: &[bool]) -> Vec<bool> {
    let mut out: Vec<bool> = (0..skeleton.len())
        .map(|j| ok.get(j).copied().unwrap_or(false))
        .collect();
    for j in (0..skeleton.len()).rev() {
        if let (true, Some(p)) = (out[j], skeleton.parent(j)) {
            out[p] = true;
        }
    }
    out
}

/// The map as `--map` reads it: `{"TARGET": "SOURCE" | null}` for every candidate target joint.
pub fn map_json(
    pairs: &[Pair],
    source: &Skeleton,
    target: &Skeleton,
    target_ok: &[bool],
) -> serde_json::Value {
    let mut obj = serde_json::Map::new();
    for t in 0..target.len() {
        let s = pairs.iter().find(|p| p.target == t);
        if s.is_none() && !target_ok.get(t).copied().unwrap_or(false) {
            continue;
        }
        obj.insert(
            target.name(t).to_string(),
            s.map_or(serde_json::Value::Null, |p| source.name(p.source).into()),
        );
    }
    serde_json::Value::Object(obj)
}
