//! Dual quaternion skinning's arithmetic in lanes, for any [`Lanes`] register: the running-sum
//! blend with its hemisphere rule and the point and vector transforms of `dual_quat::Blended`,
//! with their operations in their order. `dual_quat_avx2` (eight lanes) and `dual_quat_avx512`
//! (sixteen) differ only in how they put the quaternions and weights of a group into lanes.

use super::lanes::{LaneTransform, Lanes};

/// One blended dual quaternion `r + ε d` (`r = (u, w)`, `d = (d, dw)`) per lane, and
/// `s = 2 / |r|²`: `dual_quat::Blended` in lanes.
pub(super) struct Motion<L> {
    u: [L; 3],
    w: L,
    d: [L; 3],
    dw: L,
    s: L,
}

/// `a × b` as glam's `Vec3A::cross` computes each component: `a.y b.z - a.z b.y`, ...
///
/// # Safety
/// The CPU has `L`'s instruction set.
#[inline(always)]
unsafe fn cross<L: Lanes>(a: &[L; 3], b: &[L; 3]) -> [L; 3] {
    // SAFETY: the caller's (# Safety).
    unsafe {
        [
            a[1].mul(b[2]).sub(a[2].mul(b[1])),
            a[2].mul(b[0]).sub(a[0].mul(b[2])),
            a[0].mul(b[1]).sub(a[1].mul(b[0])),
        ]
    }
}

impl<L: Lanes> Motion<L> {
    /// The running-sum blend of `dual_quat::blend4` and its `s`, over `width` influences (at
    /// least one): `influence(k)` is influence `k`'s real part, dual part (components x, y, z, w
    /// in lanes) and weight. Each later weight takes the sign of its quaternion's dot with the
    /// sum so far (Blender's hemisphere rule).
    ///
    /// # Safety
    /// The CPU has `L`'s instruction set.
    #[inline(always)]
    pub(super) unsafe fn blend(
        width: usize,
        mut influence: impl FnMut(usize) -> ([L; 4], [L; 4], L),
    ) -> Motion<L> {
        // SAFETY: the caller's (# Safety).
        unsafe {
            let ([qx, qy, qz, qw], [ex, ey, ez, ew], w) = influence(0);
            let [mut rx, mut ry, mut rz, mut rw] = [qx.mul(w), qy.mul(w), qz.mul(w), qw.mul(w)];
            let [mut dx, mut dy, mut dz, mut dw] = [ex.mul(w), ey.mul(w), ez.mul(w), ew.mul(w)];
            for k in 1..width {
                let ([qx, qy, qz, qw], [ex, ey, ez, ew], w) = influence(k);
                let dot = (rx.mul(qx).add(ry.mul(qy))).add(rz.mul(qz).add(rw.mul(qw)));
                let w = w.copysign(dot);
                (rx, ry, rz, rw) = (
                    rx.add(qx.mul(w)),
                    ry.add(qy.mul(w)),
                    rz.add(qz.mul(w)),
                    rw.add(qw.mul(w)),
                );
                (dx, dy, dz, dw) = (
                    dx.add(ex.mul(w)),
                    dy.add(ey.mul(w)),
                    dz.add(ez.mul(w)),
                    dw.add(ew.mul(w)),
                );
            }
            let s = L::splat(2.0).div((rx.mul(rx).add(ry.mul(ry))).add(rz.mul(rz).add(rw.mul(rw))));
            Motion {
                u: [rx, ry, rz],
                w: rw,
                d: [dx, dy, dz],
                dw,
                s,
            }
        }
    }
}

impl<L: Lanes> LaneTransform<L> for Motion<L> {
    /// `p + s (w c + u × c - dw u)` with `c = u × p + d`.
    ///
    /// # Safety
    /// The CPU has `L`'s instruction set (the trait's contract).
    #[inline(always)]
    unsafe fn point(&self, p: [L; 3]) -> [L; 3] {
        // SAFETY: the caller's (# Safety).
        unsafe {
            let up = cross(&self.u, &p);
            let c = [0, 1, 2].map(|i| up[i].add(self.d[i]));
            let uc = cross(&self.u, &c);
            [0, 1, 2].map(|i| {
                p[i].add(
                    (c[i].mul(self.w).add(uc[i]))
                        .sub(self.u[i].mul(self.dw))
                        .mul(self.s),
                )
            })
        }
    }

    /// The rotation alone: `v + s (w c + u × c)` with `c = u × v`.
    ///
    /// # Safety
    /// The CPU has `L`'s instruction set (the trait's contract).
    #[inline(always)]
    unsafe fn normal(&self, v: [L; 3]) -> [L; 3] {
        // SAFETY: the caller's (# Safety).
        unsafe {
            let c = cross(&self.u, &v);
            let uc = cross(&self.u, &c);
            [0, 1, 2].map(|i| v[i].add(c[i].mul(self.w).add(uc[i]).mul(self.s)))
        }
    }
}
