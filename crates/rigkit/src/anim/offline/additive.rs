//! Additive clips, built offline from a clip and a reference pose ([`crate::anim::apply_additive`]
//! plays them).

use glam::Vec3;

use crate::anim::additive::scale_ratio;
use crate::anim::{Clip, Interpolation, Keyable, Track};
use crate::error::Result;
use crate::math::Transform;

/// An additive clip: every key of `clip` replaced by its delta from `reference` (a pose of the
/// clip's skeleton, e.g. the rest pose or [`Clip::sample_pose`] at a chosen frame). Sample it into
/// a pose of [`Transform::IDENTITY`]s, then [`apply_additive`](crate::anim::apply_additive).
///
/// Exact for every interpolation: deltas are affine in the key values (translation, scale) or a
/// right multiplication by a fixed unit quaternion (rotation), which commutes with slerp, nlerp and
/// glTF's normalised cubic spline.
pub fn make_additive(clip: &Clip, reference: &[Transform]) -> Result<Clip> {
    clip.check_joint_count(reference.len())?;
    let map = |track: &Track<Vec3>,
               f: &dyn Fn(Vec3, Vec3) -> Vec3,
               r: Vec3,
               tangent: &dyn Fn(Vec3, Vec3) -> Vec3| {
        map_track(track, |v| f(v, r), |m| tangent(m, r))
    };
    let translations = clip
        .translations()
        .iter()
        .map(|t| {
            map(
                t,
                &|v, r| v - r,
                reference[t.joint as usize].translation,
                &|m, _| m,
            )
        })
        .collect::<Result<_>>()?;
    let scales = clip
        .scales()
        .iter()
        .map(|t| {
            map(
                t,
                &scale_ratio,
                reference[t.joint as usize].scale,
                &scale_ratio,
            )
        })
        .collect::<Result<_>>()?;
    let rotations = clip
        .rotations()
        .iter()
        .map(|t| {
            let inv = reference[t.joint as usize].rotation.conjugate();
            map_track(t, |q| (q * inv).normalize(), |m| m * inv)
        })
        .collect::<Result<_>>()?;
    Clip::new(
        format!("{} (additive)", clip.name),
        reference.len(),
        translations,
        rotations,
        scales,
    )
}

/// Applies `value` to key values and `tangent` to cubic-spline tangents.
fn map_track<T: Keyable>(
    track: &Track<T>,
    value: impl Fn(T) -> T,
    tangent: impl Fn(T) -> T,
) -> Result<Track<T>> {
    let values = match track.interpolation {
        Interpolation::CubicSpline => track
            .values
            .iter()
            .enumerate()
            .map(|(i, &v)| if i % 3 == 1 { value(v) } else { tangent(v) })
            .collect(),
        _ => track.values.iter().map(|&v| value(v)).collect(),
    };
    Track::new(
        track.joint,
        track.interpolation,
        track.times.clone(),
        values,
    )
}
