//! Physics of the equations of motion and of the integrator, each against an independent truth.
mod common;

use common::{conservative, paper_pair, paper_settings};
use geardyn::dynamics::{InitialState, SimulationSettings};
use geardyn::integrator::{Method, Options};
use geardyn::mesh::{Contact, StiffnessModel};
use geardyn::simulation::{Recorder, Simulation, Start};

fn run(pair: &geardyn::dynamics::GearPair, settings: &SimulationSettings) -> Recorder {
    let mut rec = Recorder::default();
    Simulation::new(pair, settings)
        .run(&mut rec)
        .expect("run failed");
    rec
}

/// Constant stiffness, no backlash, no eccentricity, no gravity, from rest: the damped
/// response settles on δ = (T1/R1)/k.
#[test]
fn settled_dte_equals_static_load_over_stiffness() {
    let mut pair = paper_pair();
    let k = 2.0e8;
    pair.stiffness = StiffnessModel::Constant { stiffness: k };
    pair.mesh.backlash = 0.0;
    pair.gravity = 0.0;
    let mut settings = paper_settings();
    settings.initial_state = InitialState::Rest;
    settings.transient = 0.1;
    settings.duration = 0.002;
    settings.rtol = 1e-11;
    settings.atol = 1e-16;
    let rec = run(&pair, &settings);
    let expected = pair.input_torque / pair.pinion.base_radius / k;
    for s in rec.samples() {
        assert!(
            ((s.mesh.dte - expected) / expected).abs() < 1e-9,
            "δ = {:e}, expected {:e}",
            s.mesh.dte,
            expected
        );
        assert_eq!(s.contact, Contact::Drive);
    }
}

/// Undamped, unloaded, constant stiffness, both gears eccentric, gravity on, backlash with
/// repeated separation: the total mechanical energy is conserved. A sign error in any eccentric,
/// centripetal or gravity term, or a badly located contact change, breaks this.
#[test]
fn total_energy_is_conserved_without_damping_and_load() {
    let mut pair = conservative(paper_pair());
    pair.pinion.eccentricity = 3e-3;
    pair.pinion.eccentricity_phase = 0.7;
    pair.gear.eccentricity = 2e-3;
    pair.gear.eccentricity_phase = -1.9;
    let mut settings = paper_settings();
    settings.transient = 0.0;
    settings.duration = 0.02;
    settings.samples_per_mesh_period = 10;
    settings.rtol = 1e-12;
    settings.atol = 1e-17;
    let sim = Simulation::new(&pair, &settings);
    // Start displaced across the clearance, with a torsional velocity, so the teeth rattle.
    let mut y = [0.0; 12];
    y[2] = 3e-3;
    y[8] = 2.0;
    y[10] = -0.05;
    let mut rec = Recorder::default();
    sim.run_from(
        Start {
            time: 0.0,
            state: y.to_vec(),
            first_step: None,
        },
        &mut rec,
    )
    .unwrap();
    let eq = &sim.assembly;
    let e0 = eq.total_energy(0.0, &y, &eq.modes_at(0.0, &y));
    assert!(
        rec.events.len() > 10,
        "expected repeated contact changes, got {}",
        rec.events.len()
    );
    let mut worst: f64 = 0.0;
    for s in rec.samples() {
        let e = eq.total_energy(s.t, s.state, &eq.modes_at(s.t, s.state));
        worst = worst.max(((e - e0) / e0).abs());
    }
    assert!(worst < 1e-9, "relative energy drift {worst:e}");
}

/// Mesh removed, pinion eccentric and spinning at constant speed (huge polar inertia): the
/// bearing responds like a rotating unbalance, |x| = m ρ ω² / |k − m ω² + i c ω|.
#[test]
fn bearing_only_response_equals_unbalance_closed_form() {
    for rpm in [3000.0, 120_000.0] {
        let mut pair = paper_pair();
        pair.stiffness = StiffnessModel::Constant { stiffness: 0.0 };
        pair.gravity = 0.0;
        pair.input_torque = 0.0;
        pair.output_torque = 0.0;
        pair.pinion.eccentricity = 1e-3;
        pair.pinion.inertia = 1e4;
        pair.input_speed = rpm * std::f64::consts::TAU / 60.0;
        let mut settings = paper_settings();
        settings.initial_state = InitialState::Rest;
        // Whole revolutions: 23 mesh periods per pinion revolution.
        let rev = std::f64::consts::TAU / pair.input_speed;
        settings.transient = (0.05 / rev).ceil() * rev;
        settings.duration = 4.0 * rev;
        settings.rtol = 1e-11;
        settings.atol = 1e-16;
        let rec = run(&pair, &settings);
        let (m, rho, w) = (pair.pinion.mass, 1e-3, pair.input_speed);
        let (k, c) = (
            pair.pinion_bearing.stiffness_x,
            pair.pinion_bearing.damping_x,
        );
        let expected = m * rho * w * w / ((k - m * w * w).powi(2) + (c * w).powi(2)).sqrt();
        for axis in [0, 1] {
            let amp = rec
                .samples()
                .map(|s| s.state[axis].abs())
                .fold(0.0, f64::max);
            let rel = (amp - expected).abs() / expected;
            assert!(
                rel < 2e-4,
                "{rpm} rpm axis {axis}: amplitude {amp:e} vs {expected:e} ({rel:e})"
            );
        }
    }
}

fn smooth_case() -> (geardyn::dynamics::GearPair, SimulationSettings) {
    let mut pair = paper_pair();
    pair.stiffness = StiffnessModel::Constant { stiffness: 2.1e8 };
    pair.pinion.eccentricity = 3e-3;
    pair.gear.eccentricity = 1e-3;
    let mut settings = paper_settings();
    settings.transient = 0.0;
    settings.duration = 0.0;
    settings.samples_per_mesh_period = 1;
    (pair, settings)
}

fn end_state(sim: &Simulation, method: Method, t_end: f64) -> [f64; 12] {
    struct Nothing;
    impl geardyn::simulation::SampleSink for Nothing {
        fn sample(&mut self, _: usize, _: &geardyn::simulation::SampleRef<'_>) {}
    }
    let mut s = sim.settings.clone();
    s.transient = t_end;
    let sim = Simulation::of(sim.assembly.clone(), &s, sim.start);
    let options = Options {
        method,
        max_steps: u64::MAX,
        first_step: None,
        max_step: f64::INFINITY,
    };
    let y = sim
        .run_with_options(sim.default_start().unwrap(), &options, &mut Nothing)
        .unwrap()
        .end
        .state;
    y.try_into().unwrap()
}

fn observed_order(method: fn(f64) -> Method, steps: &[usize]) -> Vec<f64> {
    let (pair, settings) = smooth_case();
    let sim = Simulation::new(&pair, &settings);
    let t_end = 2e-4;
    let reference = end_state(
        &sim,
        Method::Dopri5 {
            rtol: 1e-14,
            atol: 1e-20,
        },
        t_end,
    );
    let eq = &sim.assembly;
    let dte = |y: &[f64; 12]| {
        eq.mesh_state(0, t_end, y, &eq.modes_at(t_end, y).meshes()[0])
            .dte
    };
    let errors: Vec<f64> = steps
        .iter()
        .map(|&n| (dte(&end_state(&sim, method(t_end / n as f64), t_end)) - dte(&reference)).abs())
        .collect();
    errors
        .windows(2)
        .zip(steps.windows(2))
        .map(|(e, n)| (e[0] / e[1]).ln() / (n[1] as f64 / n[0] as f64).ln())
        .collect()
}

/// Fixed-step Dormand–Prince converges with order 5, RK4 with order 4 (global error in δ).
#[test]
fn observed_convergence_orders_are_five_and_four() {
    let dp = observed_order(|h| Method::Dopri5Fixed { h }, &[40, 80, 160]);
    let rk = observed_order(|h| Method::Rk4 { h }, &[80, 160, 320]);
    eprintln!("observed orders: Dormand–Prince {dp:?}, RK4 {rk:?}");
    for p in &dp {
        assert!((p - 5.0).abs() < 0.35, "Dormand–Prince orders {dp:?}");
    }
    for p in &rk {
        assert!((p - 4.0).abs() < 0.3, "RK4 orders {rk:?}");
    }
}

/// Without eccentricity the paper's pair settles on a response with the mesh period.
#[test]
fn paper_case_without_eccentricity_repeats_every_mesh_period() {
    let pair = paper_pair();
    let mut settings = paper_settings();
    settings.rtol = 1e-10;
    settings.atol = 1e-15;
    let rec = run(&pair, &settings);
    let n = settings.samples_per_mesh_period as usize;
    let d = rec.dte();
    let worst = (n..d.len())
        .map(|k| (d[k] - d[k - n]).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-10, "period-1 defect {worst:e} m");
    assert!(rec.events.is_empty(), "no separation expected at 3000 rpm");
}

/// Light load near the main resonance: the teeth separate and strike the back flank. Every
/// located crossing lies on |δ| = b0, and a tenfold tighter tolerance changes the response by
/// no more than the tolerances allow.
#[test]
fn impacts_are_located_on_the_clearance_boundary_and_converge() {
    let mut pair = paper_pair();
    pair.input_torque = 10.0;
    pair.output_torque = 10.0 * pair.gear.base_radius / pair.pinion.base_radius;
    pair.input_speed = 22_000.0 * std::f64::consts::TAU / 60.0;
    pair.mesh.backlash = 2e-6;
    pair.mesh.damping_ratio = 0.03;
    let mut settings = paper_settings();
    settings.transient = 0.01;
    settings.duration = 0.002;
    let run_at = |rtol: f64| {
        let mut s = settings.clone();
        s.rtol = rtol;
        s.atol = rtol * 1e-5;
        run(&pair, &s)
    };
    let coarse = run_at(1e-9);
    let fine = run_at(1e-10);
    let b0 = pair.mesh.backlash;
    assert!(
        coarse.events.iter().any(|e| e.after == Contact::Back),
        "no back-flank impact"
    );
    for e in coarse.events.iter().chain(&fine.events) {
        assert!(
            (e.dte.abs() - b0).abs() < 1e-12,
            "crossing at δ = {:e}",
            e.dte
        );
    }
    let scale = coarse.dte().iter().fold(0.0f64, |m, d| m.max(d.abs()));
    let diff = coarse
        .dte()
        .iter()
        .zip(fine.dte())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "events {} / {}, tolerance study: max change {diff:e} m of {scale:e} m",
        coarse.events.len(),
        fine.events.len()
    );
    assert!(
        diff < 100.0 * 1e-9 * scale,
        "tolerance study: max change {diff:e} m of {scale:e} m"
    );
}

/// Undamped, linear (no backlash, constant stiffness, ρ = 0, no gravity), started from rest
/// under the input torque: the DTE rings at the natural frequencies of the linearised pair
/// (`geardyn modes`), located in the spectrum of the simulated record.
#[test]
fn undamped_dte_rings_at_the_natural_frequencies() {
    let mut pair = paper_pair();
    pair.stiffness = StiffnessModel::Constant {
        stiffness: pair.stiffness.mean(),
    };
    pair.mesh.backlash = 0.0;
    pair.mesh.damping_ratio = 0.0;
    pair.gravity = 0.0;
    for b in [&mut pair.pinion_bearing, &mut pair.gear_bearing] {
        b.damping_x = 0.0;
        b.damping_y = 0.0;
    }
    let mut settings = paper_settings();
    settings.initial_state = InitialState::Rest;
    settings.transient = 0.0;
    settings.duration = 0.2;
    settings.rtol = 1e-10;
    settings.atol = 1e-16;
    let rec = run(&pair, &settings);
    let dt = rec.sample(1).t - rec.sample(0).t;
    let dte = rec.dte();
    let modes: Vec<_> = geardyn::drivetrain::Assembly::of_pair(&pair)
        .natural_modes()
        .into_iter()
        .filter(|m| !m.rigid_body && m.dte_participation[0].abs() > 1e-6)
        .collect();
    assert_eq!(
        modes.len(),
        3,
        "three modes move the mesh in this symmetric pair"
    );
    for m in &modes {
        let peak =
            geardyn::analysis::refine_peak(&dte, dt, m.frequency, 0.02 * m.frequency).unwrap();
        let rel = (peak.frequency - m.frequency).abs() / m.frequency;
        assert!(
            rel < 5e-4,
            "mode {:.3} Hz: spectrum peak at {:.3} Hz ({rel:e})",
            m.frequency,
            peak.frequency
        );
    }
}

/// The paper case read from `cases/paper.toml` is the pair built by hand from Table 1.
#[test]
fn paper_case_file_equals_hand_built_pair() {
    let case = geardyn::case::Case::paper();
    assert_eq!(case.pair.as_ref().unwrap(), &paper_pair());
    // The file asks for "auto" (the exact method at ρ = 0); the hand-built settings of the
    // tests say Dormand–Prince, which the file's eccentric variants take.
    let auto = SimulationSettings {
        method: geardyn::dynamics::Method::Auto,
        ..paper_settings()
    };
    assert_eq!(case.simulation, auto);
}

/// Profile-shifted gears (energy model) mesh at the operating pressure angle α′ with
/// inv α′ = inv α + 2 tan α (x1 + x2)/(z1 + z2): the line of action of the dynamics turns to α′.
#[test]
fn profile_shift_turns_the_line_of_action_to_the_operating_pressure_angle() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/paper-energy.toml");
    let mut file = geardyn::case::CaseFile::read(std::path::Path::new(path)).unwrap();
    file.set("pinion.profile_shift=0.3").unwrap();
    file.set("gear.profile_shift=0.1").unwrap();
    let case = file.resolve().unwrap();
    let inv = |a: f64| a.tan() - a;
    let alpha = 20f64.to_radians();
    let target = inv(alpha) + 2.0 * alpha.tan() * 0.4 / 70.0;
    // Newton on inv(a) = target, independent of the library's solver.
    let mut a = alpha;
    for _ in 0..50 {
        a -= (inv(a) - target) / a.tan().powi(2);
    }
    assert!(
        (case.pair.as_ref().unwrap().line_of_action_angle() - a).abs() < 1e-12,
        "{} vs {a}",
        case.pair.as_ref().unwrap().line_of_action_angle()
    );
    assert!(case.pair.as_ref().unwrap().line_of_action_angle() > alpha + 0.01);
    let a_op = case.pair.as_ref().unwrap().geometry.centre_distance;
    assert!((a_op - 87.5e-3 * alpha.cos() / a.cos()).abs() < 1e-12);
    // The base radii stay r·cos α.
    assert!(
        (case.pair.as_ref().unwrap().pinion.base_radius - 28.75e-3 * alpha.cos()).abs() < 1e-15
    );
}
