//! Linear blend skinning's transform in lanes, for any [`Lanes`] register: the blended matrix of
//! one vertex per lane applied as `Linear::point` and `Linear::normal` apply it (glam's
//! `Mat3A * Vec3A` and `normalize_or_zero`), with their operations in their order.
//! `linear_avx2` and `linear_avx512` differ in how they blend the matrices into lanes.

use super::lanes::{LaneTransform, Lanes};

/// One blended affine matrix per lane: its columns `x`, `y`, `z` and translation `t`, three
/// coordinates each.
pub(super) struct Affine<L> {
    pub(super) x: [L; 3],
    pub(super) y: [L; 3],
    pub(super) z: [L; 3],
    pub(super) t: [L; 3],
}

impl<L: Lanes> Affine<L> {
    /// `Mat3A * Vec3A` per row: `(x_axis x + y_axis y) + z_axis z`.
    ///
    /// # Safety
    /// The CPU has `L`'s instruction set.
    #[inline(always)]
    unsafe fn rotate(&self, [px, py, pz]: [L; 3]) -> [L; 3] {
        // SAFETY: the caller's (# Safety).
        unsafe {
            [0, 1, 2].map(|i| (self.x[i].mul(px).add(self.y[i].mul(py))).add(self.z[i].mul(pz)))
        }
    }
}

impl<L: Lanes> LaneTransform<L> for Affine<L> {
    /// # Safety
    /// The CPU has `L`'s instruction set (the trait's contract).
    #[inline(always)]
    unsafe fn point(&self, p: [L; 3]) -> [L; 3] {
        // SAFETY: the caller's (# Safety).
        unsafe {
            let r = self.rotate(p);
            [0, 1, 2].map(|i| r[i].add(self.t[i]))
        }
    }

    /// # Safety
    /// The CPU has `L`'s instruction set (the trait's contract).
    #[inline(always)]
    unsafe fn normal(&self, n: [L; 3]) -> [L; 3] {
        // SAFETY: the caller's (# Safety).
        unsafe { normalize_or_zero(self.rotate(n)) }
    }
}

/// glam's `Vec3A::normalize_or_zero` in lanes: `v / sqrt((x² + y²) + z²)` when that reciprocal
/// is finite and positive, else zero.
///
/// # Safety
/// The CPU has `L`'s instruction set.
#[inline(always)]
unsafe fn normalize_or_zero<L: Lanes>([x, y, z]: [L; 3]) -> [L; 3] {
    // SAFETY: the caller's (# Safety).
    unsafe {
        let rcp = L::splat(1.0).div((x.mul(x).add(y.mul(y))).add(z.mul(z)).sqrt());
        L::scale_or_zero([x, y, z], rcp)
    }
}
