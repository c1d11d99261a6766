//! Condition indicators for gear condition monitoring (diagnostics and prognostics, "PHM"):
//! the time-synchronous average of a vibration record, the signals derived from it by removing
//! orders, the classical scalar indicators, and the envelope spectrum.
//!
//! Everything here is a pure function of caller-owned slices; nothing reads files or keeps
//! state. Bad input gives an [`IndicatorError`], never a panic.
//!
//! # Time-synchronous average (TSA)
//! A record `x_n` sampled at `S` samples per revolution of the monitored shaft (S need not be an
//! integer: S = f_s / f_shaft) is cut into R revolutions, each revolution is resampled onto `N`
//! equally spaced shaft angles (N = the smallest power of two ≥ S unless given), and the R
//! resampled revolutions are averaged (McFadden 1987):
//!
//! ```text
//! TSA_j = (1/R) Σ_{r=0}^{R−1} x((r + j/N)·S),   j = 0 … N−1,
//! ```
//!
//! where `x(t)` is `x` read at the fractional sample index `t`. **Interpolation**: `x(t)` is the
//! 4-point (cubic) Lagrange polynomial through the samples ⌊t⌋−1 … ⌊t⌋+2 (the stencil is shifted
//! inwards at the two ends of the record, so the record is never extrapolated). Its error is at
//! most `max|x⁽⁴⁾|·Δ⁴/24` (Δ = one sample; 9/16 of that away from the record ends); for a
//! component `A·sin` of shaft order q this is `A·(2πq/S)⁴/24`. At integer positions (integer S
//! with N = S) the interpolation returns the samples themselves, so the TSA is the plain average.
//!
//! A component of non-integer order ν (not synchronous with the shaft) is averaged at R phases
//! 2πν apart; its amplitude is multiplied by the comb-filter gain
//! `|sin(πνR) / (R·sin(πν))| ≤ 1 / (R·|sin πν|)`, so it falls like 1/R.
//!
//! # Order-filtered signals
//! The DFT of the N-point TSA has one bin per shaft order k = 0 … N/2. With z the number of
//! teeth of the gear on the shaft (the mesh order) and s the number of sidebands (Lebold et al.
//! 2000 use s = 1):
//!
//! * **regular** signal: the orders `k·z ± m`, k ≥ 0, 0 ≤ m ≤ s — the mean, the low shaft
//!   orders 1 … s (the sidebands of k = 0), the mesh harmonics and their s sidebands;
//! * **difference** signal `d = TSA − regular`: what is left when the mesh harmonics, their
//!   sidebands and the low shaft orders are removed;
//! * **residual** signal `r = TSA − mean − mesh harmonics`: only the orders k·z (k ≥ 0) are
//!   removed; shaft orders and sidebands stay.
//!
//! Each is the inverse DFT of the TSA's spectrum with the other bins zeroed, so the three are
//! exact to rounding for a TSA whose content lies on the order bins. Some authors also remove
//! shaft orders from the residual; here it keeps them, which is what NA4 is computed on.
//!
//! # Scalar indicators
//! With central moments `m_p = (1/n) Σ (x_i − x̄)^p`:
//!
//! * `rms = √((1/n) Σ x_i²)`; `crest factor = max|x_i| / rms` (√2 for a sine);
//! * `kurtosis = m₄ / m₂²` (not the excess kurtosis: 3 for a Gaussian, 1.5 for a sine, 1 for
//!   a square wave);
//! * **FM0** (Stewart 1977) `= (max TSA − min TSA) / Σ_h A(h·z)`, the peak-to-peak of the TSA
//!   over the sum of the amplitudes of all mesh harmonics h·z ≤ N/2. A heavy fault (broken
//!   tooth, heavy wear) raises the peak-to-peak more than it raises the mesh harmonics;
//! * **FM4** (Stewart 1977) `= kurtosis(d)`, the kurtosis of the difference signal: ≈ 3 for a
//!   healthy gear whose difference signal is near-Gaussian noise, well above 3 when one tooth
//!   gives a short pulse once per revolution;
//! * **NA4** (Zakrajsek, Townsend & Decker 1993) `= kurtosis(r)`, the kurtosis of the residual
//!   for a single record ([`na4`]). In its trending form ([`na4_trended`]) the variance in the
//!   denominator is the average over the records so far, so that the indicator keeps growing as
//!   damage spreads instead of normalising itself:
//!   `NA4_M = m₄(r_M) / [ (1/M) Σ_{j=1}^{M} m₂(r_j) ]²`, record M being the current one.
//!
//! # Envelope spectrum
//! The record is band-passed to `[f_lo, f_hi]` by zeroing the DFT bins outside the band
//! (0 < f_lo < f_hi < f_s/2); its Hilbert transform is the inverse DFT of `−i·X_k` on the same
//! bins; the envelope is `e = √(x_bp² + H{x_bp}²)`, the modulus of the analytic signal. The
//! envelope minus its mean goes through
//! [`amplitude_spectrum`](super::spectrum::amplitude_spectrum) with the Hann window, so a
//! modulation `m·A·cos(2π f_mod t)` of the envelope reads `m·A` at f_mod when f_mod lies on a
//! bin, and between 0.849·m·A (half a bin off, the Hann scalloping loss sinc(½)/(1 − ¼)) and
//! m·A otherwise, as read by [`line_amplitude`] (the largest bin within one bin of f). Its four
//! transforms of the record's length share one planner, which plans that length once each way.
//!
//! # References
//! * Lebold, McClintic, Campbell, Byington & Maynard (2000), "Review of vibration analysis
//!   methods for gearbox diagnostics and prognostics", Proc. 54th Meeting of the Society for
//!   Machinery Failure Prevention Technology, Virginia Beach, pp. 623–634.
//! * Samuel & Pines (2005), "A review of vibration-based techniques for helicopter transmission
//!   diagnostics", Journal of Sound and Vibration 282, 475–508.
//! * Stewart (1977), "Some useful data analysis techniques for gearbox diagnostics", Report
//!   MHM/R/10/77, Institute of Sound and Vibration Research, University of Southampton.
//! * McFadden (1987), "A revised model for the extraction of periodic waveforms by time domain
//!   averaging", Mechanical Systems and Signal Processing 1(1), 83–95.
//! * Zakrajsek, Townsend & Decker (1993), "An analysis of gear fault detection methods as
//!   applied to pitting fatigue failure data", NASA TM-105950 (47th Meeting of the Mechanical
//!   Failure Prevention Group).

use super::spectrum::{amplitude_spectrum_planned, Spectrum, SpectrumPlan, Window};
use super::{check_finite, check_positive, AnalysisError, SignalStats};
use realfft::num_complex::Complex;
use realfft::RealFftPlanner;
use serde::Serialize;
use thiserror::Error;

/// Why a condition indicator could not be computed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum IndicatorError {
    /// A signal or scalar parameter is empty, too short, non-finite or out of range.
    #[error(transparent)]
    Input(#[from] AnalysisError),
    /// The indicator is undefined for this signal (a ratio with a zero denominator).
    #[error("{indicator} is undefined: {reason}")]
    Undefined {
        /// Which indicator.
        indicator: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// The demodulation band is not inside (0, Nyquist).
    #[error("band [{lo}, {hi}] Hz is not allowed; need 0 < f_lo < f_hi < Nyquist = {nyquist} Hz")]
    InvalidBand {
        /// Lower edge [Hz].
        lo: f64,
        /// Upper edge [Hz].
        hi: f64,
        /// Half the sample rate [Hz].
        nyquist: f64,
    },
    /// The band is valid but narrower than a frequency bin and holds none.
    #[error("band [{lo}, {hi}] Hz holds no frequency bin (bin width {bin_width} Hz)")]
    EmptyBand {
        /// Lower edge [Hz].
        lo: f64,
        /// Upper edge [Hz].
        hi: f64,
        /// Bin width of the record [Hz].
        bin_width: f64,
    },
    /// The mesh order and sideband count do not fit the TSA.
    #[error(
        "mesh order {mesh_order} with {sidebands} sidebands does not fit a TSA of {points} \
         points; need 2·sidebands + 1 < mesh_order ≤ points/2"
    )]
    MeshOrder {
        /// Mesh order z (teeth of the gear on the shaft).
        mesh_order: usize,
        /// Sidebands per side.
        sidebands: usize,
        /// Points of the TSA.
        points: usize,
    },
}

/// Largest samples-per-revolution accepted (keeps N = next power of two in range).
const MAX_SAMPLES_PER_REV: f64 = 4_294_967_296.0;

fn check_samples_per_rev(samples_per_rev: f64) -> Result<(), IndicatorError> {
    if (2.0..=MAX_SAMPLES_PER_REV).contains(&samples_per_rev) {
        Ok(())
    } else {
        Err(AnalysisError::InvalidParameter {
            name: "samples_per_rev",
            value: samples_per_rev,
            allowed: "2 ≤ samples_per_rev ≤ 2^32",
        }
        .into())
    }
}

/// Default number of TSA points: the smallest power of two ≥ `samples_per_rev`.
///
/// # Errors
/// [`AnalysisError::InvalidParameter`] unless 2 ≤ `samples_per_rev` ≤ 2³².
pub fn tsa_points(samples_per_rev: f64) -> Result<usize, IndicatorError> {
    check_samples_per_rev(samples_per_rev)?;
    Ok((samples_per_rev.ceil() as usize).next_power_of_two())
}

/// Fractional sample index of TSA point `j` of revolution `r`.
#[inline]
fn position(r: usize, j: usize, points: usize, samples_per_rev: f64) -> f64 {
    (r as f64 * points as f64 + j as f64) * samples_per_rev / points as f64
}

/// Record length needed for a TSA of `revolutions` × `points` at `samples_per_rev`: one sample
/// at or after the last resampling position (and at least the 4 of the cubic stencil).
pub fn tsa_samples_needed(samples_per_rev: f64, revolutions: usize, points: usize) -> usize {
    let last = position(
        revolutions.max(1) - 1,
        points.max(1) - 1,
        points.max(1),
        samples_per_rev,
    );
    (last.ceil() as usize).saturating_add(1).max(4)
}

/// `x` at fractional index `t` by 4-point Lagrange interpolation; `x.len() ≥ 4`, 0 ≤ t ≤ len − 1.
fn cubic_at(x: &[f64], t: f64) -> f64 {
    let i0 = (t.floor() as usize).saturating_sub(1).min(x.len() - 4);
    let u = t - i0 as f64;
    let (a, b, c) = (u - 1.0, u - 2.0, u - 3.0);
    let w = [
        -a * b * c / 6.0,
        u * b * c / 2.0,
        -u * a * c / 2.0,
        u * a * b / 6.0,
    ];
    w.iter().zip(&x[i0..i0 + 4]).map(|(w, x)| w * x).sum()
}

/// Time-synchronous average of the first `revolutions` revolutions of `signal`, on
/// [`tsa_points`]`(samples_per_rev)` points per revolution; see the [module docs](self).
///
/// # Errors
/// As [`time_synchronous_average_with_points`].
pub fn time_synchronous_average(
    signal: &[f64],
    samples_per_rev: f64,
    revolutions: usize,
) -> Result<Vec<f64>, IndicatorError> {
    let points = tsa_points(samples_per_rev)?;
    time_synchronous_average_with_points(signal, samples_per_rev, revolutions, points)
}

/// Time-synchronous average on `points` points per revolution (cubic interpolation). Fewer
/// points than `samples_per_rev` decimate without an anti-alias filter: orders above
/// `points/2` fold back.
///
/// # Errors
/// [`AnalysisError::Empty`] / [`AnalysisError::NonFinite`] for a bad signal;
/// [`AnalysisError::InvalidParameter`] unless 2 ≤ `samples_per_rev` ≤ 2³², `revolutions` ≥ 1 and
/// `points` ≥ 4; [`AnalysisError::TooShort`] if the record is shorter than
/// [`tsa_samples_needed`].
pub fn time_synchronous_average_with_points(
    signal: &[f64],
    samples_per_rev: f64,
    revolutions: usize,
    points: usize,
) -> Result<Vec<f64>, IndicatorError> {
    check_finite("signal", signal)?;
    check_samples_per_rev(samples_per_rev)?;
    let count = |name, value: usize, min| {
        if value >= min {
            Ok(())
        } else {
            Err(AnalysisError::InvalidParameter {
                name,
                value: value as f64,
                allowed: if min == 1 { "≥ 1" } else { "≥ 4" },
            })
        }
    };
    count("revolutions", revolutions, 1)?;
    count("points", points, 4)?;
    let needed = tsa_samples_needed(samples_per_rev, revolutions, points);
    if signal.len() < needed {
        return Err(AnalysisError::TooShort {
            what: "signal",
            len: signal.len(),
            min: needed,
        }
        .into());
    }
    let mut avg = vec![0.0; points];
    for r in 0..revolutions {
        for (j, a) in avg.iter_mut().enumerate() {
            *a += cubic_at(signal, position(r, j, points, samples_per_rev));
        }
    }
    let inv = 1.0 / revolutions as f64;
    avg.iter_mut().for_each(|a| *a *= inv);
    Ok(avg)
}

/// Forward real DFT of `x` (bins 0 … ⌊n/2⌋), planned by `planner`.
fn real_dft(planner: &mut RealFftPlanner<f64>, x: &[f64]) -> Vec<Complex<f64>> {
    let mut input = x.to_vec();
    let fft = planner.plan_fft_forward(x.len());
    let mut output = fft.make_output_vec();
    fft.process(&mut input, &mut output)
        .expect("buffers come from the same plan, so their lengths match");
    output
}

/// Inverse real DFT (normalised by 1/n) of the bins of `spec` for which `keep(k)` holds,
/// planned by `planner`.
fn synthesize(
    planner: &mut RealFftPlanner<f64>,
    spec: &[Complex<f64>],
    n: usize,
    keep: impl Fn(usize) -> bool,
) -> Vec<f64> {
    let mut buf: Vec<Complex<f64>> = spec
        .iter()
        .enumerate()
        .map(|(k, &z)| if keep(k) { z } else { Complex::new(0.0, 0.0) })
        .collect();
    // A real signal has real DC and Nyquist bins; the inverse plan insists on it.
    buf[0].im = 0.0;
    if n % 2 == 0 {
        buf[n / 2].im = 0.0;
    }
    let ifft = planner.plan_fft_inverse(n);
    let mut out = ifft.make_output_vec();
    ifft.process(&mut buf, &mut out)
        .expect("buffers come from the same plan and the DC/Nyquist bins are real");
    let inv = 1.0 / n as f64;
    out.iter_mut().for_each(|x| *x *= inv);
    out
}

/// Checks the TSA and the mesh order, and returns the TSA's DFT.
fn order_spectrum(
    tsa: &[f64],
    mesh_order: usize,
    sidebands: usize,
) -> Result<Vec<Complex<f64>>, IndicatorError> {
    check_finite("tsa", tsa)?;
    if tsa.len() < 4 {
        return Err(AnalysisError::TooShort {
            what: "tsa",
            len: tsa.len(),
            min: 4,
        }
        .into());
    }
    let fits =
        sidebands < usize::MAX / 2 && 2 * sidebands + 1 < mesh_order && mesh_order <= tsa.len() / 2;
    if !fits {
        return Err(IndicatorError::MeshOrder {
            mesh_order,
            sidebands,
            points: tsa.len(),
        });
    }
    Ok(real_dft(&mut RealFftPlanner::new(), tsa))
}

/// Whether shaft order `k` is within `sidebands` orders of a multiple of `mesh_order` (k·z ± m).
fn is_regular(k: usize, mesh_order: usize, sidebands: usize) -> bool {
    let rem = k % mesh_order;
    rem <= sidebands || mesh_order - rem <= sidebands
}

/// Regular signal of a TSA: the orders k·z ± m (k ≥ 0, 0 ≤ m ≤ `sidebands`), z = `mesh_order`.
///
/// # Errors
/// [`IndicatorError::MeshOrder`] unless 2·`sidebands` + 1 < `mesh_order` ≤ N/2;
/// [`AnalysisError`] for an empty, short (< 4) or non-finite TSA.
pub fn regular_signal(
    tsa: &[f64],
    mesh_order: usize,
    sidebands: usize,
) -> Result<Vec<f64>, IndicatorError> {
    let spec = order_spectrum(tsa, mesh_order, sidebands)?;
    Ok(synthesize(
        &mut RealFftPlanner::new(),
        &spec,
        tsa.len(),
        |k| is_regular(k, mesh_order, sidebands),
    ))
}

/// Difference signal: the TSA minus its [`regular_signal`].
///
/// # Errors
/// As [`regular_signal`].
pub fn difference_signal(
    tsa: &[f64],
    mesh_order: usize,
    sidebands: usize,
) -> Result<Vec<f64>, IndicatorError> {
    let spec = order_spectrum(tsa, mesh_order, sidebands)?;
    Ok(synthesize(
        &mut RealFftPlanner::new(),
        &spec,
        tsa.len(),
        |k| !is_regular(k, mesh_order, sidebands),
    ))
}

/// Residual signal: the TSA without its mean and its mesh harmonics k·z (k ≥ 1).
///
/// # Errors
/// As [`regular_signal`] with no sidebands (2 ≤ `mesh_order` ≤ N/2).
pub fn residual_signal(tsa: &[f64], mesh_order: usize) -> Result<Vec<f64>, IndicatorError> {
    let spec = order_spectrum(tsa, mesh_order, 0)?;
    Ok(synthesize(
        &mut RealFftPlanner::new(),
        &spec,
        tsa.len(),
        |k| k % mesh_order != 0,
    ))
}

/// Amplitudes of the mesh harmonics z, 2z, … ≤ N/2 of a TSA, in the unit of the TSA.
///
/// # Errors
/// As [`residual_signal`].
pub fn mesh_harmonic_amplitudes(
    tsa: &[f64],
    mesh_order: usize,
) -> Result<Vec<f64>, IndicatorError> {
    let spec = order_spectrum(tsa, mesh_order, 0)?;
    let n = tsa.len();
    Ok((mesh_order..spec.len())
        .step_by(mesh_order)
        .map(|k| {
            let one_sided = if 2 * k == n { 1.0 } else { 2.0 };
            one_sided * spec[k].norm() / n as f64
        })
        .collect())
}

/// Root mean square of `signal`.
///
/// # Errors
/// [`AnalysisError::Empty`] / [`AnalysisError::NonFinite`].
pub fn rms(signal: &[f64]) -> Result<f64, IndicatorError> {
    Ok(SignalStats::of(signal)?.rms)
}

/// Crest factor `max|x| / rms`.
///
/// # Errors
/// [`AnalysisError`] for an empty or non-finite signal; [`IndicatorError::Undefined`] for an
/// all-zero signal.
pub fn crest_factor(signal: &[f64]) -> Result<f64, IndicatorError> {
    let stats = SignalStats::of(signal)?;
    if stats.rms == 0.0 {
        return Err(IndicatorError::Undefined {
            indicator: "crest factor",
            reason: "the signal is all zeros",
        });
    }
    Ok(stats.min.abs().max(stats.max.abs()) / stats.rms)
}

/// `(scale, Σ(d/scale)²/n, Σ(d/scale)⁴/n)` with `d = x − mean`, `scale = max|d|` (0 for a
/// constant signal, with both sums 0). Scaling keeps d⁴ from overflowing or underflowing.
fn scaled_moments(signal: &[f64]) -> Result<(f64, f64, f64), IndicatorError> {
    let stats = SignalStats::of(signal)?;
    let mean = stats.mean;
    let scale = (stats.max - mean).max(mean - stats.min);
    if scale == 0.0 {
        return Ok((0.0, 0.0, 0.0));
    }
    let (s2, s4) = signal.iter().fold((0.0, 0.0), |(s2, s4), &x| {
        let d2 = ((x - mean) / scale).powi(2);
        (s2 + d2, s4 + d2 * d2)
    });
    let n = signal.len() as f64;
    Ok((scale, s2 / n, s4 / n))
}

/// Population variance `m₂ = (1/n) Σ (x − x̄)²`.
///
/// # Errors
/// [`AnalysisError::Empty`] / [`AnalysisError::NonFinite`].
pub fn variance(signal: &[f64]) -> Result<f64, IndicatorError> {
    let (scale, m2, _) = scaled_moments(signal)?;
    Ok(m2 * scale * scale)
}

/// Kurtosis `m₄ / m₂²` (3 for a Gaussian; not the excess kurtosis).
///
/// # Errors
/// [`AnalysisError`] for an empty or non-finite signal; [`IndicatorError::Undefined`] for a
/// constant one.
pub fn kurtosis(signal: &[f64]) -> Result<f64, IndicatorError> {
    let (scale, m2, m4) = scaled_moments(signal)?;
    if scale == 0.0 {
        return Err(IndicatorError::Undefined {
            indicator: "kurtosis",
            reason: "the signal is constant (zero variance)",
        });
    }
    Ok(m4 / (m2 * m2))
}

/// FM0: peak-to-peak of the TSA over the sum of its mesh-harmonic amplitudes.
///
/// # Errors
/// As [`mesh_harmonic_amplitudes`]; [`IndicatorError::Undefined`] if the TSA has no mesh content
/// (the amplitudes sum to at most 10⁻¹² of the TSA's peak magnitude, i.e. DFT rounding).
pub fn fm0(tsa: &[f64], mesh_order: usize) -> Result<f64, IndicatorError> {
    let sum: f64 = mesh_harmonic_amplitudes(tsa, mesh_order)?.iter().sum();
    let stats = SignalStats::of(tsa)?;
    if sum <= 1e-12 * stats.min.abs().max(stats.max.abs()) {
        return Err(IndicatorError::Undefined {
            indicator: "FM0",
            reason: "the TSA has no mesh harmonics",
        });
    }
    Ok(stats.p2p / sum)
}

/// FM4: kurtosis of the [`difference_signal`].
///
/// # Errors
/// As [`difference_signal`] and [`kurtosis`].
pub fn fm4(tsa: &[f64], mesh_order: usize, sidebands: usize) -> Result<f64, IndicatorError> {
    kurtosis(&difference_signal(tsa, mesh_order, sidebands)?)
}

/// NA4 of a single record: kurtosis of the [`residual_signal`].
///
/// # Errors
/// As [`residual_signal`] and [`kurtosis`].
pub fn na4(tsa: &[f64], mesh_order: usize) -> Result<f64, IndicatorError> {
    kurtosis(&residual_signal(tsa, mesh_order)?)
}

/// Trending NA4 of the current `residual`: its m₄ over the square of the mean residual variance
/// of all records so far — `earlier_variances` (from [`variance`] of the earlier residuals) and
/// the current one. With no earlier records it equals the single-record NA4.
///
/// # Errors
/// [`AnalysisError`] for a bad residual or a negative or non-finite earlier variance;
/// [`IndicatorError::Undefined`] if the mean variance is zero.
pub fn na4_trended(residual: &[f64], earlier_variances: &[f64]) -> Result<f64, IndicatorError> {
    if let Some(&value) = earlier_variances
        .iter()
        .find(|v| !(v.is_finite() && **v >= 0.0))
    {
        return Err(AnalysisError::InvalidParameter {
            name: "earlier variance",
            value,
            allowed: "a finite number ≥ 0",
        }
        .into());
    }
    let (scale, m2, m4) = scaled_moments(residual)?;
    // Mean variance in units of scale²: (m2·scale² + Σ v) / M / scale².
    let m = (earlier_variances.len() + 1) as f64;
    let earlier: f64 = earlier_variances.iter().sum();
    if scale == 0.0 {
        return Err(IndicatorError::Undefined {
            indicator: "NA4",
            reason: "the current residual is constant (m4 = 0, and the ratio is not trended)",
        });
    }
    let mean_var = (m2 + earlier / (scale * scale)) / m;
    Ok(m4 / (mean_var * mean_var))
}

/// Envelope spectrum of `signal` sampled at `sample_rate` [Hz], demodulated in `band` =
/// (f_lo, f_hi) [Hz]; see the [module docs](self). Hann window, envelope mean removed.
///
/// # Errors
/// [`AnalysisError`] for a bad signal (fewer than 4 samples, non-finite) or sample rate;
/// [`IndicatorError::InvalidBand`] unless 0 < f_lo < f_hi < sample_rate/2;
/// [`IndicatorError::EmptyBand`] if no bin lies in the band.
pub fn envelope_spectrum(
    signal: &[f64],
    sample_rate: f64,
    band: (f64, f64),
) -> Result<Spectrum, IndicatorError> {
    check_finite("signal", signal)?;
    check_positive("sample_rate", sample_rate)?;
    let n = signal.len();
    if n < 4 {
        return Err(AnalysisError::TooShort {
            what: "signal",
            len: n,
            min: 4,
        }
        .into());
    }
    let (lo, hi) = band;
    let nyquist = 0.5 * sample_rate;
    if !(lo > 0.0 && lo < hi && hi < nyquist) {
        return Err(IndicatorError::InvalidBand { lo, hi, nyquist });
    }
    let df = sample_rate / n as f64;
    let in_band = |k: usize| (lo..=hi).contains(&(k as f64 * df));
    // One planner for the four transforms of the record's length: it keeps the forward and
    // the inverse plan it makes (a plan depends only on the length and the CPU, so the values
    // are those of four fresh plans). Planning a length with a large prime factor costs more
    // than the transform: the indicators' nine plans were 4.2 % of a dataset record's
    // instructions (callgrind), and sharing this planner saves half of that.
    let mut planner = RealFftPlanner::new();
    let spec = real_dft(&mut planner, signal);
    if !(0..spec.len()).any(in_band) {
        return Err(IndicatorError::EmptyBand {
            lo,
            hi,
            bin_width: df,
        });
    }
    let passed = synthesize(&mut planner, &spec, n, in_band);
    // −i·(a + ib) = b − ia: the Hilbert transform of the positive-frequency bins.
    let rotated: Vec<Complex<f64>> = spec.iter().map(|z| Complex::new(z.im, -z.re)).collect();
    let quadrature = synthesize(&mut planner, &rotated, n, in_band);
    let mut envelope: Vec<f64> = passed
        .iter()
        .zip(&quadrature)
        .map(|(p, q)| p.hypot(*q))
        .collect();
    let mean = envelope.iter().sum::<f64>() / n as f64;
    envelope.iter_mut().for_each(|e| *e -= mean);
    let plan = SpectrumPlan::from_planner(&mut planner, n);
    Ok(amplitude_spectrum_planned(
        &envelope,
        1.0 / sample_rate,
        Window::Hann,
        Some(&plan),
    )?)
}

/// Amplitude of the line at `frequency` [Hz] of `spectrum`: the largest amplitude of the bins
/// within one bin width of `frequency` (so a Hann-windowed tone between bins loses at most the
/// 15.1 % scalloping loss).
///
/// # Errors
/// [`AnalysisError::Empty`] for an empty spectrum; [`AnalysisError::InvalidParameter`] unless
/// 0 ≤ `frequency` ≤ the highest bin frequency.
pub fn line_amplitude(spectrum: &Spectrum, frequency: f64) -> Result<f64, IndicatorError> {
    let last = spectrum
        .frequency
        .len()
        .checked_sub(1)
        .ok_or(AnalysisError::Empty { what: "spectrum" })?;
    if !(frequency >= 0.0 && frequency <= spectrum.frequency[last]) {
        return Err(AnalysisError::InvalidParameter {
            name: "frequency",
            value: frequency,
            allowed: "0 ≤ frequency ≤ the highest bin frequency",
        }
        .into());
    }
    let df = spectrum.bin_width();
    let k = ((frequency / df).round() as usize).min(last);
    Ok((k.saturating_sub(1)..=(k + 1).min(last))
        .filter(|&i| (spectrum.frequency[i] - frequency).abs() <= df * (1.0 + 1e-9))
        .map(|i| spectrum.amplitude[i].abs())
        .fold(0.0, f64::max))
}

/// What [`ConditionIndicators::compute`] needs to know about a record besides its samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IndicatorSetup {
    /// Sample rate f_s [Hz].
    pub sample_rate: f64,
    /// Speed of the monitored shaft [rev/s]; f_s / speed is the samples per revolution.
    pub shaft_speed: f64,
    /// Teeth of the gear on that shaft: the mesh order z.
    pub teeth: usize,
    /// Sidebands per side removed for the difference signal (FM4).
    pub sidebands: usize,
    /// Envelope demodulation band (f_lo, f_hi) [Hz].
    pub band: (f64, f64),
}

/// The condition indicators of one record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ConditionIndicators {
    /// RMS of the record.
    pub rms: f64,
    /// Kurtosis of the record.
    pub kurtosis: f64,
    /// Crest factor of the record.
    pub crest_factor: f64,
    /// FM0 of the TSA.
    pub fm0: f64,
    /// FM4 of the TSA (kurtosis of the difference signal).
    pub fm4: f64,
    /// Single-record NA4 of the TSA (kurtosis of the residual signal).
    pub na4: f64,
    /// Envelope-spectrum amplitude at the shaft frequency (the fault order, 1 per revolution),
    /// in the unit of the record.
    pub shaft_order_envelope: f64,
    /// Whole revolutions averaged in the TSA.
    pub revolutions: usize,
    /// Points per revolution of the TSA.
    pub tsa_points: usize,
}

/// The most revolutions of a TSA that a record of `len` samples holds.
fn whole_revolutions(len: usize, samples_per_rev: f64, points: usize) -> usize {
    let mut r = (len as f64 / samples_per_rev).floor() as usize;
    while r > 0 && tsa_samples_needed(samples_per_rev, r, points) > len {
        r -= 1;
    }
    r
}

impl ConditionIndicators {
    /// All indicators of `signal`: RMS, kurtosis and crest factor of the record; FM0, FM4 and
    /// NA4 of its TSA over as many whole revolutions as it holds; and the envelope line at the
    /// shaft frequency.
    ///
    /// # Errors
    /// Any error of the functions it calls; [`AnalysisError::TooShort`] for a record shorter
    /// than one revolution.
    pub fn compute(signal: &[f64], setup: &IndicatorSetup) -> Result<Self, IndicatorError> {
        check_finite("signal", signal)?;
        check_positive("sample_rate", setup.sample_rate)?;
        check_positive("shaft_speed", setup.shaft_speed)?;
        let spr = setup.sample_rate / setup.shaft_speed;
        let points = tsa_points(spr)?;
        let revolutions = whole_revolutions(signal.len(), spr, points);
        if revolutions == 0 {
            return Err(AnalysisError::TooShort {
                what: "signal",
                len: signal.len(),
                min: tsa_samples_needed(spr, 1, points),
            }
            .into());
        }
        let tsa = time_synchronous_average_with_points(signal, spr, revolutions, points)?;
        let envelope = envelope_spectrum(signal, setup.sample_rate, setup.band)?;
        Ok(Self {
            rms: rms(signal)?,
            kurtosis: kurtosis(signal)?,
            crest_factor: crest_factor(signal)?,
            fm0: fm0(&tsa, setup.teeth)?,
            fm4: fm4(&tsa, setup.teeth, setup.sidebands)?,
            na4: na4(&tsa, setup.teeth)?,
            shaft_order_envelope: line_amplitude(&envelope, setup.shaft_speed)?,
            revolutions,
            tsa_points: points,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{PI, SQRT_2};

    /// 64-bit LCG (Knuth's MMIX constants), top 53 bits, and Box–Muller: a seeded Gaussian.
    struct Rng(u64);

    impl Rng {
        /// Uniform on (0, 1).
        fn uniform(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }

        /// Standard normal.
        fn gaussian(&mut self) -> f64 {
            let (u1, u2) = (self.uniform(), self.uniform());
            (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
        }
    }

    /// `Σ a·cos(2π·k·j/n + φ)` over the (order k, amplitude a, phase φ) triples, j = 0 … n−1.
    fn orders(n: usize, parts: &[(usize, f64, f64)]) -> Vec<f64> {
        (0..n)
            .map(|j| {
                parts
                    .iter()
                    .map(|&(k, a, ph)| a * (2.0 * PI * (k * j) as f64 / n as f64 + ph).cos())
                    .sum()
            })
            .collect()
    }

    fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    fn sum(parts: &[&[f64]]) -> Vec<f64> {
        (0..parts[0].len())
            .map(|i| parts.iter().map(|p| p[i]).sum())
            .collect()
    }

    #[test]
    fn rms_of_a_sine_is_amplitude_over_root_two() {
        // 7 whole periods in 1000 samples: mean(sin²) = ½ exactly, since Σ cos 2θ vanishes.
        let a = 2.5;
        let x: Vec<f64> = (0..1000)
            .map(|i| a * (2.0 * PI * 7.0 * i as f64 / 1000.0 + 0.3).sin())
            .collect();
        assert!((rms(&x).unwrap() - a / SQRT_2).abs() < 1e-12);
    }

    #[test]
    fn crest_factor_of_a_sine_is_root_two() {
        // 5 periods of 200 samples: sample 50 is the crest.
        let x: Vec<f64> = (0..1000)
            .map(|i| 3.0 * (2.0 * PI * 5.0 * i as f64 / 1000.0).sin())
            .collect();
        assert!((crest_factor(&x).unwrap() - SQRT_2).abs() < 1e-12);
    }

    #[test]
    fn kurtosis_of_a_sine_is_three_halves_and_ignores_the_mean() {
        // sin⁴ = 3/8 − ½cos 2θ + ⅛cos 4θ: over whole periods m4 = 3/8, m2 = ½, so m4/m2² = 1.5.
        let x: Vec<f64> = (0..1000)
            .map(|i| 4.0 + 2.0 * (2.0 * PI * 7.0 * i as f64 / 1000.0 + 0.3).sin())
            .collect();
        assert!((kurtosis(&x).unwrap() - 1.5).abs() < 1e-12);
        assert!((variance(&x).unwrap() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn kurtosis_of_a_square_wave_is_one() {
        // Levels 3 ± 2 in equal numbers: every |x − mean| is 2, so m4 = m2² = 16.
        let x: Vec<f64> = (0..1000)
            .map(|i| if (i / 50) % 2 == 0 { 5.0 } else { 1.0 })
            .collect();
        assert!((kurtosis(&x).unwrap() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn kurtosis_of_a_large_gaussian_sample_is_three() {
        // The sample kurtosis of n Gaussian draws has standard error √(24/n) = 0.011 for
        // n = 200 000; the tolerance is 5 standard errors (and the sample variance, standard
        // error √(2/n) = 0.0032, must be within 5 of them of 1).
        let n = 200_000;
        let mut rng = Rng(0x5eed);
        let x: Vec<f64> = (0..n).map(|_| rng.gaussian()).collect();
        let k = kurtosis(&x).unwrap();
        assert!(
            (k - 3.0).abs() < 5.0 * (24.0 / n as f64).sqrt(),
            "kurtosis {k}"
        );
        let v = variance(&x).unwrap();
        assert!(
            (v - 1.0).abs() < 5.0 * (2.0 / n as f64).sqrt(),
            "variance {v}"
        );
    }

    /// Bound on the cubic-Lagrange error, max|x⁽⁴⁾|/24 in per-sample units, for a sum of sines
    /// (order q, amplitude A) at `s` samples per revolution: x⁽⁴⁾ of A·sin(2πq·i/s) is at most
    /// A·(2πq/s)⁴.
    fn cubic_error_bound(components: &[(f64, f64)], s: f64) -> f64 {
        components
            .iter()
            .map(|&(q, a)| a * (2.0 * PI * q / s).powi(4))
            .sum::<f64>()
            / 24.0
    }

    #[test]
    fn tsa_recovers_the_periodic_part_and_averages_out_a_non_synchronous_sine() {
        let (s, r) = (100.37, 64);
        let n = tsa_points(s).unwrap();
        assert_eq!(n, 128);
        // Periodic part p(φ), φ in revolutions: shaft orders 1, 2, 3 and 5.
        let periodic = [
            (1.0, 1.0, 0.3),
            (2.0, 0.5, 1.1),
            (3.0, 0.3, 2.0),
            (5.0, 0.2, 0.7),
        ];
        let p = |phi: f64| -> f64 {
            periodic
                .iter()
                .map(|&(q, a, ph)| a * (2.0 * PI * q * phi + ph).sin())
                .sum()
        };
        // Non-synchronous sine of irrational order ν = golden ratio² = 2.618….
        let nu = (3.0 + 5f64.sqrt()) / 2.0;
        let (b, phase) = (1.0, 0.4);
        let len = tsa_samples_needed(s, r, n);
        let x: Vec<f64> = (0..len)
            .map(|i| {
                let phi = i as f64 / s;
                p(phi) + b * (2.0 * PI * nu * phi + phase).sin()
            })
            .collect();
        let tsa = time_synchronous_average(&x, s, r).unwrap();

        // What the average leaves of the sine, from Σ_{r<R} sin(θ + rα) =
        // sin(θ + (R−1)α/2)·sin(Rα/2)/sin(α/2) with α = 2πν.
        let rf = r as f64;
        let gain = (PI * nu * rf).sin() / (rf * (PI * nu).sin());
        let comb = |j: usize| {
            let theta = 2.0 * PI * nu * j as f64 / n as f64 + phase;
            b * gain * (theta + PI * nu * (rf - 1.0)).sin()
        };
        let mut components: Vec<(f64, f64)> = periodic.iter().map(|&(q, a, _)| (q, a)).collect();
        components.push((nu, b));
        let interp = cubic_error_bound(&components, s);
        let bound = b / (rf * (PI * nu).sin().abs());
        assert!(interp < 0.01 * bound, "the test needs interp ≪ bound");
        let mut worst: f64 = 0.0;
        for (j, &t) in tsa.iter().enumerate() {
            let periodic_part = p(j as f64 / n as f64);
            let err = (t - periodic_part - comb(j)).abs();
            assert!(
                err <= interp,
                "j = {j}: error {err} > interpolation bound {interp}"
            );
            worst = worst.max((t - periodic_part).abs());
        }
        // The sine is reduced to at most 1/(R·|sin πν|) of its amplitude (+ interpolation) ...
        assert!(worst <= bound + interp, "{worst} > {bound} + {interp}");
        // ... and to about the comb gain, not to nothing (so the comparison above is not idle).
        assert!(
            worst >= 0.9 * gain.abs() * b,
            "{worst} vs {}",
            gain.abs() * b
        );
    }

    #[test]
    fn tsa_with_integer_samples_per_rev_is_the_plain_average() {
        let mut rng = Rng(7);
        assert_eq!(tsa_samples_needed(64.0, 5, 64), 320);
        let x: Vec<f64> = (0..320).map(|_| rng.uniform()).collect();
        let tsa = time_synchronous_average_with_points(&x, 64.0, 5, 64).unwrap();
        for (j, &t) in tsa.iter().enumerate() {
            let mean = (0..5).map(|r| x[64 * r + j]).sum::<f64>() / 5.0;
            assert!((t - mean).abs() < 1e-14, "j = {j}");
        }
    }

    #[test]
    fn residual_removes_mesh_harmonics_and_difference_removes_sidebands_too() {
        let (n, z, sb) = (256, 17, 2);
        let dc = orders(n, &[(0, 0.7, 0.0)]);
        let mesh = orders(n, &[(17, 1.0, 0.2), (34, 0.6, 1.0), (51, 0.3, 2.5)]);
        let sidebands = orders(
            n,
            &[
                (15, 0.1, 0.4),
                (16, 0.2, 1.3),
                (18, 0.15, 0.0),
                (19, 0.05, 2.2),
                (33, 0.1, 0.9),
                (35, 0.08, 0.1),
                (49, 0.04, 1.7),
                (52, 0.07, 3.0),
            ],
        );
        let shaft = orders(n, &[(1, 0.3, 0.5), (2, 0.1, 1.9)]);
        // Orders 8, 25 = 17 + 8 and 40 = 34 + 6 are more than 2 orders from any k·17.
        let other = orders(n, &[(8, 0.05, 0.6), (25, 0.03, 1.4), (40, 0.02, 2.8)]);
        let tsa = sum(&[&dc, &mesh, &sidebands, &shaft, &other]);

        let residual = residual_signal(&tsa, z).unwrap();
        assert!(max_abs_diff(&residual, &sum(&[&shaft, &sidebands, &other])) < 1e-12);
        let difference = difference_signal(&tsa, z, sb).unwrap();
        assert!(max_abs_diff(&difference, &other) < 1e-12);
        let regular = regular_signal(&tsa, z, sb).unwrap();
        assert!(max_abs_diff(&regular, &sum(&[&dc, &mesh, &sidebands, &shaft])) < 1e-12);

        // Harmonics 17 … 119 (≤ N/2 = 128) have amplitudes 1, 0.6, 0.3, 0, 0, 0, 0.
        let amps = mesh_harmonic_amplitudes(&tsa, z).unwrap();
        let expected = [1.0, 0.6, 0.3, 0.0, 0.0, 0.0, 0.0];
        assert!(max_abs_diff(&amps, &expected) < 1e-12, "{amps:?}");
    }

    /// One record of 8 revolutions at exactly 4096 samples per revolution: three mesh harmonics
    /// of order 23, Gaussian noise of σ = 10⁻³ and, if `fault`, a 4-sample Gaussian pulse of
    /// height 0.5 once per revolution; returns its TSA.
    fn gear_tsa(fault: bool) -> Vec<f64> {
        let (s, r, z) = (4096usize, 8, 23);
        let mut rng = Rng(42);
        let x: Vec<f64> = (0..s * r)
            .map(|i| {
                let phi = i as f64 / s as f64;
                let mesh: f64 = [(1.0, 1.0, 0.1), (2.0, 0.4, 1.2), (3.0, 0.2, 2.3)]
                    .iter()
                    .map(|&(k, a, ph)| a * (2.0 * PI * k * z as f64 * phi + ph).sin())
                    .sum();
                let d = (i % s) as f64 - 1000.0;
                let pulse = if fault {
                    0.5 * (-(d / 4.0).powi(2)).exp()
                } else {
                    0.0
                };
                mesh + 1e-3 * rng.gaussian() + pulse
            })
            .collect();
        time_synchronous_average(&x, s as f64, r).unwrap()
    }

    #[test]
    fn fm4_and_na4_are_three_when_healthy_and_large_for_a_local_fault() {
        // Healthy: the mesh harmonics lie on bins (integer samples per revolution, N = S), so
        // the difference and residual signals are the averaged Gaussian noise with some bins
        // removed, about 1 800 of 2 048 bins kept: sample-kurtosis standard error
        // √(24/3 600) ≈ 0.08; tolerance 0.45 (more than 5 of them).
        let healthy = gear_tsa(false);
        let (fm4_h, na4_h) = (fm4(&healthy, 23, 2).unwrap(), na4(&healthy, 23).unwrap());
        assert!((fm4_h - 3.0).abs() < 0.45, "healthy FM4 {fm4_h}");
        assert!((na4_h - 3.0).abs() < 0.45, "healthy NA4 {na4_h}");
        // Faulty: a pulse of width w = 4 samples once in N = 4096 has kurtosis
        // ≈ N·∫p⁴/(∫p²)² = N/(w·√π) ≈ 580 alone; require more than ten times Gaussian.
        let faulty = gear_tsa(true);
        let (fm4_f, na4_f) = (fm4(&faulty, 23, 2).unwrap(), na4(&faulty, 23).unwrap());
        assert!(fm4_f > 30.0, "faulty FM4 {fm4_f}");
        assert!(na4_f > 30.0, "faulty NA4 {na4_f}");
    }

    #[test]
    fn na4_trended_divides_by_the_mean_variance_of_the_records_so_far() {
        let residual = gear_tsa(true);
        let v = variance(&residual).unwrap();
        let single = kurtosis(&residual).unwrap();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b;
        assert!(close(na4_trended(&residual, &[]).unwrap(), single));
        assert!(close(na4_trended(&residual, &[v, v]).unwrap(), single));
        // Mean of (v/4, v/4, v) is v/2: the ratio is 4 times the single-record one.
        let grown = na4_trended(&residual, &[v / 4.0, v / 4.0]).unwrap();
        assert!(close(grown, 4.0 * single), "{grown} vs {}", 4.0 * single);
        assert!(na4_trended(&residual, &[-1.0]).is_err());
    }

    #[test]
    fn fm0_is_peak_to_peak_over_the_sum_of_mesh_amplitudes() {
        // Odd harmonics of order 16 with zero phase on 256 points: +Σa at j = 0 and −Σa at
        // j = 8 (θ = π), so p2p = 2·Σa and FM0 = 2.
        let tsa = orders(256, &[(16, 1.0, 0.0), (48, 0.4, 0.0), (80, 0.25, 0.0)]);
        assert!((fm0(&tsa, 16).unwrap() - 2.0).abs() < 1e-12);
        // Any phases, plus a sideband and a shaft order that count in p2p but not below.
        let tsa = orders(
            256,
            &[
                (16, 1.0, 0.3),
                (32, 0.5, 1.2),
                (48, 0.2, 2.0),
                (17, 0.1, 0.5),
                (1, 0.2, 0.0),
            ],
        );
        let max = tsa.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let min = tsa.iter().cloned().fold(f64::INFINITY, f64::min);
        let expected = (max - min) / (1.0 + 0.5 + 0.2);
        assert!((fm0(&tsa, 16).unwrap() - expected).abs() < 1e-12);
    }

    /// `A·(1 + m·cos 2πf_mod·t)·cos 2πf_c·t` sampled at 1 kHz for 2 s (bins 0.5 Hz apart).
    fn am(f_c: f64, f_mod: f64, m: f64, a: f64) -> Vec<f64> {
        (0..2000)
            .map(|i| {
                let t = i as f64 / 1000.0;
                a * (1.0 + m * (2.0 * PI * f_mod * t).cos()) * (2.0 * PI * f_c * t).cos()
            })
            .collect()
    }

    #[test]
    fn envelope_of_an_on_bin_am_carrier_has_the_line_m_times_a_at_f_mod_only() {
        // Carrier and sidebands on bins: the band-pass, the Hilbert transform and the Hann
        // reading of an on-bin tone are exact, so the line is m·A to rounding.
        let (m, a) = (0.5, 2.0);
        let spec = envelope_spectrum(&am(200.0, 10.0, m, a), 1000.0, (150.0, 250.0)).unwrap();
        let line = line_amplitude(&spec, 10.0).unwrap();
        assert!((line - m * a).abs() < 1e-9, "line {line}");
        for f in [0.0, 20.0, 30.0, 33.3, 200.0] {
            let other = line_amplitude(&spec, f).unwrap();
            assert!(other < 1e-9, "{other} at {f} Hz");
        }
    }

    #[test]
    fn envelope_of_an_off_bin_am_carrier_loses_at_most_the_hann_scalloping() {
        // f_mod half a bin off: the Hann window reads sinc(½)/(1 − ¼) = 0.8488 of the line;
        // allow 0.002 for the leakage of the off-bin sidebands through the band edges (0.001 of
        // m·A elsewhere).
        let (m, a) = (0.5, 2.0);
        let spec = envelope_spectrum(&am(200.0, 10.25, m, a), 1000.0, (150.0, 250.0)).unwrap();
        let line = line_amplitude(&spec, 10.25).unwrap() / (m * a);
        let scallop = (2.0 / PI) / 0.75;
        assert!((line - scallop).abs() < 0.002, "line {line} of m·A");
        for f in [20.5, 33.3, 200.0] {
            let other = line_amplitude(&spec, f).unwrap() / (m * a);
            assert!(other < 0.001, "{other} of m·A at {f} Hz");
        }
    }

    #[test]
    fn bad_signal_or_samples_per_rev_is_an_error_not_a_panic() {
        use IndicatorError::*;
        let x: Vec<f64> = (0..2000).map(|i| (i as f64 * 0.1).sin()).collect();
        let empty =
            |r: Result<_, IndicatorError>| matches!(r, Err(Input(AnalysisError::Empty { .. })));
        assert!(empty(time_synchronous_average(&[], 100.37, 1).map(|_| ())));
        assert!(empty(rms(&[]).map(|_| ())));
        assert!(empty(kurtosis(&[]).map(|_| ())));
        assert!(empty(crest_factor(&[]).map(|_| ())));
        assert!(empty(
            envelope_spectrum(&[], 1000.0, (1.0, 2.0)).map(|_| ())
        ));
        for spr in [1.5, 0.0, -3.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                time_synchronous_average(&x, spr, 1),
                Err(Input(AnalysisError::InvalidParameter {
                    name: "samples_per_rev",
                    ..
                }))
            ));
        }
        assert!(time_synchronous_average(&x, 100.0, 0).is_err());
        assert!(matches!(
            time_synchronous_average(&x, 100.37, 20),
            Err(Input(AnalysisError::TooShort { len: 2000, .. }))
        ));
        let mut nan = x.clone();
        nan[5] = f64::NAN;
        assert!(matches!(
            time_synchronous_average(&nan, 100.0, 1),
            Err(Input(AnalysisError::NonFinite { index: 5, .. }))
        ));
        assert!(matches!(kurtosis(&[2.0; 10]), Err(Undefined { .. })));
        assert!(matches!(crest_factor(&[0.0; 10]), Err(Undefined { .. })));
    }

    #[test]
    fn bad_band_order_or_record_is_an_error_not_a_panic() {
        use IndicatorError::*;
        let x: Vec<f64> = (0..2000).map(|i| (i as f64 * 0.1).sin()).collect();
        assert!(envelope_spectrum(&x, 0.0, (1.0, 2.0)).is_err());
        for band in [(100.0, 600.0), (0.0, 100.0), (200.0, 100.0), (100.0, 500.0)] {
            assert!(matches!(
                envelope_spectrum(&x, 1000.0, band),
                Err(InvalidBand { .. })
            ));
        }
        assert!(matches!(
            envelope_spectrum(&x, 1000.0, (100.1, 100.2)),
            Err(EmptyBand { .. })
        ));
        let tsa = orders(64, &[(1, 1.0, 0.0)]);
        assert!(matches!(fm0(&tsa, 8), Err(Undefined { .. })));
        for (z, sb) in [(33, 1), (1, 0), (4, 2), (0, 0)] {
            assert!(matches!(
                difference_signal(&tsa, z, sb),
                Err(MeshOrder { .. })
            ));
        }
        let spec = envelope_spectrum(&x, 1000.0, (100.0, 200.0)).unwrap();
        assert!(line_amplitude(&spec, 600.0).is_err());
        assert!(line_amplitude(&spec, f64::NAN).is_err());
        let setup = IndicatorSetup {
            sample_rate: 1000.0,
            shaft_speed: 0.1,
            teeth: 20,
            sidebands: 1,
            band: (100.0, 200.0),
        };
        assert!(matches!(
            ConditionIndicators::compute(&x, &setup),
            Err(Input(AnalysisError::TooShort { .. }))
        ));
    }

    /// 2 s at 20 480 Hz of a 23-tooth gear on a shaft at 19.7 rev/s: two mesh harmonics,
    /// noise σ = 0.01 and, if `fault`, a 3 kHz burst decaying in 1 ms once per revolution.
    fn gearbox_record(fault: bool) -> Vec<f64> {
        let (fs, f_shaft) = (20_480.0, 19.7);
        let mut rng = Rng(2026);
        (0..40_960)
            .map(|i| {
                let t = i as f64 / fs;
                let mesh = (2.0 * PI * 23.0 * f_shaft * t).sin()
                    + 0.3 * (2.0 * PI * 46.0 * f_shaft * t + 1.0).sin();
                let since = (t * f_shaft).fract() / f_shaft - 0.01;
                let burst = if fault && since >= 0.0 {
                    0.3 * (-since / 1e-3).exp() * (2.0 * PI * 3000.0 * since).sin()
                } else {
                    0.0
                };
                mesh + 0.01 * rng.gaussian() + burst
            })
            .collect()
    }

    #[test]
    fn condition_indicators_gather_the_single_indicators_and_see_the_fault() {
        let setup = IndicatorSetup {
            sample_rate: 20_480.0,
            shaft_speed: 19.7,
            teeth: 23,
            sidebands: 1,
            band: (2500.0, 3500.0),
        };
        let x = gearbox_record(true);
        let ci = ConditionIndicators::compute(&x, &setup).unwrap();
        // 40 960 samples at 1039.6 samples per revolution: 39 whole revolutions, N = 2048.
        assert_eq!((ci.revolutions, ci.tsa_points), (39, 2048));
        let tsa = time_synchronous_average(&x, 20_480.0 / 19.7, 39).unwrap();
        let env = envelope_spectrum(&x, 20_480.0, (2500.0, 3500.0)).unwrap();
        assert_eq!(ci.rms, rms(&x).unwrap());
        assert_eq!(ci.kurtosis, kurtosis(&x).unwrap());
        assert_eq!(ci.crest_factor, crest_factor(&x).unwrap());
        assert_eq!(ci.fm0, fm0(&tsa, 23).unwrap());
        assert_eq!(ci.fm4, fm4(&tsa, 23, 1).unwrap());
        assert_eq!(ci.na4, na4(&tsa, 23).unwrap());
        assert_eq!(ci.shaft_order_envelope, line_amplitude(&env, 19.7).unwrap());

        let healthy = ConditionIndicators::compute(&gearbox_record(false), &setup).unwrap();
        assert!(
            (healthy.fm4 - 3.0).abs() < 0.5,
            "healthy FM4 {}",
            healthy.fm4
        );
        assert!(ci.fm4 > 10.0, "faulty FM4 {}", ci.fm4);
        assert!(
            ci.shaft_order_envelope > 10.0 * healthy.shaft_order_envelope,
            "envelope line {} vs healthy {}",
            ci.shaft_order_envelope,
            healthy.shaft_order_envelope
        );
        let json = serde_json::to_value(ci).unwrap();
        for key in ["rms", "kurtosis", "crest_factor", "fm0", "fm4", "na4"] {
            assert!(json[key].is_number(), "{key}");
        }
        assert!(json["shaft_order_envelope"].is_number());
    }
}
