//! geardyn-study: studies built from many runs of the engine ([`geardyn_core`]). [`paper`]
//! reproduces the eccentricity study of the seed paper (its Figs. 3–6, plus spectra, the eccentric part of the DTE and a scaling fit) and judges the
//! paper's three claims from the computed numbers; [`report`] draws its figures and writes its
//! CSV files, `report.md` and `report.html`.
#![warn(missing_docs)]
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

pub mod paper;
pub mod report;
