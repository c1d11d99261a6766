//! Order map of a run whose speed changes: the short-time amplitude spectrum of a signal
//! against the speed of a shaft.
//!
//! The record is cut into segments of `segment` samples, each shifted by `hop` samples from the
//! last; each segment has its mean removed, a Hann window applied, and its one-sided amplitude
//! spectrum taken ([`amplitude_spectrum`], so a sine of amplitude A inside one segment shows as a
//! line of height A). Each segment is placed at the mean shaft speed over it. Segments are sorted
//! by speed and those closer in speed than `1/columns` of the speed range are merged into one
//! column (their spectra averaged): a settled drive, whose many segments share one speed, gives
//! one column, not a smear, and a fast passage through a speed range leaves no empty columns.
//!
//! A line at a fixed order `k` of the shaft speed `n` [rpm] lies on `f = k·n/60`: a straight line
//! through the origin of the map. The mesh orders of a mesh whose driver has `z` teeth and turns
//! at the shaft's speed lie on `f = j·z·n/60`.

use super::spectrum::{amplitude_spectrum, Window};
use super::AnalysisError;

/// Spectra of a signal against shaft speed; see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
pub struct OrderMap {
    /// Column speeds [rpm], strictly increasing.
    pub speed_rpm: Vec<f64>,
    /// Row frequencies [Hz], from the first bin above DC up to the bin at or below `max_hz`.
    pub frequency_hz: Vec<f64>,
    /// Row-major amplitudes `amplitude[row * speed_rpm.len() + column]`, in the signal's unit.
    pub amplitude: Vec<f64>,
    /// Segment duration [s].
    pub segment_duration: f64,
}

/// How to cut the record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segmenting {
    /// Samples per segment (≥ 8).
    pub segment: usize,
    /// Shift between segments [samples] (≥ 1).
    pub hop: usize,
    /// Most columns (≥ 1): speeds closer than range/columns share one.
    pub columns: usize,
    /// Highest frequency kept [Hz].
    pub max_hz: f64,
}

impl OrderMap {
    /// The map of `signal` sampled every `interval` [s], with the shaft at `speed_rpm[i]` at
    /// sample `i`.
    ///
    /// # Errors
    /// [`AnalysisError::TooShort`] if the record is shorter than one segment or the segment is
    /// shorter than 8; [`AnalysisError::NonFinite`] for a bad sample;
    /// [`AnalysisError::InvalidParameter`] for a bad interval, hop, column count or `max_hz`.
    pub fn of(
        signal: &[f64],
        speed_rpm: &[f64],
        interval: f64,
        cut: Segmenting,
    ) -> Result<OrderMap, AnalysisError> {
        super::check_finite("speed", speed_rpm)?;
        super::check_positive("max_hz", cut.max_hz)?;
        for (name, v) in [("hop", cut.hop), ("columns", cut.columns)] {
            if v == 0 {
                return Err(AnalysisError::InvalidParameter {
                    name,
                    value: 0.0,
                    allowed: "at least 1",
                });
            }
        }
        let n = signal.len().min(speed_rpm.len());
        if cut.segment < 8 || n < cut.segment {
            return Err(AnalysisError::TooShort {
                what: "order-map record",
                len: n.min(cut.segment),
                min: cut.segment.max(8),
            });
        }
        let mut segments = Vec::new();
        let mut start = 0;
        while start + cut.segment <= n {
            let range = start..start + cut.segment;
            let x = &signal[range.clone()];
            let mean = x.iter().sum::<f64>() / x.len() as f64;
            let centred: Vec<f64> = x.iter().map(|v| v - mean).collect();
            let s = amplitude_spectrum(&centred, interval, Window::Hann)?;
            let speed = speed_rpm[range].iter().sum::<f64>() / cut.segment as f64;
            segments.push((speed, s));
            start += cut.hop;
        }
        let bins = &segments[0].1.frequency;
        let rows: Vec<usize> = (1..bins.len()).filter(|&k| bins[k] <= cut.max_hz).collect();
        let frequency_hz = rows.iter().map(|&k| bins[k]).collect();
        segments.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (lo, hi) = (segments[0].0, segments[segments.len() - 1].0);
        let gap = (hi - lo) / cut.columns as f64;
        // Columns: runs of segments whose speeds lie within `gap` of the run's first.
        let mut columns: Vec<(f64, Vec<f64>, usize)> = Vec::new();
        for (speed, s) in &segments {
            let amps = rows.iter().map(|&k| s.amplitude[k]);
            match columns.last_mut() {
                Some((first, sum, count)) if speed - *first <= gap => {
                    sum.iter_mut().zip(amps).for_each(|(a, b)| *a += b);
                    *count += 1;
                }
                _ => columns.push((*speed, amps.collect(), 1)),
            }
        }
        let centres: Vec<f64> = column_speeds(&segments, &columns);
        let nx = columns.len();
        let mut amplitude = vec![0.0; rows.len() * nx];
        for (c, (_, sum, count)) in columns.iter().enumerate() {
            for (r, a) in sum.iter().enumerate() {
                amplitude[r * nx + c] = a / *count as f64;
            }
        }
        Ok(OrderMap {
            speed_rpm: centres,
            frequency_hz,
            amplitude,
            segment_duration: cut.segment as f64 * interval,
        })
    }
}

/// Mean speed of each column's segments (the segments are sorted, columns are runs of them).
fn column_speeds(
    segments: &[(f64, super::Spectrum)],
    columns: &[(f64, Vec<f64>, usize)],
) -> Vec<f64> {
    let mut out = Vec::with_capacity(columns.len());
    let mut i = 0;
    for (_, _, count) in columns {
        let s: f64 = segments[i..i + count].iter().map(|(v, _)| v).sum();
        out.push(s / *count as f64);
        i += count;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// A run-up at constant acceleration carrying a line at order 20 of the shaft (a 20-tooth
    /// mesh) of amplitude 2: each column's largest bin is the bin nearest 20·n/60 for the
    /// column's speed n, and its height is near 2 (a Hann window's scalloping loss is at most
    /// 15 %, and the frequency sweeps within a segment).
    #[test]
    fn an_order_line_lies_on_f_equals_order_times_speed() {
        let (dt, n) = (1e-4, 20_000);
        let accel = 1500.0 / (n as f64 * dt); // rpm per second: 0 → 1500 rpm
        let speed: Vec<f64> = (0..n).map(|i| 300.0 + accel * i as f64 * dt).collect();
        // Shaft angle φ = ∫ 2π n/60 dt, exact for the linear ramp.
        let signal: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 * dt;
                let phi = TAU / 60.0 * (300.0 * t + 0.5 * accel * t * t);
                2.0 * (20.0 * phi).sin() + 5.0
            })
            .collect();
        let cut = Segmenting {
            segment: 512,
            hop: 128,
            columns: 60,
            max_hz: 1500.0,
        };
        let map = OrderMap::of(&signal, &speed, dt, cut).unwrap();
        let nx = map.speed_rpm.len();
        assert!(nx > 30 && nx <= 60, "{nx} columns");
        assert!(map.speed_rpm.windows(2).all(|w| w[1] > w[0]));
        let df = map.frequency_hz[1] - map.frequency_hz[0];
        for (c, &rpm) in map.speed_rpm.iter().enumerate() {
            let (r, a) = (0..map.frequency_hz.len())
                .map(|r| (r, map.amplitude[r * nx + c]))
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            let expected = 20.0 * rpm / 60.0;
            assert!(
                (map.frequency_hz[r] - expected).abs() <= df,
                "{rpm} rpm: peak at {} Hz, expected {expected} Hz",
                map.frequency_hz[r]
            );
            assert!((1.6..=2.05).contains(&a), "{rpm} rpm: amplitude {a}");
        }
    }

    /// A settled drive (constant speed) gives one column, whatever the record length.
    #[test]
    fn a_constant_speed_is_one_column() {
        let dt = 1e-4;
        let signal: Vec<f64> = (0..4096)
            .map(|i| (TAU * 500.0 * i as f64 * dt).sin())
            .collect();
        let speed = vec![1500.0; 4096];
        let cut = Segmenting {
            segment: 256,
            hop: 64,
            columns: 100,
            max_hz: 2000.0,
        };
        let map = OrderMap::of(&signal, &speed, dt, cut).unwrap();
        assert_eq!(map.speed_rpm, vec![1500.0]);
        let peak = map
            .amplitude
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .unwrap()
            .0;
        assert!((map.frequency_hz[peak] - 500.0).abs() < 40.0);
    }

    #[test]
    fn short_records_and_bad_parameters_are_errors() {
        let cut = Segmenting {
            segment: 64,
            hop: 8,
            columns: 10,
            max_hz: 100.0,
        };
        let x = vec![0.0; 32];
        assert!(matches!(
            OrderMap::of(&x, &x, 1e-3, cut),
            Err(AnalysisError::TooShort { .. })
        ));
        let x = vec![0.0; 128];
        let bad = Segmenting { hop: 0, ..cut };
        assert!(matches!(
            OrderMap::of(&x, &x, 1e-3, bad),
            Err(AnalysisError::InvalidParameter { name: "hop", .. })
        ));
    }
}
