//! A clip's playback layout: what [`crate::anim::Clip::sample`] reads.
//!
//! Sampling track by track loads two keys from each of ~200 separate buffers per frame and finds
//! the key of every track again, though captured and exported clips key all their tracks at the
//! same times. Here tracks are grouped by key times (a *timeline*), kind and interpolation; a
//! timeline's key is found once per sample (by index arithmetic when its keys are uniformly
//! spaced, from the previous call's key otherwise), and a group's values are stored key by key
//! in SoA blocks of four tracks (`x x x x | y y y y | ...`), so that one sample reads two
//! contiguous rows and interpolates four tracks per SIMD operation (ozz-animation's
//! `SoaTransform` idea, without its time-sorted key stream: tracks that share a timeline need
//! none). Tracks with their own key times form groups of one and cost what a track used to.

use std::collections::HashMap;

use glam::{Mat4, Quat, Vec3, Vec4};

use crate::anim::track::{hermite, key_before, slerp, Interpolation, Track};
use crate::math::Transform;

/// Key times shared by one or more groups.
#[derive(Clone, Debug)]
struct Timeline {
    times: Vec<f32>,
    /// `1 / step` when key `k` lies within a quarter step of `times[0] + k * step`; 0 otherwise.
    inv_step: f32,
}

/// Where a sample falls on a timeline: keys `k0`, `k1` (equal outside the keys' range), the
/// fraction `u` between them and their time distance `dt`.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Span {
    k0: u32,
    k1: u32,
    u: f32,
    dt: f32,
}

impl Timeline {
    fn new(times: Vec<f32>) -> Self {
        let last = times.len() - 1;
        let step = if last > 0 {
            (times[last] - times[0]) / last as f32
        } else {
            0.0
        };
        let uniform = step > 0.0
            && times
                .iter()
                .enumerate()
                .all(|(k, &t)| (t - (times[0] + k as f32 * step)).abs() <= 0.25 * step);
        Timeline {
            times,
            inv_step: if uniform { step.recip() } else { 0.0 },
        }
    }

    /// Finds the keys around `time` (the first and last keys hold outside the range; NaN holds
    /// the first). `cursor` is only a hint: the previous call's key, so that forward playback
    /// on irregular keys costs a comparison or two instead of a search.
    #[inline]
    fn locate(&self, time: f32, cursor: &mut u32) -> Span {
        let times = &self.times;
        let last = times.len() - 1;
        // `!(a > b)` on purpose: a NaN time takes this branch too.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(time > times[0]) || last == 0 {
            *cursor = 0;
            return Span::default();
        }
        if time >= times[last] {
            *cursor = last as u32;
            return Span {
                k0: last as u32,
                k1: last as u32,
                u: 0.0,
                dt: 0.0,
            };
        }
        let guess = if self.inv_step > 0.0 {
            ((time - times[0]) * self.inv_step) as usize
        } else {
            *cursor as usize
        };
        // From here `times[0] < time < times[last]`.
        let k = key_before(times, time, guess);
        *cursor = k as u32;
        let dt = times[k + 1] - times[k];
        Span {
            k0: k as u32,
            k1: k as u32 + 1,
            u: (time - times[k]) / dt,
            dt,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Kind {
    Translation,
    Rotation,
    Scale,
}

/// Tracks of one kind and interpolation on one timeline.
#[derive(Clone, Debug)]
struct Group {
    kind: Kind,
    interpolation: Interpolation,
    timeline: usize,
    /// The joint of each track; blocks hold tracks `4b..4b+4`.
    joints: Vec<u32>,
    /// Vec4s per key: `blocks × components`, three times that for cubic splines (in-tangents,
    /// values, out-tangents).
    row: usize,
    /// Key rows; lanes past the last track repeat it.
    data: Vec<Vec4>,
}

impl Group {
    fn blocks(&self) -> usize {
        self.joints.len().div_ceil(4)
    }
}

/// Translation, rotation and scale tracks.
pub(crate) type Tracks = (Vec<Track<Vec3>>, Vec<Track<Quat>>, Vec<Track<Vec3>>);

/// A clip's tracks in playback layout.
#[derive(Clone, Debug, Default)]
pub(crate) struct Packed {
    timelines: Vec<Timeline>,
    groups: Vec<Group>,
    /// Per kind (translation, rotation, scale), each given track's group and place in it, in
    /// the order given: what [`Packed::tracks`] rebuilds them from.
    order: [Vec<(u32, u32)>; 3],
    /// Tracks given but not played (an earlier track on a component a later one animates too).
    overridden: usize,
}

/// A key value as SIMD lane components.
trait Lanes: Copy {
    const COMPONENTS: usize;
    fn lane(self, c: usize) -> f32;
}

impl Lanes for Vec3 {
    const COMPONENTS: usize = 3;
    fn lane(self, c: usize) -> f32 {
        self[c]
    }
}

impl Lanes for Quat {
    const COMPONENTS: usize = 4;
    fn lane(self, c: usize) -> f32 {
        Vec4::from(self)[c]
    }
}

impl Packed {
    /// Groups the tracks; when several tracks animate the same component of one joint, the
    /// last one wins, as when they are applied in order.
    pub(crate) fn new(
        translations: &[Track<Vec3>],
        rotations: &[Track<Quat>],
        scales: &[Track<Vec3>],
    ) -> Packed {
        let mut packed = Packed::default();
        let mut timelines: HashMap<Vec<u32>, usize> = HashMap::new();
        let mut groups: HashMap<(Kind, usize, u8), usize> = HashMap::new();
        let mut members: Vec<Vec<usize>> = Vec::new();
        let mut add = |kind: Kind,
                       i: usize,
                       joint: u32,
                       interpolation: Interpolation,
                       times: &[f32],
                       all: &[u32]| {
            if all[i + 1..].contains(&joint) {
                packed.overridden += 1;
                return;
            }
            let bits: Vec<u32> = times.iter().map(|t| t.to_bits()).collect();
            let timeline = *timelines.entry(bits).or_insert_with(|| {
                packed.timelines.push(Timeline::new(times.to_vec()));
                packed.timelines.len() - 1
            });
            let g = *groups
                .entry((kind, timeline, interpolation as u8))
                .or_insert_with(|| {
                    packed.groups.push(Group {
                        kind,
                        interpolation,
                        timeline,
                        joints: Vec::new(),
                        row: 0,
                        data: Vec::new(),
                    });
                    members.push(Vec::new());
                    packed.groups.len() - 1
                });
            packed.order[kind as usize].push((g as u32, packed.groups[g].joints.len() as u32));
            packed.groups[g].joints.push(joint);
            members[g].push(i);
        };
        let joints = |tracks: &[Track<Vec3>]| tracks.iter().map(|t| t.joint).collect::<Vec<_>>();
        let (jt, js) = (joints(translations), joints(scales));
        let jr: Vec<u32> = rotations.iter().map(|t| t.joint).collect();
        for (i, t) in translations.iter().enumerate() {
            add(
                Kind::Translation,
                i,
                t.joint,
                t.interpolation,
                &t.times,
                &jt,
            );
        }
        for (i, t) in rotations.iter().enumerate() {
            add(Kind::Rotation, i, t.joint, t.interpolation, &t.times, &jr);
        }
        for (i, t) in scales.iter().enumerate() {
            add(Kind::Scale, i, t.joint, t.interpolation, &t.times, &js);
        }
        for (g, m) in packed.groups.iter_mut().zip(&members) {
            let keys = packed.timelines[g.timeline].times.len();
            match g.kind {
                Kind::Translation => fill(
                    g,
                    keys,
                    &m.iter().map(|&i| &translations[i]).collect::<Vec<_>>(),
                ),
                Kind::Rotation => fill(
                    g,
                    keys,
                    &m.iter().map(|&i| &rotations[i]).collect::<Vec<_>>(),
                ),
                Kind::Scale => fill(g, keys, &m.iter().map(|&i| &scales[i]).collect::<Vec<_>>()),
            }
        }
        packed
    }

    pub(crate) fn timeline_count(&self) -> usize {
        self.timelines.len()
    }

    /// Whether [`Packed::tracks`] gives back every track given to [`Packed::new`].
    pub(crate) fn rebuilds_tracks(&self) -> bool {
        self.overridden == 0
    }

    /// Tracks played, of all kinds.
    pub(crate) fn track_count(&self) -> usize {
        self.order.iter().map(Vec::len).sum()
    }

    /// Bytes of key times and key rows held.
    pub(crate) fn byte_size(&self) -> usize {
        let times: usize = self.timelines.iter().map(|t| 4 * t.times.len()).sum();
        let rows: usize = self
            .groups
            .iter()
            .map(|g| 16 * g.data.len() + 4 * g.joints.len())
            .sum();
        times + rows + 8 * self.track_count()
    }

    /// The tracks played, rebuilt from the key rows: the same joints, interpolations, key times
    /// and values (the same bits), in the order given to [`Packed::new`].
    pub(crate) fn tracks(&self) -> Tracks {
        let vectors = |kind: usize| {
            self.order[kind]
                .iter()
                .map(|&(g, i)| self.track(g, i, |c| Vec3::new(c[0], c[1], c[2])))
                .collect()
        };
        let rotations = self.order[1]
            .iter()
            .map(|&(g, i)| self.track(g, i, |c| Quat::from_xyzw(c[0], c[1], c[2], c[3])))
            .collect();
        (vectors(0), rotations, vectors(2))
    }

    fn track<T: Lanes>(&self, g: u32, i: u32, make: impl Fn([f32; 4]) -> T) -> Track<T> {
        let g = &self.groups[g as usize];
        let times = self.timelines[g.timeline].times.clone();
        let slots = if g.interpolation == Interpolation::CubicSpline {
            3
        } else {
            1
        };
        let (comps, blocks) = (T::COMPONENTS, g.blocks());
        let (b, lane) = (i as usize / 4, i as usize % 4);
        let mut values = Vec::with_capacity(times.len() * slots);
        for k in 0..times.len() {
            for slot in 0..slots {
                let at = k * g.row + (slot * blocks + b) * comps;
                let mut c = [0.0; 4];
                for (x, v) in c.iter_mut().zip(&g.data[at..at + comps]) {
                    *x = v[lane];
                }
                values.push(make(c));
            }
        }
        Track {
            joint: g.joints[i as usize],
            interpolation: g.interpolation,
            times,
            values,
        }
    }

    /// Writes every group's value at `time` into `out` (long enough for every joint: the caller
    /// checks). `cursors` and `spans` hold one entry per timeline.
    pub(crate) fn sample(
        &self,
        time: f32,
        cursors: &mut [u32],
        spans: &mut [Span],
        out: &mut [Transform],
    ) {
        for ((tl, c), s) in self
            .timelines
            .iter()
            .zip(cursors.iter_mut())
            .zip(spans.iter_mut())
        {
            *s = tl.locate(time, c);
        }
        for g in &self.groups {
            let span = spans[g.timeline];
            match g.kind {
                Kind::Rotation => sample_rotations(g, span, out),
                Kind::Translation => sample_vectors(g, span, out, |t, v| t.translation = v),
                Kind::Scale => sample_vectors(g, span, out, |t, v| t.scale = v),
            }
        }
    }
}

/// Lays out `tracks` (the group's, in order) key row by key row.
fn fill<T: Lanes>(g: &mut Group, keys: usize, tracks: &[&Track<T>]) {
    let slots = if g.interpolation == Interpolation::CubicSpline {
        3
    } else {
        1
    };
    let comps = T::COMPONENTS;
    let blocks = g.blocks();
    g.row = slots * blocks * comps;
    g.data = Vec::with_capacity(keys * g.row);
    for k in 0..keys {
        for slot in 0..slots {
            for b in 0..blocks {
                for c in 0..comps {
                    g.data.push(Vec4::from_array(std::array::from_fn(|lane| {
                        let tr = tracks[(4 * b + lane).min(tracks.len() - 1)];
                        tr.values[k * slots + slot].lane(c)
                    })));
                }
            }
        }
    }
}

/// Per block of four tracks, the lanes of each component: values at keys `k0` and `k1`, and
/// for cubic splines the out-tangent of `k0` and the in-tangent of `k1` (zero otherwise).
#[inline(always)]
fn blocks<'a, const C: usize>(
    g: &'a Group,
    span: Span,
) -> impl Iterator<Item = ([[Vec4; 4]; C], &'a [u32])> + 'a {
    let row = |k: u32| &g.data[k as usize * g.row..(k as usize + 1) * g.row];
    let (r0, r1) = (row(span.k0), row(span.k1));
    let cubic = g.interpolation == Interpolation::CubicSpline;
    let slot = if cubic { g.blocks() * C } else { 0 };
    let (v0, v1) = (
        &r0[slot..slot + g.blocks() * C],
        &r1[slot..slot + g.blocks() * C],
    );
    let out0 = if cubic { &r0[2 * slot..] } else { v0 };
    let in1 = if cubic { &r1[..slot] } else { v1 };
    v0.chunks_exact(C)
        .zip(v1.chunks_exact(C))
        .zip(out0.chunks_exact(C).zip(in1.chunks_exact(C)))
        .zip(g.joints.chunks(4))
        .map(move |(((a, b), (m0, m1)), joints)| {
            let k = std::array::from_fn(|c| {
                if cubic {
                    [a[c], m0[c], b[c], m1[c]]
                } else {
                    [a[c], Vec4::ZERO, b[c], Vec4::ZERO]
                }
            });
            (k, joints)
        })
}

/// Interpolates component lanes: step, linear (`a(1-u) + bu`, exact at both keys) or Hermite.
#[inline(always)]
fn interpolate(g: &Group, span: Span, h: [f32; 4], [p0, m0, p1, m1]: [Vec4; 4]) -> Vec4 {
    match g.interpolation {
        Interpolation::Step => p0,
        Interpolation::Linear => p0 * (1.0 - span.u) + p1 * span.u,
        Interpolation::CubicSpline => p0 * h[0] + m0 * h[1] + p1 * h[2] + m1 * h[3],
    }
}

fn sample_vectors(
    g: &Group,
    span: Span,
    out: &mut [Transform],
    set: impl Fn(&mut Transform, Vec3),
) {
    let h = hermite(span.u, span.dt);
    for (k, joints) in blocks::<3>(g, span) {
        let [x, y, z] = k.map(|k| interpolate(g, span, h, k));
        let m = Mat4::from_cols(x, y, z, Vec4::ZERO).transpose();
        for (lane, &j) in joints.iter().enumerate() {
            set(&mut out[j as usize], m.col(lane).truncate());
        }
    }
}

fn sample_rotations(g: &Group, span: Span, out: &mut [Transform]) {
    let h = hermite(span.u, span.dt);
    let weights = SlerpWeights::new(span.u);
    for (k, joints) in blocks::<4>(g, span) {
        let mut wide = Vec4::ZERO;
        let q: [Vec4; 4] = match g.interpolation {
            Interpolation::Step => k.map(|k| k[0]),
            Interpolation::Linear => {
                // Slerp on the shortest arc: flip the second key where the dot is negative.
                let d =
                    k[0][0] * k[0][2] + k[1][0] * k[1][2] + k[2][0] * k[2][2] + k[3][0] * k[3][2];
                let ad = d.abs();
                let beyond = ad.cmplt(Vec4::splat(SERIES_MIN_DOT));
                if beyond.any() {
                    wide = Vec4::select(beyond, Vec4::ONE, Vec4::ZERO);
                }
                let (wa, wb) = weights.at4(ad.max(Vec4::splat(SERIES_MIN_DOT)));
                let wb = wb.copysign(d);
                normalised(k.map(|k| k[0] * wa + k[2] * wb))
            }
            Interpolation::CubicSpline => normalised(k.map(|k| interpolate(g, span, h, k))),
        };
        let m = Mat4::from_cols(q[0], q[1], q[2], q[3]).transpose();
        for (lane, &j) in joints.iter().enumerate() {
            out[j as usize].rotation = if wide[lane] != 0.0 {
                // Keys more than 120° apart: beyond the series, take the exact formula.
                let key = |s: usize| {
                    Quat::from_xyzw(k[0][s][lane], k[1][s][lane], k[2][s][lane], k[3][s][lane])
                };
                slerp(key(0), key(2), span.u)
            } else {
                Quat::from_vec4(m.col(lane))
            };
        }
    }
}

#[inline(always)]
fn normalised(q: [Vec4; 4]) -> [Vec4; 4] {
    let inv = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
        .map(f32::sqrt)
        .recip();
    q.map(|c| c * inv)
}

/// Terms of the slerp series: 10 keep its error below 3e-8 for `cos θ ≥ 0.5`.
const SERIES_TERMS: usize = 10;

/// Smallest `|a·b|` (keys 120° apart) for which [`SlerpWeights`] is exact to float precision.
const SERIES_MIN_DOT: f32 = 0.5;

/// Slerp weights at one `t` for any number of key pairs, by the series
/// `sin(tθ)/sin θ = t Σ_i Π_{j≤i} (t² − j²)/(j(2j+1)) (cos θ − 1)^i` (Taylor expansion in
/// `cos θ` about 1, as in Eberly's "A fast and accurate algorithm for computing SLERP").
/// The per-`t` factors are computed once; each pair then costs two Horner chains, which run
/// four pairs at a time in SIMD lanes. Keys close together need few terms:
/// 2 for `cos θ ≥ 0.99` (keys up to 16° apart, nearly every animation), 4 for `≥ 0.9`, 10 for
/// `≥ 0.5`, each within 4e-8 of the exact weights.
#[derive(Clone, Copy, Debug)]
struct SlerpWeights {
    t: f32,
    /// `(s² − j²)/(j(2j+1))` for j = 1..=SERIES_TERMS, with `s = 1 − t` and `s = t`.
    f0: [f32; SERIES_TERMS],
    f1: [f32; SERIES_TERMS],
}

impl SlerpWeights {
    #[inline]
    fn new(t: f32) -> Self {
        let s = 1.0 - t;
        let mut f0 = [0.0; SERIES_TERMS];
        let mut f1 = [0.0; SERIES_TERMS];
        for j in 0..SERIES_TERMS {
            let jf = (j + 1) as f32;
            let inv = (jf * (2.0 * jf + 1.0)).recip();
            f0[j] = (s * s - jf * jf) * inv;
            f1[j] = (t * t - jf * jf) * inv;
        }
        SlerpWeights { t, f0, f1 }
    }

    /// `(w_a, w_b)` for four key pairs with `a·b = d ≥ SERIES_MIN_DOT`, with as many terms as
    /// the widest pair needs.
    #[inline(always)]
    fn at4(&self, d: glam::Vec4) -> (glam::Vec4, glam::Vec4) {
        let closest = d.min_element();
        if closest >= 0.99 {
            self.terms::<2>(d)
        } else if closest >= 0.9 {
            self.terms::<4>(d)
        } else {
            self.terms::<SERIES_TERMS>(d)
        }
    }

    #[inline(always)]
    fn terms<const N: usize>(&self, d: glam::Vec4) -> (glam::Vec4, glam::Vec4) {
        let y = d - glam::Vec4::ONE;
        let (mut r0, mut r1) = (glam::Vec4::ONE, glam::Vec4::ONE);
        for j in (0..N).rev() {
            r0 = glam::Vec4::ONE + y * r0 * self.f0[j];
            r1 = glam::Vec4::ONE + y * r1 * self.f1[j];
        }
        (r0 * (1.0 - self.t), r1 * self.t)
    }
}
