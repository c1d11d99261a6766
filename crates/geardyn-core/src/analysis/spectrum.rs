//! One-sided amplitude spectrum of a uniformly sampled real signal, and sub-bin estimation of
//! the frequency of a spectral peak.
//!
//! # Normalisation
//! For N samples at interval Δt the bins are `f_k = k/(N·Δt)` [Hz], k = 0 … ⌊N/2⌋, spaced
//! `Δf = 1/(N·Δt)`. With window weights w_n and `X_k = Σ w_n·x_n·e^{−2πikn/N}`, the amplitude is
//! `2|X_k|/Σw` for 0 < k < N/2, `|X_N/2|/Σw` at the Nyquist bin (N even) and the **signed**
//! `Re X_0/Σw` at DC. So a sinusoid `A·sin(2πft + φ)` with f on a bin reads `A`, and the DC bin
//! reads the (window-weighted) mean, in the unit of the signal. Dividing by `Σw` = N × the
//! coherent gain corrects the Hann window's amplitude (coherent gain ½).
//!
//! # Choosing a window
//! [`Window::Rectangular`] is exact and leakage-free when the record holds whole periods of every
//! component (a steady response sampled over whole revolutions). [`Window::Hann`] is for
//! everything else: its side lobes fall as 1/Δk³, so a tone between bins leaks little, and its
//! main lobe is smooth enough to locate the peak between bins ([`refine_peak`],
//! [`Spectrum::refined_peak_frequency`]).

use super::{check_finite, check_positive, AnalysisError};
use realfft::num_complex::Complex;
use realfft::{RealFftPlanner, RealToComplex};
use serde::Serialize;
use std::f64::consts::PI;
use std::sync::Arc;

/// A real FFT planned for one length before its signal exists. Planning a length with a large
/// prime factor (the paper case's 9 200 = 2⁴·5²·23) takes longer than the transform itself, so
/// `geardyn run` plans while the transient integrates ([`amplitude_spectrum_planned`]).
#[derive(Clone)]
pub struct SpectrumPlan(Arc<dyn RealToComplex<f64>>);

impl SpectrumPlan {
    /// The plan of a forward transform of `n` samples.
    pub fn new(n: usize) -> Self {
        Self::from_planner(&mut RealFftPlanner::new(), n)
    }

    /// The plan of `n` samples that `planner` makes (or has kept from an earlier request).
    pub fn from_planner(planner: &mut RealFftPlanner<f64>, n: usize) -> Self {
        Self(planner.plan_fft_forward(n))
    }

    /// The number of samples it transforms.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// True for a plan of no samples.
    pub fn is_empty(&self) -> bool {
        self.0.len() == 0
    }
}

impl std::fmt::Debug for SpectrumPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "SpectrumPlan({})", self.len())
    }
}

/// Data window applied before the transform.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Window {
    /// No window (all weights 1): for records of whole periods.
    Rectangular,
    /// Periodic (DFT-even) Hann window `w_n = ½(1 − cos(2πn/N))`, coherent gain ½.
    Hann,
}

impl Window {
    /// Weight of sample `n` of `len` [-].
    #[inline]
    fn weight(self, n: usize, len: usize) -> f64 {
        match self {
            Window::Rectangular => 1.0,
            Window::Hann => 0.5 * (1.0 - (2.0 * PI * n as f64 / len as f64).cos()),
        }
    }

    /// Sum of the weights over `len` samples.
    fn weight_sum(self, len: usize) -> f64 {
        match self {
            Window::Rectangular => len as f64,
            // Exact for the periodic Hann window with len ≥ 2.
            Window::Hann => 0.5 * len as f64,
        }
    }
}

/// One-sided amplitude spectrum; see the [module docs](self) for the normalisation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spectrum {
    /// Bin frequencies `k/(N·Δt)` [Hz], k = 0 … ⌊N/2⌋.
    pub frequency: Vec<f64>,
    /// Amplitude per bin, in the unit of the signal; signed mean at DC.
    pub amplitude: Vec<f64>,
    /// Window used.
    pub window: Window,
    /// Number of samples N transformed.
    pub samples: usize,
    /// Sample interval Δt [s].
    pub sample_interval: f64,
}

/// One-sided amplitude spectrum of `signal` sampled every `sample_interval` [s].
///
/// # Errors
/// [`AnalysisError::TooShort`] for fewer than 2 samples, [`AnalysisError::NonFinite`] for a NaN or
/// infinite sample, [`AnalysisError::InvalidParameter`] unless `sample_interval` is finite and > 0.
pub fn amplitude_spectrum(
    signal: &[f64],
    sample_interval: f64,
    window: Window,
) -> Result<Spectrum, AnalysisError> {
    amplitude_spectrum_planned(signal, sample_interval, window, None)
}

/// [`amplitude_spectrum`] with the transform of `plan` where it has the signal's length (else
/// one planned here). The planner's choice depends only on the length and the CPU, so the
/// result is the same to the bit.
///
/// # Errors
/// As [`amplitude_spectrum`].
pub fn amplitude_spectrum_planned(
    signal: &[f64],
    sample_interval: f64,
    window: Window,
    plan: Option<&SpectrumPlan>,
) -> Result<Spectrum, AnalysisError> {
    check_finite("signal", signal)?;
    check_positive("sample_interval", sample_interval)?;
    let n = signal.len();
    if n < 2 {
        return Err(AnalysisError::TooShort {
            what: "signal",
            len: n,
            min: 2,
        });
    }
    let mut input: Vec<f64> = signal
        .iter()
        .enumerate()
        .map(|(i, &x)| window.weight(i, n) * x)
        .collect();
    let fft = match plan {
        Some(p) if p.len() == n => p.clone(),
        _ => SpectrumPlan::new(n),
    }
    .0;
    let mut output = fft.make_output_vec();
    fft.process(&mut input, &mut output)
        .expect("buffers come from the same plan, so their lengths match");

    let norm = 1.0 / window.weight_sum(n);
    let df = 1.0 / (n as f64 * sample_interval);
    let nyquist = if n % 2 == 0 { Some(n / 2) } else { None };
    let amplitude = output
        .iter()
        .enumerate()
        .map(|(k, z)| {
            if k == 0 {
                z.re * norm
            } else if Some(k) == nyquist {
                z.norm() * norm
            } else {
                2.0 * z.norm() * norm
            }
        })
        .collect();
    let frequency = (0..output.len()).map(|k| k as f64 * df).collect();
    Ok(Spectrum {
        frequency,
        amplitude,
        window,
        samples: n,
        sample_interval,
    })
}

impl Spectrum {
    /// Bin spacing Δf = 1/(N·Δt) [Hz].
    pub fn bin_width(&self) -> f64 {
        1.0 / (self.samples as f64 * self.sample_interval)
    }

    /// |X_k| up to the common factor 2/Σw, comparable across DC, interior and Nyquist bins.
    fn magnitude(&self, k: usize) -> f64 {
        let a = self.amplitude[k].abs();
        if k == 0 || (self.samples % 2 == 0 && k == self.samples / 2) {
            2.0 * a
        } else {
            a
        }
    }

    /// Index of the largest non-DC bin with `|f_k − f_hz| ≤ half_width_hz`.
    fn peak_bin_near(&self, f_hz: f64, half_width_hz: f64) -> Option<usize> {
        if !(f_hz.is_finite() && half_width_hz.is_finite() && half_width_hz >= 0.0) {
            return None;
        }
        let df = self.bin_width();
        let lo = ((f_hz - half_width_hz) / df).ceil().max(1.0);
        let hi = ((f_hz + half_width_hz) / df)
            .floor()
            .min((self.amplitude.len() - 1) as f64);
        if lo > hi {
            return None;
        }
        let (lo, hi) = (lo as usize, hi as usize);
        (lo..=hi).max_by(|&a, &b| self.amplitude[a].total_cmp(&self.amplitude[b]))
    }

    /// Largest bin within `half_width_hz` [Hz] of `f_hz` [Hz], as (bin frequency [Hz], amplitude).
    /// The DC bin is never a peak. `None` if no non-DC bin lies in the band or the band is not
    /// finite and non-negative.
    pub fn peak_near(&self, f_hz: f64, half_width_hz: f64) -> Option<(f64, f64)> {
        self.peak_bin_near(f_hz, half_width_hz)
            .map(|k| (self.frequency[k], self.amplitude[k]))
    }

    /// Sub-bin frequency [Hz] of the largest peak within `half_width_hz` of `f_hz`, interpolated
    /// in closed form from the peak bin and its larger neighbour (ratio r = |X_k±1|/|X_k|):
    /// offset `δ = (2r − 1)/(1 + r)` bins for [`Window::Hann`], `δ = r/(1 + r)` for
    /// [`Window::Rectangular`]. Both are exact for one tone in the limit N → ∞; for finite N,
    /// neighbouring tones and the tone's negative-frequency image bias them slightly (with Hann
    /// typically ≪ 10⁻³ bin). For the best estimate from the samples use [`refine_peak`].
    ///
    /// `None` unless the largest bin in the band is a strict local maximum with neighbours on
    /// both sides (the DC bin counts as a neighbour, the Nyquist bin cannot be the peak).
    pub fn refined_peak_frequency(&self, f_hz: f64, half_width_hz: f64) -> Option<f64> {
        let k = self.peak_bin_near(f_hz, half_width_hz)?;
        if k + 1 >= self.amplitude.len() {
            return None;
        }
        let (m, left, right) = (
            self.magnitude(k),
            self.magnitude(k - 1),
            self.magnitude(k + 1),
        );
        if !(m > left && m >= right) {
            return None;
        }
        let (r, sign) = if right >= left {
            (right / m, 1.0)
        } else {
            (left / m, -1.0)
        };
        let delta = match self.window {
            Window::Hann => (2.0 * r - 1.0) / (1.0 + r),
            Window::Rectangular => r / (1.0 + r),
        };
        Some((k as f64 + sign * delta.clamp(0.0, 0.5)) * self.bin_width())
    }

    /// Local maxima of the amplitude whose amplitude is at least `min_rel_amplitude` × that of
    /// the largest local maximum, as (frequency [Hz], amplitude), largest first.
    ///
    /// A non-DC bin k is a local maximum if `|X_k|` is strictly above its lower neighbour's and
    /// not below its upper neighbour's (the Nyquist bin has no upper neighbour). The DC bin (the
    /// mean) is never a peak; with the Hann window it is bin 1's lower neighbour, since the mean
    /// leaks into bin 1, with the rectangular window it does not constrain bin 1.
    /// Empty if the spectrum has no non-DC bin or `min_rel_amplitude` is not finite.
    pub fn local_peaks(&self, min_rel_amplitude: f64) -> Vec<(f64, f64)> {
        let len = self.amplitude.len();
        if len < 2 || !min_rel_amplitude.is_finite() {
            return Vec::new();
        }
        let is_peak = |k: usize| {
            let m = self.magnitude(k);
            let above_left = match (k, self.window) {
                (1, Window::Rectangular) => true,
                _ => m > self.magnitude(k - 1),
            };
            above_left && (k + 1 == len || m >= self.magnitude(k + 1)) && m > 0.0
        };
        let mut peaks: Vec<(f64, f64)> = (1..len)
            .filter(|&k| is_peak(k))
            .map(|k| (self.frequency[k], self.amplitude[k]))
            .collect();
        peaks.sort_by(|p, q| q.1.total_cmp(&p.1));
        if let Some(&(_, largest)) = peaks.first() {
            let threshold = min_rel_amplitude * largest;
            peaks.retain(|p| p.1 >= threshold);
        }
        peaks
    }
}

/// A spectral peak located between bins.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RefinedPeak {
    /// Frequency of the peak [Hz].
    pub frequency: f64,
    /// Amplitude of the tone at that frequency, in the unit of the signal.
    pub amplitude: f64,
    /// Bin spacing of the record, 1/(N·Δt) [Hz]: the resolution the estimate improves upon.
    pub bin_width: f64,
}

/// Frequency [Hz] and amplitude of the largest spectral peak within `half_width_hz` [Hz] of `f_hz`
/// [Hz] in `signal` sampled every `sample_interval` [s], located between bins.
///
/// The Hann-windowed record (its window-weighted mean removed) is searched on the bin grid for the
/// peak, then the magnitude of its discrete-time Fourier transform
/// `|Σ w_n·x_n·e^{−2πif·nΔt}|` is maximised over f within ±1 bin of the peak bin (golden
/// section; the Hann main lobe is ±2 bins wide, so the maximum is unique there). For a single
/// tone this maximum is the tone's frequency up to the leakage of its negative-frequency image
/// and of other tones through the Hann side lobes: ≲ 10⁻⁵ bin for a lone tone ≥ 10 bins from DC,
/// but ~10⁻² bin for a tone 7 bins from one ten times stronger (the bias falls as the separation
/// in bins grows: take records long enough that modes lie tens of bins apart). The search
/// itself resolves ~10⁻⁸ bin. Cost: about 50 passes over the record.
///
/// # Errors
/// As [`amplitude_spectrum`]; [`AnalysisError::TooShort`] for fewer than 8 samples;
/// [`AnalysisError::NoPeak`] unless the largest bin in the band is a strict local maximum, at
/// bin 2 or above (the mean leaks into bin 1) and below the Nyquist bin.
pub fn refine_peak(
    signal: &[f64],
    sample_interval: f64,
    f_hz: f64,
    half_width_hz: f64,
) -> Result<RefinedPeak, AnalysisError> {
    check_finite("signal", signal)?;
    if signal.len() < 8 {
        return Err(AnalysisError::TooShort {
            what: "signal",
            len: signal.len(),
            min: 8,
        });
    }
    let spectrum = amplitude_spectrum(signal, sample_interval, Window::Hann)?;
    let no_peak = AnalysisError::NoPeak {
        frequency_hz: f_hz,
        half_width_hz,
    };
    let k = spectrum
        .peak_bin_near(f_hz, half_width_hz)
        .ok_or(no_peak.clone())?;
    if k < 2
        || k + 1 >= spectrum.amplitude.len()
        || !(spectrum.magnitude(k) > spectrum.magnitude(k - 1)
            && spectrum.magnitude(k) >= spectrum.magnitude(k + 1))
    {
        return Err(no_peak);
    }

    let n = signal.len();
    let window = Window::Hann;
    let mean = spectrum.amplitude[0];
    // Cycles per sample of a bin, and the DTFT power at a frequency given in bins.
    let power = |bins: f64| -> f64 {
        let z = dtft(signal, mean, n, window, bins / n as f64);
        z.norm_sqr()
    };
    let bin = 1.0 / (n as f64 * sample_interval);
    let (mut a, mut b) = (k as f64 - 1.0, k as f64 + 1.0);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut pc, mut pd) = (power(c), power(d));
    while b - a > 1e-9 {
        if pc >= pd {
            b = d;
            d = c;
            pd = pc;
            c = b - g * (b - a);
            pc = power(c);
        } else {
            a = c;
            c = d;
            pc = pd;
            d = a + g * (b - a);
            pd = power(d);
        }
    }
    let bins = 0.5 * (a + b);
    let amplitude = 2.0 * power(bins).sqrt() / window.weight_sum(n);
    Ok(RefinedPeak {
        frequency: bins * bin,
        amplitude,
        bin_width: bin,
    })
}

/// `Σ w_n·(x_n − mean)·e^{−2πi·ν·n}` at `ν` cycles per sample. The phasor is advanced by complex
/// multiplication and re-seeded from `sin_cos` every 256 samples to bound round-off.
fn dtft(x: &[f64], mean: f64, n: usize, window: Window, nu: f64) -> Complex<f64> {
    let (s, c) = (-2.0 * PI * nu).sin_cos();
    let step = Complex::new(c, s);
    let mut acc = Complex::new(0.0, 0.0);
    let mut phasor = Complex::new(1.0, 0.0);
    for (i, &xi) in x.iter().enumerate() {
        if i % 256 == 0 {
            let (s, c) = (-2.0 * PI * nu * i as f64).sin_cos();
            phasor = Complex::new(c, s);
        }
        acc += phasor * (window.weight(i, n) * (xi - mean));
        phasor *= step;
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tone(n: usize, dt: f64, parts: &[(f64, f64, f64)], dc: f64) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let t = i as f64 * dt;
                dc + parts
                    .iter()
                    .map(|&(a, f, p)| a * (2.0 * PI * f * t + p).sin())
                    .sum::<f64>()
            })
            .collect()
    }

    #[test]
    fn exact_bin_sinusoid_reads_its_amplitude_with_either_window() {
        let (n, dt) = (1000, 1e-4); // Δf = 10 Hz
        let x = tone(n, dt, &[(2.5e-6, 1150.0, 0.3)], 0.0);
        for w in [Window::Rectangular, Window::Hann] {
            let s = amplitude_spectrum(&x, dt, w).unwrap();
            assert_eq!(s.frequency.len(), n / 2 + 1);
            assert!((s.bin_width() - 10.0).abs() < 1e-12);
            let (f, a) = s.peak_near(1150.0, 25.0).unwrap();
            assert!((f - 1150.0).abs() < 1e-9);
            assert!((a - 2.5e-6).abs() < 1e-12 * 2.5e-6, "{w:?}: {a}");
        }
    }

    #[test]
    fn dc_bin_reads_the_signed_mean() {
        let x = tone(512, 1e-3, &[(1.0, 125.0, 0.0)], -0.75);
        for w in [Window::Rectangular, Window::Hann] {
            let s = amplitude_spectrum(&x, 1e-3, w).unwrap();
            assert!(
                (s.amplitude[0] + 0.75).abs() < 1e-13,
                "{w:?}: {}",
                s.amplitude[0]
            );
        }
    }

    #[test]
    fn nyquist_cosine_reads_its_amplitude() {
        let x: Vec<f64> = (0..64)
            .map(|i| 0.4 * if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let s = amplitude_spectrum(&x, 1.0, Window::Rectangular).unwrap();
        assert!((s.amplitude[32] - 0.4).abs() < 1e-14);
        assert!((s.frequency[32] - 0.5).abs() < 1e-15);
    }

    #[test]
    fn two_tones_read_both_amplitudes_and_rank_as_peaks() {
        let (n, dt) = (2000, 5e-5); // Δf = 10 Hz
        let x = tone(n, dt, &[(3.0, 1150.0, 0.1), (0.8, 2300.0, 1.2)], 0.2);
        for w in [Window::Rectangular, Window::Hann] {
            let s = amplitude_spectrum(&x, dt, w).unwrap();
            let (_, a1) = s.peak_near(1150.0, 15.0).unwrap();
            let (_, a2) = s.peak_near(2300.0, 15.0).unwrap();
            assert!(
                (a1 - 3.0).abs() < 1e-12 && (a2 - 0.8).abs() < 1e-12,
                "{w:?}: {a1} {a2}"
            );
            let peaks = s.local_peaks(0.1);
            assert_eq!(peaks.len(), 2, "{w:?}: {peaks:?}");
            assert!((peaks[0].0 - 1150.0).abs() < 1e-9 && (peaks[1].0 - 2300.0).abs() < 1e-9);
            // The smaller tone falls below a threshold above its relative size.
            assert_eq!(s.local_peaks(0.5).len(), 1);
        }
    }

    #[test]
    fn off_bin_frequency_is_recovered_to_a_thousandth_of_a_bin() {
        let (n, dt) = (4096, 1e-5); // Δf ≈ 24.4 Hz
        let df = 1.0 / (n as f64 * dt);
        for &offset in &[0.0, 0.13, 0.37, 0.5, -0.29, 0.71] {
            let f0 = (47.0 + offset) * df;
            let x = tone(n, dt, &[(1.7e-6, f0, 0.9)], 4e-6);
            let p = refine_peak(&x, dt, f0, 2.0 * df).unwrap();
            let err_bins = (p.frequency - f0).abs() / df;
            assert!(
                err_bins < 1e-5,
                "offset {offset}: DTFT error {err_bins:e} bin"
            );
            assert!(
                (p.amplitude - 1.7e-6).abs() < 1e-5 * 1.7e-6,
                "amplitude {}",
                p.amplitude
            );
            let s = amplitude_spectrum(&x, dt, Window::Hann).unwrap();
            let f = s.refined_peak_frequency(f0, 2.0 * df).unwrap();
            let err_bins = (f - f0).abs() / df;
            assert!(
                err_bins < 1e-3,
                "offset {offset}: closed-form error {err_bins:e} bin"
            );
        }
    }

    #[test]
    fn two_ringing_modes_are_located_far_within_the_natural_frequency_tolerance() {
        // 0.2 s of two undamped modes (Δf = 5 Hz), the second a tenth of the first.
        let (n, dt) = (20_000, 1e-5);
        let df = 1.0 / (n as f64 * dt);
        let (f1, f2) = (1234.567, 1789.123);
        let x = tone(n, dt, &[(1e-6, f1, 0.0), (1e-7, f2, 2.0)], 3e-6);
        let p1 = refine_peak(&x, dt, f1, 3.0 * df).unwrap();
        let p2 = refine_peak(&x, dt, f2, 3.0 * df).unwrap();
        assert!(
            (p1.frequency - f1).abs() < 1e-4 * df,
            "{}",
            (p1.frequency - f1) / df
        );
        assert!(
            (p2.frequency - f2).abs() < 1e-3 * df,
            "{}",
            (p2.frequency - f2) / df
        );
        assert!((p2.frequency / f2 - 1.0).abs() < 1e-6);
    }

    #[test]
    fn close_modes_bias_each_other_through_the_hann_side_lobes() {
        // Two modes 7.3 bins apart, the weaker a tenth of the stronger: the stronger one's side
        // lobe pulls the weaker one's peak by ~1e-2 bin. Longer records shrink the bias as the
        // separation in bins grows (side lobes fall as 1/Δk³).
        let (n, dt) = (8192, 2e-5);
        let df = 1.0 / (n as f64 * dt);
        let (f1, f2) = (211.37 * df, 218.67 * df);
        let x = tone(n, dt, &[(1.0, f1, 0.0), (0.1, f2, 2.0)], 0.0);
        let e1 = (refine_peak(&x, dt, f1, 1.5 * df).unwrap().frequency - f1).abs() / df;
        let e2 = (refine_peak(&x, dt, f2, 1.5 * df).unwrap().frequency - f2).abs() / df;
        assert!(e1 < 1e-3, "strong mode error {e1:e} bin");
        assert!(e2 < 2e-2, "weak mode error {e2:e} bin");
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        assert!(matches!(
            amplitude_spectrum(&[], 1.0, Window::Hann),
            Err(AnalysisError::Empty { .. })
        ));
        assert!(matches!(
            amplitude_spectrum(&[1.0], 1.0, Window::Hann),
            Err(AnalysisError::TooShort { .. })
        ));
        assert!(amplitude_spectrum(&[1.0, f64::NAN], 1.0, Window::Hann).is_err());
        assert!(amplitude_spectrum(&[1.0, 2.0], 0.0, Window::Hann).is_err());
        assert!(amplitude_spectrum(&[1.0, 2.0], f64::NAN, Window::Rectangular).is_err());
        let s = amplitude_spectrum(&[1.0, 2.0, 3.0], 1.0, Window::Rectangular).unwrap();
        assert_eq!(s.peak_near(10.0, 1.0), None);
        assert_eq!(s.peak_near(0.0, f64::NAN), None);
        assert_eq!(s.refined_peak_frequency(0.33, 0.1), None);
        assert!(s.local_peaks(f64::NAN).is_empty());
        let flat = vec![0.0; 64];
        assert!(matches!(
            refine_peak(&flat, 1.0, 0.2, 0.05),
            Err(AnalysisError::NoPeak { .. })
        ));
        assert!(refine_peak(&[1.0; 4], 1.0, 0.2, 0.05).is_err());
    }
}
