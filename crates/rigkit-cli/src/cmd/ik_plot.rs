//! `rigkit ik-plot --out ik.png`: the solvers' error per iteration on the 8-hinge reference chain
//! (median over seeded random reachable targets), on a log scale.

use std::path::PathBuf;

use plotters::prelude::*;
use rigkit::ik::{self, reference, Settings, Solver, Target};

use super::CmdResult;

#[derive(clap::Args)]
pub struct Args {
    /// Number of random reachable targets.
    #[arg(long, default_value_t = 100)]
    targets: usize,
    #[arg(long, default_value_t = 100)]
    iterations: u32,
    /// Output PNG.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: Args) -> CmdResult {
    super::check_extension(&args.out, &["png"])?;
    if args.targets == 0 || args.iterations == 0 {
        return Err("--targets and --iterations must be at least 1".into());
    }
    let (skeleton, mut chain) = reference::hinge_chain()?;
    let (_, targets) = reference::hinge_targets(args.targets, 1)?;
    let settings = Settings {
        max_iterations: args.iterations,
        tolerance: 1e-7,
        ..Settings::default()
    };
    let solvers = [
        Solver::Ccd,
        Solver::Fabrik,
        Solver::JacobianTranspose,
        Solver::PseudoInverse,
        Solver::Dls,
        Solver::Sdls,
    ];
    let mut curves = Vec::new();
    for solver in solvers {
        // errors[k][t]: error of target t after k iterations (the last value held once converged).
        let n = args.iterations as usize + 1;
        let mut errors = vec![Vec::with_capacity(targets.len()); n];
        for &t in &targets {
            let mut pose = skeleton.rest_pose().to_vec();
            let mut trace = Vec::with_capacity(n);
            ik::solve_traced(
                &mut chain,
                &skeleton,
                &mut pose,
                &Target::position(t),
                solver,
                &settings,
                &mut trace,
            )?;
            for (k, e) in errors.iter_mut().enumerate() {
                e.push(*trace.get(k).or(trace.last()).unwrap_or(&0.0));
            }
        }
        let median: Vec<(u32, f32)> = errors
            .iter_mut()
            .enumerate()
            .map(|(k, e)| {
                e.sort_by(f32::total_cmp);
                (k as u32, e[e.len() / 2])
            })
            .collect();
        // The real figure: the plot's log axis stops at 1e-7, the summary does not.
        let last = median[n - 1].1;
        let figure = if last == 0.0 {
            "0 (exact)".to_string()
        } else {
            format!("{last:.2e} m")
        };
        println!(
            "{:>5}: median error after {} iterations {figure}",
            solver.name(),
            args.iterations,
        );
        // Drawn on the log axis at its floor when smaller.
        let drawn = median
            .iter()
            .map(|&(k, e)| (k, e.max(FLOOR)))
            .collect::<Vec<_>>();
        curves.push((solver, drawn));
    }
    crate::plot::register_font()?;
    super::write_atomic(&args.out, |path| draw(path, &args, targets.len(), &curves))?;
    println!("wrote {}", args.out.display());
    Ok(())
}

/// Bottom of the log axis: smaller errors are drawn there (the caption says so).
const FLOOR: f32 = 1e-7;

fn draw(
    path: &std::path::Path,
    args: &Args,
    targets: usize,
    curves: &[(Solver, Vec<(u32, f32)>)],
) -> CmdResult {
    let root = BitMapBackend::new(path, (1000, 650)).into_drawing_area();
    root.fill(&WHITE)?;
    let caption = format!(
        "IK error per iteration, 8-hinge chain (2 m), median of {targets} targets (below 1e-7 m drawn at 1e-7)"
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(
            &caption,
            ("sans-serif", crate::plot::fit_size(&caption, 22, 980)),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0u32..args.iterations, (FLOOR..3.0f32).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("iteration")
        .y_desc("distance to target (m)")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()?;
    for (i, (solver, median)) in curves.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba().stroke_width(2);
        chart
            .draw_series(LineSeries::new(median.iter().copied(), color))?
            .label(solver.name())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
    }
    let mm = BLACK.stroke_width(1);
    chart
        .draw_series(LineSeries::new(
            (0..=args.iterations).map(|k| (k, 1e-3)),
            mm,
        ))?
        .label("1 mm")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], mm));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
