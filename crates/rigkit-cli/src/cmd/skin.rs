//! `rigkit skin MODEL --out FILE`: deformed vertices of every skinned primitive at one time of a
//! clip (or in the rest pose), as JSON or OBJ.

use std::io::Write;
use std::path::PathBuf;

use rigkit::anim::SamplingCache;
use rigkit::io::obj::ObjMesh;
use rigkit::io::{Asset, SkinnedOutput};
use rigkit::skin::Method;
use rigkit::Error;

use super::CmdResult;

#[derive(clap::Args)]
pub struct Args {
    /// A .gltf, .glb, .bvh, .dae or .fbx file with at least one skinned mesh.
    model: PathBuf,
    /// Clip name or index; without it, the rest pose (and `"time": null`).
    #[arg(long)]
    clip: Option<String>,
    /// Time in seconds on the clip's own key axis (default: the clip's first key); needs --clip,
    /// and must lie within the clip's keys (refused otherwise, not clamped).
    #[arg(long)]
    time: Option<f32>,
    /// lbs, dqs, cor (centre of rotation) or rigid.
    #[arg(long, default_value = "lbs")]
    method: Method,
    /// Output file: .json or .obj.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: Args) -> CmdResult {
    super::check_extension(&args.out, &["json", "obj"])?;
    let json = args
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let asset = super::load(&args.model, None)?;
    let source = args.model.display().to_string();
    if !asset.meshes.iter().any(|m| m.skin.is_some()) {
        return Err(Error::format(
            source,
            "meshes",
            "the file has no skinned mesh (nothing to skin; `rigkit fk` gives joint positions)",
        )
        .into());
    }
    let mut pose = asset.skeleton.rest_pose().to_vec();
    let (clip_name, time) = match (&args.clip, args.time) {
        (Some(name), time) => {
            let clip = super::find_clip(&asset, name)?;
            let time = time.unwrap_or(clip.start());
            if !time.is_finite() || time < clip.start() || time > clip.end() {
                return Err(Error::invalid(
                    format!("--time {time}"),
                    format!(
                        "clip '{}' runs from {} s to {} s",
                        clip.name,
                        clip.start(),
                        clip.end()
                    ),
                )
                .into());
            }
            clip.sample(time, &mut SamplingCache::new(clip), &mut pose)?;
            (Some(clip.name.clone()), Some(time))
        }
        (None, Some(time)) => {
            return Err(Error::invalid(
                format!("--time {time}"),
                "needs --clip NAME (without --clip the rest pose is written)",
            )
            .into())
        }
        (None, None) => (None, None),
    };
    let skinned = if args.method == Method::Cor {
        rigkit::skin::cor::skin_asset(&asset, &pose)?
    } else {
        asset.skin_meshes(&pose, args.method)?
    };
    super::write_atomic(&args.out, |path| {
        let file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
        let mut w = std::io::BufWriter::new(file);
        if json {
            write_json(&mut w, &asset, &skinned, clip_name, time, args.method)?;
        } else {
            write_obj(&mut w, &asset, &skinned)?;
        }
        w.flush().map_err(|e| Error::io(path, e))?;
        Ok(())
    })
}

/// The JSON document, fields in the order they are written.
#[derive(serde::Serialize)]
struct JsonDoc<'a> {
    clip: Option<String>,
    time: Option<f32>,
    method: &'static str,
    meshes: Vec<JsonMesh<'a>>,
}

#[derive(serde::Serialize)]
struct JsonMesh<'a> {
    node: &'a str,
    mesh: usize,
    primitive: usize,
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
}

fn write_json(
    w: &mut impl Write,
    asset: &Asset,
    skinned: &[SkinnedOutput],
    clip: Option<String>,
    time: Option<f32>,
    method: Method,
) -> CmdResult {
    let xyz = |v: &[glam::Vec3]| v.iter().map(|p| p.to_array()).collect::<Vec<_>>();
    let meshes = skinned
        .iter()
        .map(|s| {
            let m = &asset.meshes[s.mesh];
            JsonMesh {
                node: &m.name,
                mesh: m.mesh,
                primitive: m.primitive,
                positions: xyz(&s.positions),
                normals: xyz(&s.normals),
            }
        })
        .collect();
    serde_json::to_writer(
        &mut *w,
        &JsonDoc {
            clip,
            time,
            method: method.name(),
            meshes,
        },
    )?;
    writeln!(w)?;
    Ok(())
}

/// One OBJ object per primitive.
fn write_obj(w: &mut impl Write, asset: &Asset, skinned: &[SkinnedOutput]) -> CmdResult {
    writeln!(w, "# rigkit skin: {}", asset.source)?;
    let names: Vec<String> = skinned
        .iter()
        .map(|s| {
            let m = &asset.meshes[s.mesh];
            format!(
                "{}_mesh{}_primitive{}",
                m.name.replace(char::is_whitespace, "_"),
                m.mesh,
                m.primitive
            )
        })
        .collect();
    let meshes: Vec<ObjMesh> = skinned
        .iter()
        .zip(&names)
        .map(|(s, name)| {
            (
                name.as_str(),
                s.positions.as_slice(),
                s.normals.as_slice(),
                asset.meshes[s.mesh].indices.as_slice(),
            )
        })
        .collect();
    rigkit::io::obj::write_to(w, &meshes)?;
    Ok(())
}
