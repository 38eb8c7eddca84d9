//! The lane arithmetic of the AVX2 and AVX-512 skinning kernels, written once.
//!
//! [`lane_kernels!`] is a template in the spirit of glam's generated SIMD variants. Invoked once
//! per instruction set (in `lanes_avx2` for `__m256`, eight vertices per register, and in
//! `lanes_avx512` for `__m512`, sixteen), it writes that instruction set's copy of what the
//! kernels share:
//!
//! - `Motion`: the dual quaternion blend with the hemisphere rule (`Motion::blend`) and its
//!   action on points and normals, as `dual_quat::blend4` and `dual_quat::Blended` do it;
//! - `Turn`: centre-of-rotation skinning of a rigid palette (`cor::rigid_vertex` in lanes), for
//!   `cor_avx2` and `cor_avx512`;
//! - `Affine`: a matrix and translation per lane, applied to points and to normals (glam's
//!   `Mat3A * Vec3A` and `normalize_or_zero`), as `Linear` does it;
//! - `skin_groups`: the loop over a block's groups of vertices, with the packed-point loads and
//!   stores.
//!
//! How palette entries and weights get into lanes stays in the per-instruction-set kernels
//! (`dual_quat_avx2`, `dual_quat_avx512`, `linear_avx2`, `linear_avx512`, `cor_avx2`,
//! `cor_avx512`): that is where the two instruction sets differ.
//!
//! Every generated function carries the instruction set's `#[target_feature]`, and the lane
//! operations are the `std::arch` intrinsics themselves, passed in by name, so nothing between a
//! kernel and its instructions is compiled without the features. (A `Lanes` trait whose
//! `#[inline(always)]` methods had no `target_feature` of their own was tried: its intrinsics were
//! not inlined into the kernels, see `docs/bench/structure.md`.) Each operation is one IEEE
//! operation per lane, in the order of the scalar or 4-lane baseline, so every build gives the
//! same bits: `Motion` and `Affine` never fuse a multiply-add (their baseline is the SSE2 build's
//! arithmetic); `Turn` fuses exactly where `cor::rigid_vertex` calls `mul_add`, which rounds
//! once on every target.

/// Writes one instruction set's copy of the shared lane arithmetic into the invoking module.
///
/// `features` is the `target_feature` list of every generated function, `register` the register
/// type, `lanes` its `f32` lanes. `add`, `sub`, `mul`, `div`, `sqrt` and `splat` name the
/// intrinsics for one IEEE operation per lane; `copysign(magnitude, sign)` and
/// `div_if_positive(num, den)` (`num / den` where `den > 0`, else `+0`) and
/// `scale_or_zero(v, rcp)` (each of `v` times `rcp` where `0 < rcp < ∞`, else `+0`) name functions
/// of the invoking module with the same features; `load_xyz(p)` and `store_xyz(p, [x, y, z])`
/// name its `unsafe` packed-point load and store of `lanes` points.
macro_rules! lane_kernels {
    (
        features: $features:literal,
        register: $V:ty,
        lanes: $lanes:literal,
        add: $add:ident,
        sub: $sub:ident,
        mul: $mul:ident,
        fma: $fma:ident,
        fms: $fms:ident,
        div: $div:ident,
        sqrt: $sqrt:ident,
        splat: $splat:ident,
        copysign: $copysign:ident,
        div_if_positive: $div_if_positive:ident,
        scale_or_zero: $scale_or_zero:ident,
        load_xyz: $load_xyz:ident,
        store_xyz: $store_xyz:ident $(,)?
    ) => {
        /// Vertices per register.
        pub(super) const LANES: usize = $lanes;

        /// `a × b` as glam's `Vec3A::cross` computes each component: `a.y b.z - a.z b.y`, ...
        #[inline]
        #[target_feature(enable = $features)]
        fn cross(a: &[$V; 3], b: &[$V; 3]) -> [$V; 3] {
            [
                $sub($mul(a[1], b[2]), $mul(a[2], b[1])),
                $sub($mul(a[2], b[0]), $mul(a[0], b[2])),
                $sub($mul(a[0], b[1]), $mul(a[1], b[0])),
            ]
        }

        /// One blended dual quaternion `r + ε d` (`r = (u, w)`, `d = (d, dw)`) per lane, and
        /// `s = 2 / |r|²`: `dual_quat::Blended` in lanes, with its operations in its order.
        pub(super) struct Motion {
            u: [$V; 3],
            w: $V,
            d: [$V; 3],
            dw: $V,
            s: $V,
        }

        impl Motion {
            /// The running-sum blend of `dual_quat::blend4` and its `s`: `influence(k)` is
            /// influence `k` of the lanes' vertices, as the real and dual parts (components in
            /// lanes) and the weight. Each weight after the first takes the sign of the dot
            /// product of its quaternion with the sum so far (the hemisphere rule). `W` is the
            /// influence width, 0 when only `width` knows it.
            #[inline]
            #[target_feature(enable = $features)]
            pub(super) fn blend<const W: usize>(
                width: usize,
                influence: impl Fn(usize) -> ([$V; 4], [$V; 4], $V),
            ) -> Motion {
                let width = if W == 0 { width } else { W };
                // One call of `influence` in the loop, so that it inlines (two, one for the first
                // influence and one in the loop, kept the AVX2 gather out of line).
                let zero = $splat(0.0);
                let [mut rx, mut ry, mut rz, mut rw] = [zero; 4];
                let [mut dx, mut dy, mut dz, mut dw] = [zero; 4];
                for k in 0..width {
                    let ([qx, qy, qz, qw], [ex, ey, ez, ew], w) = influence(k);
                    if k == 0 {
                        // The first influence as it is: no sum yet whose hemisphere to match.
                        [rx, ry, rz, rw] = [$mul(qx, w), $mul(qy, w), $mul(qz, w), $mul(qw, w)];
                        [dx, dy, dz, dw] = [$mul(ex, w), $mul(ey, w), $mul(ez, w), $mul(ew, w)];
                        continue;
                    }
                    let dot = $add(
                        $add($mul(rx, qx), $mul(ry, qy)),
                        $add($mul(rz, qz), $mul(rw, qw)),
                    );
                    let w = $copysign(w, dot);
                    (rx, ry, rz, rw) = (
                        $add(rx, $mul(qx, w)),
                        $add(ry, $mul(qy, w)),
                        $add(rz, $mul(qz, w)),
                        $add(rw, $mul(qw, w)),
                    );
                    (dx, dy, dz, dw) = (
                        $add(dx, $mul(ex, w)),
                        $add(dy, $mul(ey, w)),
                        $add(dz, $mul(ez, w)),
                        $add(dw, $mul(ew, w)),
                    );
                }
                let s = $div(
                    $splat(2.0),
                    $add(
                        $add($mul(rx, rx), $mul(ry, ry)),
                        $add($mul(rz, rz), $mul(rw, rw)),
                    ),
                );
                Motion {
                    u: [rx, ry, rz],
                    w: rw,
                    d: [dx, dy, dz],
                    dw,
                    s,
                }
            }

            /// `p + s (w c + u × c - dw u)` with `c = u × p + d`.
            #[inline]
            #[target_feature(enable = $features)]
            pub(super) fn point(&self, p: [$V; 3]) -> [$V; 3] {
                let up = cross(&self.u, &p);
                let c = [0, 1, 2].map(|i| $add(up[i], self.d[i]));
                let uc = cross(&self.u, &c);
                [0, 1, 2].map(|i| {
                    $add(
                        p[i],
                        $mul(
                            $sub($add($mul(c[i], self.w), uc[i]), $mul(self.u[i], self.dw)),
                            self.s,
                        ),
                    )
                })
            }

            /// The rotation alone: `v + s (w c + u × c)` with `c = u × v`.
            #[inline]
            #[target_feature(enable = $features)]
            pub(super) fn vector(&self, v: [$V; 3]) -> [$V; 3] {
                let c = cross(&self.u, &v);
                let uc = cross(&self.u, &c);
                [0, 1, 2].map(|i| $add(v[i], $mul($add($mul(c[i], self.w), uc[i]), self.s)))
            }
        }

        /// `a × b` with one fused multiply-subtract per component, as `cor::cross_fused`:
        /// `a.y b.z − (a.z b.y)` rounded once after the first product, ...
        #[inline]
        #[target_feature(enable = $features)]
        fn cross_fused(a: &[$V; 3], b: &[$V; 3]) -> [$V; 3] {
            [
                $fms(a[1], b[2], $mul(a[2], b[1])),
                $fms(a[2], b[0], $mul(a[0], b[2])),
                $fms(a[0], b[1], $mul(a[1], b[0])),
            ]
        }

        /// Centre-of-rotation skinning per lane, `cor::rigid_vertex` with its operations in its
        /// order (fused multiply-adds where it has `mul_add`): the blended rotation (quaternion
        /// `(u, w)` and `s = 2 / |q|²`, 0 for a zero sum), the linearly blended centre `l` and
        /// the centre `c`.
        pub(super) struct Turn {
            u: [$V; 3],
            w: $V,
            s: $V,
            l: [$V; 3],
            c: [$V; 3],
        }

        impl Turn {
            /// `influence(k)`: the unit quaternion, half translation and weight of influence
            /// `k` of the lanes' vertices, whose centres are `c`. Joint `j` moves the centre by
            /// `2 s_j`, `s_j = w (u × c) + u × (u × c) + h`; `l = c + 2 Σ w_j s_j`; the
            /// quaternions are blended by the running-sum hemisphere rule, the first as it is.
            /// `W` is the influence width, 0 when only `width` knows it.
            #[inline]
            #[target_feature(enable = $features)]
            pub(super) fn blend<const W: usize>(
                width: usize,
                c: [$V; 3],
                influence: impl Fn(usize) -> ([$V; 4], [$V; 3], $V),
            ) -> Turn {
                let width = if W == 0 { width } else { W };
                let zero = $splat(0.0);
                let mut q = [zero; 4];
                let mut e = [zero; 3];
                for k in 0..width {
                    let (qj, hj, w) = influence(k);
                    let u = [qj[0], qj[1], qj[2]];
                    let a = cross_fused(&u, &c);
                    let b = cross_fused(&u, &a);
                    let sj = [0, 1, 2].map(|i| $add($fma(a[i], qj[3], b[i]), hj[i]));
                    if k == 0 {
                        q = qj.map(|x| $mul(x, w));
                        e = sj.map(|x| $mul(x, w));
                        continue;
                    }
                    let dot = $add(
                        $fma(q[1], qj[1], $mul(q[0], qj[0])),
                        $fma(q[3], qj[3], $mul(q[2], qj[2])),
                    );
                    let signed = $copysign(w, dot);
                    q = [0, 1, 2, 3].map(|i| $fma(qj[i], signed, q[i]));
                    e = [0, 1, 2].map(|i| $fma(sj[i], w, e[i]));
                }
                let l = [0, 1, 2].map(|i| $fma(e[i], $splat(2.0), c[i]));
                let n2 = $add(
                    $fma(q[1], q[1], $mul(q[0], q[0])),
                    $fma(q[3], q[3], $mul(q[2], q[2])),
                );
                Turn {
                    u: [q[0], q[1], q[2]],
                    w: q[3],
                    s: $div_if_positive($splat(2.0), n2),
                    l,
                    c,
                }
            }

            /// The rotation alone: `v + (w e + u × e) s` with `e = u × v`.
            #[inline]
            #[target_feature(enable = $features)]
            pub(super) fn vector(&self, v: [$V; 3]) -> [$V; 3] {
                let e = cross_fused(&self.u, &v);
                let ue = cross_fused(&self.u, &e);
                [0, 1, 2].map(|i| $fma($fma(e[i], self.w, ue[i]), self.s, v[i]))
            }

            /// `l + R (p − c)`.
            #[inline]
            #[target_feature(enable = $features)]
            pub(super) fn point(&self, p: [$V; 3]) -> [$V; 3] {
                let d = [0, 1, 2].map(|i| $sub(p[i], self.c[i]));
                let r = self.vector(d);
                [0, 1, 2].map(|i| $add(self.l[i], r[i]))
            }
        }

        /// One affine transform per lane: the matrix columns `x`, `y`, `z` and the translation
        /// `t`, each with its components in lanes.
        pub(super) struct Affine {
            pub(super) x: [$V; 3],
            pub(super) y: [$V; 3],
            pub(super) z: [$V; 3],
            pub(super) t: [$V; 3],
        }

        impl Affine {
            /// `Mat3A * Vec3A` per row: `(x_axis x + y_axis y) + z_axis z`.
            #[inline]
            #[target_feature(enable = $features)]
            fn rotate(&self, [x, y, z]: [$V; 3]) -> [$V; 3] {
                [0, 1, 2].map(|i| {
                    $add(
                        $add($mul(self.x[i], x), $mul(self.y[i], y)),
                        $mul(self.z[i], z),
                    )
                })
            }

            /// glam's `Affine3A::transform_point3a`: the rotation, then `+ t`.
            #[inline]
            #[target_feature(enable = $features)]
            pub(super) fn point(&self, p: [$V; 3]) -> [$V; 3] {
                let r = self.rotate(p);
                [0, 1, 2].map(|i| $add(r[i], self.t[i]))
            }

            /// `(matrix3 * n).normalize_or_zero()`, as `Linear::normal`.
            #[inline]
            #[target_feature(enable = $features)]
            pub(super) fn normal(&self, n: [$V; 3]) -> [$V; 3] {
                normalize_or_zero(self.rotate(n))
            }
        }

        /// glam's `Vec3A::normalize_or_zero` in lanes: `v / sqrt((x² + y²) + z²)` when that
        /// reciprocal is finite and positive, else zero.
        #[inline]
        #[target_feature(enable = $features)]
        fn normalize_or_zero([x, y, z]: [$V; 3]) -> [$V; 3] {
            let rcp = $div(
                $splat(1.0),
                $sqrt($add($add($mul(x, x), $mul(y, y)), $mul(z, z))),
            );
            $scale_or_zero([x, y, z], rcp)
        }

        /// Skins a block of at least [`LANES`] vertices, [`LANES`] at a time (the groups of
        /// `deform::group_starts`): `blend(v)` is the transform of the group that starts at
        /// vertex `v`, `point` and `normal` its action on the group's positions and (when the
        /// block has them) normals.
        ///
        /// # Panics
        /// If the block has fewer than [`LANES`] vertices, or its output (or normal) buffers do
        /// not hold as many as its positions: `deform` never builds such a block.
        #[inline]
        #[target_feature(enable = $features)]
        pub(super) fn skin_groups<T>(
            b: $crate::skin::deform::Block<'_>,
            mut blend: impl FnMut(usize) -> T,
            point: impl Fn(&T, [$V; 3]) -> [$V; 3],
            normal: impl Fn(&T, [$V; 3]) -> [$V; 3],
        ) {
            let n = b.positions.len();
            let normals = !b.normals.is_empty();
            assert!(
                n >= LANES
                    && b.out_positions.len() == n
                    && (!normals || (b.normals.len() == n && b.out_normals.len() == n)),
                "skin block of {n} vertices: buffers of other lengths"
            );
            let (ps, out) = (
                b.positions.as_ptr() as *const f32,
                b.out_positions.as_mut_ptr() as *mut f32,
            );
            let (ns, out_n) = (
                b.normals.as_ptr() as *const f32,
                b.out_normals.as_mut_ptr() as *mut f32,
            );
            for v in $crate::skin::deform::group_starts(n, LANES) {
                let m = blend(v);
                // SAFETY: `v + LANES <= n` (`group_starts`), and the buffers read and written
                // hold `n` vertices of three floats each (`Vec3` is three `f32`s; asserted
                // above), so `3 * LANES` floats from `3 * v` are in bounds; the CPU has this
                // function's features, which the loads and stores need.
                unsafe {
                    $store_xyz(out.add(3 * v), point(&m, $load_xyz(ps.add(3 * v))));
                    if normals {
                        $store_xyz(out_n.add(3 * v), normal(&m, $load_xyz(ns.add(3 * v))));
                    }
                }
            }
        }
    };
}

pub(super) use lane_kernels;
