//! The per-task work of `rigkit.batch` (docs/batch.md): one operation on one input file, run
//! in-process with the GIL released, output written atomically (a temporary name beside it, then
//! a rename), figures returned as JSON text. Every executor (local process pool, Dask, Ray) calls
//! this one function, so their outputs are the same bytes.

use std::path::{Path, PathBuf};

use pyo3::prelude::*;
use rigkit::anim::{key_count, reduce, Clip, Fit};
use rigkit::convert::WeightMethod;
use rigkit::io::LoadOptions;
use rigkit::retarget::{JointMap, Options, Rig, RootTranslation};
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
        "bake" => &["rate", "clip", "method"],
        "weights" => &["method", "max_influences"],
        "info" => &[],
        "motion_db" => &["inputs", "mirror", "rate", "tags"],
        other => {
            return Err(Error::invalid(
                "operation",
                format!(
                    "'{other}' is not convert, reduce, retarget, bake, weights, info or motion_db"
                ),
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

    fn count(&self, key: &str) -> rigkit::Result<Option<usize>> {
        match self.map.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(v) => match v.as_u64() {
                Some(n) if n >= 1 => Ok(Some(n as usize)),
                _ => Err(self.wrong(key, "must be a whole number of at least 1")),
            },
        }
    }

    /// A list of strings (empty when absent).
    fn strings(&self, key: &str) -> rigkit::Result<Vec<String>> {
        match self.map.get(key) {
            None | Some(Value::Null) => Ok(Vec::new()),
            Some(Value::Array(a)) => a
                .iter()
                .map(|v| v.as_str().map(str::to_string))
                .collect::<Option<Vec<_>>>()
                .ok_or_else(|| self.wrong(key, "must be a list of strings")),
            Some(_) => Err(self.wrong(key, "must be a list of strings")),
        }
    }

    /// `reduce`'s required tolerance (metres of joint position).
    fn tolerance(&self) -> rigkit::Result<f32> {
        self.positive("tolerance")?
            .ok_or_else(|| self.wrong("tolerance", "is required (metres of joint position)"))
    }

    /// `retarget`'s required character file.
    fn onto(&self) -> rigkit::Result<&str> {
        self.str("onto")?
            .ok_or_else(|| self.wrong("onto", "is required (the character file)"))
    }

    fn rate(&self) -> rigkit::Result<f32> {
        Ok(self.positive("rate")?.unwrap_or(30.0))
    }

    fn method(&self) -> rigkit::Result<WeightMethod> {
        match self.str("method")? {
            None | Some("heat") => Ok(WeightMethod::Heat),
            Some("distance") => Ok(WeightMethod::Distance),
            Some(_) => Err(self.wrong("method", "must be heat or distance")),
        }
    }

    fn load_options(&self) -> rigkit::Result<LoadOptions> {
        Ok(LoadOptions {
            bvh_scale: self.positive("bvh_scale")?.unwrap_or(1.0),
            ..Default::default()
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

    /// `bake`'s skinning method of a point cache: `lbs` (default), `dqs`, `cor` or `rigid`, as
    /// `rigkit skin --method`.
    fn skin_method(&self) -> rigkit::Result<Option<rigkit::skin::Method>> {
        match self.str("method")? {
            None => Ok(None),
            Some(name) => name
                .parse()
                .map(Some)
                .map_err(|_| self.wrong("method", "must be lbs, dqs, cor or rigid")),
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
                self.tolerance()?;
                if self.f32("distance")?.is_some_and(|d| d < 0.0) {
                    return Err(self.wrong("distance", "must not be negative"));
                }
                self.fit()?;
            }
            "retarget" => {
                self.onto()?;
                self.root()?;
                self.positive("scale")?;
                self.bool("foot_ik", true)?;
                self.bool("allow_any_pose", false)?;
                self.str("map")?;
            }
            "bake" => {
                self.rate()?;
                self.skin_method()?;
            }
            "weights" => {
                self.method()?;
                self.count("max_influences")?;
            }
            "motion_db" => {
                self.strings("inputs")?;
                self.strings("tags")?;
                self.bool("mirror", false)?;
                self.positive("rate")?;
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

/// Writes `path` through `save` ([`rigkit::convert::save`] or [`rigkit::convert::Retarget::save`]),
/// creating its folder first.
fn save_in_folder(
    path: &Path,
    save: impl FnOnce(&Path) -> rigkit::Result<()>,
) -> rigkit::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    save(path)
}

/// Refuses an output whose extension `save` does not write, before any work; the output to
/// write, `None` for "info" (which writes none).
fn check_output<'a>(output: Option<&'a Path>, operation: &str) -> rigkit::Result<Option<&'a Path>> {
    let allowed: &[&str] = match operation {
        "info" => return Ok(None),
        "retarget" | "weights" => &["glb", "gltf"],
        "motion_db" => &["rkm"],
        "bake" => &["glb", "gltf", "usda", "bvh", "pc2"],
        _ => &["glb", "gltf", "usda", "bvh"],
    };
    let Some(path) = output else {
        return Err(Error::invalid(format!("{operation} output"), "is required"));
    };
    rigkit::io::output::check_extension(path, allowed, &format!("{operation} output"))?;
    Ok(Some(path))
}

/// A `.pc2` output: `bake` writes a skinned vertex cache there.
fn is_pc2(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("pc2"))
}

/// Refuses a skinning `method` on a `bake` whose output is not a point cache (joint keys have
/// no skinning), rather than ignoring it.
fn check_bake_method(opts: &Opts, output: &Path) -> rigkit::Result<()> {
    if opts.operation == "bake" && opts.skin_method()?.is_some() && !is_pc2(output) {
        return Err(opts.wrong(
            "method",
            "is the skinning of a point cache: it needs \"to\": \"pc2\"",
        ));
    }
    Ok(())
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
    let output = check_output(output, operation)?;
    if let Some(out) = output {
        check_bake_method(&opts, out)?;
    }
    let file = input.display().to_string();
    if let (Some(out), "motion_db") = (output, operation) {
        return motion_db(&opts, input, out);
    }
    let asset = rigkit::io::load(input, &opts.load_options()?)?;
    let mut figures = json!({
        "joints": asset.skeleton.len(),
        "clips": asset.clips.len(),
        "frames": asset.clips.first().map_or(0, frames),
        "duration": asset.clips.first().map_or(0.0, Clip::duration),
    });
    let Some(output) = output else {
        // "info": the figures, no output.
        let keys: usize = asset.clips.iter().map(key_count).sum();
        figures["keys"] = keys.into();
        figures["meshes"] = asset.meshes.len().into();
        return Ok(figures);
    };
    match operation {
        "convert" => {
            let clip = rigkit::convert::clip_index(&asset, opts.str("clip")?)?;
            let frame_time = opts.frame_time()?;
            save_in_folder(output, |out| {
                rigkit::convert::save(out, &asset, clip, frame_time)
            })?;
        }
        "reduce" => {
            let tolerance = opts.tolerance()?;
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
            let frame_time = opts.frame_time()?;
            save_in_folder(output, |out| {
                rigkit::convert::save(out, &reduced, None, frame_time)
            })?;
        }
        "retarget" => {
            let onto = PathBuf::from(opts.onto()?);
            let onto_name = onto.display().to_string();
            let character = rigkit::io::load(&onto, &LoadOptions::default())?;
            let clip = match rigkit::convert::clip_index(&asset, opts.str("clip")?)? {
                Some(index) => &asset.clips[index],
                None => rigkit::convert::first_clip(&asset)?,
            };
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
            let retargeted = rigkit::convert::retarget(
                (&asset, &source_rig),
                clip,
                (&character, &target_rig),
                &map,
                &options,
            )?;
            // As `rigkit retarget` does: refuse a result that does not stand upright.
            let wrong = retargeted.not_upright(&source_rig, &target_rig, clip)?;
            if !opts.bool("allow_any_pose", false)? {
                retargeted.refuse_unless_upright(
                    &wrong,
                    &format!("clip of {file} retargeted"),
                    "allow_any_pose",
                    String::new,
                )?;
            }
            let result = &retargeted.result;
            figures["frames"] = frames(&result.clip).into();
            figures["scale"] = result.scale.into();
            figures["mapped"] = result.pairs.len().into();
            figures["unmapped"] = result.unmapped.len().into();
            figures["upright"] = wrong.is_empty().into();
            if let Some(error) = foot_error(&retargeted, &source_rig, &target_rig, clip)? {
                figures["foot_error"] = error.into();
            }
            save_in_folder(output, |out| retargeted.save(out))?;
        }
        "bake" => {
            let clip = rigkit::convert::clip_index(&asset, opts.str("clip")?)?;
            let rate = opts.rate()?;
            if is_pc2(output) {
                let method = opts.skin_method()?.unwrap_or(rigkit::skin::Method::Linear);
                let cache = rigkit::convert::bake_vertex_cache(&asset, clip, rate, method)
                    .map_err(|e| e.in_file(&file))?;
                figures["frames"] = cache.samples().into();
                figures["points"] = cache.points.into();
                figures["method"] = method.name().into();
                save_in_folder(output, |out| cache.save_pc2(out))?;
                return Ok(figures);
            }
            let baked = rigkit::convert::bake(&asset, clip, rate).map_err(|e| e.in_file(&file))?;
            figures["frames"] = baked.clips.first().map_or(0, frames).into();
            figures["duration"] = baked.clips.first().map_or(0.0, Clip::duration).into();
            save_in_folder(output, |out| {
                rigkit::convert::save(out, &baked, None, 1.0 / rate)
            })?;
        }
        "weights" => {
            let mut rebound = asset.clone();
            let max_influences = opts.count("max_influences")?.unwrap_or(4);
            let report = rigkit::convert::reweight(&mut rebound, opts.method()?, max_influences)
                .map_err(|e| e.in_file(&file))?;
            figures["meshes"] = report.len().into();
            let vertices: usize = rebound
                .meshes
                .iter()
                .filter(|m| m.skin.is_some())
                .map(|m| m.positions.len())
                .sum();
            figures["vertices"] = vertices.into();
            save_in_folder(output, |out| {
                rigkit::convert::save(out, &rebound, None, 1.0 / 30.0)
            })?;
        }
        _ => unreachable!("known_options refused it"),
    }
    Ok(figures)
}

/// The retarget's foot height error on its first frame (m): how far the output's lowest foot
/// is off the ground minus how far the source's is, times the scale (what the upright check
/// bounds by 2% of the height); `None` when either skeleton has no feet.
fn foot_error(
    retargeted: &rigkit::convert::Retarget,
    source: &Rig,
    target: &Rig,
    clip: &Clip,
) -> rigkit::Result<Option<f32>> {
    use rigkit::retarget::check::foot_clearance_of;
    let Some(want) = foot_clearance_of(source, clip)? else {
        return Ok(None);
    };
    let out = &retargeted.asset.clips[0];
    // A skeleton-only character stands on its own first clip (as `not_upright` does).
    let got = if retargeted.asset.meshes.is_empty() {
        foot_clearance_of(&Rig::of_asset(&retargeted.asset)?, out)?
    } else {
        foot_clearance_of(target, out)?
    };
    Ok(got.map(|got| (got - want * retargeted.result.scale).abs()))
}

/// `motion_db`: one database from every file of option `inputs` (default `input` alone), as
/// `rigkit motion db --clips FILES... [--mirror] [--rate R] [--tag STEM=TAG]... --out OUTPUT`.
fn motion_db(opts: &Opts, input: &Path, output: &Path) -> rigkit::Result<Value> {
    let mut files: Vec<PathBuf> = opts
        .strings("inputs")?
        .into_iter()
        .map(PathBuf::from)
        .collect();
    if files.is_empty() {
        files.push(input.to_path_buf());
    }
    let load = opts.load_options()?;
    let assets = files
        .iter()
        .map(|f| rigkit::io::load(f, &load))
        .collect::<rigkit::Result<Vec<_>>>()?;
    let rate = opts.positive("rate")?.unwrap_or(60.0);
    let db = rigkit::convert::motion_db(
        &assets,
        &files,
        &opts.strings("tags")?,
        opts.bool("mirror", false)?,
        rate,
    )?;
    save_in_folder(output, |out| rigkit::motion::rkm::save(out, &db))?;
    Ok(json!({
        "inputs": files.len(),
        "frames": db.frames(),
        "joints": db.joints(),
        "clips": db.ranges.len(),
        "duration": db.frames() as f64 / f64::from(db.frame_rate),
    }))
}

/// Runs one batch task: `operation` ("convert", "reduce", "retarget", "bake", "weights" or
/// "info") on `input`,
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

/// Checks an operation's options (JSON object text), and the extension of `output` when given,
/// without running anything: raises ValueError naming the option and the problem.
#[pyfunction]
#[pyo3(signature = (operation, options="{}", output=None))]
fn batch_check(operation: &str, options: &str, output: Option<PathBuf>) -> PyResult<()> {
    Opts::parse(operation, options)
        .and_then(|o| {
            o.check()?;
            match output.as_deref() {
                Some(path) => {
                    if check_output(Some(path), operation)?.is_some() {
                        check_bake_method(&o, path)?;
                    }
                    Ok(())
                }
                None => Ok(()),
            }
        })
        .map_err(to_py)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(batch_task, m)?)?;
    m.add_function(wrap_pyfunction!(batch_check, m)?)
}
