//! `rigkit convert IN OUT`: any readable file to glTF (`.glb`, `.gltf`) or BVH, chosen by OUT's
//! extension.

use std::path::PathBuf;

use super::CmdResult;

#[derive(clap::Args)]
pub struct Args {
    /// A .gltf, .glb or .bvh file.
    input: PathBuf,
    /// The output: .glb, .gltf (one file, buffer embedded) or .bvh.
    output: PathBuf,
    /// Factor for BVH offsets and positions when reading BVH (default 1: the file's units).
    #[arg(long)]
    scale: Option<f32>,
    /// Clip written to BVH (name or index; default the first). glTF output keeps every clip.
    #[arg(long)]
    clip: Option<String>,
    /// Seconds between BVH frames when the input is not BVH.
    #[arg(long, default_value_t = 1.0 / 30.0)]
    frame_time: f32,
}

pub fn run(args: Args) -> CmdResult {
    let asset = super::load(&args.input, args.scale)?;
    let ext = args
        .output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("glb" | "gltf") => rigkit::io::gltf::save(&args.output, &asset)?,
        Some("bvh") => {
            let clip = match &args.clip {
                Some(name) => {
                    let c = asset.clip(name)?;
                    asset.clips.iter().position(|k| std::ptr::eq(k, c))
                }
                None => (!asset.clips.is_empty()).then_some(0),
            };
            rigkit::io::bvh::save_asset(&args.output, &asset, clip, args.frame_time)?
        }
        _ => {
            return Err(format!(
                "{}: expected a .glb, .gltf or .bvh extension",
                args.output.display()
            )
            .into())
        }
    }
    println!("wrote {}", args.output.display());
    Ok(())
}
