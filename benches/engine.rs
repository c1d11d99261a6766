//! The per-step limit (criterion): the right-hand side alone, one Dormand–Prince step, and the
//! full paper case.
//!
//! * `rhs/paper` — the assembled drivetrain's `derivatives_into` at a state of the paper case (ns per call;
//!   independent calls, so this is the throughput of the RHS);
//! * `rhs/paper_dependent` — the same, each call's input depending on the previous output (as
//!   the stages of a step do): the latency-bound cost one stage actually pays;
//! * `step/dp5_fixed_1000` — 1000 fixed steps of DP5 (6 RHS calls each, dense output, guard
//!   bound) inside one double-tooth segment; divide by 1000 for one step, by 6000 per stage;
//! * `step/rk4_fixed_1000` — the same with RK4 (4 RHS calls per step);
//! * `run/paper_default` — the whole paper case with Dormand–Prince (0.02 s + 0.08 s, rtol 1e-8, atol 1e-12), with a
//!   statistics-only sink;
//! * `run/paper_exact` — the same case with the exact method (what `cases/paper.toml`'s `auto`
//!   takes for this concentric pair);
//! * `run/two_stage_default` — the whole `cases/two-stage.toml` (motor rotor, three shafts, two
//!   lateral meshes, a load: 29 states with the PI integral; 0.05 s + 0.1 s), the same sink. `bench/run` divides both
//!   by their simulated time to compare the cost per simulated second.
//!
//!     cargo bench --features bench --bench engine
mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use geardyn::integrator::{self, Event, Method, Observer, Options, Statistics};
use geardyn::simulation::Simulation;
use std::hint::black_box;

struct NoSamples;
impl<M> Observer<12, M> for NoSamples {
    fn next_sample_time(&self) -> f64 {
        f64::INFINITY
    }
    fn sample(&mut self, _t: f64, _y: &[f64; 12], _m: &M) {}
    fn event(&mut self, _e: &Event<12>, _b: &M, _a: &M) {}
}

fn benches(c: &mut Criterion) {
    // Dormand–Prince (cases/paper.toml's "auto" is the exact method for this pair: `run/paper_exact`).
    let case = common::paper_case(&["simulation.method=dopri5"]);
    let sim = Simulation::new(case.pair.as_ref().unwrap(), &case.simulation);
    let start: [f64; 12] = sim
        .default_start()
        .expect("static state")
        .state
        .try_into()
        .expect("the pair has 12 states");
    let eq = &sim.assembly;
    let mode = eq.modes_at(0.0, &start);
    let mut dy = [0.0; 12];

    c.bench_function("rhs/paper", |b| {
        let mut y = start;
        b.iter(|| {
            y[8] = black_box(y[8]);
            eq.derivatives_into(black_box(1e-5), &y, &mode, &mut dy);
            black_box(dy[8])
        })
    });

    // The same call with its input depending on the previous output (as in the stages of a
    // step, which run one after another): latency- rather than throughput-bound.
    c.bench_function("rhs/paper_dependent", |b| {
        let y0 = start;
        let mut y = y0;
        b.iter(|| {
            eq.derivatives_into(black_box(1e-5), &y, &mode, &mut dy);
            for i in 0..12 {
                y[i] = y0[i] + 0.0 * dy[i];
            }
            black_box(dy[8])
        })
    });

    // 1000 steps well inside the first (double-tooth) segment: 0.5·(ε−1)·T_m long.
    let tm = case.pair.as_ref().unwrap().mesh_period();
    let span = 0.5 * 0.6676 * tm;
    for (name, method) in [
        (
            "step/dp5_fixed_1000",
            Method::Dopri5Fixed { h: span / 1000.0 },
        ),
        ("step/rk4_fixed_1000", Method::Rk4 { h: span / 1000.0 }),
    ] {
        let options = Options {
            method,
            max_steps: 10_000,
            first_step: None,
            max_step: f64::INFINITY,
        };
        c.bench_function(name, |b| {
            b.iter(|| {
                let mut stats = Statistics::default();
                let end = integrator::integrate(
                    eq,
                    &options,
                    0.0,
                    start,
                    mode,
                    span,
                    &mut NoSamples,
                    &mut stats,
                )
                .unwrap();
                black_box(end.state[0])
            })
        });
    }

    let mut g = c.benchmark_group("run");
    g.sample_size(30);
    g.bench_function("paper_default", |b| {
        b.iter(|| {
            let mut sink = common::DteStats::default();
            black_box(sim.run(&mut sink).unwrap().statistics.accepted_steps)
        })
    });
    let exact = common::paper_case(&["simulation.method=exact"]);
    let exact = Simulation::new(exact.pair.as_ref().unwrap(), &exact.simulation);
    g.bench_function("paper_exact", |b| {
        b.iter(|| {
            let mut sink = common::DteStats::default();
            black_box(exact.run(&mut sink).unwrap().statistics.accepted_steps)
        })
    });
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/two-stage.toml");
    let two = geardyn::case::CaseFile::read(&path)
        .and_then(|f| f.resolve())
        .expect("cases/two-stage.toml resolves");
    let two = two.simulation().expect("the two-stage case assembles");
    g.bench_function("two_stage_default", |b| {
        b.iter(|| {
            let mut sink = common::DteStats::default();
            black_box(two.run(&mut sink).unwrap().statistics.accepted_steps)
        })
    });
    g.finish();
}

criterion_group!(engine, benches);
criterion_main!(engine);
