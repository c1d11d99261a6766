//! The paper's study: eccentricity ρ and its initial phase β on one gear at a time, run in
//! parallel, and the three claims of the paper judged from the numbers.
//!
//! # Runs
//! Two *families*, one per eccentric gear (the other gear's eccentricity is set to 0). Each
//! family runs ρ = 0 (the reference δ₀), the paper's ρ = 1 and 3 mm, the extra levels of the
//! scaling fit, and ρ = 3 mm with β = 60°, 120°, …, 300° (β = 0° is the ρ = 3 mm run).
//!
//! # Window
//! The paper's claims hold only over whole revolutions of the eccentric gear (its section 3).
//! With [`WindowPolicy::WholeRevolutions`] (the default) each family's kept window is the
//! smallest whole number of revolutions of its eccentric gear that covers the case's
//! `simulation.duration`: `n_rev·z_i·T_m`. One pinion revolution is 23 mesh periods, one gear
//! revolution 47, so with N samples per mesh period the window holds exactly `n_rev·z_i·N`
//! samples (docs/model.md §7 grid), and the mesh harmonics and the eccentric lines k·f_m ± f_rot all
//! fall on spectral bins (rectangular window, no leakage). For the paper case (0.08 s) that is
//! 4 pinion revolutions (92 T_m) and 2 gear revolutions (94 T_m = 0.0817 s).
//! [`WindowPolicy::AsGiven`] keeps the case's duration unchanged (to show what a window of
//! partial revolutions does to the claims).
//!
//! # Verdicts
//! Each claim is judged by a pure function of the numbers ([`judge_claim1`], [`judge_claim2`],
//! [`judge_claim3`]) against the [`Tolerances`], which the report states.

use geardyn_core::analysis::{amplitude_spectrum, AnalysisError, SignalStats, Spectrum, Window};
use geardyn_core::case::{Case, CaseError, CaseFile};
use geardyn_core::drivetrain::Assembly;
use geardyn_core::dynamics::DerivedQuantities;
use geardyn_core::mesh::Contact;
use geardyn_core::simulation::{Recorder, Simulation};
use rayon::prelude::*;
use serde::Serialize;
use toml::Value;

/// Which gear carries the eccentricity in a family of runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Eccentric {
    /// The driving pinion (index 1): the paper's Figs. 3 and 5.
    Pinion,
    /// The driven gear (index 2): the paper's Figs. 4 and 6.
    Gear,
}

impl Eccentric {
    /// Both families, pinion first.
    pub const BOTH: [Eccentric; 2] = [Eccentric::Pinion, Eccentric::Gear];

    /// Case-file section name (`pinion` / `gear`).
    pub fn section(self) -> &'static str {
        match self {
            Eccentric::Pinion => "pinion",
            Eccentric::Gear => "gear",
        }
    }
    /// The other gear.
    pub fn other(self) -> Eccentric {
        match self {
            Eccentric::Pinion => Eccentric::Gear,
            Eccentric::Gear => Eccentric::Pinion,
        }
    }
    /// Symbol subscript: 1 for the pinion, 2 for the gear.
    pub fn index(self) -> usize {
        match self {
            Eccentric::Pinion => 1,
            Eccentric::Gear => 2,
        }
    }
}

/// How long each family's kept window is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum WindowPolicy {
    /// Smallest whole number of revolutions of the eccentric gear covering `simulation.duration`.
    WholeRevolutions,
    /// `simulation.duration` as given (may cut a revolution).
    AsGiven,
}

impl WindowPolicy {
    /// Every policy, in the order of `--window`'s list.
    pub const ALL: [WindowPolicy; 2] = [WindowPolicy::WholeRevolutions, WindowPolicy::AsGiven];
    /// Name of the policy (`whole-revolutions`, `as-given`).
    pub fn name(self) -> &'static str {
        match self {
            WindowPolicy::WholeRevolutions => "whole-revolutions",
            WindowPolicy::AsGiven => "as-given",
        }
    }
    /// What the policy does, for a help text.
    pub fn help(self) -> &'static str {
        match self {
            WindowPolicy::WholeRevolutions => {
                "smallest whole number of revolutions of the eccentric gear covering simulation.duration"
            }
            WindowPolicy::AsGiven => "simulation.duration as given (may cut a revolution)",
        }
    }
}

/// Tolerances of the three verdicts (all relative, [-]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerances {
    /// Claim 1: a change of DTE peak-to-peak or of the eccentric part's peak-to-peak smaller
    /// than this fraction of the ρ = 0 DTE peak-to-peak counts as "no change".
    pub claim1_change: f64,
    /// Claim 2 holds if the ρ = 0 DTE repeats after one mesh period to within this fraction of
    /// its peak-to-peak (max_k |δ(t_k + T_m) − δ(t_k)| / p2p) …
    pub claim2_holds: f64,
    /// … and holds approximately within this one.
    pub claim2_approx: f64,
    /// Claim 2 also holds if the residual max_k |δ(t_k + T_m) − δ(t_k)| is at most this many
    /// times `simulation.atol` [m], whatever the p2p: a constant (or numerically constant) DTE
    /// has a p2p made of integration noise alone, which no fraction of itself can judge. The
    /// noise of a constant-stiffness run is 10–16 atol (measured for atol = 1e-14 … 1e-10 m).
    pub claim2_atol_holds: f64,
    /// … and holds approximately within this many times `simulation.atol`.
    pub claim2_atol_approx: f64,
    /// Claim 3 holds if the spread over β of max DTE and of min DTE is at most this fraction of
    /// how far the eccentricity moves the extremes at all (the largest |max_ρ − max_0| or
    /// |min_ρ − min_0| over β) …
    pub claim3_holds: f64,
    /// … and holds approximately within this one.
    pub claim3_approx: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            claim1_change: 1e-3,
            claim2_holds: 1e-3,
            claim2_approx: 1e-2,
            claim2_atol_holds: 100.0,
            claim2_atol_approx: 1000.0,
            claim3_holds: 0.05,
            claim3_approx: 0.25,
        }
    }
}

/// What the study runs.
#[derive(Debug, Clone)]
pub struct StudyConfig {
    /// The base case (overrides applied); the study sets only ρ, β of both gears and the duration.
    pub base: CaseFile,
    /// Window of each family.
    pub window: WindowPolicy,
    /// Verdict tolerances.
    pub tolerances: Tolerances,
    /// Eccentricities of Figs. 3–4 [m], ascending, the first 0.
    pub levels: Vec<f64>,
    /// Eccentricity of Figs. 5–6 [m].
    pub phase_study_eccentricity: f64,
    /// Initial phases of Figs. 5–6 [deg].
    pub phases_deg: Vec<f64>,
    /// Eccentricities of the scaling fit [m] (all > 0).
    pub fit_levels: Vec<f64>,
    /// Natural frequencies within this fraction of a mesh harmonic are reported as near it [-].
    pub resonance_band: f64,
    /// Harmonics of the mesh frequency marked and tabulated in the spectra.
    pub harmonics: usize,
}

impl StudyConfig {
    /// The paper's study on `base`: ρ = 0, 1, 3 mm; β = 0°…300° step 60° at 3 mm; the fit on
    /// 0.5, 1, 2, 3, 4, 5 mm; whole revolutions; ±10 % resonance band; 5 harmonics.
    pub fn paper(base: CaseFile) -> Self {
        StudyConfig {
            base,
            window: WindowPolicy::WholeRevolutions,
            tolerances: Tolerances::default(),
            levels: vec![0.0, 1e-3, 3e-3],
            phase_study_eccentricity: 3e-3,
            phases_deg: (0..6).map(|i| 60.0 * i as f64).collect(),
            fit_levels: vec![0.5e-3, 1e-3, 2e-3, 3e-3, 4e-3, 5e-3],
            resonance_band: 0.10,
            harmonics: 5,
        }
    }
}

/// Why the study failed.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The base case or an override the study applies is invalid.
    #[error("{0}")]
    Case(#[from] CaseError),
    /// A run failed.
    #[error("run {run}: {source}")]
    Integration {
        /// Which run.
        run: String,
        /// Why.
        source: geardyn_core::simulation::RunError,
    },
    /// A run produced samples that cannot be analysed.
    #[error("run {run}: {source}")]
    Analysis {
        /// Which run.
        run: String,
        /// Why.
        source: AnalysisError,
    },
    /// The configuration is inconsistent.
    #[error("study configuration: {0}")]
    Config(String),
}

/// One run of the study.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RunSpec {
    /// Eccentric gear.
    pub family: Eccentric,
    /// Its eccentricity ρ [m].
    pub eccentricity: f64,
    /// Its initial eccentricity phase β [deg].
    pub phase_deg: f64,
}

impl RunSpec {
    /// Short label, e.g. `pinion ρ1=3 mm β1=60°`.
    pub fn label(&self) -> String {
        let i = self.family.index();
        format!(
            "{} ρ{i}={} mm β{i}={}°",
            self.family.section(),
            fmt_g(self.eccentricity * 1e3),
            fmt_g(self.phase_deg)
        )
    }
}

/// A run's results.
#[derive(Debug, Clone, Serialize)]
pub struct RunResult {
    /// What was run.
    pub spec: RunSpec,
    /// Sample times of the kept window [s].
    #[serde(skip)]
    pub t: Vec<f64>,
    /// DTE δ on the grid [m].
    #[serde(skip)]
    pub dte: Vec<f64>,
    /// DTE statistics over the window [m].
    pub stats: SignalStats,
    /// max_k |δ(t_k + T_m) − δ(t_k)| / p2p [-]: 0 for a T_m-periodic response.
    pub mesh_period_residual: f64,
    /// max_k |δ(t_k + T_m) − δ(t_k)| [m] (the same residual, not divided by the p2p).
    pub mesh_period_residual_m: f64,
    /// The same after one revolution of the eccentric gear (NaN if the window is shorter) [-].
    pub revolution_residual: f64,
    /// Periodicity of the once-per-mesh-period Poincaré section (δ, δ̇), e.g. "1T".
    pub poincare: String,
    /// Located backlash crossings over the whole run, transient included.
    pub crossings_total: usize,
    /// Located crossings inside the kept window.
    pub crossings_window: usize,
    /// Samples of the window with the teeth not in drive-flank contact.
    pub samples_out_of_contact: usize,
    /// Integrator accepted steps.
    pub steps: u64,
}

/// Statistics of the eccentric part e(t) = δ_ρ(t) − δ₀(t) [m].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EccentricPart {
    /// Eccentricity ρ [m].
    pub eccentricity: f64,
    /// Statistics of e over the window [m].
    pub stats: SignalStats,
    /// Amplitude (max − min)/2 [m].
    pub amplitude: f64,
    /// Spectral amplitude of e at the eccentric gear's rotation frequency [m].
    pub rotation_line: f64,
}

/// One mesh harmonic and its sidebands in the DTE spectrum [m].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HarmonicLine {
    /// Harmonic number k.
    pub k: usize,
    /// k·f_m [Hz].
    pub frequency: f64,
    /// Amplitude at k·f_m for ρ = 0 and for ρ = ρ_max of Figs. 3–4 [m].
    pub harmonic: [f64; 2],
    /// Amplitude at k·f_m − f_rot for ρ = 0 and ρ_max [m].
    pub lower_sideband: [f64; 2],
    /// Amplitude at k·f_m + f_rot for ρ = 0 and ρ_max [m].
    pub upper_sideband: [f64; 2],
}

/// Power-law and linear fits of the eccentric part's amplitude against ρ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ScalingFit {
    /// Exponent p of A = c·ρ^p (least squares on log A, log ρ) [-].
    pub exponent: f64,
    /// Coefficient of determination of the log–log fit [-].
    pub exponent_r2: f64,
    /// Slope s of A = s·ρ through the origin [m/m].
    pub slope: f64,
    /// Coefficient of determination of the line through the origin [-].
    pub slope_r2: f64,
}

/// A verdict on a claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The numbers support the claim within the strict tolerance.
    Holds,
    /// Within the loose tolerance only.
    HoldsApproximately,
    /// Outside the loose tolerance.
    DoesNotHold,
}

impl Verdict {
    /// "holds", "holds approximately", "does not hold".
    pub fn text(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::HoldsApproximately => "holds approximately",
            Verdict::DoesNotHold => "does not hold",
        }
    }
    /// The weaker of two verdicts.
    pub fn worst(self, other: Verdict) -> Verdict {
        fn rank(v: Verdict) -> u8 {
            match v {
                Verdict::Holds => 0,
                Verdict::HoldsApproximately => 1,
                Verdict::DoesNotHold => 2,
            }
        }
        if rank(other) > rank(self) {
            other
        } else {
            self
        }
    }
}

/// A verdict with the number it rests on and the reasoning in words.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Judgement {
    /// The verdict.
    pub verdict: Verdict,
    /// The deciding number [-] (its meaning is in `reason`).
    pub measure: f64,
    /// One sentence with the numbers.
    pub reason: String,
}

/// Everything computed for one eccentric gear.
#[derive(Debug, Clone, Serialize)]
pub struct FamilyResult {
    /// Eccentric gear.
    pub family: Eccentric,
    /// Whole revolutions of the eccentric gear in the window (fractional with `AsGiven`).
    pub revolutions: f64,
    /// Kept window length [s].
    pub window: f64,
    /// Rotation frequency of the eccentric gear [Hz].
    pub rotation_frequency: f64,
    /// Runs of Figs. 3–4, in the order of `levels`.
    pub levels: Vec<RunResult>,
    /// Eccentric parts of the non-zero levels.
    pub eccentric_parts: Vec<EccentricPart>,
    /// Runs of Figs. 5–6, in the order of `phases_deg`.
    pub phases: Vec<RunResult>,
    /// Eccentric parts of the fit levels.
    pub fit_parts: Vec<EccentricPart>,
    /// Fit of the eccentric amplitude against ρ (`None` with fewer than two fit levels).
    pub fit: Option<ScalingFit>,
    /// Spectra of the DTE for ρ = 0 and ρ_max (rectangular window over the kept window).
    #[serde(skip)]
    pub spectra: [Spectrum; 2],
    /// Mesh harmonics and sidebands.
    pub lines: Vec<HarmonicLine>,
    /// Claim 1 for this family.
    pub claim1: Judgement,
    /// Claim 2 for this family's ρ = 0 run.
    pub claim2: Judgement,
    /// Claim 3 for this family.
    pub claim3: Judgement,
}

/// A natural frequency near a mesh harmonic.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NearResonance {
    /// Mode number (as `geardyn modes`, 0 = rigid body).
    pub mode: usize,
    /// Natural frequency [Hz].
    pub natural_frequency: f64,
    /// Harmonic number k.
    pub k: usize,
    /// k·f_m [Hz].
    pub harmonic_frequency: f64,
    /// (k·f_m − f_n)/f_n [-].
    pub offset: f64,
    /// Share of the mode's strain energy in the mesh spring [-].
    pub mesh_energy_fraction: f64,
}

/// The whole study.
#[derive(Debug, Clone, Serialize)]
pub struct StudyResult {
    /// Case name.
    pub case: String,
    /// Case source.
    pub source: String,
    /// The resolved base case table (every key and default, ρ = β = 0).
    #[serde(skip)]
    pub resolved: toml::Table,
    /// Derived quantities of the base pair.
    pub derived: DerivedQuantities,
    /// Natural frequencies [Hz] (non-rigid modes) with their mesh-energy share.
    pub modes: Vec<(f64, f64)>,
    /// Window policy.
    pub window: WindowPolicy,
    /// Tolerances.
    pub tolerances: Tolerances,
    /// Resonance band [-].
    pub resonance_band: f64,
    /// Natural frequencies near mesh harmonics.
    pub near_resonances: Vec<NearResonance>,
    /// Pinion then gear.
    pub families: Vec<FamilyResult>,
    /// Claims 1–3 over both families (the weaker verdict).
    pub claims: [Judgement; 3],
    /// Runs in total.
    pub runs: usize,
    /// Backlash half-clearance b0 [m].
    pub backlash: f64,
    /// Absolute integration tolerance `simulation.atol` of the runs [m] (claim 2's floor).
    pub atol: f64,
    /// Smallest DTE over all runs minus b0 [m] (negative: the teeth separated).
    pub min_contact_margin: f64,
    /// Located crossings over all runs (transient included).
    pub crossings_total: usize,
    /// Wall time of the runs and analysis [s].
    pub compute_seconds: f64,
}

/// Formats a number without trailing zeros (3, 0.5, 1e-5).
pub fn fmt_g(x: f64) -> String {
    let s = format!("{x}");
    if s.len() > 10 {
        format!("{x:.4e}")
    } else {
        s
    }
}

fn set(file: &mut CaseFile, key: &str, v: f64) -> Result<(), CaseError> {
    file.set_value(key, Value::Float(v))
}

/// The case of one run: the base with ρ, β on the eccentric gear, 0 on the other, and the
/// family's window length.
pub fn run_case(config: &StudyConfig, spec: &RunSpec, duration: f64) -> Result<Case, CaseError> {
    let mut file = config.base.clone();
    let s = spec.family.section();
    let o = spec.family.other().section();
    set(&mut file, &format!("{s}.eccentricity"), spec.eccentricity)?;
    set(
        &mut file,
        &format!("{s}.eccentricity_phase_deg"),
        spec.phase_deg,
    )?;
    set(&mut file, &format!("{o}.eccentricity"), 0.0)?;
    set(&mut file, "simulation.duration", duration)?;
    file.resolve()
}

/// The pair of a study case (`geardyn paper` checks that its base is a pair-format case).
fn pair_of(case: &Case) -> &geardyn_core::dynamics::GearPair {
    case.pair
        .as_ref()
        .expect("the paper study runs a pair-format case")
}

/// Window length [s] and revolutions of `family` under `policy`.
pub fn family_window(case: &Case, family: Eccentric, policy: WindowPolicy) -> (f64, f64) {
    let teeth = match family {
        Eccentric::Pinion => pair_of(case).pinion.teeth,
        Eccentric::Gear => pair_of(case).gear.teeth,
    } as f64;
    let rev = teeth * pair_of(case).mesh_period();
    let d = case.simulation.duration;
    match policy {
        WindowPolicy::WholeRevolutions => {
            let n = (d / rev - 1e-9).ceil().max(1.0);
            (n * rev, n)
        }
        WindowPolicy::AsGiven => (d, d / rev),
    }
}

fn simulate(config: &StudyConfig, spec: &RunSpec, duration: f64) -> Result<RunResult, StudyError> {
    let case = run_case(config, spec, duration)?;
    let sim = Simulation::new(pair_of(&case), &case.simulation);
    let mut rec = Recorder::default();
    let end = sim
        .run(&mut rec)
        .map_err(|source| StudyError::Integration {
            run: spec.label(),
            source,
        })?;
    let grid = sim.grid(0.0);
    let dte = rec.dte();
    let an = |source| StudyError::Analysis {
        run: spec.label(),
        source,
    };
    let stats = SignalStats::of(&dte).map_err(an)?;
    let n = case.simulation.samples_per_mesh_period as usize;
    let teeth = match spec.family {
        Eccentric::Pinion => pair_of(&case).pinion.teeth,
        Eccentric::Gear => pair_of(&case).gear.teeth,
    } as usize;
    let residual_m = |shift: usize| {
        if dte.len() <= shift {
            return f64::NAN;
        }
        (0..dte.len() - shift)
            .map(|k| (dte[k + shift] - dte[k]).abs())
            .fold(0.0, f64::max)
    };
    let residual = |shift: usize| {
        let m = residual_m(shift);
        if m == 0.0 {
            0.0
        } else {
            m / stats.p2p
        }
    };
    let section: Vec<[f64; 2]> = rec
        .samples()
        .step_by(n)
        .map(|s| [s.mesh.dte, s.mesh.dte_rate])
        .collect();
    // The case's own period search (eccentric runs repeat once per revolution: 23T, 47T).
    let poincare = geardyn_core::sweep::steady::period_of(
        &geardyn_core::sweep::steady::PeriodContext::of(&sim),
        &geardyn_core::sweep::steady::PeriodTest::default(),
        &section,
        geardyn_core::sweep::steady::window_p2p(&rec),
    )
    .map(|p| p.period_label)
    .unwrap_or_else(|_| "too short".into());
    Ok(RunResult {
        spec: *spec,
        t: rec.times().to_vec(),
        mesh_period_residual: residual(n),
        mesh_period_residual_m: residual_m(n),
        revolution_residual: residual(n * teeth),
        poincare,
        crossings_total: rec.events.len(),
        crossings_window: rec.events.iter().filter(|e| e.t >= grid.first).count(),
        samples_out_of_contact: rec
            .samples()
            .filter(|s| s.contact != Contact::Drive)
            .count(),
        steps: end.statistics.accepted_steps,
        dte,
        stats,
    })
}

/// Eccentric part of `run` against the reference `zero` (same grid).
pub fn eccentric_part(
    run: &RunResult,
    zero: &RunResult,
    f_rot: f64,
) -> Result<EccentricPart, StudyError> {
    let e: Vec<f64> = run.dte.iter().zip(&zero.dte).map(|(a, b)| a - b).collect();
    let an = |source| StudyError::Analysis {
        run: run.spec.label(),
        source,
    };
    let stats = SignalStats::of(&e).map_err(an)?;
    let dt = run.t.get(1).map_or(1.0, |t1| t1 - run.t[0]);
    let spec = amplitude_spectrum(&e, dt, Window::Rectangular).map_err(an)?;
    let rotation_line = spec
        .peak_near(f_rot, 0.5 * spec.bin_width())
        .map_or(0.0, |p| p.1);
    Ok(EccentricPart {
        eccentricity: run.spec.eccentricity,
        stats,
        amplitude: 0.5 * stats.p2p,
        rotation_line,
    })
}

/// Claim 1 ("the larger the eccentricity, the larger the vibration amplitude"), from the DTE
/// peak-to-peak `p2p[i]` and the eccentric part's peak-to-peak `ecc_p2p[i]` at ascending ρ
/// (both with ρ = 0 first; `ecc_p2p[0]` = 0). A change below `tol`·p2p[0] counts as none.
/// Holds if both rise strictly at every step; holds approximately if the eccentric part rises
/// at every step and the DTE peak-to-peak never falls by more than the tolerance; otherwise
/// does not hold.
pub fn judge_claim1(p2p: &[f64], ecc_p2p: &[f64], tol: f64) -> Judgement {
    let scale = p2p
        .first()
        .copied()
        .unwrap_or(0.0)
        .abs()
        .max(f64::MIN_POSITIVE);
    let steps = |v: &[f64]| -> Vec<f64> { v.windows(2).map(|w| (w[1] - w[0]) / scale).collect() };
    let (dp, de) = (steps(p2p), steps(ecc_p2p));
    let min_dp = dp.iter().copied().fold(f64::INFINITY, f64::min);
    let min_de = de.iter().copied().fold(f64::INFINITY, f64::min);
    let verdict = if min_dp > tol && min_de > tol {
        Verdict::Holds
    } else if min_de > tol && min_dp >= -tol {
        Verdict::HoldsApproximately
    } else {
        Verdict::DoesNotHold
    };
    Judgement {
        verdict,
        measure: min_dp,
        reason: format!(
            "smallest step of DTE p2p between successive ρ: {:+.3e} of the ρ = 0 p2p; of the eccentric part's p2p: {:+.3e} (tolerance ±{:.1e})",
            min_dp, min_de, tol
        ),
    }
}

/// Claim 2 ("ρ = 0 gives a stable periodic DTE") from the mesh-period residual
/// r = max |δ(t + T_m) − δ(t)| [m] of the ρ = 0 run, its DTE peak-to-peak `p2p` [m] and the
/// absolute tolerance `atol` [m] of the run.
///
/// The rule: holds if r ≤ max(`claim2_holds`·p2p, `claim2_atol_holds`·atol), approximately if
/// r ≤ max(`claim2_approx`·p2p, `claim2_atol_approx`·atol). The absolute floor judges a
/// constant DTE, whose p2p is integration noise: relative to that p2p its residual is O(1)
/// whatever the tolerance. The measure is r divided by the "holds" bound (≤ 1: holds).
pub fn judge_claim2(residual: f64, p2p: f64, atol: f64, t: &Tolerances) -> Judgement {
    let holds = (t.claim2_holds * p2p).max(t.claim2_atol_holds * atol);
    let approx = (t.claim2_approx * p2p).max(t.claim2_atol_approx * atol);
    let verdict = if residual <= holds {
        Verdict::Holds
    } else if residual <= approx {
        Verdict::HoldsApproximately
    } else {
        Verdict::DoesNotHold
    };
    let relative = if p2p > 0.0 { residual / p2p } else { 0.0 };
    Judgement {
        verdict,
        measure: residual / holds,
        reason: format!(
            "max |δ(t + T_m) − δ(t)| over the window = {:.3e} m = {:.3e} × DTE p2p = {} × atol (holds ≤ {:.0e} × p2p or ≤ {} × atol, approximately ≤ {:.0e} × p2p or ≤ {} × atol)",
            residual,
            relative,
            match residual / atol {
                r if r < 0.01 => format!("{r:.1e}"),
                r => format!("{r:.3}"),
            },
            t.claim2_holds,
            t.claim2_atol_holds,
            t.claim2_approx,
            t.claim2_atol_approx
        ),
    }
}

/// Claim 3 ("the initial eccentricity phase does not affect max and min DTE") from the max and
/// min DTE at each β and those of the ρ = 0 run (`zero_max`, `zero_min`): the measure is
/// max(spread of max, spread of min) over β divided by the eccentric shift of the extremes,
/// the largest |max_β − zero_max| or |min_β − zero_min|. (The eccentric part's own
/// peak-to-peak is no scale for this: it is a mesh-frequency carrier whose peaks mostly miss
/// the peaks of δ₀, so it moves the extremes far less than its size.)
pub fn judge_claim3(
    maxima: &[f64],
    minima: &[f64],
    zero_max: f64,
    zero_min: f64,
    holds: f64,
    approx: f64,
) -> Judgement {
    let ecc_p2p = maxima
        .iter()
        .map(|m| (m - zero_max).abs())
        .chain(minima.iter().map(|m| (m - zero_min).abs()))
        .fold(0.0, f64::max);
    let spread = |v: &[f64]| {
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - v.iter().copied().fold(f64::INFINITY, f64::min)
    };
    let (smax, smin) = (spread(maxima), spread(minima));
    let s = smax.max(smin);
    let measure = if ecc_p2p > 0.0 {
        s / ecc_p2p
    } else if s == 0.0 {
        0.0
    } else {
        f64::INFINITY
    };
    let verdict = if measure <= holds {
        Verdict::Holds
    } else if measure <= approx {
        Verdict::HoldsApproximately
    } else {
        Verdict::DoesNotHold
    };
    Judgement {
        verdict,
        measure,
        reason: format!(
            "spread over β of max DTE {:.4} µm, of min DTE {:.4} µm; the larger is {:.3} × the largest eccentric shift of an extreme, {:.4} µm (holds ≤ {}, approximately ≤ {})",
            smax * 1e6,
            smin * 1e6,
            measure,
            ecc_p2p * 1e6,
            holds,
            approx
        ),
    }
}

/// Fits A = c·ρ^p (log–log least squares) and A = s·ρ (through the origin).
pub fn fit_scaling(rho: &[f64], amp: &[f64]) -> Option<ScalingFit> {
    let pts: Vec<(f64, f64)> = rho
        .iter()
        .zip(amp)
        .filter(|(r, a)| **r > 0.0 && **a > 0.0)
        .map(|(r, a)| (*r, *a))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = pts.iter().map(|(r, a)| (r.ln(), a.ln())).unzip();
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx).powi(2)).sum();
    let syy: f64 = ly.iter().map(|y| (y - my).powi(2)).sum();
    let p = sxy / sxx;
    let r2_log = if syy > 0.0 {
        sxy * sxy / (sxx * syy)
    } else {
        1.0
    };
    let s =
        pts.iter().map(|(r, a)| r * a).sum::<f64>() / pts.iter().map(|(r, _)| r * r).sum::<f64>();
    let ma = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let ss_res: f64 = pts.iter().map(|(r, a)| (a - s * r).powi(2)).sum();
    let ss_tot: f64 = pts.iter().map(|(_, a)| (a - ma).powi(2)).sum();
    Some(ScalingFit {
        exponent: p,
        exponent_r2: r2_log,
        slope: s,
        slope_r2: if ss_tot > 0.0 {
            1.0 - ss_res / ss_tot
        } else {
            1.0
        },
    })
}

/// Mesh harmonics k·f_m (k ≥ 1) within `band` (relative) of a natural frequency.
pub fn near_resonances(modes: &[(f64, f64)], f_mesh: f64, band: f64) -> Vec<NearResonance> {
    let mut out = Vec::new();
    for (i, &(f, share)) in modes.iter().enumerate() {
        let k_lo = ((f * (1.0 - band)) / f_mesh).ceil().max(1.0) as usize;
        let k_hi = ((f * (1.0 + band)) / f_mesh).floor() as usize;
        for k in k_lo..=k_hi {
            let fk = k as f64 * f_mesh;
            out.push(NearResonance {
                mode: i + 1,
                natural_frequency: f,
                k,
                harmonic_frequency: fk,
                offset: (fk - f) / f,
                mesh_energy_fraction: share,
            });
        }
    }
    out
}

fn line_at(s: &Spectrum, f: f64) -> f64 {
    s.peak_near(f, 0.5 * s.bin_width()).map_or(0.0, |p| p.1)
}

/// Runs the whole study; `progress` is called once per finished run (from any thread).
pub fn run_study(
    config: &StudyConfig,
    progress: &(dyn Fn() + Sync),
) -> Result<StudyResult, StudyError> {
    let started = std::time::Instant::now();
    check_config(config)?;
    let (base, resolved) = config.base.resolve_both()?;
    let derived = DerivedQuantities::of(pair_of(&base));
    let modes: Vec<(f64, f64)> = Assembly::of_pair(pair_of(&base))
        .natural_modes()
        .iter()
        .filter(|m| !m.rigid_body)
        .map(|m| (m.frequency, m.mesh_energy_fraction[0]))
        .collect();
    let f_mesh = pair_of(&base).mesh_frequency();
    let specs = plan_runs(config);
    let windows: Vec<(f64, f64)> = Eccentric::BOTH
        .iter()
        .map(|&f| family_window(&base, f, config.window))
        .collect();
    let results: Vec<RunResult> = specs
        .par_iter()
        .map(|spec| {
            let w = windows[spec.family.index() - 1].0;
            let r = simulate(config, spec, w);
            progress();
            r
        })
        .collect::<Result<_, _>>()?;
    let study = Planned {
        config,
        base: &base,
        derived: &derived,
        f_mesh,
        results: &results,
    };
    let families = Eccentric::BOTH
        .iter()
        .map(|&f| study.family(f, windows[f.index() - 1]))
        .collect::<Result<Vec<_>, _>>()?;
    let claims = combine_claims(&families);
    let backlash = pair_of(&base).mesh.backlash;
    Ok(StudyResult {
        case: base.name.clone(),
        source: config.base.source().to_string(),
        resolved,
        near_resonances: near_resonances(&modes, f_mesh, config.resonance_band),
        modes,
        derived,
        window: config.window,
        tolerances: config.tolerances,
        resonance_band: config.resonance_band,
        families,
        claims,
        runs: results.len(),
        backlash,
        atol: base.simulation.atol,
        min_contact_margin: results
            .iter()
            .map(|r| r.stats.min)
            .fold(f64::INFINITY, f64::min)
            - backlash,
        crossings_total: results.iter().map(|r| r.crossings_total).sum(),
        compute_seconds: started.elapsed().as_secs_f64(),
    })
}

fn check_config(config: &StudyConfig) -> Result<(), StudyError> {
    if config.levels.first() != Some(&0.0) || config.levels.len() < 2 {
        return Err(StudyError::Config(
            "levels must start with 0 and hold at least one ρ > 0".into(),
        ));
    }
    if config.phases_deg.is_empty() {
        return Err(StudyError::Config("phases_deg is empty".into()));
    }
    Ok(())
}

/// Every distinct run of the study, (family, ρ, β) once each: the levels and fit levels at
/// β = 0, the phase study at its eccentricity.
fn plan_runs(config: &StudyConfig) -> Vec<RunSpec> {
    let mut specs: Vec<RunSpec> = Vec::new();
    let mut push = |s: RunSpec| {
        if !specs.contains(&s) {
            specs.push(s)
        }
    };
    for family in Eccentric::BOTH {
        for &rho in config.levels.iter().chain(&config.fit_levels) {
            push(RunSpec {
                family,
                eccentricity: rho,
                phase_deg: 0.0,
            });
        }
        for &beta in &config.phases_deg {
            push(RunSpec {
                family,
                eccentricity: config.phase_study_eccentricity,
                phase_deg: beta,
            });
        }
    }
    specs
}

/// The study's runs, done, with what judging them needs.
struct Planned<'a> {
    config: &'a StudyConfig,
    base: &'a Case,
    derived: &'a DerivedQuantities,
    f_mesh: f64,
    results: &'a [RunResult],
}

impl Planned<'_> {
    fn find(&self, family: Eccentric, rho: f64, beta: f64) -> &RunResult {
        let spec = RunSpec {
            family,
            eccentricity: rho,
            phase_deg: beta,
        };
        (self.results.iter())
            .find(|r| r.spec == spec)
            .expect("every needed run was planned")
    }

    /// One family's figures' data and its three judgements; `window` is its kept window and
    /// how many revolutions of the eccentric gear it holds.
    fn family(
        &self,
        family: Eccentric,
        (window, revolutions): (f64, f64),
    ) -> Result<FamilyResult, StudyError> {
        let config = self.config;
        let f_rot = self.derived.rotation_frequency[family.index() - 1];
        let zero = self.find(family, 0.0, 0.0);
        let levels: Vec<RunResult> = (config.levels.iter())
            .map(|&r| self.find(family, r, 0.0).clone())
            .collect();
        let eccentric_parts = levels[1..]
            .iter()
            .map(|r| eccentric_part(r, zero, f_rot))
            .collect::<Result<Vec<_>, _>>()?;
        let phases: Vec<RunResult> = (config.phases_deg.iter())
            .map(|&b| {
                self.find(family, config.phase_study_eccentricity, b)
                    .clone()
            })
            .collect();
        let fit_parts = (config.fit_levels.iter())
            .map(|&r| eccentric_part(self.find(family, r, 0.0), zero, f_rot))
            .collect::<Result<Vec<_>, _>>()?;
        let fit = fit_scaling(
            &fit_parts.iter().map(|p| p.eccentricity).collect::<Vec<_>>(),
            &fit_parts.iter().map(|p| p.amplitude).collect::<Vec<_>>(),
        );
        let spectra = [spectrum_of(zero)?, spectrum_of(levels.last().unwrap())?];
        let lines = harmonic_lines(&spectra, config.harmonics, self.f_mesh, f_rot);
        let (claim1, claim2, claim3) = self.judge(zero, &levels, &eccentric_parts, &phases);
        Ok(FamilyResult {
            family,
            revolutions,
            window,
            rotation_frequency: f_rot,
            levels,
            eccentric_parts,
            phases,
            fit_parts,
            fit,
            spectra,
            lines,
            claim1,
            claim2,
            claim3,
        })
    }

    /// The family's judgements of the paper's three claims.
    fn judge(
        &self,
        zero: &RunResult,
        levels: &[RunResult],
        eccentric_parts: &[EccentricPart],
        phases: &[RunResult],
    ) -> (Judgement, Judgement, Judgement) {
        let tol = self.config.tolerances;
        let mut ecc_p2p = vec![0.0];
        ecc_p2p.extend(eccentric_parts.iter().map(|p| p.stats.p2p));
        let claim1 = judge_claim1(
            &levels.iter().map(|r| r.stats.p2p).collect::<Vec<_>>(),
            &ecc_p2p,
            tol.claim1_change,
        );
        let claim2 = judge_claim2(
            zero.mesh_period_residual_m,
            zero.stats.p2p,
            self.base.simulation.atol,
            &tol,
        );
        let claim3 = judge_claim3(
            &phases.iter().map(|r| r.stats.max).collect::<Vec<_>>(),
            &phases.iter().map(|r| r.stats.min).collect::<Vec<_>>(),
            zero.stats.max,
            zero.stats.min,
            tol.claim3_holds,
            tol.claim3_approx,
        );
        (claim1, claim2, claim3)
    }
}

/// Rectangular-window amplitude spectrum of a run's DTE.
fn spectrum_of(r: &RunResult) -> Result<Spectrum, StudyError> {
    let dt = r.t.get(1).map_or(1.0, |t1| t1 - r.t[0]);
    amplitude_spectrum(&r.dte, dt, Window::Rectangular).map_err(|source| StudyError::Analysis {
        run: r.spec.label(),
        source,
    })
}

/// The mesh harmonics k·f_m (k = 1 … `harmonics`) and their sidebands k·f_m ± f_rot in the
/// spectra of the ρ = 0 and the largest-ρ run.
fn harmonic_lines(
    spectra: &[Spectrum; 2],
    harmonics: usize,
    f_mesh: f64,
    f_rot: f64,
) -> Vec<HarmonicLine> {
    (1..=harmonics)
        .map(|k| {
            let fk = k as f64 * f_mesh;
            let at = |f: f64| [line_at(&spectra[0], f), line_at(&spectra[1], f)];
            HarmonicLine {
                k,
                frequency: fk,
                harmonic: at(fk),
                lower_sideband: at(fk - f_rot),
                upper_sideband: at(fk + f_rot),
            }
        })
        .collect()
}

/// The study's verdict on each claim: the worse of the two families', with both reasons.
fn combine_claims(families: &[FamilyResult]) -> [Judgement; 3] {
    let combine = |pick: fn(&FamilyResult) -> &Judgement| -> Judgement {
        let (a, b) = (pick(&families[0]), pick(&families[1]));
        let worst = if a.verdict.worst(b.verdict) == b.verdict && b.verdict != a.verdict {
            b
        } else {
            a
        };
        Judgement {
            verdict: a.verdict.worst(b.verdict),
            measure: worst.measure,
            reason: format!(
                "pinion: {} — {}; gear: {} — {}",
                a.verdict.text(),
                a.reason,
                b.verdict.text(),
                b.reason
            ),
        }
    };
    [
        combine(|f| &f.claim1),
        combine(|f| &f.claim2),
        combine(|f| &f.claim3),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn claim1_verdict_follows_the_ordering_of_amplitudes() {
        let t = 1e-3;
        assert_eq!(
            judge_claim1(&[10.0, 10.5, 11.0], &[0.0, 0.5, 1.5], t).verdict,
            Verdict::Holds
        );
        // DTE p2p flat within tolerance, eccentric part growing: approximately.
        assert_eq!(
            judge_claim1(&[10.0, 10.0, 10.005], &[0.0, 0.5, 1.5], t).verdict,
            Verdict::HoldsApproximately
        );
        // Amplitude falls as ρ grows.
        assert_eq!(
            judge_claim1(&[10.0, 9.0, 8.0], &[0.0, 0.5, 1.5], t).verdict,
            Verdict::DoesNotHold
        );
    }

    #[test]
    fn claim2_verdict_follows_the_periodicity_residual() {
        let t = Tolerances::default();
        let (p2p, atol) = (1e-5, 1e-12);
        let judge = |r: f64| judge_claim2(r * p2p, p2p, atol, &t).verdict;
        assert_eq!(judge(1e-6), Verdict::Holds);
        assert_eq!(judge(5e-3), Verdict::HoldsApproximately);
        assert_eq!(judge(0.3), Verdict::DoesNotHold);
    }

    #[test]
    fn claim2_judges_a_constant_dte_against_the_absolute_floor() {
        let t = Tolerances::default();
        let atol = 1e-12;
        // Integration noise of 13 atol on a constant DTE: 0.8 × its own p2p, yet periodic.
        let j = judge_claim2(1.3e-11, 1.65e-11, atol, &t);
        assert_eq!(j.verdict, Verdict::Holds, "{}", j.reason);
        assert!(j.reason.contains("13.000 × atol"), "{}", j.reason);
        assert_eq!(judge_claim2(0.0, 0.0, atol, &t).verdict, Verdict::Holds);
        assert_eq!(
            judge_claim2(5e-10, 6e-10, atol, &t).verdict,
            Verdict::HoldsApproximately
        );
        assert_eq!(
            judge_claim2(5e-9, 6e-9, atol, &t).verdict,
            Verdict::DoesNotHold
        );
    }

    #[test]
    fn claim3_verdict_compares_phase_spread_with_the_eccentric_effect() {
        // Spread 0.001 against a shift of the extremes by 0.1: holds.
        let max = [2.1, 2.101, 2.1];
        let min = [1.0, 1.0, 0.999];
        assert_eq!(
            judge_claim3(&max, &min, 2.0, 1.0, 0.05, 0.25).verdict,
            Verdict::Holds
        );
        // Spread 0.001 against a shift of 0.01: β matters as much as ρ.
        let max = [2.01, 2.011, 2.01];
        assert_eq!(
            judge_claim3(&max, &min, 2.0, 1.0, 0.05, 0.25).verdict,
            Verdict::HoldsApproximately
        );
        let max = [2.002, 2.003, 2.002];
        assert_eq!(
            judge_claim3(&max, &min, 2.0, 1.0, 0.05, 0.25).verdict,
            Verdict::DoesNotHold
        );
    }

    #[test]
    fn scaling_fit_recovers_a_power_law() {
        let rho = [1.0, 2.0, 4.0, 8.0];
        let a: Vec<f64> = rho.iter().map(|r: &f64| 3.0 * r.powf(1.5)).collect();
        let f = fit_scaling(&rho, &a).unwrap();
        assert!((f.exponent - 1.5).abs() < 1e-12);
        assert!((f.exponent_r2 - 1.0).abs() < 1e-12);
        let lin: Vec<f64> = rho.iter().map(|r| 2.0 * r).collect();
        let g = fit_scaling(&rho, &lin).unwrap();
        assert!((g.slope - 2.0).abs() < 1e-12 && (g.exponent - 1.0).abs() < 1e-12);
    }

    #[test]
    fn harmonics_within_the_band_of_a_mode_are_found() {
        let near = near_resonances(&[(2119.0, 0.0), (10602.0, 0.97)], 1150.0, 0.10);
        let ks: Vec<(usize, usize)> = near.iter().map(|n| (n.mode, n.k)).collect();
        assert_eq!(ks, vec![(1, 2), (2, 9), (2, 10)]); // 10 350 Hz is −2.4 %, 11 500 Hz +8.5 %
    }

    #[test]
    fn whole_revolution_windows_cover_the_duration() {
        let case = CaseFile::paper().resolve().unwrap();
        let tm = pair_of(&case).mesh_period();
        let (w, n) = family_window(&case, Eccentric::Pinion, WindowPolicy::WholeRevolutions);
        assert_eq!(n, 4.0);
        assert!((w - 92.0 * tm).abs() < 1e-15);
        let (w, n) = family_window(&case, Eccentric::Gear, WindowPolicy::WholeRevolutions);
        assert_eq!(n, 2.0);
        assert!((w - 94.0 * tm).abs() < 1e-15);
    }
}
