//! Squash and stretch: a volume-preserving scale, `s` along an axis and `1/√s` across it, driven
//! by motion: a joint stretches with its speed and squashes when it decelerates at ground contact.
//!
//! Two places to apply it: on the skeleton ([`apply_to_joint`]: the joint's local scale, which
//! its children inherit and glTF exports as a scale track), or on a mesh after skinning
//! ([`squash_mesh`]: a linear stretch about a centre, then an optional ground plane that the
//! mesh may not pass, with the volume the plane took given back across the axis).

use glam::{DMat3, DVec3, Mat3, Vec3};

use crate::error::{Error, Result};
use crate::expressive::Frames;
use crate::skeleton::Skeleton;

/// `(1/√s, s, 1/√s)` permuted so that `s` is on local axis `axis` (0 = x, 1 = y, 2 = z); the
/// product of the three is 1 (computed in f64).
pub fn axis_scale(s: f32, axis: usize) -> Vec3 {
    let across = (1.0 / (s as f64).sqrt()) as f32;
    let mut v = Vec3::splat(across);
    v[axis.min(2)] = s;
    v
}

/// The matrix that scales by `s` along the unit `axis` and by `1/√s` across it (determinant 1).
pub fn stretch_matrix(axis: Vec3, s: f32) -> Mat3 {
    let a = axis.as_dvec3().normalize_or_zero();
    let s = s as f64;
    let across = 1.0 / s.sqrt();
    let aat = DMat3::from_cols(a * a.x, a * a.y, a * a.z);
    (aat * s + (DMat3::IDENTITY - aat) * across).as_mat3()
}

/// How motion turns into stretch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SquashStretch {
    /// Stretch per unit of speed along the axis (seconds per model unit): `s = 1 + k·|v|`.
    pub stretch_per_speed: f32,
    /// Squash per unit of upward acceleration while near the ground (s² per unit):
    /// `s ← s / (1 + k·a⁺)`.
    pub squash_per_acceleration: f32,
    /// Height of the ground (model units, Y up); the joint counts as in contact within
    /// `contact_height` of it.
    pub ground: f32,
    /// The joint counts as in contact within this height of the ground, model units.
    pub contact_height: f32,
    /// `s` stays within `[min, max]`.
    pub min: f32,
    /// Largest `s`.
    pub max: f32,
}

impl Default for SquashStretch {
    fn default() -> Self {
        SquashStretch {
            stretch_per_speed: 0.1,
            squash_per_acceleration: 0.02,
            ground: 0.0,
            contact_height: 0.1,
            min: 0.5,
            max: 2.0,
        }
    }
}

impl SquashStretch {
    /// Checks the settings (finite, `0 < min ≤ 1 ≤ max`, gains and contact height not negative).
    pub fn validate(&self) -> Result<()> {
        let ok = [
            self.stretch_per_speed,
            self.squash_per_acceleration,
            self.ground,
            self.contact_height,
            self.min,
            self.max,
        ]
        .iter()
        .all(|v| v.is_finite())
            && self.stretch_per_speed >= 0.0
            && self.squash_per_acceleration >= 0.0
            && self.contact_height >= 0.0
            && self.min > 0.0
            && self.min <= 1.0
            && self.max >= 1.0;
        if !ok {
            return Err(Error::invalid(
                "squash and stretch",
                format!("{self:?}: gains must be >= 0 and 0 < min <= 1 <= max"),
            ));
        }
        Ok(())
    }

    /// Stretch factor at each point of `path` (frames `dt` apart): stretched by the speed,
    /// squashed by upward acceleration (a landing) while within the contact height.
    pub fn factors(&self, path: &[Vec3], dt: f32) -> Result<Vec<f32>> {
        self.validate()?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::invalid(
                "squash and stretch",
                "frame time must be positive",
            ));
        }
        let n = path.len();
        let at = |i: isize| path[i.clamp(0, n as isize - 1) as usize];
        Ok((0..n as isize)
            .map(|i| {
                let v = (at(i + 1) - at(i - 1)) / (2.0 * dt);
                let a = (at(i + 1) - 2.0 * at(i) + at(i - 1)) / (dt * dt);
                let mut s = 1.0 + self.stretch_per_speed * v.length();
                if at(i).y - self.ground <= self.contact_height {
                    s /= 1.0 + self.squash_per_acceleration * a.y.max(0.0);
                }
                s.clamp(self.min, self.max)
            })
            .collect())
    }
}

/// Squash and stretch on `joint` of `frames`: its local scale becomes the animated scale times
/// [`axis_scale`] on local axis `axis`, driven by the joint's model-space path. Returns the
/// factor `s` at each frame.
pub fn apply_to_joint(
    frames: &mut Frames,
    skeleton: &Skeleton,
    joint: usize,
    axis: usize,
    settings: &SquashStretch,
) -> Result<Vec<f32>> {
    if joint >= frames.joint_count || axis > 2 {
        return Err(Error::invalid(
            "squash and stretch",
            format!("joint {joint} or axis {axis} is out of range"),
        ));
    }
    let model = frames.model(skeleton)?;
    let j = frames.joint_count;
    let path: Vec<Vec3> = (0..frames.len())
        .map(|k| Vec3::from(model[k * j + joint].translation))
        .collect();
    let s = settings.factors(&path, frames.frame_time)?;
    for (k, &sk) in s.iter().enumerate() {
        let t = &mut frames.pose_mut(k)[joint];
        t.scale *= axis_scale(sk, axis);
    }
    Ok(s)
}

/// Signed volume enclosed by a triangle mesh (positive for outward, counter-clockwise faces),
/// in f64: the sum of the tetrahedra from the origin.
pub fn signed_volume(positions: &[Vec3], indices: &[u32]) -> f64 {
    indices
        .chunks_exact(3)
        .map(|t| {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| positions[i as usize].as_dvec3());
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

/// A mesh squash after skinning: stretch `s` along the unit `axis` about `center`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshSquash {
    /// Centre of the deformation, model space.
    pub center: Vec3,
    /// Unit axis of the stretch, model space.
    pub axis: Vec3,
    /// Stretch factor along `axis` (1: none).
    pub s: f32,
    /// A ground plane `y = ground` the mesh may not pass: vertices below move up onto it, and
    /// the mesh is widened across `axis` until the enclosed volume is back.
    pub ground: Option<f32>,
}

/// Deforms `positions` (a closed mesh with `indices`) in place: the linear stretch keeps the
/// volume exactly (determinant 1); after a ground clamp the volume is restored by scaling
/// across the axis about `center` by `√(V₀/V₁)` (heights along a vertical axis are kept, so
/// the contact stays on the ground). Returns the enclosed volume before and after.
pub fn squash_mesh(
    positions: &mut [Vec3],
    indices: &[u32],
    job: &MeshSquash,
) -> Result<(f64, f64)> {
    if !(job.s.is_finite() && job.s > 0.0 && job.axis.is_finite() && job.axis.length() > 0.0) {
        return Err(Error::invalid(
            "mesh squash",
            format!("stretch {} must be positive and the axis non-zero", job.s),
        ));
    }
    if let Some(&bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
        return Err(Error::invalid(
            "mesh squash",
            format!("index {bad} is out of range"),
        ));
    }
    let v0 = signed_volume(positions, indices);
    let m = stretch_matrix(job.axis, job.s);
    for p in positions.iter_mut() {
        *p = job.center + m * (*p - job.center);
    }
    if let Some(g) = job.ground {
        let mut clamped = false;
        for p in positions.iter_mut() {
            if p.y < g {
                p.y = g;
                clamped = true;
            }
        }
        let v1 = signed_volume(positions, indices);
        if clamped && v1.abs() > 0.0 && v0 / v1 > 0.0 {
            let k = (v0 / v1).sqrt();
            let a = job.axis.as_dvec3().normalize();
            let c = job.center.as_dvec3();
            for p in positions.iter_mut() {
                let d = p.as_dvec3() - c;
                let along = a * d.dot(a);
                *p = (c + along + (d - along) * k).as_vec3();
            }
        }
    }
    Ok((v0, signed_volume(positions, indices)))
}

/// A UV sphere of `radius` at `center` (`rings` ≥ 2, `segments` ≥ 3), closed and outward-facing:
/// the bouncing ball of the demos and tests.
pub fn uv_sphere(
    center: Vec3,
    radius: f32,
    rings: usize,
    segments: usize,
) -> (Vec<Vec3>, Vec<u32>) {
    let (rings, segments) = (rings.max(2), segments.max(3));
    let mut p = vec![center + Vec3::Y * radius];
    for r in 1..rings {
        let phi = std::f64::consts::PI * r as f64 / rings as f64;
        for s in 0..segments {
            let th = 2.0 * std::f64::consts::PI * s as f64 / segments as f64;
            let d = DVec3::new(phi.sin() * th.cos(), phi.cos(), phi.sin() * th.sin());
            p.push(center + d.as_vec3() * radius);
        }
    }
    p.push(center - Vec3::Y * radius);
    let last = (p.len() - 1) as u32;
    let ring = |r: usize, s: usize| (1 + (r - 1) * segments + s % segments) as u32;
    let mut idx = Vec::new();
    for s in 0..segments {
        idx.extend([0, ring(1, s + 1), ring(1, s)]);
        idx.extend([last, ring(rings - 1, s), ring(rings - 1, s + 1)]);
    }
    for r in 1..rings - 1 {
        for s in 0..segments {
            let (a, b, c, d) = (
                ring(r, s),
                ring(r, s + 1),
                ring(r + 1, s),
                ring(r + 1, s + 1),
            );
            idx.extend([a, b, d, a, d, c]);
        }
    }
    (p, idx)
}

/// The bouncing ball: height of a ball of `radius` dropped from `height` above the ground with
/// restitution `e` (each bounce's speed times `e`), at times `k·dt` for `count` frames.
pub fn bouncing_ball_path(height: f32, radius: f32, e: f32, dt: f32, count: usize) -> Vec<Vec3> {
    let g = 9.81f64;
    let (mut y, mut v) = ((height + radius) as f64, 0.0f64);
    let h = dt as f64 / 16.0;
    let mut out = Vec::with_capacity(count);
    for _ in 0..count {
        out.push(Vec3::new(0.0, y as f32, 0.0));
        for _ in 0..16 {
            v -= g * h;
            y += v * h;
            if y < radius as f64 && v < 0.0 {
                y = 2.0 * radius as f64 - y;
                v = -v * e as f64;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_scales_multiply_to_one() {
        for s in [0.5f32, 0.8, 1.0, 1.3, 2.0] {
            for axis in 0..3 {
                let v = axis_scale(s, axis);
                assert!((v.x as f64 * v.y as f64 * v.z as f64 - 1.0).abs() < 1e-6);
            }
            let m = stretch_matrix(Vec3::new(1.0, 2.0, 0.5), s);
            assert!((m.determinant() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn sphere_volume_is_kept_through_stretch_and_ground() {
        let (mut p, idx) = uv_sphere(Vec3::new(0.0, 0.45, 0.0), 0.5, 32, 64);
        let v_exact = 4.0 / 3.0 * std::f64::consts::PI * 0.125;
        let v0 = signed_volume(&p, &idx);
        assert!((v0 - v_exact).abs() / v_exact < 0.01, "{v0} vs {v_exact}");
        let job = MeshSquash {
            center: Vec3::new(0.0, 0.45, 0.0),
            axis: Vec3::Y,
            s: 0.7,
            ground: Some(0.0),
        };
        let (a, b) = squash_mesh(&mut p, &idx, &job).unwrap();
        assert!((b - a).abs() / a < 1e-4, "{a} -> {b}");
        assert!(p.iter().all(|q| q.y >= 0.0));
        assert!(squash_mesh(&mut p, &idx, &MeshSquash { s: 0.0, ..job }).is_err());
    }
}
