//! Markdown and HTML renderings of the report.
//!
//! The report has one source: [`to_markdown`] writes the blocks as GitHub-flavoured Markdown
//! (`report.md`), and [`to_html`] renders that Markdown with pulldown-cmark (`report.html`), so
//! emphasis, code, tables and images are real HTML. Each figure is shown at its own pixel
//! width (the PNG's `width`), which the report's column is made to hold, so figure text is
//! read at the size it was drawn.

use super::text::Block;
use pulldown_cmark::{html, CowStr, Event, Options, Parser, Tag, TagEnd};
use std::fmt::Write as _;
use std::path::Path;

/// Width of the HTML report's text column [px]: the report figures are drawn this wide or
/// narrower, so the browser shows them unscaled.
pub const COLUMN_PX: u32 = 1100;

/// A table cell as Markdown: a `|` would end the cell, so it is escaped (`\|`, also inside
/// code spans, as GitHub's tables require); line breaks become spaces.
pub fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// Markdown rendering.
pub fn to_markdown(blocks: &[Block]) -> String {
    let mut out = String::new();
    for b in blocks {
        match b {
            Block::Heading(l, t) => {
                let _ = writeln!(out, "{} {}\n", "#".repeat(*l as usize), t);
            }
            Block::Para(t) => {
                let _ = writeln!(out, "{t}\n");
            }
            Block::Table(h, rows) => {
                let row = |cells: &[String]| {
                    let cells: Vec<String> = cells.iter().map(|c| md_cell(c)).collect();
                    format!("| {} |", cells.join(" | "))
                };
                let _ = writeln!(out, "{}", row(h));
                let _ = writeln!(out, "|{}", "---|".repeat(h.len()));
                for r in rows {
                    let _ = writeln!(out, "{}", row(r));
                }
                out.push('\n');
            }
            Block::Image(f, c) => {
                let alt = c.replace('[', "\\[").replace(']', "\\]");
                let _ = writeln!(out, "![{alt}]({f})\n");
            }
        }
    }
    out
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Pixel width of the PNG `file` in `dir`, from its header; `None` for other files or when
/// it cannot be read.
fn png_width(dir: &Path, file: &str) -> Option<u32> {
    if !file.ends_with(".png") {
        return None;
    }
    let bytes = std::fs::read(dir.join(file)).ok()?;
    let ihdr = bytes.get(16..20)?;
    (bytes.get(1..4)? == b"PNG").then(|| u32::from_be_bytes([ihdr[0], ihdr[1], ihdr[2], ihdr[3]]))
}

/// A figure: the image at its own width (never wider than the column), linked to itself, with
/// the caption below.
fn figure_html(src: &str, caption: &str, dir: &Path) -> String {
    let width = png_width(dir, src)
        .map(|w| format!(" width=\"{}\"", w.min(COLUMN_PX)))
        .unwrap_or_default();
    format!(
        "<figure><a href=\"{0}\"><img src=\"{0}\"{width} alt=\"{1}\"></a><figcaption>{1}</figcaption></figure>\n",
        esc(src),
        esc(caption)
    )
}

/// The Markdown events with every paragraph that holds only an image replaced by a figure.
fn with_figures<'a>(md: &'a str, dir: &Path) -> Vec<Event<'a>> {
    let mut events: Vec<Event<'a>> = Parser::new_ext(md, Options::ENABLE_TABLES).collect();
    let mut out = Vec::with_capacity(events.len());
    let mut i = 0;
    while i < events.len() {
        if let (Event::Start(Tag::Paragraph), Some(Event::Start(Tag::Image { dest_url, .. }))) =
            (&events[i], events.get(i + 1))
        {
            let src = dest_url.to_string();
            let mut j = i + 2;
            let mut alt = String::new();
            while let Some(e) = events.get(j) {
                match e {
                    Event::End(TagEnd::Image) => break,
                    Event::Text(t) | Event::Code(t) => alt.push_str(t),
                    _ => {}
                }
                j += 1;
            }
            if matches!(events.get(j + 1), Some(Event::End(TagEnd::Paragraph))) {
                out.push(Event::Html(CowStr::from(figure_html(&src, &alt, dir))));
                i = j + 2;
                continue;
            }
        }
        out.push(std::mem::replace(&mut events[i], Event::SoftBreak));
        i += 1;
    }
    out
}

const STYLE: &str =
    "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;line-height:1.45}\
table{border-collapse:collapse;margin:1em 0;font-size:90%}\
td,th{border:1px solid #bbb;padding:3px 7px;text-align:left;vertical-align:top}\
th{background:#eee}\
img{max-width:100%;height:auto;border:1px solid #ddd}\
figure{margin:1em 0}figcaption{font-size:90%;color:#444}code{background:#f4f4f4}";

/// HTML rendering of the report's Markdown `md` (figures linked relative to the report, so the
/// folder is self-contained; `dir` is the folder the figures are in, for their widths).
pub fn to_html(md: &str, title: &str, dir: &Path) -> String {
    let mut body = String::new();
    html::push_html(&mut body, with_figures(md, dir).into_iter());
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>{STYLE}</style></head><body>\n{body}</body></html>\n",
        esc(title)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pipes_in_cells_are_escaped_and_rendered_as_text() {
        let blocks = vec![
            Block::Para("*holds* and **bold** and `code`".into()),
            Block::Table(
                vec!["a".into(), "b".into()],
                vec![vec!["max |δ(t)| = 1".into(), "`x|y`".into()]],
            ),
        ];
        let md = to_markdown(&blocks);
        assert!(md.contains("max \\|δ(t)\\| = 1"), "{md}");
        let html = to_html(&md, "t", Path::new("."));
        assert!(html.contains("<em>holds</em>"), "{html}");
        assert!(html.contains("<strong>bold</strong>"), "{html}");
        assert!(html.contains("<code>code</code>"), "{html}");
        assert!(html.contains("<td>max |δ(t)| = 1</td>"), "{html}");
        assert!(html.contains("<code>x|y</code>"), "{html}");
        assert_eq!(html.matches("<td>").count(), 2, "{html}");
    }

    #[test]
    fn an_image_paragraph_becomes_a_figure() {
        let md = to_markdown(&[Block::Image("f.png".into(), "Fig. 1: a [b]".into())]);
        let html = to_html(&md, "t", Path::new("/nonexistent"));
        assert!(
            html.contains("<figure><a href=\"f.png\"><img src=\"f.png\" alt=\"Fig. 1: a [b]\">"),
            "{html}"
        );
        assert!(!html.contains("<p><figure>"), "{html}");
    }
}
