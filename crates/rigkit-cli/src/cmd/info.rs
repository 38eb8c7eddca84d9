//! `rigkit info FILE`: what a file holds.

use std::path::PathBuf;

use super::CmdResult;

#[derive(clap::Args)]
pub struct Args {
    /// A .gltf, .glb, .bvh or .dae file.
    file: PathBuf,
}

pub fn run(args: Args) -> CmdResult {
    let asset = super::load(&args.file, None)?;
    let s = &asset.skeleton;
    println!("file: {}", args.file.display());
    println!("nodes/joints: {}", s.len());
    if let Some(bvh) = &asset.bvh {
        println!(
            "bvh: {} frames, frame time {} s ({:.3} fps)",
            bvh.frame_count,
            bvh.frame_time,
            1.0 / bvh.frame_time
        );
    }
    println!("skins: {}", asset.skins.len());
    for (i, skin) in asset.skins.iter().enumerate() {
        let root = skin.joints.first().map_or("-", |&j| s.name(j as usize));
        println!(
            "  [{i}] '{}': {} joints, first '{root}'",
            skin.name,
            skin.len()
        );
    }
    println!("meshes: {}", asset.meshes.len());
    for m in &asset.meshes {
        let skin = m.skin.map_or("rigid".to_string(), |k| format!("skin {k}"));
        println!(
            "  node '{}' mesh {} primitive {}: {} vertices, {} triangles, {} influences/vertex, {skin}",
            m.name,
            m.mesh,
            m.primitive,
            m.vertex_count(),
            m.indices.len() / 3,
            m.influences.width()
        );
    }
    println!("clips: {}", asset.clips.len());
    for (i, c) in asset.clips.iter().enumerate() {
        println!(
            "  [{i}] '{}': {:.4} s ({:.4}..{:.4}), {} channels",
            c.name,
            c.duration(),
            c.start(),
            c.end(),
            c.track_count()
        );
    }
    Ok(())
}
