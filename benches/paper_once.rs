//! Runs the paper case `N` times (argument, default 1) with a statistics-only sink and prints the
//! solver statistics: the target for `valgrind --tool=callgrind` (instruction counts are
//! repeatable on a loaded machine, wall times are not). Arguments with `=` are `--set`s:
//! `simulation.method=dopri5` measures the Dormand–Prince path (`cases/paper.toml` says
//! `"auto"`, which is the exact method for this concentric pair).
//!
//!     cargo bench --bench paper_once --no-run; valgrind --tool=callgrind target/release/deps/paper_once-* 1
//!     valgrind --tool=callgrind target/release/deps/paper_once-* 1 simulation.method=dopri5
mod common;

use geardyn::simulation::Simulation;

fn main() {
    let n: usize = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-') && !a.contains('='))
        .and_then(|a| a.parse().ok())
        .unwrap_or(1);
    let sets: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a.contains('='))
        .collect();
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    let case = common::paper_case(&sets);
    let sim = Simulation::new(case.pair.as_ref().unwrap(), &case.simulation);
    let mut stats = None;
    let mut sink = common::DteStats::default();
    for _ in 0..n {
        sink = common::DteStats::default();
        stats = Some(sim.run(&mut sink).expect("paper case runs").statistics);
    }
    let s = stats.unwrap();
    println!(
        "paper case x{n}: accepted {} rejected {} rhs {} switches {} events {}; dte min {:.12e} max {:.12e}",
        s.accepted_steps, s.rejected_steps, s.rhs_evaluations, s.switches_landed, s.events_located,
        sink.min, sink.max
    );
}
