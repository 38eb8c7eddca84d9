//! Compressed clips: a clip resampled uniformly and stored in a few bits per value, within an
//! error bound measured in object space.
//!
//! The approach is the one the Animation Compression Library (ACL) describes for its uniformly
//! sampled format; the code is rigkit's own:
//!
//! - **Uniform samples.** The clip is sampled every `1 / sample_rate` seconds from its start to
//!   its end (the clip's own key rate when its keys lie on one grid).
//! - **Constant tracks** (every sample the same to within a hair) keep one full-precision value
//!   (three `f32` for a translation or a scale, four for a rotation; one bit per joint and kind
//!   says which tracks are constant).
//! - **Default tracks**, constant tracks whose value is the identity (translation 0, rotation
//!   `(0, 0, 0, ±1)`, scale 1, to within the same hair), are dropped: one bit per joint and kind
//!   says which, and sampling writes the identity there. The track still counts as animated
//!   (sampling writes it, as [`Clip::sample`] would), so what [`CompressedClip::sample`] writes
//!   does not depend on what the output held. (Tracks equal to the skeleton's *rest* transform
//!   are not dropped: the clip does not hold the rest pose, and leaving them unwritten would make
//!   the result depend on the output's previous contents.)
//! - **Range reduction, twice.** Each animated track's components are mapped onto `[0, 1]` by
//!   the track's range over the clip, then, per *segment* of [`SEGMENT_SAMPLES`] samples, by the
//!   segment's range within that (stored in 8 bits per end).
//! - **Variable bit rate.** Per segment and track, every component is stored in the same number
//!   of bits, one of 0 (the middle of the segment's range), 3 to 19, or full `f32` (rotations then
//!   keep all four components). Rotations otherwise keep `x, y, z` with `w ≥ 0` and rebuild `w`.
//! - **The error bound.** The bits are chosen joint by joint, parents first, as the fewest whose
//!   *object-space* error stays within `precision`: the distance, at every sample, between where
//!   the compressed and the original clip put three points at `shell_distance` from the joint
//!   (on its x, y and z axes; a skinned vertex that far from its bone moves by at most that
//!   much). A joint's error includes its parents' errors; when a joint cannot reach the bound
//!   even with its own values exact, its nearest inexact ancestor gets more bits and the search
//!   resumes from there.
//!
//! Sampling ([`CompressedClip::sample`]) decodes the two samples around the time straight from
//! the bits and interpolates (linear for translation and scale, normalised linear on the short
//! arc for rotations); nothing is decompressed ahead.

use glam::{Affine3A, Quat, Vec3A, Vec4};

use crate::anim::clip::{Clip, SamplingCache};
use crate::anim::compressed_decode::{normalise, rotation_w};
use crate::error::{Error, Result};
use crate::math::Transform;
use crate::skeleton::Skeleton;

/// Times this close to a sample (in samples) take the sample's value.
pub(super) const SNAP: f32 = 1e-4;

/// Samples per segment (the last segment may hold fewer).
pub const SEGMENT_SAMPLES: usize = 16;

/// Bits per component, by level; the last level stores the `f32` itself.
pub(super) const LEVEL_BITS: [u32; 19] = [
    0, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 32,
];
pub(super) const RAW: u8 = (LEVEL_BITS.len() - 1) as u8;
/// How many levels above each track's own least level the joint search tries together.
const SPREAD: u8 = 3;

/// How a clip is compressed: the error bound and where it is measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompressOptions {
    /// Largest object-space error allowed, in the skeleton's units.
    pub precision: f32,
    /// Distance from each joint of the points where the error is measured (a skinned vertex's
    /// distance from its bone), in the skeleton's units.
    pub shell_distance: f32,
    /// Samples per second; `None` takes the clip's key rate (see [`CompressedClip::new`]).
    pub sample_rate: Option<f32>,
}

impl CompressOptions {
    /// ACL's defaults (0.01 cm at 3 cm) for a skeleton in metres: 0.0001 at 0.03.
    pub const METRES: CompressOptions = CompressOptions {
        precision: 1e-4,
        shell_distance: 0.03,
        sample_rate: None,
    };

    /// ACL's defaults for a skeleton whose unit is `metres_per_unit` metres.
    pub fn for_units(metres_per_unit: f32) -> CompressOptions {
        CompressOptions {
            precision: 1e-4 / metres_per_unit,
            shell_distance: 0.03 / metres_per_unit,
            sample_rate: None,
        }
    }
}

impl Default for CompressOptions {
    fn default() -> Self {
        Self::METRES
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub(super) enum Kind {
    Translation,
    Rotation,
    Scale,
}

/// An animated (not constant) track: its joint and kind, and its range over the clip.
#[derive(Clone, Copy, Debug)]
pub(super) struct Varying {
    pub(super) joint: u32,
    pub(super) kind: Kind,
    pub(super) min: [f32; 3],
    pub(super) extent: [f32; 3],
}

/// A track with one value (rotations `x y z w`), while compressing.
#[derive(Clone, Copy, Debug)]
struct Constant {
    joint: u32,
    kind: Kind,
    value: [f32; 4],
}

/// Bit `3 * joint + kind` set for each of `tracks`, in `u64` words over `joint_span` joints; no
/// words at all without tracks.
fn bitset(tracks: &[Constant], joint_span: usize) -> Vec<u64> {
    if tracks.is_empty() {
        return Vec::new();
    }
    let mut bits = vec![0u64; (3 * joint_span).div_ceil(64)];
    for c in tracks {
        let b = 3 * c.joint as usize + c.kind as usize;
        bits[b / 64] |= 1 << (b % 64);
    }
    bits
}

/// The identity value of a track of `kind` (translation 0, rotation `(0, 0, 0, 1)`, scale 1).
#[inline]
pub(super) fn identity(kind: Kind) -> Vec4 {
    match kind {
        Kind::Translation => Vec4::ZERO,
        Kind::Rotation => Vec4::W,
        Kind::Scale => Vec4::new(1.0, 1.0, 1.0, 0.0),
    }
}

/// Components a constant track stores: 3, or 4 for a rotation.
#[inline]
pub(super) fn constant_width(kind: Kind) -> usize {
    if kind == Kind::Rotation {
        4
    } else {
        3
    }
}

/// The kind numbered `k` (0 translation, 1 rotation, 2 scale: a track's bit index `% 3`).
#[inline]
pub(super) fn kind_of(k: u32) -> Kind {
    match k {
        0 => Kind::Translation,
        1 => Kind::Rotation,
        _ => Kind::Scale,
    }
}

/// A segment's first bit in the data and its bits per sample.
#[derive(Clone, Copy, Debug)]
pub(super) struct SegmentInfo {
    pub(super) bit_offset: u32,
    pub(super) frame_bits: u32,
}

/// A clip in compressed form, sampled directly (see the module documentation).
#[derive(Clone, Debug)]
pub struct CompressedClip {
    /// Name of the clip it was made from.
    pub name: String,
    pub(super) start: f32,
    pub(super) end: f32,
    pub(super) samples: u32,
    /// Samples per second of clip time (0 for a single sample).
    pub(super) rate: f32,
    pub(super) joint_span: usize,
    options: CompressOptions,
    /// Constant tracks: bit `3 * joint + kind`, 64 to a word (none when there is none).
    pub(super) constant_bits: Vec<u64>,
    /// Their values, 3 per translation or scale and 4 per rotation, in the order of the bits.
    pub(super) constant_values: Vec<f32>,
    /// Default (identity) tracks: bit `3 * joint + kind`, 64 to a word.
    pub(super) defaults: Vec<u64>,
    /// Translations, then rotations, then scales (see [`CompressedClip::kind_span`]).
    pub(super) varying: Vec<Varying>,
    /// Where the rotations and the scales start in `varying`.
    kind_starts: [u32; 2],
    pub(super) segments: Vec<SegmentInfo>,
    /// Level per segment and varying track (`segment * varying + track`).
    pub(super) levels: Vec<u8>,
    /// Segment range per segment and varying track: `min x, y, z, extent x, y, z` in 1/255ths.
    pub(super) ranges: Vec<[u8; 6]>,
    /// The samples' bits, 8 bytes of padding after the last.
    pub(super) data: Vec<u8>,
}

#[derive(Default)]
struct BitWriter {
    bytes: Vec<u8>,
    bits: usize,
}

impl BitWriter {
    fn push(&mut self, value: u32, n: u32) {
        for i in 0..n as usize {
            let bit = self.bits + i;
            if bit >> 3 >= self.bytes.len() {
                self.bytes.push(0);
            }
            if (value >> i) & 1 != 0 {
                self.bytes[bit >> 3] |= 1 << (bit & 7);
            }
        }
        self.bits += n as usize;
    }
}

/// Components stored per sample at `level`.
#[inline(always)]
fn components(kind: Kind, level: u8) -> u32 {
    if kind == Kind::Rotation && level == RAW {
        4
    } else {
        3
    }
}

/// `1 / (2^bits - 1)` by bits, and 1 at 0 bits (where the stored value stands for ½).
pub(super) const STEP: [f32; 33] = {
    let mut t = [1.0f32; 33];
    let mut b = 1;
    while b < 33 {
        t[b] = 1.0 / ((1u64 << b) - 1) as f32;
        b += 1;
    }
    t
};

/// A component's decoding coefficients in a segment: its value is `a + b * q` for the stored
/// `q` (taken as ½ at 0 bits), with `a = min + extent * seg_min / 255` and
/// `b = extent * seg_extent / 255 / (2^bits - 1)`. The compressor and both decoders compute them
/// with this one function, so they agree to the bit.
#[inline(always)]
pub(super) fn coefficients(min: f32, extent: f32, seg: (u8, u8), bits: u32) -> (f32, f32) {
    let lo = seg.0 as f32 * (1.0 / 255.0);
    let span = seg.1 as f32 * (1.0 / 255.0);
    (min + extent * lo, extent * span * STEP[bits as usize])
}

/// The stored `q` as the multiplier of `b` (see [`coefficients`]): `q`, or ½ at 0 bits.
#[inline(always)]
pub(super) fn multiplier(q: u32, bits: u32) -> f32 {
    q as f32 + if bits == 0 { 0.5 } else { 0.0 }
}

/// The value a quantised component stands for (see [`coefficients`]). The compressor measures
/// its error on this very function.
#[inline(always)]
pub(super) fn dequantise(q: u32, bits: u32, min: f32, extent: f32, seg: (u8, u8)) -> f32 {
    let (a, b) = coefficients(min, extent, seg, bits);
    a + b * multiplier(q, bits)
}

/// A quantised track value (not [`RAW`]) as the decoders return it at a sample: xyz, or a
/// rotation in xyzw (`w` rebuilt, then normalised).
#[inline(always)]
fn dequantised(track: &Varying, bits: u32, q: [u32; 3], range: &[u8; 6]) -> Vec4 {
    let v: [f32; 3] = std::array::from_fn(|c| {
        dequantise(
            q[c],
            bits,
            track.min[c],
            track.extent[c],
            (range[c], range[3 + c]),
        )
    });
    if track.kind == Kind::Rotation {
        Vec4::from_array(normalise([v[0], v[1], v[2], rotation_w(v[0], v[1], v[2])]))
    } else {
        Vec4::new(v[0], v[1], v[2], 0.0)
    }
}

#[inline(always)]
fn apply(out: &mut Transform, kind: Kind, v: Vec4) {
    match kind {
        Kind::Translation => out.translation = v.truncate(),
        Kind::Rotation => out.rotation = Quat::from_vec4(v),
        Kind::Scale => out.scale = v.truncate(),
    }
}

impl CompressedClip {
    /// Compresses `clip`, which animates joints of `skeleton`. The clip is sampled every
    /// `1 / rate` seconds from its start to its end, where `rate` is `options.sample_rate`, or
    /// the clip's key rate: `1 / step` for the smallest step between two keys of a track
    /// (no more than 240 Hz), adjusted so that the samples end on the clip's last key. Joints
    /// the clip does not animate count with their rest transforms.
    pub fn new(clip: &Clip, skeleton: &Skeleton, options: CompressOptions) -> Result<Self> {
        let element = || format!("clip '{}'", clip.name);
        let positive = |x: f32| x > 0.0 && x.is_finite();
        if !positive(options.precision) || !positive(options.shell_distance) {
            return Err(Error::invalid(
                element(),
                format!(
                    "compression needs a positive precision and shell distance (got {} and {})",
                    options.precision, options.shell_distance
                ),
            ));
        }
        let joints = skeleton.len();
        clip.check_joint_count(joints)?;
        let duration = clip.duration();
        let rate = match options.sample_rate {
            Some(r) if r > 0.0 && r.is_finite() => r,
            Some(r) => {
                return Err(Error::invalid(
                    element(),
                    format!("sample rate {r} is not a positive number"),
                ))
            }
            None => key_rate(clip),
        };
        let samples = if duration > 0.0 {
            ((duration * rate).round() as usize).max(1) + 1
        } else {
            1
        };
        if samples > u32::MAX as usize / 2 {
            return Err(Error::invalid(element(), "too many samples"));
        }
        let rate = if samples > 1 {
            (samples - 1) as f32 / duration
        } else {
            0.0
        };

        // The original clip at every sample, over the rest pose.
        let rest = skeleton.rest_pose();
        let mut raw = Vec::with_capacity(samples * joints);
        let mut cache = SamplingCache::new(clip);
        let mut pose = rest.to_vec();
        for s in 0..samples {
            pose.copy_from_slice(rest);
            clip.sample(sample_time(clip.start(), rate, s), &mut cache, &mut pose)?;
            raw.extend_from_slice(&pose);
        }

        let mut animated = vec![[false; 3]; joints];
        for t in clip.translations() {
            animated[t.joint as usize][0] = true;
        }
        for t in clip.rotations() {
            animated[t.joint as usize][1] = true;
        }
        for t in clip.scales() {
            animated[t.joint as usize][2] = true;
        }
        let value = |s: usize, j: usize, kind: Kind| value_of(&raw[s * joints + j], kind);
        // Tracks: constant, or varying with their clip ranges (rotations on w ≥ 0).
        let mut constants = Vec::new();
        // Constant tracks at the identity: dropped, sampling writes the identity.
        let mut default_tracks: Vec<Constant> = Vec::new();
        let mut varying = Vec::new();
        // Per joint, the indices into `varying` of its T, R, S (u32::MAX when not varying).
        let mut slots = vec![[u32::MAX; 3]; joints];
        for j in 0..joints {
            for (k, kind) in [Kind::Translation, Kind::Rotation, Kind::Scale]
                .into_iter()
                .enumerate()
            {
                if !animated[j][k] {
                    continue;
                }
                let first = value(0, j, kind);
                let tolerance = if kind == Kind::Rotation {
                    1e-7
                } else {
                    options.precision * 1e-3
                };
                // Rotations: within the tolerance of the first sample or of its opposite.
                let constant = (1..samples).all(|s| {
                    let v = value(s, j, kind);
                    (v - first).abs().max_element() <= tolerance
                        || (kind == Kind::Rotation && (v + first).abs().max_element() <= tolerance)
                });
                if constant {
                    let id = identity(kind);
                    // Exactly the identity (`-0.0` counts as 0, and `w = -1` as the same
                    // rotation): the search then sees the very pose the sampler gives.
                    let default = first == id || (kind == Kind::Rotation && first == -id);
                    let list = if default {
                        &mut default_tracks
                    } else {
                        &mut constants
                    };
                    list.push(Constant {
                        joint: j as u32,
                        kind,
                        value: if default { id } else { first }.to_array(),
                    });
                    continue;
                }
                let mut min = [f32::INFINITY; 3];
                let mut max = [f32::NEG_INFINITY; 3];
                for s in 0..samples {
                    let v = stored(kind, value(s, j, kind));
                    for c in 0..3 {
                        min[c] = min[c].min(v[c]);
                        max[c] = max[c].max(v[c]);
                    }
                }
                slots[j][k] = varying.len() as u32;
                varying.push(Varying {
                    joint: j as u32,
                    kind,
                    min,
                    extent: std::array::from_fn(|c| max[c] - min[c]),
                });
            }
        }

        // Varying tracks kind by kind (translations, rotations, scales), for the lane decoder.
        let mut order: Vec<usize> = (0..varying.len()).collect();
        order.sort_by_key(|&i| varying[i].kind as u8);
        let mut moved = vec![0u32; varying.len()];
        for (to, &from) in order.iter().enumerate() {
            moved[from] = to as u32;
        }
        let varying: Vec<Varying> = order.iter().map(|&i| varying[i]).collect();
        for s in slots.iter_mut().flatten() {
            if *s != u32::MAX {
                *s = moved[*s as usize];
            }
        }
        let count_of = |kind: Kind| varying.iter().filter(|v| v.kind == kind).count() as u32;
        let kind_starts = [
            count_of(Kind::Translation),
            count_of(Kind::Translation) + count_of(Kind::Rotation),
        ];

        // The base local pose at every sample: the original with constants put in.
        let mut base = raw.clone();
        for s in 0..samples {
            for c in constants.iter().chain(&default_tracks) {
                apply(
                    &mut base[s * joints + c.joint as usize],
                    c.kind,
                    Vec4::from_array(c.value),
                );
            }
        }
        let mut model = vec![Affine3A::IDENTITY; samples * joints];
        for s in 0..samples {
            fk(
                skeleton,
                &raw[s * joints..(s + 1) * joints],
                &mut model[s * joints..(s + 1) * joints],
            );
        }

        let search = Search {
            skeleton,
            varying: &varying,
            slots: &slots,
            joints,
            shell: [
                Vec3A::new(options.shell_distance, 0.0, 0.0),
                Vec3A::new(0.0, options.shell_distance, 0.0),
                Vec3A::new(0.0, 0.0, options.shell_distance),
            ],
            target: options.precision * MARGIN,
            leaves: leaves_below(skeleton),
        };
        let mut writer = BitWriter::default();
        let segment_count = samples.div_ceil(SEGMENT_SAMPLES);
        let mut segments = Vec::with_capacity(segment_count);
        let mut levels = Vec::with_capacity(segment_count * varying.len());
        let mut ranges = Vec::with_capacity(segment_count * varying.len());
        for seg in 0..segment_count {
            let first = seg * SEGMENT_SAMPLES;
            let count = SEGMENT_SAMPLES.min(samples - first);
            let span = first * joints..(first + count) * joints;
            let data = search.prepare(&raw[span.clone()], &base[span.clone()], &model[span], count);
            let seg_levels = search.levels(&data);
            let (seg_ranges, normalised) = (&data.ranges, &data.normalised);
            let frame_bits: u32 = varying
                .iter()
                .zip(&seg_levels)
                .map(|(v, &l)| components(v.kind, l) * LEVEL_BITS[l as usize])
                .sum();
            if writer.bits > u32::MAX as usize - frame_bits as usize * count {
                return Err(Error::invalid(element(), "too large to compress"));
            }
            segments.push(SegmentInfo {
                bit_offset: writer.bits as u32,
                frame_bits,
            });
            for f in 0..count {
                for (i, v) in varying.iter().enumerate() {
                    let level = seg_levels[i];
                    let bits = LEVEL_BITS[level as usize];
                    if level == RAW {
                        let x = value(first + f, v.joint as usize, v.kind);
                        for c in 0..components(v.kind, level) as usize {
                            writer.push(x[c].to_bits(), 32);
                        }
                    } else {
                        let unit = normalised[f * varying.len() + i];
                        for (c, &x) in unit.iter().enumerate() {
                            writer.push(quantise(x, seg_ranges[i], c, bits), bits);
                        }
                    }
                }
            }
            levels.extend_from_slice(&seg_levels);
            ranges.extend_from_slice(seg_ranges);
        }
        let mut data = writer.bytes;
        data.extend_from_slice(&[0; 8]);
        let joint_span = constants
            .iter()
            .chain(&default_tracks)
            .map(|c| c.joint)
            .chain(varying.iter().map(|v| v.joint))
            .max()
            .map_or(0, |j| j as usize + 1);
        Ok(CompressedClip {
            name: clip.name.clone(),
            start: clip.start(),
            end: clip.end(),
            samples: samples as u32,
            rate,
            joint_span,
            options,
            constant_bits: bitset(&constants, joint_span),
            constant_values: {
                // In the order of the bits: joint by joint, T R S.
                constants.sort_by_key(|c| (c.joint, c.kind as u8));
                constants
                    .iter()
                    .flat_map(|c| c.value[..constant_width(c.kind)].to_vec())
                    .collect()
            },
            defaults: bitset(&default_tracks, joint_span),
            varying,
            kind_starts,
            segments,
            levels,
            ranges,
            data,
        })
    }

    /// Time of the first sample (the clip's start), seconds.
    pub fn start(&self) -> f32 {
        self.start
    }

    /// Time of the last sample (the clip's end), seconds.
    pub fn end(&self) -> f32 {
        self.end
    }

    /// `end() - start()`, seconds.
    pub fn duration(&self) -> f32 {
        self.end - self.start
    }

    /// Number of uniform samples stored.
    pub fn sample_count(&self) -> usize {
        self.samples as usize
    }

    /// Samples per second (0 for a clip of one sample).
    pub fn sample_rate(&self) -> f32 {
        self.rate
    }

    /// The options it was compressed with.
    pub fn options(&self) -> CompressOptions {
        self.options
    }

    /// Tracks kept as one value, and tracks stored per sample (default tracks, dropped, are
    /// in neither: [`CompressedClip::default_track_count`]).
    pub fn track_counts(&self) -> (usize, usize) {
        let constants = self.constant_bits.iter().map(|w| w.count_ones() as usize);
        (constants.sum(), self.varying.len())
    }

    /// Constant tracks at the identity, dropped from the clip (sampling writes the identity).
    pub fn default_track_count(&self) -> usize {
        self.defaults.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// Mean bits per stored component over every segment and varying track (0 without any).
    pub fn mean_bits(&self) -> f32 {
        if self.levels.is_empty() {
            return 0.0;
        }
        let total: u64 = self
            .levels
            .iter()
            .map(|&l| LEVEL_BITS[l as usize] as u64)
            .sum();
        total as f32 / self.levels.len() as f32
    }

    /// Bytes of memory the compressed clip holds (its arrays and fixed fields; not the name).
    pub fn byte_size(&self) -> usize {
        use std::mem::size_of;
        size_of::<Self>() - size_of::<String>()
            + self.constant_bits.len() * size_of::<u64>()
            + self.constant_values.len() * size_of::<f32>()
            + self.defaults.len() * size_of::<u64>()
            + self.varying.len() * size_of::<Varying>()
            + self.segments.len() * size_of::<SegmentInfo>()
            + self.levels.len()
            + self.ranges.len() * 6
            + self.data.len()
    }

    /// Checks that a pose of `joint_count` joints holds every joint the clip animates.
    pub fn check_joint_count(&self, joint_count: usize) -> Result<()> {
        if self.joint_span > joint_count {
            return Err(Error::invalid(
                "pose",
                format!(
                    "has {joint_count} joints, compressed clip '{}' animates joint {}",
                    self.name,
                    self.joint_span - 1
                ),
            ));
        }
        Ok(())
    }

    /// Writes the clip's value at `time` (clamped to its range; NaN is its start) into the
    /// animated components of `out`; others keep their value, as with [`Clip::sample`]. The
    /// clip's default tracks (constant at the identity, dropped from storage) are animated
    /// components too: they are written as the identity, whatever `out` held. At a
    /// sample's time the value is that sample's; between two, translation and scale are
    /// interpolated linearly, rotations by normalised linear interpolation on the short arc.
    /// Times within 1e-4 of a sample step of a sample (or a few ulps, far into long clips) are
    /// taken as that sample, so that `start + s / sample_rate()` gives sample `s` exactly.
    pub fn sample(&self, time: f32, out: &mut [Transform]) -> Result<()> {
        self.check_joint_count(out.len())?;
        self.sample_lanes(time, out);
        Ok(())
    }

    /// The indices in `varying` of the tracks of `kind`.
    pub(super) fn kind_span(&self, kind: Kind) -> std::ops::Range<usize> {
        let [r, s] = self.kind_starts.map(|x| x as usize);
        match kind {
            Kind::Translation => 0..r,
            Kind::Rotation => r..s,
            Kind::Scale => s..self.varying.len(),
        }
    }

    /// Samples into a pose that starts as `rest` (convenience over [`CompressedClip::sample`]).
    pub fn sample_pose(&self, rest: &[Transform], time: f32) -> Result<Vec<Transform>> {
        let mut pose = rest.to_vec();
        self.sample(time, &mut pose)?;
        Ok(pose)
    }
}

/// Time of sample `s`.
#[inline]
fn sample_time(start: f32, rate: f32, s: usize) -> f32 {
    if s == 0 {
        start
    } else {
        start + s as f32 / rate
    }
}

/// The clip's key rate: one over the smallest step between two keys of any track, at most
/// 240 Hz; 30 Hz for a clip with no two keys.
fn key_rate(clip: &Clip) -> f32 {
    let steps = clip
        .translations()
        .iter()
        .map(|t| &t.times)
        .chain(clip.rotations().iter().map(|t| &t.times))
        .chain(clip.scales().iter().map(|t| &t.times))
        .flat_map(|times| times.windows(2).map(|w| w[1] - w[0]));
    let step = steps.fold(f32::INFINITY, f32::min);
    if step.is_finite() && step > 0.0 {
        (1.0 / step).min(240.0)
    } else {
        30.0
    }
}

/// The components a track stores: xyz, for rotations on the `w ≥ 0` side.
#[inline]
fn stored(kind: Kind, v: Vec4) -> [f32; 3] {
    let v = if kind == Kind::Rotation && v.w < 0.0 {
        -v
    } else {
        v
    };
    [v.x, v.y, v.z]
}

/// `unit` (a component in the clip's range, 0..1) as a `bits`-bit value in the segment's range.
#[inline]
fn quantise(unit: f32, range: [u8; 6], c: usize, bits: u32) -> u32 {
    if bits == 0 {
        return 0;
    }
    let (min, extent) = (range[c] as f32 / 255.0, range[3 + c] as f32 / 255.0);
    let in_segment = if extent > 0.0 {
        ((unit - min) / extent).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let max = ((1u32 << bits) - 1) as f32;
    (in_segment * max).round() as u32
}

/// Forward kinematics of one pose (parents first, as [`Skeleton`] orders joints).
fn fk(skeleton: &Skeleton, local: &[Transform], model: &mut [Affine3A]) {
    for (j, (&p, l)) in skeleton.parents().iter().zip(local).enumerate() {
        let m = l.to_affine();
        model[j] = if p == Skeleton::NO_PARENT {
            m
        } else {
            model[p as usize] * m
        };
    }
}

/// The bit-rate search over one segment.
struct Search<'a> {
    skeleton: &'a Skeleton,
    varying: &'a [Varying],
    slots: &'a [[u32; 3]],
    joints: usize,
    shell: [Vec3A; 3],
    /// The bound the search keeps to: [`MARGIN`] under the precision asked for.
    target: f32,
    /// Per joint, the leaf joints below it (none for a leaf).
    leaves: Vec<Vec<u32>>,
}

/// A joint's error, carried rigidly to the shells of the leaves below it (their own values
/// exact), must stay within this fraction of the bound: the rest is theirs. Without it a parent
/// spends the whole bound and every joint below has to be exact.
const HEADROOM: f32 = 0.85;

/// Per joint, the leaves (joints without children) below it.
fn leaves_below(skeleton: &Skeleton) -> Vec<Vec<u32>> {
    let parents = skeleton.parents();
    let n = parents.len();
    let mut has_child = vec![false; n];
    for &p in parents {
        if p != Skeleton::NO_PARENT {
            has_child[p as usize] = true;
        }
    }
    let mut below = vec![Vec::new(); n];
    for leaf in (0..n).filter(|&j| !has_child[j]) {
        let mut a = parents[leaf];
        while a != Skeleton::NO_PARENT {
            below[a as usize].push(leaf as u32);
            a = parents[a as usize];
        }
    }
    below
}

/// The search keeps this fraction of the precision, leaving room for the rounding of times
/// near a sample at playback (the slightest interpolation renormalises rotations, which moves a
/// point a metre from the root by ~1e-7 of its distance).
const MARGIN: f32 = 0.99;

/// One segment's samples as the search reads them.
struct SegmentData<'a> {
    count: usize,
    /// Original local poses, sample by sample.
    raw: &'a [Transform],
    /// Local poses with the constant tracks' values.
    base: &'a [Transform],
    /// The original's model matrices.
    model: &'a [Affine3A],
    /// Every varying track's components in its clip range (sample by sample, track by track).
    normalised: Vec<[f32; 3]>,
    /// Segment ranges by varying track.
    ranges: Vec<[u8; 6]>,
}

impl Search<'_> {
    /// Normalised components and segment ranges of `count` samples.
    fn prepare<'a>(
        &self,
        raw: &'a [Transform],
        base: &'a [Transform],
        model: &'a [Affine3A],
        count: usize,
    ) -> SegmentData<'a> {
        let n = self.varying.len();
        let mut normalised = vec![[0.0f32; 3]; count * n];
        let mut ranges = vec![[0u8; 6]; n];
        for (i, v) in self.varying.iter().enumerate() {
            let mut lo = [f32::INFINITY; 3];
            let mut hi = [f32::NEG_INFINITY; 3];
            for f in 0..count {
                let x = stored(
                    v.kind,
                    value_of(&raw[f * self.joints + v.joint as usize], v.kind),
                );
                let unit: [f32; 3] = std::array::from_fn(|c| {
                    if v.extent[c] > 0.0 {
                        ((x[c] - v.min[c]) / v.extent[c]).clamp(0.0, 1.0)
                    } else {
                        0.0
                    }
                });
                for c in 0..3 {
                    lo[c] = lo[c].min(unit[c]);
                    hi[c] = hi[c].max(unit[c]);
                }
                normalised[f * n + i] = unit;
            }
            for c in 0..3 {
                let a = (lo[c] * 255.0).floor().clamp(0.0, 255.0);
                let b = (hi[c] * 255.0).ceil().clamp(a, 255.0);
                ranges[i][c] = a as u8;
                ranges[i][3 + c] = (b - a) as u8;
            }
        }
        SegmentData {
            count,
            raw,
            base,
            model,
            normalised,
            ranges,
        }
    }

    /// Track `i`'s value at sample `f` stored at `level`, as the decoders return it at a sample.
    #[inline]
    fn decoded(&self, seg: &SegmentData, i: usize, f: usize, level: u8) -> Vec4 {
        let v = &self.varying[i];
        if level == RAW {
            return value_of(&seg.raw[f * self.joints + v.joint as usize], v.kind);
        }
        let bits = LEVEL_BITS[level as usize];
        let unit = seg.normalised[f * self.varying.len() + i];
        let q = std::array::from_fn(|c| quantise(unit[c], seg.ranges[i], c, bits));
        dequantised(v, bits, q, &seg.ranges[i])
    }

    /// Joint `j`'s model matrices with its tracks `own` at levels `lv` (its parent's taken
    /// from `lossy`); written into `lossy` if the error stays within the bound, or if `always`.
    fn evaluate(
        &self,
        seg: &SegmentData,
        j: usize,
        own: &[usize],
        lv: &[u8],
        lossy: &mut [Affine3A],
        always: bool,
    ) -> bool {
        let joints = self.joints;
        let parent = self.skeleton.parents()[j];
        let mut mats = [Affine3A::IDENTITY; SEGMENT_SAMPLES];
        let mut within = true;
        for (f, out) in mats.iter_mut().enumerate().take(seg.count) {
            let mut local = seg.base[f * joints + j];
            for (&i, &l) in own.iter().zip(lv) {
                apply(&mut local, self.varying[i].kind, self.decoded(seg, i, f, l));
            }
            let m = local.to_affine();
            let m = match parent {
                Skeleton::NO_PARENT => m,
                p => lossy[f * joints + p as usize] * m,
            };
            let r = &seg.model[f * joints + j];
            if within {
                for v in self.shell {
                    if (m.transform_point3a(v) - r.transform_point3a(v)).length() > self.target {
                        within = false;
                        if !always {
                            return false;
                        }
                    }
                }
            }
            if !always && !self.leaves[j].is_empty() {
                // The error carried to the leaves' shells: `m r⁻¹` moves each of their points.
                let carried = m * r.inverse();
                let limit = self.target * HEADROOM;
                for &l in &self.leaves[j] {
                    let leaf = &seg.model[f * joints + l as usize];
                    for v in self.shell {
                        let x = leaf.transform_point3a(v);
                        if (carried.transform_point3a(x) - x).length() > limit {
                            return false;
                        }
                    }
                }
            }
            *out = m;
        }
        for (f, m) in mats.iter().enumerate().take(seg.count) {
            lossy[f * joints + j] = *m;
        }
        within
    }

    /// The fewest bits for joint `j`'s tracks `own` (no level under `floor`) that keep it
    /// within the bound, its matrices written into `lossy`; `None` if even exact values miss.
    fn choose(
        &self,
        seg: &SegmentData,
        j: usize,
        own: &[usize],
        floor: &[u8],
        lossy: &mut [Affine3A],
    ) -> Option<Vec<u8>> {
        if own.is_empty() {
            return self.evaluate(seg, j, own, &[], lossy, false).then(Vec::new);
        }
        // Each track's least level with the others exact.
        let mut least = Vec::with_capacity(own.len());
        for (a, &i) in own.iter().enumerate() {
            let mut lv = vec![RAW; own.len()];
            let mut l = floor[i];
            loop {
                lv[a] = l;
                if l == RAW || self.evaluate(seg, j, own, &lv, lossy, false) {
                    break;
                }
                l += 1;
            }
            least.push(l);
        }
        // Combinations from there, fewest bits first.
        let mut combos: Vec<Vec<u8>> = vec![Vec::new()];
        for &l in &least {
            let options: Vec<u8> = (l..=(l + SPREAD).min(RAW))
                .chain(std::iter::once(RAW))
                .collect();
            combos = combos
                .into_iter()
                .flat_map(|c| {
                    options.iter().map(move |&o| {
                        let mut c = c.clone();
                        c.push(o);
                        c
                    })
                })
                .collect();
        }
        let cost = |c: &Vec<u8>| -> u32 {
            c.iter()
                .zip(own)
                .map(|(&l, &i)| components(self.varying[i].kind, l) * LEVEL_BITS[l as usize])
                .sum()
        };
        combos.sort_by_key(|c| (cost(c), c.clone()));
        combos.dedup();
        combos
            .into_iter()
            .find(|c| self.evaluate(seg, j, own, c, lossy, false))
    }

    /// Chooses the levels of one segment: joints parents first, each with the fewest bits that
    /// keep it within the bound given its parents' errors.
    fn levels(&self, seg: &SegmentData) -> Vec<u8> {
        let n = self.varying.len();
        let joints = self.joints;
        let parents = self.skeleton.parents();
        let mut levels = vec![RAW; n];
        let mut floor = vec![0u8; n];
        let mut lossy = vec![Affine3A::IDENTITY; seg.count * joints];
        let own_tracks = |j: usize| -> Vec<usize> {
            self.slots[j]
                .iter()
                .filter(|&&s| s != u32::MAX)
                .map(|&s| s as usize)
                .collect()
        };
        let mut j = 0;
        while j < joints {
            let own = own_tracks(j);
            if let Some(lv) = self.choose(seg, j, &own, &floor, &mut lossy) {
                for (&i, l) in own.iter().zip(lv) {
                    levels[i] = l;
                }
                j += 1;
                continue;
            }
            // Out of reach with this joint's values exact: more bits for the nearest ancestor
            // not yet exact, and the search again from there.
            let mut a = parents[j];
            let mut bumped = None;
            while a != Skeleton::NO_PARENT {
                let theirs: Vec<usize> = own_tracks(a as usize)
                    .into_iter()
                    .filter(|&i| levels[i] < RAW)
                    .collect();
                if !theirs.is_empty() {
                    for i in theirs {
                        floor[i] = levels[i] + 1;
                    }
                    bumped = Some(a as usize);
                    break;
                }
                a = parents[a as usize];
            }
            match bumped {
                Some(a) => j = a,
                None => {
                    // Everything above is exact: what is left is float rounding. Keep exact.
                    for &i in &own {
                        levels[i] = RAW;
                    }
                    self.evaluate(seg, j, &own, &vec![RAW; own.len()], &mut lossy, true);
                    j += 1;
                }
            }
        }
        levels
    }
}

/// A local transform's component of `kind` (xyz, or a rotation's xyzw).
#[inline(always)]
fn value_of(t: &Transform, kind: Kind) -> Vec4 {
    match kind {
        Kind::Translation => t.translation.extend(0.0),
        Kind::Rotation => Vec4::from(t.rotation),
        Kind::Scale => t.scale.extend(0.0),
    }
}
