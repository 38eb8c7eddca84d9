//! `rigkit weights MODEL --method heat|distance --out REBOUND.glb`: recomputes the skin weights
//! of every skinned mesh (bone heat or bone distance), keeps everything else of the file, and
//! writes it as glTF; prints per mesh which path weighted how many vertices. `--pictures DIR`
//! writes a PNG per bone: its weight as colour on the rest mesh, front and back.

use std::path::{Path, PathBuf};

use glam::{Quat, Vec3};
use plotters::prelude::*;
use rigkit::io::Asset;
use rigkit::skin::Method;
use rigkit::Error;

use super::CmdResult;
use crate::render::{Canvas, View};

/// How the weights are computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum WeightMethod {
    /// Bone heat (Baran & Popović 2007), Blender's Automatic Weights, with fallbacks for parts
    /// no bone sees.
    Heat,
    /// Inverse distance to the bone segments (falloff 8).
    Distance,
}

#[derive(clap::Args)]
pub struct Args {
    /// A .gltf, .glb or .dae file with at least one skinned mesh.
    model: PathBuf,
    #[arg(long, value_enum, default_value_t = WeightMethod::Heat)]
    method: WeightMethod,
    /// Influences kept per vertex (any number ≥ 1).
    #[arg(long, default_value_t = 4)]
    max_influences: usize,
    /// Output .glb or .gltf.
    #[arg(long)]
    out: PathBuf,
    /// Folder for one PNG per bone (weights on the rest mesh, front and back).
    #[arg(long)]
    pictures: Option<PathBuf>,
}

pub fn run(args: Args) -> CmdResult {
    let ext = args
        .out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("glb" | "gltf")) {
        return Err(Error::invalid(
            format!("--out {}", args.out.display()),
            "expected a .glb or .gltf file name",
        )
        .into());
    }
    if args.max_influences == 0 {
        return Err(Error::invalid("--max-influences", "must be at least 1").into());
    }
    let mut asset = super::load(&args.model, None)?;
    let method = match args.method {
        WeightMethod::Heat => rigkit::convert::WeightMethod::Heat,
        WeightMethod::Distance => rigkit::convert::WeightMethod::Distance,
    };
    let report = rigkit::convert::reweight(&mut asset, method, args.max_influences)?;
    for line in &report {
        println!("{line}");
    }
    rigkit::convert::save(&args.out, &asset, None, 1.0 / 30.0)?;
    println!(
        "wrote {} ({} skinned meshes rebound)",
        args.out.display(),
        report.len()
    );
    if let Some(dir) = &args.pictures {
        let written = bone_pictures(&asset, dir)?;
        println!("wrote {written} pictures in {}", dir.display());
    }
    Ok(())
}

/// Blue (0) → cyan → green → yellow → red (1), as Blender's weight paint.
fn heat_colour(w: f32) -> Vec3 {
    let w = w.clamp(0.0, 1.0);
    let stops = [
        Vec3::new(0.05, 0.1, 0.6),
        Vec3::new(0.0, 0.7, 0.9),
        Vec3::new(0.1, 0.85, 0.2),
        Vec3::new(0.95, 0.9, 0.1),
        Vec3::new(0.9, 0.1, 0.05),
    ];
    let x = w * 4.0;
    let i = (x.floor() as usize).min(3);
    stops[i].lerp(stops[i + 1], x - i as f32)
}

/// One PNG per bone of every skin: each skinned mesh at rest, coloured by that bone's weight,
/// from the front (+Z towards the viewer) and from the back.
fn bone_pictures(asset: &Asset, dir: &Path) -> Result<usize, Box<dyn std::error::Error>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    crate::plot::register_font()?;
    let rest = asset.skin_meshes(asset.skeleton.rest_pose(), Method::Linear)?;
    let (lo, hi) = rest.iter().flat_map(|s| s.positions.iter()).fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(l, h), &p| (l.min(p), h.max(p)),
    );
    let mut written = 0;
    for (s, skin) in asset.skins.iter().enumerate() {
        for (entry, &joint) in skin.joints.iter().enumerate() {
            let (w, h) = (800, 560);
            let mut canvas = Canvas::new(w, h, [245, 245, 240]);
            canvas.fill_rect(w / 2 - 1, 40, 2, h - 40, [60, 60, 60]);
            let mut max_w = 0.0f32;
            for out in &rest {
                let mesh = &asset.meshes[out.mesh];
                if mesh.skin != Some(s) {
                    continue;
                }
                let inf = &mesh.influences;
                let k = inf.width();
                let colours: Vec<Vec3> = (0..mesh.positions.len())
                    .map(|v| {
                        let wv: f32 = (0..k)
                            .filter(|&i| inf.joints()[v * k + i] as usize == entry)
                            .map(|i| inf.weights()[v * k + i])
                            .sum();
                        max_w = max_w.max(wv);
                        heat_colour(wv)
                    })
                    .collect();
                for (panel, turn) in [0.0, std::f32::consts::PI].into_iter().enumerate() {
                    let view = View::fit(
                        Quat::from_rotation_y(turn),
                        lo,
                        hi,
                        (
                            (panel * w / 2) as f32,
                            40.0,
                            (w / 2) as f32,
                            (h - 40) as f32,
                        ),
                    );
                    canvas.draw_mesh(&view, &out.positions, &out.normals, &colours, &mesh.indices);
                }
            }
            let name = asset.skeleton.name(joint as usize).to_string();
            let path = dir.join(format!("skin{s}_{entry:02}_{}.png", file_safe(&name)));
            let title = format!(
                "skin {s} bone {entry} '{name}': weight (blue 0, red 1; max {max_w:.2}), front | back"
            );
            save_with_title(&mut canvas, &title, &path)?;
            written += 1;
        }
    }
    Ok(written)
}

fn file_safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Writes the canvas with a title line drawn by plotters.
fn save_with_title(canvas: &mut Canvas, title: &str, path: &Path) -> CmdResult {
    let (width, height) = canvas.size();
    {
        let root =
            BitMapBackend::with_buffer(canvas.rgb_bytes_mut(), (width as u32, height as u32))
                .into_drawing_area();
        let size = crate::plot::fit_size(title, 18, width as u32 - 20);
        root.draw_text(
            title,
            &("sans-serif", size).into_font().color(&BLACK),
            (10, 12),
        )?;
        root.present()?;
    }
    canvas.save_png(path).map_err(|e| Error::io(path, e))?;
    Ok(())
}
