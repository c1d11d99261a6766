//! Period of a steady response from its Poincaré section.
//!
//! The section samples the state (δ, δ̇) once per forcing period T (e.g. every mesh period, or
//! every revolution of the eccentric gear). A period-n response (nT) returns to the same point
//! every n samples; a quasi-periodic or chaotic one never does.
//!
//! # When two section points are "the same"
//! A computed response repeats only up to the integrator's error and the residue of the decayed
//! transient, so points n apart match if, for each coordinate j (δ [m], δ̇ [m/s]),
//!
//! `|p[k+n][j] − p[k][j]| ≤ floor_j + rel · scale_j`,
//!
//! * `floor_j`, the **noise floor**, is what the integration cannot resolve. The caller derives
//!   it from the integration tolerance (see `sweep::steady`: a few × (atol + rtol·max|δ|) for δ,
//!   the same scaled by the mesh circular frequency for δ̇), so a linear, periodically forced
//!   response whose points scatter at the solver's own noise is periodic, however small its
//!   spread;
//! * `rel · scale_j`, the **relative part**, allows the residue of a transient that has decayed
//!   to a small fraction of the size of the motion: `scale_j` is the peak-to-peak of coordinate
//!   j over the whole kept window (or, where only the section is known, the spread max − min of
//!   the section points). The static offset of δ does not count: a 1T response with a residue of
//!   1e-3 of its own vibration is 1T, whatever the load.
//!
//! Neither part hides a genuine n-cycle: its points differ by a share of the motion far above
//! `rel` (1e-3 by default) and by far more than the solver's noise.

use super::AnalysisError;
use serde::Serialize;

/// Periodicity of a Poincaré sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Periodicity {
    /// The sequence repeats every `period` samples (the response has period `period`·T).
    Periodic {
        /// Smallest repeat, in forcing periods.
        period: usize,
    },
    /// No repeat up to the largest period asked for; every such period was tested.
    QuasiPeriodicOrChaotic,
    /// No repeat among the periods the sequence is long enough to test (each cycle twice),
    /// which are fewer than those asked for: a longer period is possible.
    Undetermined {
        /// Largest period tested, in forcing periods.
        tested_up_to: usize,
    },
}

impl Periodicity {
    /// `"1T"`, `"2T"`, … for periodic responses (in forcing periods), `"aperiodic"`, or
    /// `"no period up to 46T"`.
    pub fn label(&self) -> String {
        match self {
            Periodicity::Periodic { period } => format!("{period}T"),
            Periodicity::QuasiPeriodicOrChaotic => "aperiodic".to_string(),
            Periodicity::Undetermined { tested_up_to } => {
                format!("no period up to {tested_up_to}T")
            }
        }
    }
}

/// When two section points match; see the [module docs](self).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PeriodTolerance {
    /// Noise floor of δ [m].
    pub floor_dte_m: f64,
    /// Noise floor of δ̇ [m/s].
    pub floor_dte_rate_m_per_s: f64,
    /// Relative part [-], × the scales below.
    pub rel: f64,
    /// Size of the motion of δ the relative part refers to [m].
    pub scale_dte_m: f64,
    /// Size of the motion of δ̇ the relative part refers to [m/s].
    pub scale_dte_rate_m_per_s: f64,
}

impl PeriodTolerance {
    /// A noise floor `floor` (δ [m], δ̇ [m/s]) and a relative part on the spread of `points`.
    pub fn for_points(points: &[[f64; 2]], floor: [f64; 2], rel: f64) -> Self {
        let spread = |j: usize| {
            let (lo, hi) = points
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p[j]), hi.max(p[j]))
                });
            (hi - lo).max(0.0)
        };
        Self {
            floor_dte_m: floor[0],
            floor_dte_rate_m_per_s: floor[1],
            rel,
            scale_dte_m: spread(0),
            scale_dte_rate_m_per_s: spread(1),
        }
    }

    /// The largest difference accepted, per coordinate.
    pub fn limits(&self) -> [f64; 2] {
        [
            self.floor_dte_m + self.rel * self.scale_dte_m,
            self.floor_dte_rate_m_per_s + self.rel * self.scale_dte_rate_m_per_s,
        ]
    }

    fn check(&self) -> Result<(), AnalysisError> {
        let bad = |name, value| AnalysisError::InvalidParameter {
            name,
            value,
            allowed: "a finite number ≥ 0",
        };
        for (name, v) in [
            ("rel_tol", self.rel),
            ("floor_dte_m", self.floor_dte_m),
            ("floor_dte_rate_m_per_s", self.floor_dte_rate_m_per_s),
            ("scale_dte_m", self.scale_dte_m),
            ("scale_dte_rate_m_per_s", self.scale_dte_rate_m_per_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(name, v));
            }
        }
        Ok(())
    }
}

/// Smallest n ≤ `max_period` with every pair of points n apart matching under `tol` (see the
/// [module docs](self)); `points` are successive Poincaré samples (δ [m], δ̇ [m/s]).
///
/// Period n is tested only if the sequence holds each cycle point twice (`points.len() ≥ 2n`).
/// Without a repeat the result is [`Periodicity::QuasiPeriodicOrChaotic`] if every n ≤
/// `max_period` was testable, else [`Periodicity::Undetermined`].
///
/// # Errors
/// [`AnalysisError::TooShort`] for fewer than 2 points, [`AnalysisError::NonFinite`] for a NaN or
/// infinite coordinate, [`AnalysisError::InvalidParameter`] for `max_period == 0` or a
/// tolerance that is not finite and ≥ 0.
pub fn find_period(
    points: &[[f64; 2]],
    max_period: usize,
    tol: &PeriodTolerance,
) -> Result<Periodicity, AnalysisError> {
    check_points(points)?;
    if max_period == 0 {
        return Err(AnalysisError::InvalidParameter {
            name: "max_period",
            value: 0.0,
            allowed: "an integer ≥ 1",
        });
    }
    tol.check()?;
    let limit = tol.limits();
    let largest_testable = max_period.min(points.len() / 2);
    let repeats = |n: usize| {
        points
            .iter()
            .zip(&points[n..])
            .all(|(a, b)| (b[0] - a[0]).abs() <= limit[0] && (b[1] - a[1]).abs() <= limit[1])
    };
    Ok(match (1..=largest_testable).find(|&n| repeats(n)) {
        Some(period) => Periodicity::Periodic { period },
        None if largest_testable == max_period => Periodicity::QuasiPeriodicOrChaotic,
        None => Periodicity::Undetermined {
            tested_up_to: largest_testable,
        },
    })
}

/// [`find_period`] with a purely relative tolerance: `rel_tol` × the spread of the points plus
/// `rel_tol` × their largest magnitude, which stands in for a noise floor (a fixed point with
/// round-off scatter is period 1). For sequences whose noise level is not known (synthetic
/// maps, tests).
pub fn classify_periodicity(
    points: &[[f64; 2]],
    max_period: usize,
    rel_tol: f64,
) -> Result<Periodicity, AnalysisError> {
    check_points(points)?;
    let mag = |j: usize| rel_tol * points.iter().fold(0.0_f64, |m, p| m.max(p[j].abs()));
    let tol = PeriodTolerance::for_points(points, [mag(0), mag(1)], rel_tol);
    find_period(points, max_period, &tol)
}

fn check_points(points: &[[f64; 2]]) -> Result<(), AnalysisError> {
    if points.len() < 2 {
        return Err(AnalysisError::TooShort {
            what: "Poincaré points",
            len: points.len(),
            min: 2,
        });
    }
    if let Some(index) = points
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        let value = if points[index][0].is_finite() {
            points[index][1]
        } else {
            points[index][0]
        };
        return Err(AnalysisError::NonFinite {
            what: "Poincaré points",
            index,
            value,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic scatter in [−amp, amp] (a simple LCG), standing in for integrator round-off.
    fn scatter(seed: &mut u64, amp: f64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        amp * (2.0 * ((*seed >> 11) as f64 / (1u64 << 53) as f64) - 1.0)
    }

    fn cycle(points: &[[f64; 2]], len: usize, noise: f64) -> Vec<[f64; 2]> {
        let mut seed = 7;
        (0..len)
            .map(|k| {
                let p = points[k % points.len()];
                [
                    p[0] + scatter(&mut seed, noise * p[0].abs()),
                    p[1] + scatter(&mut seed, noise * p[1].abs()),
                ]
            })
            .collect()
    }

    #[test]
    fn fixed_point_with_round_off_is_period_one() {
        let pts = cycle(&[[1.2e-5, 3.4e-3]], 200, 1e-12);
        let p = classify_periodicity(&pts, 16, 1e-6).unwrap();
        assert_eq!(p, Periodicity::Periodic { period: 1 });
        assert_eq!(p.label(), "1T");
        // Exactly constant, even at zero.
        let zero = vec![[0.0, 0.0]; 10];
        assert_eq!(classify_periodicity(&zero, 4, 1e-6).unwrap().label(), "1T");
    }

    #[test]
    fn two_and_three_cycles_are_found_at_their_smallest_period() {
        let two = cycle(&[[1.0e-5, 2.0e-3], [1.1e-5, -1.5e-3]], 200, 1e-12);
        assert_eq!(
            classify_periodicity(&two, 16, 1e-6).unwrap(),
            Periodicity::Periodic { period: 2 }
        );
        let three = cycle(
            &[[1.0e-5, 2.0e-3], [1.3e-5, -1.0e-3], [0.7e-5, 0.5e-3]],
            300,
            1e-12,
        );
        let p = classify_periodicity(&three, 16, 1e-6).unwrap();
        assert_eq!(p, Periodicity::Periodic { period: 3 });
        assert_eq!(p.label(), "3T");
        // Not testable if the longest allowed period is shorter.
        assert_eq!(
            classify_periodicity(&three, 2, 1e-6).unwrap(),
            Periodicity::QuasiPeriodicOrChaotic
        );
    }

    #[test]
    fn irrational_rotation_is_aperiodic() {
        let alpha = 0.5 * (5f64.sqrt() - 1.0);
        let pts: Vec<[f64; 2]> = (0..500)
            .map(|k| {
                let a = 2.0 * std::f64::consts::PI * alpha * k as f64;
                [2e-5 + 1e-6 * a.cos(), 1e-3 * a.sin()]
            })
            .collect();
        let p = classify_periodicity(&pts, 32, 1e-3).unwrap();
        assert_eq!(p, Periodicity::QuasiPeriodicOrChaotic);
        assert_eq!(p.label(), "aperiodic");
    }

    #[test]
    fn logistic_map_chaos_is_aperiodic_and_its_two_cycle_is_not() {
        let orbit = |r: f64| -> Vec<[f64; 2]> {
            let mut x = 0.3;
            for _ in 0..2000 {
                x = r * x * (1.0 - x);
            }
            (0..400)
                .map(|_| {
                    let y = r * x * (1.0 - x);
                    let p = [x, y];
                    x = y;
                    p
                })
                .collect()
        };
        assert_eq!(
            classify_periodicity(&orbit(4.0), 32, 1e-4).unwrap(),
            Periodicity::QuasiPeriodicOrChaotic
        );
        assert_eq!(
            classify_periodicity(&orbit(3.2), 32, 1e-6).unwrap(),
            Periodicity::Periodic { period: 2 }
        );
        assert_eq!(
            classify_periodicity(&orbit(3.5), 32, 1e-6).unwrap(),
            Periodicity::Periodic { period: 4 }
        );
    }

    #[test]
    fn a_noise_floor_makes_scatter_periodic_and_a_short_sequence_undetermined() {
        // Scatter of 1e-8 relative (6e-13 m, 2e-14 m/s) about a fixed point: the spread is the
        // scatter itself, so a purely relative tolerance on the spread never accepts it …
        let pts = cycle(&[[6e-5, 2e-6]], 40, 1e-8);
        let rel = PeriodTolerance::for_points(&pts, [0.0; 2], 1e-3);
        assert_eq!(
            find_period(&pts, 8, &rel).unwrap(),
            Periodicity::QuasiPeriodicOrChaotic
        );
        // … a noise floor above the scatter does.
        let tol = PeriodTolerance::for_points(&pts, [1e-11, 1e-7], 1e-3);
        assert_eq!(
            find_period(&pts, 8, &tol).unwrap(),
            Periodicity::Periodic { period: 1 }
        );
        // A 23-cycle in a 30-point sequence cannot be tested: undetermined, not aperiodic.
        let ring: Vec<[f64; 2]> = (0..23)
            .map(|k| [1e-5 * (k as f64).sin(), 1e-3 * (k as f64).cos()])
            .collect();
        let p = find_period(&cycle(&ring, 30, 0.0), 23, &tol).unwrap();
        assert_eq!(p, Periodicity::Undetermined { tested_up_to: 15 });
        assert_eq!(p.label(), "no period up to 15T");
        assert_eq!(
            find_period(&cycle(&ring, 46, 0.0), 23, &tol).unwrap(),
            Periodicity::Periodic { period: 23 }
        );
    }

    #[test]
    fn short_or_bad_input_is_an_error() {
        assert!(matches!(
            classify_periodicity(&[], 4, 1e-6),
            Err(AnalysisError::TooShort { .. })
        ));
        assert!(classify_periodicity(&[[0.0, 0.0]], 4, 1e-6).is_err());
        assert!(matches!(
            classify_periodicity(&[[0.0, 0.0], [f64::NAN, 0.0]], 4, 1e-6),
            Err(AnalysisError::NonFinite { index: 1, .. })
        ));
        assert!(classify_periodicity(&[[0.0, 0.0]; 4], 0, 1e-6).is_err());
        assert!(classify_periodicity(&[[0.0, 0.0]; 4], 2, -1.0).is_err());
    }

    #[test]
    fn periodicity_serialises_with_its_period() {
        let j = serde_json::to_string(&Periodicity::Periodic { period: 2 }).unwrap();
        assert_eq!(j, r#"{"kind":"periodic","period":2}"#);
    }
}
