//! The tooth-pair contact (docs/model.md §4c) end to end: with no errors it is the energy
//! model's combined spring; the loaded static transmission error has its closed forms; tip
//! relief has its design load; a slow run settles on the static curve; bad keys are named.

use geardyn::analysis::ste::{hunting_period, LoadedSte};
use geardyn::case::{Case, CaseFile};
use geardyn::mesh::{EnergyModel, GearErrors, ReliefShape, StiffnessModel, TipRelief, ToothPairs};
use geardyn::simulation::Recorder;
use std::process::Command;

fn case(sets: &[&str]) -> Case {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/paper-energy.toml");
    let mut f = CaseFile::read(&path).unwrap();
    for s in sets {
        f.set(s).unwrap();
    }
    f.resolve().unwrap()
}

fn energy() -> EnergyModel {
    EnergyModel::new(case(&[]).energy.unwrap()).unwrap()
}

/// (t, DTE, mesh force) of every output sample.
fn run(c: &Case) -> Vec<[f64; 3]> {
    let mut rec = Recorder::default();
    c.simulation().unwrap().run(&mut rec).unwrap();
    rec.samples()
        .map(|s| [s.t, s.mesh.dte, s.mesh.force])
        .collect()
}

/// Largest difference of column `j` relative to the column's largest magnitude.
fn rel_diff(a: &[[f64; 3]], b: &[[f64; 3]], j: usize) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = a.iter().map(|r| r[j].abs()).fold(0.0, f64::max);
    a.iter()
        .zip(b)
        .map(|(x, y)| (x[j] - y[j]).abs())
        .fold(0.0, f64::max)
        / scale
}

/// With zero errors, `tooth_pairs = true` gives the energy model's run to 1e-9 relative, in
/// contact (the case as it is) and with tooth separations at 34 000 rpm near the mesh mode:
/// each pair's guard is the combined mesh's, bit for bit, and k_0 + k_1 is the combined
/// table to rounding.
#[test]
fn error_free_pairs_reproduce_the_energy_model_run() {
    let fast = ["load.input_speed_rpm=34000", "load.input_torque=10"];
    for sets in [&["simulation.duration=0.04"][..], &fast[..]] {
        let combined = run(&case(sets));
        let mut with = sets.to_vec();
        with.push("mesh.tooth_pairs=true");
        let pairs = case(&with);
        assert!(pairs.drivetrain.meshes[0].pairs.is_some());
        let split = run(&pairs);
        for j in 1..3 {
            let d = rel_diff(&combined, &split, j);
            assert!(d < 1e-9, "{sets:?} column {j}: {d:e}");
        }
    }
}

/// The same model state by state, with a cracked pinion tooth (the slots' tables span the
/// pinion's revolution) and at 34 000 rpm: at every sample of the combined run, the tooth-pair
/// assembly's mesh force, stiffness and contact equal the combined assembly's to 1e-12.
/// (Whole runs with the crack part at the integrator's tolerance: a rounding difference flips
/// one step's acceptance and the step sequences differ from there on.)
#[test]
fn error_free_pairs_have_the_combined_mesh_force_in_every_state() {
    let cracked = [
        "simulation.duration=0.03",
        "pinion.fault=\"crack\"",
        "pinion.crack_depth=3e-3",
        "pinion.fault_tooth=4",
    ];
    let fast = [
        "simulation.duration=0.03",
        "load.input_speed_rpm=34000",
        "load.input_torque=10",
    ];
    for sets in [&cracked[..], &fast[..]] {
        let combined = case(sets);
        let mut with = sets.to_vec();
        with.push("mesh.tooth_pairs=true");
        let (a, b) = (
            combined.assembly().unwrap(),
            case(&with).assembly().unwrap(),
        );
        let mut rec = Recorder::default();
        combined.simulation().unwrap().run(&mut rec).unwrap();
        let mut separated = 0;
        for s in rec.samples() {
            let (ma, mb) = (a.modes_at(s.t, s.state), b.modes_at(s.t, s.state));
            let mut out = [[a.mesh_state(0, s.t, s.state, &ma.meshes()[0])]; 2];
            b.mesh_states(s.t, s.state, &mb, &mut out[1]);
            let [x, y] = [out[0][0], out[1][0]];
            assert_eq!(x.contact, y.contact, "{sets:?} t = {}", s.t);
            separated += (x.contact == geardyn::mesh::Contact::Separated) as usize;
            assert!((x.stiffness - y.stiffness).abs() < 1e-12 * x.stiffness);
            assert!(
                (x.force - y.force).abs() <= 1e-12 * x.force.abs().max(1.0),
                "{sets:?} t = {}: {} vs {}",
                s.t,
                x.force,
                y.force
            );
        }
        assert!(rec.len() > 1000);
        if sets == fast {
            assert!(separated > 10, "the fast case separates");
        }
    }
}

/// The pairs of the paper-energy pair with `errors`.
fn pairs(errors: [GearErrors; 2]) -> ToothPairs {
    energy()
        .tooth_pairs(&errors, &Default::default(), 256)
        .unwrap()
}

/// Error-free teeth: STE(u) = F/k(u), k the combined table the dynamics uses, to 1e-12.
#[test]
fn error_free_ste_is_force_over_stiffness() {
    let e = energy();
    let table = match e.stiffness_model(256).unwrap() {
        t @ StiffnessModel::Table(_) => t,
        _ => unreachable!(),
    };
    let f = 1850.0;
    let ste = LoadedSte::of(&pairs(Default::default()), f, 3, 50);
    for (u, d) in ste.mesh_position.iter().zip(&ste.ste) {
        let want = f / table.stiffness(*u);
        assert!(
            (d - want).abs() < 1e-12 * want,
            "u = {u}: {d:e} vs {want:e}"
        );
    }
    assert_eq!(hunting_period([23, 47]), 1081);
    assert_eq!(hunting_period([20, 30]), 60);
}

/// One pinion tooth 5 µm out (single deviations +5 µm on tooth 0, −5 µm on tooth 1): its flank
/// sits P_0 = 5·(1 − 1/23) µm from its place, every other tooth's −5/23 µm. Where one pair is
/// alone in contact, STE = F/k_pair + P; in the double zones with pinion tooth 0 the gap decides
/// whether its pair is shed (the load goes to the neighbour) — as the exact solution says.
#[test]
fn pitch_deviation_adds_to_the_single_pair_deflection() {
    let mut f = vec![0.0; 23];
    f[0] = 5e-6;
    f[1] = -5e-6;
    let p = pairs([
        GearErrors {
            tip_relief: None,
            pitch_deviations: f,
        },
        GearErrors::default(),
    ]);
    let e = energy();
    let eps = e.mesh.contact_ratio;
    let force = 1850.0;
    let ste = LoadedSte::of(&p, force, 23, 40);
    for (i, (&u, &d)) in ste.mesh_position.iter().zip(&ste.ste).enumerate() {
        let (n, x) = (u.floor() as i64, u - u.floor());
        if x < eps - 1.0 + 1e-3 {
            continue; // double-tooth zone
        }
        let offset = if n.rem_euclid(23) == 0 {
            5e-6 * (1.0 - 1.0 / 23.0)
        } else {
            -5e-6 / 23.0
        };
        let k = e.pair_at(x * e.mesh.base_pitch).total;
        let want = force / k + offset;
        assert!(
            (d - want).abs() < 2e-6 * (force / k),
            "sample {i}, u = {u}: {d:e} vs {want:e}"
        );
    }
    // The tooth that stands back carries the load alone for part of its double zones: the
    // STE there exceeds the error-free value.
    assert!(ste.pairs_in_contact.contains(&1));
}

/// Linear tip relief on both gears over the double-tooth zones, amount C. With a constant pair
/// stiffness k_p the loaded STE is flat at F = k_p·C: the pair that leaves and the one that
/// enters share the load as their reliefs ramp, δ = (F + k_p·C)/(2k_p) = F/k_p. The energy
/// model's pair stiffness varies along the path, and the first mesh harmonic is smallest near
/// the load F* at which both zones have the same mean STE: F·⟨1/k_s⟩ = F·⟨1/(k_a + k_b)⟩ +
/// C·⟨(k_a·x + k_b·(1 − x))/(k_a + k_b)⟩ (single zone: one pair k_s; double zone: the leaving
/// pair k_a relieved C·x, the entering k_b relieved C·(1 − x), x across the zone), computed
/// here from the pair stiffness alone. The test scans the load in 1 % steps and finds the
/// minimum within 6 % of F* (4.0 % here: the equal-means load is an estimate of the
/// minimum, not its definition), at a twentieth of the unrelieved pair's harmonic or less.
#[test]
fn tip_relief_has_its_design_load() {
    let e = energy();
    let (eps, pb) = (e.mesh.contact_ratio, e.mesh.base_pitch);
    let c = 15e-6;
    let relief = |tooth: &geardyn::mesh::energy::ToothGeometry, start: f64| {
        let tip = (tooth.tip_radius.powi(2) - tooth.base_radius.powi(2)).sqrt();
        TipRelief {
            amount: c,
            length: (tip * tip - start * start) / (2.0 * tooth.base_radius),
            shape: ReliefShape::Linear,
        }
    };
    // Pinion: from s = p_b (roll N1A + p_b) to its tip; gear: from its tip down (ε − 1)·p_b.
    let pinion_start = e.mesh.start_of_contact + pb;
    let gear_tip = e.mesh.line_of_action - e.mesh.start_of_contact;
    let gear_start = gear_tip - (eps - 1.0) * pb;
    let relieved = pairs([
        GearErrors {
            tip_relief: Some(relief(&e.pinion, pinion_start)),
            pitch_deviations: vec![],
        },
        GearErrors {
            tip_relief: Some(relief(&e.gear, gear_start)),
            pitch_deviations: vec![],
        },
    ]);
    let plain = pairs(Default::default());
    // The zone means by the midpoint rule on 4000 points.
    let d = eps - 1.0;
    let k = |s: f64| e.pair_at(s * pb).total;
    let mean = |a: f64, b: f64, f: &dyn Fn(f64) -> f64| {
        (0..4000)
            .map(|i| f(a + (b - a) * (i as f64 + 0.5) / 4000.0))
            .sum::<f64>()
            / 4000.0
    };
    let a_single = mean(d, 1.0, &|u| 1.0 / k(u));
    let a_double = mean(0.0, d, &|u| 1.0 / (k(u) + k(1.0 + u)));
    let b_double = mean(0.0, d, &|u| {
        let x = u / d;
        (k(1.0 + u) * x + k(u) * (1.0 - x)) / (k(u) + k(1.0 + u))
    });
    let design = c * b_double / (a_single - a_double);
    let loads: Vec<f64> = (0..=150)
        .map(|i| design * (0.5 + i as f64 / 100.0))
        .collect();
    let first = |p: &ToothPairs, f: f64| LoadedSte::of(p, f, 1, 512).mesh_harmonics(1)[0];
    let h: Vec<f64> = loads.iter().map(|&f| first(&relieved, f)).collect();
    let best = (0..h.len()).min_by(|&a, &b| h[a].total_cmp(&h[b])).unwrap();
    let at = loads[best];
    eprintln!(
        "F* = {design:.1} N (C·k̄_s = {:.1} N); minimum at {at:.1} N: {:.3e} m vs unrelieved {:.3e} m",
        c * e.tvms(2000).single_tooth_mean,
        h[best],
        first(&plain, at)
    );
    assert!(
        (at / design - 1.0).abs() < 0.06,
        "minimum at {at} N, F* = {design} N"
    );
    assert!(h[best] < 0.05 * first(&plain, at));
    // Away from it the harmonic grows: the relief's ramps at light load, the deflection at heavy.
    assert!(h[0] > 3.0 * h[best] && h[150] > 3.0 * h[best]);
}

/// At 60 rpm (mesh frequency 23 Hz, far below every natural frequency) a relieved pair's DTE
/// follows the loaded STE: δ − b0 = STE(u) to 1 % of the STE's mean, sample by sample.
#[test]
fn a_slow_run_follows_the_static_transmission_error() {
    let sets = [
        "load.input_speed_rpm=60",
        "simulation.transient=0.1",
        "simulation.duration=0.1",
        "pinion.tip_relief=1.5e-5",
        "pinion.tip_relief_length=1.5e-3",
        "gear.tip_relief=1.5e-5",
        "gear.tip_relief_length=1.5e-3",
    ];
    let c = case(&sets);
    let pair = c.pair.as_ref().unwrap();
    let p = c.drivetrain.meshes[0].pairs.clone().unwrap();
    let force = pair.input_torque / pair.geometry.pinion.base;
    let b0 = pair.mesh.backlash;
    let omega = pair.input_speed;
    let mut worst = 0.0f64;
    let mut mean = 0.0;
    let samples = run(&c);
    for s in &samples {
        let u = 23.0 * omega * s[0] / std::f64::consts::TAU;
        let (k, e) = p.pairs_at(u);
        let ste = geardyn::mesh::pairs::loaded_deflection(&k, &e, force);
        worst = worst.max((s[1] - b0 - ste).abs());
        mean += ste / samples.len() as f64;
    }
    assert!(
        worst < 0.01 * mean,
        "largest |δ − b0 − STE| = {worst:e} m, mean STE {mean:e} m"
    );
}

fn geardyn(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_geardyn"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

/// `geardyn ste` writes the STE, its spectrum and summary; its 1st mesh harmonic equals the
/// library's; bad error keys are named with exit 2 and nothing written.
#[test]
fn ste_command_and_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let o = geardyn(&[
        "ste",
        "cases/paper-energy.toml",
        "--out",
        out.to_str().unwrap(),
        "--samples",
        "16",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("ste.json")).unwrap()).unwrap();
    assert_eq!(json["period_mesh_cycles"], 1081);
    let want = LoadedSte::of(
        &pairs(Default::default()),
        json["force"].as_f64().unwrap(),
        1081,
        16,
    )
    .mesh_harmonics(1)[0];
    let got = json["mesh_harmonics"][0].as_f64().unwrap();
    assert!((got - want).abs() < 1e-12 * want);
    let rows = std::fs::read_to_string(out.join("ste.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, 1 + 1081 * 16);
    // The figure: a PNG, and an SVG with the two panels' axes in µm.
    let png = std::fs::read(out.join("ste.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let svg = std::fs::read_to_string(out.join("ste.svg")).unwrap();
    for label in ["STE [µm]", "amplitude [µm]", "mesh order", "mesh harmonics"] {
        assert!(svg.contains(label), "ste.svg lacks {label:?}");
    }
    // --no-plots: the same tables, no figure.
    let bare = dir.path().join("bare");
    let o = geardyn(&[
        "ste",
        "cases/paper-energy.toml",
        "--out",
        bare.to_str().unwrap(),
        "--samples",
        "16",
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["ste.csv", "ste_spectrum.csv", "ste.json"] {
        assert_eq!(
            std::fs::read(bare.join(f)).unwrap(),
            std::fs::read(out.join(f)).unwrap(),
            "{f}"
        );
    }
    assert!(!bare.join("ste.png").exists() && !bare.join("ste.svg").exists());
    // Bad input to `geardyn ste`: the key or flag named, exit 2, nothing written.
    for (extra, key) in [
        (
            vec!["--set", "pinion.tip_relief=2e-5"],
            "pinion.tip_relief_length",
        ),
        (
            vec!["--set", "gear.accuracy_grade=13"],
            "gear.accuracy_grade",
        ),
        (vec!["--samples", "4"], "--samples"),
    ] {
        let bad = dir.path().join("bad-ste");
        let mut args = vec![
            "ste",
            "cases/paper-energy.toml",
            "--out",
            bad.to_str().unwrap(),
        ];
        args.extend(&extra);
        let o = geardyn(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(key), "{extra:?}: {err}");
        assert!(!bad.exists(), "{extra:?}");
    }
    for (sets, key) in [
        (vec!["pinion.tip_relief=2e-5"], "pinion.tip_relief_length"),
        (vec!["pinion.tip_relief=2e-5", "pinion.tip_relief_length=0.5"], "pinion.tip_relief_length"),
        (vec!["gear.pitch_deviations=[1e-6, -1e-6]"], "gear.pitch_deviations"),
        (vec!["pinion.accuracy_grade=12"], "pinion.accuracy_grade"),
        (vec!["pinion.error_seed=3"], "pinion.error_seed"),
        (vec!["mesh.model=\"fourier\"", "mesh.fourier_fit_model=\"energy\"", "mesh.fourier_fit_harmonics=8", "pinion.tip_relief=1e-5"], "pinion.tip_relief"),
        (vec!["pinion.pitch_deviations=[5e-5, -5e-5, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]", "mesh.backlash=2e-5"], "mesh.backlash"),
    ] {
        let bad = dir.path().join("bad");
        let mut args = vec!["run", "cases/paper-energy.toml", "--out", bad.to_str().unwrap()];
        for s in &sets {
            args.extend(["--set", s]);
        }
        let o = geardyn(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{sets:?}: {err}");
        assert!(err.contains(key), "{sets:?}: {err}");
        assert!(!bad.exists(), "{sets:?}");
    }
    // The rectangular wave has no tooth pairs: the key is named (the gear's error keys too).
    let r = dir.path().join("r");
    let o = geardyn(&["ste", "cases/paper.toml", "--out", r.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("mesh.model"));
    let o = geardyn(&[
        "run",
        "cases/paper.toml",
        "--out",
        r.to_str().unwrap(),
        "--set",
        "pinion.tip_relief=1e-5",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("pinion.tip_relief"));
    assert!(!r.exists());
}

/// The period search knows the pitch deviations' period: a pinion's repeat after its 23 teeth,
/// both gears' after the hunting-tooth period, tip relief after every mesh period.
#[test]
fn pitch_deviations_set_the_longest_period() {
    use geardyn::sweep::steady::PeriodContext;
    for (sets, want) in [
        (vec!["pinion.accuracy_grade=6"], 23),
        (vec!["gear.accuracy_grade=6"], 47),
        (
            vec!["pinion.accuracy_grade=6", "gear.accuracy_grade=7"],
            1081,
        ),
        (
            vec!["pinion.tip_relief=1e-5", "pinion.tip_relief_length=1e-3"],
            1,
        ),
    ] {
        let sim = case(&sets).simulation().unwrap();
        assert_eq!(PeriodContext::of(&sim).longest_period(), want, "{sets:?}");
    }
}

/// A drivetrain-format case of cases/ with the energy model of cases/paper-energy.toml on
/// every mesh (steel, 20 mm face width, bores of 20 mm in the pinions and 40 mm in the gears):
/// cases/paper-drivetrain.toml gives the paper-energy pair in the drivetrain format.
fn energy_drivetrain(case: &str, dir: &std::path::Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("cases")
            .join(case),
    )
    .unwrap();
    let mut out = String::new();
    for line in text.lines() {
        let key = line.split('=').next().unwrap().trim();
        if ["single_tooth_stiffness", "double_tooth_stiffness", "model"].contains(&key)
            && !line.contains("\"pi\"")
            && !line.contains("constant")
            && !line.contains("balanced")
        {
            continue;
        }
        out.push_str(line);
        out.push('\n');
        if line.starts_with("[gears.") {
            let bore = if line.contains("pinion") {
                0.020
            } else {
                0.040
            };
            out.push_str(&format!(
                "face_width = 0.020\nyoungs_modulus = 206e9\npoissons_ratio = 0.3\n\
                 bore_diameter = {bore}\nprofile_shift = 0.0\ndedendum_coefficient = 1.25\n"
            ));
        }
        if line.starts_with("[meshes.") {
            out.push_str("model = \"energy\"\n");
        }
    }
    let path = dir.join(case);
    std::fs::write(&path, out).unwrap();
    path
}

/// CSV columns by name.
fn columns(path: &std::path::Path) -> std::collections::HashMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let names: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for l in lines {
        for (c, v) in cols.iter_mut().zip(l.split(',')) {
            c.push(v.parse().unwrap());
        }
    }
    names.into_iter().zip(cols).collect()
}

/// `geardyn ste` of a drivetrain-format case: each energy mesh under its static load, in files
/// named after it. The paper-energy pair written as a drivetrain (a motor of 50 N·m on the
/// pinion against a balanced load) gives the pair case's STE and spectrum to 1e-12, with a
/// grade-6 pinion and gear tip relief; `--mesh` selects it; a bad `--mesh` and a mesh without
/// the energy model are named, exit 2, nothing written.
#[test]
fn drivetrain_ste_equals_the_pair_ste() {
    let dir = tempfile::tempdir().unwrap();
    let dt = energy_drivetrain("paper-drivetrain.toml", dir.path());
    let errors = |prefix: &str| {
        [
            format!("{prefix}pinion.accuracy_grade=6"),
            format!("{prefix}gear.tip_relief=1.5e-5"),
            format!("{prefix}gear.tip_relief_length=1.5e-3"),
        ]
    };
    let ste = |case: &str, out: &std::path::Path, sets: &[String], extra: &[&str]| {
        let mut args = vec![
            "ste",
            case,
            "--out",
            out.to_str().unwrap(),
            "--samples",
            "16",
        ];
        for s in sets {
            args.extend(["--set", s.as_str()]);
        }
        args.extend(extra);
        geardyn(&args)
    };
    let p = dir.path().join("pair");
    let o = ste("cases/paper-energy.toml", &p, &errors(""), &["--no-plots"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (extra, tag) in [(&[][..], "all"), (&["--mesh", "mesh"][..], "one")] {
        let d = dir.path().join(tag);
        let o = ste(dt.to_str().unwrap(), &d, &errors("gears."), extra);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let mut names: Vec<String> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| n != ".geardyn-manifest.json")
            .collect();
        names.sort();
        assert_eq!(
            names,
            [
                "ste.mesh.csv",
                "ste.mesh.json",
                "ste.mesh.png",
                "ste.mesh.svg",
                "ste_spectrum.mesh.csv"
            ]
        );
        let json = |path: std::path::PathBuf| -> serde_json::Value {
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
        };
        let (jp, jd) = (json(p.join("ste.json")), json(d.join("ste.mesh.json")));
        let (fp, fd) = (jp["force"].as_f64().unwrap(), jd["force"].as_f64().unwrap());
        assert!((fp - fd).abs() < 1e-12 * fp, "force {fp} vs {fd}");
        assert_eq!(jd["period_mesh_cycles"], 1081);
        assert_eq!(jd["mesh"], "mesh");
        for (a, b, col) in [
            ("ste.csv", "ste.mesh.csv", "ste"),
            ("ste_spectrum.csv", "ste_spectrum.mesh.csv", "amplitude"),
        ] {
            let (cp, cd) = (columns(&p.join(a)), columns(&d.join(b)));
            assert_eq!(cp.len(), cd.len());
            for (name, x) in &cp {
                let y = &cd[name];
                assert_eq!(x.len(), y.len(), "{b} {name}");
                if name == col {
                    let scale = x.iter().map(|v| v.abs()).fold(0.0, f64::max);
                    let worst = x
                        .iter()
                        .zip(y)
                        .map(|(u, v)| (u - v).abs())
                        .fold(0.0, f64::max);
                    assert!(worst < 1e-12 * scale, "{b} {name}: {worst:e} of {scale:e}");
                } else {
                    assert_eq!(x, y, "{b} {name}");
                }
            }
        }
        // The pitch deviations and the relief are in it: not the error-free STE.
        let c = columns(&d.join("ste.mesh.csv"));
        let p2p = jd["ste"]["p2p"].as_f64().unwrap();
        assert!(p2p > 1e-5, "p2p {p2p}");
        assert_eq!(c["ste"].len(), 1081 * 16);
    }
    // Bad input: the flag or the key named, exit 2, nothing written.
    let bad = dir.path().join("bad");
    for (case, extra, key) in [
        (dt.to_str().unwrap(), vec!["--mesh", "stage2"], "--mesh"),
        ("cases/paper-drivetrain.toml", vec![], "meshes.mesh.model"),
        (
            "cases/paper-drivetrain.toml",
            vec!["--mesh", "mesh"],
            "meshes.mesh.model",
        ),
        (
            "cases/paper-energy.toml",
            vec!["--mesh", "stage2"],
            "--mesh",
        ),
    ] {
        let o = ste(case, &bad, &[], &extra);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{case} {extra:?}: {err}");
        assert!(err.contains(key), "{case} {extra:?}: {err}");
        assert!(!bad.exists());
    }
}

/// A drivetrain mesh without a static drive-flank load has no loaded STE: without torque
/// (the static solve leaves roundoff, 10⁻¹² N, on the mesh) and with the motor's 50 N·m reversed
/// (the static force is then −T1/r_b1 on the back flanks, r_b1 = m·z1·cos α/2) the mesh and its
/// force are named, exit 2, nothing written.
#[test]
fn a_drivetrain_mesh_without_static_drive_flank_load_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let dt = energy_drivetrain("paper-drivetrain.toml", dir.path());
    let bad = dir.path().join("bad");
    let rb1 = 0.5 * 2.5e-3 * 23.0 * 20f64.to_radians().cos();
    for (torque, why) in [(0.0, "unloaded"), (-50.0, "on its back flanks")] {
        let set = format!("motors.motor.torque={torque}");
        let o = geardyn(&[
            "ste",
            dt.to_str().unwrap(),
            "--out",
            bad.to_str().unwrap(),
            "--samples",
            "8",
            "--set",
            &set,
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{set}: {err}");
        assert!(
            err.contains("mesh \"mesh\" has no static drive-flank load") && err.contains(why),
            "{set}: {err}"
        );
        let force: f64 = err
            .split("static mesh force ")
            .nth(1)
            .and_then(|s| s.split(" N").next())
            .unwrap_or_else(|| panic!("{set}: no force in {err}"))
            .parse()
            .unwrap();
        if torque == 0.0 {
            assert!(force.abs() < 1e-6, "{set}: {force} N");
        } else {
            let want = torque / rb1;
            assert!(
                (force - want).abs() < 1e-6 * want.abs(),
                "{force} vs {want}"
            );
        }
        assert!(!bad.exists(), "{set}");
    }
}

/// Two stages, each mesh under its own static load: the drum's 1500 N·m gives stage 2 the
/// force 1500/r_b(gear2) and stage 1, through the intermediate shaft, 1500·(19/71)/r_b(gear1)
/// (r_b = m·z·cos α/2); each mesh's STE over its own hunting-tooth period, in files named
/// after it; `--mesh stage2` writes only its files, with the same numbers.
#[test]
fn each_mesh_of_a_drivetrain_has_its_static_load() {
    let dir = tempfile::tempdir().unwrap();
    let dt = energy_drivetrain("two-stage.toml", dir.path());
    let run = |out: &std::path::Path, extra: &[&str]| {
        let mut args = vec![
            "ste",
            dt.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--samples",
            "8",
            "--no-plots",
        ];
        args.extend(extra);
        let o = geardyn(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let all = dir.path().join("all");
    run(&all, &[]);
    let cos = 20f64.to_radians().cos();
    let rb = |m: f64, z: f64| m * z * cos / 2.0;
    let json = |path: std::path::PathBuf| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    };
    for (mesh, force, period) in [
        ("stage1", 1500.0 * 19.0 / 71.0 / rb(3e-3, 67.0), 21 * 67),
        ("stage2", 1500.0 / rb(4e-3, 71.0), 19 * 71),
    ] {
        let j = json(all.join(format!("ste.{mesh}.json")));
        let f = j["force"].as_f64().unwrap();
        assert!((f - force).abs() < 1e-9 * force, "{mesh}: {f} vs {force}");
        assert_eq!(j["period_mesh_cycles"], period, "{mesh}");
        assert_eq!(j["mesh"], mesh);
        let rows = std::fs::read_to_string(all.join(format!("ste.{mesh}.csv")))
            .unwrap()
            .lines()
            .count();
        assert_eq!(rows, 1 + period * 8, "{mesh}");
    }
    let one = dir.path().join("one");
    run(&one, &["--mesh", "stage2"]);
    let mut names: Vec<String> = std::fs::read_dir(&one)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n != ".geardyn-manifest.json")
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "ste.stage2.csv",
            "ste.stage2.json",
            "ste_spectrum.stage2.csv"
        ]
    );
    for f in &names {
        assert_eq!(
            std::fs::read(one.join(f)).unwrap(),
            std::fs::read(all.join(f)).unwrap(),
            "{f}"
        );
    }
}
