//! Helpers shared by the benchmark programs: the paper case, a streaming sink that keeps only
//! statistics, timing, and CSV reading.
#![allow(dead_code)]

use geardyn::case::{Case, CaseFile};
use geardyn::simulation::{SampleRef, SampleSink};
use std::time::Instant;

/// The paper case with `--set`-style overrides.
pub fn paper_case(sets: &[&str]) -> Case {
    let mut file = CaseFile::paper();
    for s in sets {
        file.set(s).expect("valid --set");
    }
    file.resolve().expect("valid case")
}

/// Keeps min/max/sum of the DTE only: memory does not grow with the number of samples.
#[derive(Debug, Clone, Copy)]
pub struct DteStats {
    pub min: f64,
    pub max: f64,
    pub sum: f64,
    pub count: usize,
}

impl Default for DteStats {
    fn default() -> Self {
        Self {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            sum: 0.0,
            count: 0,
        }
    }
}

impl SampleSink for DteStats {
    #[inline]
    fn sample(&mut self, _i: usize, s: &SampleRef<'_>) {
        let mesh = s.mesh;
        self.min = self.min.min(mesh.dte);
        self.max = self.max.max(mesh.dte);
        self.sum += mesh.dte;
        self.count += 1;
    }
}

/// Keeps the DTE samples (for error measurement against a reference).
#[derive(Debug, Clone, Default)]
pub struct DteTrace(pub Vec<f64>);

impl SampleSink for DteTrace {
    #[inline]
    fn sample(&mut self, _i: usize, s: &SampleRef<'_>) {
        self.0.push(s.mesh.dte);
    }
}

/// Best (minimum) and median wall time [s] of `reps` runs of `f`, which returns a value kept alive.
pub fn time_best_median<T>(reps: usize, mut f: impl FnMut() -> T) -> (f64, f64, T) {
    let mut times = Vec::with_capacity(reps);
    let mut last = None;
    for _ in 0..reps.max(1) {
        let t0 = Instant::now();
        let v = std::hint::black_box(f());
        times.push(t0.elapsed().as_secs_f64());
        last = Some(v);
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    (times[0], times[times.len() / 2], last.unwrap())
}

/// Reads a `t,dte` CSV with a header row; returns (t, dte).
pub fn read_t_dte(path: &str) -> (Vec<f64>, Vec<f64>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut t = Vec::new();
    let mut d = Vec::new();
    for line in text.lines().skip(1) {
        let mut it = line.split(',');
        let (Some(a), Some(b)) = (it.next(), it.next()) else {
            continue;
        };
        t.push(a.trim().parse().unwrap());
        d.push(b.trim().parse().unwrap());
    }
    (t, d)
}

/// Max |a − b| over two equally long series.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "series of different length");
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Peak resident set size of this process [kB] (Linux VmHWM), 0 where unavailable.
pub fn peak_rss_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse().ok()))
        })
        .unwrap_or(0)
}
