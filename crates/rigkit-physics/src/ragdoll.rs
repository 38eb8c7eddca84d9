//! The simulated ragdoll: a rapier world holding one rigid body per [`BodyDesc`], a spherical
//! impulse joint with limits per [`JointDesc`], and a ground plane. Poses go in as rigkit local
//! poses and come back out as local poses every step, so skinning and export work unchanged.

use glam::{Affine3A, Mat3, Mat4, Quat, Vec3};
use rapier3d::prelude::*;
use rigkit::{Error, Result, Skeleton, Transform};

use crate::convert::{pose_to, quat_from, vec_from, vec_to};
use crate::description::{JointKind, RagdollDesc, Shape};
use crate::fit::rest_frames;
use crate::joint_angles;

/// How the world is simulated.
#[derive(Clone, Debug)]
pub struct SimSettings {
    /// Time step, seconds (1/500 by default: PD servos need a short step).
    pub dt: f32,
    /// Gravity's magnitude along -Y, m/s².
    pub gravity: f32,
    /// Height of the ground plane (None: no ground).
    pub ground: Option<f32>,
    /// Friction coefficient of bodies and ground.
    pub friction: f32,
    /// Solver iterations per step.
    pub solver_iterations: usize,
    /// Passive joint damping, as a rate (1/s): each joint resists its relative angular velocity with
    /// a torque of this rate × the smaller of its two bodies' largest principal inertia (so the
    /// explicit damping stays stable at any step the rate allows: rate × dt < 1).
    pub joint_damping: f32,
    /// Projected Gauss-Seidel sweeps inside each solver iteration.
    pub pgs_iterations: usize,
    /// Collisions between bodies of the same ragdoll that are not neighbours.
    pub self_collision: bool,
    /// Pins the root body in place (a fixed-base chain, as for the PD arm check).
    pub fixed_root: bool,
    /// Sweeps of the joint-limit impulses applied before each step (0: rapier's per-axis limit
    /// rows alone). See [`Ragdoll::limit_impulses`].
    pub limit_sweeps: usize,
    /// Linearised limit joints along each angle's gradient for the angles near their limits,
    /// solved with the contacts ([`Ragdoll::limit_joints`]).
    pub limit_joints: bool,
    /// After each step, turns every spherical joint whose angles ended past their limits back
    /// onto them, with the child's whole subtree ([`Ragdoll::project_limits`]).
    pub limit_projection: bool,
}

impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            dt: 1.0 / 500.0,
            gravity: 9.81,
            ground: Some(0.0),
            friction: 0.9,
            solver_iterations: 8,
            pgs_iterations: 1,
            joint_damping: 10.0,
            self_collision: true,
            fixed_root: false,
            limit_sweeps: 2,
            limit_joints: true,
            limit_projection: true,
        }
    }
}

/// Which pairs of bodies of one ragdoll may touch: not those within two joints of each other,
/// nor those whose shapes overlap at rest (they would push apart at the first step).
struct NeighbourFilter {
    n: usize,
    allowed: Vec<bool>,
    enabled: bool,
}

impl PhysicsHooks for NeighbourFilter {
    fn filter_contact_pair(&self, context: &PairFilterContext) -> Option<SolverFlags> {
        let c1 = &context.colliders[context.collider1];
        let c2 = &context.colliders[context.collider2];
        let (a, b) = (c1.user_data, c2.user_data);
        // Ground is u128::MAX; every body touches it.
        if a == u128::MAX || b == u128::MAX {
            return Some(SolverFlags::COMPUTE_RIGID_IMPULSES);
        }
        if !self.enabled {
            return None;
        }
        let (a, b) = (a as usize, b as usize);
        if a < self.n && b < self.n && self.allowed[a * self.n + b] {
            Some(SolverFlags::COMPUTE_RIGID_IMPULSES)
        } else {
            None
        }
    }
}

/// A ragdoll in its own physics world.
pub struct Ragdoll {
    desc: RagdollDesc,
    settings: SimSettings,
    world: PhysicsWorld,
    bodies: Vec<RigidBodyHandle>,
    joints: Vec<ImpulseJointHandle>,
    /// Balance help: a kinematic body and a six-axis motor joint from it to the root body.
    help: Option<(RigidBodyHandle, ImpulseJointHandle)>,
    /// Per joint, the servo joint of [`Ragdoll::set_servo`] (made at its first use): no locked
    /// axis, three angular motors in a frame that follows the target.
    servos: Vec<Option<ImpulseJointHandle>>,
    /// Per spherical joint and angle, the limit joint of [`Ragdoll::limit_joints`].
    limit_joints: Vec<[Option<ImpulseJointHandle>; 3]>,
    /// Whether each limit joint is in the solver (enabled) now.
    limit_active: Vec<[bool; 3]>,
    /// Rest model scale of every skeleton joint (a body's frame has none; the bone keeps it).
    scales: Vec<Vec3>,
    /// Skeleton joint → body driving it.
    body_of_bone: Vec<Option<usize>>,
    filter: NeighbourFilter,
    /// Passive damping coefficient of each joint, N m s / rad.
    damping: Vec<f32>,
    /// Per body, itself and every body below it (parent-first), for [`Ragdoll::project_limits`].
    subtrees: Vec<Vec<usize>>,
    /// Per body with a spherical joint: the joint and its limits as a box in the Rodrigues vector
    /// (tan of half each limit), for [`Ragdoll::project_limits`].
    boxes: Vec<Option<(usize, Vec3, Vec3)>>,
    /// Largest turn [`Ragdoll::project_limits`] gave a joint in the last step, degrees.
    projected_deg: f32,
    time: f64,
}

impl Ragdoll {
    /// Builds the world for `desc` on `skeleton`, every body at its rest frame.
    pub fn new(desc: &RagdollDesc, skeleton: &Skeleton, settings: &SimSettings) -> Result<Ragdoll> {
        desc.validate("ragdoll description")?;
        if desc.skeleton_joints != skeleton.len() {
            return Err(Error::invalid(
                "ragdoll description",
                format!(
                    "was fitted to a skeleton of {} joints, this one has {}",
                    desc.skeleton_joints,
                    skeleton.len()
                ),
            ));
        }
        if !(settings.dt > 0.0 && settings.dt.is_finite()) {
            return Err(Error::invalid(
                "simulation",
                format!("time step {} is not positive", settings.dt),
            ));
        }
        let frames = rest_frames(skeleton)?;
        let mut body_of_bone = vec![None; skeleton.len()];
        for (i, b) in desc.bodies.iter().enumerate() {
            if b.bone_index >= skeleton.len() || skeleton.name(b.bone_index) != b.bone {
                return Err(Error::invalid(
                    format!("bodies[{i}]"),
                    format!(
                        "bone '{}' (index {}) is not in the skeleton",
                        b.bone, b.bone_index
                    ),
                ));
            }
            body_of_bone[b.bone_index] = Some(i);
        }
        let mut world = PhysicsWorld::new();
        let units = desc.units_per_metre;
        world.gravity = Vector::new(0.0, -settings.gravity * units, 0.0);
        world.integration_parameters.length_unit = units;
        world.integration_parameters.dt = settings.dt;
        world.integration_parameters.num_solver_iterations = settings.solver_iterations.max(1);
        world.integration_parameters.num_internal_pgs_iterations = settings.pgs_iterations.max(1);

        let mut bodies = Vec::with_capacity(desc.bodies.len());
        for (i, b) in desc.bodies.iter().enumerate() {
            let (r, t, _) = frames[b.bone_index];
            let kind = if settings.fixed_root && i == 0 {
                RigidBodyType::Fixed
            } else {
                RigidBodyType::Dynamic
            };
            let mass = MassProperties::with_principal_inertia_frame(
                vec_to(b.center()),
                b.mass,
                Vector::from_array(b.inertia),
                crate::convert::quat_to(b.orientation()),
            );
            let body = RigidBodyBuilder::new(kind)
                .pose(pose_to(r, t))
                .additional_mass_properties(mass)
                .can_sleep(false)
                .build();
            let h = world.bodies.insert(body);
            let shape = match b.shape {
                Shape::Capsule {
                    radius,
                    half_length,
                } => ColliderBuilder::capsule_y(half_length, radius),
                Shape::Box { half_extents: e } => ColliderBuilder::cuboid(e[0], e[1], e[2]),
            };
            let collider = shape
                .position(pose_to(b.orientation(), b.center()))
                .density(0.0)
                .friction(settings.friction)
                .user_data(i as u128)
                .active_hooks(ActiveHooks::FILTER_CONTACT_PAIRS)
                .build();
            world
                .colliders
                .insert_with_parent(collider, h, &mut world.bodies);
            bodies.push(h);
        }
        let mut joints = Vec::with_capacity(desc.joints.len());
        for j in &desc.joints {
            let (frame_rot, anchor) = j.frame();
            let f1 = pose_to(frame_rot, anchor);
            let data: GenericJoint = match j.kind {
                JointKind::Spherical => {
                    let l = |a: usize| {
                        [
                            j.limits_deg[a][0].to_radians(),
                            j.limits_deg[a][1].to_radians(),
                        ]
                    };
                    SphericalJointBuilder::new()
                        .local_frame1(f1)
                        .local_frame2(Pose::IDENTITY)
                        .contacts_enabled(false)
                        .limits(JointAxis::AngX, l(0))
                        .limits(JointAxis::AngY, l(1))
                        .limits(JointAxis::AngZ, l(2))
                        .build()
                        .into()
                }
                JointKind::Fixed => FixedJointBuilder::new()
                    .local_frame1(f1)
                    .local_frame2(Pose::IDENTITY)
                    .contacts_enabled(false)
                    .build()
                    .into(),
                JointKind::Revolute => {
                    let l = [
                        j.limits_deg[0][0].to_radians(),
                        j.limits_deg[0][1].to_radians(),
                    ];
                    let mut g: GenericJoint = RevoluteJointBuilder::new(Vector::X)
                        .contacts_enabled(false)
                        .limits(l)
                        .build()
                        .into();
                    g.set_local_frame1(f1);
                    g.set_local_frame2(Pose::IDENTITY);
                    g
                }
            };
            let h = world
                .impulse_joints
                .insert(bodies[j.parent], bodies[j.body], data, true);
            joints.push(h);
        }
        if let Some(h) = settings.ground {
            let ground = world
                .bodies
                .insert(RigidBodyBuilder::fixed().translation(Vector::new(0.0, h, 0.0)));
            let c = ColliderBuilder::halfspace(rapier3d::na::Unit::new_unchecked(Vector::Y))
                .friction(settings.friction)
                .user_data(u128::MAX)
                .build();
            world
                .colliders
                .insert_with_parent(c, ground, &mut world.bodies);
        }
        let filter = neighbour_filter(desc, &frames, settings.self_collision);
        let big = |b: usize| {
            desc.bodies[b]
                .inertia
                .iter()
                .cloned()
                .fold(0.0f32, f32::max)
        };
        let damping = desc
            .joints
            .iter()
            .map(|j| big(j.body).min(big(j.parent)) * settings.joint_damping.max(0.0))
            .collect();
        let n = desc.bodies.len();
        let mut subtrees: Vec<Vec<usize>> = (0..n).map(|i| vec![i]).collect();
        for b in 1..n {
            let mut p = desc.bodies[b].parent;
            while let Some(a) = p {
                subtrees[a].push(b);
                p = desc.bodies[a].parent;
            }
        }
        let boxes = (0..n)
            .map(|b| {
                let k = desc.joint_of(b)?;
                let j = &desc.joints[k];
                let tan = |i: usize| j.limits_deg.map(|l| (0.5 * l[i].to_radians()).tan());
                (j.kind == JointKind::Spherical)
                    .then(|| (k, Vec3::from_array(tan(0)), Vec3::from_array(tan(1))))
            })
            .collect();
        Ok(Ragdoll {
            desc: desc.clone(),
            settings: settings.clone(),
            world,
            bodies,
            servos: vec![None; joints.len()],
            limit_joints: vec![[None; 3]; joints.len()],
            limit_active: vec![[false; 3]; joints.len()],
            joints,
            help: None,
            scales: frames.iter().map(|f| f.2).collect(),
            body_of_bone,
            filter,
            damping,
            subtrees,
            boxes,
            projected_deg: 0.0,
            time: 0.0,
        })
    }

    /// The description the ragdoll was built from.
    pub fn desc(&self) -> &RagdollDesc {
        &self.desc
    }

    /// The settings the ragdoll was built with.
    pub fn settings(&self) -> &SimSettings {
        &self.settings
    }

    /// Pairs of bodies (a < b) that never collide with each other (neighbours within two joints,
    /// or shapes overlapping at rest), for another engine to exclude the same.
    pub fn excluded_pairs(&self) -> Vec<(usize, usize)> {
        let n = self.filter.n;
        let mut out = Vec::new();
        for a in 0..n {
            for b in (a + 1)..n {
                if !self.filter.allowed[a * n + b] {
                    out.push((a, b));
                }
            }
        }
        out
    }

    /// Passive damping coefficient of each joint, N m s / rad (see [`SimSettings::joint_damping`]).
    pub fn joint_damping(&self) -> &[f32] {
        &self.damping
    }

    /// Number of bodies.
    pub fn body_count(&self) -> usize {
        self.bodies.len()
    }

    /// Simulated time since construction, seconds.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Places every body at the frame FK gives its bone for `local` (offset by `offset` in the
    /// world), and sets every velocity to zero.
    pub fn set_pose(
        &mut self,
        skeleton: &Skeleton,
        local: &[Transform],
        offset: Vec3,
    ) -> Result<()> {
        let mut model = vec![Affine3A::IDENTITY; skeleton.len()];
        rigkit::pose::local_to_model(skeleton, local, &mut model)?;
        for (i, b) in self.desc.bodies.iter().enumerate() {
            let (_, r, t) = model[b.bone_index].to_scale_rotation_translation();
            let body = &mut self.world.bodies[self.bodies[i]];
            body.set_position(pose_to(r.normalize(), t + offset), true);
            body.set_linvel(Vector::ZERO, true);
            body.set_angvel(Vector::ZERO, true);
        }
        Ok(())
    }

    /// Sets body `b`'s linear and angular velocity (world frame).
    pub fn set_velocity(&mut self, b: usize, linear: Vec3, angular: Vec3) {
        let body = &mut self.world.bodies[self.bodies[b]];
        body.set_linvel(vec_to(linear), true);
        body.set_angvel(vec_to(angular), true);
    }

    /// Advances the world by one step. Forces and torques added since the last step act during
    /// this one and are then cleared.
    pub fn step(&mut self) {
        for _ in 0..self.settings.limit_sweeps {
            self.limit_impulses();
        }
        if self.settings.limit_joints {
            self.limit_joints();
        }
        if self.settings.joint_damping > 0.0 {
            for (k, j) in self.desc.joints.iter().enumerate() {
                let wp = self.world.bodies[self.bodies[j.parent]].angvel();
                let wc = self.world.bodies[self.bodies[j.body]].angvel();
                let tau = (wc - wp) * -self.damping[k];
                self.world.bodies[self.bodies[j.body]].add_torque(tau, true);
                self.world.bodies[self.bodies[j.parent]].add_torque(-tau, true);
            }
        }
        self.world.step_with_events(&self.filter, &());
        for &h in &self.bodies {
            let b = &mut self.world.bodies[h];
            b.reset_forces(false);
            b.reset_torques(false);
        }
        if self.settings.limit_projection {
            self.project_limits();
        }
        self.time += self.settings.dt as f64;
    }

    /// Inverse world inertia of body `b` (from its description: principal moments turned by its
    /// principal frame and the body's rotation); zero for a pinned root.
    fn inverse_inertia(&self, b: usize) -> Mat3 {
        if self.settings.fixed_root && b == 0 {
            return Mat3::ZERO;
        }
        let d = &self.desc.bodies[b];
        let (r, _) = self.body_frame(b);
        let m = Mat3::from_quat(r * d.orientation());
        let inv = Vec3::from_array(d.inertia).map(|i| if i > 0.0 { 1.0 / i } else { 0.0 });
        m * Mat3::from_diagonal(inv) * m.transpose()
    }

    /// One Gauss-Seidel sweep of joint-limit impulses, applied to the bodies' angular velocities
    /// before a step. rapier's angular limit rows push along the plain axes of the joint frame,
    /// which stop moving the measured angle (2 atan2(q_i, w), [`crate::joint_angles`]) when the
    /// other axes have turned far, so a falling ragdoll overran its limits by tens of degrees.
    /// Here each angle's own gradient g (d angle / dt = g · (ω_child − ω_parent), from the
    /// quaternion's rate ½ ω ⊗ q) is the direction: when the angle would pass its limit within the
    /// step (or is past it), an equal and opposite angular impulse λ g on child and parent, with
    /// λ from the pair's inverse inertia along g, brings its rate to what reaches the limit at
    /// the end of the step (past it: a fifth of the excess back per step). Only impulses that push
    /// inwards are applied, so a joint within its limits and not heading out is untouched.
    pub fn limit_impulses(&mut self) {
        let dt = self.settings.dt;
        for k in 0..self.desc.joints.len() {
            let j = &self.desc.joints[k];
            if j.kind != JointKind::Spherical {
                continue;
            }
            let (parent, child) = (j.parent, j.body);
            let limits = j.limits_deg;
            let (pr, _) = self.body_frame(parent);
            let (cr, _) = self.body_frame(child);
            let rotation = JointRotation::new(j.frame().0, pr, cr);
            let mut inv = None;
            for (i, l) in limits.iter().enumerate() {
                let (lo, hi) = (l[0].to_radians(), l[1].to_radians());
                let (a, den) = rotation.angle(i);
                if den < 1e-12 {
                    continue;
                }
                let (_, wp) = self.body_velocity(parent);
                let (_, wc) = self.body_velocity(child);
                // Far from both limits for any rate the relative velocity allows: nothing to do.
                if rotation.far(a, den, lo, hi, (wc - wp).length() * dt) {
                    continue;
                }
                let g = rotation.gradient(i, den);
                let inv = *inv.get_or_insert_with(|| {
                    self.inverse_inertia(child) + self.inverse_inertia(parent)
                });
                let kinv = g.dot(inv * g);
                if kinv <= 1e-12 {
                    continue;
                }
                let rate = g.dot(wc - wp);
                let want = if a + rate * dt > hi {
                    let room = hi - a;
                    if room < 0.0 {
                        0.2 * room / dt
                    } else {
                        room / dt
                    }
                } else if a + rate * dt < lo {
                    let room = lo - a;
                    if room > 0.0 {
                        0.2 * room / dt
                    } else {
                        room / dt
                    }
                } else {
                    continue;
                };
                // Only inward: past hi the rate may only drop, past lo only rise.
                let dv = want - rate;
                if (a + rate * dt > hi && dv >= 0.0) || (a + rate * dt < lo && dv <= 0.0) {
                    continue;
                }
                let lambda = dv / kinv;
                let l = g * lambda;
                let (ic, ip) = (self.inverse_inertia(child), self.inverse_inertia(parent));
                let bc = &mut self.world.bodies[self.bodies[child]];
                bc.set_angvel(vec_to(wc + ic * l), true);
                let bp = &mut self.world.bodies[self.bodies[parent]];
                bp.set_angvel(vec_to(wp - ip * l), true);
            }
        }
    }

    /// Joint limits linearised for the coming step, solved by rapier with the contacts: for every
    /// angle of a spherical joint that may reach its limit within two steps, a joint between the
    /// same bodies whose X axis is the angle's own gradient g (both frames at the bodies' current
    /// rotation, so its measured angle is the rotation about g since the step began) and whose
    /// X limit is the room left, (limit − angle) / |g|. Other angles' limit joints are switched off.
    pub fn limit_joints(&mut self) {
        let dt = self.settings.dt;
        for k in 0..self.desc.joints.len() {
            let j = &self.desc.joints[k];
            if j.kind != JointKind::Spherical {
                continue;
            }
            let (parent, child) = (j.parent, j.body);
            let limits = j.limits_deg;
            let anchor = j.frame().1;
            let (pr, _) = self.body_frame(parent);
            let (cr, _) = self.body_frame(child);
            let rotation = JointRotation::new(j.frame().0, pr, cr);
            let (_, wp) = self.body_velocity(parent);
            let (_, wc) = self.body_velocity(child);
            let reach = (wc - wp).length() * 2.0 * dt;
            for (i, l) in limits.iter().enumerate() {
                let (lo, hi) = (l[0].to_radians(), l[1].to_radians());
                let (a, den) = rotation.angle(i);
                let range = if den > 1e-12 && rotation.far(a, den, lo, hi, reach) {
                    // Two steps at any rate the relative velocity allows stay inside.
                    None
                } else {
                    let g = if den > 1e-12 {
                        rotation.gradient(i, den)
                    } else {
                        Vec3::ZERO
                    };
                    let n = g.length();
                    let ahead = a + g.dot(wc - wp) * 2.0 * dt;
                    if n < 1e-6 {
                        None
                    } else if ahead > hi || a > hi {
                        Some((g / n, [-3.0, ((hi - a) / n).max(-3.0)]))
                    } else if ahead < lo || a < lo {
                        Some((g / n, [((lo - a) / n).min(3.0), 3.0]))
                    } else {
                        None
                    }
                };
                let h = self.limit_joints[k][i];
                match (range, h) {
                    (None, None) => {}
                    (None, Some(h)) => {
                        // No limit axis until it is needed again (touched only when switched).
                        if self.limit_active[k][i] {
                            self.limit_active[k][i] = false;
                            if let Some(joint) = self.world.impulse_joints.get_mut(h, false) {
                                joint.data.limit_axes = JointAxesMask::empty();
                            }
                        }
                    }
                    (Some((axis, r)), _) => {
                        let rot = Quat::from_rotation_arc(Vec3::X, axis);
                        let f1 = pose_to((pr.inverse() * rot).normalize(), anchor);
                        let f2 = pose_to((cr.inverse() * rot).normalize(), Vec3::ZERO);
                        let h = match h {
                            Some(h) => h,
                            None => {
                                let data = GenericJointBuilder::new(JointAxesMask::empty())
                                    .contacts_enabled(false)
                                    .build();
                                let h = self.world.impulse_joints.insert(
                                    self.bodies[parent],
                                    self.bodies[child],
                                    data,
                                    true,
                                );
                                self.limit_joints[k][i] = Some(h);
                                h
                            }
                        };
                        self.limit_active[k][i] = true;
                        if let Some(joint) = self.world.impulse_joints.get_mut(h, true) {
                            joint.data.set_local_frame1(f1);
                            joint.data.set_local_frame2(f2);
                            joint.data.set_limits(JointAxis::AngX, r);
                        }
                    }
                }
            }
        }
    }

    /// Puts every spherical joint whose angles are past their limits back onto them (a position
    /// projection after the step, as in position-based dynamics). The limits of
    /// [`crate::joint_angles`] are a box in the joint rotation's Rodrigues vector r = (x, y, z) / w
    /// (tan(a_i / 2) = r_i), so the nearest allowed rotation along r is r clamped to
    /// [tan(lo_i / 2), tan(hi_i / 2)] per axis. The child and every body below it turn rigidly
    /// about the joint's point (the child's origin) by the correction, so no other joint of the
    /// ragdoll is pulled apart; velocities are kept (the next step's limit rows and impulses stop
    /// what still heads out). Joints are visited parent-first, so each is measured on its
    /// corrected parent.
    pub fn project_limits(&mut self) {
        self.projected_deg = 0.0;
        for b in 1..self.bodies.len() {
            let Some((k, lo, hi)) = self.boxes[b] else {
                continue;
            };
            let j = &self.desc.joints[k];
            let (pr, _) = self.body_frame(j.parent);
            let (cr, origin) = self.body_frame(b);
            let JointRotation { f, q } = JointRotation::new(j.frame().0, pr, cr);
            if q.w < 1e-6 {
                continue;
            }
            let r = Vec3::new(q.x, q.y, q.z) / q.w;
            let clamped = r.clamp(lo, hi);
            if clamped == r {
                continue;
            }
            let q2 = Quat::from_xyzw(clamped.x, clamped.y, clamped.z, 1.0).normalize();
            let turn = ((f * q2) * cr.inverse()).normalize();
            self.projected_deg = self
                .projected_deg
                .max(turn.angle_between(Quat::IDENTITY).to_degrees());
            for i in 0..self.subtrees[b].len() {
                let d = self.subtrees[b][i];
                let (r, t) = self.body_frame(d);
                let pose = pose_to((turn * r).normalize(), origin + turn * (t - origin));
                self.world.bodies[self.bodies[d]].set_position(pose, true);
            }
        }
    }

    /// Largest turn [`Ragdoll::project_limits`] gave a joint at the end of the last step,
    /// degrees: how far the solved step had carried it past its limits.
    pub fn last_projection_deg(&self) -> f32 {
        self.projected_deg
    }

    /// World frame of body `b` (its bone's frame without scale): rotation and origin.
    pub fn body_frame(&self, b: usize) -> (Quat, Vec3) {
        let p = self.world.bodies[self.bodies[b]].position();
        (quat_from(p.rotation), vec_from(p.translation))
    }

    /// World centre of mass of body `b`.
    pub fn body_com(&self, b: usize) -> Vec3 {
        vec_from(self.world.bodies[self.bodies[b]].center_of_mass())
    }

    /// Linear velocity of body `b`'s centre of mass and its angular velocity (world frame).
    pub fn body_velocity(&self, b: usize) -> (Vec3, Vec3) {
        let body = &self.world.bodies[self.bodies[b]];
        (vec_from(body.linvel()), vec_from(body.angvel()))
    }

    /// Adds a world-frame torque on body `b` for the next step.
    pub fn add_torque(&mut self, b: usize, torque: Vec3) {
        self.world.bodies[self.bodies[b]].add_torque(vec_to(torque), true);
    }

    /// Adds a world-frame force at a world point of body `b` for the next step.
    pub fn add_force_at(&mut self, b: usize, force: Vec3, point: Vec3) {
        self.world.bodies[self.bodies[b]].add_force_at_point(vec_to(force), vec_to(point), true);
    }

    /// Adds a world-frame force at body `b`'s centre of mass for the next step.
    pub fn add_force(&mut self, b: usize, force: Vec3) {
        self.world.bodies[self.bodies[b]].add_force(vec_to(force), true);
    }

    /// Applies a world-frame impulse (N s) at a world point of body `b`, now.
    pub fn apply_impulse_at(&mut self, b: usize, impulse: Vec3, point: Vec3) {
        self.world.bodies[self.bodies[b]].apply_impulse_at_point(
            vec_to(impulse),
            vec_to(point),
            true,
        );
    }

    /// Drives joint `k` towards `target` (the child's rotation relative to its joint frame) with
    /// rapier's implicit joint motor: a spring of stiffness `kp` (N m / rad) and damping `kd`
    /// (N m s / rad) per axis, solved with the constraints so it is stable at any gain (the
    /// stable-PD idea), each axis' torque bounded by `max_torque`. The motor stays until changed
    /// or [`Ragdoll::release_motor`].
    pub fn set_motor(&mut self, k: usize, target: Quat, kp: f32, kd: f32, max_torque: f32) {
        let mut q = target.normalize();
        if q.w < 0.0 {
            q = -q;
        }
        let axes = match self.desc.joints[k].kind {
            JointKind::Spherical => 3,
            JointKind::Revolute => 1,
            JointKind::Fixed => return,
        };
        let units2 = self.desc.units_per_metre * self.desc.units_per_metre;
        let Some(joint) = self.world.impulse_joints.get_mut(self.joints[k], true) else {
            return;
        };
        for (i, axis) in [JointAxis::AngX, JointAxis::AngY, JointAxis::AngZ]
            .into_iter()
            .enumerate()
            .take(axes)
        {
            // rapier's motor measures 2 asin(q_i).
            let angle = 2.0 * [q.x, q.y, q.z][i].clamp(-1.0, 1.0).asin();
            joint.data.set_motor_model(axis, MotorModel::ForceBased);
            joint.data.set_motor(axis, angle, 0.0, kp, kd);
            joint.data.set_motor_max_force(axis, max_torque * units2);
        }
    }

    /// Drives joint `k` towards `target` (the child's rotation relative to its joint frame) with an
    /// implicit spring-damper solved with the step (stable at any gain, the aim of stable PD),
    /// measured from the target itself: a second joint between the same two bodies, with no
    /// locked axis, whose parent-side frame is the joint frame turned by `target`, and three
    /// angular motors towards its identity. The motors' error is then the small rotation from
    /// the target to the child (about the target frame's axes: to first order the log map of
    /// target⁻¹ × current, the shortest arc), not the joint's large angles about its rest axes,
    /// which rapier's per-axis measure (2 asin q_i) mixes up when several axes turn far.
    /// `target_velocity` is the target's angular velocity relative to the parent, in the target
    /// frame (rad/s); the damping pulls the relative velocity towards it. The joint's own limits
    /// stay on its rest frame. Revolute joints use their own motor ([`Ragdoll::set_motor`]).
    #[allow(clippy::too_many_arguments)]
    pub fn set_servo(
        &mut self,
        k: usize,
        target: Quat,
        target_velocity: Vec3,
        kp: f32,
        kd: f32,
        max_torque: f32,
    ) {
        let j = &self.desc.joints[k];
        match j.kind {
            JointKind::Fixed => return,
            JointKind::Revolute => return self.set_motor(k, target, kp, kd, max_torque),
            JointKind::Spherical => {}
        }
        let (fr, anchor) = j.frame();
        let frame1 = pose_to((fr * target).normalize(), anchor);
        let (parent, child) = (self.bodies[j.parent], self.bodies[j.body]);
        let units2 = self.desc.units_per_metre * self.desc.units_per_metre;
        let h = match self.servos[k] {
            Some(h) => h,
            None => {
                let data = GenericJointBuilder::new(JointAxesMask::empty())
                    .local_frame1(frame1)
                    .local_frame2(Pose::IDENTITY)
                    .contacts_enabled(false)
                    .build();
                let h = self.world.impulse_joints.insert(parent, child, data, true);
                self.servos[k] = Some(h);
                h
            }
        };
        if let Some(joint) = self.world.impulse_joints.get_mut(h, true) {
            joint.data.set_local_frame1(frame1);
            let v = target_velocity.to_array();
            for (i, axis) in [JointAxis::AngX, JointAxis::AngY, JointAxis::AngZ]
                .into_iter()
                .enumerate()
            {
                joint.data.set_motor_model(axis, MotorModel::ForceBased);
                joint.data.set_motor(axis, 0.0, v[i], kp, kd);
                joint.data.set_motor_max_force(axis, max_torque * units2);
            }
        }
    }

    /// Balance help (the "hand of God" of Raibert & Hodgins' and many trackers): an implicit
    /// spring-damper on all six axes from a kinematic frame to the root body, with linear
    /// stiffness `kp` (N/m), damping `kd` (N s/m), angular stiffness `kp_ang` (N m/rad) and
    /// damping `kd_ang`, bounded by `max_force` (N) and `max_torque` (N m) per axis. Zero gains
    /// turn it off. Move its frame with [`Ragdoll::set_help_target`].
    #[allow(clippy::too_many_arguments)]
    pub fn set_help(
        &mut self,
        kp: f32,
        kd: f32,
        kp_ang: f32,
        kd_ang: f32,
        max_force: f32,
        max_torque: f32,
    ) {
        let u = self.desc.units_per_metre;
        if self.help.is_none() {
            let p = *self.world.bodies[self.bodies[0]].position();
            let anchor = self
                .world
                .bodies
                .insert(RigidBodyBuilder::kinematic_position_based().pose(p));
            let data = GenericJointBuilder::new(JointAxesMask::empty())
                .contacts_enabled(false)
                .build();
            let j = self
                .world
                .impulse_joints
                .insert(anchor, self.bodies[0], data, true);
            self.help = Some((anchor, j));
        }
        let Some((_, j)) = self.help else { return };
        if let Some(joint) = self.world.impulse_joints.get_mut(j, true) {
            for axis in [JointAxis::LinX, JointAxis::LinY, JointAxis::LinZ] {
                joint.data.set_motor_model(axis, MotorModel::ForceBased);
                joint.data.set_motor(axis, 0.0, 0.0, kp, kd);
                joint.data.set_motor_max_force(axis, max_force * u);
            }
            for axis in [JointAxis::AngX, JointAxis::AngY, JointAxis::AngZ] {
                joint.data.set_motor_model(axis, MotorModel::ForceBased);
                joint.data.set_motor(axis, 0.0, 0.0, kp_ang, kd_ang);
                joint.data.set_motor_max_force(axis, max_torque * u * u);
            }
        }
    }

    /// Where the balance help pulls the root body's frame to at the end of the next step.
    pub fn set_help_target(&mut self, rotation: Quat, origin: Vec3) {
        if let Some((anchor, _)) = self.help {
            self.world.bodies[anchor].set_next_kinematic_position(pose_to(rotation, origin));
        }
    }

    /// Turns the balance help off (its joint is removed).
    pub fn clear_help(&mut self) {
        if let Some((anchor, j)) = self.help.take() {
            self.world.impulse_joints.remove(j, true);
            self.world.bodies.remove(
                anchor,
                &mut self.world.islands,
                &mut self.world.colliders,
                &mut self.world.impulse_joints,
                &mut self.world.multibody_joints,
                &mut self.world.soft_bodies,
                true,
            );
        }
    }

    /// Turns joint `k`'s motor (and its servo of [`Ragdoll::set_servo`]) off.
    pub fn release_motor(&mut self, k: usize) {
        let servo = self.servos[k];
        for h in std::iter::once(self.joints[k]).chain(servo) {
            if let Some(joint) = self.world.impulse_joints.get_mut(h, true) {
                for axis in [JointAxis::AngX, JointAxis::AngY, JointAxis::AngZ] {
                    joint.data.set_motor(axis, 0.0, 0.0, 0.0, 0.0);
                    joint.data.set_motor_max_force(axis, 0.0);
                }
            }
        }
    }

    /// Angles of joint `k` (radians about its frame's X, Y, Z; see [`crate::joint_angles`]).
    pub fn joint_angles(&self, k: usize) -> [f32; 3] {
        let j = &self.desc.joints[k];
        let (pr, _) = self.body_frame(j.parent);
        let (cr, _) = self.body_frame(j.body);
        joint_angles(j.frame().0, pr, cr)
    }

    /// Largest amount by which any joint angle is outside its limits, degrees (0 when none is).
    pub fn worst_limit_excess_deg(&self) -> (f32, usize) {
        let mut worst = (0.0f32, 0usize);
        for k in 0..self.desc.joints.len() {
            let a = self.joint_angles(k);
            let j = &self.desc.joints[k];
            let axes = match j.kind {
                JointKind::Revolute => 1,
                JointKind::Spherical => 3,
                JointKind::Fixed => 0,
            };
            for (i, l) in j.limits_deg.iter().enumerate().take(axes) {
                let d = a[i].to_degrees();
                let excess = (l[0] - d).max(d - l[1]).max(0.0);
                if excess > worst.0 {
                    worst = (excess, k);
                }
            }
        }
        worst
    }

    /// Whole-ragdoll centre of mass.
    pub fn com(&self) -> Vec3 {
        let mut sum = Vec3::ZERO;
        for (i, b) in self.desc.bodies.iter().enumerate() {
            sum += self.body_com(i) * b.mass;
        }
        sum / self.desc.total_mass()
    }

    /// Velocity of the whole ragdoll's centre of mass.
    pub fn com_velocity(&self) -> Vec3 {
        let mut sum = Vec3::ZERO;
        for (i, b) in self.desc.bodies.iter().enumerate() {
            sum += self.body_velocity(i).0 * b.mass;
        }
        sum / self.desc.total_mass()
    }

    /// Fastest speed of any point of any body, m/s: for a capsule, the faster end of its axis plus
    /// |ω| × radius (a bound within the radius' share); for a box, |v| + |ω| × half diagonal.
    pub fn max_speed(&self) -> f32 {
        let mut m = 0.0f32;
        for (i, b) in self.desc.bodies.iter().enumerate() {
            let (v, w) = self.body_velocity(i);
            let speed = match b.shape {
                Shape::Capsule {
                    radius,
                    half_length,
                } => {
                    let (r, _) = self.body_frame(i);
                    let axis = r * b.orientation() * Vec3::Y * half_length;
                    (v + w.cross(axis))
                        .length()
                        .max((v - w.cross(axis)).length())
                        + w.length() * radius
                }
                Shape::Box { half_extents } => {
                    v.length() + w.length() * Vec3::from_array(half_extents).length()
                }
            };
            m = m.max(speed);
        }
        m / self.desc.units_per_metre
    }

    /// Fastest linear speed of any body's centre of mass, m/s.
    pub fn max_com_speed(&self) -> f32 {
        (0..self.bodies.len())
            .map(|i| self.body_velocity(i).0.length())
            .fold(0.0, f32::max)
            / self.desc.units_per_metre
    }

    /// Lowest point of any body's shape (world Y).
    pub fn lowest_point(&self) -> f32 {
        let mut lo = f32::MAX;
        for (i, b) in self.desc.bodies.iter().enumerate() {
            let (r, t) = self.body_frame(i);
            let c = t + r * b.center();
            lo = lo.min(c.y - b.shape.support_down(r * b.orientation()));
        }
        lo
    }

    /// Writes the simulated pose as a local pose: bones with a body take its frame (with their
    /// rest scale), bones without one keep `base` (the clip's or the rest pose).
    pub fn write_pose(
        &self,
        skeleton: &Skeleton,
        base: &[Transform],
        out: &mut [Transform],
    ) -> Result<()> {
        if base.len() != skeleton.len() || out.len() != skeleton.len() {
            return Err(Error::invalid(
                "pose",
                format!(
                    "{} / {} transforms for {} joints",
                    base.len(),
                    out.len(),
                    skeleton.len()
                ),
            ));
        }
        let mut model = vec![Affine3A::IDENTITY; skeleton.len()];
        for j in 0..skeleton.len() {
            let parent = skeleton.parent(j).map(|p| model[p]);
            match self.body_of_bone[j] {
                Some(b) => {
                    let (r, t) = self.body_frame(b);
                    let m = Affine3A::from_scale_rotation_translation(self.scales[j], r, t);
                    model[j] = m;
                    let local = match parent {
                        Some(p) => p.inverse() * m,
                        None => m,
                    };
                    out[j] = Transform::from_matrix(Mat4::from(local));
                }
                None => {
                    out[j] = base[j];
                    let m = base[j].to_affine();
                    model[j] = match parent {
                        Some(p) => p * m,
                        None => m,
                    };
                }
            }
        }
        Ok(())
    }
}

/// A spherical joint's rotation, its angles ([`crate::joint_angles`]'s measure) and what
/// [`Ragdoll::limit_impulses`] and [`Ragdoll::limit_joints`] need of them. From the joint frame
/// on the parent and the parent's and the child's rotations: f = pr × frame, q = f⁻¹ × cr
/// (w ≥ 0); for axis i a_i = 2 atan2(q_i, w), den_i = w² + q_i² (a_i's gradient is undefined
/// near 0), and the world gradient g_i with d a_i / dt = g_i · (ω_child − ω_parent), from the
/// quaternion's rate dq = ½ (0, e) ⊗ q = ½ (−e·u, w e + e × u).
struct JointRotation {
    f: Quat,
    q: Quat,
}

impl JointRotation {
    fn new(frame: Quat, pr: Quat, cr: Quat) -> JointRotation {
        let f = (pr * frame).normalize();
        let mut q = (f.inverse() * cr).normalize();
        if q.w < 0.0 {
            q = -q;
        }
        JointRotation { f, q }
    }

    /// a_i and den_i.
    fn angle(&self, i: usize) -> (f32, f32) {
        let u = self.q.xyz()[i];
        (2.0 * u.atan2(self.q.w), self.q.w * self.q.w + u * u)
    }

    /// Whether angle `a` (with `den`) stays strictly inside [lo, hi] over a relative turn of
    /// `turn` radians (|ω_child − ω_parent| × the time looked ahead) in any direction: the rate
    /// of a_i is at most |ω_child − ω_parent| / sqrt(den_i) (the rate of the angle of the
    /// 2-vector (w, q_i), whose length is sqrt(den_i), with |(dw, dq_i)| ≤ |dq| = ½ |ω|), with
    /// a margin for rounding, so a joint this says is far would have been left alone anyway.
    fn far(&self, a: f32, den: f32, lo: f32, hi: f32, turn: f32) -> bool {
        let reach = turn / den.sqrt() * 1.01 + 1e-6;
        a - reach > lo && a + reach < hi
    }

    /// g_i (den_i > 0).
    fn gradient(&self, i: usize, den: f32) -> Vec3 {
        let q = self.q;
        let u = Vec3::new(q.x, q.y, q.z);
        let mut g = Vec3::ZERO;
        for (c, e) in [Vec3::X, Vec3::Y, Vec3::Z].into_iter().enumerate() {
            let dw = -0.5 * e.dot(u);
            let dv = 0.5 * (q.w * e + e.cross(u));
            g[c] = 2.0 * (q.w * dv[i] - u[i] * dw) / den;
        }
        self.f * g
    }
}

fn neighbour_filter(
    desc: &RagdollDesc,
    frames: &[(Quat, Vec3, Vec3)],
    enabled: bool,
) -> NeighbourFilter {
    let n = desc.bodies.len();
    let mut allowed = vec![true; n * n];
    // Graph distance ≤ 2 through the body tree.
    let parent = |i: usize| desc.bodies[i].parent;
    for a in 0..n {
        allowed[a * n + a] = false;
        let mut near = vec![a];
        if let Some(p) = parent(a) {
            near.push(p);
            if let Some(g) = parent(p) {
                near.push(g);
            }
            for (s, body) in desc.bodies.iter().enumerate() {
                if body.parent == Some(p) {
                    near.push(s);
                }
            }
        }
        for b in near {
            allowed[a * n + b] = false;
            allowed[b * n + a] = false;
        }
    }
    // Shapes that overlap at rest (as capsule segments).
    let seg = |i: usize| {
        let b = &desc.bodies[i];
        let (r, t, _) = frames[b.bone_index];
        let c = t + r * b.center();
        let axis = r * b.orientation() * Vec3::Y;
        match b.shape {
            Shape::Capsule {
                radius,
                half_length,
            } => (c - axis * half_length, c + axis * half_length, radius),
            Shape::Box { half_extents } => (c, c, Vec3::from_array(half_extents).max_element()),
        }
    };
    for a in 0..n {
        for b in (a + 1)..n {
            let (a0, a1, ra) = seg(a);
            let (b0, b1, rb) = seg(b);
            if segment_distance(a0, a1, b0, b1) < ra + rb {
                allowed[a * n + b] = false;
                allowed[b * n + a] = false;
            }
        }
    }
    NeighbourFilter {
        n,
        allowed,
        enabled,
    }
}

/// Distance between segments [p0, p1] and [q0, q1] (sampled finely enough for a filter).
fn segment_distance(p0: Vec3, p1: Vec3, q0: Vec3, q1: Vec3) -> f32 {
    let mut best = f32::MAX;
    const K: usize = 16;
    for i in 0..=K {
        let p = p0.lerp(p1, i as f32 / K as f32);
        let d = q1 - q0;
        let t = if d.length_squared() > 0.0 {
            ((p - q0).dot(d) / d.length_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        best = best.min((q0 + d * t - p).length());
    }
    best
}
