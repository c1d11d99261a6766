//! Errors of the case-file layer. Every variant about a value names the full key
//! (`mesh.damping_ratio`), the value given (as TOML) and what is allowed.

use thiserror::Error;

/// Why a case file (or a `--set` assignment) cannot be used.
#[derive(Debug, Error)]
pub enum CaseError {
    /// The case file cannot be read from disk.
    #[error("cannot read case file {path}: {error}")]
    Read {
        /// Path as given.
        path: String,
        /// The operating system's reason.
        #[source]
        error: std::io::Error,
    },
    /// The text is not valid TOML.
    #[error("{source_name} is not valid TOML: {message}")]
    Syntax {
        /// File name (or other source name) of the text.
        source_name: String,
        /// The TOML parser's message, with line and column.
        message: String,
    },
    /// A top-level name that is not a known section.
    #[error("unknown section [{section}]; allowed sections: {allowed}")]
    UnknownSection {
        /// The section name given.
        section: String,
        /// The allowed section names.
        allowed: String,
    },
    /// A key that its section does not have.
    #[error("unknown key {key}; allowed keys in [{section}]: {allowed}")]
    UnknownKey {
        /// Full key as given, `section.key`.
        key: String,
        /// The section.
        section: String,
        /// The allowed keys of the section.
        allowed: String,
    },
    /// A key that is not of the form `section.key`.
    #[error("{key:?} is not a case-file key: {reason}; keys are written section.key, e.g. mesh.damping_ratio")]
    BadKey {
        /// The key as given.
        key: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A `--set` argument that is not of the form `section.key=value`.
    #[error("--set {assignment:?} is not an assignment: {reason}; the form is section.key=value, e.g. --set mesh.damping_ratio=0.05")]
    BadAssignment {
        /// The assignment as given.
        assignment: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A value of the wrong TOML type (a string where a number belongs, a float for `teeth`).
    #[error("{key} = {value} has the wrong type: expected {expected}, found {found}")]
    WrongType {
        /// Full key.
        key: String,
        /// The value given, as TOML.
        value: String,
        /// What the key takes.
        expected: String,
        /// TOML type of the value given.
        found: &'static str,
    },
    /// A value of the right type outside its allowed range (or not finite, or inconsistent with
    /// another key).
    #[error("{key} = {value} is not allowed: {rule}")]
    NotAllowed {
        /// Full key.
        key: String,
        /// The value given, as TOML.
        value: String,
        /// What is allowed.
        rule: String,
    },
    /// The tooth geometry of the energy model is impossible (undercut, pointed tooth, bore
    /// reaching the root circle, interference, contact ratio outside 1–2); the message names
    /// the key, the value and the limit.
    #[error("{context}{error}")]
    Tooth {
        /// The key to change, e.g. `pinion.profile_shift`.
        key: String,
        /// Where, for a drivetrain's mesh ("in meshes.m1 (…): "; empty for the pair).
        context: String,
        /// What the potential-energy model found.
        #[source]
        error: crate::mesh::EnergyError,
    },
    /// Sections of both formats in one case.
    #[error("the case mixes pair-format sections ({pair}) with drivetrain-format sections ({drivetrain}); write it in one format")]
    MixedFormats {
        /// The pair-format sections given.
        pair: String,
        /// The drivetrain-format sections given.
        drivetrain: String,
    },
    /// A key of the other format (`--set pinion.teeth=20` on a drivetrain-format case).
    #[error("{key} is a {key_format} key, and this case is in the {case_format}; use the keys of its format")]
    WrongFormat {
        /// Full key as given.
        key: String,
        /// The format the key belongs to ("pair-format").
        key_format: &'static str,
        /// The case's format ("drivetrain format ([gears.NAME], …)").
        case_format: &'static str,
    },
    /// A key that addresses an element the case does not have (`--set gears.nope.mass=1`).
    #[error("{key} addresses [{kind}.{name}], which this case does not have; its {kind} are: {existing}")]
    UnknownElement {
        /// Full key as given.
        key: String,
        /// Element table (`gears`).
        kind: String,
        /// Element name given.
        name: String,
        /// The elements of that kind that exist.
        existing: String,
    },
    /// The elements do not make a drivetrain that can turn (contradictory senses, a body not
    /// connected, no operating point, too large); the message names the element or key.
    #[error("{message}")]
    Drivetrain {
        /// The element or key to change (`meshes.m3`, `motors.m.breakdown_torque`).
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A command that needs the single pair of a pair-format case got a drivetrain.
    #[error("{command} needs a pair-format case ([pinion], [gear], [geometry], …); case {case:?} is in the drivetrain format")]
    NeedsPair {
        /// The command (`geardyn paper`).
        command: String,
        /// The case name.
        case: String,
    },
    /// A required key is absent.
    #[error("{key} is missing; it is required: {expected}")]
    Missing {
        /// Full key.
        key: String,
        /// What must be given.
        expected: String,
    },
}

impl CaseError {
    /// The full key the error is about (`mesh.damping_ratio`), when it is about one.
    pub fn key(&self) -> Option<&str> {
        match self {
            CaseError::UnknownKey { key, .. }
            | CaseError::BadKey { key, .. }
            | CaseError::WrongType { key, .. }
            | CaseError::NotAllowed { key, .. }
            | CaseError::Missing { key, .. }
            | CaseError::Tooth { key, .. }
            | CaseError::UnknownElement { key, .. }
            | CaseError::WrongFormat { key, .. }
            | CaseError::Drivetrain { key, .. } => Some(key),
            CaseError::UnknownSection { section, .. } => Some(section),
            _ => None,
        }
    }
}
