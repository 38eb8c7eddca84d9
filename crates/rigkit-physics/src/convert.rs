//! The boundary between rigkit's math (glam 0.30) and rapier's (glam 0.33 through glamx). Values
//! cross as plain arrays, so neither side depends on the other's version.

use rapier3d::math as rm;

/// rigkit vector to rapier vector.
#[inline]
pub fn vec_to(v: glam::Vec3) -> rm::Vector {
    rm::Vector::from_array(v.to_array())
}

/// rapier vector to rigkit vector.
#[inline]
pub fn vec_from(v: rm::Vector) -> glam::Vec3 {
    glam::Vec3::from_array(v.to_array())
}

/// rigkit rotation to rapier rotation.
#[inline]
pub fn quat_to(q: glam::Quat) -> rm::Rotation {
    rm::Rotation::from_array(q.to_array())
}

/// rapier rotation to rigkit rotation.
#[inline]
pub fn quat_from(q: rm::Rotation) -> glam::Quat {
    glam::Quat::from_array(q.to_array())
}

/// A rigid pose (rotation, translation) as rapier's `Pose`.
#[inline]
pub fn pose_to(rotation: glam::Quat, translation: glam::Vec3) -> rm::Pose {
    rm::Pose::from_parts(vec_to(translation), quat_to(rotation))
}
