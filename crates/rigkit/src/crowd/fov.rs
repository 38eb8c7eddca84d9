//! Limited field of view: an agent perceives a neighbour only inside a cone around its heading
//! and within a range. Every model asks the same question through [`Fov::sees`].

use glam::Vec2;

use crate::{Error, Result};

/// A field of view: neighbours outside it are not seen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fov {
    cos_half_angle: f32,
    range_sq: f32,
}

impl Fov {
    /// A cone of total opening `angle` (radians, up to 2π) and radius `range` (m).
    pub fn new(angle: f32, range: f32) -> Result<Fov> {
        if !(angle > 0.0 && angle <= std::f32::consts::TAU) {
            return Err(Error::invalid(
                "fov.angle",
                format!("must be in (0, 2π], got {angle}"),
            ));
        }
        // `!(range > 0.0)` on purpose: NaN is refused too.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(range > 0.0) {
            return Err(Error::invalid(
                "fov.range",
                format!("must be positive, got {range}"),
            ));
        }
        Ok(Fov {
            cos_half_angle: (angle * 0.5).cos(),
            range_sq: range * range,
        })
    }

    /// Whether an agent at `p` heading along unit `heading` sees a neighbour at `q`
    /// (`d2` = |q − p|²).
    #[inline]
    pub fn sees(&self, p: Vec2, heading: Vec2, q: Vec2, d2: f32) -> bool {
        if d2 > self.range_sq {
            return false;
        }
        let c = self.cos_half_angle;
        let along = heading.dot(q - p);
        // along / |q − p| >= c, without the square root.
        if c >= 0.0 {
            along >= 0.0 && along * along >= c * c * d2
        } else {
            along >= 0.0 || along * along <= c * c * d2
        }
    }
}

/// Where an agent looks: along its velocity, or its preferred velocity when standing still.
#[inline]
pub fn heading(velocity: Vec2, pref_velocity: Vec2) -> Vec2 {
    velocity
        .try_normalize()
        .or_else(|| pref_velocity.try_normalize())
        .unwrap_or(Vec2::X)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the angle computed with atan2, over a ring of neighbours and several openings.
    #[test]
    fn cone_matches_angle() {
        for deg in [30.0f32, 90.0, 180.0, 270.0, 358.0, 360.0] {
            let fov = Fov::new(deg.to_radians(), 10.0).unwrap();
            for k in 0..360 {
                let a = (k as f32 + 0.5).to_radians();
                let q = Vec2::new(a.cos(), a.sin()) * 5.0;
                let expected = a.sin().atan2(a.cos()).abs() <= (deg * 0.5).to_radians();
                assert_eq!(
                    fov.sees(Vec2::ZERO, Vec2::X, q, 25.0),
                    expected,
                    "{deg}° at {k}°"
                );
            }
            assert!(!fov.sees(Vec2::ZERO, Vec2::X, Vec2::new(11.0, 0.0), 121.0));
        }
        assert!(Fov::new(0.0, 1.0).is_err() && Fov::new(1.0, -1.0).is_err());
    }
}
