//! `rigkit info FILE`: what a file holds.

use std::path::PathBuf;

use super::CmdResult;

#[derive(clap::Args)]
pub struct Args {
    /// A .gltf, .glb, .bvh, .dae or .fbx file.
    file: PathBuf,
}

pub fn run(args: Args) -> CmdResult {
    let is_fbx = args
        .file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("fbx"));
    let (asset, fbx) = if is_fbx {
        let options = super::FBX_OPTIONS.get().copied().unwrap_or_default();
        let i = rigkit::io::fbx::import(&args.file, &options)?;
        (i.asset.clone(), Some(i))
    } else {
        (super::load(&args.file, None)?, None)
    };
    let s = &asset.skeleton;
    println!("file: {}", args.file.display());
    if let Some(i) = &fbx {
        let by = |file: bool| if file { "stated by the file" } else { "given" };
        println!(
            "fbx: version {} {}, written by '{}'; {} m per unit ({}), {:?} up ({}), converted to Y-up metres",
            i.version,
            if i.ascii { "ASCII" } else { "binary" },
            i.creator,
            i.frame.unit_meters,
            by(i.frame.unit_from_file),
            i.frame.up,
            by(i.frame.up_from_file)
        );
    }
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
    if let Some(i) = &fbx {
        println!("blend shapes: {}", i.blend_shapes.len());
        for b in &i.blend_shapes {
            println!(
                "  mesh {} '{}' (shape '{}'): {} vertices, weight {}",
                b.mesh,
                b.name,
                b.shape,
                b.vertices.len(),
                b.weight
            );
        }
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
