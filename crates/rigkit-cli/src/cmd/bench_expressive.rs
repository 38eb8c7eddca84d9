//! `rigkit bench expressive`: one line-of-action solve (the procedural humanoid's spine onto a C
//! curve, front view, cone limits) timed single-threaded, in turns with the same problem solved
//! by scipy's least_squares (`--python PYTHON`, running `reference/line_of_action/scipy_anchor.py`;
//! the script times itself, so process start-up is not counted). Prints medians and the ratio.

use std::io::Write;
use std::process::{Command, Stdio};
use std::time::Instant;

use glam::{Affine3A, Vec2, Vec3};
use rigkit::expressive::line_of_action::{Curve, LineOfAction, View};
use rigkit::pose::local_to_model;

use super::CmdResult;

fn c_curve(start: Vec2, end: Vec2) -> Result<Curve, rigkit::Error> {
    let dir = end - start;
    let perp = Vec2::new(-dir.y, dir.x);
    let pts: Vec<Vec2> = (0..=48)
        .map(|i| {
            let a = i as f32 / 48.0;
            start + dir * a + perp * (0.25 * (std::f32::consts::PI * a).sin())
        })
        .collect();
    Curve::new(&pts)
}

/// Runs the table; `scipy` is a Python with scipy and numpy.
pub fn run(samples: usize, scipy: Option<&std::path::Path>) -> CmdResult {
    let body = rigkit::procedural::humanoid(Default::default())?;
    let s = &body.skeleton;
    let (root, end) = (s.resolve("hips")?, s.resolve("head")?);
    let mut solver = LineOfAction::with_cone_limits(s, root, end, 1.75, 0.5)?;
    let mut model = vec![Affine3A::IDENTITY; s.len()];
    local_to_model(s, s.rest_pose(), &mut model)?;
    let uv = |j: usize| View::Front.project(Vec3::from(model[j].translation));
    let curve = c_curve(uv(root), uv(end))?;
    let rest = s.rest_pose().to_vec();
    let mut pose = rest.clone();
    let fit = solver.solve(s, &mut pose, &curve, View::Front)?;
    let problem = serde_json::json!({
        "points": solver.joints().iter().map(|&j| Vec3::from(model[j].translation).to_array()).collect::<Vec<_>>(),
        "targets": solver.targets().iter().map(|t| t.to_array()).collect::<Vec<_>>(),
        "view": "front",
        "repeats": 30,
    });
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../reference/line_of_action/scipy_anchor.py");
    let mut ours = Vec::new();
    let mut theirs = Vec::new();
    let mut anchor_error = None;
    let rounds = 3;
    for _ in 0..rounds {
        for _ in 0..samples.max(1) {
            pose.copy_from_slice(&rest);
            let t0 = Instant::now();
            std::hint::black_box(solver.solve(s, &mut pose, &curve, View::Front)?);
            ours.push(t0.elapsed().as_secs_f64() * 1e6);
        }
        if let Some(py) = scipy {
            let mut child = Command::new(py)
                .arg(&script)
                .stdin(Stdio::piped())
                .stdout(Stdio::piped())
                .spawn()
                .map_err(|e| format!("{}: {e}", py.display()))?;
            child
                .stdin
                .take()
                .ok_or("no stdin")?
                .write_all(problem.to_string().as_bytes())?;
            let out = child.wait_with_output()?;
            if !out.status.success() {
                return Err(format!(
                    "{}: the scipy anchor failed (is scipy installed?)",
                    py.display()
                )
                .into());
            }
            let v: serde_json::Value = serde_json::from_slice(&out.stdout)?;
            theirs.push(v["median_us"].as_f64().unwrap_or(f64::NAN));
            anchor_error = v["mean_error"].as_f64();
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let m = median(&mut ours);
    // The same solve with each joint aimed at the curve point at its arc-length fraction (the
    // fit before the whole-line least squares, e522441's 10.9 us), and the head-to-foot line
    // with the hips aimed at the spine alone (no search): what each stage costs.
    let time = |solver: &mut LineOfAction, curve: &Curve, pose: &mut Vec<rigkit::Transform>| {
        let mut t = Vec::new();
        for _ in 0..rounds * samples.max(1) {
            pose.copy_from_slice(&rest);
            let t0 = Instant::now();
            std::hint::black_box(solver.solve(s, pose, curve, View::Front)?);
            t.push(t0.elapsed().as_secs_f64() * 1e6);
        }
        Ok::<_, rigkit::Error>(median(&mut t))
    };
    let mut joints_only = solver.clone();
    joints_only.whole_line = false;
    let joints_us = time(&mut joints_only, &curve, &mut pose)?;
    // The head-to-foot line through the hips (two branches), an S over the whole body.
    let (head, toe) = (s.resolve("head")?, s.resolve("toe.l")?);
    let mut body_line = LineOfAction::with_cone_limits(s, head, toe, 1.75, 0.5)?;
    let long = c_curve(uv(head), uv(toe))?;
    let mut whole = Vec::new();
    for _ in 0..rounds * samples.max(1) {
        pose.copy_from_slice(&rest);
        let t0 = Instant::now();
        std::hint::black_box(body_line.solve(s, &mut pose, &long, View::Front)?);
        whole.push(t0.elapsed().as_secs_f64() * 1e6);
    }
    let mut no_search = body_line.clone();
    no_search.search_hips = false;
    let no_search_us = time(&mut no_search, &long, &mut pose)?;
    println!(
        "line of action, humanoid head..toe.l through the hips ({} joints), C curve, front: {:.1} us/solve median of {} (single thread; target 2000 us); hips aimed at the spine only (no search): {no_search_us:.1} us",
        body_line.joints().len(),
        median(&mut whole),
        whole.len()
    );
    println!(
        "line of action, humanoid hips..head (5 joints), C curve, front: {m:.1} us/solve median of {} (single thread; target 2000 us), mean joint error {:.2e} m; joints on the curve only (no whole-line fit): {joints_us:.1} us",
        ours.len(),
        fit.mean_target_error
    );
    if !theirs.is_empty() {
        let a = median(&mut theirs);
        println!(
            "scipy least_squares, same problem (no limits): {a:.0} us/solve median of {rounds} runs of 30, mean joint error {:.2e} m; rigkit {:.0}x faster",
            anchor_error.unwrap_or(f64::NAN),
            a / m
        );
    } else {
        println!(
            "SKIP: scipy anchor not run (pass --python PYTHON, a Python with scipy and numpy)"
        );
    }
    Ok(())
}
