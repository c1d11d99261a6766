//! The report text as [`Block`]s, one function per section.
//!
//! Paragraphs and table cells are Markdown (`code`, *emphasis*, **bold**); the renderers in
//! [`super::render`] escape what Markdown would misread (a `|` inside a table cell).

use super::figures::fmt_rev;
use super::{fam_name, rho_label, UM};
use crate::paper::{eccentric_part, fmt_g, RunResult, StudyResult, Verdict, WindowPolicy};
use geardyn_core::case::CaseFile;
use std::fmt::Write as _;

/// One block of the report.
#[derive(Debug, Clone)]
pub enum Block {
    /// Heading of level 1–3.
    Heading(u8, String),
    /// Paragraph (Markdown inline markup: `code`, *emphasis*, **bold**).
    Para(String),
    /// Table: header and rows (cells with the same inline markup).
    Table(Vec<String>, Vec<Vec<String>>),
    /// Image: file name and caption.
    Image(String, String),
}

fn f4(x: f64) -> String {
    format!("{x:.4}")
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

fn stats_row(label: String, r: &RunResult, ecc: Option<f64>) -> Vec<String> {
    let s = r.stats;
    vec![
        label,
        f4(s.min * UM),
        f4(s.max * UM),
        f4(s.mean * UM),
        f4(s.p2p * UM),
        f4(s.rms * UM),
        ecc.map_or("—".into(), |a| f4(a * UM)),
    ]
}

fn stats_header(first: &str) -> Vec<String> {
    strings(&[
        first,
        "min [µm]",
        "max [µm]",
        "mean [µm]",
        "p2p [µm]",
        "RMS [µm]",
        "eccentric part amplitude [µm]",
    ])
}

fn verdict_badge(v: Verdict) -> String {
    format!("**{}**", v.text())
}

/// Where the value of each key of the paper case comes from: the paper, or the defaults of
/// `docs/model.md` §6 where the paper is silent, or a derived value.
fn provenance(key: &str) -> &'static str {
    match key {
        "pinion.inertia" | "gear.inertia" => "docs/model.md §6: ½·m·r² on the pitch radius",
        "load.input_speed_rpm" => "docs/model.md §6: 3000 rpm",
        "mesh.damping_ratio" => "docs/model.md §6: ξ_m = 0.10",
        "bearings.stiffness" | "bearings.damping" => {
            "Table 1; docs/model.md §6: on x and y of both gears"
        }
        k if k.starts_with("bearings.") => "docs/model.md §6: per-axis value from the common one",
        "load.gravity" => "docs/model.md §6: 9.81 m/s², torque included",
        "simulation.initial_state" => "docs/model.md §6: static equilibrium at k̄",
        "simulation.transient" => "docs/model.md §6: 0.02 s discarded",
        "simulation.duration" => "docs/model.md §6 (the study rounds it up to whole revolutions)",
        "simulation.samples_per_mesh_period" => "docs/model.md §7: output grid",
        "load.output_torque" => "docs/model.md §2: T1·R2/R1 (derived)",
        "geometry.contact_ratio" => "docs/model.md §4: involute geometry (derived)",
        "geometry.addendum_coefficient" => "docs/model.md §4: h_a = 1",
        "mesh.model" => "paper: rectangular wave",
        "mesh.phase" => "paper: driven by ω1·t",
        "pinion.teeth"
        | "gear.teeth"
        | "pinion.mass"
        | "gear.mass"
        | "geometry.module"
        | "geometry.pressure_angle_deg"
        | "load.input_torque" => "Table 1",
        "mesh.single_tooth_stiffness" | "mesh.double_tooth_stiffness" => "paper §2",
        "mesh.backlash" => "paper eq. (2)",
        k if k.contains("eccentricity") => "set per run by the study",
        k if k.starts_with("simulation.") => "geardyn default",
        _ => "",
    }
}

fn show_value(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("\"{s}\""),
        toml::Value::Float(f) => fmt_g(*f),
        other => other.to_string(),
    }
}

/// The report as blocks.
pub fn report_blocks(s: &StudyResult, wall_seconds: Option<f64>) -> Vec<Block> {
    let mut b = Vec::new();
    intro(s, wall_seconds, &mut b);
    claims(s, &mut b);
    windows(s, &mut b);
    levels(s, &mut b);
    phases(s, &mut b);
    spectrum(s, &mut b);
    eccentric(s, &mut b);
    scaling(s, &mut b);
    resonances(s, &mut b);
    separation(s, &mut b);
    parameters(s, &mut b);
    b
}

fn intro(s: &StudyResult, wall_seconds: Option<f64>, b: &mut Vec<Block>) {
    b.push(Block::Heading(
        1,
        format!("geardyn paper study — case \"{}\"", s.case),
    ));
    b.push(Block::Para(format!(
        "Reproduction of \"Analysis of dynamic characteristics of gear systems with mass eccentricity\" (Figs. 3–6) with geardyn {}, from `{}`. The model, its conventions and the corrections of the printed paper are in `docs/model.md` of the geardyn repository. {} runs{}. DTE values are in µm; the CSV files hold SI units (m, s, Hz).",
        env!("CARGO_PKG_VERSION"),
        s.source,
        s.runs,
        wall_seconds.map_or(String::new(), |w| format!(", wall time {w:.1} s for the whole study (runs, figures, report)"))
    )));
}

fn claims(s: &StudyResult, b: &mut Vec<Block>) {
    b.push(Block::Heading(2, "The paper's claims".into()));
    let names = [
        "1. The larger the eccentricity, the larger the vibration amplitude.",
        "2. With ρ = 0 the DTE is a stable periodic motion.",
        "3. The initial eccentricity phase does not affect the maximum and minimum DTE.",
    ];
    let rows = names
        .iter()
        .zip(&s.claims)
        .map(|(n, j)| vec![n.to_string(), verdict_badge(j.verdict)])
        .collect();
    b.push(Block::Table(
        strings(&["claim", "verdict (both gears)"]),
        rows,
    ));
    let t = s.tolerances;
    b.push(Block::Para(format!(
        "How the verdicts are computed (tolerances stated here, applied by code): \
claim 1 — the DTE peak-to-peak (p2p) and the eccentric part's p2p at ρ = 0, 1, 3 mm; a step smaller than {:.0e} × the ρ = 0 p2p counts as no change; *holds* if both rise at every step, *approximately* if the eccentric part rises and the DTE p2p does not fall. \
claim 2 — residual r = max_k |δ(t_k + T_m) − δ(t_k)| of the ρ = 0 run, in metres; *holds* if r ≤ {:.0e} × its DTE p2p **or** r ≤ {} × `simulation.atol` (= {:.0e} m), *approximately* if r ≤ {:.0e} × p2p or r ≤ {} × atol. The absolute floor judges a constant DTE (e.g. `mesh.model = \"constant\"`), whose p2p is integration noise alone: relative to that p2p any residual is of order 1, while the noise itself stays at 10–16 × atol in runs at atol = 1e-14 … 1e-10 m. \
claim 3 — the spread over β of max DTE and of min DTE (ρ = 3 mm), the larger divided by how far the eccentricity moves the extremes at all (largest |max_β − max_0| or |min_β − min_0|); *holds* if ≤ {}, *approximately* if ≤ {}. \
The verdict over both gears is the weaker of the two.",
        t.claim1_change,
        t.claim2_holds,
        t.claim2_atol_holds,
        s.atol,
        t.claim2_approx,
        t.claim2_atol_approx,
        t.claim3_holds,
        t.claim3_approx
    )));
    let mut rows = Vec::new();
    for fam in &s.families {
        for (c, j) in [(1, &fam.claim1), (2, &fam.claim2), (3, &fam.claim3)] {
            rows.push(vec![
                format!("{c}"),
                fam_name(fam.family).into(),
                j.verdict.text().into(),
                j.reason.clone(),
            ]);
        }
    }
    b.push(Block::Table(
        strings(&["claim", "eccentric gear", "verdict", "numbers"]),
        rows,
    ));
}

fn transient(s: &StudyResult) -> f64 {
    s.resolved
        .get("simulation")
        .and_then(|t| t.get("transient"))
        .and_then(|v| v.as_float())
        .unwrap_or(f64::NAN)
}

fn windows(s: &StudyResult, b: &mut Vec<Block>) {
    let d = &s.derived;
    b.push(Block::Heading(2, "Windows".into()));
    let policy = match s.window {
        WindowPolicy::WholeRevolutions => "the smallest whole number of revolutions of the eccentric gear that covers `simulation.duration`",
        WindowPolicy::AsGiven => "`simulation.duration` as given (**not** rounded to whole revolutions; the claims need whole revolutions)",
    };
    let teeth = |i: usize| (d.rotation_period[i] / d.mesh_period).round() as usize;
    let mut txt = format!(
        "Each family's kept window is {policy}, after the {} s transient. One pinion revolution is {} mesh periods, one gear revolution {}; with {} samples per mesh period the grid holds whole revolutions exactly, so the spectra need no window function. ",
        fmt_g(transient(s)),
        teeth(0),
        teeth(1),
        s.families[0].levels[0].t.len() as f64 / (s.families[0].window / d.mesh_period)
    );
    for fam in &s.families {
        let _ = write!(
            txt,
            "{} eccentric: {:.6} s = {} {} revolutions ({:.3} mesh periods, {} samples). ",
            fam_name(fam.family),
            fam.window,
            fmt_rev(fam.revolutions),
            fam_name(fam.family),
            fam.window / d.mesh_period,
            fam.levels[0].t.len()
        );
    }
    txt.push_str("In each family only that gear is eccentric (the other gear's ρ is set to 0).");
    b.push(Block::Para(txt));
}

/// Figs. 3–4: the DTE at ρ = 0, 1, 3 mm.
fn levels(s: &StudyResult, b: &mut Vec<Block>) {
    for (fam, num) in s.families.iter().zip([3, 4]) {
        b.push(Block::Heading(
            2,
            format!("Fig. {num}: {} eccentricity", fam_name(fam.family)),
        ));
        b.push(Block::Image(
            format!("fig{num}.png"),
            format!(
                "Fig. {num}: DTE for ρ{} = 0, 1, 3 mm; data in fig{num}.csv",
                fam.family.index()
            ),
        ));
        let rows = fam
            .levels
            .iter()
            .enumerate()
            .map(|(j, r)| {
                let ecc = (j > 0).then(|| fam.eccentric_parts[j - 1].amplitude);
                stats_row(rho_label(fam.family, r.spec.eccentricity), r, ecc)
            })
            .collect();
        b.push(Block::Table(stats_header("run"), rows));
    }
}

/// Figs. 5–6: max and min DTE against the initial phase β.
fn phases(s: &StudyResult, b: &mut Vec<Block>) {
    for (fam, num) in s.families.iter().zip([5, 6]) {
        let i = fam.family.index();
        b.push(Block::Heading(
            2,
            format!("Fig. {num}: {} eccentricity phase", fam_name(fam.family)),
        ));
        b.push(Block::Image(
            format!("fig{num}.png"),
            format!("Fig. {num}: max and min DTE against β{i}; data in fig{num}.csv"),
        ));
        let zero = &fam.levels[0];
        let rows = fam
            .phases
            .iter()
            .map(|r| {
                let e = eccentric_part(r, zero, fam.rotation_frequency)
                    .ok()
                    .map(|p| p.amplitude);
                stats_row(format!("β{i} = {}°", r.spec.phase_deg), r, e)
            })
            .collect();
        b.push(Block::Table(
            stats_header(&rho_label(fam.family, fam.phases[0].spec.eccentricity)),
            rows,
        ));
        b.push(Block::Para(format!(
            "Claim 3 ({}): {} — {}",
            fam_name(fam.family),
            fam.claim3.verdict.text(),
            fam.claim3.reason
        )));
    }
    b.push(Block::Image(
        "fig5_6_bars.png".into(),
        "Figs. 5–6 drawn as the paper does (bars from 0): at this scale the extremes look equal"
            .into(),
    ));
}

fn spectrum(s: &StudyResult, b: &mut Vec<Block>) {
    b.push(Block::Heading(
        2,
        "DTE spectrum: mesh harmonics and eccentric sidebands".into(),
    ));
    b.push(Block::Image(
        "spectrum.png".into(),
        "One-sided amplitude spectra of the DTE for ρ = 0 and 3 mm; data in spectrum.csv".into(),
    ));
    for fam in &s.families {
        let i = fam.family.index();
        let pair = |a: [f64; 2]| format!("{:.3e} / {:.3e}", a[0] * UM, a[1] * UM);
        let rows = fam
            .lines
            .iter()
            .map(|l| {
                vec![
                    format!("{}", l.k),
                    format!("{:.1}", l.frequency),
                    format!("{:.4e}", l.harmonic[0] * UM),
                    format!("{:.4e}", l.harmonic[1] * UM),
                    pair([l.lower_sideband[0], l.upper_sideband[0]]),
                    pair([l.lower_sideband[1], l.upper_sideband[1]]),
                ]
            })
            .collect();
        b.push(Block::Para(format!(
            "{} eccentric, f_r{i} = {:.3} Hz, bin width {:.3} Hz:",
            fam_name(fam.family),
            fam.rotation_frequency,
            fam.spectra[0].bin_width()
        )));
        b.push(Block::Table(
            vec![
                "k".into(),
                "k·f_m [Hz]".into(),
                "A(k·f_m), ρ = 0 [µm]".into(),
                "A(k·f_m), ρ = 3 mm [µm]".into(),
                format!("A(k·f_m ∓ f_r{i}), ρ = 0 [µm]"),
                format!("A(k·f_m ∓ f_r{i}), ρ = 3 mm [µm]"),
            ],
            rows,
        ));
    }
}

fn eccentric(s: &StudyResult, b: &mut Vec<Block>) {
    b.push(Block::Heading(2, "Eccentric part δ_ρ(t) − δ_0(t)".into()));
    b.push(Block::Image(
        "eccentric_part.png".into(),
        "The eccentric part of the DTE on the common grid; data in eccentric_part.csv".into(),
    ));
    let mut rows = Vec::new();
    for fam in &s.families {
        for p in &fam.eccentric_parts {
            rows.push(vec![
                format!(
                    "{} {}",
                    fam_name(fam.family),
                    rho_label(fam.family, p.eccentricity)
                ),
                f4(p.stats.min * UM),
                f4(p.stats.max * UM),
                f4(p.stats.mean * UM),
                f4(p.stats.p2p * UM),
                f4(p.stats.rms * UM),
                f4(p.amplitude * UM),
                f4(p.rotation_line * UM),
            ]);
        }
    }
    b.push(Block::Table(
        strings(&[
            "run",
            "min [µm]",
            "max [µm]",
            "mean [µm]",
            "p2p [µm]",
            "RMS [µm]",
            "amplitude (p2p/2) [µm]",
            "line at f_rot [µm]",
        ]),
        rows,
    ));
}

fn scaling(s: &StudyResult, b: &mut Vec<Block>) {
    b.push(Block::Heading(
        2,
        "How the eccentric effect scales with ρ".into(),
    ));
    b.push(Block::Image(
        "scaling.png".into(),
        "Amplitude of the eccentric part against ρ with the power-law fit; data in scaling.csv"
            .into(),
    ));
    let rows = s
        .families
        .iter()
        .filter_map(|fam| {
            fam.fit.map(|f| {
                vec![
                    fam_name(fam.family).into(),
                    format!("{:.4}", f.exponent),
                    format!("{:.6}", f.exponent_r2),
                    format!("{:.4}", f.slope * 1e3),
                    format!("{:.6}", f.slope_r2),
                ]
            })
        })
        .collect();
    b.push(Block::Table(
        strings(&[
            "eccentric gear",
            "exponent p (A ∝ ρ^p)",
            "R² (log–log)",
            "slope A/ρ [µm/mm]",
            "R² (line through 0)",
        ]),
        rows,
    ));
    b.push(Block::Para(format!(
        "Fit levels ρ = {} mm; amplitude A = (max − min)/2 of δ_ρ − δ_0.",
        s.families[0]
            .fit_parts
            .iter()
            .map(|p| fmt_g(p.eccentricity * 1e3))
            .collect::<Vec<_>>()
            .join(", ")
    )));
}

fn resonances(s: &StudyResult, b: &mut Vec<Block>) {
    let d = &s.derived;
    b.push(Block::Heading(
        2,
        "Natural frequencies near mesh harmonics".into(),
    ));
    b.push(Block::Para(format!(
        "Modes of the pair linearised in contact at k̄ = {:.4e} N/m (ρ = 0): {}. Mesh frequency f_m = {:.1} Hz. Harmonics k·f_m within ±{:.0} % of a mode:",
        d.mean_mesh_stiffness,
        s.modes.iter().map(|(f, m)| format!("{f:.1} Hz (mesh energy share {m:.3})")).collect::<Vec<_>>().join(", "),
        d.mesh_frequency,
        s.resonance_band * 100.0
    )));
    let rows: Vec<Vec<String>> = s
        .near_resonances
        .iter()
        .map(|n| {
            vec![
                format!("{}", n.mode),
                format!("{:.1}", n.natural_frequency),
                format!("{:.3}", n.mesh_energy_fraction),
                format!("{}", n.k),
                format!("{:.1}", n.harmonic_frequency),
                format!("{:+.1} %", n.offset * 100.0),
            ]
        })
        .collect();
    if rows.is_empty() {
        b.push(Block::Para("None.".into()));
        return;
    }
    b.push(Block::Table(
        strings(&[
            "mode",
            "f_n [Hz]",
            "mesh energy share",
            "k",
            "k·f_m [Hz]",
            "offset (k·f_m − f_n)/f_n",
        ]),
        rows,
    ));
    b.push(Block::Para("A mode with a mesh energy share near 0 (a bearing mode with no mesh deflection) is hardly excited by the mesh; the share says how strongly the DTE excites it.".into()));
}

fn separation(s: &StudyResult, b: &mut Vec<Block>) {
    b.push(Block::Heading(2, "Do the teeth separate?".into()));
    b.push(Block::Para(if s.crossings_total == 0 {
        format!(
            "No. Over all {} runs (transient included) the integrator located no crossing of |δ| = b0 = {} µm; the smallest DTE in any kept window is b0 + {:.4} µm.",
            s.runs,
            s.backlash * UM,
            s.min_contact_margin * UM
        )
    } else {
        let runs: Vec<String> = s
            .families
            .iter()
            .flat_map(|f| f.levels.iter().chain(&f.phases))
            .filter(|r| r.crossings_total > 0)
            .map(|r| format!("{} ({} crossings, {} in the window)", r.spec.label(), r.crossings_total, r.crossings_window))
            .collect();
        format!(
            "Yes: {} located crossings of |δ| = b0 = {} µm over all runs; smallest DTE − b0 = {:.4} µm. Runs: {}.",
            s.crossings_total,
            s.backlash * UM,
            s.min_contact_margin * UM,
            runs.join("; ")
        )
    }));
    let mut rows = Vec::new();
    for fam in &s.families {
        for r in fam.levels.iter().take(1).chain(fam.levels.last()) {
            rows.push(vec![
                r.spec.label(),
                format!("{:.2e}", r.mesh_period_residual_m),
                format!("{:.2e}", r.mesh_period_residual),
                if r.revolution_residual.is_nan() {
                    "—".into()
                } else {
                    format!("{:.2e}", r.revolution_residual)
                },
                r.poincare.clone(),
            ]);
        }
    }
    b.push(Block::Para("Periodicity of the response (residual of a shift by one mesh period, in metres and relative to the DTE p2p, and by one revolution of the eccentric gear, relative to the DTE p2p; Poincaré section once per mesh period):".into()));
    b.push(Block::Table(
        strings(&[
            "run",
            "mesh-period residual [m]",
            "mesh-period residual / p2p",
            "revolution residual / p2p",
            "Poincaré (per T_m)",
        ]),
        rows,
    ));
}

fn parameters(s: &StudyResult, b: &mut Vec<Block>) {
    b.push(Block::Heading(2, "Parameters".into()));
    b.push(Block::Para("Every key of the resolved base case (SI units; `_deg` in degrees, `_rpm` in rpm), with where its value comes from. A value that differs from `cases/paper.toml` is marked “(override)”.".into()));
    b.push(Block::Table(
        strings(&["key", "value", "source"]),
        parameter_rows(s),
    ));
    let d = &s.derived;
    b.push(Block::Para(format!(
        "Derived: base radii {:.4} / {:.4} mm, contact ratio {:.5}, mean stiffness k̄ = {:.5e} N/m, mean mesh damping {:.3} N·s/m, mesh frequency {:.1} Hz, rotation frequencies {:.3} / {:.3} Hz, static mesh force {:.2} N, static deflection {:.4} µm.",
        d.base_radius[0] * 1e3,
        d.base_radius[1] * 1e3,
        d.contact_ratio,
        d.mean_mesh_stiffness,
        d.mean_mesh_damping,
        d.mesh_frequency,
        d.rotation_frequency[0],
        d.rotation_frequency[1],
        d.static_mesh_force,
        d.static_deflection * UM
    )));
    b.push(Block::Para("Files: fig3–fig6, fig5_6_bars, spectrum, eccentric_part, scaling (.svg and .png); fig3.csv … fig6.csv, spectrum.csv, eccentric_part.csv, scaling.csv; study.json (every number above).".into()));
}

fn parameter_rows(s: &StudyResult) -> Vec<Vec<String>> {
    let paper = CaseFile::paper().resolved_table().ok();
    let mut rows = Vec::new();
    for (section, table) in &s.resolved {
        let toml::Value::Table(t) = table else {
            continue;
        };
        for (k, v) in t {
            let key = format!("{section}.{k}");
            let differs = paper
                .as_ref()
                .and_then(|p| p.get(section).and_then(|x| x.get(k)))
                .is_some_and(|pv| pv != v);
            rows.push(vec![
                format!("`{key}`"),
                format!(
                    "{}{}",
                    show_value(v),
                    if differs { " (override)" } else { "" }
                ),
                provenance(&key).into(),
            ]);
        }
    }
    rows
}
