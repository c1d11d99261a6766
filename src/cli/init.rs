//! `geardyn init [--template NAME] [PATH]`: writes a commented case file to start from.

use super::{report, CliError};
use crate::output::write_bytes_atomic;
use std::path::PathBuf;

/// Case templates, (name, text): each a complete, commented case file. Adding a template is
/// adding a line here.
pub const TEMPLATES: &[(&str, &str)] = &[("paper", include_str!("../../cases/paper.toml"))];

/// Arguments of `geardyn init`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// File to write.
    #[arg(default_value = "case.toml")]
    path: PathBuf,
    /// Template: `paper` (the paper's 23/47 pair, Table 1, every key written out and commented).
    #[arg(long, default_value = "paper")]
    template: String,
    /// Replace PATH if it exists.
    #[arg(long)]
    force: bool,
}

/// The text of template `name`.
pub fn template(name: &str) -> Option<&'static str> {
    TEMPLATES.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

pub(super) fn execute(args: &Args) -> Result<(), CliError> {
    let text = template(&args.template).ok_or_else(|| CliError::Flag {
        flag: "--template",
        value: args.template.clone(),
        reason: format!(
            "unknown template; the templates are: {}",
            TEMPLATES
                .iter()
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })?;
    let bad_path = |reason: String| CliError::Flag {
        flag: "PATH",
        value: args.path.display().to_string(),
        reason,
    };
    if args.path.exists() && !args.force {
        return Err(bad_path(
            "exists; pass --force to replace it, or give another path".into(),
        ));
    }
    if args.path.is_dir() {
        return Err(bad_path("is a folder; give a file path".into()));
    }
    write_bytes_atomic(&args.path, text.as_bytes())
        .map_err(|e| bad_path(format!("cannot be written: {e}")))?;
    report(format_args!(
        "geardyn init: wrote the {} template to {}; check it with `geardyn check {}`",
        args.template,
        args.path.display(),
        args.path.display()
    ));
    Ok(())
}
