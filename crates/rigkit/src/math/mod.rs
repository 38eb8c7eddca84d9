//! Transforms, dual quaternions and the small numeric helpers the rest of the crate shares.

mod dual_quat;
mod transform;

pub use dual_quat::DualQuat;
pub use transform::Transform;

use glam::Quat;

/// `q` scaled to unit length, or `None` when it has a non-finite entry or a length below 1e-6.
/// Works in f64: a finite f32 quaternion's squared length can overflow f32, and
/// `Quat::normalize` then returns zero. The one place input rotations are normalised.
pub fn unit_quat(q: Quat) -> Option<Quat> {
    let d = q.as_dquat();
    let len = d.length();
    (q.is_finite() && len >= 1e-6).then(|| (d / len).as_quat())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_quat_survives_f32_overflow() {
        let big = unit_quat(Quat::from_xyzw(0.08, 0.0, 6.7e25, 3e-22)).unwrap();
        assert!(
            (big - Quat::from_xyzw(0.0, 0.0, 1.0, 0.0)).length() < 1e-6,
            "{big:?}"
        );
        let three_four = unit_quat(Quat::from_xyzw(3e30, 0.0, 0.0, 4e30)).unwrap();
        assert!(
            (three_four - Quat::from_xyzw(0.6, 0.0, 0.0, 0.8)).length() < 1e-6,
            "{three_four:?}"
        );
        assert_eq!(unit_quat(Quat::from_xyzw(0.0, 0.0, 0.0, 1e-7)), None);
        assert_eq!(unit_quat(Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0)), None);
    }
}
