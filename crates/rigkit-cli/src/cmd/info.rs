//! `rigkit info FILE`: what a file holds.

use std::path::PathBuf;

use super::CmdResult;

#[derive(clap::Args)]
pub struct Args {
    #[arg(help = super::MODEL_FILE_HELP)]
    file: PathBuf,
    /// Also print the joint tree: index, name, parent, whether a skin uses the joint and whether
    /// any vertex has weight on it.
    #[arg(long)]
    joints: bool,
}

pub fn run(args: Args) -> CmdResult {
    let is_fbx = args
        .file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("fbx"));
    let loaded;
    let import;
    let (asset, fbx) = if is_fbx {
        let options = super::FBX_OPTIONS.get().copied().unwrap_or_default();
        let storage = super::clip_storage(&args.file, None)?;
        let mut i = rigkit::io::fbx::import(&args.file, &options)?;
        storage.store_all(&mut i.asset)?;
        import = i;
        (&import.asset, Some(&import))
    } else {
        loaded = super::load(&args.file, None)?;
        (&loaded, None)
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
    if args.joints {
        print_joints(asset);
    }
    let bytes: usize = asset.clips.iter().map(|c| c.byte_size()).sum();
    let form = match asset.clips.first().and_then(|c| c.compressed()) {
        Some(c) => format!(
            "compressed within {} at {}",
            c.options().precision,
            c.options().shell_distance
        ),
        None => "the file's keys".to_string(),
    };
    println!(
        "clips: {} ({bytes} bytes of keys, {form})",
        asset.clips.len()
    );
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

/// One line per joint, indented by depth: `[index] name (parent 'p'), skin joint|not in a skin,
/// weighted|no weights`.
fn print_joints(asset: &rigkit::io::Asset) {
    let s = &asset.skeleton;
    let mut in_skin = vec![false; s.len()];
    let mut weighted = vec![false; s.len()];
    for skin in &asset.skins {
        for &j in &skin.joints {
            if let Some(f) = in_skin.get_mut(j as usize) {
                *f = true;
            }
        }
    }
    for m in &asset.meshes {
        let Some(skin) = m.skin.and_then(|k| asset.skins.get(k)) else {
            continue;
        };
        let inf = &m.influences;
        for (&slot, &w) in inf.joints().iter().zip(inf.weights()) {
            if w > 0.0 {
                if let Some(&j) = skin.joints.get(slot as usize) {
                    if let Some(f) = weighted.get_mut(j as usize) {
                        *f = true;
                    }
                }
            }
        }
    }
    println!("joint tree:");
    let mut depth = vec![0usize; s.len()];
    for j in 0..s.len() {
        let parent = s.parent(j);
        if let Some(p) = parent {
            depth[j] = depth.get(p).map_or(0, |d| d + 1);
        }
        let parent = parent.map_or("root".to_string(), |p| format!("parent '{}'", s.name(p)));
        println!(
            "  {}[{j}] '{}' ({parent}), {}, {}",
            "  ".repeat(depth[j]),
            s.name(j),
            if in_skin[j] {
                "skin joint"
            } else {
                "not in a skin"
            },
            if weighted[j] {
                "weighted"
            } else {
                "no weights"
            }
        );
    }
}
