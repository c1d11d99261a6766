//! `geardyn run CASE --out DIR`: one simulation, written as `timeseries.csv` (or, with
//! `--format npy`, `timeseries.npy` and `timeseries.columns.txt`), `summary.json` (with its
//! steady-state analysis), `spectrum.csv`, `poincare.csv`, with `simulation.indicators`
//! `indicators.json` ([`crate::output::run_indicators`]) and, with `--plots`, the time
//! history, spectrum, phase portrait and Poincaré map as SVG and PNG.
//!
//! The time series is formatted and written on a second thread while the run integrates
//! ([`crate::output::stream`]); it appears under its name only once the run has succeeded.
//! That thread also keeps the columns of `summary.json`'s statistics and, during the transient,
//! formats the grid-only part of `spectrum.csv`. When the integration ends, this thread computes
//! the spectrum and writes `spectrum.csv` while a third runs the steady-state and summary
//! statistics, and the writer finishes the file.

use super::{finish_out, prepare_out, report, CaseArgs, CliError};
use crate::analysis::AnalysisError;
use crate::output::run_indicators::indicators_json;
use crate::output::signal::SignalChain;
use crate::output::speed_plots::{speed_changes, write_speed_plots};
use crate::output::stream::{channels, write_stream, Format, StreamRecorder};
use crate::output::summary::{RunSummary, Signals, Solver};
use crate::output::timeseries::{self, Columns};
use crate::output::{write_atomic, write_uncommitted, AtomicFile, OutputDir};
use crate::simulation::{RecordRoom, Recorder, RunEnd, Simulation};
use crate::sweep::single::write_poincare_csv;
use crate::sweep::single::{run_spectrum_planned, steady_stats, RunAnalysis, SpectrumPrefixes};
use crate::sweep::steady::{PeriodTest, Section};
use crate::sweep::write_run_plots;
use std::path::PathBuf;
use std::sync::mpsc::Receiver;
use std::time::Instant;

/// Arguments of `geardyn run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    case: CaseArgs,
    /// Output folder (created if missing; files in it are replaced atomically).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Poincaré section: once per mesh period, pinion or gear revolution.
    #[arg(long, default_value = "mesh", value_parser = super::values::section())]
    section: Section,
    /// Relative part of the period tolerance, × the spread of δ and δ̇ over the section (added to
    /// a noise floor of 10 × the integrator's tolerance).
    #[arg(long, default_value_t = 1e-3)]
    period_tol: f64,
    /// Largest period detected, in section periods [default: the longest the case can have —
    /// z_i mesh periods for an eccentric gear i, lcm(z1, z2) for two — and at least 16].
    #[arg(long)]
    max_period: Option<usize>,
    /// Also draw time_history, spectrum, phase_portrait and poincare_map (.svg, .png; ~1 s).
    #[arg(long)]
    plots: bool,
    /// Write the output even if it is larger than 1 GB.
    #[arg(long)]
    force: bool,
    /// Time-series format: csv (text) or npy (float64 rows × columns, with
    /// timeseries.columns.txt; 8 bytes a number, no formatting — the fast path for long runs).
    #[arg(long, default_value = "csv", value_parser = super::values::format())]
    format: Format,
}

/// Outputs larger than this [bytes] need `--force`.
const LARGE_OUTPUT: u64 = 1_000_000_000;

/// Refuses a run whose time series would be enormous, unless `--force`.
fn check_output_size(
    case: &crate::case::Case,
    columns: usize,
    format: Format,
    force: bool,
) -> Result<(), CliError> {
    let rows = case.output_samples();
    let bytes = match format {
        Format::Csv => timeseries::estimated_csv_bytes(rows, columns),
        Format::Npy => rows.saturating_mul(8 * columns as u64),
    };
    if bytes <= LARGE_OUTPUT || force {
        return Ok(());
    }
    let memory = rows.saturating_mul(8 * columns as u64);
    Err(CliError::Refused(format!(
        "the run would write about {} of {} ({rows} samples × {columns} columns) and \
         hold about {} of samples in memory; pass --force to write it anyway, or shorten \
         simulation.duration ({} s) or lower simulation.samples_per_mesh_period ({})",
        human_bytes(bytes),
        format.file_name(),
        human_bytes(memory),
        case.simulation.duration,
        case.simulation.samples_per_mesh_period
    )))
}

/// `4.0 MB`, `2.1 GB`.
fn human_bytes(b: u64) -> String {
    let b = b as f64;
    match b {
        _ if b >= 1e9 => format!("{:.1} GB", b / 1e9),
        _ if b >= 1e6 => format!("{:.1} MB", b / 1e6),
        _ => format!("{:.0} kB", b / 1e3),
    }
}

/// The run's time series, written while it integrates, and what `post` made of the record.
struct Streamed<R> {
    rec: Recorder,
    end: RunEnd,
    wall: f64,
    file: AtomicFile,
    post: R,
}

/// Runs `sim`, recording every sample and writing the time series on a second thread, which
/// first makes the record's arrays and runs `side` (while the transient integrates, before the
/// writer gets its first rows);
/// `post` gets the record, the channel on which the writer sends the values of the columns
/// `keep` (indices into `columns`, one vector each) once it has all rows, what `side` made, the end and the integration's
/// wall time on this thread while the writer finishes.
fn run_streaming<R, S: Send>(
    sim: &Simulation,
    columns: &Columns,
    format: Format,
    out: &OutputDir,
    keep: Vec<usize>,
    side: impl FnOnce() -> S + Send,
    post: impl FnOnce(&Recorder, Receiver<Vec<Vec<f64>>>, S, &RunEnd, f64) -> Result<R, CliError>,
) -> Result<Streamed<R>, CliError> {
    let path = out.join(format.file_name());
    let file = AtomicFile::create(&path).map_err(|e| CliError::write(&path, e))?;
    let count = sim.grid(0.0).count;
    let (tx, rx) = channels();
    let (kept_tx, kept) = std::sync::mpsc::sync_channel(1);
    let chain = SignalChain::of(sim, columns);
    let text_here = format == Format::Csv && chain.is_empty();
    let rx = rx.keeping(keep, count, kept_tx).with_signals(chain);
    let (room_tx, room) = std::sync::mpsc::sync_channel(1);
    let mut sink = StreamRecorder::new(&sim.assembly, columns, count, tx).with_room(room);
    if text_here {
        sink = sink.formatting_csv();
    }
    let started = Instant::now();
    let (end, wall, post, written) = std::thread::scope(|s| {
        let (side_tx, side_rx) = std::sync::mpsc::sync_channel(1);
        let writer = s.spawn(move || {
            // While the transient integrates: first the record's arrays, needed from the first
            // sample of the kept window, then `side`, whose result is needed only after the
            // integration (dropped if it failed: then unused).
            let _ = room_tx.send(RecordRoom::new(count, &sim.assembly));
            let _ = side_tx.send(side());
            write_stream(file, format, columns, &sim.assembly, count, rx)
        });
        let end = sim.run(&mut sink);
        let wall = started.elapsed().as_secs_f64();
        sink.close();
        let post = end.as_ref().ok().map(|end| {
            let side = side_rx
                .recv()
                .map_err(|_| CliError::Failed("the writer failed".into()))?;
            post(&sink.record, kept, side, end, wall)
        });
        (end, wall, post, writer.join())
    });
    let end = end?;
    let file = written
        .map_err(|_| CliError::Failed("the time-series writer failed".into()))?
        .map_err(|e| CliError::write(&path, e))?;
    let post = post.expect("the run succeeded")?;
    let rec = std::mem::take(&mut sink.record);
    Ok(Streamed {
        rec,
        end,
        wall,
        file,
        post,
    })
}

fn check_flags(args: &Args) -> Result<(), CliError> {
    if !(args.period_tol.is_finite() && args.period_tol >= 0.0) {
        return Err(CliError::Flag {
            flag: "--period-tol",
            value: args.period_tol.to_string(),
            reason: "a finite number ≥ 0".into(),
        });
    }
    if args.max_period == Some(0) {
        return Err(CliError::Flag {
            flag: "--max-period",
            value: "0".into(),
            reason: "at least 1".into(),
        });
    }
    Ok(())
}

fn analysis_failed(e: AnalysisError) -> CliError {
    CliError::Failed(format!("cannot analyse the run: {e}"))
}

/// The indices in `columns` of [`Signals::PAIR_COLUMNS`], for a pair-format pair whose time
/// series has them all; else none (the summary then evaluates its signals on the record).
fn signal_columns(case: &crate::case::Case, columns: &Columns) -> Vec<usize> {
    let find = |name: &str| columns.0.iter().position(|c| c.name == name);
    match case.pair {
        Some(_) => Signals::PAIR_COLUMNS
            .iter()
            .map(|n| find(n))
            .collect::<Option<_>>(),
        None => None,
    }
    .unwrap_or_default()
}

/// The signals of `summary.json`: the columns of a pair kept by the writer (`kept`), or
/// evaluated on the record.
fn signals(
    case: &crate::case::Case,
    sim: &Simulation,
    rec: &Recorder,
    kept: Receiver<Vec<Vec<f64>>>,
) -> Signals {
    match kept.recv() {
        Ok(k) if k.len() == Signals::PAIR_COLUMNS.len() => Signals::from_pair_columns(k),
        _ => Signals::of(sim, rec, case.pair.is_some()),
    }
}

/// Writes `text` to `name` in `out`.
fn write_text(out: &OutputDir, name: &str, text: &[u8]) -> Result<(), CliError> {
    let path = out.join(name);
    write_atomic(&path, |w| w.write_all(text)).map_err(|e| CliError::write(&path, e))
}

/// What `geardyn run` writes besides the time series.
struct Results<'a> {
    sim: &'a Simulation,
    columns: &'a Columns,
    rec: &'a Recorder,
    analysis: &'a RunAnalysis,
    summary: &'a RunSummary,
}

/// Commits `spectrum.csv` and writes the other files of a run (the time series is committed),
/// then the folder's manifest.
fn write_results(
    args: &Args,
    out: OutputDir,
    r: Results<'_>,
    spectrum: AtomicFile,
) -> Result<(), CliError> {
    if args.format == Format::Npy {
        let names = r.columns.names_text();
        write_text(&out, "timeseries.columns.txt", names.as_bytes())?;
    }
    let spectrum_path = out.join("spectrum.csv");
    spectrum
        .commit()
        .map_err(|e| CliError::write(&spectrum_path, e))?;
    let path = out.join("poincare.csv");
    write_atomic(&path, |w| write_poincare_csv(w, r.analysis))
        .map_err(|e| CliError::write(&path, e))?;
    let json =
        serde_json::to_string_pretty(r.summary).map_err(|e| CliError::Failed(e.to_string()))?;
    write_text(&out, "summary.json", (json + "\n").as_bytes())?;
    if let Some(text) = indicators_json(r.sim, r.rec, r.columns).map_err(CliError::Failed)? {
        write_text(&out, "indicators.json", text.as_bytes())?;
    }
    if args.plots {
        write_run_plots(out.path(), r.rec, r.analysis)
            .and_then(|()| {
                if speed_changes(&r.sim.assembly, r.rec) {
                    write_speed_plots(out.path(), r.sim, r.rec)
                } else {
                    Ok(())
                }
            })
            .map_err(|e| CliError::Failed(format!("cannot draw the plots: {e}")))?;
    }
    finish_out(out)
}

pub(super) fn execute(args: &Args) -> Result<(), CliError> {
    let (file, case, resolved) = args.case.resolve()?;
    check_flags(args)?;
    let sim = case.simulation()?;
    let columns = Columns::for_case(&case, &sim.assembly);
    check_output_size(&case, columns.0.len(), args.format, args.force)?;
    let out = prepare_out(&args.out, "run")?;
    let test = PeriodTest {
        section: args.section,
        max_period: args.max_period,
        rel_tol: args.period_tol,
    };
    let spectrum_path = out.join("spectrum.csv");
    // The summary and the streamed statistics on a second thread, the spectrum on this one.
    let analyse = |rec: &Recorder, kept, prefixes: SpectrumPrefixes, end: &RunEnd, wall| {
        std::thread::scope(|s| {
            // The streamed statistics first: the writer's kept columns come ~0.3 ms after the
            // integration.
            let summary = s.spawn(|| {
                let stats = steady_stats(&sim, rec, test);
                let signals = signals(&case, &sim, rec, kept);
                let solver = Solver::of(&sim, end, wall);
                let summary =
                    RunSummary::new(&case, file.source(), &resolved, &sim, rec, &signals, solver);
                (summary, stats)
            });
            let spectrum =
                run_spectrum_planned(&sim, rec, prefixes.plan()).map_err(analysis_failed);
            // spectrum.csv is written (not yet committed) while the summary thread works.
            let file = spectrum.as_ref().ok().map(|r| {
                write_uncommitted(&spectrum_path, |w| prefixes.write_csv(w, r))
                    .map_err(|e| CliError::write(&spectrum_path, e))
            });
            let (summary, stats) = summary
                .join()
                .unwrap_or_else(|p| std::panic::resume_unwind(p));
            let stats = stats.map_err(analysis_failed)?;
            let analysis = spectrum?.with_stats(stats);
            let spectrum = file.expect("the spectrum")?;
            let summary = summary
                .map_err(analysis_failed)?
                .with_steady_state(analysis.summary.clone());
            Ok((analysis, summary, spectrum))
        })
    };
    let Streamed {
        rec,
        end,
        wall,
        file: series,
        post: (analysis, summary, spectrum),
    } = run_streaming(
        &sim,
        &columns,
        args.format,
        &out,
        signal_columns(&case, &columns),
        || SpectrumPrefixes::of(&sim),
        analyse,
    )?;

    let series_path = out.join(args.format.file_name());
    series
        .commit()
        .map_err(|e| CliError::write(&series_path, e))?;
    let results = Results {
        sim: &sim,
        columns: &columns,
        rec: &rec,
        analysis: &analysis,
        summary: &summary,
    };
    write_results(args, out, results, spectrum)?;
    let st = &analysis.summary.stats;
    report(format_args!(
        "geardyn run: {} samples, DTE {:.6e} … {:.6e} m, {} ({}, {:.3} impacts/T_m), {} steps in {:.1} ms → {}",
        rec.len(),
        summary.dte.min,
        summary.dte.max,
        st.period.period_label,
        st.contact.regime.name(),
        st.contact.impacts_per_mesh_period,
        end.statistics.accepted_steps,
        wall * 1e3,
        args.out.display()
    ));
    Ok(())
}
