//! Perturbations: a force over a duration, or an impulse, at a body, in a direction relative to
//! where the character faces. Parsed from the command line's `--push` text.

use glam::{Quat, Vec3};
use rigkit::{Error, Result};

/// Which way a push points, relative to the character's facing at the time of the push.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// Along the facing direction (it pushes the character forwards).
    Front,
    /// Against it.
    Back,
    /// Towards the character's left.
    Left,
    /// Towards its right.
    Right,
    /// Along a world direction (normalised when used), whatever the character faces: a push
    /// from the viewer, away from the camera.
    Along([f32; 3]),
}

impl Direction {
    /// World direction for a character whose facing is `facing` (horizontal, unit) with Y up.
    pub fn world(&self, facing: Vec3) -> Vec3 {
        let left = Vec3::Y.cross(facing).normalize_or_zero();
        match self {
            Direction::Front => facing,
            Direction::Back => -facing,
            Direction::Left => left,
            Direction::Right => -left,
            Direction::Along(v) => Vec3::from_array(*v).normalize_or_zero(),
        }
    }
}

/// One push.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Push {
    /// Force magnitude, newtons (for a force), or impulse magnitude, newton seconds (duration 0).
    pub magnitude: f32,
    /// Start time, seconds.
    pub at: f32,
    /// Direction of the push.
    pub direction: Direction,
    /// How long the force acts, seconds; 0 for an impulse.
    pub duration: f32,
    /// Bone of the pushed body; None: the body nearest the centre of mass at rest (the torso).
    pub bone: Option<String>,
}

impl Push {
    /// Whether the push acts during the step [t, t + dt).
    pub fn active(&self, t: f32, dt: f32) -> bool {
        if self.duration == 0.0 {
            t <= self.at && self.at < t + dt
        } else {
            t + dt > self.at && t < self.at + self.duration
        }
    }

    /// The force (N) the push applies during the step [t, t + dt) for facing `facing`: a force's
    /// magnitude scaled by the part of the step it covers, or an impulse spread over the step.
    pub fn force(&self, t: f32, dt: f32, facing: Vec3) -> Vec3 {
        if !self.active(t, dt) {
            return Vec3::ZERO;
        }
        let dir = self.direction.world(facing);
        if self.duration == 0.0 {
            dir * (self.magnitude / dt)
        } else {
            let covered = ((t + dt).min(self.at + self.duration) - t.max(self.at)).max(0.0);
            dir * (self.magnitude * covered / dt)
        }
    }

    /// Impulse of the whole push, N s.
    pub fn impulse(&self) -> f32 {
        if self.duration == 0.0 {
            self.magnitude
        } else {
            self.magnitude * self.duration
        }
    }

    /// Parses `350N@2.0s:front,0.2s` (a force for a duration) or `20Ns@1s:left` (an impulse),
    /// either optionally followed by `,BONE`. Errors say which part is wrong.
    pub fn parse(text: &str) -> Result<Push> {
        let el = format!("--push '{text}'");
        let bad = |what: &str| Error::invalid(el.clone(), what.to_string());
        let (mag, rest) = text.split_once('@').ok_or_else(|| {
            bad("expected MAGNITUDE@TIME:DIRECTION[,DURATION][,BONE], e.g. 350N@2.0s:front,0.2s")
        })?;
        let (impulse, number) = if let Some(n) = mag.strip_suffix("Ns") {
            (true, n)
        } else if let Some(n) = mag.strip_suffix('N') {
            (false, n)
        } else {
            return Err(bad("magnitude needs a unit: N (force) or Ns (impulse)"));
        };
        let magnitude: f32 = number
            .parse()
            .map_err(|_| bad(&format!("magnitude '{number}' is not a number")))?;
        if !(magnitude.is_finite() && magnitude > 0.0) {
            return Err(bad(&format!("magnitude {magnitude} is not positive")));
        }
        let (time, rest) = rest
            .split_once(':')
            .ok_or_else(|| bad("expected ':' and a direction after the time"))?;
        let time = time
            .strip_suffix('s')
            .ok_or_else(|| bad(&format!("time '{time}' needs the unit s")))?;
        let at: f32 = time
            .parse()
            .map_err(|_| bad(&format!("time '{time}' is not a number")))?;
        if !(at.is_finite() && at >= 0.0) {
            return Err(bad(&format!("time {at} is negative")));
        }
        let mut parts = rest.split(',');
        let dir = parts.next().unwrap_or("");
        let direction = match dir {
            "front" => Direction::Front,
            "back" => Direction::Back,
            "left" => Direction::Left,
            "right" => Direction::Right,
            _ => {
                return Err(bad(&format!(
                    "direction '{dir}' is not front, back, left or right"
                )))
            }
        };
        let mut duration = None;
        let mut bone = None;
        for p in parts {
            if let Some(d) = p.strip_suffix('s').and_then(|d| d.parse::<f32>().ok()) {
                if duration.is_some() || bone.is_some() {
                    return Err(bad(&format!(
                        "duration '{p}' given twice or after the bone"
                    )));
                }
                duration = Some(d);
            } else if !p.is_empty() && bone.is_none() {
                bone = Some(p.to_string());
            } else {
                return Err(bad(&format!(
                    "'{p}' is neither a duration (0.2s) nor a bone"
                )));
            }
        }
        let duration = match (impulse, duration) {
            (true, None) => 0.0,
            (true, Some(_)) => return Err(bad("an impulse (Ns) takes no duration")),
            (false, None) => return Err(bad("a force (N) needs a duration, e.g. ,0.2s")),
            (false, Some(d)) if !(d.is_finite() && d > 0.0) => {
                return Err(bad(&format!("duration {d} is not positive")))
            }
            (false, Some(d)) => d,
        };
        Ok(Push {
            magnitude,
            at,
            direction,
            duration,
            bone,
        })
    }
}

/// Horizontal facing of a body whose rest facing is `rest_facing` (model +Z for glTF characters)
/// and whose rotation is `rotation` relative to rest.
pub fn facing(rotation: Quat, rest_facing: Vec3) -> Vec3 {
    let f = rotation * rest_facing;
    let h = Vec3::new(f.x, 0.0, f.z);
    h.try_normalize().unwrap_or(Vec3::Z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_force_impulse_and_bone() {
        let p = Push::parse("350N@2.0s:front,0.2s").unwrap();
        assert_eq!((p.magnitude, p.at, p.duration), (350.0, 2.0, 0.2));
        assert_eq!(p.direction, Direction::Front);
        let p = Push::parse("20Ns@1s:left,Head").unwrap();
        assert_eq!((p.duration, p.bone.as_deref()), (0.0, Some("Head")));
        assert!((p.impulse() - 20.0).abs() < 1e-6);
    }

    #[test]
    fn names_what_is_wrong() {
        for (text, says) in [
            ("350@2s:front,0.2s", "unit"),
            ("350N@2:front,0.2s", "unit s"),
            ("350N@2s:up,0.2s", "direction 'up'"),
            ("350N@2s:front", "needs a duration"),
            ("-5N@2s:front,0.2s", "not positive"),
            ("xN@2s:front,0.2s", "not a number"),
            ("20Ns@1s:left,0.2s", "no duration"),
            ("350N", "expected"),
        ] {
            let e = Push::parse(text).unwrap_err().to_string();
            assert!(e.contains(says), "{text}: {e}");
        }
    }

    #[test]
    fn force_integrates_to_its_impulse() {
        let p = Push::parse("350N@2.001s:back,0.2s").unwrap();
        let dt = 1.0 / 500.0;
        let total: f32 = (0..2000)
            .map(|i| p.force(i as f32 * dt, dt, Vec3::Z).length() * dt)
            .sum();
        assert!((total - 70.0).abs() < 0.05, "{total}");
    }
}
