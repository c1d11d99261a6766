//! `geardyn ste CASE --out DIR`: the loaded static transmission error of a pair-format case
//! with the energy model, as tooth pairs with their tip relief and pitch deviations
//! (docs/model.md §4c), over the hunting-tooth period at the case's torque.
//!
//! Writes:
//!
//! * `ste.csv`: `mesh_position` [cycles], `pinion_angle_deg` [deg] (the pinion's turn from
//!   u = 0), `ste` [m] (the deflection along the line of action that carries the static mesh
//!   force F = T1/r_b1; F/k(u) for error-free teeth), `pairs_in_contact` [-];
//! * `ste_spectrum.csv`: `mesh_order` (harmonic of the mesh frequency), `pinion_order` (of the
//!   pinion's rotation), `amplitude` [m], one-sided, over the whole period (exact bins);
//! * `ste.json`: the force, the period, peak-to-peak, mean and the first five mesh harmonics;
//! * `ste.png` / `ste.svg` (not with `--no-plots`): the STE [µm] over the period against mesh
//!   position over the period and over the first pinion revolution, above its spectrum [µm]
//!   against mesh order with the mesh harmonics marked.
//!
//! A drivetrain-format case (docs/drivetrain.md): every external mesh `[meshes.NAME]` with
//! `model = "energy"` (or the one `--mesh NAME` selects), under its force in the drivetrain's
//! static state (the static load path of its motors and loads), over its own hunting-tooth
//! period; the files are `ste.NAME.csv`, `ste_spectrum.NAME.csv`, `ste.NAME.json` and
//! `ste.NAME.png` / `.svg` ("pinion" is the mesh's driver).

use super::{finish_out, prepare_out, report, CaseArgs, CliError};
use crate::analysis::ste::{mesh_names, CaseSte, SteError};
use crate::case::CaseFormat;
use crate::output::plot::{Figure, Legend, Panels, Series};
use crate::output::write_atomic;
use std::path::PathBuf;

/// Arguments of `geardyn ste`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    case: CaseArgs,
    /// Output folder (created if missing): ste.csv, ste_spectrum.csv, ste.json, ste.svg, ste.png.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Samples per mesh cycle, 8 … 100000.
    #[arg(long, value_name = "N", default_value_t = 64)]
    samples: usize,
    /// Skip the figure (ste.svg, ste.png).
    #[arg(long)]
    no_plots: bool,
    /// Only this mesh of a drivetrain-format case (`[meshes.NAME]`; default: every mesh with model = "energy").
    #[arg(long, value_name = "NAME")]
    mesh: Option<String>,
}

/// The STE of the case's mesh, or of each of its meshes with tooth pairs; whether the case is
/// in the drivetrain format (its files are then named after the meshes).
fn compute(args: &Args) -> Result<(Vec<CaseSte>, bool), CliError> {
    if !(8..=100_000).contains(&args.samples) {
        return Err(CliError::Flag {
            flag: "--samples",
            value: args.samples.to_string(),
            reason: "the samples per mesh cycle must be 8 … 100000".into(),
        });
    }
    let file = args.case.case_file()?;
    if let Some(name) = &args.mesh {
        let names = mesh_names(&file)?;
        if !names.contains(name) {
            return Err(CliError::Flag {
                flag: "--mesh",
                value: name.clone(),
                reason: format!("not a mesh of the case; its meshes: {}", names.join(", ")),
            });
        }
    }
    let drivetrain = file.format() == CaseFormat::Drivetrain;
    let all = CaseSte::per_mesh(&file, args.samples, "geardyn ste", args.mesh.as_deref()).map_err(
        |e| match e {
            SteError::Case(e) => CliError::Case(e),
            // Valid keys, but no load to compute the STE under: bad input, exit 2.
            SteError::Load(e) => CliError::Refused(e),
        },
    )?;
    Ok((all, drivetrain))
}

pub(super) fn execute(args: &Args) -> Result<(), CliError> {
    let (all, drivetrain) = compute(args)?;
    let out = prepare_out(&args.out, "ste")?;
    for c in &all {
        // ste.csv, …; ste.NAME.csv, … for the meshes of a drivetrain.
        let tag = if drivetrain {
            format!(".{}", c.mesh)
        } else {
            String::new()
        };
        let files = [
            (format!("ste{tag}.csv"), c.ste_csv()),
            (format!("ste_spectrum{tag}.csv"), c.spectrum_csv()),
            (format!("ste{tag}.json"), c.summary_json()),
        ];
        for (file, text) in &files {
            let path = out.join(file);
            write_atomic(&path, |w| w.write_all(text.as_bytes()))
                .map_err(|e| CliError::write(&path, e))?;
        }
        if !args.no_plots {
            figure(c, drivetrain)
                .save(&out.join(format!("ste{tag}")))
                .map_err(|e| CliError::Failed(format!("cannot draw the STE figure: {e}")))?;
        }
    }
    finish_out(out)?;
    for c in &all {
        let ste = &c.ste;
        let h = ste.mesh_harmonics(1);
        let what = if drivetrain {
            format!("{}, mesh {}", c.name, c.mesh)
        } else {
            c.name.clone()
        };
        report(format_args!(
            "geardyn ste: {what} — F = {:.6e} N over {} mesh cycles: STE p2p {:.6e} m, 1st mesh harmonic {:.6e} m → {}",
            ste.force,
            ste.cycles,
            ste.peak_to_peak(),
            h[0],
            args.out.display()
        ));
    }
    Ok(())
}

/// Highest mesh order drawn in the spectrum panel (below Nyquist: `samples_per_cycle` / 2).
const ORDERS: f64 = 6.5;

/// The STE over the period and over the first pinion revolution above its spectrum, in µm.
fn figure(c: &CaseSte, drivetrain: bool) -> Panels {
    let ste = &c.ste;
    let um = 1e6;
    let [z1, z2] = c.teeth;
    let y: Vec<f64> = ste.ste.iter().map(|d| d * um).collect();
    let mean = c.mean() * um;
    let lo = y.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // A flat STE (rigid, error-free teeth: zero) still gets a range.
    let span = (hi - lo).max(1e-3 * hi.abs()).max(1e-9);
    let period = ste.cycles as f64;
    let label = if drivetrain {
        format!("{}, mesh {}", c.name, c.mesh)
    } else {
        c.name.clone()
    };
    let title = format!(
        "{label}: loaded static transmission error at F = {:.0} N (z = {z1}/{z2})",
        ste.force
    );
    let over = Figure::new(
        format!(
            "over the hunting-tooth period ({} mesh periods)",
            ste.cycles
        ),
        "mesh position u [mesh periods]",
        "STE [µm]",
    )
    .with_x_range(0.0, period)
    // Headroom above the curve for the legend.
    .with_y_range(lo - 0.05 * span, hi + 0.3 * span)
    .with_legend(Legend::UpperRight)
    .with_series(Series::line("STE", ste.mesh_position.clone(), y.clone()).color(0))
    .with_series(
        Series::line(
            format!(
                "mean {mean:.3} µm, peak-to-peak {:.3} µm",
                ste.peak_to_peak() * um
            ),
            vec![0.0, period],
            vec![mean, mean],
        )
        .color(3),
    );
    // One pinion revolution, where each mesh cycle's shape shows.
    let n = (z1 as usize * ste.samples_per_cycle + 1).min(y.len());
    let zoom = Figure::new(
        format!("the first pinion revolution ({z1} mesh periods)"),
        "mesh position u [mesh periods]",
        "STE [µm]",
    )
    .with_x_range(0.0, z1 as f64)
    .with_x_tick_step(1.0)
    .with_y_range(lo - 0.05 * span, hi + 0.05 * span)
    .with_legend(Legend::Hidden)
    .with_series(Series::line("", ste.mesh_position[..n].to_vec(), y[..n].to_vec()).color(0));

    // The spectrum without its mean, on a log axis that reaches 1e-5 of its largest line: the
    // bins below sit on the floor, so the lines stand up from it.
    let s = ste.spectrum();
    let hi = (ORDERS.min(ste.samples_per_cycle as f64 / 2.0) * period) as usize;
    let hi = hi.min(s.amplitude.len() - 1);
    let amps: Vec<f64> = s.amplitude[1..=hi].iter().map(|a| a * um).collect();
    let top = amps.iter().copied().fold(0.0, f64::max);
    let top = if top > 0.0 { top } else { 1.0 };
    let floor = top * 1e-5;
    let clamped: Vec<f64> = amps.iter().map(|a| a.max(floor)).collect();
    let harmonics: Vec<usize> = (1..)
        .map(|h| h * ste.cycles)
        .take_while(|&i| i <= hi)
        .collect();
    let spectrum = Figure::new(
        format!(
            "STE spectrum over the period (resolution 1/{} mesh order; pinion order = {z1} × mesh order)",
            ste.cycles
        ),
        "mesh order (frequency / mesh frequency f_m) [-]",
        "amplitude [µm]",
    )
    .with_log_y(true)
    .with_y_range(floor, top * 3.0)
    .with_x_range(0.0, hi as f64 / period)
    .with_legend(Legend::Auto)
    .with_series(Series::line("spectrum", s.frequency[1..=hi].to_vec(), clamped).color(0))
    .with_series(
        Series::markers(
            "mesh harmonics h·f_m",
            harmonics.iter().map(|&i| s.frequency[i]).collect::<Vec<_>>(),
            harmonics
                .iter()
                .map(|&i| (s.amplitude[i] * um).max(floor))
                .collect::<Vec<_>>(),
        )
        .color(3),
    );
    Panels::stacked(vec![over, zoom, spectrum])
        .with_title(title)
        .with_size(1200, 1440)
}
