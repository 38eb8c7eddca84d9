//! The viewer's expressive tools on a [`Scene`]: a line-of-action stroke that a chain is posed
//! to every frame (`rigkit::expressive::line_of_action`, as `rigkit pose --line-of-action`
//! does), and the principles applied to the clips that play
//! (`rigkit::expressive::principles`, as `rigkit expressive --op ...` does one at a time).

use glam::Vec2;
use rigkit::anim::{Clip, SamplingCache};
use rigkit::expressive::line_of_action::{choose_chain, Curve, Fit, LineOfAction, View};
use rigkit::expressive::principles::Principles;
use rigkit::Error;
use wasm_bindgen::prelude::*;

use crate::{js, Scene};

/// Swing and twist limits of every chain joint (radians), `rigkit pose`'s defaults.
const SWING: f32 = 1.75;
const TWIST: f32 = 0.5;

/// A stroke and the chain posed to it.
struct Stroke {
    curve: Curve,
    view: View,
    solver: LineOfAction,
    fit: Option<Fit>,
}

/// What the expressive tools keep between frames.
pub(crate) struct State {
    stroke: Option<Stroke>,
    principles: Principles,
    /// The clips as loaded, once principles other than neutral were set.
    originals: Vec<Clip>,
    /// Per clip: the principles its current version was made with (`None`: stale).
    made_with: Vec<Option<Principles>>,
}

impl State {
    pub(crate) fn new(clips: usize) -> State {
        State {
            stroke: None,
            principles: Principles::default(),
            originals: Vec::new(),
            made_with: vec![Some(Principles::default()); clips],
        }
    }
}

impl Scene {
    /// Makes clip `c` the loaded clip with the current principles applied, if it is not yet.
    pub(crate) fn principled_clip(&mut self, c: usize) -> Result<(), JsError> {
        let state = &mut self.expressive;
        if state.made_with[c] == Some(state.principles) {
            return Ok(());
        }
        let clip = if state.principles.is_neutral() {
            state.originals[c].clone()
        } else {
            state
                .principles
                .apply(&self.asset.skeleton, &state.originals[c])
                .map_err(js)?
        };
        self.caches[c] = SamplingCache::new(&clip);
        self.asset.clips[c] = clip;
        state.made_with[c] = Some(state.principles);
        Ok(())
    }
}

#[wasm_bindgen]
impl Scene {
    /// Sets the principles applied to every clip (each played clip is re-made once): the
    /// exaggeration factor (1 = off), the cartoon filter's strength (anticipation and
    /// overshoot, 0 = off), the squash and stretch gain on the body's root (0 = off), and the
    /// follow-through spring's frequency in Hz (0 = off) on the chain `spring_root` down to
    /// `spring_end`. Clip time and crossfades are kept.
    pub fn set_principles(
        &mut self,
        exaggeration: f32,
        anticipation: f32,
        squash: f32,
        spring_frequency: f32,
        spring_root: usize,
        spring_end: usize,
    ) -> Result<(), JsError> {
        let follow_through =
            (spring_frequency != 0.0).then_some((spring_root, spring_end, spring_frequency));
        let p = Principles {
            exaggeration,
            anticipation,
            squash,
            follow_through,
            ..Principles::default()
        };
        p.validate().map_err(js)?;
        if let Some((root, end, _)) = follow_through {
            let s = &self.asset.skeleton;
            if root >= s.len() || end >= s.len() || s.chain(root, end).is_none() {
                return Err(js(Error::invalid(
                    "follow-through chain",
                    format!("joint {end} is not below joint {root}"),
                )));
            }
        }
        let state = &mut self.expressive;
        if state.originals.is_empty() {
            state.originals = self.asset.clips.clone();
        }
        if p != state.principles {
            state.principles = p;
            state.made_with.iter_mut().for_each(|m| *m = None);
        }
        Ok(())
    }

    /// Poses a chain to a stroke from now on (every [`Scene::solve_line_of_action`]): `points`
    /// are `u, v` pairs in the view plane (model units; `front`: u = x, v = y; `side`: u = z,
    /// v = y). `chain` is `ROOT..END` (joint names or indices), or empty to choose the chain
    /// whose ends lie nearest the stroke's ends on the current clip pose (then the stroke may
    /// be traversed from its end), as `rigkit pose` does. Returns the chain's joints.
    pub fn set_line_of_action(
        &mut self,
        points: &[f32],
        view: &str,
        chain: &str,
    ) -> Result<Vec<u32>, JsError> {
        let view: View = view.parse().map_err(js)?;
        if !points.len().is_multiple_of(2) {
            return Err(js(Error::invalid(
                "line of action",
                format!("{} numbers are not u, v pairs", points.len()),
            )));
        }
        let uv: Vec<Vec2> = points.chunks(2).map(Vec2::from_slice).collect();
        let curve = Curve::new(&uv).map_err(js)?;
        // The chain is chosen on the clip's pose, not on the last frame's posed one.
        self.evaluate()?;
        let s = &self.asset.skeleton;
        let (root, end, curve) = match chain.split_once("..") {
            Some((a, b)) => (s.resolve(a).map_err(js)?, s.resolve(b).map_err(js)?, curve),
            None if chain.is_empty() => {
                let (r, e, reversed) = choose_chain(s, &self.local, &curve, view).map_err(js)?;
                (r, e, if reversed { curve.reversed() } else { curve })
            }
            None => {
                return Err(js(Error::invalid(
                    format!("chain '{chain}'"),
                    "expected ROOT..END or nothing",
                )))
            }
        };
        let solver = match self.expressive.stroke.take() {
            Some(old)
                if old.solver.joints().first() == Some(&root)
                    && old.solver.joints().last() == Some(&end) =>
            {
                old.solver
            }
            _ => LineOfAction::with_cone_limits(s, root, end, SWING, TWIST).map_err(js)?,
        };
        let joints = solver.joints().iter().map(|&j| j as u32).collect();
        self.expressive.stroke = Some(Stroke {
            curve,
            view,
            solver,
            fit: None,
        });
        Ok(joints)
    }

    /// Forgets the stroke: the clip plays unposed again.
    pub fn clear_line_of_action(&mut self) {
        self.expressive.stroke = None;
    }

    /// Poses the chain to the stroke on the current local pose (after `evaluate`). Returns
    /// `[mean joint distance, mean bone distance, worst limit violation]` (model units, model
    /// units, radians), or nothing without a stroke.
    pub fn solve_line_of_action(&mut self) -> Result<Vec<f32>, JsError> {
        let Some(stroke) = &mut self.expressive.stroke else {
            return Ok(Vec::new());
        };
        let fit = stroke
            .solver
            .solve(
                &self.asset.skeleton,
                &mut self.local,
                &stroke.curve,
                stroke.view,
            )
            .map_err(js)?;
        stroke.fit = Some(fit);
        Ok(vec![
            fit.mean_curve_distance,
            fit.mean_line_distance,
            stroke.solver.worst_violation(&self.local),
        ])
    }

    /// The stroke as the solver follows it (`u, v` pairs; reversed when the chain was chosen
    /// from the stroke's end), empty without one.
    pub fn line_of_action_points(&self) -> Vec<f32> {
        self.expressive.stroke.as_ref().map_or(Vec::new(), |s| {
            s.curve.points().iter().flat_map(|p| p.to_array()).collect()
        })
    }

    /// Where the chain's joints aim in the view plane (`u, v` pairs, root first): the stroke
    /// placed on the chain (moved to start at its root, scaled to its length) by the last
    /// solve; empty before one.
    pub fn line_of_action_targets(&self) -> Vec<f32> {
        self.expressive
            .stroke
            .as_ref()
            .filter(|s| s.fit.is_some())
            .map_or(Vec::new(), |s| {
                s.solver
                    .targets()
                    .iter()
                    .flat_map(|p| p.to_array())
                    .collect()
            })
    }

    /// The current local pose: translation (3), rotation quaternion `x, y, z, w` (4) and scale
    /// (3) per joint.
    pub fn local_pose(&self) -> Vec<f32> {
        self.local
            .iter()
            .flat_map(|t| {
                let mut v = [0.0; 10];
                v[..3].copy_from_slice(&t.translation.to_array());
                v[3..7].copy_from_slice(&t.rotation.to_array());
                v[7..].copy_from_slice(&t.scale.to_array());
                v
            })
            .collect()
    }
}
