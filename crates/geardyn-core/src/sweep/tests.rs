//! Sweep tests: jump hysteresis, the linear transfer function, shard + merge, kill + resume, and
//! the streamed impact regime against the classifier on the recorded run.

use super::steady::{PeriodTest, Section, SteadySink};
use super::*;
use crate::analysis::{contact_statistics, ImpactRegime};
use crate::case::CaseFile;
use crate::simulation::{Recorder, SampleSink};
use nalgebra::{Complex, Matrix6, Vector6};

pub(super) fn case(sets: &[&str]) -> CaseFile {
    let mut f = CaseFile::paper();
    for s in sets {
        f.set(s).unwrap();
    }
    f
}

fn speed_sweep(from: f64, to: f64, steps: usize, directions: Vec<Direction>) -> SweepSpec {
    SweepSpec {
        axis: Axis {
            key: "load.input_speed_rpm".into(),
            from,
            to,
            steps,
            log: false,
            list: None,
        },
        axis2: None,
        directions,
        mesh_periods: Some(60),
        transient_periods: Some(100),
        period_test: PeriodTest::default(),
    }
}

pub(super) fn run_to(
    spec: &SweepSpec,
    base: &CaseFile,
    dir: &Path,
    options: RunOptions,
) -> Outcome {
    run(spec, base, dir, &options, &|_| {}).unwrap()
}

fn column(dir: &Path, direction: &str, name: &str) -> Vec<(f64, f64)> {
    let t = read_table(&dir.join("points.csv")).unwrap();
    let x = t.numbers("load.input_speed_rpm");
    let y = t.numbers(name);
    let d = t.texts("direction");
    let mut v: Vec<(f64, f64)> = (0..x.len())
        .filter(|&k| d[k] == direction)
        .map(|k| (x[k], y[k]))
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
}

#[test]
fn up_and_down_sweeps_through_the_primary_mesh_resonance_show_jump_hysteresis() {
    // Light load: static deflection 8.8 µm ≪ b0 = 50 µm; no eccentricity; paper stiffness ratio.
    // The linear mesh mode is at 10.6 kHz = 27 700 rpm; the backlash softens it, so the
    // separated branch bends down to ~21 500 rpm where the contact branch still exists.
    let dir = tempfile::tempdir().unwrap();
    let spec = speed_sweep(18000.0, 28000.0, 11, vec![Direction::Up, Direction::Down]);
    let out = run_to(&spec, &case(&[]), dir.path(), RunOptions::default());
    assert_eq!((out.points, out.failed, out.complete), (22, 0, true));
    let up = column(dir.path(), "up", "dte_p2p");
    let down = column(dir.path(), "down", "dte_p2p");
    let rel = |k: usize| (up[k].1 - down[k].1).abs() / up[k].1.max(down[k].1);
    let band: Vec<f64> = (0..11).filter(|&k| rel(k) > 0.5).map(|k| up[k].0).collect();
    assert!(!band.is_empty(), "no hysteresis: up {up:?} down {down:?}");
    assert!(
        band.iter().all(|&s| (21000.0..=24000.0).contains(&s)),
        "band {band:?}"
    );
    for k in [0, 1, 2, 8, 9, 10] {
        assert!(
            rel(k) < 1e-3,
            "branches differ at {} rpm: {} vs {}",
            up[k].0,
            up[k].1,
            down[k].1
        );
    }
    // In the band the down sweep stays on the separating branch, the up sweep in contact.
    let t = read_table(&dir.path().join("points.csv")).unwrap();
    let regimes = t.texts("regime");
    let x = t.numbers("load.input_speed_rpm");
    let dirs = t.texts("direction");
    for k in 0..x.len() {
        if band.contains(&x[k]) {
            let want = if dirs[k] == "up" {
                "no_impact"
            } else {
                "single_sided"
            };
            assert_eq!(regimes[k], want, "{} rpm {}", x[k], dirs[k]);
        }
    }
}

/// Mass and stiffness matrices of the linearised pair and the mesh gradient g, assembled by hand
/// here (independently of the drivetrain assembly): M = diag(m1, m1, I1, m2, m2, I2),
/// K = K_bearings + k̄·g·gᵀ, g = ∂δ/∂q = (sin α, cos α, R1, −sin α, −cos α, −R2).
fn linear_matrices(pair: &crate::dynamics::GearPair) -> (Matrix6<f64>, Matrix6<f64>, Vector6<f64>) {
    let (s, c) = pair.line_of_action_angle().sin_cos();
    let (r1, r2) = (pair.pinion.base_radius, pair.gear.base_radius);
    let mass = Matrix6::from_diagonal(&Vector6::new(
        pair.pinion.mass,
        pair.pinion.mass,
        pair.pinion.inertia,
        pair.gear.mass,
        pair.gear.mass,
        pair.gear.inertia,
    ));
    let g = Vector6::new(s, c, r1, -s, -c, -r2);
    let mut stiffness = g * g.transpose() * pair.stiffness.mean();
    stiffness[(0, 0)] += pair.pinion_bearing.stiffness_x;
    stiffness[(1, 1)] += pair.pinion_bearing.stiffness_y;
    stiffness[(3, 3)] += pair.gear_bearing.stiffness_x;
    stiffness[(4, 4)] += pair.gear_bearing.stiffness_y;
    (mass, stiffness, g)
}

/// DTE amplitude of the linear pair forced by the pinion's eccentricity ρ1 at speed ω:
/// centripetal force m1ρ1ω²(cos φ, sin φ) and gravity torque −m1gρ1 cos φ, φ = ωt.
fn linear_dte_amplitude(base: &CaseFile, omega: f64, rho: f64) -> f64 {
    let c = base.resolve().unwrap();
    let pair = c.pair.as_ref().unwrap();
    let (m, k, g) = linear_matrices(pair);
    let cm = pair.mesh.damping(pair.stiffness.mean());
    let mut cmat: Matrix6<f64> = g * g.transpose() * cm;
    cmat[(0, 0)] += pair.pinion_bearing.damping_x;
    cmat[(1, 1)] += pair.pinion_bearing.damping_y;
    cmat[(3, 3)] += pair.gear_bearing.damping_x;
    cmat[(4, 4)] += pair.gear_bearing.damping_y;
    let z = (k - m * (omega * omega)).map(|v| Complex::new(v, 0.0))
        + cmat.map(|v| Complex::new(0.0, omega * v));
    let f0 = pair.pinion.mass * rho * omega * omega;
    let f = Vector6::new(
        Complex::new(f0, 0.0),
        Complex::new(0.0, -f0),
        Complex::new(-pair.pinion.mass * pair.gravity * rho, 0.0),
        Complex::new(0.0, 0.0),
        Complex::new(0.0, 0.0),
        Complex::new(0.0, 0.0),
    );
    let q = z.lu().solve(&f).unwrap();
    g.map(|v| Complex::new(v, 0.0)).dot(&q).norm()
}

#[test]
fn linear_pair_is_period_one_without_impacts_and_follows_the_transfer_function() {
    // No backlash (b0 = 0: f(δ) = δ on both flanks), constant stiffness: a linear system forced
    // only by a small pinion eccentricity at the shaft frequency, swept through the 1.9–2.5 kHz
    // lateral–torsional modes (shaft frequency = rpm/60).
    let rho = 1e-5;
    let base = case(&[
        "mesh.backlash=0",
        "mesh.model=\"constant\"",
        &format!("pinion.eccentricity={rho}"),
    ]);
    let dir = tempfile::tempdir().unwrap();
    let spec = SweepSpec {
        mesh_periods: Some(23 * 4),
        transient_periods: Some(23 * 40),
        // Once per pinion revolution. The torque-balanced pair has an undamped rigid-body
        // rotation; the start-up leaves it a small constant speed, which slowly shifts the
        // eccentricity's phase against the nominal section (δ̇ drifts ~2e-3 relative per
        // revolution at 150 000 rpm), so the tolerance is 1e-2 here.
        period_test: PeriodTest {
            section: Section::Pinion,
            rel_tol: 1e-2,
            ..PeriodTest::default()
        },
        ..speed_sweep(60000.0, 180000.0, 9, vec![Direction::Independent])
    };
    let out = run_to(&spec, &base, dir.path(), RunOptions::default());
    assert_eq!(out.failed, 0);
    let t = read_table(&dir.path().join("points.csv")).unwrap();
    assert!(
        t.texts("period").iter().all(|p| p == "23T (1 pinion rev)"),
        "{:?}",
        t.texts("period")
    );
    assert!(t.texts("regime").iter().all(|r| r == "no_impact"));
    let p2p = column(dir.path(), "independent", "dte_p2p");
    let mut ratios = Vec::new();
    for (rpm, p) in p2p {
        let omega = rpm * std::f64::consts::TAU / 60.0;
        let h = linear_dte_amplitude(&base, omega, rho);
        ratios.push((rpm, 0.5 * p / h));
        assert!(
            (0.5 * p / h - 1.0).abs() < 0.01,
            "{rpm} rpm: simulated {} m, linear {h} m",
            0.5 * p
        );
    }
    // The check means something: the amplitude varies by a large factor across the band.
    let amps: Vec<f64> = (0..9)
        .map(|i| {
            linear_dte_amplitude(
                &base,
                (60000.0 + 15000.0 * i as f64) * std::f64::consts::TAU / 60.0,
                rho,
            )
        })
        .collect();
    let (lo, hi) = amps
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(hi / lo > 3.0, "{amps:?}");
}

/// Issue 13, item 1: the subharmonic resonance of the paper pair (mesh frequency near twice the
/// mesh mode, light damping) is a genuine 2T response, and stays 2T under the noise-floor
/// tolerance; either side of it the response is 1T.
#[test]
fn the_subharmonic_resonance_is_period_two() {
    let base = case(&["mesh.damping_ratio=0.03"]);
    let dir = tempfile::tempdir().unwrap();
    let spec = SweepSpec {
        mesh_periods: Some(200),
        transient_periods: Some(300),
        ..speed_sweep(45000.0, 65000.0, 3, vec![Direction::Independent])
    };
    run_to(&spec, &base, dir.path(), RunOptions::default());
    let t = read_table(&dir.path().join("points.csv")).unwrap();
    assert_eq!(t.texts("period"), ["1T", "2T", "1T"]);
    assert_eq!(t.numbers("period_mesh_periods"), [1.0, 2.0, 1.0]);
    let revs = t.numbers("period_pinion_revs");
    assert!((revs[1] - 2.0 / 23.0).abs() < 1e-15, "{revs:?}");
}

/// Issue 13, item 1: the longest period a case can have sets the default search.
#[test]
fn the_period_search_covers_every_revolution_and_the_hunting_tooth_period() {
    use super::steady::{period_label, PeriodContext};
    let ctx = |sets: &[&str]| {
        let c = case(sets).resolve().unwrap();
        PeriodContext::new(
            c.pair.as_ref().unwrap(),
            c.simulation.rtol,
            c.simulation.atol,
        )
    };
    assert_eq!(ctx(&[]).longest_period(), 1);
    assert_eq!(ctx(&[]).default_max_period(Section::Mesh), 16);
    let p = ctx(&["pinion.eccentricity=1e-3"]);
    assert_eq!(p.longest_period(), 23);
    assert_eq!(p.default_max_period(Section::Mesh), 23);
    assert_eq!(ctx(&["gear.eccentricity=1e-3"]).longest_period(), 47);
    let both = ctx(&["pinion.eccentricity=1e-3", "gear.eccentricity=1e-3"]);
    assert_eq!(both.longest_period(), 23 * 47);
    assert_eq!(both.default_max_period(Section::Mesh), 1081);
    assert_eq!(both.default_max_period(Section::Gear), 23);
    assert_eq!(period_label(23, 23, 47), "23T (1 pinion rev)");
    assert_eq!(period_label(94, 23, 47), "94T (2 gear revs)");
    assert_eq!(
        period_label(1081, 23, 47),
        "1081T (47 pinion revs, 23 gear revs)"
    );
    assert_eq!(period_label(2, 23, 47), "2T");
}

fn small_spec(directions: Vec<Direction>) -> SweepSpec {
    SweepSpec {
        axis2: Some(Axis {
            key: "load.input_torque".into(),
            from: 20.0,
            to: 50.0,
            steps: 2,
            log: false,
            list: None,
        }),
        mesh_periods: Some(20),
        transient_periods: Some(20),
        ..speed_sweep(20000.0, 26000.0, 4, directions)
    }
}

fn bytes(dir: &Path, f: &str) -> Vec<u8> {
    std::fs::read(dir.join(f)).unwrap()
}

#[test]
fn shards_merged_equal_the_unsharded_sweep_byte_for_byte() {
    let base = case(&[]);
    let spec = small_spec(vec![Direction::Independent, Direction::Up, Direction::Down]);
    let whole = tempfile::tempdir().unwrap();
    run_to(
        &spec,
        &base,
        whole.path(),
        RunOptions {
            threads: Some(2),
            ..Default::default()
        },
    );
    let parts: Vec<tempfile::TempDir> = (0..3).map(|_| tempfile::tempdir().unwrap()).collect();
    for (i, p) in parts.iter().enumerate() {
        let o = run_to(
            &spec,
            &base,
            p.path(),
            RunOptions {
                shard: Some((i, 3)),
                threads: Some(1),
                ..Default::default()
            },
        );
        assert!(o.complete && o.points < 24);
    }
    let merged = tempfile::tempdir().unwrap();
    let dirs: Vec<PathBuf> = parts.iter().map(|p| p.path().to_path_buf()).collect();
    assert_eq!(merge(&dirs, merged.path(), None).unwrap(), 0);
    for f in ["points.csv", "poincare.csv"] {
        assert_eq!(
            bytes(whole.path(), f),
            bytes(merged.path(), f),
            "{f} differs"
        );
    }
    assert_eq!(
        read_table(&whole.path().join("points.csv"))
            .unwrap()
            .rows
            .len(),
        24
    );
    // A missing shard is refused.
    assert!(merge(&dirs[..2], merged.path(), None).is_err());
}

#[test]
fn a_killed_and_resumed_sweep_equals_the_uninterrupted_one() {
    let base = case(&[]);
    let spec = small_spec(vec![Direction::Up, Direction::Down, Direction::Independent]);
    let whole = tempfile::tempdir().unwrap();
    run_to(&spec, &base, whole.path(), RunOptions::default());

    let killed = tempfile::tempdir().unwrap();
    let o = run_to(
        &spec,
        &base,
        killed.path(),
        RunOptions {
            limit: Some(7),
            threads: Some(2),
            ..Default::default()
        },
    );
    assert!(!o.complete && o.computed == 7);
    assert!(!killed.path().join("points.csv").exists());
    // The kill tore the last line in half.
    let j = killed.path().join("points.journal");
    let text = std::fs::read(&j).unwrap();
    std::fs::write(&j, &text[..text.len() - 40]).unwrap();
    let o = run_to(
        &spec,
        &base,
        killed.path(),
        RunOptions {
            resume: true,
            limit: Some(5),
            ..Default::default()
        },
    );
    assert!(!o.complete);
    let o = run_to(
        &spec,
        &base,
        killed.path(),
        RunOptions {
            resume: true,
            ..Default::default()
        },
    );
    assert!(o.complete && o.computed < 24);
    for f in ["points.csv", "poincare.csv"] {
        assert_eq!(
            bytes(whole.path(), f),
            bytes(killed.path(), f),
            "{f} differs"
        );
    }
    // Resuming into a folder of another sweep is refused.
    let other = SweepSpec {
        mesh_periods: Some(21),
        ..spec.clone()
    };
    assert!(matches!(
        run(
            &other,
            &base,
            killed.path(),
            &RunOptions {
                resume: true,
                ..Default::default()
            },
            &|_| {}
        ),
        Err(SweepError::Mismatch(_))
    ));
}

#[test]
fn a_failing_point_is_recorded_and_the_sweep_goes_on() {
    // 1000 rpm needs ~80 000 steps for 160 mesh periods, 30 000 rpm ~4 000.
    let base = case(&["simulation.max_steps=20000"]);
    let spec = speed_sweep(1000.0, 30000.0, 2, vec![Direction::Independent]);
    let dir = tempfile::tempdir().unwrap();
    let out = run_to(&spec, &base, dir.path(), RunOptions::default());
    assert_eq!((out.points, out.failed, out.complete), (2, 1, true));
    let t = read_table(&dir.path().join("points.csv")).unwrap();
    assert_eq!(t.texts("status"), ["failed", "ok"]);
    assert!(
        t.texts("error")[0].contains("more than 20000 steps"),
        "{:?}",
        t.texts("error")
    );
}

/// The streamed regime of [`SteadySink`] equals the classifier's on the recorded run.
fn regime_end_to_end(sets: &[&str]) -> ImpactRegime {
    let c = case(sets).resolve().unwrap();
    let sim = Simulation::new(c.pair.as_ref().unwrap(), &c.simulation);
    let mut rec = Recorder::default();
    sim.run(&mut rec).unwrap();
    let mut sink = SteadySink::new(&sim, 0.0, PeriodTest::default());
    for (k, s) in rec.samples().enumerate() {
        sink.sample(k, &s);
    }
    for e in &rec.events {
        sink.contact_event(e.mesh, e.t, e.dte, e.before, e.after);
    }
    let s = sink.finish().unwrap();
    let grid = sim.grid(0.0);
    let codes: Vec<i8> = rec.samples().map(|s| s.contact.code()).collect();
    let located = |to: crate::mesh::Contact| {
        rec.events
            .iter()
            .filter(|e| {
                e.t >= grid.first && e.before == crate::mesh::Contact::Separated && e.after == to
            })
            .count()
    };
    let reference = contact_statistics(
        &codes,
        grid.interval,
        c.pair.as_ref().unwrap().mesh_period(),
    )
    .unwrap()
    .with_located_impacts(
        located(crate::mesh::Contact::Drive),
        located(crate::mesh::Contact::Back),
    );
    assert_eq!(s.contact.regime, reference.regime);
    assert_eq!(s.contact.impacts, reference.impacts);
    assert_eq!(s.contact.separated_fraction, reference.separated_fraction);
    assert_eq!(
        s.contact.back_contact_fraction,
        reference.back_contact_fraction
    );
    assert!((s.contact.impacts_per_mesh_period - reference.impacts_per_mesh_period).abs() < 1e-12);
    s.contact.regime
}

#[test]
fn impact_regime_of_simulated_runs_no_impact_single_and_double_sided() {
    let short = ["simulation.duration=0.004", "simulation.transient=0.01"];
    let with = |extra: &[&str]| -> Vec<String> {
        short
            .iter()
            .map(|s| s.to_string())
            .chain(extra.iter().map(|s| s.to_string()))
            .collect()
    };
    let r = |v: Vec<String>| regime_end_to_end(&v.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(
        r(with(&["load.input_speed_rpm=3000"])),
        ImpactRegime::NoImpact
    );
    assert_eq!(
        r(with(&["load.input_speed_rpm=25000"])),
        ImpactRegime::SingleSided
    );
    // Below the linear resonance the response scales with the load, so a lighter load does not
    // reach the back flank; a small clearance (2b0 = 4 µm < the 33 µm DTE swing) does.
    assert_eq!(
        r(with(&["load.input_speed_rpm=25000", "mesh.backlash=2e-6"])),
        ImpactRegime::DoubleSided
    );
}

#[test]
fn an_unloaded_pair_started_at_rest_never_touches_a_flank_no_contact() {
    // Gravity alone moves the centres by ~20 nm: the teeth float inside the 50 µm clearance for
    // the whole window, with neither flank touched.
    let sets = [
        "simulation.initial_state=rest",
        "load.input_torque=0",
        "simulation.duration=0.004",
        "simulation.transient=0.01",
    ];
    assert_eq!(regime_end_to_end(&sets), ImpactRegime::NoContact);
    let c = case(&sets).resolve().unwrap();
    let sim = Simulation::new(c.pair.as_ref().unwrap(), &c.simulation);
    let mut rec = Recorder::default();
    sim.run(&mut rec).unwrap();
    let codes: Vec<i8> = rec.samples().map(|s| s.contact.code()).collect();
    assert!(codes.iter().all(|&c| c == 0));
    let s = contact_statistics(
        &codes,
        sim.grid(0.0).interval,
        c.pair.as_ref().unwrap().mesh_period(),
    )
    .unwrap();
    let j = serde_json::to_value(s).unwrap();
    assert_eq!(j["regime"], "no_contact");
    assert_eq!(j["separated_fraction"], 1.0);
}

/// A drivetrain's longest period covers every mesh and every eccentric gear: the two-stage
/// reducer (21/67, then 19/71 on the intermediate shaft) repeats when the intermediate shaft
/// has turned once, 67 first-stage mesh periods = 19 second-stage ones; the pair written as a
/// drivetrain gives the pair's z1, z2 and lcm(z1, z2).
#[test]
fn a_drivetrains_period_search_covers_every_mesh_and_eccentric_gear() {
    use super::steady::PeriodContext;
    let longest = |name: &str, sets: &[&str]| {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(name);
        let mut f = crate::case::CaseFile::read(&path).unwrap();
        for s in sets {
            f.set(s).unwrap();
        }
        let sim = f.resolve().unwrap().simulation().unwrap();
        PeriodContext::of(&sim).longest_period()
    };
    assert_eq!(longest("cases/two-stage.toml", &[]), 67);
    assert_eq!(
        longest("cases/two-stage.toml", &["gears.gear2.eccentricity=1e-4"]),
        67 * 71
    );
    let dt = "cases/paper-drivetrain.toml";
    assert_eq!(longest(dt, &["gears.pinion.eccentricity=0"]), 1);
    assert_eq!(longest(dt, &["gears.pinion.eccentricity=1e-3"]), 23);
    let both = [
        "gears.pinion.eccentricity=1e-3",
        "gears.gear.eccentricity=1e-3",
    ];
    assert_eq!(longest(dt, &both), 23 * 47);
}
