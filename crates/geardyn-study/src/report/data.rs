//! The CSV files behind the figures (SI units).

use super::fam_name;
use crate::paper::{FamilyResult, StudyResult};
use std::io::{self, Write};

pub(super) fn csv_levels(w: &mut dyn Write, fam: &FamilyResult) -> io::Result<()> {
    write!(w, "t_s")?;
    for r in &fam.levels {
        write!(
            w,
            ",dte_rho{}_{}mm_m",
            fam.family.index(),
            crate::paper::fmt_g(r.spec.eccentricity * 1e3)
        )?;
    }
    writeln!(w)?;
    for k in 0..fam.levels[0].t.len() {
        write!(w, "{:.9e}", fam.levels[0].t[k])?;
        for r in &fam.levels {
            write!(w, ",{:.12e}", r.dte[k])?;
        }
        writeln!(w)?;
    }
    Ok(())
}

pub(super) fn csv_phases(w: &mut dyn Write, fam: &FamilyResult) -> io::Result<()> {
    writeln!(
        w,
        "beta_deg,rho_m,dte_max_m,dte_min_m,dte_mean_m,dte_p2p_m,dte_rms_m"
    )?;
    for r in &fam.phases {
        let s = r.stats;
        writeln!(
            w,
            "{},{},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e}",
            r.spec.phase_deg, r.spec.eccentricity, s.max, s.min, s.mean, s.p2p, s.rms
        )?;
    }
    Ok(())
}

pub(super) fn csv_spectrum(w: &mut dyn Write, s: &StudyResult) -> io::Result<()> {
    writeln!(w, "family,rho_m,frequency_hz,amplitude_m")?;
    for fam in &s.families {
        for (sp, r) in fam
            .spectra
            .iter()
            .zip([0.0, fam.levels.last().unwrap().spec.eccentricity])
        {
            for (f, a) in sp.frequency.iter().zip(&sp.amplitude) {
                writeln!(w, "{},{},{:.6},{:.6e}", fam_name(fam.family), r, f, a)?;
            }
        }
    }
    Ok(())
}

pub(super) fn csv_eccentric(w: &mut dyn Write, s: &StudyResult) -> io::Result<()> {
    write!(w, "family,t_s")?;
    let levels = &s.families[0].levels;
    for r in &levels[1..] {
        write!(
            w,
            ",e_rho_{}mm_m",
            crate::paper::fmt_g(r.spec.eccentricity * 1e3)
        )?;
    }
    writeln!(w)?;
    for fam in &s.families {
        let zero = &fam.levels[0];
        for k in 0..zero.t.len() {
            write!(w, "{},{:.9e}", fam_name(fam.family), zero.t[k])?;
            for r in &fam.levels[1..] {
                write!(w, ",{:.6e}", r.dte[k] - zero.dte[k])?;
            }
            writeln!(w)?;
        }
    }
    Ok(())
}

pub(super) fn csv_scaling(w: &mut dyn Write, s: &StudyResult) -> io::Result<()> {
    writeln!(w, "family,rho_m,amplitude_m,p2p_m,rms_m,rotation_line_m")?;
    for fam in &s.families {
        for p in &fam.fit_parts {
            writeln!(
                w,
                "{},{},{:.6e},{:.6e},{:.6e},{:.6e}",
                fam_name(fam.family),
                p.eccentricity,
                p.amplitude,
                p.stats.p2p,
                p.stats.rms,
                p.rotation_line
            )?;
        }
    }
    Ok(())
}
