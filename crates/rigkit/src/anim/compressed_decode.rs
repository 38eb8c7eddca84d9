//! The compressed clip's decoders: the lane decoder [`CompressedClip::sample`] uses, and the
//! scalar one-track-at-a-time decoder kept beside it as its reference
//! ([`CompressedClip::sample_reference`]).
//!
//! The varying tracks are stored kind by kind (all translations, then rotations, then scales),
//! so the lane decoder takes [`LANES`] tracks of one kind at a time. Per track it computes the
//! segment's decoding coefficients once for both samples around the time (when they share a
//! segment, 15 times in 16), reads each sample's three components with one 64-bit load (at most
//! 3 × 19 bits) and dequantises them with one multiply-add each (no division); then it rebuilds
//! rotations' `w`, interpolates and normalises lane by lane, in structure-of-arrays buffers the
//! compiler vectorises (with AVX2 when the CPU has it). Both decoders do the same IEEE operations
//! in the same order (no fused multiply-add), so their results are the same bits;
//! `tests/compressed_clips.rs` checks it.

use glam::{Quat, Vec3, Vec4};

use super::compressed::{
    coefficients, constant_width, identity, kind_of, multiplier, CompressedClip, Kind, Varying,
    LEVEL_BITS, RAW, SEGMENT_SAMPLES,
};
use crate::math::Transform;

/// Tracks decoded together.
const LANES: usize = 8;

/// `w` of the unit quaternion with vector part `v` and `w ≥ 0` (0 when `|v| > 1`).
#[inline(always)]
pub(super) fn rotation_w(x: f32, y: f32, z: f32) -> f32 {
    (1.0 - (x * x + y * y + z * z)).max(0.0).sqrt()
}

/// `v / |v|`, in the order the lane decoder computes it.
#[inline(always)]
pub(super) fn normalise(v: [f32; 4]) -> [f32; 4] {
    let r = 1.0 / (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]).sqrt();
    [v[0] * r, v[1] * r, v[2] * r, v[3] * r]
}

/// `a (1 - u) + b u`, component by component.
#[inline(always)]
fn lerp(a: f32, b: f32, u: f32) -> f32 {
    a * (1.0 - u) + b * u
}

/// Reads `n ≤ 32` bits at bit `bit` (the data is padded for the 8-byte load).
#[inline(always)]
pub(super) fn read_bits(data: &[u8], bit: usize, n: u32) -> u32 {
    ((load(data, bit) >> (bit & 7)) & ((1u64 << n) - 1)) as u32
}

/// The 8 bytes from the byte holding bit `bit` (zeros past the end, which the padding avoids).
#[inline(always)]
fn load(data: &[u8], bit: usize) -> u64 {
    let at = bit >> 3;
    match data.get(at..at + 8) {
        Some(b) => u64::from_le_bytes(b.try_into().unwrap_or([0; 8])),
        None => 0,
    }
}

/// A track's stored value at bit `bit`, and the bit after it: quantised rotations as
/// `x y z` with `w` rebuilt (not yet normalised), [`RAW`] values as stored.
#[inline(always)]
fn decode_one(
    data: &[u8],
    bit: usize,
    track: &Varying,
    level: u8,
    range: &[u8; 6],
) -> ([f32; 4], usize) {
    let rotation = track.kind == Kind::Rotation;
    if level == RAW {
        let n = if rotation { 4 } else { 3 };
        let mut v = [0.0f32; 4];
        for (c, x) in v.iter_mut().enumerate().take(n) {
            *x = f32::from_bits(read_bits(data, bit + 32 * c, 32));
        }
        return (v, bit + 32 * n);
    }
    let bits = LEVEL_BITS[level as usize];
    let v: [f32; 3] = std::array::from_fn(|c| {
        let (a, b) = coefficients(
            track.min[c],
            track.extent[c],
            (range[c], range[3 + c]),
            bits,
        );
        a + b * multiplier(read_bits(data, bit + bits as usize * c, bits), bits)
    });
    let w = if rotation {
        rotation_w(v[0], v[1], v[2])
    } else {
        0.0
    };
    ([v[0], v[1], v[2], w], bit + 3 * bits as usize)
}

/// Calls `f` with the index of every set bit of `words`, in increasing order.
#[inline(always)]
fn for_bits(words: &[u64], mut f: impl FnMut(usize)) {
    for (w, &word) in words.iter().enumerate() {
        let mut bits = word;
        while bits != 0 {
            f(w * 64 + bits.trailing_zeros() as usize);
            bits &= bits - 1;
        }
    }
}

/// Writes a decoded value of `kind` into a transform.
#[inline(always)]
fn put(out: &mut Transform, kind: Kind, v: [f32; 4]) {
    match kind {
        Kind::Translation => out.translation = Vec3::new(v[0], v[1], v[2]),
        Kind::Rotation => out.rotation = Quat::from_vec4(Vec4::from_array(v)),
        Kind::Scale => out.scale = Vec3::new(v[0], v[1], v[2]),
    }
}

/// Up to [`LANES`] tracks' values at one sample, component by component.
type Block = [[f32; LANES]; 4];

/// Where sample `k`'s tracks start: the segment's first row of levels and ranges, and the bit.
#[derive(Clone, Copy)]
struct Cursor {
    row: usize,
    bit: usize,
}

impl CompressedClip {
    /// Sample position of `time`: the sample before it and the fraction past it.
    pub(super) fn position(&self, time: f32) -> (usize, f32) {
        let last = self.samples as usize - 1;
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        let position = if !(time > self.start) {
            0.0
        } else {
            ((time - self.start) * self.rate).min(last as f32)
        };
        // A sample's own time (`start + s / rate`) can land a few ulps off `s`: take it as `s`.
        let nearest = position.round();
        let snap = super::compressed::SNAP.max(position * 4.0 * f32::EPSILON);
        let position = if (position - nearest).abs() <= snap {
            nearest
        } else {
            position
        };
        let k0 = (position as usize).min(last);
        (k0, position - k0 as f32)
    }

    fn cursor(&self, k: usize) -> Cursor {
        let seg = k / SEGMENT_SAMPLES;
        let info = self.segments[seg];
        Cursor {
            row: seg * self.varying.len(),
            bit: info.bit_offset as usize + (k % SEGMENT_SAMPLES) * info.frame_bits as usize,
        }
    }

    /// Writes the constant tracks, then the identity into the default tracks.
    fn put_constants(&self, out: &mut [Transform]) {
        let mut at = 0;
        for_bits(&self.constant_bits, |b| {
            let kind = kind_of((b % 3) as u32);
            let v = &self.constant_values[at..];
            let value = if kind == Kind::Rotation {
                [v[0], v[1], v[2], v[3]]
            } else {
                [v[0], v[1], v[2], 0.0]
            };
            at += constant_width(kind);
            put(&mut out[b / 3], kind, value);
        });
        for_bits(&self.defaults, |b| {
            let kind = kind_of((b % 3) as u32);
            put(&mut out[b / 3], kind, identity(kind).to_array());
        });
    }

    /// The scalar decoder, one track at a time: the same values as [`CompressedClip::sample`]
    /// to the bit, several times slower. Kept as the lane decoder's reference.
    pub fn sample_reference(&self, time: f32, out: &mut [Transform]) -> crate::Result<()> {
        self.check_joint_count(out.len())?;
        let last = self.samples as usize - 1;
        let (k0, u) = self.position(time);
        self.put_constants(out);
        let at0 = self.cursor(k0);
        let at1 = self.cursor((k0 + 1).min(last));
        let (mut bit0, mut bit1) = (at0.bit, at1.bit);
        let still = u == 0.0 || k0 == last;
        for (i, v) in self.varying.iter().enumerate() {
            let (a, next) = decode_one(
                &self.data,
                bit0,
                v,
                self.levels[at0.row + i],
                &self.ranges[at0.row + i],
            );
            bit0 = next;
            let (value, exact) = if still {
                (a, self.levels[at0.row + i] == RAW)
            } else {
                let (b, next) = decode_one(
                    &self.data,
                    bit1,
                    v,
                    self.levels[at1.row + i],
                    &self.ranges[at1.row + i],
                );
                bit1 = next;
                let b = if v.kind == Kind::Rotation
                    && a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] < 0.0
                {
                    b.map(|x| -x)
                } else {
                    b
                };
                (std::array::from_fn(|c| lerp(a[c], b[c], u)), false)
            };
            let value = if v.kind == Kind::Rotation && !exact {
                normalise(value)
            } else {
                value
            };
            put(&mut out[v.joint as usize], v.kind, value);
        }
        Ok(())
    }

    /// Writes the clip's value at `time` into `out`, [`LANES`] tracks of a kind at a time
    /// (see [`CompressedClip::sample`]): with AVX2 when the CPU has it, the same bits either way.
    pub(super) fn sample_lanes(&self, time: f32, out: &mut [Transform]) {
        #[cfg(target_arch = "x86_64")]
        if crate::cpu::simd_level() >= crate::cpu::SimdLevel::Avx2 {
            // SAFETY: the CPU has AVX2.
            unsafe { self.sample_avx2(time, out) };
            return;
        }
        self.sample_body(time, out);
    }

    /// The lane decoder in the build's own target (SSE2 on x86-64), whatever the CPU: for tests.
    #[doc(hidden)]
    pub fn sample_portable(&self, time: f32, out: &mut [Transform]) -> crate::Result<()> {
        self.check_joint_count(out.len())?;
        self.sample_body(time, out);
        Ok(())
    }

    /// [`CompressedClip::sample_body`] compiled for AVX2.
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn sample_avx2(&self, time: f32, out: &mut [Transform]) {
        self.sample_body(time, out);
    }

    #[inline(always)]
    fn sample_body(&self, time: f32, out: &mut [Transform]) {
        let last = self.samples as usize - 1;
        let (k0, u) = self.position(time);
        self.put_constants(out);
        let at0 = self.cursor(k0);
        let at1 = self.cursor((k0 + 1).min(last));
        let still = u == 0.0 || k0 == last;
        let same = at0.row == at1.row;
        let (mut bit0, mut bit1) = (at0.bit, at1.bit);
        let data = &self.data[..];
        for kind in [Kind::Translation, Kind::Rotation, Kind::Scale] {
            let span = self.kind_span(kind);
            let rotation = kind == Kind::Rotation;
            let mut first = span.start;
            while first < span.end {
                let count = LANES.min(span.end - first);
                let mut a: Block = [[0.0; LANES]; 4];
                let mut b: Block = [[0.0; LANES]; 4];
                let (mut raw0, mut raw1) = ([false; LANES], [false; LANES]);
                let tracks = &self.varying[first..first + count];
                for (l, track) in tracks.iter().enumerate() {
                    let i = first + l;
                    let k = coef(track, self.levels[at0.row + i], &self.ranges[at0.row + i]);
                    raw0[l] = k.level == RAW;
                    bit0 = extract(data, bit0, &k, rotation, &mut a, l);
                    if !still {
                        let k = if same {
                            k
                        } else {
                            coef(track, self.levels[at1.row + i], &self.ranges[at1.row + i])
                        };
                        raw1[l] = k.level == RAW;
                        bit1 = extract(data, bit1, &k, rotation, &mut b, l);
                    }
                }
                if rotation {
                    rebuild_w(&mut a, &raw0);
                    if !still {
                        rebuild_w(&mut b, &raw1);
                    }
                }
                if !still {
                    let mut sign = [1.0f32; LANES];
                    if rotation {
                        for l in 0..LANES {
                            let dot = a[0][l] * b[0][l]
                                + a[1][l] * b[1][l]
                                + a[2][l] * b[2][l]
                                + a[3][l] * b[3][l];
                            sign[l] = if dot < 0.0 { -1.0 } else { 1.0 };
                        }
                    }
                    for c in 0..4 {
                        for l in 0..LANES {
                            a[c][l] = lerp(a[c][l], b[c][l] * sign[l], u);
                        }
                    }
                }
                if rotation {
                    let mut r = [0.0f32; LANES];
                    for l in 0..LANES {
                        let d = a[0][l] * a[0][l]
                            + a[1][l] * a[1][l]
                            + a[2][l] * a[2][l]
                            + a[3][l] * a[3][l];
                        r[l] = 1.0 / d.sqrt();
                    }
                    for l in 0..LANES {
                        // Values stored as `f32` are returned as stored at a sample.
                        let r = if still && raw0[l] { 1.0 } else { r[l] };
                        for c in a.iter_mut() {
                            c[l] *= r;
                        }
                    }
                }
                for (l, track) in tracks.iter().enumerate() {
                    let t = &mut out[track.joint as usize];
                    let xyz = Vec3::new(a[0][l], a[1][l], a[2][l]);
                    match kind {
                        Kind::Translation => t.translation = xyz,
                        Kind::Rotation => {
                            t.rotation = Quat::from_xyzw(xyz.x, xyz.y, xyz.z, a[3][l])
                        }
                        Kind::Scale => t.scale = xyz,
                    }
                }
                first += count;
            }
        }
    }
}

/// A track's decoding coefficients in one segment (see [`coefficients`]).
#[derive(Clone, Copy)]
struct Coef {
    level: u8,
    bits: u32,
    a: [f32; 3],
    b: [f32; 3],
}

#[inline(always)]
fn coef(track: &Varying, level: u8, range: &[u8; 6]) -> Coef {
    let bits = LEVEL_BITS[level as usize];
    let (mut a, mut b) = ([0.0f32; 3], [0.0f32; 3]);
    if level != RAW {
        for c in 0..3 {
            (a[c], b[c]) = coefficients(
                track.min[c],
                track.extent[c],
                (range[c], range[3 + c]),
                bits,
            );
        }
    }
    Coef { level, bits, a, b }
}

/// Decodes the track value at bit `bit` into lane `l` of `out` (rotations' `w` only when stored
/// as `f32`); returns the bit after it.
#[inline(always)]
fn extract(data: &[u8], bit: usize, k: &Coef, rotation: bool, out: &mut Block, l: usize) -> usize {
    if k.level == RAW {
        let n = if rotation { 4 } else { 3 };
        for (c, v) in out.iter_mut().enumerate().take(n) {
            v[l] = f32::from_bits(read_bits(data, bit + 32 * c, 32));
        }
        return bit + 32 * n;
    }
    // 3 × 19 bits + a 7-bit shift fit one 64-bit load.
    let word = load(data, bit) >> (bit & 7);
    let mask = (1u64 << k.bits) - 1;
    for (c, v) in out.iter_mut().enumerate().take(3) {
        let q = ((word >> (k.bits as usize * c)) & mask) as u32;
        v[l] = k.a[c] + k.b[c] * multiplier(q, k.bits);
    }
    bit + 3 * k.bits as usize
}

/// Rotations' `w` from `x y z`, except in lanes stored as `f32`.
#[inline(always)]
fn rebuild_w(v: &mut Block, raw: &[bool; LANES]) {
    for l in 0..LANES {
        let w = rotation_w(v[0][l], v[1][l], v[2][l]);
        v[3][l] = if raw[l] { v[3][l] } else { w };
    }
}

impl CompressedClip {
    /// One more than the highest joint it animates.
    pub(crate) fn joint_span(&self) -> usize {
        self.joint_span
    }

    /// Every track it writes (constant, default or varying), as `3 * joint + kind`, ascending.
    pub(crate) fn animated_tracks(&self) -> Vec<usize> {
        let mut all = Vec::with_capacity(self.varying.len());
        for_bits(&self.constant_bits, |b| all.push(b));
        for_bits(&self.defaults, |b| all.push(b));
        all.extend(
            self.varying
                .iter()
                .map(|v| 3 * v.joint as usize + v.kind as usize),
        );
        all.sort_unstable();
        all
    }

    /// Linear tracks through the samples (two keys, at the start and the end, for constant and
    /// default tracks), by joint: what [`crate::anim::Clip`]'s track accessors give for a
    /// compressed clip.
    pub(crate) fn tracks(&self) -> super::packed::Tracks {
        use crate::anim::{Interpolation, Track};
        let tracks = self.animated_tracks();
        let n = self.samples as usize;
        let times: Vec<f32> = (0..n)
            .map(|s| {
                if s == 0 {
                    self.start
                } else if s == n - 1 {
                    self.end
                } else {
                    self.start + s as f32 / self.rate
                }
            })
            .collect();
        let mut poses = vec![Transform::IDENTITY; n * self.joint_span];
        for (s, pose) in poses.chunks_exact_mut(self.joint_span.max(1)).enumerate() {
            if self.joint_span > 0 {
                self.sample_lanes(times[s], pose);
            }
        }
        let varies = |b: usize| {
            self.varying
                .iter()
                .any(|v| 3 * v.joint as usize + v.kind as usize == b)
        };
        let ends = if n > 1 {
            vec![times[0], times[n - 1]]
        } else {
            vec![times[0]]
        };
        let (mut t, mut r, mut sc) = (Vec::new(), Vec::new(), Vec::new());
        for b in tracks {
            let (joint, kind) = (b / 3, kind_of((b % 3) as u32));
            let keys: Vec<usize> = if varies(b) {
                (0..n).collect()
            } else {
                (0..ends.len()).map(|i| i * (n - 1)).collect()
            };
            let key_times = if varies(b) {
                times.clone()
            } else {
                ends.clone()
            };
            let at = |s: usize| &poses[s * self.joint_span + joint];
            let joint = joint as u32;
            match kind {
                Kind::Translation => t.push(Track {
                    joint,
                    interpolation: Interpolation::Linear,
                    times: key_times,
                    values: keys.iter().map(|&s| at(s).translation).collect(),
                }),
                Kind::Rotation => r.push(Track {
                    joint,
                    interpolation: Interpolation::Linear,
                    times: key_times,
                    values: keys.iter().map(|&s| at(s).rotation).collect(),
                }),
                Kind::Scale => sc.push(Track {
                    joint,
                    interpolation: Interpolation::Linear,
                    times: key_times,
                    values: keys.iter().map(|&s| at(s).scale).collect(),
                }),
            }
        }
        (t, r, sc)
    }
}
