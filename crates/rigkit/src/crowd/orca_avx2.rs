//! ORCA's agent half-planes eight neighbours at a time (AVX2). [`super::orca::agent_line`]
//! branches twice per neighbour (cut-off disc or leg, left or right leg) on conditions that
//! are coin tosses in a crowd; here the lanes compute each case that some lane of the group
//! takes, and each keeps its own.
//! Each lane performs the scalar function's operations in its order (no fused multiply-add),
//! so the lines are the same bits (test `lines_match_the_scalar_function`).

use std::arch::x86_64::*;

use super::agents::Agents;
use super::grid::{Neighbour, PACK};
use super::linear_program::Line;
use super::orca::Agent;

const LANES: usize = 8;

// Eight lines are stored as four registers of (point.x, point.y, direction.x, direction.y).
const _: () = assert!(
    std::mem::size_of::<Line>() == 16
        && std::mem::offset_of!(Line, point) == 0
        && std::mem::offset_of!(Line, direction) == 8
);

/// [`super::orca::agent_lines`] eight neighbours at a time: the same lines, the same bits.
///
/// # Safety
/// The CPU must have AVX2 and POPCNT, and every neighbour index must be an agent of `a`.
#[target_feature(enable = "avx2,popcnt")]
pub(crate) unsafe fn agent_lines(
    a: &Agents,
    me: &Agent,
    neighbours: &[Neighbour],
    lines: &mut Vec<Line>,
) {
    let i = me.index;
    let (p, v) = (a.position[i], a.velocity[i]);
    let (px, py) = (_mm256_set1_ps(p.x), _mm256_set1_ps(p.y));
    let (vx, vy) = (_mm256_set1_ps(v.x), _mm256_set1_ps(v.y));
    let (r, speed, resp) = (
        _mm256_set1_ps(a.radius[i]),
        _mm256_set1_ps(a.max_speed[i]),
        _mm256_set1_ps(a.responsibility[i]),
    );
    let (inv_horizon, inv_dt, dt) = (
        _mm256_set1_ps(me.inv_horizon),
        _mm256_set1_ps(me.inv_dt),
        _mm256_set1_ps(me.dt),
    );
    // The hard lines go from the end of `lines`, packed, each group's store writing up to
    // LANES lines past them; the soft ones, whole groups, from `soft` beyond that, to be
    // moved down after the hard ones at the end.
    let n = neighbours.len();
    lines.reserve(2 * n + 2 * LANES);
    let mut hard = lines.len();
    let soft = hard + n + LANES;
    let (position, velocity) = (a.position.as_ptr(), a.velocity.as_ptr());
    for (g, group) in neighbours.chunks(LANES).enumerate() {
        // The group's (distance, index) pairs; lanes past the list read index 0 (an agent)
        // and are never stored.
        // SAFETY: the CPU has AVX2 (the caller's contract); `group` holds at most LANES pairs.
        let (d2, j) = unsafe { load_pairs(group) };
        // SAFETY: every index is an agent of `a` (the caller's contract).
        let ((qx, qy), (wx, wy), rj, sj, resp_j) = unsafe {
            (
                gather_xy(position, j),
                gather_xy(velocity, j),
                _mm256_i32gather_ps::<4>(a.radius.as_ptr(), j),
                _mm256_i32gather_ps::<4>(a.max_speed.as_ptr(), j),
                _mm256_i32gather_ps::<4>(a.responsibility.as_ptr(), j),
            )
        };
        let rel = (_mm256_sub_ps(qx, px), _mm256_sub_ps(qy, py));
        let rel_vel = (_mm256_sub_ps(vx, wx), _mm256_sub_ps(vy, wy));
        let combined = _mm256_add_ps(r, rj);
        let share = share(resp, resp_j);

        let reach = _mm256_add_ps(combined, _mm256_mul_ps(_mm256_add_ps(speed, sj), dt));
        let near = _mm256_cmp_ps::<_CMP_LT_OQ>(d2, _mm256_mul_ps(reach, reach));
        let all = (1 << group.len()) - 1;
        let near = (_mm256_movemask_ps(near) & all) as usize;
        if near != 0 {
            let line = line(near as i32, rel, rel_vel, combined, inv_dt, (vx, vy), share);
            // SAFETY: capacity for LANES lines past `hard`, reserved above (hard lines are
            // at most one per neighbour).
            unsafe { store(line, near, lines.as_mut_ptr().add(hard)) };
            hard += near.count_ones() as usize;
        }
        let line = line(all, rel, rel_vel, combined, inv_horizon, (vx, vy), share);
        // SAFETY: capacity for LANES lines past the group's start, reserved above.
        unsafe { store(line, 0xFF, lines.as_mut_ptr().add(soft + g * LANES)) };
    }
    // The soft lines down after the hard ones, two at a time (the regions are apart, and no
    // library call for a few lines). The last pair may carry one line past the list, from a
    // stored group.
    let at = lines.as_mut_ptr() as *mut f32;
    for k in (0..n).step_by(2) {
        // SAFETY: within the stored groups and the reserved capacity.
        unsafe {
            let pair = _mm256_loadu_ps(at.add(4 * (soft + k)));
            _mm256_storeu_ps(at.add(4 * (hard + k)), pair);
        }
    }
    // SAFETY: the first `hard + n` lines are written.
    unsafe { lines.set_len(hard + n) };
}

/// Up to eight (distance, index) pairs as distances and indices in lanes (zero past the list).
///
/// # Safety
/// `group` holds at most eight pairs.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn load_pairs(group: &[Neighbour]) -> (__m256, __m256i) {
    let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    let words = 2 * group.len() as i32;
    let (lo_mask, hi_mask) = (
        _mm256_cmpgt_epi32(_mm256_set1_epi32(words), lane),
        _mm256_cmpgt_epi32(_mm256_set1_epi32(words - 8), lane),
    );
    let at = group.as_ptr() as *const i32;
    // SAFETY: the masks read only the group's 2 · len words.
    let (lo, hi) = unsafe {
        (
            _mm256_castsi256_ps(_mm256_maskload_epi32(at, lo_mask)),
            _mm256_castsi256_ps(_mm256_maskload_epi32(at.add(8), hi_mask)),
        )
    };
    (
        deinterleave::<0b10_00_10_00>(lo, hi),
        _mm256_castps_si256(deinterleave::<0b11_01_11_01>(lo, hi)),
    )
}

/// The even (`0b10_00_10_00`) or odd (`0b11_01_11_01`) floats of `lo` then `hi`, in order.
#[inline]
#[target_feature(enable = "avx2")]
fn deinterleave<const PICK: i32>(lo: __m256, hi: __m256) -> __m256 {
    // Per half: lo's two picks, then hi's; the quarters then go back in order.
    let mixed = _mm256_castps_pd(_mm256_shuffle_ps::<PICK>(lo, hi));
    _mm256_castpd_ps(_mm256_permute4x64_pd::<0b11_01_10_00>(mixed))
}

/// The x and y of eight points of `points` in lanes.
///
/// # Safety
/// Every index must be a point of `points`.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn gather_xy(points: *const glam::Vec2, j: __m256i) -> (__m256, __m256) {
    let at = points as *const f64;
    // SAFETY: a point is eight bytes (glam's Vec2 is two f32s, repr(C)).
    let (lo, hi) = unsafe {
        (
            _mm256_i32gather_pd::<8>(at, _mm256_castsi256_si128(j)),
            _mm256_i32gather_pd::<8>(at, _mm256_extracti128_si256::<1>(j)),
        )
    };
    let (lo, hi) = (_mm256_castpd_ps(lo), _mm256_castpd_ps(hi));
    (
        deinterleave::<0b10_00_10_00>(lo, hi),
        deinterleave::<0b11_01_11_01>(lo, hi),
    )
}

/// Eight lines as (point.x, point.y, direction.x, direction.y).
type Lines8 = [__m256; 4];

/// [`super::agents::Agents::share`] of eight pairs: 0.5 where the responsibilities are equal
/// (or none yields), else the quotient.
#[inline]
#[target_feature(enable = "avx2")]
fn share(ri: __m256, rj: __m256) -> __m256 {
    let sum = _mm256_add_ps(ri, rj);
    let half = _mm256_or_ps(
        _mm256_cmp_ps::<_CMP_EQ_OQ>(ri, rj),
        _mm256_cmp_ps::<_CMP_LE_OQ>(sum, _mm256_setzero_ps()),
    );
    if _mm256_movemask_ps(half) == 0xFF {
        return _mm256_set1_ps(0.5);
    }
    _mm256_blendv_ps(_mm256_div_ps(ri, sum), _mm256_set1_ps(0.5), half)
}

/// [`super::orca::agent_line`] in eight lanes, relative positions `r`, relative velocities `e`;
/// the lanes of bit mask `valid` are neighbours (the others are left undefined).
#[inline]
#[target_feature(enable = "avx2")]
fn line(
    valid: i32,
    (rx, ry): (__m256, __m256),
    (ex, ey): (__m256, __m256),
    combined: __m256,
    inv_horizon: __m256,
    (vx, vy): (__m256, __m256),
    share: __m256,
) -> Lines8 {
    let zero = _mm256_setzero_ps();
    let dist_sq = dot(rx, ry, rx, ry);
    let combined_sq = _mm256_mul_ps(combined, combined);
    let apart = _mm256_cmp_ps::<_CMP_GT_OQ>(dist_sq, combined_sq);

    // Apart, the boundary point nearest `w` on the cut-off disc ...
    let wx = _mm256_sub_ps(ex, _mm256_mul_ps(inv_horizon, rx));
    let wy = _mm256_sub_ps(ey, _mm256_mul_ps(inv_horizon, ry));
    let w_len_sq = dot(wx, wy, wx, wy);
    let dot1 = dot(wx, wy, rx, ry);
    let on_disc = _mm256_and_ps(
        _mm256_cmp_ps::<_CMP_LT_OQ>(dot1, zero),
        _mm256_cmp_ps::<_CMP_GT_OQ>(
            _mm256_mul_ps(dot1, dot1),
            _mm256_mul_ps(combined_sq, w_len_sq),
        ),
    );
    // Each case's divisions and roots only where some lane of the list takes it (the divider
    // is the busy unit here).
    let (apart_bits, disc_bits) = (
        _mm256_movemask_ps(apart) & valid,
        _mm256_movemask_ps(_mm256_and_ps(apart, on_disc)) & valid,
    );
    let disc = if disc_bits != 0 {
        let w_len = _mm256_sqrt_ps(w_len_sq);
        let (unit_x, unit_y) = (_mm256_div_ps(wx, w_len), _mm256_div_ps(wy, w_len));
        let scale = _mm256_sub_ps(_mm256_mul_ps(combined, inv_horizon), w_len);
        [
            unit_y,
            neg(unit_x),
            _mm256_mul_ps(scale, unit_x),
            _mm256_mul_ps(scale, unit_y),
        ]
    } else {
        [zero; 4]
    };

    // ... or on a leg of the cone: the left one, or the mirrored right one negated (a sign
    // flip, exact, where the scalar code negates).
    let cone = if disc_bits != apart_bits {
        let leg = _mm256_sqrt_ps(_mm256_sub_ps(dist_sq, combined_sq));
        let left = _mm256_cmp_ps::<_CMP_GT_OQ>(
            _mm256_sub_ps(_mm256_mul_ps(rx, wy), _mm256_mul_ps(ry, wx)),
            zero,
        );
        let right = _mm256_andnot_ps(left, _mm256_set1_ps(-0.0));
        let (a1, a2) = (_mm256_mul_ps(rx, leg), _mm256_mul_ps(ry, combined));
        let (b1, b2) = (_mm256_mul_ps(rx, combined), _mm256_mul_ps(ry, leg));
        let dx = _mm256_xor_ps(
            _mm256_div_ps(_mm256_add_ps(a1, _mm256_xor_ps(neg(a2), right)), dist_sq),
            right,
        );
        let dy = _mm256_xor_ps(
            _mm256_div_ps(_mm256_add_ps(b2, _mm256_xor_ps(b1, right)), dist_sq),
            right,
        );
        let t = dot(ex, ey, dx, dy);
        [
            dx,
            dy,
            _mm256_sub_ps(_mm256_mul_ps(t, dx), ex),
            _mm256_sub_ps(_mm256_mul_ps(t, dy), ey),
        ]
    } else {
        [zero; 4]
    };

    // Overlapping: stop approaching along the normal (`normalize_or(Vec2::X)`).
    let overlap = if apart_bits != valid {
        let rcp = _mm256_div_ps(_mm256_set1_ps(1.0), _mm256_sqrt_ps(dist_sq));
        let finite = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_LT_OQ>(rcp, _mm256_set1_ps(f32::INFINITY)),
            _mm256_cmp_ps::<_CMP_GT_OQ>(rcp, zero),
        );
        let nx = _mm256_blendv_ps(_mm256_set1_ps(1.0), _mm256_mul_ps(rx, rcp), finite);
        let ny = _mm256_blendv_ps(zero, _mm256_mul_ps(ry, rcp), finite);
        // `f32::max(x, 0.0)` is `maxss x, 0`: 0 for a NaN or a -0 x, as here.
        let s = neg(_mm256_max_ps(dot(ex, ey, nx, ny), zero));
        [ny, neg(nx), _mm256_mul_ps(s, nx), _mm256_mul_ps(s, ny)]
    } else {
        [zero; 4]
    };

    let mut out = [zero; 4];
    for k in 0..4 {
        out[k] = _mm256_blendv_ps(
            overlap[k],
            _mm256_blendv_ps(cone[k], disc[k], on_disc),
            apart,
        );
    }
    let [dx, dy, ux, uy] = out;
    [
        _mm256_add_ps(vx, _mm256_mul_ps(share, ux)),
        _mm256_add_ps(vy, _mm256_mul_ps(share, uy)),
        dx,
        dy,
    ]
}

/// `ax bx + ay by`, in the order of `Vec2::dot`.
#[inline]
#[target_feature(enable = "avx2")]
fn dot(ax: __m256, ay: __m256, bx: __m256, by: __m256) -> __m256 {
    _mm256_add_ps(_mm256_mul_ps(ax, bx), _mm256_mul_ps(ay, by))
}

#[inline]
#[target_feature(enable = "avx2")]
fn neg(x: __m256) -> __m256 {
    _mm256_xor_ps(x, _mm256_set1_ps(-0.0))
}

/// Stores the lanes of `mask` of eight lines, packed, from `out`; a whole register's worth
/// (eight lines) is written.
///
/// # Safety
/// `out` must have room for eight lines.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn store(lines: Lines8, mask: usize, out: *mut Line) {
    let [px, py, dx, dy] = if mask == 0xFF {
        lines
    } else {
        let order = _mm256_cvtepu8_epi32(_mm_cvtsi64_si128(PACK[mask] as i64));
        lines.map(|x| _mm256_permutevar8x32_ps(x, order))
    };
    // Transpose four registers of eight lanes into eight lines of four.
    let (p01, p23) = (_mm256_unpacklo_ps(px, py), _mm256_unpackhi_ps(px, py));
    let (d01, d23) = (_mm256_unpacklo_ps(dx, dy), _mm256_unpackhi_ps(dx, dy));
    let l0 = _mm256_shuffle_ps::<0b01_00_01_00>(p01, d01); // lines 0 | 4
    let l1 = _mm256_shuffle_ps::<0b11_10_11_10>(p01, d01); // lines 1 | 5
    let l2 = _mm256_shuffle_ps::<0b01_00_01_00>(p23, d23); // lines 2 | 6
    let l3 = _mm256_shuffle_ps::<0b11_10_11_10>(p23, d23); // lines 3 | 7
    let out = out as *mut f32;
    // SAFETY: room for eight lines (32 floats).
    unsafe {
        _mm256_storeu_ps(out, _mm256_permute2f128_ps::<0x20>(l0, l1));
        _mm256_storeu_ps(out.add(8), _mm256_permute2f128_ps::<0x20>(l2, l3));
        _mm256_storeu_ps(out.add(16), _mm256_permute2f128_ps::<0x31>(l0, l1));
        _mm256_storeu_ps(out.add(24), _mm256_permute2f128_ps::<0x31>(l2, l3));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::crowd::agents::AgentDef;
    use crate::crowd::orca;
    use crate::rng::Rng;
    use glam::Vec2;

    fn bits(lines: &[Line]) -> Vec<[u32; 4]> {
        let b = |l: &Line| [l.point.x, l.point.y, l.direction.x, l.direction.y].map(f32::to_bits);
        lines.iter().map(b).collect()
    }

    /// Random crowds, tight enough for every case of `agent_line` (cut-off disc, both legs,
    /// overlapping, coincident), with unequal and zero responsibilities and lists of 0 to 19
    /// neighbours: the eight-lane lines are the scalar ones, bit for bit.
    #[test]
    fn lines_match_the_scalar_function() {
        if !crate::cpu::or_skip(crate::cpu::avx2(), "crowd::orca_avx2 bits", "AVX2") {
            return;
        }
        let mut rng = Rng(7);
        // The cases of `agent_line` met by the soft lines: overlapping, cut-off disc, left leg,
        // right leg (the conditions of its branches).
        let mut cases = [0usize; 4];
        for trial in 0..400 {
            let mut a = Agents::default();
            let n = 1 + trial % 20;
            let spread = [1.0, 3.0, 8.0][trial % 3];
            for k in 0..n {
                let mut u = || rng.symmetric();
                let position = if k > 0 && trial % 7 == 0 {
                    Vec2::ZERO // coincident with agent 0
                } else {
                    Vec2::new(u(), u()) * spread
                };
                a.add(&AgentDef {
                    position,
                    velocity: Vec2::new(u(), u()) * 2.0,
                    radius: 0.5 + 0.5 * u().abs(),
                    max_speed: 1.0 + u().abs(),
                    responsibility: [1.0, 1.0, 0.0, 0.3 + 0.5 * u().abs()][k % 4],
                    ..Default::default()
                })
                .unwrap();
            }
            let i = 0;
            let neighbours: Vec<Neighbour> = (1..n)
                .map(|j| (a.position[j].distance_squared(a.position[i]), j as u32))
                .collect();
            let me = Agent {
                index: i,
                inv_horizon: [0.1, 1.0, 4.0][trial % 3],
                inv_dt: 4.0,
                dt: 0.25,
            };
            for &(_, j) in &neighbours {
                let j = j as usize;
                let (rel, combined) = (a.position[j] - a.position[i], a.radius[i] + a.radius[j]);
                let w = a.velocity[i] - a.velocity[j] - me.inv_horizon * rel;
                let dot1 = w.dot(rel);
                cases[if rel.length_squared() <= combined * combined {
                    0
                } else if dot1 < 0.0 && dot1 * dot1 > combined * combined * w.length_squared() {
                    1
                } else {
                    2 + (rel.perp_dot(w) <= 0.0) as usize
                }] += 1;
            }
            let start = Line {
                point: Vec2::ONE,
                direction: Vec2::X,
            };
            let mut scalar = vec![start];
            orca::agent_lines(&a, &me, &neighbours, &mut scalar);
            let mut lanes = vec![start];
            // SAFETY: AVX2 and POPCNT checked above; the neighbours are agents.
            unsafe { agent_lines(&a, &me, &neighbours, &mut lanes) };
            assert_eq!(bits(&scalar), bits(&lanes), "trial {trial}");
        }
        assert!(
            cases.iter().all(|&c| c > 50),
            "every case covered: {cases:?}"
        );
    }
}
