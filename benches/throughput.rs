//! Sweep throughput: the paper pair at `POINTS` input speeds (default 64, 1000–6000 rpm), each a
//! full paper-case run (0.02 s + 0.08 s, default tolerances) into a statistics-only sink, in
//! parallel with rayon on 1 and on 2 threads. Prints points/s, the speed-up and the peak RSS
//! after sweeps of POINTS and 4·POINTS points (flat memory: no time histories are kept).
//! Also prints the paper-case wall time (best and median of 50 runs) and its solver statistics.
//!
//!     cargo bench --bench throughput [-- POINTS]
mod common;

use geardyn::simulation::Simulation;
use rayon::prelude::*;
use std::time::Instant;

fn sweep(points: usize) -> (f64, f64) {
    let speeds: Vec<f64> = (0..points)
        .map(|i| 1000.0 + 5000.0 * i as f64 / (points.max(2) - 1) as f64)
        .collect();
    let t0 = Instant::now();
    let p2p: f64 = speeds
        .par_iter()
        .map(|&rpm| {
            let set = format!("load.input_speed_rpm={rpm}");
            let case = common::paper_case(&[&set]);
            let mut sink = common::DteStats::default();
            Simulation::new(case.pair.as_ref().unwrap(), &case.simulation)
                .run(&mut sink)
                .unwrap();
            sink.max - sink.min
        })
        .sum();
    (t0.elapsed().as_secs_f64(), p2p)
}

/// CPU time of this process (user + system) [s], from /proc/self/stat.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat
        .rsplit(')')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    let ticks: f64 = fields.get(11..13).map_or(0.0, |f| {
        f.iter().map(|v| v.parse::<f64>().unwrap_or(0.0)).sum()
    });
    ticks / 100.0
}

fn main() {
    let points: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(64);

    let case = common::paper_case(&["simulation.method=dopri5"]);
    let sim = Simulation::new(case.pair.as_ref().unwrap(), &case.simulation);
    let (best, median, stats) = common::time_best_median(50, || {
        sim.run(&mut common::DteStats::default())
            .unwrap()
            .statistics
    });
    let steps = stats.accepted_steps + stats.rejected_steps;
    println!(
        "paper_case_wall_ms best {:.3} median {:.3}; accepted {} rejected {} ({:.2} %) rhs {}",
        1e3 * best,
        1e3 * median,
        stats.accepted_steps,
        stats.rejected_steps,
        100.0 * stats.rejected_steps as f64 / steps as f64,
        stats.rhs_evaluations
    );

    let mut rates = Vec::new();
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        // best of 3 sweeps
        let mut best = f64::INFINITY;
        let mut cpu_per_wall = 0.0;
        for _ in 0..3 {
            let c0 = cpu_seconds();
            let (wall, _) = pool.install(|| sweep(points));
            if wall < best {
                best = wall;
                cpu_per_wall = (cpu_seconds() - c0) / wall;
            }
        }
        let rate = points as f64 / best;
        rates.push(rate);
        println!(
            "sweep_threads {threads} points {points} wall_s {best:.3} cpu_per_wall {cpu_per_wall:.2} points_per_s {rate:.1}"
        );
    }
    println!("sweep_speedup_2_over_1 {:.2}", rates[1] / rates[0]);
    let rss_small = common::peak_rss_kb();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    pool.install(|| sweep(4 * points));
    let rss_large = common::peak_rss_kb();
    println!(
        "peak_rss_kb after {points}-point sweeps {rss_small}; after a {}-point sweep {rss_large}",
        4 * points
    );
}
