//! `geardyn stiffness CASE --out DIR`: the mesh stiffness over one mesh cycle, as the dynamics
//! sees it, written as `stiffness.csv` and a figure `stiffness.svg` / `stiffness.png`.
//!
//! `stiffness.csv` has one row per mesh fraction u = i/N, i = 0 … N (u = 1 closes the cycle and
//! repeats u = 0). Columns:
//!
//! * `mesh_fraction` [-], `k_total` [N/m]: the case's stiffness model (for `model = "energy"`
//!   the potential-energy curve itself, of which the integrator's table is a 256-point-per-segment
//!   linear interpolation).
//! * With the energy model (also when a Fourier series is fitted to it; `k_total` is then the
//!   series and `k_energy` the curve it was fitted to), per tooth pair `pair1_…` (the pair that
//!   enters contact at u = 0, in contact all cycle) and `pair2_…` (the pair ahead of it by one
//!   base pitch, in contact for u < ε − 1): `k` (pair stiffness, 0 out of contact), `hertz`,
//!   and for the pinion and the gear tooth `bending`, `shear`, `axial`, `fillet` [N/m] (empty
//!   out of contact).
//!
//! A case with local tooth faults (`[pinion] fault`, …, or `[[pinion.faults]]` tables;
//! docs/model.md §4b) has a stiffness period of P mesh cycles: `stiffness.csv` then runs over the whole period, `mesh_fraction` 0 … P, with
//! `k_total` and `k_healthy` (the pair without the faults), and the figure spans the period.
//!
//! A drivetrain-format case draws one of its meshes, named with `--mesh` (`parallel`,
//! `stage.rp1`): its stiffness as the integrator sees it (`mesh_fraction`, `k_total`; an energy
//! model's mesh is its table, with no per-pair columns).
//!
//! The figure shows the curve with its jumps drawn exactly at the switch positions, its mean
//! and its single- and double-tooth zone means (the horizontal lines over their zones), and
//! states the contact ratio; `--compare OTHER` overlays another case's curve (e.g. the paper's
//! rectangular wave).

mod profile;

use super::{finish_out, prepare_out, report, CaseArgs, CliError};
use crate::case::{Case, CaseFile};
use crate::mesh::cycle::model_csv;
use crate::mesh::{EnergyModel, EnergyTvms, StiffnessModel};
use crate::output::plot::{Figure, Legend, Panels, Series};
use crate::output::write_atomic;
use std::path::PathBuf;

/// Arguments of `geardyn stiffness`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    case: CaseArgs,
    /// Output folder (created if missing): stiffness.csv, stiffness.svg, stiffness.png.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Number of intervals N of the mesh cycle in stiffness.csv (rows u = i/N, i = 0 … N), 2 … 1000000.
    #[arg(long, value_name = "N", default_value_t = 1000)]
    samples: usize,
    /// Another case file whose stiffness curve is drawn in the same figure (e.g. cases/paper.toml).
    #[arg(long, value_name = "CASE")]
    compare: Option<PathBuf>,
    /// The mesh of a drivetrain-format case to draw (`parallel`, `stage.sp1`, `stage.rp1`, …).
    #[arg(long, value_name = "NAME")]
    mesh: Option<String>,
}

/// The stiffness the command draws: a case's pair, or one mesh of a drivetrain.
pub struct Curve<'c> {
    /// Its stiffness model.
    pub model: &'c StiffnessModel,
    /// Its contact ratio ε [-].
    pub contact_ratio: f64,
    /// Its name in the figure and the summary line.
    pub label: String,
}

impl<'c> Curve<'c> {
    /// The pair of a pair-format case (`mesh` = None), or the mesh `mesh` of a drivetrain.
    fn of(case: &'c Case, mesh: Option<&str>) -> Result<Self, CliError> {
        let names = || case.drivetrain.mesh_list();
        match (&case.pair, mesh) {
            (Some(pair), None) => Ok(Self {
                model: &pair.stiffness,
                contact_ratio: pair.geometry.contact_ratio,
                label: label(case),
            }),
            (Some(_), Some(m)) => Err(CliError::Flag {
                flag: "--mesh",
                value: m.to_string(),
                reason: format!(
                    "case {:?} is a pair ([mesh]): --mesh names a mesh of a drivetrain-format case",
                    case.name
                ),
            }),
            (None, None) => Err(CliError::Flag {
                flag: "--mesh",
                value: "(not given)".into(),
                reason: format!(
                    "case {:?} is in the drivetrain format: name the mesh to draw, one of: {}",
                    case.name,
                    names()
                ),
            }),
            (None, Some(m)) => {
                let k = case
                    .drivetrain
                    .mesh_named(m)
                    .map_err(|why| CliError::Flag {
                        flag: "--mesh",
                        value: m.to_string(),
                        reason: format!("case {:?}: {why}", case.name),
                    })?;
                Ok(Self {
                    model: &k.stiffness,
                    contact_ratio: k.geometry.contact_ratio,
                    label: format!("{} {} ({})", case.name, k.name, k.stiffness.name()),
                })
            }
        }
    }
}

/// Mean, zone means and extremes of one stiffness curve [N/m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveSummary {
    /// Mean over the cycle k̄.
    pub mean: f64,
    /// Mean over the double-tooth zone [0, ε − 1).
    pub double: f64,
    /// Mean over the single-tooth zone [ε − 1, 1).
    pub single: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Contact ratio ε [-] that splits the zones.
    pub contact_ratio: f64,
}

/// The curve of `model` over [0, 1] for plotting: every segment sampled from its start to its
/// end with one-sided values, so each jump is a vertical line at the exact switch position.
pub fn exact_curve(model: &StiffnessModel, per_cycle: usize) -> (Vec<f64>, Vec<f64>) {
    let (mut x, mut y) = (Vec::new(), Vec::new());
    let period = period_of(model);
    let mut seg = model.segment_at(0.0);
    loop {
        let (a, b) = (seg.start.max(0.0), seg.end.min(period));
        if b > a {
            let n = (((b - a) * per_cycle as f64).ceil() as usize).max(2);
            for i in 0..=n {
                let u = a + (b - a) * i as f64 / n as f64;
                x.push(u);
                y.push(model.stiffness_in(u, &seg));
            }
        }
        if seg.end >= period {
            break;
        }
        seg = model.next_segment(&seg);
    }
    (x, y)
}

/// The period of `model` [mesh cycles]: P for a faulty mesh's [`StiffnessModel::Period`], else 1.
pub fn period_of(model: &StiffnessModel) -> f64 {
    match model {
        StiffnessModel::Period(p) => p.period() as f64,
        _ => 1.0,
    }
}

/// Trapezoidal mean of the piecewise curve from [`exact_curve`] over [lo, hi).
fn zone_mean(x: &[f64], y: &[f64], lo: f64, hi: f64) -> f64 {
    let mut area = 0.0;
    for i in 1..x.len() {
        let (a, b) = (x[i - 1].max(lo), x[i].min(hi));
        if b > a && x[i] > x[i - 1] {
            let at = |u: f64| y[i - 1] + (y[i] - y[i - 1]) * (u - x[i - 1]) / (x[i] - x[i - 1]);
            area += 0.5 * (b - a) * (at(a) + at(b));
        }
    }
    area / (hi - lo)
}

/// Summary of a stiffness curve; the energy model's own quadrature means when it has one.
pub fn summarize(curve: &Curve<'_>, tvms: Option<&EnergyTvms>) -> CurveSummary {
    let (model, eps) = (curve.model, curve.contact_ratio);
    let (x, y) = exact_curve(model, 20_000);
    let min = y.iter().copied().fold(f64::INFINITY, f64::min);
    let max = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let d = (eps - 1.0).clamp(0.0, 1.0);
    let zone = |lo: f64, hi: f64| {
        if hi > lo {
            zone_mean(&x, &y, lo, hi)
        } else {
            f64::NAN
        }
    };
    match (tvms, model) {
        (Some(t), StiffnessModel::Table(_)) => CurveSummary {
            mean: t.mean,
            double: t.double_tooth_mean,
            single: t.single_tooth_mean,
            min,
            max,
            contact_ratio: t.contact_ratio,
        },
        _ => CurveSummary {
            mean: model.mean(),
            double: zone(0.0, d),
            single: zone(d, 1.0),
            min,
            max,
            contact_ratio: eps,
        },
    }
}

fn resolve_compare(path: &std::path::Path) -> Result<Case, CliError> {
    let case = CaseFile::read(path)?.resolve()?;
    case.pair_for("geardyn stiffness --compare")?;
    Ok(case)
}

pub(super) fn execute(args: &Args) -> Result<(), CliError> {
    let (_, case, _) = args.case.resolve()?;
    let curve = Curve::of(&case, args.mesh.as_deref())?;
    if !(2..=1_000_000).contains(&args.samples) {
        return Err(CliError::Flag {
            flag: "--samples",
            value: args.samples.to_string(),
            reason: "the number of intervals of the mesh cycle must be 2 … 1000000".into(),
        });
    }
    let other = args.compare.as_deref().map(resolve_compare).transpose()?;
    let other = other.as_ref().map(|o| Curve::of(o, None)).transpose()?;
    let energy = case
        .energy
        .filter(|_| case.pair.is_some())
        .map(|input| EnergyModel::new(input).map_err(|e| CliError::Failed(e.to_string())))
        .transpose()?;
    let n = args.samples;
    let tvms = energy.as_ref().map(|e| e.tvms(n));

    let csv = model_csv(curve.model, tvms.as_ref(), n);
    let s = summarize(&curve, tvms.as_ref());
    let fig = stiffness_figure(&curve, other.as_ref(), tvms.as_ref(), n, &s);
    let out = prepare_out(&args.out, "stiffness")?;
    let path = out.join("stiffness.csv");
    write_atomic(&path, |w| w.write_all(csv.as_bytes())).map_err(|e| CliError::write(&path, e))?;
    let drawn = match &energy {
        // The curve beside the two tooth profiles it was computed on.
        Some(e) => Panels::new(3)
            .with_figure(fig)
            .with_figure(profile::figure("pinion", &e.pinion, e.input.module, 1.0))
            .with_figure(profile::figure("gear", &e.gear, e.input.module, 1.0))
            .with_size(2400, 800)
            .save(&out.join("stiffness")),
        None => fig.save(&out.join("stiffness")),
    };
    drawn.map_err(|e| CliError::Failed(format!("cannot draw the stiffness figure: {e}")))?;
    finish_out(out)?;
    report(format_args!(
        "geardyn stiffness: {} — ε = {:.5}, mean {:.5e}, double-tooth {:.5e}, single-tooth {:.5e}, min {:.5e}, max {:.5e} N/m → {}",
        curve.label,
        s.contact_ratio,
        s.mean,
        s.double,
        s.single,
        s.min,
        s.max,
        args.out.display()
    ));
    Ok(())
}

/// `NAME (model)`: a case and the stiffness model it uses (`energy` for an energy case's table).
fn label(c: &Case) -> String {
    let model = &c.pair.as_ref().expect("a pair-format case").stiffness;
    let what = match model.name() {
        "table" if c.energy.is_some() => "energy",
        name => name,
    };
    format!("{} ({what})", c.name)
}

/// `stiffness.csv`: `mesh_fraction`, `k_total` and, for an energy case, each tooth pair's
/// stiffness and its parts; `n` intervals of the mesh cycle.
/// The stiffness curve of `case` over one mesh cycle with, for an energy case, its two tooth
/// pairs; the zone means and the mean; and `other`'s curve when given.
fn stiffness_figure(
    curve: &Curve<'_>,
    other: Option<&Curve<'_>>,
    tvms: Option<&EnergyTvms>,
    n: usize,
    s: &CurveSummary,
) -> Figure {
    let d = s.contact_ratio - 1.0;
    let period = period_of(curve.model);
    let (x, y) = exact_curve(curve.model, (2000.0 / period).ceil() as usize);
    let mut fig = Figure::new(
        format!(
            "Mesh stiffness over one mesh cycle, contact ratio ε = {:.4}",
            s.contact_ratio
        ),
        "mesh fraction u [-] (u = 0: a tooth pair enters contact)",
        "mesh stiffness k [N/m]",
    )
    .with_x_range(0.0, period)
    .with_size(1000, 640)
    .with_legend(Legend::Auto);
    let mut colour = 0;
    let mut next = || {
        colour += 1;
        colour - 1
    };
    let total = Series::line(curve.label.clone(), x, y).color(next());
    if let Some(t) = tvms {
        let pair = |p: usize| -> Vec<f64> {
            (0..=n)
                .map(|i| match (p, i == n) {
                    // At u = 1 the entering pair has moved one base pitch: it is pair 2 at u = 0.
                    (0, true) => t.pairs[1].k[0],
                    (1, true) => f64::NAN,
                    _ if t.pairs[p].in_contact[i] => t.pairs[p].k[i],
                    _ => f64::NAN,
                })
                .collect()
        };
        let u: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64).collect();
        fig = fig
            .with_series(
                Series::line("one tooth pair, entering at u = 0", u.clone(), pair(0)).color(next()),
            )
            .with_series(
                Series::line("the pair ahead, leaving at u = ε − 1", u, pair(1)).color(next()),
            );
    }
    fig = fig.with_series(total); // on top of its pairs
    if let Some(o) = other {
        let (ox, oy) = exact_curve(o.model, 2000);
        fig = fig.with_series(Series::line(o.label.clone(), ox, oy).color(6));
    }
    let c = next();
    fig = fig
        .with_series(
            Series::line(
                format!("mean k̄ = {:.1} MN/m", s.mean * 1e-6),
                vec![0.0, 1.0],
                vec![s.mean, s.mean],
            )
            .color(c),
        )
        .with_series(
            Series::line(
                format!(
                    "zone means: double-tooth {:.1}, single-tooth {:.1} MN/m",
                    s.double * 1e-6,
                    s.single * 1e-6
                ),
                vec![0.0, d, f64::NAN, d, 1.0],
                vec![s.double, s.double, f64::NAN, s.single, s.single],
            )
            .color(c + 1),
        );

    // From zero, so that the curves' proportions show and the legend has room below them.
    let top = other.map_or(s.max, |o| summarize(o, None).max.max(s.max));
    fig = fig.with_y_range(0.0, 1.06 * top);

    fig
}
