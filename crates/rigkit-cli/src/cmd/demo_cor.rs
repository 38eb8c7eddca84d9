//! The demo's `lbs_dqs_cor.png`: the seed's cylinder bent 90° at its first joint and twisted 180°
//! at its second, skinned three ways side by side — LBS collapses the twist (candy wrapper), DQS
//! bulges the bend, centre-of-rotation skinning does neither.

use std::path::Path;

use glam::{Affine3A, Quat, Vec3};
use plotters::prelude::*;
use rigkit::pose::local_to_model;
use rigkit::procedural::Cylinder;
use rigkit::skin::cor::{centres, deform_cor};
use rigkit::skin::{palette, Method, SkinningJob};

use super::CmdResult;
use crate::render::{weight_colors, Canvas, View};

pub fn cylinder_picture(path: &Path) -> CmdResult {
    let c = Cylinder::DEMO;
    let asset = c.asset()?;
    let mesh = &asset.meshes[0];
    let pose = c.demo_pose()?;
    let mut world = vec![Affine3A::IDENTITY; c.bones];
    local_to_model(&asset.skeleton, &pose, &mut world)?;
    let mut pal = vec![Affine3A::IDENTITY; c.bones];
    palette(&asset.skins[0], &world, &mut pal)?;
    let cs = centres(&mesh.positions, &mesh.indices, &mesh.influences)?;
    let colors = weight_colors(
        mesh.influences.joints(),
        mesh.influences.weights(),
        mesh.influences.width(),
    );
    let (w, h) = (1500usize, 560usize);
    let mut canvas = Canvas::new(w, h, [245, 245, 240]);
    let n = mesh.positions.len();
    let mut titles = Vec::new();
    for (i, method) in [Method::Linear, Method::DualQuat, Method::Cor]
        .into_iter()
        .enumerate()
    {
        let (mut p, mut nm) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
        if method == Method::Cor {
            deform_cor(
                1,
                &pal,
                &mesh.influences,
                &cs,
                &mesh.positions,
                &mesh.normals,
                &mut p,
                &mut nm,
            )?;
        } else {
            SkinningJob {
                threads: 1,
                method,
                palette: &pal,
                influences: &mesh.influences,
                positions: &mesh.positions,
                normals: &mesh.normals,
                out_positions: &mut p,
                out_normals: &mut nm,
            }
            .run()?;
        }
        // Twisted ring: mean distance from the last bone's axis, over the radius.
        let j = c.bones - 1;
        let ring = c.ring(c.ring_at_joint(j).unwrap_or(0));
        let centre = Vec3::from(world[j].translation);
        let axis = world[j - 1].transform_vector3(Vec3::Y).normalize();
        let kept = p[ring.clone()]
            .iter()
            .map(|&q| (q - centre).reject_from_normalized(axis).length())
            .sum::<f32>()
            / ring.len() as f32
            / c.radius;
        titles.push(format!(
            "{}: twisted ring keeps {:.0}% of its radius",
            method.name().to_uppercase(),
            kept * 100.0
        ));
        let (lo, hi) = p.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(l, u), &q| (l.min(q), u.max(q)),
        );
        let view = View::fit(
            Quat::from_rotation_x(0.3),
            lo,
            hi,
            ((i * w / 3) as f32, 40.0, (w / 3) as f32, (h - 40) as f32),
        );
        canvas.draw_mesh(&view, &p, &nm, &colors, &mesh.indices);
        if i > 0 {
            canvas.fill_rect(i * w / 3 - 1, 0, 2, h, [60, 60, 60]);
        }
    }
    crate::plot::register_font()?;
    {
        let root = BitMapBackend::with_buffer(canvas.rgb_bytes_mut(), (w as u32, h as u32))
            .into_drawing_area();
        for (i, t) in titles.iter().enumerate() {
            let size = crate::plot::fit_size(t, 18, (w / 3) as u32 - 24);
            root.draw_text(
                t,
                &("sans-serif", size).into_font().color(&BLACK),
                ((i * w / 3 + 12) as i32, 12),
            )?;
        }
        root.present()?;
    }
    canvas.save_png(path)?;
    for t in &titles {
        println!("cylinder bent 90° and twisted 180°, {t}");
    }
    Ok(())
}
