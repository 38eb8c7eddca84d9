//! `rigkit convert IN OUT`: any readable file to glTF (`.glb`, `.gltf`) or BVH, chosen by OUT's
//! extension; `--bake FPS` writes the clip sampled at that rate (a key per frame on every joint).

use std::path::PathBuf;

use super::CmdResult;

#[derive(clap::Args)]
pub struct Args {
    #[arg(help = super::MODEL_FILE_HELP)]
    input: PathBuf,
    /// The output: .glb, .gltf (one file, buffer embedded), .usda (UsdSkel) or .bvh.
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
    /// Bake: write only the clip (--clip, default the first) sampled FPS times a second from its
    /// start, a key per frame on every joint (BVH frames 1/FPS apart). With a .pc2 output: the
    /// skinned positions (LBS) of every skinned mesh at those frames, as a PC2 point cache.
    #[arg(long, value_name = "FPS")]
    bake: Option<f32>,
}

pub fn run(args: Args) -> CmdResult {
    let known = ["glb", "gltf", "usda", "bvh", "pc2"];
    let ext = args
        .output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if ext.as_deref() == Some("usdc") {
        return Err(rigkit::Error::format(
            args.output.display().to_string(),
            "file name",
            rigkit::io::usd::USDC_REFUSED,
        )
        .into());
    }
    if !ext.as_deref().is_some_and(|e| known.contains(&e)) {
        return Err(rigkit::Error::format(
            args.output.display().to_string(),
            "file name",
            "unknown output extension (expected .glb, .gltf, .usda, .bvh or .pc2 with --bake; .usdc is not written)",
        )
        .into());
    }
    let pc2 = ext.as_deref() == Some("pc2");
    if pc2 && args.bake.is_none() {
        return Err(rigkit::Error::format(
            args.output.display().to_string(),
            "file name",
            "a .pc2 point cache needs --bake FPS (the rate its frames are sampled at)",
        )
        .into());
    }
    let asset = super::load(&args.input, args.scale)?;
    let clip = rigkit::convert::clip_index(&asset, args.clip.as_deref())?;
    match args.bake {
        Some(rate) if pc2 => {
            let cache = rigkit::convert::bake_vertex_cache(
                &asset,
                clip,
                rate,
                rigkit::skin::Method::Linear,
            )?;
            cache.save_pc2(&args.output)?;
        }
        Some(rate) => {
            let baked = rigkit::convert::bake(&asset, clip, rate)?;
            rigkit::convert::save(&args.output, &baked, None, 1.0 / rate)?;
        }
        None => rigkit::convert::save(&args.output, &asset, clip, args.frame_time)?,
    }
    println!("wrote {}", args.output.display());
    Ok(())
}
