//! One module per subcommand.

pub mod bench;
pub mod bench_crowd;
pub mod bench_fbx;
pub mod bench_ik;
pub mod blend;
pub mod convert;
pub mod crowd;
pub mod curves;
pub mod demo;
pub mod fk;
pub mod ik;
pub mod ik_plot;
pub mod info;
pub mod retarget;
pub mod skin;
pub mod view;

/// What every subcommand returns: the library's errors and I/O errors, printed by `main`.
pub type CmdResult = Result<(), Box<dyn std::error::Error>>;

/// `--units` / `--up` of the command line, for FBX files that do not state them (or state them
/// wrong); set once by `main`.
pub static FBX_OPTIONS: std::sync::OnceLock<rigkit::io::fbx::FbxOptions> =
    std::sync::OnceLock::new();

/// Loads a model file with the options shared by the subcommands.
pub fn load(
    path: &std::path::Path,
    bvh_scale: Option<f32>,
) -> Result<rigkit::io::Asset, rigkit::Error> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("fbx"))
    {
        let options = FBX_OPTIONS.get().copied().unwrap_or_default();
        return rigkit::io::fbx::import(path, &options).map(|i| i.asset);
    }
    let options = rigkit::io::LoadOptions {
        bvh_scale: bvh_scale.unwrap_or(1.0),
    };
    rigkit::io::load(path, &options)
}
