//! Measured signals (docs/model.md §10 "Signals"): what a data-acquisition system would record
//! from the simulated gearbox, beside the model's own columns.
//!
//! * **Sample rate** ([`SignalSettings::sample_rate`]): the output grid is `t_k = t_w + k/f_s`
//!   instead of N samples per mesh period; the integrator's dense output gives the samples
//!   ([`crate::simulation::Simulation::grid`]).
//! * **Housing transfer path** ([`HousingPath`]): the column `accel.housing` [m/s²] is the
//!   acceleration `y = Σ_i ẍ_i` of a few linear modes driven by one component of one gear's
//!   bearing force, `ẍ_i + 2ζ_i ω_i ẋ_i + ω_i² x_i = g_i·F(t)`, `F = F_x cos α + F_y sin α`.
//!   Each mode is stepped from sample to sample by the exact discretisation of its state space
//!   for a force that is, between two samples, the Hermite cubic through the force and its rate
//!   (both exact at every sample, the rate from one right-hand-side evaluation): the matrix
//!   exponential of the augmented system ([`DiscreteMode`]). The only approximation is that
//!   cubic: for a force component of frequency f it is off by at most (2πf/f_s)⁴/384 of its
//!   amplitude.
//! * **Measurement noise** ([`Noise`]): white Gaussian noise of RMS σ added to every
//!   acceleration channel (`ax…`, `ay…`, `accel.housing`), one ChaCha8 stream per channel
//!   (stream = the channel's position among the noisy channels), seeded by `noise_seed`.
//!
//! A [`SignalChain`] completes one row after another in sample order (the housing path and the
//! noise have state); [`record_columns`] replays a whole record through a fresh chain, so the
//! CLI's streamed file, the Python module's arrays and `indicators.json` see the same numbers.

use super::timeseries::{Cells, Columns, Quantity};
use crate::drivetrain::Assembly;
use crate::simulation::{Recorder, SampleRef, Simulation};
use nalgebra::{Matrix6, Vector6};
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;
use std::f64::consts::TAU;

/// Name of the housing-acceleration column.
pub const HOUSING_COLUMN: &str = "accel.housing";

/// One mode of the housing transfer path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HousingMode {
    /// Natural frequency f_i [Hz].
    pub frequency: f64,
    /// Damping ratio ζ_i [-].
    pub damping_ratio: f64,
    /// Gain g_i [(m/s²)/N = 1/kg]: the inverse modal mass, the mode's acceleration per newton
    /// far above its natural frequency.
    pub gain: f64,
}

impl HousingMode {
    /// Closed-form steady-state acceleration receptance ẍ/F at forcing frequency `f` [Hz]:
    /// `−Ω²·g / (ω² − Ω² + 2jζωΩ)`, as (real, imaginary) [(m/s²)/N].
    pub fn receptance(&self, f: f64) -> (f64, f64) {
        let (w, big) = (TAU * self.frequency, TAU * f);
        let (re, im) = (w * w - big * big, 2.0 * self.damping_ratio * w * big);
        let d = re * re + im * im;
        let num = -big * big * self.gain;
        (num * re / d, -num * im / d)
    }
}

/// The housing transfer path: modes driven by one bearing-force component.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HousingPath {
    /// The modes.
    pub modes: Vec<HousingMode>,
    /// Name of the gear whose bearing force drives the path.
    pub gear: String,
    /// Index of that gear among the drivetrain's bodies (assembly order).
    #[serde(skip)]
    pub body: usize,
    /// Direction α of the force component, from x towards y [rad].
    pub direction: f64,
}

/// Measurement noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Noise {
    /// RMS σ of the white Gaussian noise [m/s²].
    pub rms: f64,
    /// Seed of the generator.
    pub seed: u64,
}

/// The signal keys of `[simulation]`.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct SignalSettings {
    /// Data-acquisition sample rate f_s [Hz]; `None`: the mesh grid.
    pub sample_rate: Option<f64>,
    /// The housing transfer path, if any.
    pub housing: Option<HousingPath>,
    /// Measurement noise, if any.
    pub noise: Option<Noise>,
    /// Whether the run writes `indicators.json`.
    pub indicators: bool,
    /// The driving body's speed fluctuation (it also goes into the case's
    /// [`crate::drivetrain::Reference`], which the run follows).
    pub speed_fluctuation: Option<crate::drivetrain::Fluctuation>,
}

/// One housing mode, discretised exactly for a force that is a cubic in time over each sample
/// interval (the Hermite cubic through the force and its rate at both samples).
///
/// The augmented state `w = (x, ẋ, u, u̇, ü, u⃛)` with `u = g·F` and a constant `u⃛` over the
/// interval obeys `ẇ = M·w`, so `w(t + Δ) = exp(M·Δ)·w(t)`; its first two rows give the mode's
/// state at the next sample.
#[derive(Debug, Clone)]
pub struct DiscreteMode {
    phi: Matrix6<f64>,
    omega2: f64,
    two_zeta_omega: f64,
    gain: f64,
    /// (x, ẋ): modal displacement [m·(N/kg)/(N/kg)… per unit modal mass] and its rate.
    state: (f64, f64),
}

impl DiscreteMode {
    /// `mode` stepped by `dt` [s].
    pub fn new(mode: &HousingMode, dt: f64) -> Self {
        let w = TAU * mode.frequency;
        let c = 2.0 * mode.damping_ratio * w;
        let mut m = Matrix6::zeros();
        m[(0, 1)] = 1.0;
        m[(1, 0)] = -w * w;
        m[(1, 1)] = -c;
        m[(1, 2)] = 1.0;
        m[(2, 3)] = 1.0;
        m[(3, 4)] = 1.0;
        m[(4, 5)] = 1.0;
        Self {
            phi: (m * dt).exp(),
            omega2: w * w,
            two_zeta_omega: c,
            gain: mode.gain,
            state: (0.0, 0.0),
        }
    }

    /// Starts at rest in static equilibrium under force `force` [N]: x = g·F/ω², ẋ = 0
    /// (acceleration 0).
    pub fn start(&mut self, force: f64) {
        self.state = (self.gain * force / self.omega2, 0.0);
    }

    /// Steps over one interval `dt` [s] in which the force is the Hermite cubic from `from` to
    /// `to`, each (F [N], Ḟ [N/s]); returns the acceleration ẍ at the new sample [m/s²].
    pub fn step(&mut self, from: (f64, f64), to: (f64, f64), dt: f64) -> f64 {
        let g = self.gain;
        let (u0, v0, u1, v1) = (g * from.0, g * from.1, g * to.0, g * to.1);
        let slope = (u1 - u0) / dt;
        let c2 = (3.0 * slope - 2.0 * v0 - v1) / dt;
        let c3 = (v0 + v1 - 2.0 * slope) / (dt * dt);
        let (x, v) = self.state;
        let w = self.phi * Vector6::new(x, v, u0, v0, 2.0 * c2, 6.0 * c3);
        self.state = (w[0], w[1]);
        u1 - self.two_zeta_omega * w[1] - self.omega2 * w[0]
    }
}

/// The housing path's filter: its modes and the last force.
#[derive(Debug, Clone)]
pub struct HousingFilter {
    modes: Vec<DiscreteMode>,
    dt: f64,
    last: Option<(f64, f64)>,
}

impl HousingFilter {
    /// The filter of `modes` for samples `dt` [s] apart.
    pub fn new(modes: &[HousingMode], dt: f64) -> Self {
        Self {
            modes: modes.iter().map(|m| DiscreteMode::new(m, dt)).collect(),
            dt,
            last: None,
        }
    }

    /// The housing acceleration [m/s²] at the next sample, whose force is `force` [N] changing
    /// at `rate` [N/s]. The first sample starts every mode in static equilibrium (output 0).
    pub fn next(&mut self, force: f64, rate: f64) -> f64 {
        let Some(last) = self.last.replace((force, rate)) else {
            self.modes.iter_mut().for_each(|m| m.start(force));
            return 0.0;
        };
        let dt = self.dt;
        (self.modes.iter_mut())
            .map(|m| m.step(last, (force, rate), dt))
            .sum()
    }
}

/// Seeded white Gaussian noise, one independent stream per channel.
#[derive(Debug, Clone)]
pub struct NoiseSource {
    rms: f64,
    streams: Vec<ChaCha8Rng>,
}

impl NoiseSource {
    /// `channels` streams of noise `noise`.
    pub fn new(noise: &Noise, channels: usize) -> Self {
        let streams = (0..channels)
            .map(|c| {
                let mut rng = ChaCha8Rng::seed_from_u64(noise.seed);
                rng.set_stream(c as u64);
                rng
            })
            .collect();
        Self {
            rms: noise.rms,
            streams,
        }
    }

    /// The next noise value of channel `c` [m/s²].
    pub fn next(&mut self, c: usize) -> f64 {
        let z: f64 = StandardNormal.sample(&mut self.streams[c]);
        self.rms * z
    }
}

/// The housing column of a row: where it is, what drives it, its filter.
#[derive(Debug, Clone)]
struct HousingColumn {
    column: usize,
    body: usize,
    direction: (f64, f64),
    filter: HousingFilter,
    /// The state's rate at the current sample (scratch, n_states long).
    rate: Vec<f64>,
}

/// Completes rows in sample order: the housing column, then the noise.
#[derive(Debug, Clone, Default)]
pub struct SignalChain {
    housing: Option<HousingColumn>,
    noisy: Vec<usize>,
    noise: Option<NoiseSource>,
}

impl SignalChain {
    /// The chain of the columns `columns` of a run of `sim` (nothing to do unless the case has
    /// a housing path or noise).
    pub fn of(sim: &Simulation, columns: &Columns) -> Self {
        let settings = &sim.settings.signal;
        let dt = sim.grid(0.0).interval;
        let position = |q: Quantity| columns.0.iter().position(|c| c.quantity == q);
        let housing = settings.housing.as_ref().and_then(|h| {
            Some(HousingColumn {
                column: position(Quantity::Housing)?,
                body: h.body,
                direction: (h.direction.cos(), h.direction.sin()),
                filter: HousingFilter::new(&h.modes, dt),
                rate: vec![0.0; sim.assembly.n_states],
            })
        });
        let noisy: Vec<usize> = match settings.noise {
            Some(_) => (columns.0.iter().enumerate())
                .filter(|(_, c)| is_acceleration(c.quantity))
                .map(|(i, _)| i)
                .collect(),
            None => Vec::new(),
        };
        let noise = settings.noise.map(|n| NoiseSource::new(&n, noisy.len()));
        Self {
            housing,
            noisy,
            noise,
        }
    }

    /// True when the chain changes nothing.
    pub fn is_empty(&self) -> bool {
        self.housing.is_none() && self.noise.is_none()
    }

    /// Completes `row`, the values of the columns of sample `s` (the next in order).
    #[inline]
    pub fn apply(&mut self, a: &Assembly, s: &SampleRef<'_>, row: &mut [f64]) {
        if let Some(h) = &mut self.housing {
            let (c, d) = h.direction;
            let (fx, fy) = a.bearing_force(h.body, s.state);
            // The bearing force is linear in the state: its rate is the force of the state's rate.
            a.state_rate_into(s.t, s.state, &mut h.rate);
            let (rx, ry) = a.bearing_force(h.body, &h.rate);
            row[h.column] = h.filter.next(fx * c + fy * d, rx * c + ry * d);
        }
        if let Some(noise) = &mut self.noise {
            for (c, &i) in self.noisy.iter().enumerate() {
                row[i] += noise.next(c);
            }
        }
    }
}

/// Whether the column is an acceleration channel (the noisy ones).
fn is_acceleration(q: Quantity) -> bool {
    matches!(
        q,
        Quantity::AccelX(_) | Quantity::AccelY(_) | Quantity::Housing
    )
}

/// Cells that store a row's values as f64 (integer codes exactly).
struct Row<'b>(&'b mut Vec<f64>);

impl Cells for Row<'_> {
    fn num(&mut self, x: f64) {
        self.0.push(x);
    }
    fn int(&mut self, i: i64) {
        self.0.push(i as f64);
    }
}

/// Every column of the record `rec` of a run of `sim`, one vector a column, through a fresh
/// [`SignalChain`]: the values the run's time series holds, bit for bit.
pub fn record_columns(sim: &Simulation, rec: &Recorder, columns: &Columns) -> Vec<Vec<f64>> {
    let a = &sim.assembly;
    let mut chain = SignalChain::of(sim, columns);
    let mut out: Vec<Vec<f64>> = columns
        .0
        .iter()
        .map(|_| Vec::with_capacity(rec.len()))
        .collect();
    let mut row = Vec::with_capacity(columns.0.len());
    for s in rec.samples() {
        row.clear();
        columns.row(a, &s, &mut Row(&mut row));
        chain.apply(a, &s, &mut row);
        for (o, v) in out.iter_mut().zip(&row) {
            o.push(*v);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steady-state amplitude and phase of the filter's response to F = sin(2πft), fitted by
    /// least squares over the last `periods` whole forcing periods.
    fn response(modes: &[HousingMode], f: f64, fs: f64, periods: usize) -> (f64, f64) {
        let dt = 1.0 / fs;
        let mut filter = HousingFilter::new(modes, dt);
        let per = (fs / f).round() as usize;
        let total = per * (periods + 400);
        let ys: Vec<f64> = (0..total)
            .map(|k| {
                let phase = TAU * f * k as f64 * dt;
                filter.next(phase.sin(), TAU * f * phase.cos())
            })
            .collect();
        let (mut s, mut c) = (0.0, 0.0);
        let n = per * periods;
        for k in total - n..total {
            let phase = TAU * f * k as f64 * dt;
            s += ys[k] * phase.sin();
            c += ys[k] * phase.cos();
        }
        (2.0 * s / n as f64, 2.0 * c / n as f64)
    }

    /// One mode driven by a sine sampled 20 times a period (a mesh line at 20 kHz is sampled
    /// 17 times): the filter's steady state is the closed-form FRF −Ω²g/(ω² − Ω² + 2jζωΩ)
    /// (real part ↔ sin, imaginary ↔ cos), below, at and above resonance. The Hermite cubic is
    /// off the sine by at most e = (2π/20)⁴/384 = 2.5e-5 (of a unit force); that error's content
    /// lies far above the mode, where the receptance is g, and aliases back onto the sampled
    /// line: tolerance 1e-4·|H| + 2·g·e (5.7e-5 (m/s²)/N at 500 Hz, where |H| = 0.033).
    #[test]
    fn a_mode_driven_by_a_sine_gives_the_closed_form_frf() {
        let mode = HousingMode {
            frequency: 2000.0,
            damping_ratio: 0.05,
            gain: 0.5,
        };
        for f in [500.0, 2000.0, 5000.0] {
            let (s, c) = response(&[mode], f, 20.0 * f, 50);
            let (re, im) = mode.receptance(f);
            let tol = 1e-4 * re.hypot(im) + 2.0 * mode.gain * (TAU / 20.0).powi(4) / 384.0;
            assert!(
                (s - re).abs() < tol && (c - im).abs() < tol,
                "f = {f}: sin {s:e} cos {c:e} vs re {re:e} im {im:e}"
            );
        }
        // At resonance H = +j·g/(2ζ) = 5j (m/s²)/N: a sine force, a +cosine acceleration.
        let (re, im) = mode.receptance(2000.0);
        assert!(re.abs() < 1e-12 && (im - 5.0).abs() < 1e-12, "{re} {im}");
    }

    /// Two modes superpose: the path's response is the sum of the two FRFs.
    #[test]
    fn modes_superpose() {
        let a = HousingMode {
            frequency: 1500.0,
            damping_ratio: 0.03,
            gain: 1.0,
        };
        let b = HousingMode {
            frequency: 4000.0,
            damping_ratio: 0.08,
            gain: -0.3,
        };
        let f = 2500.0;
        let (s, c) = response(&[a, b], f, 16.0 * f, 50);
        let (ra, ia) = a.receptance(f);
        let (rb, ib) = b.receptance(f);
        let mag = (ra + rb).hypot(ia + ib);
        assert!((s - ra - rb).abs() < 1e-3 * mag, "{s} vs {}", ra + rb);
        assert!((c - ia - ib).abs() < 1e-3 * mag, "{c} vs {}", ia + ib);
    }

    /// A constant force gives no acceleration at all (the modes start in equilibrium), and a
    /// force ramp F = F'·t (a cubic, so the hold is exact) gives the exact solution of an
    /// (almost) undamped mode started at rest: x = g·F'·(t − sin(ωt)/ω)/ω², ẍ = g·F'·sin(ωt)/ω,
    /// to 1e-9 of its amplitude over 20 periods.
    #[test]
    fn the_hold_is_exact_for_a_linear_force() {
        let mode = HousingMode {
            frequency: 1000.0,
            damping_ratio: 1e-12,
            gain: 2.0,
        };
        let dt = 1e-5;
        let mut constant = HousingFilter::new(&[mode], dt);
        for _ in 0..100 {
            assert!(constant.next(3.0, 0.0).abs() < 1e-9);
        }
        let mut ramp = HousingFilter::new(&[mode], dt);
        let rate = 1e4;
        let w = TAU * mode.frequency;
        assert_eq!(ramp.next(0.0, rate), 0.0);
        for k in 1..2000 {
            let t = k as f64 * dt;
            let y = ramp.next(rate * t, rate);
            let exact = mode.gain * rate * (w * t).sin() / w;
            assert!(
                (y - exact).abs() < 1e-9 * mode.gain * rate / w,
                "{k}: {y} vs {exact}"
            );
        }
    }

    /// The same seed gives the same noise; another seed, another; the channels' streams differ.
    #[test]
    fn noise_is_reproducible_from_its_seed() {
        let draw = |seed, c| {
            let mut n = NoiseSource::new(&Noise { rms: 1.0, seed }, 2);
            (0..64).map(|_| n.next(c)).collect::<Vec<_>>()
        };
        assert_eq!(draw(7, 0), draw(7, 0));
        assert_ne!(draw(7, 0), draw(8, 0));
        assert_ne!(draw(7, 0), draw(7, 1));
    }
}
