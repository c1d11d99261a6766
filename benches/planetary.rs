//! Planetary sets against the pair (issue: a 4-planet set should cost no more than about
//! (DOFs × meshes) times the pair per simulated second). Runs, each into a statistics-only sink,
//! at the default tolerances (rtol 1e-8):
//!
//! * the paper pair (`cases/paper.toml`: 6 DOFs, 1 mesh);
//! * a 4-planet set driven on its sun (`cases/planetary-phasing.toml` at rtol 1e-8, atol 1e-12:
//!   21 DOFs, 8 meshes, rectangular waves, turning carrier);
//! * the motor → planetary → parallel stage → load train (`cases/planetary-train.toml`: 29 DOFs,
//!   9 meshes).
//!
//! Prints per case the best and median wall time of 20 runs, the simulated time, the cost per
//! simulated second, steps, right-hand-side calls and the cost per call, and the ratios to the
//! pair beside the DOFs × meshes bound.
//!
//!     cargo bench --bench planetary
mod common;

use geardyn::case::{Case, CaseFile};
use geardyn::simulation::Simulation;
use std::path::Path;

fn case(path: &str, sets: &[&str]) -> Case {
    let mut f = CaseFile::read(Path::new(path)).expect("case file");
    for s in sets {
        f.set(s).expect("valid --set");
    }
    f.resolve().expect("valid case")
}

struct Cost {
    name: &'static str,
    dofs: usize,
    meshes: usize,
    per_second: f64,
    per_rhs: f64,
}

fn measure(name: &'static str, case: &Case) -> Cost {
    let sim: Simulation = case.simulation().expect("runnable");
    let simulated = case.simulation.transient + case.simulation.duration;
    let (best, median, stats) = common::time_best_median(20, || {
        sim.run(&mut common::DteStats::default())
            .expect("the run succeeds")
            .statistics
    });
    let a = &sim.assembly;
    let cost = Cost {
        name,
        dofs: a.n_dof,
        meshes: a.n_meshes(),
        per_second: median / simulated,
        per_rhs: median / stats.rhs_evaluations as f64,
    };
    println!(
        "{name}: {} DOFs, {} meshes; wall best {:.3} ms, median {:.3} ms for {simulated} s simulated = {:.1} ms per simulated s; {} steps ({} rejected), {} RHS calls, {:.0} ns per call",
        cost.dofs,
        cost.meshes,
        1e3 * best,
        1e3 * median,
        1e3 * cost.per_second,
        stats.accepted_steps,
        stats.rejected_steps,
        stats.rhs_evaluations,
        1e9 * cost.per_rhs
    );
    cost
}

fn main() {
    let pair = measure(
        "pair (cases/paper.toml, Dormand–Prince)",
        &common::paper_case(&["simulation.method=dopri5"]),
    );
    let sets = [
        measure(
            "4-planet set (cases/planetary-phasing.toml, rtol 1e-8)",
            &case(
                "cases/planetary-phasing.toml",
                &["simulation.rtol=1e-8", "simulation.atol=1e-12"],
            ),
        ),
        measure(
            "train (cases/planetary-train.toml)",
            &case("cases/planetary-train.toml", &[]),
        ),
    ];
    for s in &sets {
        let bound = (s.dofs * s.meshes) as f64 / (pair.dofs * pair.meshes) as f64;
        println!(
            "ratio {}: {:.1}× the pair per simulated second, {:.1}× per RHS call; bound DOFs × meshes = {bound:.1}×",
            s.name,
            s.per_second / pair.per_second,
            s.per_rhs / pair.per_rhs
        );
    }
}
