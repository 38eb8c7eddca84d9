//! One module per subcommand.

pub mod batch;
pub mod bench;
pub mod bench_characters;
pub mod bench_clip;
pub mod bench_core;
pub mod bench_crowd;
pub mod bench_expressive;
pub mod bench_fbx;
pub mod bench_ik;
pub mod bench_motion;
pub mod bench_physics;
pub mod bench_rows;
pub mod bench_vision;
pub mod bench_weights;
pub mod blend;
pub mod clip_time;
pub mod convert;
pub mod crowd;
pub mod curves;
pub mod demo;
pub mod demo_cor;
pub mod expressive;
pub mod fk;
pub mod ik;
pub mod ik_plot;
pub mod info;
pub mod motion;
pub mod physics;
pub mod pose;
pub mod retarget;
pub mod skin;
pub mod staged;
pub mod view;
pub mod weights;

/// What every subcommand returns: the library's errors and I/O errors, printed by `main`.
pub type CmdResult = Result<(), Box<dyn std::error::Error>>;

/// `--units` / `--up` of the command line, for FBX files that do not state them (or state them
/// wrong); set once by `main`.
pub static FBX_OPTIONS: std::sync::OnceLock<rigkit::io::fbx::FbxOptions> =
    std::sync::OnceLock::new();

/// `--clip-error` and `--clip-shell` of the command line (metres), when clips are to be loaded
/// compressed; set once by `main`.
pub static CLIP_ERROR: std::sync::OnceLock<(f32, f32)> = std::sync::OnceLock::new();

/// How `load` stores the clips of `path`: compressed within `--clip-error` (in the file's units:
/// metres, or a BVH file's units times `bvh_scale`, which must then be given), else playback only.
pub fn clip_storage(
    path: &std::path::Path,
    bvh_scale: Option<f32>,
) -> Result<rigkit::io::ClipStorage, rigkit::Error> {
    let Some(&(error, shell)) = CLIP_ERROR.get() else {
        return Ok(rigkit::io::ClipStorage::Playback);
    };
    let bvh = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("bvh"));
    if bvh && bvh_scale.is_none() {
        return Err(rigkit::Error::format(
            path.display().to_string(),
            format!("--clip-error {error}"),
            "is in metres and a BVH file has no unit: pass --scale (metres per file unit)",
        ));
    }
    Ok(rigkit::io::ClipStorage::Compressed(
        rigkit::anim::CompressOptions {
            precision: error,
            shell_distance: shell,
            sample_rate: None,
        },
    ))
}

/// The help of every subcommand's input file: the formats `load` reads.
pub const MODEL_FILE_HELP: &str = "A model file: .gltf, .glb, .bvh, .dae (Collada) or .fbx";

/// Loads a model file with the options shared by the subcommands.
pub fn load(
    path: &std::path::Path,
    bvh_scale: Option<f32>,
) -> Result<rigkit::io::Asset, rigkit::Error> {
    load_stored(path, bvh_scale, clip_storage(path, bvh_scale)?)
}

/// Loads a model file with its clips' keys as the file has them, whatever --clip-error says
/// (for commands that apply the bound themselves).
pub fn load_keys(
    path: &std::path::Path,
    bvh_scale: Option<f32>,
) -> Result<rigkit::io::Asset, rigkit::Error> {
    load_stored(path, bvh_scale, rigkit::io::ClipStorage::Playback)
}

/// Loads a model file with the shared options, its clips stored as `clips` says.
fn load_stored(
    path: &std::path::Path,
    bvh_scale: Option<f32>,
    clips: rigkit::io::ClipStorage,
) -> Result<rigkit::io::Asset, rigkit::Error> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("fbx"))
    {
        let options = FBX_OPTIONS.get().copied().unwrap_or_default();
        let mut asset = rigkit::io::fbx::import(path, &options)?.asset;
        clips.store_all(&mut asset)?;
        return Ok(asset);
    }
    let options = rigkit::io::LoadOptions {
        bvh_scale: bvh_scale.unwrap_or(1.0),
        clips,
    };
    rigkit::io::load(path, &options)
}

/// Refuses an output path whose extension is not one of `allowed` (lower case, no dot),
/// before any work is done.
pub fn check_extension(path: &std::path::Path, allowed: &[&str]) -> Result<(), rigkit::Error> {
    rigkit::io::output::check_extension(path, allowed, "output")
}

/// Writes `path` through `write` into a temporary file beside it (same extension), renamed
/// over `path` only when `write` succeeded: a failure leaves no partial file.
pub fn write_atomic(
    path: &std::path::Path,
    write: impl FnOnce(&std::path::Path) -> CmdResult,
) -> CmdResult {
    rigkit::io::output::write_atomic(path, write)
}

/// The temporary file `write_atomic` writes before renaming it over `path`.
pub fn temp_beside(path: &std::path::Path) -> std::path::PathBuf {
    rigkit::io::output::temp_beside(path)
}

/// An I/O error on a temporary file, renamed to name the file asked for.
pub fn name_final_file(
    path: &std::path::Path,
    e: Box<dyn std::error::Error>,
) -> Box<dyn std::error::Error> {
    rigkit::io::output::NamesFile::naming(e, path)
}

/// A clip by name (any case) or index; the error lists the clip names and the nearest one.
pub fn find_clip<'a>(
    asset: &'a rigkit::io::Asset,
    name_or_index: &str,
) -> Result<&'a rigkit::anim::Clip, rigkit::Error> {
    if let Ok(c) = asset.clip(name_or_index) {
        return Ok(c);
    }
    let lower = name_or_index.to_lowercase();
    let same: Vec<_> = asset
        .clips
        .iter()
        .filter(|c| c.name.to_lowercase() == lower)
        .collect();
    if same.len() == 1 {
        return Ok(same[0]);
    }
    let names: Vec<&str> = asset.clips.iter().map(|c| c.name.as_str()).collect();
    let nearest = names
        .iter()
        .min_by_key(|n| edit_distance(&n.to_lowercase(), &lower))
        .filter(|n| edit_distance(&n.to_lowercase(), &lower) <= lower.len().max(3) / 2);
    let hint = nearest.map_or(String::new(), |n| format!("did you mean '{n}'? "));
    Err(rigkit::Error::format(
        &asset.source,
        format!("clip '{name_or_index}'"),
        format!(
            "no such clip; {hint}the file has {} (index 0..{}): {}",
            names.len(),
            names.len().saturating_sub(1),
            names.join(", ")
        ),
    ))
}

/// Levenshtein distance (for "did you mean").
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}
