//! One module per subcommand.

pub mod bench;
pub mod bench_crowd;
pub mod bench_ik;
pub mod bench_weights;
pub mod blend;
pub mod convert;
pub mod crowd;
pub mod curves;
pub mod demo;
pub mod demo_cor;
pub mod fk;
pub mod ik;
pub mod ik_plot;
pub mod info;
pub mod retarget;
pub mod skin;
pub mod view;
pub mod weights;

/// What every subcommand returns: the library's errors and I/O errors, printed by `main`.
pub type CmdResult = Result<(), Box<dyn std::error::Error>>;

/// Loads a model file with the options shared by the subcommands.
pub fn load(
    path: &std::path::Path,
    bvh_scale: Option<f32>,
) -> Result<rigkit::io::Asset, rigkit::Error> {
    let options = rigkit::io::LoadOptions {
        bvh_scale: bvh_scale.unwrap_or(1.0),
    };
    rigkit::io::load(path, &options)
}
