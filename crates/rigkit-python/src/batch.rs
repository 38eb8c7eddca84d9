//! The per-task work of `rigkit.batch` (docs/batch.md): one operation on one input file, run
//! in-process with the GIL released, output written atomically (a temporary name beside it, then
//! a rename), figures returned as JSON text. Every executor (local process pool, Dask, Ray) calls
//! this one function, so their outputs are the same bytes.

use std::path::{Path, PathBuf};

use pyo3::prelude::*;
use rigkit::anim::{key_count, reduce, Clip, Fit};
use rigkit::io::{Asset, LoadOptions};
use rigkit::retarget::{check, retarget_rigs, JointMap, Options, Rig, RootTranslation};
use rigkit::Error;
use serde_json::{json, Map, Value};

use crate::to_py;

/// Options every operation accepts.
const COMMON: &[&str] = &["bvh_scale"];

/// The options each operation accepts besides [`COMMON`].
fn known_options(operation: &str) -> rigkit::Result<&'static [&'static str]> {
    Ok(match operation {
        "convert" => &["clip", "frame_time"],
        "reduce" => &["tolerance", "distance", "fit", "frame_time"],
        "retarget" => &[
            "onto",
            "clip",
            "root",
            "scale",
            "foot_ik",
            "map",
            "allow_any_pose",
        ],
        "info" => &[],
        other => {
            return Err(Error::invalid(
                "operation",
                format!("'{other}' is not convert, reduce, retarget or info"),
            ))
        }
    })
}

/// A task's options: a JSON object whose keys the operation knows.
struct Opts {
    operation: String,
    map: Map<String, Value>,
}

impl Opts {
    fn parse(operation: &str, text: &str) -> rigkit::Result<Opts> {
        let known = known_options(operation)?;
        let value: Value = serde_json::from_str(text)
            .map_err(|e| Error::invalid(format!("{operation} options"), e.to_string()))?;
        let Value::Object(map) = value else {
            return Err(Error::invalid(
                format!("{operation} options"),
                "must be a JSON object",
            ));
        };
        for key in map.keys() {
            if !known.contains(&key.as_str()) && !COMMON.contains(&key.as_str()) {
                let mut all: Vec<&str> = known.iter().chain(COMMON).copied().collect();
                all.sort_unstable();
                return Err(Error::invalid(
                    format!("{operation} option '{key}'"),
                    format!("unknown (known: {})", all.join(", ")),
                ));
            }
        }
        Ok(Opts {
            operation: operation.to_string(),
            map,
        })
    }

    fn wrong(&self, key: &str, what: &str) -> Error {
        Error::invalid(format!("{} option '{key}'", self.operation), what)
    }

    fn f32(&self, key: &str) -> rigkit::Result<Option<f32>> {
        match self.map.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(v) => match v.as_f64() {
                Some(x) if x.is_finite() => Ok(Some(x as f32)),
                _ => Err(self.wrong(key, "must be a finite number")),
            },
        }
    }

    fn positive(&self, key: &str) -> rigkit::Result<Option<f32>> {
        match self.f32(key)? {
            Some(x) if x <= 0.0 => Err(self.wrong(key, "must be positive")),
            x => Ok(x),
        }
    }

    fn str(&self, key: &str) -> rigkit::Result<Option<&str>> {
        match self.map.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::String(s)) => Ok(Some(s)),
            Some(_) => Err(self.wrong(key, "must be a string")),
        }
    }

    fn bool(&self, key: &str, default: bool) -> rigkit::Result<bool> {
        match self.map.get(key) {
            None | Some(Value::Null) => Ok(default),
            Some(Value::Bool(b)) => Ok(*b),
            Some(_) => Err(self.wrong(key, "must be true or false")),
        }
    }

    fn load_options(&self) -> rigkit::Result<LoadOptions> {
        Ok(LoadOptions {
            bvh_scale: self.positive("bvh_scale")?.unwrap_or(1.0),
        })
    }

    fn frame_time(&self) -> rigkit::Result<f32> {
        Ok(self.positive("frame_time")?.unwrap_or(1.0 / 30.0))
    }

    fn fit(&self) -> rigkit::Result<Fit> {
        match self.str("fit")? {
            None | Some("hermite") => Ok(Fit::Hermite),
            Some("linear") => Ok(Fit::Linear),
            Some(_) => Err(self.wrong("fit", "must be hermite or linear")),
        }
    }

    fn root(&self) -> rigkit::Result<RootTranslation> {
        match self.str("root")? {
            None | Some("scaled") => Ok(RootTranslation::Scaled),
            Some("full") => Ok(RootTranslation::Full),
            Some("rotation-only") => Ok(RootTranslation::RotationOnly),
            Some(_) => Err(self.wrong("root", "must be scaled, full or rotation-only")),
        }
    }

    /// Every option read once, so that a manifest is refused before any work.
    fn check(&self) -> rigkit::Result<()> {
        self.load_options()?;
        self.frame_time()?;
        match self.operation.as_str() {
            "reduce" => {
                if self.positive("tolerance")?.is_none() {
                    return Err(self.wrong("tolerance", "is required (metres of joint position)"));
                }
                if self.f32("distance")?.is_some_and(|d| d < 0.0) {
                    return Err(self.wrong("distance", "must not be negative"));
                }
                self.fit()?;
            }
            "retarget" => {
                if self.str("onto")?.is_none() {
                    return Err(self.wrong("onto", "is required (the character file)"));
                }
                self.root()?;
                self.positive("scale")?;
                self.bool("foot_ik", true)?;
                self.bool("allow_any_pose", false)?;
                self.str("map")?;
            }
            _ => {}
        }
        self.str("clip")?;
        Ok(())
    }
}

/// Keys in the longest track of `clip` (a BVH clip's frame count).
fn frames(clip: &Clip) -> usize {
    let r = clip.rotations().iter().map(|t| t.times.len());
    let t = clip.translations().iter().map(|t| t.times.len());
    r.chain(t).max().unwrap_or(0)
}

/// Index of clip `name` (name or index), default none.
fn clip_index(asset: &Asset, name: Option<&str>) -> rigkit::Result<Option<usize>> {
    match name {
        None => Ok(None),
        Some(c) => {
            let found = asset.clip(c)?;
            Ok(asset.clips.iter().position(|k| std::ptr::eq(k, found)))
        }
    }
}

/// Writes `path` through `save` into `.NAME.PID.tmp.EXT` beside it, renamed over `path` only
/// when `save` succeeded: no partial file, whatever happens.
fn save_atomic(path: &Path, save: impl FnOnce(&Path) -> rigkit::Result<()>) -> rigkit::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let tmp = rigkit::io::output::temp_beside(path);
    match save(&tmp) {
        Ok(()) => std::fs::rename(&tmp, path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            Error::io(path, e)
        }),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(match e {
                Error::Io { source, .. } => Error::io(path, source),
                other => other,
            })
        }
    }
}

/// Refuses an output whose extension `save` does not write, before any work.
fn check_output(output: Option<&Path>, operation: &str) -> rigkit::Result<()> {
    let allowed: &[&str] = match operation {
        "info" => return Ok(()),
        "retarget" => &["glb", "gltf"],
        _ => &["glb", "gltf", "usda", "bvh"],
    };
    let Some(path) = output else {
        return Err(Error::invalid(format!("{operation} output"), "is required"));
    };
    rigkit::io::output::check_extension(path, allowed, &format!("{operation} output"))
}

/// The work of one task; see [`batch_task`].
fn run(
    operation: &str,
    input: &Path,
    output: Option<&Path>,
    options: &str,
) -> rigkit::Result<Value> {
    let opts = Opts::parse(operation, options)?;
    opts.check()?;
    check_output(output, operation)?;
    let file = input.display().to_string();
    let asset = rigkit::io::load(input, &opts.load_options()?)?;
    let mut figures = json!({
        "joints": asset.skeleton.len(),
        "clips": asset.clips.len(),
        "frames": asset.clips.first().map_or(0, frames),
        "duration": asset.clips.first().map_or(0.0, Clip::duration),
    });
    match operation {
        "info" => {
            let keys: usize = asset.clips.iter().map(key_count).sum();
            figures["keys"] = keys.into();
            figures["meshes"] = asset.meshes.len().into();
        }
        "convert" => {
            let clip = clip_index(&asset, opts.str("clip")?)?;
            let out = output.expect("checked");
            save_atomic(out, |tmp| {
                rigkit::io::save(tmp, &asset, clip, opts.frame_time()?)
            })?;
        }
        "reduce" => {
            let tolerance = opts.positive("tolerance")?.expect("checked");
            let distance = opts.f32("distance")?.unwrap_or(0.0);
            let fit = opts.fit()?;
            let (mut before, mut after, mut worst) = (0, 0, 0.0f32);
            let mut reduced = asset.clone();
            for clip in &mut reduced.clips {
                let r = reduce(&asset.skeleton, clip, tolerance, distance, fit)
                    .map_err(|e| e.in_file(&file))?;
                before += r.keys_before;
                after += r.keys_after;
                worst = worst.max(r.max_error);
                *clip = r.clip;
            }
            figures["keys_before"] = before.into();
            figures["keys_after"] = after.into();
            figures["max_error"] = worst.into();
            let out = output.expect("checked");
            save_atomic(out, |tmp| {
                rigkit::io::save(tmp, &reduced, None, opts.frame_time()?)
            })?;
        }
        "retarget" => {
            let onto = PathBuf::from(opts.str("onto")?.expect("checked"));
            let onto_name = onto.display().to_string();
            let character = rigkit::io::load(&onto, &LoadOptions::default())?;
            let index = clip_index(&asset, opts.str("clip")?)?.unwrap_or(0);
            let clip = asset
                .clips
                .get(index)
                .ok_or_else(|| Error::format(&file, "clips", "the file has no clip to retarget"))?;
            let map = match opts.str("map")? {
                Some(text) => JointMap::from_json(text, "map option")?,
                None => JointMap::default(),
            };
            let options = Options {
                root: opts.root()?,
                scale: opts.positive("scale")?,
                foot_ik: opts.bool("foot_ik", true)?,
            };
            let source_rig = Rig::of_asset(&asset).map_err(|e| e.in_file(&file))?;
            let target_rig = Rig::of_asset(&character).map_err(|e| e.in_file(&onto_name))?;
            let (out, result) = retarget_rigs(
                (&asset, &source_rig),
                clip,
                (&character, &target_rig),
                &map,
                &options,
            )
            .map_err(|e| e.in_file(&onto_name))?;
            // As `rigkit retarget` does: refuse a result that does not stand upright.
            let expected = check::foot_clearance(&asset, clip)?.map(|c| c * result.scale);
            let wrong = check::upright(&out, &out.clips[0], expected)?;
            if !wrong.is_empty() && !opts.bool("allow_any_pose", false)? {
                return Err(Error::format(
                    &onto_name,
                    format!("clip of {file} retargeted"),
                    format!(
                        "does not stand upright: {}; nothing written (allow_any_pose writes it anyway)",
                        wrong.join("; ")
                    ),
                ));
            }
            figures["frames"] = frames(&result.clip).into();
            figures["scale"] = result.scale.into();
            figures["mapped"] = result.pairs.len().into();
            figures["unmapped"] = result.unmapped.len().into();
            figures["upright"] = wrong.is_empty().into();
            let path = output.expect("checked");
            save_atomic(path, |tmp| rigkit::io::gltf::save(tmp, &out))?;
        }
        _ => unreachable!("known_options refused it"),
    }
    Ok(figures)
}

/// Runs one batch task: `operation` ("convert", "reduce", "retarget" or "info") on `input`,
/// writing `output` atomically (no output for "info"), with `options` a JSON object (see
/// docs/batch.md). Returns the task's figures (frames, joints, keys before/after, ...) as JSON
/// text; raises the rigkit error (`FILE: ELEMENT: problem`) when the input cannot be processed.
#[pyfunction]
#[pyo3(signature = (operation, input, output=None, options="{}"))]
fn batch_task(
    py: Python<'_>,
    operation: &str,
    input: PathBuf,
    output: Option<PathBuf>,
    options: &str,
) -> PyResult<String> {
    py.detach(|| run(operation, &input, output.as_deref(), options))
        .map(|v| v.to_string())
        .map_err(|e| e.in_file(&input.display().to_string()))
        .map_err(to_py)
}

/// Checks an operation's options (JSON object text) without running anything: raises
/// ValueError naming the option and the problem.
#[pyfunction]
#[pyo3(signature = (operation, options="{}"))]
fn batch_check(operation: &str, options: &str) -> PyResult<()> {
    Opts::parse(operation, options)
        .and_then(|o| o.check())
        .map_err(to_py)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(batch_task, m)?)?;
    m.add_function(wrap_pyfunction!(batch_check, m)?)
}
