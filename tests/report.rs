//! The paper report as a reader meets it: `report.html` is real HTML (no raw Markdown), every
//! image it shows exists, `report.md` tables keep their columns on GitHub, and nothing in the
//! repository points to files outside it.
//!
//! What a reader *sees* — every figure of `geardyn paper`, `run --plots`, `sweep` and
//! `stiffness` at the size the HTML report shows it — is checked by eye with a headless
//! browser screenshot of `report.html` (`chromium --headless --screenshot …`, see the README);
//! CI has no browser, so that check is manual.

use geardyn::case::CaseFile;
use geardyn::study::paper::{run_study, StudyConfig};
use geardyn::study::report::{write_figures_and_data, write_report};
use std::path::{Path, PathBuf};

fn short_study(dir: &Path) {
    let mut base = CaseFile::paper();
    base.set("simulation.duration=0.02").unwrap();
    let mut c = StudyConfig::paper(base);
    c.fit_levels = vec![1e-3, 3e-3];
    let result = run_study(&c, &|| {}).unwrap();
    write_figures_and_data(&result, dir, &|| {}).unwrap();
    write_report(&result, dir, Some(1.0)).unwrap();
}

/// The values of every `attr="…"` in `html`.
fn attributes<'a>(html: &'a str, attr: &str) -> Vec<&'a str> {
    let key = format!("{attr}=\"");
    html.match_indices(&key)
        .map(|(i, _)| {
            let rest = &html[i + key.len()..];
            &rest[..rest.find('"').unwrap()]
        })
        .collect()
}

/// `html` with the contents of every `<code>…</code>` removed.
fn outside_code(html: &str) -> String {
    let mut out = String::new();
    let mut rest = html;
    while let Some(i) = rest.find("<code>") {
        out.push_str(&rest[..i]);
        rest = &rest[i..];
        rest = &rest[rest.find("</code>").map_or(rest.len(), |j| j + 7)..];
    }
    out.push_str(rest);
    out
}

/// Unescaped `|` in a Markdown table row.
fn pipes(row: &str) -> usize {
    let b = row.as_bytes();
    (0..b.len())
        .filter(|&i| b[i] == b'|' && (i == 0 || b[i - 1] != b'\\'))
        .count()
}

#[test]
fn the_report_is_html_without_raw_markdown_and_every_image_exists() {
    let dir = tempfile::tempdir().unwrap();
    short_study(dir.path());
    let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    let text = outside_code(&html);
    assert!(!text.contains('`'), "backtick outside <code>");
    assert!(!text.contains("**"), "raw bold");
    assert!(
        !text.contains("|---") && !text.contains("| ---"),
        "raw table"
    );
    assert!(!text.contains("!["), "raw image");
    // `*word*` emphasis left unrendered.
    let b = text.as_bytes();
    for (i, _) in text.match_indices('*') {
        let next = b.get(i + 1).copied().unwrap_or(b' ');
        let prev = if i > 0 { b[i - 1] } else { b' ' };
        let opens_emphasis = next.is_ascii_alphabetic() && !prev.is_ascii_alphanumeric();
        assert!(
            !opens_emphasis,
            "raw emphasis at …{}…",
            &text[i.saturating_sub(30)..(i + 30).min(text.len())]
        );
    }
    assert!(html.contains("<em>holds</em>") && html.contains("<strong>"));
    assert!(html.contains("<table>") && html.contains("<code>"));
    // Every image and link target exists in the report's folder.
    let images = attributes(&html, "src");
    assert!(images.len() >= 8, "{images:?}");
    for f in images.iter().chain(attributes(&html, "href").iter()) {
        assert!(
            dir.path().join(f).is_file(),
            "{f} is referenced but missing"
        );
    }
    // Figures are drawn for the column and shown unscaled.
    for w in attributes(&html, "width") {
        let w: u32 = w.parse().unwrap();
        assert!(w <= geardyn::study::report::COLUMN_PX, "figure {w} px wide");
    }
}

#[test]
fn report_md_table_rows_have_the_columns_of_their_header() {
    let dir = tempfile::tempdir().unwrap();
    short_study(dir.path());
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    let mut header: Option<usize> = None;
    let mut tables = 0;
    for line in md.lines() {
        if !line.starts_with('|') {
            header = None;
            continue;
        }
        match header {
            None => {
                header = Some(pipes(line));
                tables += 1;
            }
            Some(n) => assert_eq!(pipes(line), n, "row has other columns: {line}"),
        }
    }
    assert!(tables >= 10, "{tables} tables");
    assert!(
        md.contains("\\|δ(t + T_m) − δ(t)\\|"),
        "pipes in cells escaped"
    );
}

fn tracked_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with('.') && name != ".ci" || name == "target" {
            continue;
        }
        if p.is_dir() {
            tracked_files(&p, out);
        } else if ["rs", "md", "toml", "py", "sh", "txt", "json", "csv"]
            .iter()
            .any(|x| name.ends_with(&format!(".{x}")))
            || name == "run"
        {
            out.push(p);
        }
    }
}

#[test]
fn every_reference_points_inside_the_repository() {
    // Spelled in pieces so that this file does not match itself.
    let needles = [
        ["MODEL", ".md"].concat(),
        ["shared", "/"].concat(),
        ["seed", "/"].concat(),
    ];
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // The tracked files when git can list them (a clone), else every source-like file.
    let listed = std::process::Command::new("git")
        .args(["ls-files", "-z"])
        .current_dir(root)
        .output()
        .ok()
        .filter(|o| o.status.success() && !o.stdout.is_empty());
    let mut files = Vec::new();
    match listed {
        Some(o) => files.extend(
            o.stdout
                .split(|b| *b == 0)
                .filter(|p| !p.is_empty())
                .map(|p| root.join(String::from_utf8_lossy(p).as_ref())),
        ),
        None => tracked_files(root, &mut files),
    }
    assert!(files.len() > 50, "{} files", files.len());
    let mut hits = Vec::new();
    for f in &files {
        let Ok(text) = std::fs::read_to_string(f) else {
            continue;
        };
        for (n, line) in text.lines().enumerate() {
            if needles.iter().any(|s| line.contains(s.as_str())) {
                hits.push(format!("{}:{}: {line}", f.display(), n + 1));
            }
        }
    }
    assert!(
        hits.is_empty(),
        "references outside the repository:\n{}",
        hits.join("\n")
    );
    assert!(root.join("docs/model.md").is_file());
}
