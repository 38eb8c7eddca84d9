//! Motion matching from Python: a database read from `.rkm` (or built from clip files) as numpy
//! arrays, a matcher that searches it and drives a character by a stick or a path, and a motion
//! graph over it (random walks, path synthesis by A*).

use crate::RigkitError;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rigkit::motion::controller::{ControllerSettings, Input, Matcher as RsMatcher};
use rigkit::motion::graph::{Graph as RsGraph, GraphOptions, PlanOptions};
use rigkit::motion::{quality, rkm, BoxIndex, FeatureSet, Features};

use crate::to_py;

/// A motion database: clips at one rate, joint 0 the simulation bone. Arrays are float32,
/// frame-major: `positions` (F, J, 3), `velocities` (F, J, 3), `translations` (F, J, 3),
/// `rotations` (F, J, 4, x y z w), `contacts` (F, 2) bool.
#[pyclass(module = "rigkit.motion", name = "MotionDatabase")]
pub struct Database {
    pub(crate) db: rigkit::motion::Database,
}

fn array3<'py>(
    py: Python<'py>,
    flat: Vec<f32>,
    a: usize,
    b: usize,
    c: usize,
) -> PyResult<Bound<'py, PyAny>> {
    crate::arrays::frozen(PyArray1::from_vec(py, flat).reshape([a, b, c])?.into_any())
}

#[pymethods]
impl Database {
    /// Reads a `.rkm` file.
    #[staticmethod]
    fn load(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Database> {
        let db = py.detach(|| rkm::load(&path)).map_err(to_py)?;
        Ok(Database { db })
    }

    /// Builds a database from clip files (every clip of each), optionally mirrored; BVH files
    /// take `scale` metres per unit (as `rigkit motion db` builds it: tags from file names,
    /// plus `tag`, a list of "FILE_STEM=tag" as `--tag` takes them).
    #[staticmethod]
    #[pyo3(signature = (paths, scale=1.0, mirror=false, frame_rate=60.0, tag=Vec::new()))]
    fn build(
        py: Python<'_>,
        paths: Vec<std::path::PathBuf>,
        scale: f32,
        mirror: bool,
        frame_rate: f32,
        tag: Vec<String>,
    ) -> PyResult<Database> {
        py.detach(|| {
            let assets = paths
                .iter()
                .map(|p| {
                    rigkit::io::load(
                        p,
                        &rigkit::io::LoadOptions {
                            bvh_scale: scale,
                            ..Default::default()
                        },
                    )
                })
                .collect::<rigkit::Result<Vec<_>>>()?;
            rigkit::convert::motion_db(&assets, &paths, &tag, mirror, frame_rate)
        })
        .map(|db| Database { db })
        .map_err(to_py)
    }

    /// Writes the database as `.rkm`.
    fn save(&self, path: std::path::PathBuf) -> PyResult<()> {
        rkm::save(&path, &self.db).map_err(to_py)
    }

    #[getter]
    fn frames(&self) -> usize {
        self.db.frames()
    }

    #[getter]
    fn frame_rate(&self) -> f32 {
        self.db.frame_rate
    }

    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.db.skeleton.names().to_vec()
    }

    /// Parent of each joint (-1 for the root).
    #[getter]
    fn parents(&self) -> Vec<i64> {
        (0..self.db.joints())
            .map(|j| self.db.skeleton.parent(j).map_or(-1, |p| p as i64))
            .collect()
    }

    /// Ranges as dicts: name, start, end (exclusive), mirrored, tags.
    #[getter]
    fn ranges<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.db
            .ranges
            .iter()
            .map(|r| {
                let d = PyDict::new(py);
                d.set_item("name", &r.name)?;
                d.set_item("start", r.start)?;
                d.set_item("end", r.end)?;
                d.set_item("mirrored", r.mirrored)?;
                d.set_item("tags", r.tags.clone())?;
                Ok(d)
            })
            .collect()
    }

    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let flat = self
            .db
            .positions
            .iter()
            .flat_map(|p| p.to_array())
            .collect();
        array3(py, flat, self.db.frames(), self.db.joints(), 3)
    }

    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let flat = self
            .db
            .velocities
            .iter()
            .flat_map(|p| p.to_array())
            .collect();
        array3(py, flat, self.db.frames(), self.db.joints(), 3)
    }

    #[getter]
    fn translations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let flat = self
            .db
            .local
            .iter()
            .flat_map(|t| t.translation.to_array())
            .collect();
        array3(py, flat, self.db.frames(), self.db.joints(), 3)
    }

    #[getter]
    fn rotations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let flat = self
            .db
            .local
            .iter()
            .flat_map(|t| t.rotation.to_array())
            .collect();
        array3(py, flat, self.db.frames(), self.db.joints(), 4)
    }

    #[getter]
    fn contacts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<bool>>> {
        crate::arrays::frozen({
            let flat: Vec<bool> = self.db.contacts.iter().flat_map(|c| *c).collect();
            PyArray1::from_vec(py, flat).reshape([self.db.frames(), 2])
        }?)
    }
}

/// Holden's 27-D features of a database, normalised, with the box index over them.
#[pyclass(module = "rigkit.motion")]
pub struct Matcher {
    db: rigkit::motion::Database,
    features: Features,
    index: BoxIndex,
}

#[pymethods]
impl Matcher {
    /// Features and boxes of `db`; searches skip the last `ignore_end` frames of each range and,
    /// with `tags`, search only the ranges carrying one of them (as `motion match --tags`).
    #[new]
    #[pyo3(signature = (db, ignore_end=20, tags=Vec::new()))]
    fn new(db: &Database, ignore_end: usize, tags: Vec<String>) -> PyResult<Matcher> {
        let mut features =
            Features::new(&db.db, FeatureSet::holden(&db.db), ignore_end).map_err(to_py)?;
        features.restrict_to_tags(&db.db, &tags).map_err(to_py)?;
        let index = BoxIndex::new(&features);
        Ok(Matcher {
            db: db.db.clone(),
            features,
            index,
        })
    }

    /// (F, D) float32 normalised features.
    #[getter]
    fn features<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        crate::arrays::frozen({
            PyArray1::from_vec(py, self.features.data.clone())
                .reshape([self.features.frames(), self.features.dims])
        }?)
    }

    /// Candidate spans (start, end) a search may return.
    #[getter]
    fn spans(&self) -> Vec<(usize, usize)> {
        self.features.spans.clone()
    }

    /// The best frame and its cost for a normalised query: the box search, or brute force.
    #[pyo3(signature = (query, brute_force=false))]
    fn search(
        &self,
        query: PyReadonlyArray1<'_, f32>,
        brute_force: bool,
    ) -> PyResult<(usize, f32)> {
        let q = query.as_slice()?;
        let m = if brute_force {
            rigkit::motion::search::brute_force(&self.features, q, None)
        } else {
            self.index.search(&self.features, q, None)
        }
        .map_err(to_py)?
        .ok_or_else(|| RigkitError::new_err("motion database: no candidate frames"))?;
        Ok((m.frame, m.cost))
    }

    /// Drives a character for `seconds` by a stick script or path (JSON text, as the CLI reads);
    /// returns root (N, 2), simulated (N, 2), played frames (N,), transitions, and the quality
    /// figures.
    #[pyo3(signature = (script, seconds=60.0))]
    fn run<'py>(
        &self,
        py: Python<'py>,
        script: &str,
        seconds: f32,
    ) -> PyResult<Bound<'py, PyDict>> {
        let input = Input::from_json(script, "script").map_err(to_py)?;
        let m = RsMatcher {
            db: &self.db,
            features: &self.features,
            index: &self.index,
        };
        let (run, q) = py
            .detach(|| {
                let run = m.run(&input, seconds, &ControllerSettings::default())?;
                let q = quality::measure(&self.db, &input, &run)?;
                Ok::<_, rigkit::Error>((run, q))
            })
            .map_err(to_py)?;
        let d = PyDict::new(py);
        let v2 = |v: &[glam::Vec2]| -> PyResult<Bound<'py, PyArray2<f32>>> {
            PyArray1::from_vec(py, v.iter().flat_map(|p| p.to_array()).collect())
                .reshape([v.len(), 2])
        };
        d.set_item("root", v2(&run.root)?)?;
        d.set_item("simulated", v2(&run.simulated)?)?;
        d.set_item(
            "played",
            PyArray1::from_vec(py, run.played.iter().map(|&f| f as u64).collect()),
        )?;
        d.set_item("transitions", run.transitions.clone())?;
        d.set_item("searches", run.searches)?;
        d.set_item("mismatches", run.mismatches)?;
        d.set_item("desired_distance_mean", q.desired_distance_mean)?;
        d.set_item("simulated_distance_mean", q.simulated_distance_mean)?;
        d.set_item("facing_error_median_deg", q.facing_error_median_deg)?;
        d.set_item("foot_sliding_mean", q.foot_sliding_mean)?;
        d.set_item("max_acceleration", q.max_acceleration)?;
        d.set_item("source_max_acceleration", q.source_max_acceleration)?;
        d.set_item("min_transition_interval", q.min_transition_interval)?;
        Ok(d)
    }
}

/// Local poses (`frames * joints`) as a dict of float32 arrays: translations (N, J, 3) and
/// rotations (N, J, 4, x y z w).
fn poses_dict<'py>(
    py: Python<'py>,
    poses: &[rigkit::Transform],
    n: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let frames = poses.len() / n.max(1);
    let d = PyDict::new(py);
    let t = poses
        .iter()
        .flat_map(|p| p.translation.to_array())
        .collect();
    let r = poses.iter().flat_map(|p| p.rotation.to_array()).collect();
    d.set_item("translations", array3(py, t, frames, n, 3)?)?;
    d.set_item("rotations", array3(py, r, frames, n, 4)?)?;
    Ok(d)
}

/// A Kovar motion graph over a database: transitions at local minima of the point-cloud
/// distance below `threshold` (m), pruned to the largest strongly connected component.
#[pyclass(module = "rigkit.motion")]
pub struct Graph {
    db: rigkit::motion::Database,
    graph: RsGraph,
}

#[pymethods]
impl Graph {
    /// Builds the graph of `db`: windows of `window` frames every `stride` frames, transitions
    /// below `threshold` m, inertialized over `halflife` s when played; with `tags`, of the
    /// ranges carrying one of them only (as `motion graph --tags`).
    #[new]
    #[pyo3(signature = (db, threshold=0.06, window=20, stride=4, halflife=0.1, tags=Vec::new()))]
    fn new(
        py: Python<'_>,
        db: &Database,
        threshold: f32,
        window: usize,
        stride: usize,
        halflife: f32,
        tags: Vec<String>,
    ) -> PyResult<Graph> {
        let o = GraphOptions {
            window,
            stride,
            threshold,
            halflife,
            tags,
        };
        let graph = py.detach(|| RsGraph::build(&db.db, &o)).map_err(to_py)?;
        Ok(Graph {
            db: db.db.clone(),
            graph,
        })
    }

    /// Candidate transitions found before pruning.
    #[getter]
    fn candidates(&self) -> usize {
        self.graph.candidates
    }

    /// (F,) bool: whether each frame is in the kept (largest strongly connected) component.
    #[getter]
    fn kept<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<bool>>> {
        crate::arrays::frozen(PyArray1::from_vec(py, self.graph.kept.clone()))
    }

    /// Transitions after pruning as (from, to) frame pairs, in order of `from`.
    #[getter]
    fn transitions(&self) -> Vec<(usize, usize)> {
        self.graph
            .transitions
            .iter()
            .enumerate()
            .flat_map(|(f, t)| t.iter().map(move |&g| (f, g)))
            .collect()
    }

    /// The frames `frame` may go to: its next frame (when kept), then its transitions.
    fn successors(&self, frame: usize) -> PyResult<Vec<usize>> {
        if frame >= self.db.frames() {
            return Err(RigkitError::new_err(format!(
                "frame {frame}: the database has {} frames",
                self.db.frames()
            )));
        }
        Ok(self.graph.successors(&self.db, frame))
    }

    /// A random walk of `frames` frames from the first kept frame (a transition taken with
    /// probability `p` where there is one), as (frames,) database frame indices.
    #[pyo3(signature = (frames, p=0.2, seed=0))]
    fn random_walk<'py>(
        &self,
        py: Python<'py>,
        frames: usize,
        p: f32,
        seed: u64,
    ) -> PyResult<Bound<'py, PyArray1<u64>>> {
        let w = self
            .graph
            .random_walk(&self.db, frames, p, seed)
            .map_err(to_py)?;
        Ok(PyArray1::from_vec(
            py,
            w.into_iter().map(|f| f as u64).collect(),
        ))
    }

    /// Plays database frames as local poses (each jump inertialized, the root carried on in world
    /// space from the origin): a dict of translations (N, J, 3) and rotations (N, J, 4).
    fn play<'py>(&self, py: Python<'py>, frames: Vec<usize>) -> PyResult<Bound<'py, PyDict>> {
        if let Some(&f) = frames.iter().find(|&&f| f >= self.db.frames()) {
            return Err(RigkitError::new_err(format!(
                "frame {f}: the database has {} frames",
                self.db.frames()
            )));
        }
        let poses = self
            .graph
            .play(&self.db, &frames, rigkit::Transform::IDENTITY)
            .map_err(to_py)?;
        poses_dict(py, &poses, self.db.joints())
    }

    /// Path synthesis by A* over the graph, as `rigkit motion graph` does it: `path` is the
    /// path JSON text (`{"points": [[x, z], ...]}`); at most `max_frames` frames. Returns the
    /// database frames played (N,), the root (N, 2), the output frames transitions land on,
    /// translations and rotations (N, J, ...), and the figures the CLI prints.
    #[pyo3(signature = (path, max_frames=36_000))]
    fn synthesize_path<'py>(
        &self,
        py: Python<'py>,
        path: &str,
        max_frames: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let input = Input::from_json(path, "path").map_err(to_py)?;
        let Input::Path { points, .. } = &input else {
            return Err(RigkitError::new_err(
                "path: JSON: expected a path (\"points\")",
            ));
        };
        let run = py
            .detach(|| {
                self.graph
                    .synthesize_path(&self.db, points, max_frames, &PlanOptions::default())
            })
            .map_err(to_py)?;
        let d = poses_dict(py, &run.poses, self.db.joints())?;
        d.set_item(
            "frames",
            PyArray1::from_vec(py, run.frames.iter().map(|&f| f as u64).collect()),
        )?;
        d.set_item(
            "root",
            PyArray1::from_vec(py, run.root.iter().flat_map(|p| p.to_array()).collect())
                .reshape([run.root.len(), 2])?,
        )?;
        d.set_item("transition_frames", run.transitions.clone())?;
        d.set_item("transitions", run.transitions.len())?;
        d.set_item("mean_distance_to_path", run.mean_distance)?;
        d.set_item("reached", run.reached)?;
        d.set_item("path_length", run.path_length)?;
        d.set_item("seconds", run.frames.len() as f32 / self.db.frame_rate)?;
        Ok(d)
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Database>()?;
    m.add_class::<Matcher>()?;
    m.add_class::<Graph>()?;
    Ok(())
}
