//! The principles as one operator pipeline on a clip, with the amounts a user turns up (the
//! web viewer's sliders): exaggeration, anticipation and follow-through by the cartoon filter,
//! squash and stretch on the body's root, and a spring chain's follow-through, applied in that
//! order to the clip sampled at `fps`, each with the settings `rigkit expressive --op ...` uses
//! by default. An amount at its neutral value leaves its operator out, so that each one alone
//! gives what that operator gives.

use glam::Vec3;

use crate::anim::Clip;
use crate::error::{Error, Result};
use crate::expressive::cartoon_filter::{self, CartoonFilter, Selection};
use crate::expressive::spring_chain::{self, Spring, SpringChain};
use crate::expressive::squash_stretch::{self, SquashStretch};
use crate::expressive::{exaggerate, Frames};
use crate::skeleton::Skeleton;

/// Width σ (seconds) of the exaggeration's smoothing and of the cartoon filter.
pub const SIGMA: f32 = 0.1;

/// Damping ratio of the follow-through spring.
pub const SPRING_DAMPING: f32 = 0.3;

/// How much of each principle to apply to a clip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Principles {
    /// Exaggeration factor `k` of every rotation and the root's translation around a
    /// [`SIGMA`] smoothing ([`exaggerate::apply`]); 1 leaves the clip unchanged.
    pub exaggeration: f32,
    /// Cartoon filter strength `A` (anticipation before each change, overshoot after it), with
    /// `σ =` [`SIGMA`] ([`cartoon_filter::apply`]); 0 leaves the clip unchanged.
    pub anticipation: f32,
    /// Gain of squash and stretch on the root along its local Y: multiplies
    /// [`SquashStretch::default`]'s gains ([`squash_stretch::apply_to_joint`]); 0 is off.
    pub squash: f32,
    /// Follow-through: a spring chain from the first joint down to the second, with natural
    /// frequency `.2` Hz (the stiffness) and damping ratio [`SPRING_DAMPING`]; `None` is off.
    pub follow_through: Option<(usize, usize, f32)>,
    /// Frames per second the operators sample the clip at.
    pub fps: f32,
}

impl Default for Principles {
    fn default() -> Self {
        Principles {
            exaggeration: 1.0,
            anticipation: 0.0,
            squash: 0.0,
            follow_through: None,
            fps: 60.0,
        }
    }
}

/// The joint the animation moves the body by: the first joint with a translation track whose
/// values change, else the first joint with a rotation track, else joint 0.
pub fn motion_root(clip: &Clip) -> usize {
    let moving = clip.translations().iter().find(|t| {
        let v = |k: usize| t.key_value(k);
        (0..t.times.len()).any(|k| (v(k) - v(0)).length() > 1e-6)
    });
    moving
        .map(|t| t.joint as usize)
        .or_else(|| clip.rotations().first().map(|t| t.joint as usize))
        .unwrap_or(0)
}

impl Principles {
    /// True when every amount is neutral ([`Principles::apply`] would only resample the clip).
    pub fn is_neutral(&self) -> bool {
        self.exaggeration == 1.0
            && self.anticipation == 0.0
            && self.squash == 0.0
            && self.follow_through.is_none()
    }

    /// Checks the amounts: finite, squash not negative, spring frequency positive, fps positive.
    pub fn validate(&self) -> Result<()> {
        let ok = [self.exaggeration, self.anticipation, self.squash, self.fps]
            .iter()
            .all(|v| v.is_finite())
            && self.squash >= 0.0
            && self.fps > 0.0;
        if !ok {
            return Err(Error::invalid(
                "principles",
                format!("{self:?}: amounts must be finite, squash >= 0 and fps > 0"),
            ));
        }
        if let Some((_, _, f)) = self.follow_through {
            Spring {
                frequency: f,
                damping_ratio: SPRING_DAMPING,
            }
            .validate()?;
        }
        Ok(())
    }

    /// `clip` with the principles applied (same start and duration), baked at `fps`.
    pub fn apply(&self, skeleton: &Skeleton, clip: &Clip) -> Result<Clip> {
        self.validate()?;
        let root = motion_root(clip);
        let mut frames = Frames::from_clip(skeleton, clip, self.fps)?;
        let selection = Selection::all(skeleton, root);
        if self.exaggeration != 1.0 {
            exaggerate::apply(&mut frames, &selection, SIGMA, self.exaggeration)?;
        }
        if self.anticipation != 0.0 {
            let filter = CartoonFilter {
                sigma: SIGMA,
                amplitude: self.anticipation,
            };
            cartoon_filter::apply(&mut frames, &selection, &filter)?;
        }
        if self.squash != 0.0 {
            let d = SquashStretch::default();
            squash_on_ground(
                &mut frames,
                skeleton,
                root,
                1,
                d.stretch_per_speed * self.squash,
                d.squash_per_acceleration * self.squash,
            )?;
        }
        if let Some((from, to, frequency)) = self.follow_through {
            let spring = Spring {
                frequency,
                damping_ratio: SPRING_DAMPING,
            };
            follow_through(&mut frames, skeleton, from, to, spring, Vec3::ZERO)?;
        }
        frames.to_clip(&clip.name)
    }
}

/// Squash and stretch on `joint` along its local `axis` (0, 1, 2 for x, y, z) with the given
/// gains ([`SquashStretch::stretch_per_speed`], [`SquashStretch::squash_per_acceleration`]), the
/// ground at the lowest joint of any frame, and contact while `joint` is within
/// [`SquashStretch::default`]'s contact height of its own lowest height (so that "near the
/// ground" means the body is down for a joint like the hips that never touches it). Returns
/// the stretch factor of each frame ([`squash_stretch::apply_to_joint`]).
pub fn squash_on_ground(
    frames: &mut Frames,
    skeleton: &Skeleton,
    joint: usize,
    axis: usize,
    stretch_per_speed: f32,
    squash_per_acceleration: f32,
) -> Result<Vec<f32>> {
    if joint >= frames.joint_count {
        return Err(Error::invalid(
            "squash and stretch",
            format!("joint {joint} is out of range"),
        ));
    }
    let model = frames.model(skeleton)?;
    let j = frames.joint_count;
    let floor = model
        .iter()
        .map(|m| m.translation.y)
        .fold(f32::INFINITY, f32::min);
    let lowest = (0..frames.len())
        .map(|k| model[k * j + joint].translation.y)
        .fold(f32::INFINITY, f32::min);
    let d = SquashStretch::default();
    let settings = SquashStretch {
        stretch_per_speed,
        squash_per_acceleration,
        ground: floor,
        contact_height: d.contact_height + (lowest - floor),
        ..d
    };
    squash_stretch::apply_to_joint(frames, skeleton, joint, axis, &settings)
}

/// Follow-through: a [`SpringChain`] from joint `from` down to `to` with `spring` and `gravity`
/// (model units per s²) run over `frames` ([`spring_chain::apply`]).
pub fn follow_through(
    frames: &mut Frames,
    skeleton: &Skeleton,
    from: usize,
    to: usize,
    spring: Spring,
    gravity: Vec3,
) -> Result<()> {
    let mut chain = SpringChain::new(skeleton, from, to, spring)?;
    chain.gravity = gravity;
    spring_chain::apply(frames, skeleton, &mut chain)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anim::{Interpolation, Track};
    use crate::math::Transform;
    use crate::skeleton::JointDef;
    use glam::Quat;

    /// Three joints in a line, the root moving up and down and the middle one turning.
    fn rig() -> (Skeleton, Clip) {
        let joint = |name: &str, parent, rest| JointDef {
            name: name.into(),
            parent,
            rest,
        };
        let s = Skeleton::new(vec![
            joint("root", None, Transform::IDENTITY),
            joint("mid", Some(0), Transform::from_translation(Vec3::Y)),
            joint("tip", Some(1), Transform::from_translation(Vec3::Y)),
        ])
        .unwrap();
        let times: Vec<f32> = (0..=20).map(|k| k as f32 * 0.05).collect();
        let up = Track::new(
            0,
            Interpolation::Linear,
            times.clone(),
            times
                .iter()
                .map(|&t| Vec3::new(0.0, if t < 0.5 { 0.0 } else { 0.5 }, 0.0))
                .collect(),
        )
        .unwrap();
        let turn = Track::new(
            1,
            Interpolation::Linear,
            times.clone(),
            times
                .iter()
                .map(|&t| Quat::from_rotation_z(if t < 0.4 { 0.0 } else { 1.0 }))
                .collect(),
        )
        .unwrap();
        (s, Clip::new("c", 3, vec![up], vec![turn], vec![]).unwrap())
    }

    fn positions(s: &Skeleton, c: &Clip, t: f32) -> Vec<Vec3> {
        let pose = c.sample_pose(s.rest_pose(), t).unwrap();
        let mut model = vec![glam::Affine3A::IDENTITY; s.len()];
        crate::pose::local_to_model(s, &pose, &mut model).unwrap();
        model.iter().map(|m| Vec3::from(m.translation)).collect()
    }

    #[test]
    fn each_amount_alone_is_its_operator_and_neutral_is_the_clip() {
        let (s, clip) = rig();
        assert_eq!(motion_root(&clip), 0);
        let neutral = Principles::default();
        assert!(neutral.is_neutral());
        let same = neutral.apply(&s, &clip).unwrap();
        assert_eq!(
            (same.start(), same.duration()),
            (clip.start(), clip.duration())
        );
        let sel = Selection::all(&s, 0);
        let base = Frames::from_clip(&s, &clip, 60.0).unwrap();
        let cases = [
            Principles {
                exaggeration: 1.5,
                ..neutral
            },
            Principles {
                anticipation: 1.0,
                ..neutral
            },
            Principles {
                squash: 1.0,
                ..neutral
            },
            Principles {
                follow_through: Some((1, 2, 2.0)),
                ..neutral
            },
        ];
        for (i, p) in cases.iter().enumerate() {
            let mut f = base.clone();
            match i {
                0 => exaggerate::apply(&mut f, &sel, SIGMA, 1.5).unwrap(),
                1 => cartoon_filter::apply(&mut f, &sel, &CartoonFilter::default()).unwrap(),
                2 => {
                    let settings = SquashStretch {
                        ground: 0.0,
                        contact_height: 0.1,
                        ..SquashStretch::default()
                    };
                    squash_stretch::apply_to_joint(&mut f, &s, 0, 1, &settings).unwrap();
                }
                _ => {
                    let spring = Spring {
                        frequency: 2.0,
                        damping_ratio: SPRING_DAMPING,
                    };
                    let mut chain = SpringChain::new(&s, 1, 2, spring).unwrap();
                    spring_chain::apply(&mut f, &s, &mut chain).unwrap();
                }
            }
            let want = f.to_clip("c").unwrap();
            let got = p.apply(&s, &clip).unwrap();
            let mut moved = 0.0f32;
            for k in 0..=40 {
                let t = k as f32 * 0.025;
                let (a, b) = (positions(&s, &got, t), positions(&s, &want, t));
                let c = positions(&s, &clip, t);
                for j in 0..3 {
                    assert!(a[j].distance(b[j]) < 1e-6, "case {i} t {t} joint {j}");
                    moved = moved.max(a[j].distance(c[j]));
                }
            }
            assert!(moved > 1e-3, "case {i} changes nothing ({moved})");
        }
        assert!(Principles {
            follow_through: Some((1, 2, 0.0)),
            ..neutral
        }
        .validate()
        .is_err());
    }
}
