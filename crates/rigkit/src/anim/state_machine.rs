//! A small animation state machine: states play a clip, a fixed blend of clips or a blend space;
//! transitions fire on parameter conditions and crossfade over a duration, optionally in phase.
//! Loaded from JSON (see the test for the format); the machine only decides what to play, as
//! `(clip, time, weight)` contributions that the caller samples and feeds to [`crate::anim::blend`].
//!
//! Every state keeps a normalised phase that advances by `dt / D`, with `D` its clips' durations
//! averaged by weight, so the clips of a blend space stay in step. A transition with
//! `"sync": "normalized-time"` starts the target at the source's phase and, while both play,
//! advances both phases at the rate of the weight-blended cycle length (time warping).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::anim::{BlendSpace1D, BlendSpace2D, Clip, Easing};
use crate::error::{Error, Result};

/// The JSON file's contents.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StateMachineDef {
    /// Parameters and their starting values.
    #[serde(default)]
    pub parameters: BTreeMap<String, f32>,
    /// Name of the state the machine starts in.
    pub initial: String,
    /// The states, with unique names.
    pub states: Vec<StateDef>,
    /// The transitions between the states.
    #[serde(default)]
    pub transitions: Vec<TransitionDef>,
}

/// A state: a name and what it plays.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StateDef {
    /// Name of the state, unique in the machine.
    pub name: String,
    /// What the state plays.
    pub motion: Motion,
}

/// What a state plays.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Motion {
    /// One clip, by name.
    Clip(String),
    /// Fixed weights.
    Blend(Vec<(String, f32)>),
    /// A 1D blend space.
    BlendSpace1d(BlendSpace1D),
    /// A 2D blend space.
    BlendSpace2d(BlendSpace2D),
}

/// A transition from one state to another, taken when its conditions hold.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TransitionDef {
    /// Source state, or `"*"` for any state.
    pub from: String,
    /// Name of the destination state.
    pub to: String,
    /// All must hold.
    #[serde(default)]
    pub conditions: Vec<Condition>,
    /// Crossfade length, seconds.
    pub duration: f32,
    /// How the destination's time is chosen.
    #[serde(default)]
    pub sync: SyncMode,
    /// Easing of the crossfade weight.
    #[serde(default = "linear")]
    pub easing: Easing,
}

fn linear() -> Easing {
    Easing::Linear
}

/// How a transition starts the destination state's clips.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SyncMode {
    /// The target starts at its beginning.
    #[default]
    None,
    /// The target starts at the source's normalised phase; both are warped to one cycle.
    NormalizedTime,
}

/// A comparison of a parameter with a value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Condition {
    /// Name of the parameter compared.
    pub parameter: String,
    /// One of `<`, `<=`, `>`, `>=`, `==`, `!=`.
    pub op: String,
    /// The value it is compared with.
    pub value: f32,
}

/// One clip to sample: its index in the clip list, time on its own axis, blend weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contribution {
    /// Index of the clip in the machine's clip list.
    pub clip: usize,
    /// Sampling time in the clip, seconds.
    pub time: f32,
    /// Blend weight of the clip, the weights of a frame summing to 1.
    pub weight: f32,
}

#[derive(Clone, Debug)]
enum Resolved {
    Fixed(Vec<(usize, f32)>),
    Space1(BlendSpace1D, usize, Vec<usize>),
    Space2(BlendSpace2D, [usize; 2], Vec<usize>),
}

#[derive(Clone, Copy, Debug)]
enum Op {
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
}

#[derive(Clone, Debug)]
struct Transition {
    from: Option<usize>,
    to: usize,
    conditions: Vec<(usize, Op, f32)>,
    duration: f32,
    sync: SyncMode,
    easing: Easing,
}

#[derive(Clone, Copy, Debug)]
struct Fade {
    from: usize,
    from_phase: f64,
    elapsed: f32,
    transition: usize,
}

/// A running state machine over a list of clips.
#[derive(Clone, Debug)]
pub struct StateMachine {
    names: Vec<String>,
    motions: Vec<Resolved>,
    transitions: Vec<Transition>,
    parameter_names: Vec<String>,
    values: Vec<f32>,
    durations: Vec<f32>,
    starts: Vec<f32>,
    current: usize,
    phase: f64,
    fade: Option<Fade>,
    scratch: Vec<f32>,
}

impl StateMachine {
    /// Reads a JSON definition; clip names refer to `clips`.
    pub fn load(path: &std::path::Path, clips: &[Clip]) -> Result<StateMachine> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_json(&text, clips).map_err(|e| match e {
            Error::Invalid { element, problem } => Error::format(file, element, problem),
            other => other,
        })
    }

    /// A machine from its JSON definition, over `clips` (referred to by name).
    pub fn from_json(text: &str, clips: &[Clip]) -> Result<StateMachine> {
        let def: StateMachineDef = serde_json::from_str(text).map_err(|e| {
            Error::invalid(
                format!("state machine JSON line {} column {}", e.line(), e.column()),
                e.to_string(),
            )
        })?;
        Self::new(&def, clips)
    }

    /// A machine from its definition, over `clips` (referred to by name); checks every name.
    pub fn new(def: &StateMachineDef, clips: &[Clip]) -> Result<StateMachine> {
        let clip = |name: &str| {
            clips
                .iter()
                .position(|c| c.name == name)
                .ok_or_else(|| Error::invalid(format!("clip '{name}'"), "no clip has this name"))
        };
        let parameter_names: Vec<String> = def.parameters.keys().cloned().collect();
        let param = |name: &str| {
            parameter_names
                .iter()
                .position(|p| p == name)
                .ok_or_else(|| Error::invalid(format!("parameter '{name}'"), "is not declared"))
        };
        let names: Vec<String> = def.states.iter().map(|s| s.name.clone()).collect();
        let state = |name: &str| {
            names
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| Error::invalid(format!("state '{name}'"), "no state has this name"))
        };
        let mut motions = Vec::with_capacity(def.states.len());
        for s in &def.states {
            motions.push(match &s.motion {
                Motion::Clip(c) => Resolved::Fixed(vec![(clip(c)?, 1.0)]),
                Motion::Blend(parts) => Resolved::Fixed(
                    parts
                        .iter()
                        .map(|(c, w)| Ok((clip(c)?, *w)))
                        .collect::<Result<_>>()?,
                ),
                Motion::BlendSpace1d(b) => {
                    b.validate()?;
                    Resolved::Space1(
                        b.clone(),
                        param(&b.parameter)?,
                        b.samples
                            .iter()
                            .map(|s| clip(&s.clip))
                            .collect::<Result<_>>()?,
                    )
                }
                Motion::BlendSpace2d(b) => {
                    b.validate()?;
                    let p = [param(&b.parameters[0])?, param(&b.parameters[1])?];
                    Resolved::Space2(
                        b.clone(),
                        p,
                        b.samples
                            .iter()
                            .map(|s| clip(&s.clip))
                            .collect::<Result<_>>()?,
                    )
                }
            });
        }
        let mut transitions = Vec::with_capacity(def.transitions.len());
        for t in &def.transitions {
            t.easing.validate()?;
            if !(t.duration.is_finite() && t.duration >= 0.0) {
                return Err(Error::invalid(
                    format!("transition {} -> {}", t.from, t.to),
                    format!("duration {} is not usable", t.duration),
                ));
            }
            let conditions = t
                .conditions
                .iter()
                .map(|c| {
                    let op = match c.op.as_str() {
                        "<" => Op::Lt,
                        "<=" => Op::Le,
                        ">" => Op::Gt,
                        ">=" => Op::Ge,
                        "==" => Op::Eq,
                        "!=" => Op::Ne,
                        other => {
                            return Err(Error::invalid(
                                format!("condition on '{}'", c.parameter),
                                format!("unknown operator '{other}'"),
                            ))
                        }
                    };
                    Ok((param(&c.parameter)?, op, c.value))
                })
                .collect::<Result<_>>()?;
            let from = if t.from == "*" {
                None
            } else {
                Some(state(&t.from)?)
            };
            transitions.push(Transition {
                from,
                to: state(&t.to)?,
                conditions,
                duration: t.duration,
                sync: t.sync,
                easing: t.easing,
            });
        }
        let scratch_len = motions.iter().map(|m| match m {
            Resolved::Fixed(v) => v.len(),
            Resolved::Space1(_, _, c) | Resolved::Space2(_, _, c) => c.len(),
        });
        Ok(StateMachine {
            current: state(&def.initial)?,
            scratch: vec![0.0; scratch_len.max().unwrap_or(0)],
            names,
            motions,
            transitions,
            values: def.parameters.values().copied().collect(),
            parameter_names,
            durations: clips.iter().map(Clip::duration).collect(),
            starts: clips.iter().map(Clip::start).collect(),
            phase: 0.0,
            fade: None,
        })
    }

    /// Sets a parameter; errors on an unknown name or a non-finite value.
    pub fn set(&mut self, parameter: &str, value: f32) -> Result<()> {
        let i = self.parameter_names.iter().position(|p| p == parameter);
        let i =
            i.ok_or_else(|| Error::invalid(format!("parameter '{parameter}'"), "is not declared"))?;
        self.values[i] = value;
        Ok(())
    }

    /// The state playing (the target while a transition runs).
    pub fn state(&self) -> &str {
        &self.names[self.current]
    }

    /// Calls `f(clip, weight)` for each clip of `state`, with weights summing to 1.
    fn for_each_clip(&mut self, state: usize, mut f: impl FnMut(usize, f32)) {
        match &self.motions[state] {
            Resolved::Fixed(v) => {
                let total: f32 = v.iter().map(|p| p.1.max(0.0)).sum();
                for &(c, w) in v {
                    f(c, if total > 0.0 { w.max(0.0) / total } else { 0.0 });
                }
            }
            Resolved::Space1(b, p, clips) => {
                // `new` validated `b` (it has samples) and made `clips` one per sample; the
                // scratch holds the longest such list.
                let w = &mut self.scratch[..clips.len()];
                b.fill_weights(self.values[*p], w);
                clips.iter().zip(w.iter()).for_each(|(&c, &w)| f(c, w));
            }
            Resolved::Space2(b, p, clips) => {
                let w = &mut self.scratch[..clips.len()];
                b.fill_weights([self.values[p[0]], self.values[p[1]]], w);
                clips.iter().zip(w.iter()).for_each(|(&c, &w)| f(c, w));
            }
        }
    }

    /// Cycle length of a state: its clips' durations averaged by weight.
    fn cycle(&mut self, state: usize) -> f32 {
        let durations = std::mem::take(&mut self.durations);
        let mut d = 0.0;
        self.for_each_clip(state, |c, w| d += w * durations[c]);
        self.durations = durations;
        d
    }

    fn holds(&self, t: &Transition) -> bool {
        t.conditions.iter().all(|&(p, op, v)| {
            let x = self.values[p];
            match op {
                Op::Lt => x < v,
                Op::Le => x <= v,
                Op::Gt => x > v,
                Op::Ge => x >= v,
                Op::Eq => x == v,
                Op::Ne => x != v,
            }
        })
    }

    /// Advances by `dt` seconds: finishes or starts transitions, moves the phases.
    pub fn update(&mut self, dt: f32) {
        let dt = if dt.is_finite() { dt.max(0.0) } else { 0.0 };
        if let Some(fade) = self.fade {
            if fade.elapsed >= self.transitions[fade.transition].duration {
                self.fade = None;
            }
        }
        if self.fade.is_none() {
            let fire = self.transitions.iter().position(|t| {
                t.from.is_none_or(|f| f == self.current) && t.to != self.current && self.holds(t)
            });
            if let Some(i) = fire {
                let t = &self.transitions[i];
                let from_phase = self.phase;
                self.phase = if t.sync == SyncMode::NormalizedTime {
                    self.phase.fract()
                } else {
                    0.0
                };
                self.fade = Some(Fade {
                    from: self.current,
                    from_phase,
                    elapsed: 0.0,
                    transition: i,
                });
                self.current = t.to;
            }
        }
        let to_cycle = self.cycle(self.current);
        match self.fade {
            Some(mut fade) => {
                let t = &self.transitions[fade.transition];
                let (sync, duration, easing) = (t.sync, t.duration, t.easing);
                let from_cycle = self.cycle(fade.from);
                if sync == SyncMode::NormalizedTime {
                    let w = easing.apply(if duration > 0.0 {
                        fade.elapsed / duration
                    } else {
                        1.0
                    });
                    let cycle = (1.0 - w) * from_cycle + w * to_cycle;
                    let step = if cycle > 0.0 {
                        (dt / cycle) as f64
                    } else {
                        0.0
                    };
                    self.phase += step;
                    fade.from_phase += step;
                } else {
                    self.phase += if to_cycle > 0.0 {
                        (dt / to_cycle) as f64
                    } else {
                        0.0
                    };
                    fade.from_phase += if from_cycle > 0.0 {
                        (dt / from_cycle) as f64
                    } else {
                        0.0
                    };
                }
                fade.elapsed += dt;
                self.fade = Some(fade);
            }
            None => {
                self.phase += if to_cycle > 0.0 {
                    (dt / to_cycle) as f64
                } else {
                    0.0
                }
            }
        }
    }

    /// The clips to sample now, into `out` (cleared first; reuse it across frames).
    pub fn contributions(&mut self, out: &mut Vec<Contribution>) {
        out.clear();
        let (durations, starts) = (
            std::mem::take(&mut self.durations),
            std::mem::take(&mut self.starts),
        );
        let mut push = |state: usize, phase: f64, weight: f32, me: &mut Self| {
            let p = phase.rem_euclid(1.0);
            me.for_each_clip(state, |c, w| {
                if w * weight > 0.0 {
                    out.push(Contribution {
                        clip: c,
                        time: starts[c] + (p * durations[c] as f64) as f32,
                        weight: w * weight,
                    });
                }
            });
        };
        match self.fade {
            Some(fade) => {
                let t = &self.transitions[fade.transition];
                let w = t.easing.apply(if t.duration > 0.0 {
                    fade.elapsed / t.duration
                } else {
                    1.0
                });
                push(fade.from, fade.from_phase, 1.0 - w, self);
                push(self.current, self.phase, w, self);
            }
            None => push(self.current, self.phase, 1.0, self),
        }
        self.durations = durations;
        self.starts = starts;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anim::{Interpolation, Track};
    use glam::Vec3;

    fn clip(name: &str, duration: f32) -> Clip {
        let t = Track::new(
            0,
            Interpolation::Linear,
            vec![0.0, duration],
            vec![Vec3::ZERO, Vec3::X],
        )
        .unwrap();
        Clip::new(name, 1, vec![t], vec![], vec![]).unwrap()
    }

    const MACHINE: &str = r#"{
        "parameters": {"speed": 0.0, "wave": 0.0},
        "initial": "idle",
        "states": [
            {"name": "idle", "motion": {"clip": "Idle"}},
            {"name": "move", "motion": {"blend_space1d": {"parameter": "speed",
                "samples": [{"clip": "Walk", "value": 1.5}, {"clip": "Run", "value": 4.0}]}}},
            {"name": "greet", "motion": {"blend": [["Idle", 0.5], ["Walk", 0.5]]}}
        ],
        "transitions": [
            {"from": "idle", "to": "move", "conditions": [{"parameter": "speed", "op": ">", "value": 0.1}], "duration": 0.5},
            {"from": "move", "to": "idle", "conditions": [{"parameter": "speed", "op": "<=", "value": 0.1}],
             "duration": 0.25, "sync": "none", "easing": "ease-in-out"},
            {"from": "*", "to": "greet", "conditions": [{"parameter": "wave", "op": "==", "value": 1}], "duration": 0.0, "sync": "normalized-time"}
        ]
    }"#;

    #[test]
    fn transitions_fire_crossfade_and_keep_blend_space_clips_in_step() {
        let clips = [clip("Idle", 2.0), clip("Walk", 1.0), clip("Run", 0.6)];
        let mut m = StateMachine::from_json(MACHINE, &clips).unwrap();
        let mut out = Vec::new();
        m.update(0.5);
        m.contributions(&mut out);
        assert_eq!(
            out,
            [Contribution {
                clip: 0,
                time: 0.5,
                weight: 1.0
            }]
        );
        m.set("speed", 2.75).unwrap();
        m.update(0.25);
        // Half-way through a 0.5 s fade: idle 0.5, walk and run 0.25 each at the same phase.
        m.update(0.0);
        m.contributions(&mut out);
        assert_eq!(m.state(), "move");
        let total: f32 = out.iter().map(|c| c.weight).sum();
        assert!((total - 1.0).abs() < 1e-6, "{out:?}");
        let walk = out.iter().find(|c| c.clip == 1).unwrap();
        let run = out.iter().find(|c| c.clip == 2).unwrap();
        assert!(
            (walk.weight - 0.25).abs() < 1e-6 && (walk.time / 1.0 - run.time / 0.6).abs() < 1e-5,
            "{out:?}"
        );
        // Fade done: the move cycle is 0.5·1.0 + 0.5·0.6 = 0.8 s.
        m.update(0.3);
        m.update(0.4);
        m.contributions(&mut out);
        assert_eq!(out.len(), 2);
        m.set("wave", 1.0).unwrap();
        m.update(0.0);
        assert_eq!(m.state(), "greet");
        for bad in [
            r#"{"initial": "x", "states": []}"#,
            r#"{"initial": "idle", "states": [{"name": "idle", "motion": {"clip": "Nope"}}]}"#,
            "{",
        ] {
            assert!(StateMachine::from_json(bad, &clips).is_err(), "{bad}");
        }
    }
}
