//! Crowds from Python: a built-in scenario stepped from Python, positions read as numpy arrays.

use crate::RigkitError;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use rigkit::crowd::scenarios::{build, ModelKind, Options};
use rigkit::crowd::Sim;

use crate::to_py;

/// A running crowd simulation built from one of rigkit's scenarios ("circle", "blocks",
/// "corridor", "bottleneck", "flock"), with `model` "orca", "boids" or "forces" (default: the
/// scenario's own).
#[pyclass(module = "rigkit")]
pub struct Crowd {
    sim: Sim,
}

fn vec2_array<'py>(py: Python<'py>, v: &[glam::Vec2]) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let flat: Vec<f32> = v.iter().flat_map(|p| p.to_array()).collect();
    PyArray1::from_vec(py, flat).reshape([v.len(), 2])
}

#[pymethods]
impl Crowd {
    #[new]
    #[pyo3(signature = (scenario, agents, model=None, seed=0, threads=1))]
    fn new(
        scenario: &str,
        agents: usize,
        model: Option<&str>,
        seed: u64,
        threads: usize,
    ) -> PyResult<Crowd> {
        let model = model
            .map(str::parse::<ModelKind>)
            .transpose()
            .map_err(to_py)?;
        if threads == 0 {
            return Err(RigkitError::new_err("threads: must be at least 1"));
        }
        let s = build(
            scenario,
            &Options {
                agents,
                model,
                seed,
                threads,
            },
        )
        .map_err(to_py)?;
        Ok(Crowd { sim: s.sim })
    }

    /// Advances `steps` fixed time steps (the GIL is released meanwhile).
    #[pyo3(signature = (steps=1))]
    fn step(&mut self, py: Python<'_>, steps: u32) -> PyResult<()> {
        let sim = &mut self.sim;
        py.detach(|| sim.run(steps.into(), |_| std::ops::ControlFlow::Continue(())))
            .map_err(to_py)
    }

    /// (N,2) float32 positions on the ground plane.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        crate::arrays::frozen(vec2_array(py, &self.sim.agents.position)?)
    }

    /// (N,2) float32 velocities.
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        crate::arrays::frozen(vec2_array(py, &self.sim.agents.velocity)?)
    }

    /// (N,2) float32 goals.
    #[getter]
    fn goals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        crate::arrays::frozen(vec2_array(py, &self.sim.agents.goal)?)
    }

    /// (N,) float32 radii.
    #[getter]
    fn radii<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        crate::arrays::frozen(PyArray1::from_slice(py, &self.sim.agents.radius))
    }

    /// Simulated seconds so far.
    #[getter]
    fn time(&self) -> f32 {
        self.sim.time()
    }

    #[getter]
    fn steps(&self) -> u64 {
        self.sim.step_count()
    }

    fn __len__(&self) -> usize {
        self.sim.agents.len()
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Crowd>()
}
