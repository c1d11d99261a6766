//! Physics of assembled drivetrains, each against an independent truth: a separately assembled
//! eigenproblem, rotational invariance, energy conservation, the analytic operating point of a
//! run-up, and the periodic steady state a speed-holding drive gives.
mod common;

use common::paper_settings;
use geardyn::drivetrain::drive::operating_point;
use geardyn::drivetrain::{
    Assembly, Bearing, BodyRef, Drivetrain, Gear, Load, LoadLaw, Mesh, MeshKind, Motor, MotorLaw,
    Reference, Rotor, Shaft, StartKind,
};
use geardyn::dynamics::SimulationSettings;
use geardyn::geometry::PairGeometry;
use geardyn::mesh::{MeshForceLaw, MeshPhase, StiffnessModel};
use geardyn::simulation::{Recorder, Simulation, Start};
use nalgebra::{DMatrix, SymmetricEigen};
use std::f64::consts::TAU;

const MODULE: f64 = 2.5e-3;
const ALPHA_DEG: f64 = 20.0;

fn gear(name: &str, teeth: u32, mass: f64, lateral: bool) -> Gear {
    let pitch = 0.5 * MODULE * teeth as f64;
    Gear {
        name: name.into(),
        teeth,
        mass,
        inertia: 0.5 * mass * pitch * pitch,
        eccentricity: 0.0,
        eccentricity_phase: 0.0,
        runout: 0.0,
        runout_phase: 0.0,
        base_radius: pitch * ALPHA_DEG.to_radians().cos(),
        pitch_radius: pitch,
        bearing: lateral.then_some(Bearing {
            stiffness_x: 6.56e7,
            stiffness_y: 6.56e7,
            damping_x: 1e3,
            damping_y: 1e3,
        }),
    }
}

fn mesh(name: &str, gears: &[Gear], driver: usize, driven: usize, k: f64, gamma_deg: f64) -> Mesh {
    let (a, b) = (&gears[driver], &gears[driven]);
    let geometry =
        PairGeometry::new(a.teeth, b.teeth, MODULE, ALPHA_DEG.to_radians(), 1.0, None).unwrap();
    Mesh {
        name: name.into(),
        driver,
        driven,
        centre_line: gamma_deg.to_radians(),
        geometry,
        stiffness: StiffnessModel::Constant { stiffness: k },
        law: MeshForceLaw {
            backlash: 0.0,
            damping_ratio: 0.05,
            equivalent_mass: a.inertia * b.inertia
                / (b.inertia * a.base_radius.powi(2) + a.inertia * b.base_radius.powi(2)),
        },
        phase: MeshPhase::Angle,
        phase_offset: 0.0,
        kind: MeshKind::External,
        pairs: None,
        centre_distance_variation: false,
    }
}

/// Motor rotor —shaft— pinion1 | gear1 —shaft— pinion2 | gear2 —shaft— load rotor.
fn two_stage(lateral: bool, gamma2_deg: f64) -> Drivetrain {
    let gears = vec![
        gear("p1", 20, 0.4, lateral),
        gear("g1", 50, 2.4, lateral),
        gear("p2", 23, 0.5, lateral),
        gear("g2", 61, 3.5, lateral),
    ];
    let meshes = vec![
        mesh("m1", &gears, 0, 1, 3.0e8, 0.0),
        mesh("m2", &gears, 2, 3, 3.5e8, gamma2_deg),
    ];
    let shaft = |name: &str, a, b, k| Shaft {
        name: name.into(),
        a,
        b,
        stiffness: k,
        damping: 0.5,
    };
    Drivetrain {
        gravity: 9.81,
        gears,
        rotors: vec![
            Rotor {
                name: "motor".into(),
                inertia: 2e-3,
            },
            Rotor {
                name: "load".into(),
                inertia: 0.5,
            },
        ],
        shafts: vec![
            shaft("input", BodyRef::Rotor(0), BodyRef::Gear(0), 2e4),
            shaft("middle", BodyRef::Gear(1), BodyRef::Gear(2), 5e4),
            shaft("output", BodyRef::Gear(3), BodyRef::Rotor(1), 1e5),
        ],
        meshes,
        motors: vec![Motor {
            name: "m".into(),
            on: BodyRef::Rotor(0),
            law: MotorLaw::ConstantTorque { torque: 20.0 },
            ramp: None,
            initial_speed: Some(150.0),
        }],
        loads: vec![Load {
            name: "l".into(),
            on: BodyRef::Rotor(1),
            law: LoadLaw::Constant {
                torque: 20.0 * 50.0 / 20.0 * 61.0 / 23.0,
            },
        }],
        grid_mesh: 0,
        planetary: vec![],
    }
}

fn assemble(dt: &Drivetrain, speed: f64) -> Assembly {
    Assembly::new(dt, Reference::constant(speed), speed).unwrap()
}

fn sorted_frequencies(a: &Assembly) -> Vec<f64> {
    let mut f: Vec<f64> = a.natural_modes().iter().map(|m| m.frequency).collect();
    f.sort_by(f64::total_cmp);
    f
}

/// The torsional two-stage train's natural frequencies equal those of M, K written out by hand
/// from the element list: θ = (θ_p1, θ_g1, θ_p2, θ_g2, θ_motor, θ_load), mesh gradients
/// (R_a, −R_b) on the meshing gears, shafts ±k on their ends.
#[test]
fn torsional_two_stage_frequencies_equal_a_hand_assembled_eigenproblem() {
    let dt = two_stage(false, 0.0);
    let a = assemble(&dt, 150.0);
    let g = &dt.gears;
    let inertia = [
        g[0].inertia,
        g[1].inertia,
        g[2].inertia,
        g[3].inertia,
        dt.rotors[0].inertia,
        dt.rotors[1].inertia,
    ];
    let mut k = DMatrix::<f64>::zeros(6, 6);
    let mut spring = |i: usize, j: usize, ci: f64, cj: f64, s: f64| {
        k[(i, i)] += s * ci * ci;
        k[(j, j)] += s * cj * cj;
        k[(i, j)] += s * ci * cj;
        k[(j, i)] += s * ci * cj;
    };
    spring(0, 1, g[0].base_radius, -g[1].base_radius, 3.0e8);
    spring(2, 3, g[2].base_radius, -g[3].base_radius, 3.5e8);
    spring(4, 0, 1.0, -1.0, 2e4);
    spring(1, 2, 1.0, -1.0, 5e4);
    spring(3, 5, 1.0, -1.0, 1e5);
    let s = DMatrix::from_fn(6, 6, |i, j| k[(i, j)] / (inertia[i] * inertia[j]).sqrt());
    let mut expected: Vec<f64> = SymmetricEigen::new(s)
        .eigenvalues
        .iter()
        .map(|l| l.max(0.0).sqrt() / TAU)
        .collect();
    expected.sort_by(f64::total_cmp);
    let got = sorted_frequencies(&a);
    assert_eq!(got.len(), 6);
    assert_eq!(got[0], 0.0, "the free rigid-body rotation");
    assert!(
        expected[0] < 1e-3,
        "hand-assembled rigid-body mode {}",
        expected[0]
    );
    for (x, y) in got.iter().zip(&expected).skip(1) {
        assert!((x - y).abs() < 1e-9 * y, "{x} Hz vs {y} Hz");
    }
}

/// With isotropic bearings, turning the second stage's centre line by any angle turns its line
/// of action with it and leaves every natural frequency of the lateral–torsional train unchanged.
#[test]
fn natural_frequencies_do_not_depend_on_the_centre_line_angle() {
    let base = sorted_frequencies(&assemble(&two_stage(true, 0.0), 150.0));
    assert_eq!(base.len(), 14, "4 gears × 3 + 2 rotors");
    for gamma in [37.0, 90.0, 211.0] {
        let turned = sorted_frequencies(&assemble(&two_stage(true, gamma), 150.0));
        for (x, y) in turned.iter().zip(&base).skip(1) {
            assert!((x - y).abs() < 1e-9 * y, "γ = {gamma}°: {x} vs {y}");
        }
    }
    // The line of action does move: the second mesh's gradient differs.
    let a0 = assemble(&two_stage(true, 0.0), 150.0);
    let a1 = assemble(&two_stage(true, 37.0), 150.0);
    assert_ne!(a0.mesh_gradient(1), a1.mesh_gradient(1));
}

fn settings(duration: f64, rtol: f64, atol: f64) -> SimulationSettings {
    let mut s = paper_settings();
    s.transient = 0.0;
    s.duration = duration;
    s.samples_per_mesh_period = 4;
    s.rtol = rtol;
    s.atol = atol;
    s
}

/// Undamped, no motor or load torque, constant stiffness, both stages lateral with eccentric
/// gears, gravity on, backlash with rattling: the total mechanical energy of the whole train
/// (bodies, bearings, shafts, two meshes, gravity) is conserved.
#[test]
fn energy_is_conserved_with_shafts_two_meshes_and_eccentricity() {
    let mut dt = two_stage(true, 30.0);
    for g in &mut dt.gears {
        if let Some(b) = g.bearing.as_mut() {
            b.damping_x = 0.0;
            b.damping_y = 0.0;
        }
    }
    for s in &mut dt.shafts {
        s.damping = 0.0;
    }
    for m in &mut dt.meshes {
        m.law.damping_ratio = 0.0;
        m.law.backlash = 2e-5;
    }
    dt.gears[0].eccentricity = 2e-3;
    dt.gears[0].eccentricity_phase = 0.4;
    dt.gears[3].eccentricity = 1e-3;
    dt.gears[3].eccentricity_phase = -2.0;
    dt.motors[0].law = MotorLaw::ConstantTorque { torque: 0.0 };
    dt.loads[0].law = LoadLaw::Constant { torque: 0.0 };
    let a = assemble(&dt, 150.0);
    let sim = Simulation::of(a, &settings(0.02, 1e-12, 1e-17), StartKind::Nominal);
    let mut y = vec![0.0; sim.n_states()];
    let n = sim.assembly.n_dof;
    // Twist the first mesh across its clearance and set the gears rattling.
    let (psi_p1, _) = sim.assembly.body_coordinates(0);
    y[psi_p1] = 4e-3;
    y[n + psi_p1] = 3.0;
    let mut rec = Recorder::default();
    sim.run_from(
        Start {
            time: 0.0,
            state: y.clone(),
            first_step: None,
        },
        &mut rec,
    )
    .unwrap();
    assert!(
        rec.events.len() > 10,
        "only {} contact changes",
        rec.events.len()
    );
    let asm = &sim.assembly;
    let e0 = asm.total_energy(0.0, &y, &asm.modes_at(0.0, &y));
    let worst = rec
        .samples()
        .map(|s| ((asm.total_energy(s.t, s.state, &asm.modes_at(s.t, s.state)) - e0) / e0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "relative energy drift {worst:e}");
}

/// An induction motor runs up from standstill into a quadratic load through one torsional stage
/// and settles where T_M(Ω) = r·T_L(r·Ω) (r = z1/z2): the speed reached equals the operating
/// point found independently here by Newton's method on the closed forms, to < 0.05 %.
#[test]
fn runup_settles_at_the_analytic_operating_point() {
    let gears = vec![gear("p", 20, 0.4, false), gear("g", 40, 1.6, false)];
    let meshes = vec![mesh("m", &gears, 0, 1, 3e8, 0.0)];
    let (ws, tb, sb) = (157.08, 30.0, 0.25);
    let (tr, wr) = (25.0, 70.0);
    let dt = Drivetrain {
        gravity: 0.0,
        gears,
        rotors: vec![
            Rotor {
                name: "rotor".into(),
                inertia: 4e-4,
            },
            Rotor {
                name: "drum".into(),
                inertia: 1e-2,
            },
        ],
        shafts: vec![
            Shaft {
                name: "in".into(),
                a: BodyRef::Rotor(0),
                b: BodyRef::Gear(0),
                stiffness: 5e3,
                damping: 0.2,
            },
            Shaft {
                name: "out".into(),
                a: BodyRef::Gear(1),
                b: BodyRef::Rotor(1),
                stiffness: 2e4,
                damping: 0.5,
            },
        ],
        meshes,
        motors: vec![Motor {
            name: "motor".into(),
            on: BodyRef::Rotor(0),
            law: MotorLaw::Induction {
                synchronous_speed: ws,
                breakdown_torque: tb,
                breakdown_slip: sb,
            },
            ramp: None,
            initial_speed: None,
        }],
        loads: vec![Load {
            name: "fan".into(),
            on: BodyRef::Rotor(1),
            law: LoadLaw::Quadratic {
                rated_torque: tr,
                rated_speed: wr,
            },
        }],
        grid_mesh: 0,
        planetary: vec![],
    };
    let r = 0.5;
    // Independent operating point: Newton on f(w) = T_M(w) − r·T_L(r·w).
    let tm = |w: f64| {
        let s = (ws - w) / ws;
        2.0 * tb * sb * s / (sb * sb + s * s)
    };
    let f = |w: f64| tm(w) - r * tr * (r * w) * (r * w) / (wr * wr);
    let mut w = 0.95 * ws;
    for _ in 0..50 {
        let d = (f(w + 1e-6) - f(w - 1e-6)) / 2e-6;
        w -= f(w) / d;
    }
    let bisected = operating_point(&dt.motors[0].law, &|w| {
        r * LoadLaw::Quadratic {
            rated_torque: tr,
            rated_speed: wr,
        }
        .torque_at(r * w)
    })
    .unwrap();
    assert!((bisected - w).abs() < 1e-9 * w, "{bisected} vs {w}");

    let a = Assembly::new(&dt, Reference::constant(0.0), 0.0).unwrap();
    let mut s = settings(0.01, 1e-8, 1e-12);
    s.transient = 0.5;
    s.samples_per_mesh_period = 1;
    let sim = Simulation::of(a, &s, StartKind::Rest);
    let mut rec = Recorder::default();
    sim.run(&mut rec).unwrap();
    let last = rec.sample(rec.len() - 1);
    let speed = sim
        .assembly
        .body_speed(sim.assembly.drivetrain.gears.len(), last.t, last.state);
    assert!(
        (speed - w).abs() < 5e-4 * w,
        "settled at {speed} rad/s, operating point {w} rad/s"
    );
}

/// Reads a `t,dte,contact` reference written by the hand-written pair equations of geardyn 0.1.0
/// (commit f52a4ff; see the file's first line for the command).
fn pair_v1_reference(name: &str) -> Vec<(f64, f64, i8)> {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    common::reference_rows(&std::fs::read_to_string(&path).unwrap(), "t")
}

fn pair_run(sets: &[&str]) -> Recorder {
    let mut file = geardyn::case::CaseFile::paper();
    for s in sets {
        file.set(s).unwrap();
    }
    let case = file.resolve().unwrap();
    let pair = case.pair.clone().unwrap();
    let mut rec = Recorder::default();
    Simulation::new(&pair, &case.simulation)
        .run(&mut rec)
        .unwrap();
    rec
}

/// The docs/model.md pair assembled from elements gives the DTE of the hand-written pair equations it
/// replaced (themselves checked against an independent SciPy implementation) to 1e-12 m, on the
/// paper case and on a case with both gears eccentric and double-sided impacts.
#[test]
fn assembled_pair_reproduces_the_hand_written_pair_equations() {
    for (file, sets, tol) in [
        ("pair_v1_paper_dte.csv", vec![], 1e-12),
        (
            "pair_v1_impacts_dte.csv",
            vec![
                "pinion.eccentricity=3e-3",
                "gear.eccentricity=1e-3",
                "gear.eccentricity_phase_deg=40",
                "load.input_speed_rpm=22000",
                "load.input_torque=10",
                "mesh.backlash=2e-6",
                "mesh.damping_ratio=0.03",
                "simulation.transient=0.002",
                "simulation.duration=0.003",
            ],
            1e-12,
        ),
    ] {
        let reference = pair_v1_reference(file);
        let rec = pair_run(&sets);
        assert_eq!(rec.len(), reference.len(), "{file}");
        let mut worst: f64 = 0.0;
        for (s, (t, d, c)) in rec.samples().zip(&reference) {
            assert!((s.t - t).abs() <= 1e-15, "{file}: grid time {} vs {t}", s.t);
            assert_eq!(s.contact.code(), *c, "{file}: contact at t = {t}");
            worst = worst.max((s.mesh.dte - d).abs());
        }
        assert!(worst <= tol, "{file}: largest DTE difference {worst:e} m");
    }
}

/// `cases/paper-pi.toml`: the paper pair with ρ1 = 3 mm at 25 000 rpm, held by a PI drive. Its
/// response converges to a state that repeats once per pinion revolution (23 mesh periods):
/// checked here directly on the recorded DTE, sample by sample one revolution apart (the output
/// grid holds a whole number of samples per revolution). The difference is below 10⁻⁴ of the
/// DTE's peak-to-peak and shrinks from each revolution to the next (the PI's slow integral mode
/// still decays in the window: it is a periodic orbit being approached, not a drift), while one
/// mesh period apart the DTE differs by more than 2 % of its peak-to-peak (4.7 %) — the revolution is
/// the period, not a multiple of a shorter one. (The fixed-torque pair at this speed has no
/// periodic state: its rotation drains.)
#[test]
fn the_pi_held_eccentric_pair_is_periodic_over_one_pinion_revolution() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/paper-pi.toml");
    let case = geardyn::case::CaseFile::read(&path)
        .unwrap()
        .resolve()
        .unwrap();
    let sim = case.simulation().unwrap();
    let mut rec = Recorder::default();
    sim.run(&mut rec).unwrap();
    let per_mesh = case.simulation.samples_per_mesh_period as usize;
    let rev = 23 * per_mesh;
    let dte = rec.dte();
    let p2p = dte.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - dte.iter().cloned().fold(f64::INFINITY, f64::min);
    // Largest |δ(t + lag) − δ(t)| over the revolution starting at sample `from`.
    let repeat = |from: usize, lag: usize| {
        (from..from + rev)
            .map(|i| (dte[i + lag] - dte[i]).abs())
            .fold(0.0, f64::max)
    };
    let revolutions: Vec<f64> = (0..(dte.len() - rev) / rev)
        .map(|r| repeat(r * rev, rev))
        .collect();
    assert!(revolutions.len() >= 5, "{} revolutions", revolutions.len());
    let last = revolutions[revolutions.len() - 1];
    assert!(
        last < 1e-4 * p2p,
        "after one revolution: {last:e} m, p2p {p2p:e} m"
    );
    assert!(
        revolutions.windows(2).all(|w| w[1] < w[0]),
        "not converging: {revolutions:?}"
    );
    let one_mesh = repeat(dte.len() - 2 * rev, per_mesh);
    assert!(
        one_mesh > 0.02 * p2p,
        "after one mesh period: {one_mesh:e} m, p2p {p2p:e} m"
    );
}
