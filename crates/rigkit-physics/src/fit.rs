//! Fitting a ragdoll to any skeleton: which bones get a body, a capsule per body from the bone's
//! length and the skinned vertices it owns, masses from volume × density, inertia from the shape,
//! and joint limits from a table by bone name or from a clip's range of motion.

use glam::{Affine3A, Quat, Vec3};
use rigkit::anim::Clip;
use rigkit::io::Asset;
use rigkit::skin::Method;
use rigkit::{Result, Skeleton, Transform};

use crate::description::{BodyDesc, JointDesc, JointKind, RagdollDesc, Shape, FORMAT_VERSION};
use crate::joint_angles;

/// What the fit may be told.
#[derive(Clone, Debug)]
pub struct FitOptions {
    /// Density of every body, kg/m³ (the human body is close to water's 1,000).
    pub density: f32,
    /// Bones shorter than this fraction of the character's height get no body of their own: they
    /// ride on their parent's (fingers, twist and end bones).
    pub min_bone_fraction: f32,
    /// Largest mass ratio allowed across a joint; lighter bodies are made heavier to meet it.
    pub max_mass_ratio: f32,
    /// Model units in one metre; None: 100 when the character is taller than 20 units (a model in
    /// centimetres, like the glTF sample Fox), else 1.
    pub units_per_metre: Option<f32>,
    /// Scale every mass (and inertia) so that the ragdoll weighs this many kilograms (None: masses
    /// are volume × density).
    pub total_mass: Option<f32>,
    /// Margin added on each side of a clip's range of motion when limits come from a clip, degrees.
    pub clip_margin_deg: f32,
    /// Largest mass ratio across a joint for a skeleton without a skinned mesh (a BVH file):
    /// its masses come from capsules guessed from bone lengths alone, which leave the short
    /// pelvis and spine bones of mocap skeletons at a few hundred grams between 6 kg thighs, a
    /// chain the solver cannot hold under servos (the smaller of this and `max_mass_ratio`).
    pub max_mass_ratio_without_mesh: f32,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            density: 1000.0,
            min_bone_fraction: 0.04,
            total_mass: None,
            units_per_metre: None,
            max_mass_ratio: 10.0,
            clip_margin_deg: 10.0,
            max_mass_ratio_without_mesh: 1.5,
        }
    }
}

/// Rest model transform of every joint split into rotation, translation and scale.
pub(crate) fn rest_frames(skeleton: &Skeleton) -> Result<Vec<(Quat, Vec3, Vec3)>> {
    let mut model = vec![Affine3A::IDENTITY; skeleton.len()];
    rigkit::pose::local_to_model(skeleton, skeleton.rest_pose(), &mut model)?;
    Ok(model
        .iter()
        .map(|m| {
            let (s, r, t) = m.to_scale_rotation_translation();
            (r.normalize(), t, s)
        })
        .collect())
}

/// Fits a ragdoll to an asset's skeleton, using its skinned meshes (at the rest pose) for the
/// shapes when it has any, and `clip`'s range of motion for the limits when given.
pub fn fit(asset: &Asset, clip: Option<&Clip>, options: &FitOptions) -> Result<RagdollDesc> {
    let skeleton = &asset.skeleton;
    // Which skeleton joint owns each skinned vertex (largest weight), at the rest pose.
    let mut owned: Vec<Vec<Vec3>> = vec![Vec::new(); skeleton.len()];
    let skinned = asset.skin_meshes(skeleton.rest_pose(), Method::Linear)?;
    for out in &skinned {
        let mesh = &asset.meshes[out.mesh];
        let Some(s) = mesh.skin else { continue };
        let skin = &asset.skins[s];
        let inf = &mesh.influences;
        let w = inf.width();
        for (v, p) in out.positions.iter().enumerate() {
            let (mut best, mut best_w) = (0usize, -1.0f32);
            for k in 0..w {
                let weight = inf.weights()[v * w + k];
                if weight > best_w {
                    best_w = weight;
                    best = inf.joints()[v * w + k] as usize;
                }
            }
            if let Some(&joint) = skin.joints.get(best) {
                if let Some(list) = owned.get_mut(joint as usize) {
                    list.push(*p);
                }
            }
        }
    }
    let mut desc = fit_skeleton(skeleton, &owned, options)?;
    desc.source = asset.source.clone();
    if let Some(clip) = clip {
        limits_from_clip(&mut desc, skeleton, clip, options.clip_margin_deg)?;
    }
    Ok(desc)
}

/// Fits a ragdoll to a skeleton given, per skeleton joint, the model-space points it owns
/// (skinned vertices; empty lists when there is no mesh).
pub fn fit_skeleton(
    skeleton: &Skeleton,
    owned: &[Vec<Vec3>],
    options: &FitOptions,
) -> Result<RagdollDesc> {
    let frames = rest_frames(skeleton)?;
    let n = skeleton.len();
    let pos: Vec<Vec3> = frames.iter().map(|f| f.1).collect();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    for j in 0..n {
        if let Some(p) = skeleton.parent(j) {
            children[p].push(j);
        }
    }
    // The character's size: the bounding box of joints and owned points.
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for p in pos.iter().chain(owned.iter().flatten()) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let height = (hi - lo).max_element().max(1e-3);
    let has_mesh = owned.iter().any(|o| !o.is_empty());
    let min_len = options.min_bone_fraction * height;
    let units = options
        .units_per_metre
        .unwrap_or(if height > 20.0 { 100.0 } else { 1.0 });
    let density = options.density / units.powi(3);

    // Segment of each joint: start, unit direction, length. Joints with too short a segment (or,
    // with a mesh, leaves owning no vertex) get no body.
    // The ragdoll's root: the deepest joint above every joint that moves a vertex (every joint
    // without a mesh). It gets a body even when it moves nothing itself (a BVH-style hips).
    let root = lowest_common_ancestor(
        skeleton,
        (0..n).filter(|&j| !has_mesh || !owned[j].is_empty()),
    );
    let mut body_of: Vec<Option<usize>> = vec![None; n];
    let mut bodies: Vec<BodyDesc> = Vec::new();
    for j in 0..n {
        let start = pos[j];
        let kids = &children[j];
        let parent_dir = skeleton
            .parent(j)
            .map(|p| pos[j] - pos[p])
            .filter(|d| d.length() > 1e-6)
            .map(|d| d.normalize());
        let (dir, mut len) = if kids.is_empty() {
            let dir = parent_dir.unwrap_or(Vec3::Y);
            // A leaf's length: how far its vertices reach along the parent's direction, else
            // half its parent's segment.
            let reach = owned[j]
                .iter()
                .map(|p| (*p - start).dot(dir))
                .fold(0.0f32, f32::max);
            let parent_len = skeleton
                .parent(j)
                .map(|p| (pos[j] - pos[p]).length())
                .unwrap_or(0.0);
            if owned[j].is_empty() {
                if has_mesh {
                    continue;
                }
                (dir, 0.5 * parent_len)
            } else {
                (dir, reach.max(0.25 * parent_len))
            }
        } else {
            let centroid = kids.iter().map(|&c| pos[c]).sum::<Vec3>() / kids.len() as f32;
            let d = centroid - start;
            if kids.len() == 1 || d.length() > 1e-6 {
                let l = d.length();
                (
                    if l > 1e-6 {
                        d / l
                    } else {
                        parent_dir.unwrap_or(Vec3::Y)
                    },
                    l,
                )
            } else {
                (parent_dir.unwrap_or(Vec3::Y), 0.0)
            }
        };
        // The body also has to reach its children's spread (a pelvis holds both hips).
        let spread = kids
            .iter()
            .map(|&c| {
                let v = pos[c] - start;
                (v - dir * v.dot(dir)).length()
            })
            .fold(0.0f32, f32::max);
        // With a mesh, a bone that moves no vertex (a control or helper bone, a scene node) gets
        // no body: the bones below it hang from the nearest body above.
        if Some(j) != root && (has_mesh && owned[j].is_empty() || bodies.is_empty()) {
            continue;
        }
        let parent_body = skeleton
            .parent(j)
            .and_then(|p| nearest_body(skeleton, &body_of, p));
        let root_without_body = parent_body.is_none() && !bodies.is_empty();
        if root_without_body {
            // A second root: the ragdoll is one tree, so this branch stays animated.
            continue;
        }
        if len < min_len
            && parent_body.is_some()
            && !(kids.is_empty() && len > 0.0 && !owned[j].is_empty() && len >= 0.5 * min_len)
        {
            continue;
        }
        if len < min_len {
            len = len.max(spread).max(min_len);
        }
        // Radius: a high percentile of the owned points' distance to the segment, else a
        // fraction of the length; kept between 2% and 12% of the height.
        let mut radial: Vec<f32> = owned[j]
            .iter()
            .map(|p| {
                let v = *p - start;
                let t = v.dot(dir).clamp(0.0, len);
                (v - dir * t).length()
            })
            .collect();
        radial.sort_by(f32::total_cmp);
        let radius = if radial.is_empty() {
            0.18 * len
        } else {
            radial[(radial.len() * 3 / 4).min(radial.len() - 1)]
        }
        .max(0.6 * spread)
        .clamp(0.02 * height, 0.12 * height);
        let half_length = (0.5 * len - radius).max(0.0);
        let (rot, _, _) = frames[j];
        let inv = rot.inverse();
        let center_model = start + dir * (0.5 * len);
        let shape = Shape::Capsule {
            radius,
            half_length,
        };
        let mass = shape.volume() * density;
        let shape_rot_model = Quat::from_rotation_arc(Vec3::Y, dir);
        let orientation = (inv * shape_rot_model).normalize();
        bodies.push(BodyDesc {
            bone: skeleton.name(j).to_string(),
            bone_index: j,
            parent: parent_body,
            shape,
            center: (inv * (center_model - start)).to_array(),
            orientation: orientation.to_array(),
            mass,
            inertia: shape.principal_inertia(mass),
        });
        body_of[j] = Some(bodies.len() - 1);
    }

    let mut joints = Vec::new();
    for (b, body) in bodies.iter().enumerate() {
        let Some(p) = body.parent else { continue };
        let (pr, pt, _) = frames[bodies[p].bone_index];
        let (cr, ct, _) = frames[body.bone_index];
        let frame = (pr.inverse() * cr).normalize();
        let anchor = pr.inverse() * (ct - pt);
        let (class, limit) = limit_table(&body.bone);
        joints.push(JointDesc {
            body: b,
            parent: p,
            kind: JointKind::Spherical,
            anchor: anchor.to_array(),
            frame: frame.to_array(),
            limits_deg: [
                [-limit[0], limit[0]],
                [-limit[1], limit[1]],
                [-limit[2], limit[2]],
            ],
            limits_from: format!("table:{class}"),
        });
    }
    // Joint solvers struggle past a mass ratio of about 10 across a joint (a 0.2 kg helper bone
    // between the pelvis and the legs): raise the lighter body to a tenth of the heavier.
    let ratio = if has_mesh {
        options.max_mass_ratio
    } else {
        options
            .max_mass_ratio
            .min(options.max_mass_ratio_without_mesh)
    };
    for _ in 0..3 {
        for b in 1..bodies.len() {
            let Some(p) = bodies[b].parent else { continue };
            let (mb, mp) = (bodies[b].mass, bodies[p].mass);
            let (light, heavy) = if mb < mp { (b, mp) } else { (p, mb) };
            let floor = heavy / ratio;
            if bodies[light].mass < floor {
                let k = floor / bodies[light].mass;
                bodies[light].mass = floor;
                bodies[light].inertia = bodies[light].inertia.map(|i| i * k);
            }
        }
    }
    if let Some(total) = options.total_mass {
        let now: f32 = bodies.iter().map(|b| b.mass).sum();
        if !(total.is_finite() && total > 0.0) {
            return Err(rigkit::Error::invalid(
                "total mass",
                format!("{total} kg is not positive"),
            ));
        }
        let k = total / now;
        for b in &mut bodies {
            b.mass *= k;
            b.inertia = b.inertia.map(|i| i * k);
        }
    }
    let desc = RagdollDesc {
        version: FORMAT_VERSION,
        source: String::new(),
        skeleton_joints: n,
        density: options.density,
        units_per_metre: units,
        bodies,
        joints,
    };
    desc.validate("fitted ragdoll")?;
    Ok(desc)
}

/// The deepest joint that is an ancestor of (or is) every joint of `joints`.
fn lowest_common_ancestor(
    skeleton: &Skeleton,
    joints: impl Iterator<Item = usize>,
) -> Option<usize> {
    let path = |j: usize| {
        let mut p = vec![j];
        let mut k = j;
        while let Some(q) = skeleton.parent(k) {
            p.push(q);
            k = q;
        }
        p.reverse();
        p
    };
    let mut common: Option<Vec<usize>> = None;
    for j in joints {
        let p = path(j);
        common = Some(match common {
            None => p,
            Some(c) => c
                .iter()
                .zip(&p)
                .take_while(|(a, b)| a == b)
                .map(|(a, _)| *a)
                .collect(),
        });
    }
    common.and_then(|c| c.last().copied())
}

/// The closest joint at or above `joint` that has a body.
fn nearest_body(skeleton: &Skeleton, body_of: &[Option<usize>], joint: usize) -> Option<usize> {
    let mut j = Some(joint);
    while let Some(k) = j {
        if let Some(b) = body_of[k] {
            return Some(b);
        }
        j = skeleton.parent(k);
    }
    None
}

/// Symmetric half ranges (degrees about X, Y, Z) by what a bone's name says it is. The axes of
/// rigs differ, so the table is deliberately even-handed; a clip's range of motion is sharper.
pub fn limit_table(name: &str) -> (&'static str, [f32; 3]) {
    let n = name.to_ascii_lowercase();
    let has = |keys: &[&str]| keys.iter().any(|k| n.contains(k));
    if has(&["finger", "thumb", "index", "middle", "ring", "pinky", "toe"]) {
        ("digit", [30.0, 20.0, 30.0])
    } else if has(&["clavicle", "collar", "shoulder"]) && !has(&["upper"]) {
        ("clavicle", [20.0, 20.0, 20.0])
    } else if has(&["forearm", "lowerarm", "elbow", "lower_arm"]) {
        ("elbow", [75.0, 60.0, 75.0])
    } else if has(&["hand", "wrist"]) {
        ("wrist", [45.0, 30.0, 45.0])
    } else if has(&["arm"]) {
        ("shoulder", [80.0, 60.0, 80.0])
    } else if has(&["knee", "shin", "calf", "lowerleg", "lower_leg", "lowleg"])
        || (has(&["leg"]) && !has(&["up", "thigh"]))
    {
        ("knee", [75.0, 20.0, 75.0])
    } else if has(&["thigh", "upleg", "upperleg", "upper_leg", "hip", "femur"])
        && !n.starts_with("hips")
    {
        ("hip", [70.0, 40.0, 70.0])
    } else if has(&["foot", "ankle"]) {
        ("ankle", [35.0, 20.0, 35.0])
    } else if has(&["neck", "head"]) {
        ("neck", [40.0, 45.0, 40.0])
    } else if has(&[
        "spine", "chest", "torso", "abdomen", "back", "waist", "belly",
    ]) {
        ("spine", [25.0, 25.0, 25.0])
    } else {
        ("default", [40.0, 40.0, 40.0])
    }
}

/// Replaces every joint's limits by the range its angles take over `clip` (sampled at 30 Hz),
/// widened by `margin_deg` on each side and always including the rest pose.
pub fn limits_from_clip(
    desc: &mut RagdollDesc,
    skeleton: &Skeleton,
    clip: &Clip,
    margin_deg: f32,
) -> Result<()> {
    clip.check_joint_count(skeleton.len())?;
    let frames = ((clip.duration() * 30.0).ceil() as usize).max(1);
    let mut model = vec![Affine3A::IDENTITY; skeleton.len()];
    let mut lo = vec![[0.0f32; 3]; desc.joints.len()];
    let mut hi = vec![[0.0f32; 3]; desc.joints.len()];
    let mut local: Vec<Transform> = skeleton.rest_pose().to_vec();
    for f in 0..=frames {
        let t = clip.start() + clip.duration() * f as f32 / frames as f32;
        local = clip.sample_pose(skeleton.rest_pose(), t)?;
        rigkit::pose::local_to_model(skeleton, &local, &mut model)?;
        for (k, j) in desc.joints.iter().enumerate() {
            let (_, pr, _) =
                model[desc.bodies[j.parent].bone_index].to_scale_rotation_translation();
            let (_, cr, _) = model[desc.bodies[j.body].bone_index].to_scale_rotation_translation();
            let a = joint_angles(j.frame().0, pr, cr);
            for i in 0..3 {
                lo[k][i] = lo[k][i].min(a[i].to_degrees());
                hi[k][i] = hi[k][i].max(a[i].to_degrees());
            }
        }
    }
    let _ = local;
    for (k, j) in desc.joints.iter_mut().enumerate() {
        // A joint the clip never turns is welded: its servo would only hold a light helper body
        // (CMU's LHipJoint between the pelvis and the thigh) against the solver.
        if j.kind == JointKind::Spherical && (0..3).all(|i| hi[k][i] - lo[k][i] < 0.01) {
            j.kind = JointKind::Fixed;
        }
        for i in 0..3 {
            j.limits_deg[i] = [
                (lo[k][i] - margin_deg).max(-179.0),
                (hi[k][i] + margin_deg).min(179.0),
            ];
        }
        j.limits_from = format!("clip:{}", clip.name);
    }
    Ok(())
}
