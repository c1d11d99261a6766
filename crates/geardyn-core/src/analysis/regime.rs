//! Impact regime of the backlash contact, from a sampled contact-state sequence.
//!
//! Codes (as [`crate::mesh::Contact::code`]): +1 drive flank in contact (δ > b0), 0 separated
//! (|δ| ≤ b0), −1 back flank in contact (δ < −b0). An **impact** is an entry into contact: a
//! transition from 0 into ±1 between consecutive samples, or a direct jump from one flank to the
//! other (the separation between them fell between two samples; counted as an impact on the flank
//! entered). Samples can miss separations shorter than the sample interval; the integrator locates
//! every crossing of |δ| = b0, and [`ContactStatistics::with_located_impacts`] takes its counts.
//!
//! Regimes ([`ImpactRegime`]): `no_contact` when no flank is touched during the whole record
//! (every sample separated, no located impact); otherwise `no_impact` when the teeth never
//! separate, `double_sided` when both flanks are touched, `single_sided` when one is.

use super::{check_positive, AnalysisError};
use serde::Serialize;

/// Impact regime of a gear pair with backlash.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ImpactRegime {
    /// The teeth never separate: contact stays on one flank throughout.
    NoImpact,
    /// The teeth separate and re-strike one flank only (the drive flank under a driving load).
    SingleSided,
    /// Both flanks are struck: the teeth rattle across the whole clearance.
    DoubleSided,
    /// The teeth are separated during the whole record and never touch either flank (free
    /// flight inside the clearance, e.g. an unloaded pair started at rest).
    NoContact,
}

impl ImpactRegime {
    /// Every regime, in the order of the regime maps.
    pub const ALL: [ImpactRegime; 4] = [
        ImpactRegime::NoImpact,
        ImpactRegime::SingleSided,
        ImpactRegime::DoubleSided,
        ImpactRegime::NoContact,
    ];

    /// The name used in CSV files and messages: `no_impact`, `single_sided`, `double_sided`,
    /// `no_contact`.
    pub fn name(self) -> &'static str {
        match self {
            ImpactRegime::NoImpact => "no_impact",
            ImpactRegime::SingleSided => "single_sided",
            ImpactRegime::DoubleSided => "double_sided",
            ImpactRegime::NoContact => "no_contact",
        }
    }
}

/// Contact statistics of a sampled contact-state record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactStatistics {
    /// Impact regime.
    pub regime: ImpactRegime,
    /// Fraction of the samples (of the time) with the teeth separated, code 0 [-].
    pub separated_fraction: f64,
    /// Fraction of the samples (of the time) on the back flank, code −1 [-].
    pub back_contact_fraction: f64,
    /// Number of impacts, `drive_impacts + back_impacts`.
    pub impacts: usize,
    /// Impacts per mesh period [-]: `impacts / (record duration / mesh period)`.
    pub impacts_per_mesh_period: f64,
    /// Impacts on the drive flank.
    pub drive_impacts: usize,
    /// Impacts on the back flank.
    pub back_impacts: usize,
    /// Record duration `len · sample_interval` [s].
    pub duration: f64,
    /// Mesh period T_m [s].
    pub mesh_period: f64,
    /// Whether the drive flank is in contact at some sample or struck at a located crossing.
    #[serde(skip)]
    drive_touched: bool,
    /// Whether the back flank is in contact at some sample or struck at a located crossing.
    #[serde(skip)]
    back_touched: bool,
}

/// Contact statistics of `codes` sampled every `sample_interval` [s], for mesh period
/// `mesh_period` [s]. Each sample stands for one sample interval of time.
///
/// # Errors
/// [`AnalysisError::Empty`] for an empty record, [`AnalysisError::InvalidContactCode`] for a code
/// other than −1, 0, +1, [`AnalysisError::InvalidParameter`] unless `sample_interval` and
/// `mesh_period` are finite and > 0.
pub fn contact_statistics(
    codes: &[i8],
    sample_interval: f64,
    mesh_period: f64,
) -> Result<ContactStatistics, AnalysisError> {
    if codes.is_empty() {
        return Err(AnalysisError::Empty {
            what: "contact state",
        });
    }
    check_positive("sample_interval", sample_interval)?;
    check_positive("mesh_period", mesh_period)?;
    if let Some(index) = codes.iter().position(|c| !(-1..=1).contains(c)) {
        return Err(AnalysisError::InvalidContactCode {
            index,
            code: codes[index],
        });
    }

    let count = |code: i8| codes.iter().filter(|&&c| c == code).count();
    let mut counts = ContactCounts {
        drive: count(1),
        separated: count(0),
        back: count(-1),
        ..ContactCounts::default()
    };
    for w in codes.windows(2) {
        if w[1] != w[0] {
            match w[1] {
                1 => counts.drive_impacts += 1,
                -1 => counts.back_impacts += 1,
                _ => {}
            }
        }
    }
    ContactStatistics::from_counts(counts, codes.len() as f64 * sample_interval, mesh_period)
}

/// Contact-state counts of a record: samples in each state and impacts on each flank (what a
/// streaming analysis accumulates instead of keeping the codes).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ContactCounts {
    /// Samples on the drive flank (code +1).
    pub drive: usize,
    /// Samples with the teeth separated (code 0).
    pub separated: usize,
    /// Samples on the back flank (code −1).
    pub back: usize,
    /// Impacts on the drive flank.
    pub drive_impacts: usize,
    /// Impacts on the back flank.
    pub back_impacts: usize,
}

impl ContactStatistics {
    /// Statistics of a record summarised by `counts`, lasting `duration` [s], for a mesh period
    /// `mesh_period` [s]. A flank counts as touched when a sample lies on it or an impact
    /// strikes it.
    pub fn from_counts(
        counts: ContactCounts,
        duration: f64,
        mesh_period: f64,
    ) -> Result<Self, AnalysisError> {
        let samples = counts.drive + counts.separated + counts.back;
        if samples == 0 {
            return Err(AnalysisError::Empty {
                what: "contact state",
            });
        }
        check_positive("duration", duration)?;
        check_positive("mesh_period", mesh_period)?;
        let n = samples as f64;
        let mut stats = ContactStatistics {
            regime: ImpactRegime::NoImpact,
            separated_fraction: counts.separated as f64 / n,
            back_contact_fraction: counts.back as f64 / n,
            impacts: 0,
            impacts_per_mesh_period: 0.0,
            drive_impacts: counts.drive_impacts,
            back_impacts: counts.back_impacts,
            duration,
            mesh_period,
            drive_touched: counts.drive > 0 || counts.drive_impacts > 0,
            back_touched: counts.back > 0 || counts.back_impacts > 0,
        };
        stats.update(counts.separated > 0);
        Ok(stats)
    }

    /// Recomputes the totals and the regime from the impact counts and touched flanks.
    fn update(&mut self, separated_in_samples: bool) {
        self.impacts = self.drive_impacts + self.back_impacts;
        self.impacts_per_mesh_period = self.impacts as f64 * self.mesh_period / self.duration;
        let separated = separated_in_samples || self.impacts > 0;
        self.regime = if !self.drive_touched && !self.back_touched {
            ImpactRegime::NoContact
        } else if !separated {
            ImpactRegime::NoImpact
        } else if self.drive_touched && self.back_touched {
            ImpactRegime::DoubleSided
        } else {
            ImpactRegime::SingleSided
        };
    }

    /// The same statistics with the impact counts replaced by those the integrator located
    /// exactly (`drive` entries into drive-flank contact, `back` into back-flank contact over the
    /// same record). The regime is re-derived: a located impact means the teeth separated even if
    /// no sample shows it, and a located back impact means the back flank was struck. The time
    /// fractions stay sample-based.
    pub fn with_located_impacts(mut self, drive: usize, back: usize) -> Self {
        self.drive_impacts = drive;
        self.back_impacts = back;
        self.drive_touched |= drive > 0;
        self.back_touched |= back > 0;
        self.update(self.separated_fraction > 0.0);
        self
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn regime_names_match_their_serialised_form() {
        for r in ImpactRegime::ALL {
            assert_eq!(serde_json::to_value(r).unwrap(), r.name());
        }
    }

    use super::*;

    const DT: f64 = 1e-5;
    const TM: f64 = 1e-3; // 100 samples per mesh period

    fn repeat(pattern: &[(i8, usize)], times: usize) -> Vec<i8> {
        let one: Vec<i8> = pattern
            .iter()
            .flat_map(|&(c, n)| std::iter::repeat_n(c, n))
            .collect();
        one.iter()
            .cycle()
            .take(one.len() * times)
            .cloned()
            .collect()
    }

    #[test]
    fn permanent_drive_contact_is_no_impact() {
        let s = contact_statistics(&[1; 1000], DT, TM).unwrap();
        assert_eq!(s.regime, ImpactRegime::NoImpact);
        assert_eq!(
            (s.impacts, s.separated_fraction, s.back_contact_fraction),
            (0, 0.0, 0.0)
        );
        assert_eq!(s.impacts_per_mesh_period, 0.0);
    }

    #[test]
    fn one_separation_per_mesh_period_is_single_sided() {
        // 70 samples on the drive flank, 30 separated, every mesh period, for 10 periods.
        let codes = repeat(&[(1, 70), (0, 30)], 10);
        let s = contact_statistics(&codes, DT, TM).unwrap();
        assert_eq!(s.regime, ImpactRegime::SingleSided);
        assert!((s.separated_fraction - 0.3).abs() < 1e-15);
        assert_eq!(s.back_contact_fraction, 0.0);
        // The record ends separated: 9 re-entries into contact.
        assert_eq!((s.impacts, s.drive_impacts, s.back_impacts), (9, 9, 0));
        assert!((s.impacts_per_mesh_period - 0.9).abs() < 1e-12);
    }

    #[test]
    fn rattling_across_the_clearance_is_double_sided() {
        let codes = repeat(&[(0, 20), (1, 30), (0, 20), (-1, 30)], 5);
        let s = contact_statistics(&codes, DT, TM).unwrap();
        assert_eq!(s.regime, ImpactRegime::DoubleSided);
        assert_eq!((s.drive_impacts, s.back_impacts, s.impacts), (5, 5, 10));
        assert!((s.separated_fraction - 0.4).abs() < 1e-15);
        assert!((s.back_contact_fraction - 0.3).abs() < 1e-15);
        assert!((s.impacts_per_mesh_period - 2.0).abs() < 1e-12);
    }

    #[test]
    fn a_flank_jump_between_samples_is_a_back_impact() {
        let s = contact_statistics(&[1, 1, -1, -1, 1], DT, TM).unwrap();
        assert_eq!(s.regime, ImpactRegime::DoubleSided);
        assert_eq!((s.drive_impacts, s.back_impacts), (1, 1));
    }

    #[test]
    fn located_impacts_reveal_separations_the_samples_missed() {
        let sampled = contact_statistics(&[1; 1000], DT, TM).unwrap();
        let s = sampled.with_located_impacts(4, 0);
        assert_eq!(s.regime, ImpactRegime::SingleSided);
        assert_eq!(s.impacts, 4);
        assert!((s.impacts_per_mesh_period - 0.4).abs() < 1e-12);
        let s = sampled.with_located_impacts(4, 1);
        assert_eq!(s.regime, ImpactRegime::DoubleSided);
        assert_eq!(s.impacts, 5);
        assert_eq!(
            sampled.with_located_impacts(0, 0).regime,
            ImpactRegime::NoImpact
        );
    }

    #[test]
    fn back_flank_or_free_flight_throughout() {
        assert_eq!(
            contact_statistics(&[-1; 10], DT, TM).unwrap().regime,
            ImpactRegime::NoImpact
        );
        let free = contact_statistics(&[0; 10], DT, TM).unwrap();
        assert_eq!(free.regime, ImpactRegime::NoContact);
        assert_eq!((free.separated_fraction, free.impacts), (1.0, 0));
        // A located impact means a flank was touched: no longer free flight.
        assert_eq!(
            free.with_located_impacts(1, 0).regime,
            ImpactRegime::SingleSided
        );
        // Separated at the start, then in contact for good: one impact, single-sided.
        let mut codes = vec![0; 10];
        codes.extend([1; 10]);
        let s = contact_statistics(&codes, DT, TM).unwrap();
        assert_eq!((s.regime, s.impacts), (ImpactRegime::SingleSided, 1));
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(matches!(
            contact_statistics(&[], DT, TM),
            Err(AnalysisError::Empty { .. })
        ));
        assert!(matches!(
            contact_statistics(&[1, 0, 2], DT, TM),
            Err(AnalysisError::InvalidContactCode { index: 2, code: 2 })
        ));
        assert!(contact_statistics(&[1], 0.0, TM).is_err());
        assert!(contact_statistics(&[1], DT, f64::NAN).is_err());
    }

    #[test]
    fn serialises_regime_in_snake_case() {
        let s = contact_statistics(&[1, 0, -1], DT, TM).unwrap();
        let j = serde_json::to_value(s).unwrap();
        assert_eq!(j["regime"], "double_sided");
        assert_eq!(j["impacts"], 1); // 1 → 0 is a separation, 0 → −1 the one impact
    }
}
