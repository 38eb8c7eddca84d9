//! Motion matching for the viewer: a `.rkm` database (as `rigkit motion db` writes it), Holden's
//! features and their boxes, and one [`rigkit::motion::Controller`] stepped once per database
//! frame from JavaScript with the stick's desired velocity, the way `rigkit motion match` steps
//! it over a whole script. Each step writes into the caller's typed arrays: the world joint
//! positions, and the last query's and its best match's features placed in the world (the
//! trajectory's points and facing directions, the feet), both from the root the query was made at.

use glam::{Affine3A, Vec2, Vec3};
use rigkit::motion::{
    rkm, BoxIndex, Controller, ControllerSettings, Database, FeatureSet, Features, Matcher,
};
use rigkit::pose::local_to_model;
use rigkit::Error;
use wasm_bindgen::prelude::*;

use crate::js;

#[wasm_bindgen]
pub struct MotionMatcher {
    db: Database,
    features: Features,
    index: BoxIndex,
    controller: Controller,
    model: Vec<Affine3A>,
    /// Scratch of `Features::row_in_world`: trajectory points, directions, feet.
    points: (Vec<Vec3>, Vec<Vec3>, Vec<Vec3>),
    /// The tags searched (`tags` given to the constructor; empty: every range).
    tags: Vec<String>,
}

impl MotionMatcher {
    fn matcher(&self) -> Matcher<'_> {
        Matcher {
            db: &self.db,
            features: &self.features,
            index: &self.index,
        }
    }

    /// Writes `row` (normalised features) placed at the last query's root: trajectory points,
    /// then directions, then feet, 3 floats each.
    fn write_row(&mut self, row: &[f32], out: &mut [f32]) -> Result<(), Error> {
        let (root, heading) = self.controller.query_root();
        let (p, d, j) = &mut self.points;
        self.features.row_in_world(row, root, heading, p, d, j);
        let n = 3 * (p.len() + d.len() + j.len());
        if out.len() != n {
            return Err(Error::invalid(
                "feature buffer",
                format!("has {} floats, expected {n}", out.len()),
            ));
        }
        for (k, v) in p.iter().chain(d.iter()).chain(j.iter()).enumerate() {
            out[3 * k..3 * k + 3].copy_from_slice(&v.to_array());
        }
        Ok(())
    }
}

#[wasm_bindgen]
impl MotionMatcher {
    /// Reads a `.rkm` file's bytes (`name` for errors) and prepares Holden's features, searching
    /// only the ranges carrying one of `tags` (comma-separated; empty for all), as
    /// `rigkit motion match --tags` does. The controller starts at the origin facing +Z.
    #[wasm_bindgen(constructor)]
    pub fn new(bytes: &[u8], name: &str, tags: &str) -> Result<MotionMatcher, JsError> {
        let db = rkm::from_bytes(bytes, name).map_err(js)?;
        let mut features = Features::new(&db, FeatureSet::holden(&db), 20).map_err(js)?;
        let tags: Vec<String> = tags
            .split(',')
            .map(str::trim)
            .filter(|t| !t.is_empty())
            .map(String::from)
            .collect();
        features
            .restrict_to_tags(&db, &tags)
            .map_err(|e| js(e.in_file(name)))?;
        let index = BoxIndex::new(&features);
        let controller = Controller::new(
            &Matcher {
                db: &db,
                features: &features,
                index: &index,
            },
            Vec2::ZERO,
            Vec2::Y,
            ControllerSettings::default(),
            ControllerSettings::default().position_gain,
        )
        .map_err(js)?;
        let n = db.joints();
        Ok(MotionMatcher {
            db,
            features,
            index,
            controller,
            model: vec![Affine3A::IDENTITY; n],
            points: Default::default(),
            tags,
        })
    }

    /// Starts again at (`x`, `z`) facing (`fx`, `fz`), with `position_gain` (1/s) pulling the
    /// simulated root toward the stick's integral (`rigkit motion match` uses 2 for a stick).
    /// `verify` also runs the brute-force search on every query (`mismatches` counts).
    pub fn reset(
        &mut self,
        x: f32,
        z: f32,
        fx: f32,
        fz: f32,
        position_gain: f32,
        verify: bool,
    ) -> Result<(), JsError> {
        let settings = ControllerSettings {
            verify,
            ..Default::default()
        };
        self.controller = Controller::new(
            &self.matcher(),
            Vec2::new(x, z),
            Vec2::new(fx, fz),
            settings,
            position_gain,
        )
        .map_err(js)?;
        Ok(())
    }

    /// The position gain `rigkit motion match` uses for a stick script.
    pub fn default_position_gain() -> f32 {
        ControllerSettings::default().position_gain
    }

    /// One database frame with the stick's desired world velocity (`vx`, `vz`) in m/s: writes
    /// the world joint positions (3 per joint) into `joints`, and the last query's and its best
    /// match's features in the world into `query` and `best` (`feature_floats()` each: the
    /// trajectory's points, its directions, the feet). Returns bit flags: 1 searched, 2
    /// transitioned, 4 box and brute force disagreed (with `verify`).
    pub fn step(
        &mut self,
        vx: f32,
        vz: f32,
        joints: &mut [f32],
        query: &mut [f32],
        best: &mut [f32],
    ) -> Result<u32, JsError> {
        let m = Matcher {
            db: &self.db,
            features: &self.features,
            index: &self.index,
        };
        let info = self.controller.step(&m, Vec2::new(vx, vz)).map_err(js)?;
        if joints.len() != 3 * self.db.joints() {
            return Err(JsError::new(&format!(
                "joint buffer: has {} floats, expected {}",
                joints.len(),
                3 * self.db.joints()
            )));
        }
        local_to_model(&self.db.skeleton, self.controller.pose(), &mut self.model).map_err(js)?;
        for (k, m) in self.model.iter().enumerate() {
            joints[3 * k..3 * k + 3].copy_from_slice(&Vec3::from(m.translation).to_array());
        }
        let q = self.controller.query().to_vec();
        self.write_row(&q, query).map_err(js)?;
        match self.controller.best() {
            Some(b) => {
                let row = self.features.row(b.frame).to_vec();
                self.write_row(&row, best).map_err(js)?;
            }
            None => self.write_row(&q, best).map_err(js)?,
        }
        Ok(u32::from(info.searched)
            | (u32::from(info.transitioned) << 1)
            | (u32::from(info.mismatch) << 2))
    }

    /// Floats in one feature buffer of `step`: 3 per trajectory point, direction and foot.
    pub fn feature_floats(&self) -> usize {
        let n: usize = self
            .features
            .set
            .terms
            .iter()
            .map(|t| match t {
                rigkit::motion::FeatureTerm::Position { .. } => 1,
                rigkit::motion::FeatureTerm::Velocity { .. } => 0,
                rigkit::motion::FeatureTerm::TrajectoryPosition { frames, .. }
                | rigkit::motion::FeatureTerm::TrajectoryDirection { frames, .. } => frames.len(),
            })
            .sum();
        3 * n
    }

    /// Trajectory points per feature buffer (as many directions follow, then the feet).
    pub fn trajectory_points(&self) -> usize {
        self.features
            .set
            .terms
            .iter()
            .find_map(|t| match t {
                rigkit::motion::FeatureTerm::TrajectoryPosition { frames, .. } => {
                    Some(frames.len())
                }
                _ => None,
            })
            .unwrap_or(0)
    }

    pub fn joint_names(&self) -> Vec<String> {
        self.db.skeleton.names().to_vec()
    }

    /// Parent of each joint, -1 for a root.
    pub fn parents(&self) -> Vec<i32> {
        (0..self.db.joints())
            .map(|j| self.db.skeleton.parent(j).map_or(-1, |p| p as i32))
            .collect()
    }

    pub fn frames(&self) -> usize {
        self.db.frames()
    }

    pub fn frame_rate(&self) -> f32 {
        self.db.frame_rate
    }

    pub fn range_count(&self) -> usize {
        self.db.ranges.len()
    }

    /// Frames the search may return (the tagged ranges' candidate spans).
    pub fn candidate_frames(&self) -> usize {
        self.features.spans.iter().map(|(s, e)| e - s).sum()
    }

    /// The tags searched (empty: all ranges).
    pub fn tags(&self) -> Vec<String> {
        self.tags.clone()
    }

    /// The database frame playing.
    pub fn frame(&self) -> usize {
        self.controller.frame()
    }

    /// Index of the range holding `frame`, or -1.
    pub fn range_of(&self, frame: usize) -> i32 {
        self.db.range_of(frame).map_or(-1, |r| r as i32)
    }

    pub fn range_name(&self, range: usize) -> String {
        self.db
            .ranges
            .get(range)
            .map_or(String::new(), |r| r.name.clone())
    }

    pub fn range_tags(&self, range: usize) -> Vec<String> {
        self.db
            .ranges
            .get(range)
            .map_or(Vec::new(), |r| r.tags.clone())
    }

    /// The last search's best frame, or -1 before the first search.
    pub fn best_frame(&self) -> i64 {
        self.controller.best().map_or(-1, |m| m.frame as i64)
    }

    /// The last search's best cost (NaN before the first search).
    pub fn best_cost(&self) -> f32 {
        self.controller.best().map_or(f32::NAN, |m| m.cost)
    }

    /// The last query, normalised (the search's input).
    pub fn query(&self) -> Vec<f32> {
        self.controller.query().to_vec()
    }

    /// The character's root (x, z), its facing (x, z) and the simulated root (x, z).
    pub fn root(&self) -> Vec<f32> {
        let (r, f, s) = (
            self.controller.root(),
            self.controller.facing(),
            self.controller.simulated(),
        );
        vec![r.x, r.y, f.x, f.y, s.x, s.y]
    }

    /// Local pose as `rigkit motion match` writes it: translation, rotation (x, y, z, w),
    /// scale per joint.
    pub fn local_pose(&self) -> Vec<f32> {
        self.controller
            .pose()
            .iter()
            .flat_map(|t| {
                let mut v = t.translation.to_array().to_vec();
                v.extend_from_slice(&t.rotation.to_array());
                v.extend_from_slice(&t.scale.to_array());
                v
            })
            .collect()
    }

    pub fn steps(&self) -> usize {
        self.controller.steps()
    }
}
