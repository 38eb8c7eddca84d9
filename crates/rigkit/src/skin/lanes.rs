//! The arithmetic the lane kernels share, written once over a register of `f32` lanes.
//!
//! [`Lanes`] is the handful of operations the skinning kernels do per lane (add, multiply,
//! divide, square root, copysign, a masked scale) plus their packed-point load and store; it is
//! implemented for `__m256` (eight lanes, `lanes_avx2`) and `__m512` (sixteen, `lanes_avx512`).
//! The kernels' arithmetic (`dual_quat_lanes`, `linear_lanes`) and the loop over a block's groups
//! ([`skin_groups`]) are generic over it; what stays per instruction set is how the palette and
//! the influences get into lanes. Every method is one IEEE operation per lane (no fused
//! multiply-add), so a generic kernel does the same operations in the same order for either
//! width and gives the bits of the 4-lane baseline.
//!
//! Everything here is `#[inline(always)]` and carries no `target_feature` of its own: it is
//! inlined into the `#[target_feature]` kernel that calls it and compiled with that kernel's
//! features.

use super::deform::{group_starts, Block};

/// A register of [`Lanes::LANES`] `f32` lanes.
///
/// # Safety
/// Every method needs the CPU to have the register's instruction set (AVX2 for `__m256`,
/// AVX-512F for `__m512`); the kernels check it once before calling in (`crate::cpu`).
pub(super) trait Lanes: Copy {
    /// Vertices per register.
    const LANES: usize;

    /// `x` in every lane.
    ///
    /// # Safety
    /// The CPU has the register's instruction set.
    unsafe fn splat(x: f32) -> Self;

    /// `self + b` per lane.
    ///
    /// # Safety
    /// The CPU has the register's instruction set.
    unsafe fn add(self, b: Self) -> Self;

    /// `self - b` per lane.
    ///
    /// # Safety
    /// The CPU has the register's instruction set.
    unsafe fn sub(self, b: Self) -> Self;

    /// `self * b` per lane (rounded, never fused with a neighbouring add).
    ///
    /// # Safety
    /// The CPU has the register's instruction set.
    unsafe fn mul(self, b: Self) -> Self;

    /// `self / b` per lane.
    ///
    /// # Safety
    /// The CPU has the register's instruction set.
    unsafe fn div(self, b: Self) -> Self;

    /// The square root per lane.
    ///
    /// # Safety
    /// The CPU has the register's instruction set.
    unsafe fn sqrt(self) -> Self;

    /// `self`'s magnitude with `sign`'s sign bit, per lane (glam's `Vec4::copysign`).
    ///
    /// # Safety
    /// The CPU has the register's instruction set.
    unsafe fn copysign(self, sign: Self) -> Self;

    /// Each of `v` times `rcp` in the lanes where `0 < rcp < ∞`, `+0` in the others (the last
    /// step of glam's `normalize_or_zero`).
    ///
    /// # Safety
    /// The CPU has the register's instruction set.
    unsafe fn scale_or_zero(v: [Self; 3], rcp: Self) -> [Self; 3];

    /// Loads [`Lanes::LANES`] packed `[x, y, z]` points as x, y, z in lanes.
    ///
    /// # Safety
    /// The CPU has the register's instruction set; `p` is valid for reading `3 * LANES` floats.
    unsafe fn load_xyz(p: *const f32) -> [Self; 3];

    /// Stores x, y, z in lanes as [`Lanes::LANES`] packed points (the inverse of
    /// [`Lanes::load_xyz`]).
    ///
    /// # Safety
    /// The CPU has the register's instruction set; `p` is valid for writing `3 * LANES` floats.
    unsafe fn store_xyz(p: *mut f32, v: [Self; 3]);
}

/// A blended transform of one vertex per lane, as a kernel's `Blend` is for one vertex.
pub(super) trait LaneTransform<L: Lanes> {
    /// The transformed points.
    ///
    /// # Safety
    /// The CPU has `L`'s instruction set.
    unsafe fn point(&self, p: [L; 3]) -> [L; 3];

    /// The transformed normals (or directions).
    ///
    /// # Safety
    /// The CPU has `L`'s instruction set.
    unsafe fn normal(&self, n: [L; 3]) -> [L; 3];
}

/// Skins a block of at least [`Lanes::LANES`] vertices, one group of `LANES` at a time:
/// `blend(v)` is the transform of the group starting at vertex `v`, applied to its positions and
/// (when the block has them) normals. Groups as [`group_starts`] lays them out.
///
/// # Safety
/// The CPU has `L`'s instruction set; `b` holds at least `L::LANES` vertices and, when it has
/// normals, as many normals and output normals as positions.
#[inline(always)]
pub(super) unsafe fn skin_groups<L: Lanes, T: LaneTransform<L>>(
    b: Block<'_>,
    mut blend: impl FnMut(usize) -> T,
) {
    let n = b.positions.len();
    let (ps, out) = (
        b.positions.as_ptr() as *const f32,
        b.out_positions.as_mut_ptr() as *mut f32,
    );
    let (ns, out_n) = (
        b.normals.as_ptr() as *const f32,
        b.out_normals.as_mut_ptr() as *mut f32,
    );
    let normals = !b.normals.is_empty();
    for v in group_starts(n, L::LANES) {
        let m = blend(v);
        // SAFETY: `v + LANES <= n`, and every buffer holds `n` vertices of three floats (the
        // normals' buffers when `normals`); the CPU has `L`'s instruction set (# Safety).
        unsafe {
            L::store_xyz(out.add(3 * v), m.point(L::load_xyz(ps.add(3 * v))));
            if normals {
                L::store_xyz(out_n.add(3 * v), m.normal(L::load_xyz(ns.add(3 * v))));
            }
        }
    }
}
