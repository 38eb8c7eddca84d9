//! `rigkit demo`: the main job on a character built by code. Builds the procedural humanoid,
//! computes its skin weights, plays a procedural walk, skins it with LBS and DQS, and writes the
//! posed meshes and two pictures: the walk, and LBS beside DQS on a forearm twisted 180°.

use std::path::PathBuf;

use glam::{Affine3A, Quat, Vec3};
use rigkit::anim::SamplingCache;
use rigkit::pose::local_to_model;
use rigkit::procedural::{humanoid, twisted_arm_pose, walk_cycle, Character, HumanoidDetail};
use rigkit::skin::{deform, palette, Method};
use rigkit::Transform;

use super::CmdResult;
use crate::render::{weight_colors, Canvas, View};

#[derive(clap::Args)]
pub struct Args {
    /// Folder for the meshes and pictures.
    #[arg(long, default_value = "out/demo")]
    out: PathBuf,
}

/// Skinned positions and normals of the character in a local pose.
fn skin(
    c: &Character,
    pose: &[Transform],
    method: Method,
) -> rigkit::Result<(Vec<Vec3>, Vec<Vec3>, Vec<Affine3A>)> {
    let mut model = vec![Affine3A::IDENTITY; c.skeleton.len()];
    local_to_model(&c.skeleton, pose, &mut model)?;
    let mut pal = vec![Affine3A::IDENTITY; c.skin.len()];
    palette(&c.skin, &model, &mut pal)?;
    let n = c.mesh.vertex_count();
    let (mut p, mut nrm) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
    deform(
        method,
        &pal,
        &c.mesh.influences,
        &c.mesh.positions,
        &c.mesh.normals,
        &mut p,
        &mut nrm,
    )?;
    Ok((p, nrm, model))
}

pub fn run(args: Args) -> CmdResult {
    std::fs::create_dir_all(&args.out)?;
    let c = humanoid(HumanoidDetail::default())?;
    let walk = walk_cycle(&c.skeleton, 1.0, 30.0, 1.2)?;
    println!(
        "character: {} joints, {} vertices, {} triangles, {} influences per vertex (distance-based weights)",
        c.skeleton.len(),
        c.mesh.vertex_count(),
        c.mesh.indices.len() / 3,
        c.mesh.influences.width()
    );
    println!(
        "walk: {:.2} s loop, {} channels",
        walk.duration(),
        walk.track_count()
    );
    let colors = weight_colors(
        c.mesh.influences.joints(),
        c.mesh.influences.weights(),
        c.mesh.influences.width(),
    );
    let mut written = Vec::new();

    // The walk: six frames across one cycle, LBS, side by side.
    let frames = 6;
    let (w, h) = (240 * frames, 420);
    let mut canvas = Canvas::new(w, h, [245, 245, 240]);
    let mut cache = SamplingCache::new(&walk);
    let mut pose = c.skeleton.rest_pose().to_vec();
    let view_rot = Quat::from_rotation_y(-1.1);
    for k in 0..frames {
        let t = walk.duration() * k as f32 / frames as f32;
        walk.sample(t, &mut cache, &mut pose)?;
        let (p, n, _) = skin(&c, &pose, Method::Linear)?;
        let centre_z = 1.2 * t;
        let lo = Vec3::new(-0.5, 0.0, centre_z - 0.5);
        let hi = Vec3::new(0.5, 1.75, centre_z + 0.5);
        let view = View::fit(view_rot, lo, hi, ((k * 240) as f32, 0.0, 240.0, h as f32));
        canvas.draw_mesh(&view, &p, &n, &colors, &c.mesh.indices);
        if k == 1 {
            let path = args.out.join("walk_lbs.obj");
            rigkit::io::obj::write(&path, &[("humanoid_walk", &p, &n, &c.mesh.indices)])?;
            written.push(path);
        }
    }
    let path = args.out.join("walk.png");
    canvas.save_png(&path)?;
    written.push(path);

    // The candy wrapper: left forearm twisted 180° about its axis, LBS left, DQS right.
    let twisted = twisted_arm_pose(&c.skeleton, std::f32::consts::PI);
    let (w, h) = (1000, 520);
    let mut canvas = Canvas::new(w, h, [245, 245, 240]);
    canvas.fill_rect(w / 2 - 1, 0, 2, h, [60, 60, 60]);
    for (i, (method, label)) in [(Method::Linear, "lbs"), (Method::DualQuat, "dqs")]
        .into_iter()
        .enumerate()
    {
        let (p, n, model) = skin(&c, &twisted, method)?;
        let ratio = c.elbow_ring_ratio(&p, &model);
        println!(
            "twisted forearm (180°), {label}: elbow ring keeps {:.1}% of its radius",
            100.0 * ratio
        );
        let lo = Vec3::new(0.28, 1.30, -0.15);
        let hi = Vec3::new(0.95, 1.60, 0.15);
        let view = View::fit(
            Quat::from_rotation_x(0.35),
            lo,
            hi,
            ((i * w / 2) as f32, 0.0, (w / 2) as f32, h as f32),
        );
        canvas.draw_mesh(&view, &p, &n, &colors, &c.mesh.indices);
        let name = if method == Method::Linear {
            "linear blend (LBS)"
        } else {
            "dual quaternion (DQS)"
        };
        canvas.text(
            (i * w / 2) as i32 + 12,
            10,
            18,
            &format!(
                "{name}: forearm twisted 180°, elbow ring keeps {:.0}% of its radius",
                100.0 * ratio
            ),
        );
        let path = args.out.join(format!("twisted_arm_{label}.obj"));
        rigkit::io::obj::write(&path, &[("humanoid_twisted_arm", &p, &n, &c.mesh.indices)])?;
        written.push(path);
    }
    let path = args.out.join("lbs_vs_dqs.png");
    canvas.save_png(&path)?;
    written.push(path);
    println!("lbs_vs_dqs.png: linear blend skinning (left) collapses the twisted elbow; dual quaternions (right) keep its volume");
    // The character as glTF, for the Blender reference of the heat weights.
    let path = args.out.join("humanoid.glb");
    rigkit::io::save(&path, &c.clone().into_asset("humanoid"), None, 1.0 / 30.0)?;
    written.push(path);
    let path = args.out.join("lbs_dqs_cor.png");
    super::demo_cor::cylinder_picture(&path)?;
    written.push(path);
    for p in &written {
        println!("wrote {}", p.display());
    }
    Ok(())
}
