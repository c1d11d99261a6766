//! Planetary sets (docs/drivetrain.md §5), each against an independent truth: the reduced
//! eigenproblems into which Lin & Parker (1999, "Analytical characterization of the unique
//! properties of planetary gear free vibration", J. Vib. Acoust. 121:316) split the modes of a
//! set of identical, equally spaced planets, written out here from the strain and kinetic
//! energy of one planet's springs (not from geardyn's assembly); their mode counts; equal load
//! sharing by symmetry; the quasi-static load share of a planet with a pin position error; and
//! the cancellation of mesh harmonics by planet phasing (Parker 2000).
mod common;

use geardyn::case::{Case, CaseFile};
use geardyn::drivetrain::NaturalMode;
use geardyn::output::summary::ElementStats;
use geardyn::simulation::Recorder;
use nalgebra::{DMatrix, SymmetricEigen};
use std::f64::consts::TAU;
use std::path::Path;

/// The example set of Lin & Parker (1999, Table 1), `cases/planetary.toml`, with `n` planets.
fn example(n: usize, extra: &[&str]) -> Case {
    let mut f = CaseFile::read(Path::new("cases/planetary.toml")).unwrap();
    f.set(&format!("planetary.stage.planets={n}")).unwrap();
    for s in extra {
        f.set(s).unwrap();
    }
    f.resolve().unwrap()
}

fn modes(case: &Case) -> Vec<NaturalMode> {
    case.assembly().unwrap().natural_modes()
}

/// The frequencies [Hz] of the modes of type `kind`.
fn of_type(modes: &[NaturalMode], kind: &str) -> Vec<f64> {
    modes
        .iter()
        .filter(|m| m.kind == Some(kind))
        .map(|m| m.frequency)
        .collect()
}

/// Lin & Parker's example parameters, read back from the case file's keys.
struct Params {
    alpha: f64,
    ks: f64,
    kr: f64,
    kp: f64,
    k_ru: f64,
    m_p: f64,
    j_p: f64,
    j_s: f64,
    j_r: f64,
    j_c: f64,
}

fn params() -> Params {
    let f = CaseFile::read(Path::new("cases/planetary.toml")).unwrap();
    let g = |k: &str| f.get_f64(&format!("planetary.stage.{k}")).unwrap();
    let eq = |member: &str, r: &str| g(&format!("{member}.inertia")) / g(r).powi(2);
    Params {
        alpha: g("pressure_angle_deg").to_radians(),
        ks: g("sun_mesh_stiffness"),
        kr: g("ring_mesh_stiffness"),
        kp: g("planet.bearing_stiffness"),
        k_ru: g("ring.torsional_stiffness") / g("ring.base_radius").powi(2),
        m_p: g("planet.mass"),
        j_p: eq("planet", "planet.base_radius"),
        j_s: eq("sun", "sun.base_radius"),
        j_r: eq("ring", "ring.base_radius"),
        j_c: eq("carrier", "carrier.radius"),
    }
}

/// Natural frequencies [Hz] of K·x = ω²·M·x, M diagonal, sorted.
fn frequencies(k: &DMatrix<f64>, m: &[f64]) -> Vec<f64> {
    let n = m.len();
    let a = DMatrix::from_fn(n, n, |i, j| k[(i, j)] / (m[i] * m[j]).sqrt());
    let mut f: Vec<f64> = SymmetricEigen::new(a)
        .eigenvalues
        .iter()
        .map(|l| l.max(0.0).sqrt() / TAU)
        .collect();
    f.sort_by(f64::total_cmp);
    f
}

/// K += k·g·gᵀ.
fn spring(k: &mut DMatrix<f64>, stiffness: f64, g: &[f64]) {
    for i in 0..g.len() {
        for j in 0..g.len() {
            k[(i, j)] += stiffness * g[i] * g[j];
        }
    }
}

fn assert_close(got: &[f64], want: &[f64], rel: f64, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: {got:?} vs {want:?}");
    for (g, w) in got.iter().zip(want) {
        let scale = w.abs().max(1.0);
        assert!((g - w).abs() <= rel * scale, "{what}: {got:?} vs {want:?}");
    }
}

/// Planet modes: the central members stand still and each planet vibrates on its own springs
/// (sun mesh, ring mesh, bearing) in (ξ, η, u): a 3-DOF problem, the same for every N ≥ 4, each
/// frequency N − 3 times.
#[test]
fn planet_modes_are_the_single_planet_problem_and_do_not_change_with_n() {
    let p = params();
    let (s, c) = p.alpha.sin_cos();
    let mut k = DMatrix::zeros(3, 3);
    spring(&mut k, p.ks, &[-s, -c, 1.0]);
    spring(&mut k, p.kr, &[s, -c, -1.0]);
    spring(&mut k, p.kp, &[1.0, 0.0, 0.0]);
    spring(&mut k, p.kp, &[0.0, 1.0, 0.0]);
    let single = frequencies(&k, &[p.m_p, p.m_p, p.j_p]);
    for n in 4..=6 {
        let got = of_type(&modes(&example(n, &[])), "planet");
        let want: Vec<f64> = single
            .iter()
            .flat_map(|&f| std::iter::repeat_n(f, n - 3))
            .collect();
        assert_close(&got, &want, 1e-9, &format!("planet modes, N = {n}"));
    }
}

/// Rotational modes: the central members only turn and every planet moves alike, so the N
/// planets act as one with N times its springs and masses: a 6-DOF problem in
/// (u_s, u_r, u_c, ξ, η, u_p).
#[test]
fn rotational_modes_are_the_reduced_rotational_problem() {
    let p = params();
    let (s, c) = p.alpha.sin_cos();
    for n in 3..=5 {
        let nf = n as f64;
        let mut k = DMatrix::zeros(6, 6);
        spring(&mut k, nf * p.ks, &[1.0, 0.0, 0.0, -s, -c, 1.0]);
        spring(&mut k, nf * p.kr, &[0.0, 1.0, 0.0, s, -c, -1.0]);
        spring(&mut k, nf * p.kp, &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        spring(&mut k, nf * p.kp, &[0.0, 0.0, -1.0, 0.0, 1.0, 0.0]);
        spring(&mut k, p.k_ru, &[0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
        let m = [p.j_s, p.j_r, p.j_c, nf * p.m_p, nf * p.m_p, nf * p.j_p];
        let want = frequencies(&k, &m);
        let got = of_type(&modes(&example(n, &[])), "rotational");
        // The free rotation of the train (ring held): 0 Hz, to rounding in the reduced problem.
        assert_eq!(got[0], 0.0);
        assert!(want[0] < 1e-3, "{want:?}");
        let what = format!("rotational modes, N = {n}");
        assert_close(&got[1..], &want[1..], 1e-9, &what);
    }
}

/// One row of Lin & Parker's table: N, the rotational, translational (one of each pair) and
/// planet frequencies [Hz].
type TableRow = (usize, [f64; 6], [f64; 6], &'static [f64]);

/// The published table: J. Lin and R. G. Parker (1999), "Analytical characterization of the
/// unique properties of planetary gear free vibration", J. Vib. Acoust. 121(3):316–321, the
/// natural frequencies [Hz] of their example system (the parameters of their Table 1, as
/// cases/planetary.toml holds them) for N = 3, 4 and 5 planets, by mode type: rotational (the
/// rigid-body 0 Hz first), translational (each a pair; listed once) and planet (each N − 3
/// times). The table gives one decimal; geardyn's modes agree within 0.05 % (the issue asks
/// 0.2 %), the largest difference being 727.27 Hz against 727.0 Hz, and the planet modes are the
/// same for N = 4 and 5, as the table's are.
#[test]
fn natural_frequencies_reproduce_lin_and_parkers_table() {
    let table: [TableRow; 3] = [
        (
            3,
            [0.0, 1475.7, 1930.3, 2658.3, 7462.8, 11775.3],
            [743.2, 1102.4, 1896.0, 2276.4, 6986.3, 9647.9],
            &[],
        ),
        (
            4,
            [0.0, 1536.6, 1970.6, 2625.7, 7773.6, 13071.1],
            [727.0, 1091.0, 1892.8, 2342.5, 7189.9, 10437.6],
            &[1808.2, 5963.8, 6981.7],
        ),
        (
            5,
            [0.0, 1567.4, 2006.1, 2614.8, 8065.4, 14253.1],
            [710.0, 1072.0, 1888.1, 2425.3, 7382.4, 11172.3],
            &[1808.2, 5963.8, 6981.7],
        ),
    ];
    for (n, rotational, translational, planet) in table {
        let all = modes(&example(n, &[]));
        let what = |kind: &str| format!("{kind} modes, N = {n}, against Lin & Parker (1999)");
        assert_close(
            &of_type(&all, "rotational"),
            &rotational,
            5e-4,
            &what("rotational"),
        );
        let pairs: Vec<f64> = of_type(&all, "translational")
            .iter()
            .step_by(2)
            .copied()
            .collect();
        assert_close(&pairs, &translational, 5e-4, &what("translational"));
        let planets: Vec<f64> = planet
            .iter()
            .flat_map(|&f| std::iter::repeat_n(f, n - 3))
            .collect();
        let mut got = of_type(&all, "planet");
        got.sort_by(f64::total_cmp);
        let mut want = planets;
        want.sort_by(f64::total_cmp);
        assert_close(&got, &want, 5e-4, &what("planet"));
    }
}

/// Lin & Parker's mode counts: 6 rotational modes, 6 translational pairs (equal frequencies),
/// 3·(N − 3) planet modes; 3·(N + 3) in all. Unequal spacing breaks the structure and says so.
#[test]
fn mode_types_have_lin_parkers_multiplicities() {
    for n in 3..=6 {
        let all = modes(&example(n, &[]));
        assert_eq!(all.len(), 3 * (n + 3));
        assert_eq!(of_type(&all, "rotational").len(), 6);
        assert_eq!(of_type(&all, "planet").len(), 3 * (n - 3));
        let t = of_type(&all, "translational");
        assert_eq!(t.len(), 12, "N = {n}");
        for pair in t.chunks(2) {
            assert!((pair[0] - pair[1]).abs() <= 1e-9 * pair[0], "{t:?}");
        }
    }
    let skewed = example(4, &["planetary.stage.planet_angles_deg=[0, 85, 180, 270]"]);
    let all = modes(&skewed);
    assert!(all.iter().all(|m| m.kind == Some("unequally_spaced")));
    let t: Vec<f64> = all.iter().map(|m| m.frequency).collect();
    let pairs = t
        .windows(2)
        .filter(|w| (w[1] - w[0]).abs() <= 1e-9 * w[1])
        .count();
    assert!(
        pairs < 6,
        "unequal spacing splits the translational pairs: {t:?}"
    );
}

/// The train of `cases/planetary-train.toml` with constant mesh stiffness everywhere.
fn train(extra: &[&str]) -> Case {
    let mut f = CaseFile::read(Path::new("cases/planetary-train.toml")).unwrap();
    for s in [
        "planetary.stage.sun_mesh_stiffness=3e8",
        "planetary.stage.ring_mesh_stiffness=3e8",
        "meshes.parallel.model=constant",
    ]
    .iter()
    .chain(extra)
    {
        f.set(s).unwrap();
    }
    f.resolve().unwrap()
}

/// The load sharing of a run of `case` (summary.json's `planetary.stage`).
fn sharing(case: &Case) -> geardyn::output::summary::LoadSharing {
    let sim = case.simulation().unwrap();
    let mut rec = Recorder::default();
    sim.run(&mut rec).unwrap();
    let stats = ElementStats::of(&sim, &rec).unwrap();
    stats.planetary["stage"].clone()
}

/// Identical, equally spaced planets share the load equally: by the set's cyclic symmetry
/// every planet's mean mesh force is the same (to the integration tolerance).
#[test]
fn identical_equally_spaced_planets_share_the_load_equally() {
    let s = sharing(&train(&["simulation.rtol=1e-12", "simulation.atol=1e-15"]));
    for share in s
        .sun_mesh_force_share
        .iter()
        .chain(&s.ring_mesh_force_share)
    {
        assert!((share - 1.0).abs() < 1e-9, "{s:?}");
    }
    assert!((s.load_sharing_factor - 1.0).abs() < 1e-9);
}

/// A pin position error e_1 unloads its planet. Quasi-static hand calculation, central members
/// held laterally and the ring rigid (k_sp = k_rp = k): each planet balances its two mesh
/// forces (δ_s = δ_r = δ_n), so δ_n = u_s/2 − cos α·(u_c + e_n) − 2k·cos²α·δ_n/k_p and the
/// mesh force is F_n = k·δ_n = [u_s/2 − cos α·(u_c + e_n)]/c_p, c_p = 1/k + 2·cos²α/k_p; the
/// sun's torque fixes the mean F̄ = T_s/(N·r_s), hence F_n/F̄ = 1 − cos α·(e_n − ē)/(c_p·F̄).
#[test]
fn a_planet_position_error_shifts_the_load_as_the_quasi_static_calculation_says() {
    let e = 1e-6;
    let stiff = [
        "planetary.stage.sun.bearing_stiffness=1e13",
        "planetary.stage.ring.bearing_stiffness=1e13",
        "planetary.stage.carrier.bearing_stiffness=1e13",
        "planetary.stage.ring.torsional_stiffness=1e13",
    ];
    let errors = format!("planetary.stage.planet_position_errors=[{e:e}, 0, 0, 0]");
    let mut sets: Vec<&str> = stiff.to_vec();
    sets.push(&errors);
    // The stiff supports (10¹³ N/m) make this the suite's slowest run; its shares are settled
    // long before the case's 0.05 s: after 0.05, 0.03, 0.02, 0.01 and 0.005 s of transient they
    // agree to 3·10⁻⁸ (planet 1: 0.78221916 each time), and a window of 0.005 s or 0.0025 s
    // instead of 0.02 s moves them by 6·10⁻⁸ — far inside the 10⁻⁴ below.
    sets.push("simulation.transient=0.005");
    sets.push("simulation.duration=0.005");
    let case = train(&sets);
    let s = sharing(&case);
    let f = CaseFile::read(Path::new("cases/planetary-train.toml")).unwrap();
    let alpha = 20f64.to_radians();
    let (k, kp) = (
        3e8,
        f.get_f64("planetary.stage.planet.bearing_stiffness")
            .unwrap(),
    );
    let rs = 0.5 * 2e-3 * 20.0 * alpha.cos();
    let torque = f.get_f64("motors.drive.torque").unwrap();
    let mean = torque / (4.0 * rs);
    let cp = 1.0 / k + 2.0 * alpha.cos().powi(2) / kp;
    let e_bar = e / 4.0;
    for (n, share) in s.sun_mesh_force_share.iter().enumerate() {
        let e_n = if n == 0 { e } else { 0.0 };
        let want = 1.0 - alpha.cos() * (e_n - e_bar) / (cp * mean);
        println!(
            "planet {}: share {share:.6}, hand calculation {want:.6}",
            n + 1
        );
        assert!(
            (share - want).abs() < 1e-4,
            "planet {}: {share} vs {want}",
            n + 1
        );
    }
    assert!(s.load_sharing_factor > 1.05, "{s:?}");
}

/// Planet phasing (Parker 2000): with four equally spaced planets on a 21-tooth sun, harmonic k
/// of the mesh frequency reaches the sun's translation only when k·z_s ≡ ±1 (mod 4) and the
/// rotation of the central members only when k·z_s ≡ 0; the others cancel exactly in the steady state (the set's
/// cyclic symmetry), to below 10⁻⁶ of the harmonics that pass.
#[test]
fn planet_phasing_cancels_the_harmonics_that_cannot_reach_the_sun() {
    let case = CaseFile::read(Path::new("cases/planetary-phasing.toml"))
        .unwrap()
        .resolve()
        .unwrap();
    let sim = case.simulation().unwrap();
    let mut rec = Recorder::default();
    sim.run(&mut rec).unwrap();
    let h = geardyn::analysis::phasing::harmonics(&sim, &rec, 0, 8).unwrap();
    let classes: Vec<&str> = h.iter().map(|x| x.class).collect();
    assert_eq!(
        classes,
        [
            "translational",
            "planet",
            "translational",
            "rotational",
            "translational",
            "planet",
            "translational",
            "rotational"
        ]
    );
    let largest =
        |pass: bool, what: &dyn Fn(&geardyn::analysis::phasing::Harmonic) -> f64, c: &str| {
            h.iter()
                .filter(|x| (x.class == c) == pass)
                .map(what)
                .fold(0.0, f64::max)
        };
    let sun_x = |x: &geardyn::analysis::phasing::Harmonic| x.translation_m[0];
    // The sun's angle is held by its constant-speed motor: the carrier's rotation shows it.
    let carrier_u = |x: &geardyn::analysis::phasing::Harmonic| x.rotation_m[2];
    let (passed, suppressed) = (
        largest(true, &sun_x, "translational"),
        largest(false, &sun_x, "translational"),
    );
    println!("sun translation: passed {passed:e} m, suppressed {suppressed:e} m");
    assert!(passed > 1e-9, "the passing harmonics move the sun: {h:?}");
    assert!(suppressed < 1e-6 * passed, "{h:?}");
    let (passed, suppressed) = (
        largest(true, &carrier_u, "rotational"),
        largest(false, &carrier_u, "rotational"),
    );
    println!("carrier rotation: passed {passed:e} m, suppressed {suppressed:e} m");
    assert!(passed > 1e-9, "{h:?}");
    assert!(suppressed < 1e-6 * passed, "{h:?}");
}

/// A turning carrier (Cooley & Parker 2012): the planet modes stay those of one planet on its
/// springs, now with the Coriolis and centripetal terms of the turning frame — a 3-DOF
/// gyroscopic problem M·q̈ + G·q̇ + (K − Ω²·M_ξη)·q = 0, G = 2mΩ·[[0, −1, 0], [1, 0, 0], [0, 0, 0]]
/// in (ξ, η, u), solved here as its first-order eigenproblem.
#[test]
fn planet_modes_of_a_turning_carrier_are_the_gyroscopic_single_planet_problem() {
    let p = params();
    let rpm = 20000.0;
    let w = rpm * TAU / 60.0;
    let (s, c) = p.alpha.sin_cos();
    let mut k = DMatrix::zeros(3, 3);
    spring(&mut k, p.ks, &[-s, -c, 1.0]);
    spring(&mut k, p.kr, &[s, -c, -1.0]);
    spring(&mut k, p.kp, &[1.0, 0.0, 0.0]);
    spring(&mut k, p.kp, &[0.0, 1.0, 0.0]);
    let m = [p.m_p, p.m_p, p.j_p];
    k[(0, 0)] -= p.m_p * w * w;
    k[(1, 1)] -= p.m_p * w * w;
    // In z = (M^½·q, M^½·q̇/s): ż = [[0, s·I], [−M^-½·K·M^-½/s, −M^-½·G·M^-½]]·z.
    let s = 1e5;
    let mut a = DMatrix::zeros(6, 6);
    for i in 0..3 {
        a[(i, 3 + i)] = s;
        for j in 0..3 {
            a[(3 + i, j)] = -k[(i, j)] / ((m[i] * m[j]).sqrt() * s);
        }
    }
    a[(3, 4)] = 2.0 * w; // ξ̈ = … + 2Ω·η̇
    a[(4, 3)] = -2.0 * w; // η̈ = … − 2Ω·ξ̇
    let mut want: Vec<f64> = a
        .complex_eigenvalues()
        .iter()
        .filter(|l| l.im > 0.0)
        .map(|l| l.im / TAU)
        .collect();
    want.sort_by(f64::total_cmp);
    let speed = format!("planetary.stage.carrier_speed_rpm={rpm}");
    let all = modes(&example(4, &[&speed]));
    let got = of_type(&all, "planet");
    // Both sides from nonsymmetric eigensolvers (real Schur): agreement to 1e-7.
    assert_close(&got, &want, 1e-7, "planet modes at 20000 rpm");
    let still = of_type(&modes(&example(4, &[])), "planet");
    assert!(
        (got[0] - still[0]).abs() > 1e-3 * still[0],
        "the speed matters"
    );
    assert_eq!(all.len(), 21);
    assert_eq!(of_type(&all, "rotational").len(), 6);
}

/// A planet's bearing carries what its meshes and its orbit put on it: with the planet at
/// ψ = 0 and both mesh forces F equal (its torque balance), statics gives the tangential pin
/// force 2·F·cos α and the radial one m_p·Ω_c²·r_c, the centripetal force of its orbit.
#[test]
fn a_planet_bearing_carries_its_mesh_forces_and_its_centripetal_force() {
    let case = train(&[]);
    let sim = case.simulation().unwrap();
    let mut rec = Recorder::default();
    sim.run(&mut rec).unwrap();
    let a = &sim.assembly;
    let dt = &a.drivetrain;
    let body = |name: &str| dt.bodies().position(|b| dt.body_label(b) == name).unwrap();
    let p1 = body("stage.p1");
    let sp1 = dt
        .meshes
        .iter()
        .position(|m| m.name == "stage.sp1")
        .unwrap();
    let n = rec.len() as f64;
    let mean = |f: &dyn Fn(&geardyn::simulation::SampleRef<'_>) -> f64| {
        rec.samples().map(|s| f(&s)).sum::<f64>() / n
    };
    let radial = mean(&|s| a.bearing_force(p1, s.state).0);
    let tangential = mean(&|s| a.bearing_force(p1, s.state).1);
    let force = mean(&|s| s.meshes[sp1].force);
    let f = CaseFile::read(Path::new("cases/planetary-train.toml")).unwrap();
    let omega = 300.0 * TAU / 60.0; // the carrier: 1500 rpm · 20/100
    let m_p = f.get_f64("planetary.stage.planet.mass").unwrap();
    let centripetal = m_p * omega * omega * 0.05; // r_c = (20 + 30)·2 mm/2
    println!("pin force: tangential {tangential} N vs 2F·cos α = {} N; radial {radial} N vs m·Ω²·r_c = {centripetal} N", 2.0 * force * 20f64.to_radians().cos());
    assert!((tangential - 2.0 * force * 20f64.to_radians().cos()).abs() < 1e-3 * tangential);
    assert!((radial - centripetal).abs() < 1e-3 * centripetal);
}

/// The train of `cases/planetary-train.toml` with the potential-energy model on both planet
/// meshes (steel, 20 mm wide, bores 20 mm sun and 15 mm planets, the ring's teeth shortened
/// to h_a = 0.85: at 1 its tip would meet the planets' fillets) and `extra`.
fn energy_train(extra: &[&str]) -> Case {
    let mut f = CaseFile::read(Path::new("cases/planetary-train.toml")).unwrap();
    for s in [
        "planetary.stage.sun_mesh_model=\"energy\"",
        "planetary.stage.ring_mesh_model=\"energy\"",
        "planetary.stage.sun.face_width=0.02",
        "planetary.stage.sun.bore_diameter=0.02",
        "planetary.stage.planet.face_width=0.02",
        "planetary.stage.planet.bore_diameter=0.015",
        "planetary.stage.ring.face_width=0.02",
        "planetary.stage.ring.addendum_coefficient=0.85",
        "meshes.parallel.model=constant",
    ]
    .iter()
    .chain(extra)
    {
        f.set(s).unwrap();
    }
    f.resolve().unwrap()
}

/// The planet meshes' energy model: the sun–planet mesh is the external pair's model, the
/// ring–planet mesh the internal one (geardyn::mesh::internal), each tabulated for the
/// integrator. Their contact ratios are the involute ones, computed here from the tip circles
/// and the line of action (external: [√(r_a1² − r_b1²) + √(r_a2² − r_b2²) − a·sin α]/p_b;
/// internal: [√(r_ap² − r_bp²) − √(r_ar² − r_br²) + a·sin α]/p_b, the ring's tip circle
/// r_ar = r_r − 0.85·m inside its pitch circle). And the ring–planet mesh is the stiffer: a ring's teeth thicken towards
/// their root, as Liang, Zuo & Pandey (2014, Mech. Mach. Theory 76) find for the ring–planet
/// against the sun–planet mesh.
#[test]
fn energy_planet_meshes_are_the_external_and_internal_potential_energy_models() {
    use geardyn::mesh::{EnergyInput, EnergyModel};
    let case = energy_train(&[]);
    let dt = &case.drivetrain;
    let (m, alpha) = (2e-3, 20f64.to_radians());
    let (zs, zp, zr) = (20u32, 30u32, 80u32);
    let blank = common::steel_blank;
    let sun = EnergyModel::new(EnergyInput::new(
        blank(zs, 0.02),
        blank(zp, 0.015),
        m,
        alpha,
    ))
    .unwrap();
    let ring = common::train_ring_mesh();
    let radius = |z: u32| 0.5 * m * z as f64;
    let along = |ra: f64, rb: f64| (ra * ra - rb * rb).sqrt();
    let pb = std::f64::consts::PI * m * alpha.cos();
    let rb = |z| radius(z) * alpha.cos();
    let external = (along(radius(zs) + m, rb(zs)) + along(radius(zp) + m, rb(zp))
        - (radius(zs) + radius(zp)) * alpha.sin())
        / pb;
    let internal = (along(radius(zp) + m, rb(zp)) - along(radius(zr) - 0.85 * m, rb(zr))
        + (radius(zr) - radius(zp)) * alpha.sin())
        / pb;
    let mesh = |name: &str| {
        dt.meshes
            .iter()
            .find(|k| k.name == name)
            .unwrap_or_else(|| panic!("no mesh {name}"))
    };
    let mut means = Vec::new();
    let sun_k = |u: f64| sun.stiffness(u);
    let ring_k = |u: f64| ring.stiffness(u);
    type Model<'a> = &'a dyn Fn(f64) -> f64;
    let cases: [(&str, f64, Model); 2] = [
        ("stage.sp1", external, &sun_k),
        ("stage.rp3", internal, &ring_k),
    ];
    for (name, eps, model) in cases {
        let k = mesh(name);
        assert!(
            (k.geometry.contact_ratio - eps).abs() < 1e-12,
            "{name}: ε = {} against {eps}",
            k.geometry.contact_ratio
        );
        let mut sum = 0.0;
        for i in 0..1000 {
            let u = (i as f64 + 0.5) / 1000.0;
            let (got, want) = (k.stiffness.stiffness(u), model(u));
            assert!(
                (got - want).abs() < 1e-6 * want,
                "{name} at u = {u}: {got} vs {want}"
            );
            sum += got / 1000.0;
        }
        means.push(sum);
    }
    assert!(
        means[1] > 1.1 * means[0],
        "ring–planet mean {} N/m against sun–planet {} N/m",
        means[1],
        means[0]
    );
}

/// With the energy model on the planet meshes, identical equally spaced planets still share
/// the load equally (the set's cyclic symmetry holds for any stiffness wave of the right phases).
#[test]
fn energy_meshed_planets_share_the_load_equally() {
    // (By symmetry the shares are equal at every instant: a short run shows it as well.)
    let s = sharing(&energy_train(&[
        "simulation.rtol=1e-12",
        "simulation.atol=1e-15",
        "simulation.transient=0.005",
        "simulation.duration=0.005",
    ]));
    for share in s
        .sun_mesh_force_share
        .iter()
        .chain(&s.ring_mesh_force_share)
    {
        assert!((share - 1.0).abs() < 1e-9, "{s:?}");
    }
}
