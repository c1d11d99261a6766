//! Axes: ranges, tick positions and tick labels, linear or logarithmic.
//!
//! Every chart is drawn on linear chart coordinates: a log axis maps a value v to log10(v).
//! An [`AxisMap`] holds the chart range, the labelled ticks and the minor grid of one axis, all
//! chosen here (plotters only draws them), so that tick labels follow one format per axis:
//! - linear: `v / 10^exp` with the fewest decimals that keep every tick exact and distinct;
//!   the engineering factor `(×10ⁿ)` goes into the axis title;
//! - log: plain numbers when every tick lies in 0.01 … 99 999 (where a linear axis needs no
//!   scale factor either), otherwise `10ⁿ` and `m×10ⁿ`.

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use std::ops::Range;

/// A linear chart coordinate with the ticks and minor grid of an [`AxisMap`] (plotters draws
/// exactly these; the labels come from [`AxisMap::label`]).
#[derive(Clone)]
pub(super) struct Ticked {
    inner: RangedCoordf64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;
    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }
    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }
    fn range(&self) -> Range<f64> {
        self.inner.range()
    }
}

/// Widens a degenerate interval and adds `margin` (fraction of the span) on both sides.
pub(super) fn pad_linear(lo: f64, hi: f64, margin: f64) -> (f64, f64) {
    if hi > lo {
        let d = (hi - lo) * margin;
        (lo - d, hi + d)
    } else {
        let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        (lo - d, hi + d)
    }
}

/// Log range widened to whole decades (so that there is always a labelled tick).
pub(super) fn pad_log(lo: f64, hi: f64) -> (f64, f64) {
    let a = lo.log10().floor();
    let mut b = hi.log10().ceil();
    if b <= a {
        b = a + 1.0;
    }
    (10f64.powf(a), 10f64.powf(b))
}

/// Log range with `margin` (fraction of the span in decades) on both sides; a single value
/// gets ±10 %.
pub(super) fn pad_log_margin(lo: f64, hi: f64, margin: f64) -> (f64, f64) {
    if hi > lo {
        let d = (hi / lo).log10() * margin;
        (lo / 10f64.powf(d), hi * 10f64.powf(d))
    } else {
        (lo / 1.1, hi * 1.1)
    }
}

/// Widens `lo..hi` symmetrically to a span of at least `floor`, so that numerical noise on
/// a constant is drawn as the flat line it is rather than stretched over the whole axis.
pub(super) fn floor_span(lo: f64, hi: f64, floor: f64) -> (f64, f64) {
    if hi - lo >= floor || floor <= 0.0 || !floor.is_finite() {
        return (lo, hi);
    }
    let mid = 0.5 * (lo + hi);
    (mid - 0.5 * floor, mid + 0.5 * floor)
}

/// Formatting of one linear axis: ticks shown as `v / 10^exp` with `decimals` decimals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct TickFormat {
    pub(super) exp: i32,
    decimals: usize,
    step: f64,
}

impl TickFormat {
    /// The format for the ticks plotters chooses on `lo..hi` with at most `n` labels.
    pub(super) fn for_axis(lo: f64, hi: f64, n: usize) -> Self {
        Self::for_ticks(&RangedCoordf64::from(lo..hi).key_points(n), lo, hi)
    }

    /// Chooses the format for `ticks` on `lo..hi`: an engineering exponent when the
    /// magnitudes are ≥ 1e5 or < 1e-2, and the fewest decimals that keep all ticks distinct
    /// and exact.
    pub(super) fn for_ticks(ticks: &[f64], lo: f64, hi: f64) -> Self {
        let step = ticks
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min)
            .min(hi - lo);
        let mag = lo.abs().max(hi.abs());
        let e = if mag > 0.0 {
            mag.log10().floor() as i32
        } else {
            0
        };
        let exp = if !(-2..5).contains(&e) {
            e.div_euclid(3) * 3
        } else {
            0
        };
        let scale = 10f64.powi(exp);
        let mut decimals = 0;
        while decimals < 10 {
            let tol = 1e-6 * step / scale;
            let exact = ticks.iter().all(|&t| {
                let s = t / scale;
                let p = 10f64.powi(decimals as i32);
                ((s * p).round() / p - s).abs() <= tol
            });
            if exact {
                break;
            }
            decimals += 1;
        }
        TickFormat {
            exp,
            decimals,
            step,
        }
    }

    pub(super) fn format(&self, v: f64) -> String {
        if v.abs() < 1e-9 * self.step {
            return "0".to_string();
        }
        format!("{:.*}", self.decimals, v / 10f64.powi(self.exp))
    }

    /// Axis title with the scale factor appended when there is one.
    pub(super) fn title(&self, label: &str) -> String {
        if self.exp == 0 {
            label.to_string()
        } else {
            format!("{label}  (×10{})", superscript(self.exp))
        }
    }
}

pub(super) fn superscript(n: i32) -> String {
    n.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
}

/// Log-axis tick label of `v` in scientific form: `10ⁿ` for a power of ten, else `m×10ⁿ`.
pub(super) fn format_log_tick(v: f64) -> String {
    let e = (v.log10() + 1e-9).floor() as i32;
    let m = v / 10f64.powi(e);
    if (m - 1.0).abs() < 1e-6 {
        format!("10{}", superscript(e))
    } else {
        format!("{}×10{}", (m * 10.0).round() / 10.0, superscript(e))
    }
}

/// Plain log-axis tick label (used when every tick of the axis lies in 0.01 … 99 999).
fn format_plain(v: f64) -> String {
    let e = (v.log10() + 1e-9).floor() as i32;
    let decimals = (-e).max(0) as usize;
    format!("{v:.decimals$}")
}

/// One axis in chart coordinates.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct AxisMap {
    /// Logarithmic (chart coordinate = log10 of the value).
    pub(super) log: bool,
    /// Chart range.
    pub(super) lo: f64,
    /// Chart range.
    pub(super) hi: f64,
    /// Labelled ticks: chart coordinate and label.
    pub(super) ticks: Vec<(f64, String)>,
    /// Minor grid lines, chart coordinates.
    pub(super) minor: Vec<f64>,
    /// Linear axes: the engineering factor of the labels (for the title).
    format: Option<TickFormat>,
}

impl AxisMap {
    /// A linear axis over `lo..hi` with at most `n` labels, or with ticks at every multiple
    /// of `step` inside the range.
    pub(super) fn linear(lo: f64, hi: f64, n: usize, step: Option<f64>) -> Self {
        let ticks: Vec<f64> = match step {
            Some(st) if st > 0.0 && (hi - lo) / st <= 100.0 => {
                let k0 = (lo / st - 1e-9).ceil() as i64;
                let k1 = (hi / st + 1e-9).floor() as i64;
                (k0..=k1).map(|k| k as f64 * st).collect()
            }
            _ => RangedCoordf64::from(lo..hi).key_points(n),
        };
        let f = TickFormat::for_ticks(&ticks, lo, hi);
        let minor = minor_linear(&ticks, lo, hi);
        AxisMap {
            log: false,
            lo,
            hi,
            ticks: ticks.iter().map(|&t| (t, f.format(t))).collect(),
            minor,
            format: Some(f),
        }
    }

    /// A log axis over the values `lo..hi` (both > 0) with at most `n` labels.
    pub(super) fn log(lo: f64, hi: f64, n: usize) -> Self {
        let (clo, chi) = (lo.log10(), hi.log10());
        let values = log_ticks(clo, chi, n.max(2));
        let plain = values.iter().all(|&v| (0.01..1e5).contains(&v));
        let label = |v: f64| {
            if plain {
                format_plain(v)
            } else {
                format_log_tick(v)
            }
        };
        let mut minor = Vec::new();
        for d in (clo.floor() as i32)..=(chi.ceil() as i32) {
            for m in 2..=9 {
                let c = (m as f64).log10() + d as f64;
                if c > clo && c < chi {
                    minor.push(c);
                }
            }
        }
        AxisMap {
            log: true,
            lo: clo,
            hi: chi,
            ticks: values.iter().map(|&v| (v.log10(), label(v))).collect(),
            minor,
            format: None,
        }
    }

    /// Chart coordinate of value `v`; `None` if it cannot be drawn (non-finite; ≤ 0 on a
    /// log axis).
    pub(super) fn map(&self, v: f64) -> Option<f64> {
        match (v.is_finite(), self.log) {
            (false, _) => None,
            (true, false) => Some(v),
            (true, true) => (v > 0.0).then(|| v.log10()),
        }
    }

    /// Label of the tick at chart coordinate `c`.
    pub(super) fn label(&self, c: f64) -> String {
        let tol = 1e-9 * (self.hi - self.lo).abs().max(f64::MIN_POSITIVE);
        self.ticks
            .iter()
            .find(|(t, _)| (t - c).abs() <= tol)
            .map(|(_, l)| l.clone())
            .unwrap_or_default()
    }

    /// The chart coordinate of this axis, for plotters.
    pub(super) fn coord(&self) -> Ticked {
        Ticked {
            inner: RangedCoordf64::from(self.lo..self.hi),
            bold: self.ticks.iter().map(|t| t.0).collect(),
            light: self.minor.clone(),
        }
    }

    /// The axis title with the scale factor of the labels, if any.
    pub(super) fn title(&self, label: &str) -> String {
        self.format
            .map_or_else(|| label.to_string(), |f| f.title(label))
    }
}

/// Minor grid between linear ticks: quarters when the tick step's mantissa is 2 or 6
/// (e.g. 15° between 60° ticks), fifths otherwise.
fn minor_linear(ticks: &[f64], lo: f64, hi: f64) -> Vec<f64> {
    let step = match ticks {
        [a, b, ..] => b - a,
        _ => return Vec::new(),
    };
    let m = step / 10f64.powf(step.log10().floor());
    let parts = if (m - 2.0).abs() < 1e-6 || (m - 6.0).abs() < 1e-6 {
        4.0
    } else {
        5.0
    };
    let sub = step / parts;
    let k0 = ((lo - ticks[0]) / sub).ceil() as i64;
    let k1 = ((hi - ticks[0]) / sub).floor() as i64;
    (k0..=k1)
        .filter(|k| k.rem_euclid(parts as i64) != 0)
        .map(|k| ticks[0] + k as f64 * sub)
        .collect()
}

/// Tick values of a log axis over chart range `clo..chi`: whole decades (every m-th one if
/// there are more than `n`); with fewer than four decades inside, 1×, 2× and 5× each decade
/// when at most `n` of them fit (every integer multiple when fewer than two do).
fn log_ticks(clo: f64, chi: f64, n: usize) -> Vec<f64> {
    let eps = 1e-9 * (chi - clo).abs().max(1e-12);
    let inside = |c: f64| c >= clo - eps && c <= chi + eps;
    let with = |mults: &[f64]| -> Vec<f64> {
        let mut v = Vec::new();
        for d in (clo.floor() as i32)..=(chi.ceil() as i32) {
            for &m in mults {
                let x = m * 10f64.powi(d);
                if inside(x.log10()) {
                    v.push(x);
                }
            }
        }
        v
    };
    let decades = with(&[1.0]);
    let coarse = with(&[1.0, 2.0, 5.0]);
    if decades.len() >= 4 || (decades.len() >= 2 && coarse.len() > n) {
        let every = decades.len().div_ceil(n).max(1);
        return decades.into_iter().step_by(every).collect();
    }
    if coarse.len() >= 2 && coarse.len() <= n {
        return coarse;
    }
    let fine = with(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
    let every = fine.len().div_ceil(n).max(1);
    fine.into_iter().step_by(every).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(a: &AxisMap) -> Vec<String> {
        a.ticks.iter().map(|t| t.1.clone()).collect()
    }

    #[test]
    fn log_ticks_use_one_format_per_axis() {
        // 1e-5 … 1: every label scientific, none plain.
        let a = AxisMap::log(1e-5, 1.0, 8);
        assert_eq!(labels(&a), ["10⁻⁵", "10⁻⁴", "10⁻³", "10⁻²", "10⁻¹", "10⁰"]);
        // 0.1 … 100: plain numbers throughout.
        assert_eq!(
            labels(&AxisMap::log(0.1, 100.0, 8)),
            ["0.1", "1", "10", "100"]
        );
        // Less than a decade: 2× and 5× steps, all plain or all scientific.
        assert_eq!(
            labels(&AxisMap::log(1000.0, 30000.0, 8)),
            ["1000", "2000", "5000", "10000", "20000"]
        );
        assert_eq!(
            labels(&AxisMap::log(1e-6, 1e-4, 8)),
            [
                "10⁻⁶",
                "2×10⁻⁶",
                "5×10⁻⁶",
                "10⁻⁵",
                "2×10⁻⁵",
                "5×10⁻⁵",
                "10⁻⁴"
            ]
        );
        assert_eq!(format_log_tick(1e-5), "10⁻⁵");
        assert_eq!(format_log_tick(0.01), "10⁻²");
    }

    #[test]
    fn a_tick_step_puts_ticks_on_its_multiples() {
        let a = AxisMap::linear(0.0, 360.0, 5, Some(60.0));
        assert_eq!(labels(&a), ["0", "60", "120", "180", "240", "300", "360"]);
        assert!(a.minor.contains(&15.0) && !a.minor.contains(&60.0));
    }

    #[test]
    fn a_span_floor_keeps_noise_flat_and_labels_distinct() {
        // 3e-14 m of noise on a 15.65 µm value, plotted in µm with the floor 1e-6 × value.
        let (v, noise) = (15.650_3, 3e-8);
        let (lo, hi) = floor_span(v, v + noise, 1e-6 * v);
        assert!((hi - lo - 1e-6 * v).abs() < 1e-15);
        let (lo, hi) = pad_linear(lo, hi, 0.05);
        let a = AxisMap::linear(lo, hi, 8, None);
        let l = labels(&a);
        let mut d = l.clone();
        d.dedup();
        assert_eq!(l, d, "repeated tick labels {l:?}");
        assert!(l.len() >= 3, "{l:?}");
    }
}
