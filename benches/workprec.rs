//! Work–precision of the paper case: for each solver and tolerance, the largest DTE error over the
//! kept window (9200 samples of the output grid) against a tight-tolerance reference, and the
//! wall time (best of N runs; N grows until ~0.3 s have been spent, at least 3).
//!
//!     cargo bench --bench workprec -- --reference REF.csv [--scipy DIR] [--out DIR]
//!
//! `REF.csv` is `t,dte` on the output grid (`bench/scipy_baseline.py --reference --out REF.csv`).
//! `DIR` (optional) holds SciPy runs `scipy_<METHOD>_<rtol>.csv` + `.json` (from
//! `scipy_baseline.py --method M --rtol R --repeat 3 --json --out ...`); their errors are measured
//! here against the same reference. Writes `OUT/workprec.csv`, `OUT/workprec.md` and the plot
//! `OUT/workprec.{png,svg}`; prints the table and the speed ratio at equal error 1e-9 m.
mod common;

use common::{max_abs_diff, paper_case, read_t_dte, time_best_median, DteTrace};
use geardyn::output::plot::{Figure, Legend, Series, Style};
use geardyn::simulation::Simulation;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Error level of the headline comparison [m].
const TARGET_ERROR: f64 = 1e-9;

#[derive(Debug, Clone)]
struct Point {
    solver: String,
    setting: String,
    error: f64,
    wall: f64,
    work: u64,
}

fn arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
}

fn timed_geardyn(sets: &[String], reference: &[f64]) -> (f64, f64, u64) {
    let sets: Vec<&str> = sets.iter().map(|s| s.as_str()).collect();
    let case = paper_case(&sets);
    let sim = Simulation::new(case.pair.as_ref().unwrap(), &case.simulation);
    let mut trace = DteTrace::default();
    let end = sim.run(&mut trace).expect("paper case runs");
    let error = max_abs_diff(&trace.0, reference);
    // Repeat until ~0.3 s of runs, at least 3, at most 200.
    let (one, _, _) = time_best_median(1, || sim.run(&mut common::DteStats::default()).unwrap());
    let reps = ((0.3 / one) as usize).clamp(3, 200);
    let (best, _, _) =
        time_best_median(reps, || sim.run(&mut common::DteStats::default()).unwrap());
    (error, best, end.statistics.rhs_evaluations)
}

/// log-log interpolation of wall time at `error` along a solver's curve (points sorted by error).
fn wall_at_error(points: &[&Point], error: f64) -> Option<f64> {
    let mut p: Vec<&&Point> = points.iter().filter(|p| p.error > 0.0).collect();
    p.sort_by(|a, b| a.error.partial_cmp(&b.error).unwrap());
    for w in p.windows(2) {
        let (a, b) = (w[0], w[1]);
        if a.error <= error && error <= b.error {
            let s = (error.ln() - a.error.ln()) / (b.error.ln() - a.error.ln());
            return Some((a.wall.ln() + s * (b.wall.ln() - a.wall.ln())).exp());
        }
    }
    None
}

fn main() {
    let reference_path = arg("--reference").expect("--reference REF.csv is required");
    let out = PathBuf::from(arg("--out").unwrap_or_else(|| "bench/results".into()));
    std::fs::create_dir_all(&out).unwrap();
    let (t_ref, d_ref) = read_t_dte(&reference_path);
    let case = paper_case(&[]);
    let sim = Simulation::new(case.pair.as_ref().unwrap(), &case.simulation);
    let grid = sim.grid(0.0);
    assert_eq!(
        grid.count,
        t_ref.len(),
        "reference has a different output grid"
    );
    let dt = (0..grid.count)
        .map(|k| (grid.time(k) - t_ref[k]).abs())
        .fold(0.0, f64::max);
    assert!(dt < 1e-12, "reference grid times differ by {dt:e} s");

    let mut points = Vec::new();
    for rtol in [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11] {
        let sets = vec![
            "simulation.method=dopri5".to_string(),
            format!("simulation.rtol={rtol:e}"),
            format!("simulation.atol={:e}", 1e-4 * rtol),
        ];
        let (error, wall, work) = timed_geardyn(&sets, &d_ref);
        points.push(Point {
            solver: "geardyn DP5".into(),
            setting: format!("rtol {rtol:.0e}"),
            error,
            wall,
            work,
        });
    }
    for n in [25u32, 35, 50, 70, 100, 140, 200, 400] {
        let sets = vec![
            "simulation.method=\"rk4\"".to_string(),
            format!("simulation.rk4_steps_per_mesh_period={n}"),
        ];
        let (error, wall, work) = timed_geardyn(&sets, &d_ref);
        points.push(Point {
            solver: "geardyn RK4".into(),
            setting: format!("{n} steps/T_m"),
            error,
            wall,
            work,
        });
    }
    // The exact method (cases/paper.toml's "auto" at ρ = 0): one point, no tolerance.
    let (error, wall, work) = timed_geardyn(&["simulation.method=exact".to_string()], &d_ref);
    points.push(Point {
        solver: "geardyn exact".into(),
        setting: "matrix exponential".into(),
        error,
        wall,
        work,
    });
    if let Some(dir) = arg("--scipy") {
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .collect();
        files.sort();
        for json in files {
            let info: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
            let csv = json.with_extension("csv");
            let (_, d) = read_t_dte(csv.to_str().unwrap());
            points.push(Point {
                solver: format!("SciPy {}", info["method"].as_str().unwrap()),
                setting: format!("rtol {:.0e}", info["rtol"].as_f64().unwrap()),
                error: max_abs_diff(&d, &d_ref),
                wall: info["wall_s"].as_f64().unwrap(),
                work: info["nfev"].as_u64().unwrap(),
            });
        }
    }
    points.sort_by(|a, b| {
        a.solver
            .cmp(&b.solver)
            .then(b.error.partial_cmp(&a.error).unwrap())
    });

    let mut csv = String::from("solver,setting,max_dte_error_m,wall_s,rhs_evaluations\n");
    let mut md = String::from(
        "| solver | setting | max DTE error [m] | wall [ms] | RHS calls |\n|---|---|---|---|---|\n",
    );
    for p in &points {
        writeln!(
            csv,
            "{},{},{:e},{:e},{}",
            p.solver, p.setting, p.error, p.wall, p.work
        )
        .unwrap();
        writeln!(
            md,
            "| {} | {} | {:.2e} | {:.3} | {} |",
            p.solver,
            p.setting,
            p.error,
            1e3 * p.wall,
            p.work
        )
        .unwrap();
    }
    let mut solvers: Vec<String> = points.iter().map(|p| p.solver.clone()).collect();
    solvers.dedup();
    writeln!(
        md,
        "\nWall time at equal max DTE error {TARGET_ERROR:.0e} m (log-log interpolation):\n"
    )
    .unwrap();
    writeln!(md, "| solver | wall at 1e-9 m [ms] |\n|---|---|").unwrap();
    let mut at = Vec::new();
    for s in &solvers {
        let pts: Vec<&Point> = points.iter().filter(|p| &p.solver == s).collect();
        let w = wall_at_error(&pts, TARGET_ERROR);
        at.push((s.clone(), w));
        match w {
            Some(w) => writeln!(md, "| {s} | {:.3} |", 1e3 * w).unwrap(),
            None => writeln!(md, "| {s} | (1e-9 m not bracketed) |").unwrap(),
        }
    }
    let find = |name: &str| at.iter().find(|(s, _)| s == name).and_then(|(_, w)| *w);
    if let Some(g) = find("geardyn DP5") {
        for other in ["SciPy DOP853", "SciPy RK45", "geardyn RK4"] {
            if let Some(o) = find(other) {
                writeln!(
                    md,
                    "\nSpeed ratio at 1e-9 m, {other} / geardyn DP5: **{:.1}×**",
                    o / g
                )
                .unwrap();
            }
        }
    }
    std::fs::write(out.join("workprec.csv"), &csv).unwrap();
    std::fs::write(out.join("workprec.md"), &md).unwrap();
    print!("{md}");

    let mut fig = Figure::new(
        "Work–precision, paper case (0.02 s transient + 0.08 s kept)",
        "log10 wall time [s]",
        "max |DTE − reference| over the kept window [m]",
    )
    .with_log_y(true)
    .with_legend(Legend::Auto);
    for (i, s) in solvers.iter().enumerate() {
        let pts: Vec<&Point> = points
            .iter()
            .filter(|p| &p.solver == s && p.error > 0.0)
            .collect();
        let x: Vec<f64> = pts.iter().map(|p| p.wall.log10()).collect();
        let y: Vec<f64> = pts.iter().map(|p| p.error.max(1e-16)).collect();
        fig = fig.with_series(Series::new(s.clone(), x, y, Style::LineMarkers).color(i));
    }
    let xs: Vec<f64> = points.iter().map(|p| p.wall.log10()).collect();
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    fig = fig.with_series(
        Series::line("1e-9 m", vec![lo, hi], vec![TARGET_ERROR, TARGET_ERROR]).color(7),
    );
    match fig.save(&out.join("workprec")) {
        Ok(paths) => eprintln!("plot: {}", paths[0].display()),
        Err(e) => eprintln!("plot failed: {e}"),
    }
}
