//! Critically damped springs in closed form (Holden, "Spring-It-On", 2021): the offset decay of
//! inertialization, and the character spring that predicts the future trajectory.

use glam::{Quat, Vec3};

/// Damping of a critically damped spring with the given halflife: `4 ln 2 / halflife`.
pub fn halflife_to_damping(halflife: f32) -> f32 {
    (4.0 * std::f32::consts::LN_2) / (halflife + 1e-5)
}

/// Decays an offset `x` with velocity `v` toward zero by the exact critically damped spring:
/// `x(t) = e^{-yt} (x0 + (v0 + y x0) t)`, `y = damping / 2`.
pub fn decay_spring_exact(x: &mut Vec3, v: &mut Vec3, halflife: f32, dt: f32) {
    let y = halflife_to_damping(halflife) / 2.0;
    let j1 = *v + *x * y;
    let eydt = (-y * dt).exp();
    *x = eydt * (*x + j1 * dt);
    *v = eydt * (*v - j1 * y * dt);
}

/// The rotation `q` on the hemisphere `w >= 0`.
pub fn quat_abs(q: Quat) -> Quat {
    if q.w < 0.0 {
        -q
    } else {
        q
    }
}

/// Rotation as axis times angle (radians).
pub fn to_scaled_angle_axis(q: Quat) -> Vec3 {
    let q = quat_abs(q);
    let v = Vec3::new(q.x, q.y, q.z);
    let s = v.length();
    if s < 1e-8 {
        return v * 2.0;
    }
    v * (2.0 * s.atan2(q.w) / s)
}

/// Inverse of [`to_scaled_angle_axis`].
pub fn from_scaled_angle_axis(v: Vec3) -> Quat {
    let angle = v.length();
    if angle < 1e-8 {
        return Quat::from_xyzw(v.x * 0.5, v.y * 0.5, v.z * 0.5, 1.0).normalize();
    }
    Quat::from_axis_angle(v / angle, angle)
}

/// Angular velocity that turns `a` into `b` over `dt` (world frame: `b = exp(w dt) a`).
pub fn angular_velocity(a: Quat, b: Quat, dt: f32) -> Vec3 {
    to_scaled_angle_axis(b * a.inverse()) / dt
}

/// Holden's character spring: advances position `x`, velocity `v`, acceleration `a` over `dt`
/// toward the goal velocity `v_goal`, exactly.
pub fn character_update(
    x: &mut Vec3,
    v: &mut Vec3,
    a: &mut Vec3,
    v_goal: Vec3,
    halflife: f32,
    dt: f32,
) {
    let y = halflife_to_damping(halflife) / 2.0;
    let j0 = *v - v_goal;
    let j1 = *a + j0 * y;
    let eydt = (-y * dt).exp();
    *x = eydt * ((-j1) / (y * y) + (-j0 - j1 * dt) / y) + j1 / (y * y) + j0 / y + v_goal * dt + *x;
    *v = eydt * (j0 + j1 * dt) + v_goal;
    *a = eydt * (*a - j1 * y * dt);
}

/// Holden's rotation spring toward `goal`, exactly; `w` is the angular velocity (world frame).
pub fn rotation_update(q: &mut Quat, w: &mut Vec3, goal: Quat, halflife: f32, dt: f32) {
    let y = halflife_to_damping(halflife) / 2.0;
    let j0 = to_scaled_angle_axis(quat_abs(*q * goal.inverse()));
    let j1 = *w + j0 * y;
    let eydt = (-y * dt).exp();
    *q = (from_scaled_angle_axis(eydt * (j0 + j1 * dt)) * goal).normalize();
    *w = eydt * (*w - j1 * y * dt);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn character_spring_reaches_the_goal_velocity() {
        let (mut x, mut v, mut a) = (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO);
        for _ in 0..600 {
            character_update(&mut x, &mut v, &mut a, Vec3::X, 0.27, 1.0 / 60.0);
        }
        assert!((v - Vec3::X).length() < 1e-4);
        // Exact: stepping twice by dt equals once by 2 dt.
        let (mut x1, mut v1, mut a1) = (Vec3::ZERO, Vec3::Y, Vec3::ZERO);
        let (mut x2, mut v2, mut a2) = (x1, v1, a1);
        character_update(&mut x1, &mut v1, &mut a1, Vec3::X, 0.3, 0.2);
        character_update(&mut x2, &mut v2, &mut a2, Vec3::X, 0.3, 0.1);
        character_update(&mut x2, &mut v2, &mut a2, Vec3::X, 0.3, 0.1);
        assert!((x1 - x2).length() < 1e-5 && (v1 - v2).length() < 1e-5);
    }

    #[test]
    fn scaled_angle_axis_round_trips() {
        let q = Quat::from_axis_angle(Vec3::new(1.0, 2.0, -0.5).normalize(), 2.5);
        let back = from_scaled_angle_axis(to_scaled_angle_axis(q));
        assert!(q.dot(back).abs() > 1.0 - 1e-6);
    }
}
