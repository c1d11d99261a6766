//! Summary statistics of a sampled signal.

use super::{check_finite, AnalysisError};
use serde::Serialize;

/// Statistics of a sampled signal, all in the unit of the signal (e.g. [m] for the DTE).
///
/// Every sample has equal weight: the statistics are those of the signal on a uniform grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SignalStats {
    /// Smallest sample.
    pub min: f64,
    /// Largest sample.
    pub max: f64,
    /// Arithmetic mean.
    pub mean: f64,
    /// Peak-to-peak value `max − min`.
    pub p2p: f64,
    /// Root mean square `√(mean(x²))`.
    pub rms: f64,
    /// Standard deviation (population, 1/N): the RMS of `x − mean`.
    pub std: f64,
}

impl SignalStats {
    /// Statistics of `signal`.
    ///
    /// Two passes: the mean is a compensated (Neumaier) sum, the deviation is summed about it with
    /// the first-order correction of the corrected two-pass algorithm, and the sums of squares
    /// are scaled by the largest magnitude, so neither a large offset nor values near the
    /// overflow limit spoil `std` or `rms`. A constant signal has `std == 0` exactly.
    ///
    /// # Errors
    /// [`AnalysisError::Empty`] for an empty slice, [`AnalysisError::NonFinite`] if any sample
    /// is NaN or infinite.
    pub fn of(signal: &[f64]) -> Result<Self, AnalysisError> {
        check_finite("signal", signal)?;
        let n = signal.len() as f64;

        let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut sum, mut comp) = (0.0_f64, 0.0_f64);
        for &x in signal {
            min = min.min(x);
            max = max.max(x);
            let t = sum + x;
            comp += if sum.abs() >= x.abs() {
                (sum - t) + x
            } else {
                (x - t) + sum
            };
            sum = t;
        }
        // Divide each part separately so that sums near f64::MAX cannot overflow on the way.
        let mean = (sum / n + comp / n).clamp(min, max);

        let scale = min.abs().max(max.abs());
        if scale == 0.0 {
            return Ok(Self {
                min,
                max,
                mean,
                p2p: 0.0,
                rms: 0.0,
                std: 0.0,
            });
        }
        let dscale = (max - mean).max(mean - min);
        let (mut sq, mut dsq, mut dsum) = (0.0_f64, 0.0_f64, 0.0_f64);
        for &x in signal {
            let u = x / scale;
            sq += u * u;
            if dscale > 0.0 {
                let d = (x - mean) / dscale;
                dsq += d * d;
                dsum += d;
            }
        }
        let rms = scale * (sq / n).sqrt();
        let std = if dscale > 0.0 {
            dscale * ((dsq - dsum * dsum / n).max(0.0) / n).sqrt()
        } else {
            0.0
        };
        Ok(Self {
            min,
            max,
            mean,
            p2p: max - min,
            rms,
            std,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinusoid_over_whole_periods_has_rms_amplitude_over_root_two() {
        let (n, a, c) = (1000, 3.0, 0.5);
        let x: Vec<f64> = (0..n)
            .map(|k| c + a * (2.0 * std::f64::consts::PI * 7.0 * k as f64 / n as f64).sin())
            .collect();
        let s = SignalStats::of(&x).unwrap();
        assert!((s.mean - c).abs() < 1e-14);
        assert!((s.std - a / 2f64.sqrt()).abs() < 1e-13);
        assert!((s.rms - (c * c + a * a / 2.0).sqrt()).abs() < 1e-13);
        assert!((s.p2p - 2.0 * a).abs() < 1e-12);
        assert_eq!(s.p2p, s.max - s.min);
    }

    #[test]
    fn small_deviation_on_large_offset_keeps_its_std() {
        // A naive E[x²] − E[x]² loses every digit here: x ≈ 1e8 ± 2⁻¹⁰ (exactly representable).
        let d = 2f64.powi(-10);
        let x: Vec<f64> = (0..1001)
            .map(|k| 1e8 + if k % 2 == 0 { d } else { -d })
            .collect();
        let s = SignalStats::of(&x).unwrap();
        // Exact: 501 samples at +d, 500 at −d about the offset.
        let n = 1001.0_f64;
        let m = d / n;
        let exact = ((501.0 * (d - m).powi(2) + 500.0 * (d + m).powi(2)) / n).sqrt();
        assert!(
            (s.std - exact).abs() < 1e-9 * exact,
            "std {} vs {}",
            s.std,
            exact
        );
    }

    #[test]
    fn constant_signal_has_zero_std_and_rms_equal_to_its_magnitude() {
        let s = SignalStats::of(&[-0.1; 37]).unwrap();
        assert_eq!(s.std, 0.0);
        assert_eq!(s.p2p, 0.0);
        assert_eq!(s.mean, -0.1);
        assert!((s.rms - 0.1).abs() < 1e-16);
        let z = SignalStats::of(&[0.0; 3]).unwrap();
        assert_eq!((z.rms, z.std, z.mean), (0.0, 0.0, 0.0));
    }

    #[test]
    fn huge_values_do_not_overflow() {
        let s = SignalStats::of(&[1e300, -1e300, 1e300, -1e300]).unwrap();
        assert!((s.rms - 1e300).abs() < 1e286);
        assert!((s.std - 1e300).abs() < 1e286);
        assert_eq!(s.mean, 0.0);
    }

    #[test]
    fn empty_and_non_finite_input_are_errors() {
        assert!(matches!(
            SignalStats::of(&[]),
            Err(AnalysisError::Empty { .. })
        ));
        assert!(matches!(
            SignalStats::of(&[1.0, f64::NAN]),
            Err(AnalysisError::NonFinite { index: 1, .. })
        ));
    }
}
