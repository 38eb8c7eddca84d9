//! What the AVX-512 skinning kernels (`dual_quat_avx512`, `linear_avx512`) share: sixteen
//! vertices per register, the AVX-512 copy of the shared lane arithmetic (`lanes.rs`), a palette
//! held as a register table per component, packed rows split into lanes and packed back.
//!
//! The table has sixteen joints per register (lane `j` of register `q` = joint `16 q + j`), so one
//! `vpermps` (≤ 16 joints), one two-source `vpermt2ps` (≤ 32) or two and a blend (≤ 64) put a
//! component of sixteen vertices' influences in lanes, with no per-vertex loads or transposes.
//! Packed triples (positions, joints, weights of width 3) and quadruples (joints and weights of
//! width 4) are split by two or three two-source permutes per lane vector.

use std::arch::x86_64::*;

use super::deform::Block;

super::lanes::lane_kernels! {
    features: "avx512f",
    register: __m512,
    lanes: 16,
    add: _mm512_add_ps,
    sub: _mm512_sub_ps,
    mul: _mm512_mul_ps,
    fma: _mm512_fmadd_ps,
    fms: _mm512_fmsub_ps,
    div: _mm512_div_ps,
    sqrt: _mm512_sqrt_ps,
    splat: _mm512_set1_ps,
    copysign: copysign,
    div_if_positive: div_if_positive,
    scale_or_zero: scale_or_zero,
    load_xyz: load_xyz,
    store_xyz: store_xyz,
}

/// `magnitude`'s magnitude with `sign`'s sign bit, per lane (glam's `Vec4::copysign`): one
/// ternary logic op, bitwise `bit ? sign : magnitude` (0xCA).
#[inline]
#[target_feature(enable = "avx512f")]
fn copysign(magnitude: __m512, sign: __m512) -> __m512 {
    let (sign, magnitude) = (_mm512_castps_si512(sign), _mm512_castps_si512(magnitude));
    _mm512_castsi512_ps(_mm512_ternarylogic_epi32::<0xCA>(
        _mm512_set1_epi32(i32::MIN),
        sign,
        magnitude,
    ))
}

/// `num / den` in the lanes where `den > 0`, `+0` in the others (and where `den` is NaN).
#[inline]
#[target_feature(enable = "avx512f")]
fn div_if_positive(num: __m512, den: __m512) -> __m512 {
    let positive = _mm512_cmp_ps_mask::<_CMP_GT_OQ>(den, _mm512_setzero_ps());
    _mm512_maskz_div_ps(positive, num, den)
}

/// Each of `v` times `rcp` in the lanes where `0 < rcp < ∞`, `+0` in the others (the last step of
/// glam's `normalize_or_zero`).
#[inline]
#[target_feature(enable = "avx512f")]
fn scale_or_zero(v: [__m512; 3], rcp: __m512) -> [__m512; 3] {
    let ok = _mm512_cmp_ps_mask::<_CMP_LT_OQ>(rcp, _mm512_set1_ps(f32::INFINITY))
        & _mm512_cmp_ps_mask::<_CMP_GT_OQ>(rcp, _mm512_setzero_ps());
    v.map(|c| _mm512_maskz_mul_ps(ok, c, rcp))
}

/// Palettes up to this many joints fit a table.
pub(super) const MAX_JOINTS: usize = 64;

/// A palette by component (`C` of them), sixteen joints per register.
pub(super) type Table<const C: usize> = [[__m512; 4]; C];

/// Whether an AVX-512 kernel whose table pays off up to `max_joints` (at most [`MAX_JOINTS`])
/// takes this block: the CPU has AVX-512F, the width is 3 or 4, the palette has at most
/// `max_joints` joints and the block sixteen vertices or more.
#[inline(always)]
pub(super) fn fits(palette_len: usize, max_joints: usize, b: &Block<'_>) -> bool {
    (b.width == 3 || b.width == 4)
        && palette_len <= max_joints.min(MAX_JOINTS)
        && b.positions.len() >= 16
        && crate::cpu::avx512()
}

/// The table of `len` joints whose `C` components `entry(j)` gives (joints beyond are zeros).
#[inline]
#[target_feature(enable = "avx512f")]
pub(super) fn table<const C: usize>(len: usize, entry: impl Fn(usize) -> [f32; C]) -> Table<C> {
    let mut table = [[0.0f32; MAX_JOINTS]; C];
    #[allow(clippy::needless_range_loop)] // j indexes the entries and the table's columns
    for j in 0..len.min(MAX_JOINTS) {
        for (c, v) in entry(j).into_iter().enumerate() {
            table[c][j] = v;
        }
    }
    table.map(|c| {
        std::array::from_fn(|q| {
            let sixteen = &c[16 * q..][..16];
            // SAFETY: `sixteen` is the sixteen floats loaded.
            unsafe { _mm512_loadu_ps(sixteen.as_ptr()) }
        })
    })
}

/// How many table registers per component a palette of `len` joints needs: 1, 2 or 4.
pub(super) fn quarters(len: usize) -> usize {
    match len.div_ceil(16) {
        0 | 1 => 1,
        2 => 2,
        _ => 4,
    }
}

/// Sixteen vertices' influences: `W` packed rows of joints (widened to 32 bits) and of weights.
pub(super) struct Influences16<const W: usize> {
    joints: [__m512; W],
    weights: [__m512; W],
}

impl<const W: usize> Influences16<W> {
    /// `joints` and `weights` hold `16 * W` entries.
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub(super) fn load(joints: &[u16], weights: &[f32]) -> Self {
        let joints = std::array::from_fn(|i| {
            let sixteen = &joints[16 * i..][..16];
            // SAFETY: `sixteen` is sixteen `u16`s, the 32 bytes loaded.
            let j = unsafe { _mm256_loadu_si256(sixteen.as_ptr() as *const __m256i) };
            _mm512_castsi512_ps(_mm512_cvtepu16_epi32(j))
        });
        let weights = std::array::from_fn(|i| {
            let sixteen = &weights[16 * i..][..16];
            // SAFETY: `sixteen` is the sixteen floats loaded.
            unsafe { _mm512_loadu_ps(sixteen.as_ptr()) }
        });
        Influences16 { joints, weights }
    }

    /// Influence `k`: the joint indices in lanes, the lanes whose joint is 32 or more, the weights.
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub(super) fn get<const Q: usize>(&self, k: usize) -> (__m512i, __mmask16, __m512) {
        let idx = _mm512_castps_si512(column::<W>(&self.joints, k));
        let high = if Q == 4 {
            _mm512_test_epi32_mask(idx, _mm512_set1_epi32(32))
        } else {
            0
        };
        (idx, high, column::<W>(&self.weights, k))
    }
}

/// One component of the joints `idx` (in lanes) from its table registers; `high`: the lanes
/// whose joint is 32 or more (used when `Q` is 4).
#[inline]
#[target_feature(enable = "avx512f")]
pub(super) fn lookup<const Q: usize>(t: &[__m512; 4], idx: __m512i, high: __mmask16) -> __m512 {
    match Q {
        1 => _mm512_permutexvar_ps(idx, t[0]),
        2 => _mm512_permutex2var_ps(t[0], idx, t[1]),
        _ => _mm512_mask_blend_ps(
            high,
            _mm512_permutex2var_ps(t[0], idx, t[1]),
            _mm512_permutex2var_ps(t[2], idx, t[3]),
        ),
    }
}

/// Lane indices of the two-source permutes that split rows of `W` (3 or 4) packed entries.
/// Entry `k` of vertex `l` is slot `W l + k` of the `16 W` slots in `W` registers.
/// Width 3: the first permute takes slots 0–31 from registers 0 and 1 (index `slot`), the second
/// keeps those (index `l`) and takes slots 32–47 from register 2 (index `16 + slot - 32`).
/// Width 4: lanes 0–7 come from registers 0 and 1, lanes 8–15 from 2 and 3, both with index
/// `slot mod 32`; a blend joins them.
const fn split_indices(w: usize, k: usize) -> [[i32; 16]; 2] {
    let mut idx = [[0; 16]; 2];
    let mut l = 0;
    while l < 16 {
        let slot = w * l + k;
        idx[0][l] = (slot % 32) as i32;
        idx[1][l] = if slot < 32 {
            l as i32
        } else {
            (slot - 16) as i32
        };
        l += 1;
    }
    idx
}

const SPLIT3: [[[i32; 16]; 2]; 3] = [
    split_indices(3, 0),
    split_indices(3, 1),
    split_indices(3, 2),
];
const SPLIT4: [[[i32; 16]; 2]; 4] = [
    split_indices(4, 0),
    split_indices(4, 1),
    split_indices(4, 2),
    split_indices(4, 3),
];

/// The sixteen lane indices `i` in a register.
#[inline]
#[target_feature(enable = "avx512f")]
fn indices(i: &[i32; 16]) -> __m512i {
    // SAFETY: `i` is the sixteen `i32`s loaded.
    unsafe { _mm512_loadu_epi32(i.as_ptr()) }
}

/// Entry `k` of sixteen packed rows of `W` entries held in `W` registers, in lanes.
#[inline]
#[target_feature(enable = "avx512f")]
fn column<const W: usize>(rows: &[__m512; W], k: usize) -> __m512 {
    if W == 3 {
        let [first, second] = &SPLIT3[k];
        let t = _mm512_permutex2var_ps(rows[0], indices(first), rows[1]);
        _mm512_permutex2var_ps(t, indices(second), rows[2])
    } else {
        let idx = indices(&SPLIT4[k][0]);
        let lo = _mm512_permutex2var_ps(rows[0], idx, rows[1]);
        let hi = _mm512_permutex2var_ps(rows[2], idx, rows[3]);
        _mm512_mask_blend_ps(0xFF00, lo, hi)
    }
}

/// Lane indices that pack x, y, z in lanes into three registers of packed points: float `s` of
/// the output is coordinate `s mod 3` of vertex `s / 3`. The first permute takes x (index `l`) or
/// y (`16 + l`), the second keeps that (index `i`) or takes z (`16 + l`).
const fn pack_indices(m: usize) -> [[i32; 16]; 2] {
    let mut idx = [[0; 16]; 2];
    let mut i = 0;
    while i < 16 {
        let s = 16 * m + i;
        let (l, c) = ((s / 3) as i32, s % 3);
        idx[0][i] = if c == 1 { 16 + l } else { l };
        idx[1][i] = if c == 2 { 16 + l } else { i as i32 };
        i += 1;
    }
    idx
}

const PACK3: [[[i32; 16]; 2]; 3] = [pack_indices(0), pack_indices(1), pack_indices(2)];

/// Loads sixteen packed points as x, y, z in lanes.
///
/// # Safety
/// `p` is valid for reading 48 floats.
#[inline]
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn load_xyz(p: *const f32) -> [__m512; 3] {
    // SAFETY: the 48 floats from `p` are readable (# Safety).
    let rows = unsafe {
        [
            _mm512_loadu_ps(p),
            _mm512_loadu_ps(p.add(16)),
            _mm512_loadu_ps(p.add(32)),
        ]
    };
    [0, 1, 2].map(|k| column::<3>(&rows, k))
}

/// Stores x, y, z in lanes as sixteen packed points (the inverse of [`load_xyz`]).
///
/// # Safety
/// `p` is valid for writing 48 floats.
#[inline]
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn store_xyz(p: *mut f32, [x, y, z]: [__m512; 3]) {
    for (m, [first, second]) in PACK3.iter().enumerate() {
        let t = _mm512_permutex2var_ps(x, indices(first), y);
        let packed = _mm512_permutex2var_ps(t, indices(second), z);
        // SAFETY: `16 * m + 16 <= 48` floats from `p` are writable (# Safety).
        unsafe { _mm512_storeu_ps(p.add(16 * m), packed) };
    }
}

#[cfg(test)]
mod tests {
    use glam::{Affine3A, Quat, Vec3};
    use proptest::prelude::*;

    use super::super::deform::{block, Block, Kernel};
    use super::super::dual_quat::{DqPalette, RigidDq};
    use super::super::dual_quat_avx2::rigid_block;
    use super::super::linear::Linear;
    use super::super::linear_avx2::block as linear_block;

    /// Output bits of a block skinned by `skin`.
    fn bits(
        width: usize,
        js: &[u16],
        ws: &[f32],
        ps: &[Vec3],
        ns: &[Vec3],
        skin: &dyn Fn(Block<'_>),
    ) -> Vec<u32> {
        let (mut p, mut q) = (vec![Vec3::ZERO; ps.len()], vec![Vec3::ZERO; ns.len()]);
        skin(Block {
            width,
            joints: js,
            weights: ws,
            positions: ps,
            out_positions: &mut p,
            normals: ns,
            out_normals: &mut q,
        });
        p.iter()
            .chain(&q)
            .flat_map(|v| v.to_array().map(f32::to_bits))
            .collect()
    }

    /// The dispatched path (AVX-512 where the block fits, else AVX2), as `deform` calls it.
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA.
    unsafe fn dispatched<K: Kernel>(k: &K, b: Block<'_>) {
        // SAFETY: the caller promises AVX2 and FMA, all `block_simd` needs.
        unsafe {
            match b.width {
                3 => k.block_simd::<3>(b),
                4 => k.block_simd::<4>(b),
                8 => k.block_simd::<8>(b),
                _ => k.block_simd::<0>(b),
            }
        }
    }

    /// The AVX2 DQS kernel alone, with `deform`'s width specialisations.
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA.
    unsafe fn avx2_dqs(k: &RigidDq<'_>, b: Block<'_>) {
        // SAFETY: the caller promises AVX2 and FMA, the kernel's features.
        unsafe {
            match b.width {
                3 => rigid_block::<3>(k, b),
                4 => rigid_block::<4>(k, b),
                8 => rigid_block::<8>(k, b),
                _ => rigid_block::<0>(k, b),
            }
        }
    }

    /// The AVX2 LBS kernel alone, with `deform`'s width specialisations.
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA.
    unsafe fn avx2_lbs(palette: &[Affine3A], b: Block<'_>) {
        // SAFETY: the caller promises AVX2 and FMA, the kernel's features.
        unsafe {
            match b.width {
                3 => linear_block::<3>(palette, b),
                4 => linear_block::<4>(palette, b),
                8 => linear_block::<8>(palette, b),
                _ => linear_block::<0>(palette, b),
            }
        }
    }

    /// The proptest below needs AVX2 to run at all and AVX-512F for its 16-lane half: a CPU
    /// without them reports the skip here instead of passing in silence.
    #[test]
    fn the_bit_for_bit_blocks_run_on_this_cpu() {
        crate::cpu::or_skip(crate::cpu::avx2(), "skin blocks bit-for-bit", "AVX2");
        crate::cpu::or_skip(
            crate::cpu::avx512(),
            "skin blocks bit-for-bit, 16 lanes",
            "AVX-512F",
        );
    }

    proptest! {
        /// Whatever the palette size (the AVX2 8-joint table, the 16-, 32- and 64-joint tables
        /// here, and beyond), width, block length (sixteen-vertex groups and the overlapping last
        /// one) and weights (zero, negative: a block is skinned as given), and with pairs of
        /// rotations near ±180° about one axis (antipodal quaternions, so DQS's hemisphere rule
        /// flips signs), DQS and LBS by the dispatched AVX-512/AVX2 paths and by AVX2 alone give
        /// the baseline build's bits.
        #[test]
        fn dispatched_and_avx2_blocks_give_the_bits_of_the_baseline_build(
            joints in prop_oneof![1usize..=20, 21usize..=70], width in 1usize..=8, n in 1usize..=70, seed in any::<u64>(),
        ) {
            if !crate::cpu::avx2() {
                return Ok(());
            }
            let mut state = seed | 1;
            let mut unit = move || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 40) as f32 / (1u64 << 24) as f32
            };
            let vec3 = |u: &mut dyn FnMut() -> f32| Vec3::new(u() * 2.0 - 1.0, u() * 2.0 - 1.0, u() * 2.0 - 1.0);
            let palette: Vec<Affine3A> = (0..joints)
                .map(|_| {
                    let axis = vec3(&mut unit).normalize_or(Vec3::Z);
                    let angle = std::f32::consts::PI - 0.3 * unit();
                    let sign = if unit() < 0.5 { 1.0 } else { -1.0 };
                    let rotation = if unit() < 0.5 { Quat::from_axis_angle(axis, sign * angle) } else { Quat::from_axis_angle(axis, 6.0 * unit()) };
                    Affine3A::from_rotation_translation(rotation, vec3(&mut unit))
                })
                .collect();
            let js: Vec<u16> = (0..n * width).map(|_| ((unit() * joints as f32) as usize).min(joints - 1) as u16).collect();
            let mut ws: Vec<f32> = (0..n * width)
                .map(|_| match (unit() * 4.0) as u32 { 0 => 0.0, 1 => -unit(), _ => unit() + 0.01 })
                .collect();
            for w in ws.chunks_exact_mut(width) {
                if w.iter().all(|&x| x == 0.0) {
                    w[width - 1] = 0.5;
                }
            }
            let ps: Vec<Vec3> = (0..n).map(|_| vec3(&mut unit) * 3.0).collect();
            let ns: Vec<Vec3> = (0..n).map(|_| vec3(&mut unit).normalize_or(Vec3::Y)).collect();
            let dq = DqPalette::new(&palette);
            prop_assert!(dq.is_rigid());
            let (dqs, lbs) = (dq.rigid(), Linear { palette: &palette });
            // The AVX2 kernels are called directly too: on an AVX-512 machine the dispatch
            // hides them for the blocks the 16-lane kernels take.
            for normals in [&ns[..], &[]] {
                let bits = |skin: &dyn Fn(Block<'_>)| bits(width, &js, &ws, &ps, normals, skin);
                // SAFETY (the unsafe calls below): AVX2 and FMA were checked above.
                let base = bits(&|b| block::<_, 0>(&dqs, b));
                prop_assert!(bits(&|b| unsafe { dispatched(&dqs, b) }) == base, "dqs, dispatched");
                prop_assert!(bits(&|b| unsafe { avx2_dqs(&dqs, b) }) == base, "dqs, avx2");
                let base = bits(&|b| block::<_, 0>(&lbs, b));
                prop_assert!(bits(&|b| unsafe { dispatched(&lbs, b) }) == base, "lbs, dispatched");
                prop_assert!(bits(&|b| unsafe { avx2_lbs(&palette, b) }) == base, "lbs, avx2");
            }
        }
    }
}
