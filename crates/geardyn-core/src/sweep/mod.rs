//! Parameter sweeps: one- and two-parameter grids of runs, independent or with continuation,
//! in parallel, shardable across machines and resumable after a kill.
//!
//! # The grid
//! A sweep varies any numeric case key ([`Axis`]; `load.input_speed_rpm`, `pinion.eccentricity`,
//! `mesh.backlash`, …) over `steps` values from `from` to `to`, both ends included, evenly or
//! logarithmically spaced; an optional second axis makes a grid. Every point is a full run of
//! the case with the key(s) set, analysed by [`steady::SteadySink`]: no time history is kept,
//! memory is flat in the number of points.
//!
//! Points are numbered row by row: for each direction (in the order given), for each value of
//! the second axis, for each value of the first. That number is the `point` column of
//! `points.csv` and fixes the order of every output file.
//!
//! # Independent points and continuation
//! [`Direction::Independent`] points each start from the case's initial state and run in
//! parallel (rayon). [`Direction::Up`] and [`Direction::Down`] walk the first axis upwards or
//! downwards, one chain per value of the second axis, and carry the whole dynamic state from one
//! point into the next (docs/model.md §8), so that a response stays on its branch and the up and down
//! sweeps show the jump hysteresis of the backlash nonlinearity. Chains run in parallel with one
//! another, the points of a chain in order.
//!
//! The carried state is the 12 coordinates and velocities **and the phases**. The nominal angles
//! are ω·t (mesh position z1·ω1·t/2π, eccentricity angles ω_i·t + θ_i + β_i), so a point that ends
//! at time `t_end` with speed ω1,old has reached the nominal pinion angle Φ = ω1,old·t_end; the
//! next point restarts at `t0 = Φ/ω1,new`. There the mesh-stiffness wave and both eccentricity
//! angles (ω2·t = (z1/z2)·Φ) continue exactly where they were, and the state vector carries
//! over unchanged: a speed step at fixed θ, θ̇ changes neither δ nor δ̇, since R1·ω1 = R2·ω2.
//! For a key that is not the speed ω1 is unchanged and t0 = t_end. (Sweeping a tooth count
//! changes the meaning of the phase; such a chain is continuous in Φ only.) Each point then runs
//! its transient again before its kept window. A failed point restarts its chain from the
//! case's initial state.
//!
//! # Window and transient in mesh periods
//! A case's `simulation.duration` and `transient` are in seconds, so at a fixed duration a
//! speed sweep keeps many more mesh periods at high speed than at low. [`SweepSpec::mesh_periods`]
//! sets the kept window of every point to exactly that many mesh periods at its own speed, and
//! [`SweepSpec::transient_periods`] the transient likewise. With both in whole mesh periods,
//! every point of a chain that starts at t = 0 starts and ends at mesh phase 0, and the mesh
//! Poincaré section falls on the start of a double-tooth zone.
//!
//! # Files, sharding, resuming
//! See [`run`]: each finished point is appended, whole, to `points.journal` (JSON lines) and
//! flushed; a kill loses at most the points in flight, and `resume` keeps the complete lines,
//! continues each chain from its last journaled state and computes only what is missing. At the
//! end `points.csv` and `poincare.csv` are written atomically from the journal, sorted by point,
//! so the result does not depend on the thread count, on the order points finished in, or on
//! interruptions. `shard = (I, N)` computes only the tasks (independent points, or whole chains)
//! whose number is I mod N; [`merge`] joins shard folders into the unsharded result.
//!
//! With the cargo feature `parquet`, `points.parquet` and `poincare.parquet` are written next to
//! the CSVs, from the same rows and just as atomically: the same columns, typed (INT64 counts,
//! DOUBLE numbers bit-identical to the CSV's, UTF8 names, null where a CSV cell is empty). See
//! `parquet_tables.rs` and `docs/parquet.md`.

#[cfg(feature = "parquet")]
pub(crate) mod parquet_tables;
pub mod per_mesh;
pub mod single;
pub mod steady;
pub(crate) mod table;

#[cfg(test)]
mod tests;

pub use table::{parse_table, read_table, Table};

use crate::case::{CaseError, CaseFile};
use crate::integrator::Statistics;
use crate::simulation::{Simulation, Start};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fs::{File, OpenOptions};
use std::io::{self, BufRead, BufReader, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use steady::{PeriodTest, SteadySink, SteadyState};

/// One swept parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// Case key `section.key`.
    pub key: String,
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values, both ends included (≥ 1).
    pub steps: usize,
    /// Logarithmic spacing (from and to must then be > 0).
    pub log: bool,
    /// The values themselves, in order, instead of the spaced grid (`from`, `to` and `steps`
    /// are then its first, last and count; the Python module's `sweep(values=…)`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub list: Option<Vec<f64>>,
}

impl Axis {
    /// The values, `from` first and `to` last (exactly).
    pub fn values(&self) -> Vec<f64> {
        if let Some(list) = &self.list {
            return list.clone();
        }
        if self.steps <= 1 {
            return vec![self.from];
        }
        let n = (self.steps - 1) as f64;
        (0..self.steps)
            .map(|i| {
                if i + 1 == self.steps {
                    self.to
                } else if i == 0 {
                    self.from
                } else if self.log {
                    let (a, b) = (self.from.ln(), self.to.ln());
                    (a + (b - a) * i as f64 / n).exp()
                } else {
                    self.from + (self.to - self.from) * i as f64 / n
                }
            })
            .collect()
    }
}

/// Whether `key` is a numeric key of `file`: set to a number in it, or taking one when set (a
/// key the case derives, such as a diameter-defined shaft's stiffness, is numeric once set). An
/// unknown key is the case's error, which names the allowed ones.
pub fn is_numeric_key(file: &CaseFile, key: &str) -> Result<bool, CaseError> {
    if file.get_f64(key).is_some() {
        return Ok(true);
    }
    let mut probe = file.clone();
    probe.set_value(key, toml::Value::Float(1.0))?;
    Ok(probe.get_f64(key).is_some())
}

/// Whether `key` holds an integer in the resolved case (tooth counts, sample counts, …): a
/// sweep over it takes whole values only.
pub fn is_integer_key(resolved: &toml::Table, key: &str) -> bool {
    key.split_once('.')
        .and_then(|(section, name)| resolved.get(section)?.get(name))
        .is_some_and(toml::Value::is_integer)
}

impl Axis {
    /// The first value that is not a whole number, if any.
    pub fn fractional_value(&self) -> Option<f64> {
        self.values().into_iter().find(|v| v.fract() != 0.0)
    }
}

/// How the points of a sweep are started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// Each point from the case's initial state.
    Independent,
    /// Continuation along the first axis, upwards.
    Up,
    /// Continuation along the first axis, downwards.
    Down,
}

impl Direction {
    /// Name in files.
    pub fn name(self) -> &'static str {
        match self {
            Direction::Independent => "independent",
            Direction::Up => "up",
            Direction::Down => "down",
        }
    }
}

/// What a sweep computes (everything that determines its results).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    /// First (continuation) axis.
    pub axis: Axis,
    /// Optional second axis.
    pub axis2: Option<Axis>,
    /// Directions, run in this order.
    pub directions: Vec<Direction>,
    /// Kept window of each point in mesh periods at its own speed (overrides `simulation.duration`).
    pub mesh_periods: Option<u32>,
    /// Transient of each point in mesh periods (overrides `simulation.transient`).
    pub transient_periods: Option<u32>,
    /// Poincaré section and period detection.
    pub period_test: PeriodTest,
}

/// One point of the grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Row number in `points.csv`.
    pub index: usize,
    /// Direction.
    pub direction: Direction,
    /// Value of the first axis.
    pub value: f64,
    /// Value of the second axis, if any.
    pub value2: Option<f64>,
}

/// A unit of work: one independent point, or a continuation chain in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    /// Task number (shards take tasks by number mod N).
    pub number: usize,
    /// Its points, in computation order.
    pub points: Vec<Point>,
}

impl SweepSpec {
    /// Every point, in row order.
    pub fn points(&self) -> Vec<Point> {
        let mut v: Vec<Point> = self.tasks().into_iter().flat_map(|t| t.points).collect();
        v.sort_by_key(|p| p.index);
        v
    }

    /// The tasks, numbered in a fixed order.
    pub fn tasks(&self) -> Vec<Task> {
        let v1 = self.axis.values();
        let v2: Vec<Option<f64>> = match &self.axis2 {
            Some(a) => a.values().into_iter().map(Some).collect(),
            None => vec![None],
        };
        let (n1, n2) = (v1.len(), v2.len());
        let mut tasks = Vec::new();
        for (d, &direction) in self.directions.iter().enumerate() {
            for (i2, &value2) in v2.iter().enumerate() {
                let point = |i1: usize| Point {
                    index: (d * n2 + i2) * n1 + i1,
                    direction,
                    value: v1[i1],
                    value2,
                };
                match direction {
                    Direction::Independent => {
                        for i1 in 0..n1 {
                            tasks.push(vec![point(i1)]);
                        }
                    }
                    Direction::Up => tasks.push((0..n1).map(point).collect()),
                    Direction::Down => tasks.push((0..n1).rev().map(point).collect()),
                }
            }
        }
        tasks
            .into_iter()
            .enumerate()
            .map(|(number, points)| Task { number, points })
            .collect()
    }

    /// The simulation of one point of `base`.
    pub fn simulation(&self, base: &CaseFile, point: &Point) -> Result<Simulation, CaseError> {
        let mut file = base.clone();
        set_number(&mut file, &self.axis.key, point.value)?;
        if let (Some(a), Some(v)) = (&self.axis2, point.value2) {
            set_number(&mut file, &a.key, v)?;
        }
        let mut case = file.resolve()?;
        let tm = case.mesh_period();
        if let Some(n) = self.mesh_periods {
            case.simulation.duration = n as f64 * tm;
        }
        if let Some(n) = self.transient_periods {
            case.simulation.transient = n as f64 * tm;
        }
        case.simulation()
    }
}

/// Sets a numeric key: as an integer where the key table says it is an integer key (teeth, …)
/// and the value is whole, else as a float.
fn set_number(file: &mut CaseFile, key: &str, value: f64) -> Result<(), CaseError> {
    file.set_number(key, value)
}

/// State carried from one point of a chain to the next (all f64 stored bit-exactly).
#[derive(Debug, Clone, PartialEq)]
pub struct Carry {
    /// End time of the point [s].
    pub time: f64,
    /// Its nominal speed of the driving body (the pinion's ω1) [rad/s].
    pub omega1: f64,
    /// End state.
    pub state: Vec<f64>,
    /// Step size proposed at the end [s].
    pub next_step: f64,
}

impl Carry {
    fn to_hex(&self) -> Vec<String> {
        let mut v = vec![self.time, self.omega1, self.next_step];
        v.extend_from_slice(&self.state);
        v.iter().map(|x| format!("{:016x}", x.to_bits())).collect()
    }
    fn from_hex(v: &[String]) -> Option<Self> {
        if v.len() < 4 {
            return None;
        }
        let x: Vec<f64> = v
            .iter()
            .map(|s| u64::from_str_radix(s, 16).ok().map(f64::from_bits))
            .collect::<Option<_>>()?;
        let state = x[3..].to_vec();
        Some(Carry {
            time: x[0],
            omega1: x[1],
            next_step: x[2],
            state,
        })
    }
}

/// The result of one point.
#[derive(Debug, Clone)]
pub struct PointResult {
    /// The point.
    pub point: Point,
    /// Mesh frequency there [Hz] (NaN if the case did not resolve).
    pub mesh_frequency_hz: f64,
    /// Statistics, or why the point failed.
    pub outcome: Result<(SteadyState, Statistics), String>,
    /// State for the next point of the chain.
    pub carry: Option<Carry>,
}

/// Computes one point from `carry` (or the initial state).
pub fn compute_point(
    spec: &SweepSpec,
    base: &CaseFile,
    point: &Point,
    carry: Option<Carry>,
) -> PointResult {
    let sim = match spec.simulation(base, point) {
        Ok(s) => s,
        Err(e) => {
            return PointResult {
                point: *point,
                mesh_frequency_hz: f64::NAN,
                outcome: Err(e.to_string()),
                carry: None,
            }
        }
    };
    let start = match carry {
        Some(c) => Start {
            time: c.omega1 * c.time / sim.reference_speed(),
            state: c.state,
            first_step: Some(c.next_step),
        },
        None => match sim.default_start() {
            Ok(s) => s,
            Err(e) => {
                return PointResult {
                    point: *point,
                    mesh_frequency_hz: sim.mesh_frequency(),
                    outcome: Err(e.to_string()),
                    carry: None,
                }
            }
        },
    };
    let mut sink = SteadySink::new(&sim, start.time, spec.period_test);
    let fm = sim.mesh_frequency();
    match sim.run_from(start, &mut sink) {
        Ok(end) => {
            let carry = Carry {
                time: end.end.time,
                omega1: sim.reference_speed(),
                state: end.end.state.clone(),
                next_step: end.end.next_step,
            };
            let ok = end.end.state.iter().all(|x| x.is_finite());
            let outcome = if ok {
                sink.finish().map(|s| (s, end.statistics))
            } else {
                Err("the final state is not finite".into())
            };
            let carry = outcome.is_ok().then_some(carry);
            PointResult {
                point: *point,
                mesh_frequency_hz: fm,
                outcome,
                carry,
            }
        }
        Err(e) => PointResult {
            point: *point,
            mesh_frequency_hz: fm,
            outcome: Err(e.to_string()),
            carry: None,
        },
    }
}

/// How a sweep is run (nothing here changes its results).
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// `(I, N)`: compute only tasks with number ≡ I (mod N).
    pub shard: Option<(usize, usize)>,
    /// Continue from `points.journal` in the output folder.
    pub resume: bool,
    /// Worker threads (`None`: rayon's default, one per core).
    pub threads: Option<usize>,
    /// Stop after this many newly computed points (to test interruption).
    pub limit: Option<usize>,
    /// Draws the plots of the finished folder (the `geardyn` crate's `sweep::plots`).
    pub plots: Option<PlotHook>,
    /// Set (from another thread) to stop: no new point starts, those in flight finish and are
    /// journaled, and the outcome is incomplete (the Python module's Ctrl-C).
    pub cancel: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

/// What draws a finished sweep folder's plots: the core writes only tables, so the caller
/// passes its figure code (the `geardyn` crate's `sweep::plots`).
pub type PlotHook = fn(&Path) -> Result<(), String>;

/// What a finished [`run`] reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Points of this folder (all, or the shard's).
    pub points: usize,
    /// Points computed now (not taken from the journal).
    pub computed: usize,
    /// Points that failed.
    pub failed: usize,
    /// Whether every point of this folder is done (false after `limit` stopped it).
    pub complete: bool,
}

/// Errors of [`run`] and [`merge`] that are not a point's failure.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// I/O on a file.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// The folder holds a different sweep, or shards do not fit together.
    #[error("{0}")]
    Mismatch(String),
}

pub(crate) fn io_err(path: &Path) -> impl FnOnce(io::Error) -> SweepError + '_ {
    move |source| SweepError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// `sweep.json`: what the folder holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// geardyn version.
    pub geardyn_version: String,
    /// The sweep.
    pub spec: SweepSpec,
    /// The case file with `--set` applied (TOML text).
    pub case: String,
    /// Shard `[I, N]`, if any.
    pub shard: Option<(usize, usize)>,
    /// Number of points of the whole sweep.
    pub total_points: usize,
}

#[derive(Debug, Serialize, Deserialize)]
struct JournalLine {
    point: usize,
    row: String,
    poincare: String,
    carry: Option<Vec<String>>,
}

/// Runs `spec` on `base` into `dir`: writes `sweep.json`, appends each finished point to
/// `points.journal`, and at the end writes `points.csv`, `poincare.csv` (and plots).
/// `on_point` is called after each newly computed point (progress).
pub fn run(
    spec: &SweepSpec,
    base: &CaseFile,
    dir: &Path,
    options: &RunOptions,
    on_point: &(dyn Fn(&PointResult) + Sync),
) -> Result<Outcome, SweepError> {
    let tasks: Vec<Task> = spec
        .tasks()
        .into_iter()
        .filter(|t| options.shard.is_none_or(|(i, n)| t.number % n == i))
        .collect();
    let journal_path = dir.join("points.journal");
    let (done, journal) = start_journal(spec, base, dir, &journal_path, options)?;
    let worker = Worker {
        spec,
        base,
        options,
        on_point,
        done,
        journal: Mutex::new(journal),
        counters: Mutex::new((0, None)),
        columns: table::Columns::of(spec),
    };
    let run_all = || {
        tasks
            .par_iter()
            .with_max_len(1)
            .for_each(|t| worker.task(t))
    };
    in_pool(options.threads, run_all)?;
    let Worker {
        counters,
        columns,
        journal,
        ..
    } = worker;
    drop(journal); // closed before the tables are read back from it
    let (computed, write_error) = counters.into_inner().unwrap();
    if let Some(e) = write_error {
        return Err(SweepError::Io {
            path: journal_path,
            source: e,
        });
    }
    let expected: Vec<usize> = tasks
        .iter()
        .flat_map(|t| t.points.iter().map(|p| p.index))
        .collect();
    finish(
        dir,
        &journal_path,
        &columns,
        &expected,
        computed,
        options.plots,
    )
}

/// Runs `work` on a pool of `threads` worker threads, or on rayon's global pool (one per core).
pub(crate) fn in_pool<R: Send>(
    threads: Option<usize>,
    work: impl FnOnce() -> R + Send,
) -> Result<R, SweepError> {
    match threads {
        Some(n) => Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| SweepError::Mismatch(format!("--threads {n}: {e}")))?
            .install(work)),
        None => Ok(work()),
    }
}

/// Writes `sweep.json` and opens `points.journal` for appending: with `resume`, the lines
/// already done (the folder checked to hold the same sweep).
fn start_journal(
    spec: &SweepSpec,
    base: &CaseFile,
    dir: &Path,
    journal_path: &Path,
    options: &RunOptions,
) -> Result<(std::collections::BTreeMap<usize, JournalLine>, File), SweepError> {
    let manifest = Manifest {
        geardyn_version: env!("CARGO_PKG_VERSION").into(),
        spec: spec.clone(),
        case: toml::to_string(base.table()).unwrap_or_default(),
        shard: options.shard,
        total_points: spec.points().len(),
    };
    let manifest_path = dir.join("sweep.json");
    let manifest_text =
        serde_json::to_string_pretty(&manifest).expect("manifest serialises") + "\n";
    let done = open_journal(&manifest_path, journal_path, &manifest_text, options.resume)?;
    // Appended to, not written atomically: listed for the folder's manifest here.
    crate::output::record_written(journal_path);
    let mut journal = OpenOptions::new()
        .append(true)
        .open(journal_path)
        .map_err(io_err(journal_path))?;
    journal
        .seek(io::SeekFrom::End(0))
        .map_err(io_err(journal_path))?;
    Ok((done, journal))
}

/// What the sweep's threads share: the sweep, the journal and the counts.
struct Worker<'a> {
    spec: &'a SweepSpec,
    base: &'a CaseFile,
    options: &'a RunOptions,
    on_point: &'a (dyn Fn(&PointResult) + Sync),
    /// Points journaled before (`resume`).
    done: std::collections::BTreeMap<usize, JournalLine>,
    journal: Mutex<File>,
    /// Points computed now, and the first journal write error.
    counters: Mutex<(usize, Option<io::Error>)>,
    columns: table::Columns,
}

impl Worker<'_> {
    /// Computes the points of `task` that are not journaled yet, in order, each continuing from
    /// the last one's carry; stops at the limit, when cancelled, or on a write error.
    fn task(&self, task: &Task) {
        // Skip the journaled prefix; continue from its last carry.
        let mut carry = None;
        let mut first = 0;
        for (k, p) in task.points.iter().enumerate() {
            match self.done.get(&p.index) {
                Some(l) => {
                    carry = l.carry.as_deref().and_then(Carry::from_hex);
                    first = k + 1;
                }
                None => break,
            }
        }
        for p in &task.points[first..] {
            if !self.may_start() {
                return;
            }
            let r = compute_point(self.spec, self.base, p, carry.take());
            carry = r.carry.clone();
            if let Err(e) = self.journal(p, &r) {
                self.counters.lock().unwrap().1.get_or_insert(e);
                return;
            }
            (self.on_point)(&r);
        }
    }

    /// Counts a point about to start, unless the limit is reached or the sweep is cancelled.
    fn may_start(&self) -> bool {
        let mut c = self.counters.lock().unwrap();
        let cancelled = (self.options.cancel.as_ref())
            .is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed));
        if c.0 >= self.options.limit.unwrap_or(usize::MAX) || cancelled {
            return false;
        }
        c.0 += 1;
        true
    }

    /// Appends the finished point `r` to the journal, whole, and flushes.
    fn journal(&self, p: &Point, r: &PointResult) -> io::Result<()> {
        let line = JournalLine {
            point: p.index,
            row: self.columns.row(r),
            poincare: self.columns.poincare(r),
            carry: r.carry.as_ref().map(Carry::to_hex),
        };
        let mut text = serde_json::to_string(&line).expect("journal line serialises");
        text.push('\n');
        let mut j = self.journal.lock().unwrap();
        j.write_all(text.as_bytes()).and_then(|_| j.flush())
    }
}

/// Writes the tables (and plots) when every point of `expected` is in the journal.
fn finish(
    dir: &Path,
    journal_path: &Path,
    columns: &table::Columns,
    expected: &[usize],
    computed: usize,
    plots: Option<PlotHook>,
) -> Result<Outcome, SweepError> {
    let (lines, _) = read_journal(journal_path)?;
    let mut all: std::collections::BTreeMap<usize, JournalLine> = Default::default();
    for l in lines {
        all.insert(l.point, l);
    }
    let complete = expected.iter().all(|i| all.contains_key(i));
    let failed = all.values().filter(|l| table::row_failed(&l.row)).count();
    if complete {
        write_outputs(dir, columns, all.values())?;
        draw(plots, dir)?;
    }
    Ok(Outcome {
        points: expected.len(),
        computed,
        failed,
        complete,
    })
}

/// Starts the journal: with `resume` and an existing journal, checks that the folder holds the
/// same sweep and returns its complete lines (a torn last line cut); otherwise writes the
/// manifest and an empty journal.
fn open_journal(
    manifest_path: &Path,
    journal_path: &Path,
    manifest_text: &str,
    resume: bool,
) -> Result<std::collections::BTreeMap<usize, JournalLine>, SweepError> {
    let what = "sweep (case, parameters or shard differ)";
    let lines = open_journal_of::<Manifest, JournalLine>(
        manifest_path,
        journal_path,
        manifest_text,
        resume,
        what,
    )?;
    Ok(lines.into_iter().map(|l| (l.point, l)).collect())
}

/// [`open_journal`] for any manifest `M` and journal line `L` (the dataset generator's too):
/// with `resume` and an existing journal, checks that the manifest file holds `manifest_text`
/// (compared as `M`, after the same JSON round trip) and returns the complete lines, the torn
/// last line cut; otherwise writes the manifest and an empty journal. `what` names the
/// folder's contents in the mismatch message.
pub(crate) fn open_journal_of<M, L>(
    manifest_path: &Path,
    journal_path: &Path,
    manifest_text: &str,
    resume: bool,
    what: &str,
) -> Result<Vec<L>, SweepError>
where
    M: PartialEq + serde::de::DeserializeOwned,
    L: serde::de::DeserializeOwned,
{
    if !(resume && journal_path.exists()) {
        crate::output::write_bytes_atomic(manifest_path, manifest_text.as_bytes())
            .map_err(io_err(manifest_path))?;
        File::create(journal_path).map_err(io_err(journal_path))?;
        return Ok(Vec::new());
    }
    let old = std::fs::read_to_string(manifest_path).map_err(io_err(manifest_path))?;
    let old: M = serde_json::from_str(&old)
        .map_err(|e| SweepError::Mismatch(format!("{}: {e}", manifest_path.display())))?;
    // Compare after the same JSON round trip, so float parsing cannot make them differ.
    let new: M = serde_json::from_str(manifest_text).expect("manifest parses");
    if old != new {
        return Err(SweepError::Mismatch(format!(
            "the folder holds a different {what}; use a new --out folder or drop --resume"
        )));
    }
    // Kept, not rewritten: still this command's file for the folder's manifest.
    crate::output::record_written(manifest_path);
    let (lines, valid_len) = read_journal_of(journal_path)?;
    // Cut a line torn by a kill, so that appends start on a fresh line.
    let f = OpenOptions::new()
        .write(true)
        .open(journal_path)
        .map_err(io_err(journal_path))?;
    f.set_len(valid_len).map_err(io_err(journal_path))?;
    Ok(lines)
}

/// Complete journal lines, and the byte length they span.
fn read_journal(path: &Path) -> Result<(Vec<JournalLine>, u64), SweepError> {
    read_journal_of(path)
}

/// The complete lines of a JSON-lines journal of `L`, and the byte length they span (a line
/// torn by a kill, and all after it, are left out).
pub(crate) fn read_journal_of<L: serde::de::DeserializeOwned>(
    path: &Path,
) -> Result<(Vec<L>, u64), SweepError> {
    let f = File::open(path).map_err(io_err(path))?;
    let mut r = BufReader::new(f);
    let mut lines = Vec::new();
    let mut valid = 0u64;
    let mut buf = String::new();
    loop {
        buf.clear();
        let n = r.read_line(&mut buf).map_err(io_err(path))?;
        if n == 0 || !buf.ends_with('\n') {
            break;
        }
        match serde_json::from_str::<L>(buf.trim_end()) {
            Ok(l) => {
                lines.push(l);
                valid += n as u64;
            }
            Err(_) => break,
        }
    }
    Ok((lines, valid))
}

/// Writes `points.csv` and `poincare.csv` (and with the `parquet` feature `points.parquet` and
/// `poincare.parquet`) from the journal lines, in the order given.
fn write_outputs<'a>(
    dir: &Path,
    columns: &table::Columns,
    lines: impl Iterator<Item = &'a JournalLine> + Clone,
) -> Result<(), SweepError> {
    let header = columns.header();
    let poincare_header = columns.poincare_header();
    let p = dir.join("points.csv");
    crate::output::write_atomic(&p, |w| {
        writeln!(w, "{header}")?;
        for l in lines.clone() {
            writeln!(w, "{}", l.row)?;
        }
        Ok(())
    })
    .map_err(io_err(&p))?;
    let p = dir.join("poincare.csv");
    crate::output::write_atomic(&p, |w| {
        writeln!(w, "{poincare_header}")?;
        for l in lines.clone() {
            w.write_all(l.poincare.as_bytes())?;
        }
        Ok(())
    })
    .map_err(io_err(&p))?;
    #[cfg(feature = "parquet")]
    {
        let p = dir.join("points.parquet");
        let rows = lines.clone().map(|l| l.row.as_str());
        parquet_tables::write(&p, &columns.names(), rows).map_err(io_err(&p))?;
        let p = dir.join("poincare.parquet");
        let rows = lines.clone().flat_map(|l| l.poincare.lines());
        parquet_tables::write(&p, &columns.poincare_names(), rows).map_err(io_err(&p))?;
    }
    Ok(())
}

/// Joins shard folders (each a complete `--shard I/N` run of the same sweep) into `out`:
/// `points.csv` and `poincare.csv` identical to those of the unsharded sweep, a `sweep.json`
/// without shard, the merged journal, and the plots if `plots` is given.
pub fn merge(dirs: &[PathBuf], out: &Path, plots: Option<PlotHook>) -> Result<usize, SweepError> {
    let mut manifest: Option<Manifest> = None;
    let mut shards = std::collections::BTreeSet::new();
    let mut all: std::collections::BTreeMap<usize, JournalLine> = Default::default();
    for d in dirs {
        let mp = d.join("sweep.json");
        let text = std::fs::read_to_string(&mp).map_err(io_err(&mp))?;
        let m: Manifest = serde_json::from_str(&text)
            .map_err(|e| SweepError::Mismatch(format!("{}: {e}", mp.display())))?;
        let base = Manifest {
            shard: None,
            ..m.clone()
        };
        match &manifest {
            None => manifest = Some(base),
            Some(first) if *first != base => {
                return Err(SweepError::Mismatch(format!(
                    "{} holds a different sweep from {}",
                    d.display(),
                    dirs[0].display()
                )))
            }
            _ => {}
        }
        if let Some(s) = m.shard {
            if !shards.insert(s) {
                return Err(SweepError::Mismatch(format!(
                    "shard {}/{} given twice ({})",
                    s.0,
                    s.1,
                    d.display()
                )));
            }
        }
        let jp = d.join("points.journal");
        for l in read_journal(&jp)?.0 {
            all.insert(l.point, l);
        }
    }
    let manifest = manifest.ok_or_else(|| SweepError::Mismatch("no folder given".into()))?;
    let missing: Vec<usize> = (0..manifest.total_points)
        .filter(|i| !all.contains_key(i))
        .collect();
    if !missing.is_empty() {
        return Err(SweepError::Mismatch(format!(
            "{} of {} points are missing (first: point {}); merge every shard, each run to the end",
            missing.len(),
            manifest.total_points,
            missing[0]
        )));
    }
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let mp = out.join("sweep.json");
    let text = serde_json::to_string_pretty(&manifest).expect("manifest serialises") + "\n";
    crate::output::write_bytes_atomic(&mp, text.as_bytes()).map_err(io_err(&mp))?;
    let jp = out.join("points.journal");
    crate::output::write_atomic(&jp, |w| {
        for l in all.values() {
            let mut s = serde_json::to_string(l).expect("journal line serialises");
            s.push('\n');
            w.write_all(s.as_bytes())?;
        }
        Ok(())
    })
    .map_err(io_err(&jp))?;
    let columns = table::Columns::of(&manifest.spec);
    write_outputs(out, &columns, all.values())?;
    draw(plots, out)?;
    Ok(all.values().filter(|l| table::row_failed(&l.row)).count())
}

fn draw(plots: Option<PlotHook>, dir: &Path) -> Result<(), SweepError> {
    match plots {
        Some(draw) => draw(dir).map_err(|e| SweepError::Mismatch(format!("plots: {e}"))),
        None => Ok(()),
    }
}
