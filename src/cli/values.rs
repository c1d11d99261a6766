//! Parsers of the flags whose values are the core's enums: the domain types carry no command-line
//! derive, so their names and help texts come from the types themselves.

use crate::output::stream::Format;
use crate::study::paper::WindowPolicy;
use crate::sweep::steady::Section;
use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};

/// `--section mesh|pinion|gear`.
pub(crate) fn section() -> impl TypedValueParser<Value = Section> {
    let names = Section::ALL.map(|s| PossibleValue::new(s.name()).help(s.help()));
    PossibleValuesParser::new(names).map(|n| {
        Section::ALL
            .into_iter()
            .find(|s| s.name() == n)
            .expect("clap checked the name")
    })
}

/// `--format csv|npy`.
pub(crate) fn format() -> impl TypedValueParser<Value = Format> {
    let names = Format::ALL.map(|f| PossibleValue::new(f.name()));
    PossibleValuesParser::new(names).map(|n| {
        Format::ALL
            .into_iter()
            .find(|f| f.name() == n)
            .expect("clap checked the name")
    })
}

/// `--window whole-revolutions|as-given`.
pub(crate) fn window() -> impl TypedValueParser<Value = WindowPolicy> {
    let names = WindowPolicy::ALL.map(|w| PossibleValue::new(w.name()).help(w.help()));
    PossibleValuesParser::new(names).map(|n| {
        WindowPolicy::ALL
            .into_iter()
            .find(|w| w.name() == n)
            .expect("clap checked the name")
    })
}
