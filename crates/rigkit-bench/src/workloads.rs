//! The workloads of the performance targets (issues 2 and 5) and their plain scalar baselines:
//! shared by the criterion benches and `rigkit bench`, so both measure the same.
//!
//! The scalar baselines are the textbook loops (plain `f32` arithmetic, no SIMD types, no
//! unrolling, a fresh binary search per key lookup): the ratio to them shows what the fast paths
//! buy on this machine, measured in the same run.

use glam::{Affine3A, Quat, Vec3};

use rigkit::anim::{blend, Clip, Interpolation, Layer, SamplingCache, Track, DEFAULT_THRESHOLD};
use rigkit::error::Result;
use rigkit::math::Transform;
use rigkit::pose::local_to_model;
use rigkit::rng::Rng;
use rigkit::skeleton::{JointDef, Skeleton};
use rigkit::skin::{palette, Influences, Method, Skin, SkinningJob};

/// A point of the cube [-1, 1)³.
fn vec3(rng: &mut Rng) -> Vec3 {
    Vec3::new(rng.symmetric(), rng.symmetric(), rng.symmetric())
}

/// A rotation, not uniform but spread (the workloads need variety, not a distribution).
fn quat(rng: &mut Rng) -> Quat {
    Quat::from_xyzw(
        rng.symmetric(),
        rng.symmetric(),
        rng.symmetric(),
        rng.symmetric() + 1.5,
    )
    .normalize()
}

/// A skinning job: random rigid palette, `width` random weights per vertex, unit normals.
pub struct SkinningWorkload {
    /// Skinning matrices, one per joint.
    pub palette: Vec<Affine3A>,
    /// Joint indices and weights, `width` per vertex.
    pub influences: Influences,
    /// Rest positions, one per vertex.
    pub positions: Vec<Vec3>,
    /// Rest normals, one per vertex.
    pub normals: Vec<Vec3>,
    /// Deformed positions, one per vertex.
    pub out_positions: Vec<Vec3>,
    /// Deformed normals, one per vertex.
    pub out_normals: Vec<Vec3>,
}

impl SkinningWorkload {
    /// Issue 2's case is `new(65_536, 4, 64)`.
    pub fn new(vertices: usize, width: usize, joints: usize) -> Result<Self> {
        let mut rng = Rng(0x5eed_0001);
        let palette = (0..joints)
            .map(|_| Affine3A::from_rotation_translation(quat(&mut rng), vec3(&mut rng)))
            .collect();
        let js = (0..vertices * width)
            .map(|_| (rng.next_f32() * joints as f32) as u16 % joints as u16)
            .collect();
        let ws = (0..vertices * width)
            .map(|_| rng.next_f32() + 0.01)
            .collect();
        let influences = Influences::new(width, js, ws, joints)?;
        let positions = (0..vertices).map(|_| vec3(&mut rng)).collect();
        let normals = (0..vertices)
            .map(|_| vec3(&mut rng).normalize_or(Vec3::Y))
            .collect();
        let zero = vec![Vec3::ZERO; vertices];
        Ok(SkinningWorkload {
            palette,
            influences,
            positions,
            normals,
            out_positions: zero.clone(),
            out_normals: zero,
        })
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// A [`SkinningJob`] on the current rayon pool.
    pub fn run(&mut self, method: Method) -> Result<()> {
        SkinningJob {
            method,
            palette: &self.palette,
            influences: &self.influences,
            positions: &self.positions,
            normals: &self.normals,
            out_positions: &mut self.out_positions,
            out_normals: &mut self.out_normals,
            threads: rayon::current_num_threads(),
        }
        .run()
    }

    /// The scalar baseline of [`Method::Linear`]: per vertex, sum the weighted 3×4 matrices, then
    /// transform the point and the normal and renormalise the normal.
    pub fn run_scalar_lbs(&mut self) {
        let w = self.influences.width();
        let rows: Vec<[[f32; 4]; 3]> = self.palette.iter().map(rows_of).collect();
        let (js, ws) = (self.influences.joints(), self.influences.weights());
        for v in 0..self.positions.len() {
            let mut m = [[0.0f32; 4]; 3];
            for k in 0..w {
                let (j, wk) = (js[v * w + k] as usize, ws[v * w + k]);
                for r in 0..3 {
                    for c in 0..4 {
                        m[r][c] += wk * rows[j][r][c];
                    }
                }
            }
            let (p, n) = (self.positions[v].to_array(), self.normals[v].to_array());
            let mut op = [0.0f32; 3];
            let mut on = [0.0f32; 3];
            for r in 0..3 {
                op[r] = m[r][0] * p[0] + m[r][1] * p[1] + m[r][2] * p[2] + m[r][3];
                on[r] = m[r][0] * n[0] + m[r][1] * n[1] + m[r][2] * n[2];
            }
            let len = (on[0] * on[0] + on[1] * on[1] + on[2] * on[2]).sqrt();
            self.out_positions[v] = Vec3::from_array(op);
            self.out_normals[v] = Vec3::from_array(on.map(|x| x / len));
        }
    }

    /// The scalar baseline of [`Method::DualQuat`] (rigid palette): convert the palette to dual
    /// quaternions, blend them with the running-sum sign rule, normalise, rotate and translate.
    pub fn run_scalar_dqs(&mut self) {
        let w = self.influences.width();
        let dqs: Vec<([f32; 4], [f32; 4])> = self
            .palette
            .iter()
            .map(|m| {
                let q = Quat::from_mat3a(&m.matrix3).normalize().to_array();
                let t = [m.translation.x, m.translation.y, m.translation.z, 0.0];
                (q, qmul(t, q).map(|x| 0.5 * x))
            })
            .collect();
        let (js, ws) = (self.influences.joints(), self.influences.weights());
        for v in 0..self.positions.len() {
            let mut real = [0.0f32; 4];
            let mut dual = [0.0f32; 4];
            for k in 0..w {
                let (q, d) = &dqs[js[v * w + k] as usize];
                let dot = real[0] * q[0] + real[1] * q[1] + real[2] * q[2] + real[3] * q[3];
                let wk = if dot < 0.0 {
                    -ws[v * w + k]
                } else {
                    ws[v * w + k]
                };
                for i in 0..4 {
                    real[i] += wk * q[i];
                    dual[i] += wk * d[i];
                }
            }
            let len =
                (real[0] * real[0] + real[1] * real[1] + real[2] * real[2] + real[3] * real[3])
                    .sqrt();
            let rn = real.map(|x| x / len);
            let dn = dual.map(|x| x / len);
            let t = qmul(dn, [-rn[0], -rn[1], -rn[2], rn[3]]);
            let p = qrotate(rn, self.positions[v].to_array());
            self.out_positions[v] =
                Vec3::new(p[0] + 2.0 * t[0], p[1] + 2.0 * t[1], p[2] + 2.0 * t[2]);
            self.out_normals[v] = Vec3::from_array(qrotate(rn, self.normals[v].to_array()));
        }
    }
}

fn rows_of(m: &Affine3A) -> [[f32; 4]; 3] {
    let c = m.matrix3.to_cols_array_2d();
    let t = m.translation;
    [
        [c[0][0], c[1][0], c[2][0], t.x],
        [c[0][1], c[1][1], c[2][1], t.y],
        [c[0][2], c[1][2], c[2][2], t.z],
    ]
}

/// Quaternion product `a b`, components `[x, y, z, w]`.
fn qmul(a: [f32; 4], b: [f32; 4]) -> [f32; 4] {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

fn qrotate(q: [f32; 4], v: [f32; 3]) -> [f32; 3] {
    let r = qmul(
        qmul(q, [v[0], v[1], v[2], 0.0]),
        [-q[0], -q[1], -q[2], q[3]],
    );
    [r[0], r[1], r[2]]
}

/// A random tree of `joints` joints (each parented to one of the previous eight) and a random
/// local pose with scale, for forward kinematics.
pub struct FkWorkload {
    /// The joint tree.
    pub skeleton: Skeleton,
    /// Local pose, one per joint.
    pub local: Vec<Transform>,
    /// Model-space matrices, one per joint (the output).
    pub model: Vec<Affine3A>,
}

impl FkWorkload {
    /// Issue 2's case is `new(67)`.
    pub fn new(joints: usize) -> Result<Self> {
        let mut rng = Rng(0x5eed_0002);
        let defs = (0..joints)
            .map(|i| JointDef {
                name: format!("j{i}"),
                parent: (i > 0).then(|| i - 1 - ((rng.next_f32() * 8.0) as usize).min(i - 1)),
                rest: Transform::IDENTITY,
            })
            .collect();
        let skeleton = Skeleton::new(defs)?;
        let local = (0..joints)
            .map(|_| Transform {
                translation: vec3(&mut rng),
                rotation: quat(&mut rng),
                scale: Vec3::splat(0.9 + 0.2 * rng.next_f32()),
            })
            .collect();
        Ok(FkWorkload {
            skeleton,
            local,
            model: vec![Affine3A::IDENTITY; joints],
        })
    }

    /// [`local_to_model`] into `model`.
    pub fn run(&mut self) -> Result<()> {
        local_to_model(&self.skeleton, &self.local, &mut self.model)
    }

    /// Scalar baseline: TRS to a 3×4 matrix and a 3×4 product per joint, in plain `f32`.
    pub fn run_scalar(&mut self, out: &mut [[[f32; 4]; 3]]) {
        for (i, l) in self.local.iter().enumerate() {
            let [x, y, z, w] = l.rotation.to_array();
            let s = l.scale.to_array();
            let r = [
                [
                    1.0 - 2.0 * (y * y + z * z),
                    2.0 * (x * y - w * z),
                    2.0 * (x * z + w * y),
                ],
                [
                    2.0 * (x * y + w * z),
                    1.0 - 2.0 * (x * x + z * z),
                    2.0 * (y * z - w * x),
                ],
                [
                    2.0 * (x * z - w * y),
                    2.0 * (y * z + w * x),
                    1.0 - 2.0 * (x * x + y * y),
                ],
            ];
            let t = l.translation.to_array();
            let mut m = [[0.0f32; 4]; 3];
            for row in 0..3 {
                for c in 0..3 {
                    m[row][c] = r[row][c] * s[c];
                }
                m[row][3] = t[row];
            }
            let parent = self.skeleton.parents()[i];
            out[i] = if parent == Skeleton::NO_PARENT {
                m
            } else {
                let p = out[parent as usize];
                let mut o = [[0.0f32; 4]; 3];
                for row in 0..3 {
                    for c in 0..4 {
                        o[row][c] = p[row][0] * m[0][c] + p[row][1] * m[1][c] + p[row][2] * m[2][c];
                    }
                    o[row][3] += p[row][3];
                }
                o
            };
        }
    }
}

/// A clip of `joints` joints with linear translation, rotation and scale tracks keyed at
/// `rate` Hz for `seconds`, played forward in steps of `step` seconds.
pub struct SamplingWorkload {
    /// The clip sampled.
    pub clip: Clip,
    /// The forward-sampling cache of `clip`.
    pub cache: SamplingCache,
    /// Sampled local pose, one per joint.
    pub pose: Vec<Transform>,
    /// Time of the next sample, seconds.
    pub time: f32,
    /// Seconds between samples.
    pub step: f32,
}

impl SamplingWorkload {
    /// Issue 2's case is `new(67, 120.0, 10.0, 1.0 / 60.0)`.
    pub fn new(joints: usize, rate: f32, seconds: f32, step: f32) -> Result<Self> {
        let mut rng = Rng(0x5eed_0003);
        let keys = (rate * seconds) as usize + 1;
        let times: Vec<f32> = (0..keys).map(|k| k as f32 / rate).collect();
        let mut translations = Vec::new();
        let mut rotations = Vec::new();
        let mut scales = Vec::new();
        for j in 0..joints as u32 {
            // Smooth random walks, as captured motion is.
            let (mut t, mut q, mut s) = (vec3(&mut rng), quat(&mut rng), Vec3::ONE);
            let (mut tv, mut qv, mut sv) = (
                Vec::with_capacity(keys),
                Vec::with_capacity(keys),
                Vec::with_capacity(keys),
            );
            for _ in 0..keys {
                t += vec3(&mut rng) * 0.01;
                q = (Quat::from_scaled_axis(vec3(&mut rng) * 0.05) * q).normalize();
                s = (s + vec3(&mut rng) * 0.001).clamp(Vec3::splat(0.5), Vec3::splat(2.0));
                tv.push(t);
                qv.push(q);
                sv.push(s);
            }
            translations.push(Track::new(j, Interpolation::Linear, times.clone(), tv)?);
            rotations.push(Track::new(j, Interpolation::Linear, times.clone(), qv)?);
            scales.push(Track::new(j, Interpolation::Linear, times.clone(), sv)?);
        }
        let clip = Clip::new("bench", joints, translations, rotations, scales)?;
        let cache = SamplingCache::new(&clip);
        Ok(SamplingWorkload {
            clip,
            cache,
            pose: vec![Transform::IDENTITY; joints],
            time: 0.0,
            step,
        })
    }

    fn advance(&mut self) -> f32 {
        self.time = self.clip.wrap_time(self.time + self.step);
        self.time
    }

    /// Advances the time by `step` (wrapping) and samples there with the cache.
    pub fn run(&mut self) -> Result<()> {
        let t = self.advance();
        self.clip.sample(t, &mut self.cache, &mut self.pose)
    }

    /// Scalar baseline: per track, a binary search for the key and a plain lerp / slerp.
    pub fn run_scalar(&mut self) {
        let t = self.advance();
        sample_scalar(&self.clip, t, &mut self.pose);
    }
}

/// The plain sampler: per track, a binary search for the key, then a textbook lerp or slerp
/// (`acos`, `sin`) in `f32` (linear tracks only, as the workloads have).
fn sample_scalar(clip: &Clip, t: f32, pose: &mut [Transform]) {
    let find = |times: &[f32]| {
        let k = times.partition_point(|&x| x <= t).clamp(1, times.len() - 1) - 1;
        (
            k,
            ((t - times[k]) / (times[k + 1] - times[k])).clamp(0.0, 1.0),
        )
    };
    let lerp = |a: Vec3, b: Vec3, u: f32| {
        Vec3::new(
            a.x + (b.x - a.x) * u,
            a.y + (b.y - a.y) * u,
            a.z + (b.z - a.z) * u,
        )
    };
    for tr in clip.translations() {
        let (k, u) = find(&tr.times);
        pose[tr.joint as usize].translation = lerp(tr.values[k], tr.values[k + 1], u);
    }
    for tr in clip.scales() {
        let (k, u) = find(&tr.times);
        pose[tr.joint as usize].scale = lerp(tr.values[k], tr.values[k + 1], u);
    }
    for tr in clip.rotations() {
        let (k, u) = find(&tr.times);
        pose[tr.joint as usize].rotation = slerp_scalar(tr.values[k], tr.values[k + 1], u);
    }
}

/// Textbook slerp in plain `f32`: shortest arc, `acos` and `sin`, lerp for nearly equal keys.
fn slerp_scalar(a: Quat, b: Quat, u: f32) -> Quat {
    let (a, mut b) = (a.to_array(), b.to_array());
    let mut d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
    if d < 0.0 {
        b = b.map(|x| -x);
        d = -d;
    }
    let (wa, wb) = if d > 0.9995 {
        (1.0 - u, u)
    } else {
        let theta = d.acos();
        let s = theta.sin();
        (((1.0 - u) * theta).sin() / s, (u * theta).sin() / s)
    };
    let q = [0, 1, 2, 3].map(|i| wa * a[i] + wb * b[i]);
    let len = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    Quat::from_array(q.map(|x| x / len))
}

/// Issue 5's character: a 67-joint binary tree (ozz-animation's sample character size) with
/// three 1 s clips keyed at 30 Hz on every joint (T, R, S), blended 0.5 / 0.3 / 0.2, then FK and
/// a skinning palette over every joint. Played forward at 60 Hz.
pub struct LayersWorkload {
    /// The joint tree.
    pub skeleton: Skeleton,
    /// The three clips blended.
    pub clips: Vec<Clip>,
    /// The skin whose palette the frame builds.
    pub skin: Skin,
    /// Blend weight of each clip.
    pub weights: [f32; 3],
    caches: Vec<SamplingCache>,
    poses: Vec<Vec<Transform>>,
    blended: Vec<Transform>,
    model: Vec<Affine3A>,
    palette: Vec<Affine3A>,
    time: f32,
}

impl LayersWorkload {
    /// Joints of the synthetic character.
    pub const JOINTS: usize = 67;

    /// The synthetic 67-joint character.
    pub fn new() -> Result<Self> {
        let n = Self::JOINTS;
        let joints = (0..n).map(|i| JointDef {
            name: format!("j{i}"),
            parent: (i > 0).then(|| (i - 1) / 2),
            rest: Transform::from_translation_rotation(
                Vec3::new(0.0, 0.1, 0.0),
                Quat::from_rotation_z(0.05 * i as f32),
            ),
        });
        let skeleton = Skeleton::new(joints.collect())?;
        let clips = [0.0, 1.0, 2.0]
            .iter()
            .map(|&seed| layer_clip(seed, n))
            .collect::<Result<Vec<_>>>()?;
        let model = rigkit::pose::rest_model_pose(&skeleton);
        let skin = Skin::new(
            "all",
            (0..n as u32).collect(),
            model.iter().map(|m| m.inverse()).collect(),
            n,
        )?;
        Self::with(skeleton, clips, skin)
    }

    /// The same frame on another character: three clips of `skeleton`, and its skin.
    pub fn with(skeleton: Skeleton, clips: Vec<Clip>, skin: Skin) -> Result<Self> {
        if clips.len() != 3 {
            return Err(rigkit::Error::invalid(
                "layers workload",
                format!("{} clips, expected 3", clips.len()),
            ));
        }
        let rest = skeleton.rest_pose().to_vec();
        let poses = clips
            .iter()
            .map(|c| c.sample_pose(&rest, c.start() + 0.37 * c.duration()))
            .collect::<Result<Vec<_>>>()?;
        Ok(LayersWorkload {
            caches: clips.iter().map(SamplingCache::new).collect(),
            clips,
            weights: [0.5, 0.3, 0.2],
            poses,
            blended: rest,
            model: vec![Affine3A::IDENTITY; skeleton.len()],
            palette: vec![Affine3A::IDENTITY; skin.len()],
            skin,
            skeleton,
            time: 0.0,
        })
    }

    /// The blend alone, of the three clips' poses as last sampled.
    pub fn run_blend(&mut self) -> Result<()> {
        let w = self.weights;
        let layers = [
            Layer::new(&self.poses[0], w[0]),
            Layer::new(&self.poses[1], w[1]),
            Layer::new(&self.poses[2], w[2]),
        ];
        blend(
            self.skeleton.rest_pose(),
            &layers,
            DEFAULT_THRESHOLD,
            &mut self.blended,
        )
    }

    /// Scalar baseline of the blend: successive slerps and lerps, one layer after another
    /// (`out = slerp(out, layer, w / Σw)`), as simple engines blend.
    pub fn run_blend_scalar(&mut self) {
        let mut total = 0.0;
        for (pose, &w) in self.poses.iter().zip(&self.weights) {
            total += w;
            let u = w / total;
            for (o, p) in self.blended.iter_mut().zip(pose) {
                o.translation = o.translation.lerp(p.translation, u);
                o.rotation = slerp_scalar(o.rotation, p.rotation, u);
                o.scale = o.scale.lerp(p.scale, u);
            }
        }
    }

    fn advance(&mut self) -> f32 {
        self.time += 1.0 / 60.0;
        self.time
    }

    /// One frame: sample the three clips (looping) into the rest pose, blend, FK, palette.
    pub fn run_frame(&mut self) -> Result<()> {
        let t = self.advance();
        let rest = self.skeleton.rest_pose();
        for ((c, cache), pose) in self.clips.iter().zip(&mut self.caches).zip(&mut self.poses) {
            pose.copy_from_slice(rest);
            c.sample(c.wrap_time(t), cache, pose)?;
        }
        self.run_blend()?;
        local_to_model(&self.skeleton, &self.blended, &mut self.model)?;
        palette(&self.skin, &self.model, &mut self.palette)
    }

    /// Scalar baseline of the frame: the plain sampler and successive-slerp blending, then the
    /// same FK and palette.
    pub fn run_frame_scalar(&mut self) -> Result<()> {
        let t = self.advance();
        let rest = self.skeleton.rest_pose();
        for (c, pose) in self.clips.iter().zip(&mut self.poses) {
            pose.copy_from_slice(rest);
            sample_scalar(c, c.wrap_time(t), pose);
        }
        self.run_blend_scalar();
        local_to_model(&self.skeleton, &self.blended, &mut self.model)?;
        palette(&self.skin, &self.model, &mut self.palette)
    }
}

/// A 1 s clip keyed at 30 Hz on every joint: translation, rotation and scale.
fn layer_clip(seed: f32, joints: usize) -> Result<Clip> {
    let times: Vec<f32> = (0..=30).map(|k| k as f32 / 30.0).collect();
    let track = |j: usize, f: &dyn Fn(f32) -> Vec3| {
        Track::new(
            j as u32,
            Interpolation::Linear,
            times.clone(),
            times.iter().map(|&t| f(t)).collect(),
        )
    };
    let tr = (0..joints).map(|j| {
        track(j, &|t| {
            Vec3::new(0.0, 0.1 + 0.01 * (t * 5.0 + seed * j as f32).sin(), 0.0)
        })
    });
    let sc = (0..joints).map(|j| track(j, &|t| Vec3::splat(1.0 + 0.01 * (t + seed).cos())));
    let rot = (0..joints).map(|j| {
        let v = times.iter().map(|&t| {
            Quat::from_euler(
                glam::EulerRot::XYZ,
                (t * 6.0 + seed + j as f32).sin(),
                0.3 * t,
                seed,
            )
        });
        Track::new(j as u32, Interpolation::Linear, times.clone(), v.collect())
    });
    Clip::new(
        format!("clip{seed}"),
        joints,
        tr.collect::<Result<_>>()?,
        rot.collect::<Result<_>>()?,
        sc.collect::<Result<_>>()?,
    )
}

/// Skinning on real meshes (issue 24): every skinned mesh of `gltf/KayKit_Knight.glb` and the
/// procedural humanoid ([`rigkit::procedural::humanoid`], default detail), each with its own
/// influences and a palette of a real pose (KayKit: its first clip at 0.5 s; the humanoid: its
/// rest pose with the left elbow bent 90° about x). One call skins them all.
pub struct RealMeshes {
    /// One job per mesh (its palette, influences, rest positions and normals, outputs).
    pub meshes: Vec<SkinningWorkload>,
    /// Where each mesh comes from, e.g. `KayKit_Knight.glb: Knight_Body`.
    pub names: Vec<String>,
}

impl RealMeshes {
    /// The meshes, from the data folder `data`.
    pub fn new(data: &std::path::Path) -> Result<Self> {
        use rigkit::io::{load, LoadOptions};
        let asset = load(data.join("gltf/KayKit_Knight.glb"), &LoadOptions::default())?;
        let mut pose = asset.skeleton.rest_pose().to_vec();
        if let Some(clip) = asset.clips.first() {
            let mut cache = SamplingCache::new(clip);
            clip.sample(clip.start() + 0.5, &mut cache, &mut pose)?;
        }
        let mut model = vec![Affine3A::IDENTITY; pose.len()];
        local_to_model(&asset.skeleton, &pose, &mut model)?;
        let mut meshes = Vec::new();
        let mut names = Vec::new();
        for mesh in &asset.meshes {
            let Some(s) = mesh.skin else { continue };
            let skin = &asset.skins[s];
            let mut pal = vec![Affine3A::IDENTITY; skin.len()];
            palette(skin, &model, &mut pal)?;
            names.push(format!("KayKit_Knight.glb: {}", mesh.name));
            meshes.push(Self::job(
                pal,
                mesh.influences.clone(),
                &mesh.positions,
                &mesh.normals,
            ));
        }
        let human = rigkit::procedural::humanoid(rigkit::procedural::HumanoidDetail::default())?;
        let mut pose = human.skeleton.rest_pose().to_vec();
        if let Some(elbow) = human.skeleton.find("forearm.l") {
            pose[elbow].rotation = Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
        }
        let mut model = vec![Affine3A::IDENTITY; pose.len()];
        local_to_model(&human.skeleton, &pose, &mut model)?;
        let mut pal = vec![Affine3A::IDENTITY; human.skin.len()];
        palette(&human.skin, &model, &mut pal)?;
        names.push("procedural humanoid".into());
        meshes.push(Self::job(
            pal,
            human.mesh.influences.clone(),
            &human.mesh.positions,
            &human.mesh.normals,
        ));
        Ok(RealMeshes { meshes, names })
    }

    fn job(
        palette: Vec<Affine3A>,
        influences: Influences,
        positions: &[Vec3],
        normals: &[Vec3],
    ) -> SkinningWorkload {
        // A mesh without normals skins the position as its normal (the same work).
        let normals = if normals.len() == positions.len() {
            normals.to_vec()
        } else {
            positions.iter().map(|p| p.normalize_or(Vec3::Y)).collect()
        };
        let zero = vec![Vec3::ZERO; positions.len()];
        SkinningWorkload {
            palette,
            influences,
            positions: positions.to_vec(),
            normals,
            out_positions: zero.clone(),
            out_normals: zero,
        }
    }

    /// Vertices over every mesh.
    pub fn vertex_count(&self) -> usize {
        self.meshes.iter().map(SkinningWorkload::vertex_count).sum()
    }

    /// Every mesh, [`SkinningWorkload::run`] on the current rayon pool.
    pub fn run(&mut self, method: Method) -> Result<()> {
        self.meshes.iter_mut().try_for_each(|m| m.run(method))
    }
}
