//! Figures: line, marker, dot and bar plots, stacked panels and 2-D maps, each written as an
//! SVG and a PNG.
//!
//! Every figure in geardyn (DTE time histories, spectra, bifurcation diagrams, frequency
//! responses, phase portraits, Poincaré maps, regime maps, stiffness curves) goes through this
//! module, so they share one look: the bundled DejaVu Sans font (no system fonts needed), the
//! Okabe–Ito colour-blind-safe palette and one tick formatter.
//!
//! A figure is a plain value ([`Figure`], [`Panels`], [`Heatmap`]); `save(stem)` validates it,
//! renders it twice in memory (SVG text and an RGB raster encoded as PNG) and only then writes
//! `stem.svg` and `stem.png`, each atomically. A figure that cannot be drawn writes nothing.
//!
//! Data handling:
//! - non-finite points (and, on a log axis, points with y ≤ 0) are skipped; a line is broken
//!   at them rather than joined across. Only a figure with no drawable point at all is an error.
//! - automatic ranges cover the finite data with a small margin; a log y axis is widened to
//!   whole decades. A linear range spans at least 1e-6 × its largest |value| (and at least
//!   [`Figure::min_y_span`]), so that numerical noise on a constant is drawn as a flat line with
//!   distinct tick labels, not stretched into a jump.
//! - log axes (`with_log_x`, `with_log_y`, [`Heatmap::with_log_axes`]) label decades `10ⁿ`
//!   (with `2×10ⁿ`, `5×10ⁿ` on short ranges), or plain numbers when every tick lies in
//!   0.01 … 99 999: one format per axis.
//! - legends go inside, in the corner that hides the least data, or outside to the right
//!   ([`Legend::Right`]).
//! - raster text places combining marks (δ̇, k̄) over their letter, as the SVG's renderer does.
//! - tick labels stay short: when an axis spans values like 1e-5 the ticks are scaled by an
//!   engineering power of ten, which is appended to the axis title (`DTE [m] (×10⁻⁶)`).
//! - large series are thinned in pixel space before drawing, without visible change: [`Style::Dots`]
//!   keeps one point per pixel, lines with monotonic x keep first/min/max/last per pixel column.
//!   A 200 000-point bifurcation diagram renders in a fraction of a second.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use plotters_backend::{BackendColor, BackendCoord, DrawingErrorKind};
use thiserror::Error;

mod axis;
use axis::{floor_span, pad_linear, pad_log, pad_log_margin, AxisMap, TickFormat, Ticked};

/// Font family name under which the bundled DejaVu Sans is registered and used everywhere.
pub const FONT_FAMILY: &str = "DejaVu Sans";

/// Okabe–Ito palette (colour-blind safe), reordered so the first colours contrast most on white;
/// yellow, weak on white, comes last.
pub const PALETTE: [(u8, u8, u8); 8] = [
    (0x00, 0x72, 0xB2), // blue
    (0xD5, 0x5E, 0x00), // vermillion
    (0x00, 0x9E, 0x73), // bluish green
    (0xCC, 0x79, 0xA7), // reddish purple
    (0xE6, 0x9F, 0x00), // orange
    (0x56, 0xB4, 0xE9), // sky blue
    (0x00, 0x00, 0x00), // black
    (0xF0, 0xE4, 0x42), // yellow
];

const TITLE_PX: f64 = 22.0;
const DESC_PX: f64 = 17.0;
const TICK_PX: f64 = 14.0;
const LEGEND_PX: f64 = 14.0;
const MISSING: RGBColor = RGBColor(0xDD, 0xDD, 0xDD);

/// Errors from building or saving a figure.
#[derive(Debug, Error)]
pub enum PlotError {
    /// Writing an output file failed.
    #[error("cannot write plot file {path}: {source}")]
    Io {
        /// File that could not be written.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The drawing library failed (should not happen with in-memory backends).
    #[error("rendering failed: {0}")]
    Render(String),
    /// Nothing drawable: no series, or no finite (on a log axis: positive) point at all.
    #[error("figure '{title}' has no finite data to plot")]
    EmptyData {
        /// Figure title.
        title: String,
    },
    /// A series has x and y of different lengths.
    #[error("figure '{title}', series '{series}': x has {x_len} values but y has {y_len}")]
    LengthMismatch {
        /// Figure title.
        title: String,
        /// Series label.
        series: String,
        /// Number of x values.
        x_len: usize,
        /// Number of y values.
        y_len: usize,
    },
    /// An explicit axis range is non-finite, empty, or (log axis) not positive.
    #[error("figure '{title}': {axis} range {lo}..{hi} is invalid (need finite lo < hi{extra})")]
    InvalidRange {
        /// Figure title.
        title: String,
        /// "x", "y" or "colour".
        axis: &'static str,
        /// Lower bound given.
        lo: f64,
        /// Upper bound given.
        hi: f64,
        /// Extra condition, e.g. ", lo > 0 on a log axis".
        extra: &'static str,
    },
    /// Heatmap grid and values disagree, or a grid axis is not strictly increasing.
    #[error("heatmap '{title}': {what}")]
    BadGrid {
        /// Figure title.
        title: String,
        /// What is wrong.
        what: String,
    },
}

fn render_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Render(e.to_string())
}

/// Registers the bundled DejaVu Sans (regular and bold) once, under [`FONT_FAMILY`] and the
/// generic `sans-serif` name plotters uses for its own defaults.
fn ensure_font() -> Result<(), PlotError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        let mut ok = true;
        for name in [FONT_FAMILY, "sans-serif"] {
            ok &= register_font(name, FontStyle::Normal, dejavu::sans::regular()).is_ok();
            ok &= register_font(name, FontStyle::Bold, dejavu::sans::bold()).is_ok();
        }
        ok
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Render(
            "bundled DejaVu font could not be registered".into(),
        ))
    }
}

fn font(px: f64) -> TextStyle<'static> {
    TextStyle::from((FONT_FAMILY, px).into_font()).color(&BLACK)
}

fn bold_font(px: f64) -> TextStyle<'static> {
    TextStyle::from((FONT_FAMILY, px, FontStyle::Bold).into_font()).color(&BLACK)
}

/// Palette colour `i`, wrapping around.
pub fn palette(i: usize) -> RGBColor {
    let (r, g, b) = PALETTE[i % PALETTE.len()];
    RGBColor(r, g, b)
}

// ---------------------------------------------------------------------------------------------
// Public figure description
// ---------------------------------------------------------------------------------------------

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Connected line, broken at non-finite points.
    Line,
    /// Filled circles.
    Markers,
    /// Line with filled circles at the data points.
    LineMarkers,
    /// Tiny points, thinned to one per pixel: bifurcation diagrams, Poincaré maps.
    Dots,
    /// Vertical bars from 0 (log axis: the bottom) to y at each x; several bar series are
    /// grouped side by side.
    Bars,
}

/// Where the legend goes. It is drawn only when more than one series has a label.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Legend {
    /// Inside the plot, in the corner that covers the least data (top right on ties).
    #[default]
    Auto,
    /// Inside the plot, top right.
    UpperRight,
    /// Inside the plot, top left.
    UpperLeft,
    /// Inside the plot, bottom right.
    LowerRight,
    /// Inside the plot, bottom left.
    LowerLeft,
    /// Outside the plot, to the right of it (the plot is narrowed to make room): hides no
    /// data.
    Right,
    /// No legend.
    Hidden,
}

/// One data series.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text; an empty label leaves the series out of the legend.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates, same length as `x`.
    pub y: Vec<f64>,
    /// Drawing style.
    pub style: Style,
    /// Palette index ([`palette`]); `None` takes the series' position in the figure.
    pub color: Option<usize>,
}

impl Series {
    /// A series with the given style and automatic colour.
    pub fn new(
        label: impl Into<String>,
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
        style: Style,
    ) -> Self {
        Series {
            label: label.into(),
            x: x.into(),
            y: y.into(),
            style,
            color: None,
        }
    }
    /// A [`Style::Line`] series.
    pub fn line(label: impl Into<String>, x: impl Into<Vec<f64>>, y: impl Into<Vec<f64>>) -> Self {
        Self::new(label, x, y, Style::Line)
    }
    /// A [`Style::Markers`] series.
    pub fn markers(
        label: impl Into<String>,
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
    ) -> Self {
        Self::new(label, x, y, Style::Markers)
    }
    /// A [`Style::Dots`] series.
    pub fn dots(label: impl Into<String>, x: impl Into<Vec<f64>>, y: impl Into<Vec<f64>>) -> Self {
        Self::new(label, x, y, Style::Dots)
    }
    /// A [`Style::Bars`] series.
    pub fn bars(label: impl Into<String>, x: impl Into<Vec<f64>>, y: impl Into<Vec<f64>>) -> Self {
        Self::new(label, x, y, Style::Bars)
    }
    /// Uses palette colour `index` instead of the automatic one.
    pub fn color(mut self, index: usize) -> Self {
        self.color = Some(index);
        self
    }
}

/// A single x–y chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title above the chart.
    pub title: String,
    /// x-axis title, with unit (`"time [s]"`).
    pub x_label: String,
    /// y-axis title, with unit (`"DTE [µm]"`).
    pub y_label: String,
    /// Series, drawn in order (later ones on top).
    pub series: Vec<Series>,
    /// Fixed x range; `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; `None` fits the data.
    pub y_range: Option<(f64, f64)>,
    /// Logarithmic y axis (spectra). Points with y ≤ 0 are skipped.
    pub log_y: bool,
    /// Logarithmic x axis (sweeps with `--log`). Points with x ≤ 0 are skipped; no bars.
    pub log_x: bool,
    /// Ticks of a linear x axis at every multiple of this step (e.g. 60° for phases) instead
    /// of the automatic ones.
    pub x_tick_step: Option<f64>,
    /// Smallest span of an automatic linear y range [y units]; on top of it the span is at
    /// least 1e-6 × the largest |y|, so that noise on a constant is drawn flat.
    pub min_y_span: f64,
    /// Fraction of the data span added above and below an automatic linear y range.
    pub y_margin: f64,
    /// Legend placement.
    pub legend: Legend,
    /// Image size [px] when saved alone (ignored inside [`Panels`]).
    pub size: (u32, u32),
}

impl Figure {
    /// An empty 960×600 figure with linear axes.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Figure {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            x_range: None,
            y_range: None,
            log_y: false,
            log_x: false,
            x_tick_step: None,
            min_y_span: 0.0,
            y_margin: 0.05,
            legend: Legend::default(),
            size: (960, 600),
        }
    }
    /// Adds a series.
    pub fn with_series(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }
    /// Fixes the x range.
    pub fn with_x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }
    /// Fixes the y range.
    pub fn with_y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }
    /// Sets a logarithmic y axis.
    pub fn with_log_y(mut self, log_y: bool) -> Self {
        self.log_y = log_y;
        self
    }
    /// Sets a logarithmic x axis.
    pub fn with_log_x(mut self, log_x: bool) -> Self {
        self.log_x = log_x;
        self
    }
    /// Puts the x ticks at every multiple of `step` (linear x axis).
    pub fn with_x_tick_step(mut self, step: f64) -> Self {
        self.x_tick_step = Some(step);
        self
    }
    /// Sets the smallest span of an automatic linear y range [y units].
    pub fn with_min_y_span(mut self, span: f64) -> Self {
        self.min_y_span = span;
        self
    }
    /// Sets the fraction of the data span added above and below an automatic linear y range.
    pub fn with_y_margin(mut self, margin: f64) -> Self {
        self.y_margin = margin;
        self
    }
    /// Sets the legend placement.
    pub fn with_legend(mut self, legend: Legend) -> Self {
        self.legend = legend;
        self
    }
    /// Sets the image size [px].
    pub fn with_size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }
    /// Writes `stem.svg` and `stem.png` (the extensions are appended, so `fr_0.5` is safe).
    /// Returns the two paths, SVG first. Nothing is written if the figure cannot be drawn.
    pub fn save(&self, stem: &Path) -> Result<[PathBuf; 2], PlotError> {
        save_both(self, self.size, stem)
    }
}

/// Several figures in one image, in a grid filled row by row (e.g. full record above a zoom).
#[derive(Debug, Clone, PartialEq)]
pub struct Panels {
    /// Optional overall title above the grid.
    pub title: Option<String>,
    /// The panels; each keeps its own title, labels, ranges and legend.
    pub figures: Vec<Figure>,
    /// Number of columns (≥ 1).
    pub columns: usize,
    /// Image size [px]; `None` gives 960 px per column and 430 px per row.
    pub size: Option<(u32, u32)>,
}

impl Panels {
    /// An empty grid with `columns` columns.
    pub fn new(columns: usize) -> Self {
        Panels {
            title: None,
            figures: Vec::new(),
            columns: columns.max(1),
            size: None,
        }
    }
    /// Figures stacked in one column.
    pub fn stacked(figures: Vec<Figure>) -> Self {
        Panels {
            figures,
            ..Panels::new(1)
        }
    }
    /// Sets the overall title.
    pub fn with_title(mut self, title: impl Into<String>) -> Self {
        self.title = Some(title.into());
        self
    }
    /// Adds a panel.
    pub fn with_figure(mut self, f: Figure) -> Self {
        self.figures.push(f);
        self
    }
    /// Sets the image size [px].
    pub fn with_size(mut self, width: u32, height: u32) -> Self {
        self.size = Some((width, height));
        self
    }
    fn rows(&self) -> usize {
        self.figures.len().div_ceil(self.columns.max(1)).max(1)
    }
    fn image_size(&self) -> (u32, u32) {
        let title = if self.title.is_some() { 40 } else { 0 };
        self.size.unwrap_or((
            960 * self.columns.max(1) as u32,
            430 * self.rows() as u32 + title,
        ))
    }
    /// Writes `stem.svg` and `stem.png`; see [`Figure::save`].
    pub fn save(&self, stem: &Path) -> Result<[PathBuf; 2], PlotError> {
        save_both(self, self.image_size(), stem)
    }
}

/// A 2-D map of values on a rectangular grid: continuous (colour bar) or categorical (regime
/// maps: each value is a category index, shown with a legend of category names).
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap {
    /// Title above the map.
    pub title: String,
    /// x-axis title, with unit.
    pub x_label: String,
    /// y-axis title, with unit.
    pub y_label: String,
    /// Cell centres along x, strictly increasing.
    pub x: Vec<f64>,
    /// Cell centres along y, strictly increasing.
    pub y: Vec<f64>,
    /// Row-major values: `values[iy * x.len() + ix]`. Non-finite cells are drawn grey.
    pub values: Vec<f64>,
    /// Category names: if set, values are indices into it (rounded); others are drawn grey.
    pub categories: Option<Vec<String>>,
    /// Colour-bar title for continuous maps, with unit.
    pub colorbar_label: String,
    /// Fixed colour range for continuous maps; `None` spans the finite values.
    pub value_range: Option<(f64, f64)>,
    /// Logarithmic x axis (cell centres > 0; cell edges at geometric midpoints).
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// Lines drawn over the map (white, labelled at their last visible point).
    pub overlays: Vec<Overlay>,
    /// Image size [px].
    pub size: (u32, u32),
}

/// A labelled line over a [`Heatmap`], in its data coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Overlay {
    /// Text at the line's last point inside the map.
    pub label: String,
    /// Points of the line.
    pub points: Vec<(f64, f64)>,
}

impl Heatmap {
    /// A continuous map; `values` is row-major y × x.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
        values: impl Into<Vec<f64>>,
    ) -> Self {
        Heatmap {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x: x.into(),
            y: y.into(),
            values: values.into(),
            categories: None,
            colorbar_label: String::new(),
            value_range: None,
            log_x: false,
            log_y: false,
            overlays: Vec::new(),
            size: (960, 700),
        }
    }
    /// Adds a labelled line over the map.
    pub fn with_overlay(mut self, label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        self.overlays.push(Overlay {
            label: label.into(),
            points,
        });
        self
    }
    /// Makes the map categorical with these category names.
    pub fn with_categories<S: Into<String>>(mut self, names: impl IntoIterator<Item = S>) -> Self {
        self.categories = Some(names.into_iter().map(Into::into).collect());
        self
    }
    /// Sets the colour-bar title.
    pub fn with_colorbar_label(mut self, label: impl Into<String>) -> Self {
        self.colorbar_label = label.into();
        self
    }
    /// Sets logarithmic x and y axes.
    pub fn with_log_axes(mut self, log_x: bool, log_y: bool) -> Self {
        self.log_x = log_x;
        self.log_y = log_y;
        self
    }
    /// Fixes the colour range.
    pub fn with_value_range(mut self, lo: f64, hi: f64) -> Self {
        self.value_range = Some((lo, hi));
        self
    }
    /// Sets the image size [px].
    pub fn with_size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }
    /// Writes `stem.svg` and `stem.png`; see [`Figure::save`].
    pub fn save(&self, stem: &Path) -> Result<[PathBuf; 2], PlotError> {
        save_both(self, self.size, stem)
    }
}

// ---------------------------------------------------------------------------------------------
// Saving
// ---------------------------------------------------------------------------------------------

/// Something that draws itself onto any plotters backend.
trait Render {
    /// Checks everything that can fail for the data, before any drawing.
    fn validate(&self) -> Result<(), PlotError>;
    fn render<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError>;
}

fn with_suffix(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

fn render_svg<R: Render>(r: &R, size: (u32, u32)) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(render_err)?;
        r.render(&root)?;
        root.present().map_err(render_err)?;
    }
    Ok(svg)
}

fn render_png<R: Render>(r: &R, size: (u32, u32)) -> Result<Vec<u8>, PlotError> {
    let mut rgb = vec![255u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = RasterFix(BitMapBackend::with_buffer(&mut rgb, size)).into_drawing_area();
        r.render(&root)?;
        root.present().map_err(render_err)?;
    }
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, size.0, size.1);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Default);
    let mut w = enc.write_header().map_err(render_err)?;
    w.write_image_data(&rgb).map_err(render_err)?;
    w.finish().map_err(render_err)?;
    Ok(out)
}

fn save_both<R: Render>(r: &R, size: (u32, u32), stem: &Path) -> Result<[PathBuf; 2], PlotError> {
    ensure_font()?;
    if size.0 < 50 || size.1 < 50 {
        return Err(PlotError::Render(format!(
            "image size {}×{} px is too small",
            size.0, size.1
        )));
    }
    r.validate()?;
    let svg = render_svg(r, size)?;
    let png = render_png(r, size)?;
    let svg_path = with_suffix(stem, "svg");
    let png_path = with_suffix(stem, "png");
    if let Some(dir) = svg_path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| PlotError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    for (path, bytes) in [(&svg_path, svg.as_bytes()), (&png_path, png.as_slice())] {
        geardyn_core::output::write_bytes_atomic(path, bytes).map_err(|source| PlotError::Io {
            path: path.clone(),
            source,
        })?;
    }
    Ok([svg_path, png_path])
}

// ---------------------------------------------------------------------------------------------
// Raster text
// ---------------------------------------------------------------------------------------------

/// Wraps a raster backend to draw text with correct glyph placement and wide lines without
/// miter spikes.
///
/// plotters 0.3.7 rasterises ab_glyph text ignoring each glyph's left side bearing, which
/// makes uneven gaps ("D TE"). This wrapper lays out and rasterises the bundled DejaVu Sans
/// itself (advances, kerning, bearings), keeping plotters' anchor and rotation conventions and
/// its text-height convention (`size / 1.24`), so the layout matches the SVG rendering.
struct RasterFix<B>(B);

fn dejavu_ref(style: plotters_backend::FontStyle) -> &'static ab_glyph::FontRef<'static> {
    static REGULAR: OnceLock<ab_glyph::FontRef<'static>> = OnceLock::new();
    static BOLD: OnceLock<ab_glyph::FontRef<'static>> = OnceLock::new();
    let (cell, bytes): (_, fn() -> &'static [u8]) = match style {
        plotters_backend::FontStyle::Bold => (&BOLD, dejavu::sans::bold),
        _ => (&REGULAR, dejavu::sans::regular),
    };
    cell.get_or_init(|| {
        ab_glyph::FontRef::try_from_slice(bytes()).expect("bundled DejaVu Sans parses")
    })
}

/// Glyphs of `text` positioned on a baseline at `baseline`, and the advance width [px].
fn layout_glyphs(
    text: &str,
    style: plotters_backend::FontStyle,
    size: f64,
    baseline: f32,
) -> (Vec<ab_glyph::Glyph>, f32) {
    use ab_glyph::{Font, ScaleFont};
    let font = dejavu_ref(style).as_scaled(size as f32);
    let mut caret = 0f32;
    let mut prev = None;
    let mut glyphs: Vec<ab_glyph::Glyph> = Vec::with_capacity(text.len());
    for c in text.chars() {
        let id = font.glyph_id(c);
        if let (true, Some(base)) = (is_combining(c), glyphs.last()) {
            let mark = place_mark(style, base, id);
            glyphs.push(mark);
            continue;
        }
        if let Some(p) = prev {
            caret += font.kern(p, id);
        }
        glyphs.push(id.with_scale_and_position(font.scale(), ab_glyph::point(caret, baseline)));
        caret += font.h_advance(id);
        prev = Some(id);
    }
    (glyphs, caret)
}

/// A combining diacritical mark (U+0300–U+036F), drawn over the previous glyph.
fn is_combining(c: char) -> bool {
    ('\u{0300}'..='\u{036F}').contains(&c)
}

/// The combining mark `mark` placed over `base`: centred on its ink and lifted clear of it.
/// (A text shaper would use the font's mark anchors; without one the mark of "δ̇" lands on
/// the ascender of δ and vanishes into it.)
fn place_mark(
    style: plotters_backend::FontStyle,
    base: &ab_glyph::Glyph,
    mark: ab_glyph::GlyphId,
) -> ab_glyph::Glyph {
    use ab_glyph::Font;
    let font = dejavu_ref(style);
    let mut g = mark.with_scale_and_position(base.scale, base.position);
    let (Some(b), Some(m)) = (
        font.outline_glyph(base.clone()),
        font.outline_glyph(g.clone()),
    ) else {
        return g;
    };
    let (b, m) = (b.px_bounds(), m.px_bounds());
    g.position.x += 0.5 * (b.min.x + b.max.x) - 0.5 * (m.min.x + m.max.x);
    let lift = m.max.y - (b.min.y - 0.08 * base.scale.y);
    if lift > 0.0 {
        g.position.y -= lift;
    }
    g
}

impl<B: DrawingBackend> DrawingBackend for RasterFix<B> {
    type ErrorType = B::ErrorType;
    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }
    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.ensure_prepared()
    }
    fn present(&mut self) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.present()
    }
    fn draw_pixel(
        &mut self,
        p: BackendCoord,
        c: BackendColor,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.draw_pixel(p, c)
    }
    fn draw_line<S: plotters_backend::BackendStyle>(
        &mut self,
        a: BackendCoord,
        b: BackendCoord,
        s: &S,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.draw_line(a, b, s)
    }
    fn draw_rect<S: plotters_backend::BackendStyle>(
        &mut self,
        a: BackendCoord,
        b: BackendCoord,
        s: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.draw_rect(a, b, s, fill)
    }
    fn draw_path<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        s: &S,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        // plotters strokes wide lines as a mitred polygon, which throws long spikes at sharp
        // reversals (dense DTE records). A square brush of 1-px lines has no spikes.
        let width = s.stroke_width() as i32;
        if width <= 1 {
            return self.0.draw_path(path, s);
        }
        let pts: Vec<BackendCoord> = path.into_iter().collect();
        let color = s.color();
        let lo = -(width / 2);
        for ox in lo..lo + width {
            for oy in lo..lo + width {
                self.0
                    .draw_path(pts.iter().map(|p| (p.0 + ox, p.1 + oy)), &color)?;
            }
        }
        Ok(())
    }
    fn draw_circle<S: plotters_backend::BackendStyle>(
        &mut self,
        c: BackendCoord,
        r: u32,
        s: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.draw_circle(c, r, s, fill)
    }
    fn fill_polygon<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        s: &S,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.fill_polygon(vert, s)
    }
    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.blit_bitmap(pos, size, src)
    }
    fn estimate_text_size<S: plotters_backend::BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<B::ErrorType>> {
        let (_, w) = layout_glyphs(text, style.style(), style.size(), 0.0);
        Ok((w.ceil() as u32, (style.size() / 1.24) as u32))
    }
    fn draw_text<S: plotters_backend::BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        use ab_glyph::Font;
        use plotters_backend::text_anchor::{HPos, VPos};
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let size = style.size();
        let height = (size / 1.24) as i32;
        // Baseline placed so that digits and capitals sit centred in the nominal text box.
        let (glyphs, width) = layout_glyphs(text, style.style(), size, (0.70 * size) as f32);
        let width = width.round() as i32;
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let trans = style.transform();
        let (w, h) = self.get_size();
        let font = dejavu_ref(style.style());
        let mut result = Ok(());
        for g in glyphs {
            let Some(outline) = font.outline_glyph(g) else {
                continue;
            };
            let b = outline.px_bounds();
            let (bx, by) = (b.min.x as i32, b.min.y as i32);
            outline.draw(|gx, gy, cov| {
                if cov <= 0.0 || result.is_err() {
                    return;
                }
                let (x, y) = trans.transform(bx + gx as i32 + dx, by + gy as i32 + dy);
                let (x, y) = (pos.0 + x, pos.1 + y);
                if x >= 0 && y >= 0 && x < w as i32 && y < h as i32 {
                    let c = BackendColor {
                        alpha: color.alpha * cov.min(1.0) as f64,
                        rgb: color.rgb,
                    };
                    result = self.0.draw_pixel((x, y), c);
                }
            });
            #[allow(clippy::question_mark)] // `result` is the closure's error slot
            if result.is_err() {
                return result;
            }
        }
        result
    }
}

// ---------------------------------------------------------------------------------------------
// Ranges and ticks
// ---------------------------------------------------------------------------------------------

/// Drawable points of a series: finite, and > 0 on a log axis.
fn drawable(x: f64, y: f64, log_x: bool, log_y: bool) -> bool {
    x.is_finite() && y.is_finite() && (!log_x || x > 0.0) && (!log_y || y > 0.0)
}

fn check_range(
    title: &str,
    axis: &'static str,
    r: (f64, f64),
    log: bool,
) -> Result<(f64, f64), PlotError> {
    let ok = r.0.is_finite() && r.1.is_finite() && r.0 < r.1 && (!log || r.0 > 0.0);
    if ok {
        Ok(r)
    } else {
        Err(PlotError::InvalidRange {
            title: title.to_string(),
            axis,
            lo: r.0,
            hi: r.1,
            extra: if log { ", lo > 0 on a log axis" } else { "" },
        })
    }
}

fn text_width<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, s: &str, px: f64) -> u32 {
    area.estimate_text_size(s, &font(px))
        .map(|(w, _)| w)
        .unwrap_or((s.len() as f64 * px * 0.6) as u32)
}

// ---------------------------------------------------------------------------------------------
// Figure rendering
// ---------------------------------------------------------------------------------------------

/// Validated ranges of a figure (data units).
struct Extent {
    x: (f64, f64),
    y: (f64, f64),
    /// Bar width and per-series offsets [x units], for bar series in order.
    bar_width: f64,
}

/// A chart on two [`Ticked`] axes.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<Ticked, Ticked>>;

fn coord(a: &AxisMap) -> Ticked {
    a.coord()
}

/// Draws the grid, ticks and axis titles of `chart`.
fn draw_mesh<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    (xa, ya): (&AxisMap, &AxisMap),
    (x_label, y_label): (&str, &str),
    grid: bool,
) -> Result<(), PlotError> {
    let xf = |v: &f64| xa.label(*v);
    let yf = |v: &f64| ya.label(*v);
    let (x_title, y_title) = (xa.title(x_label), ya.title(y_label));
    let mut mesh = chart.configure_mesh();
    mesh.x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .x_desc(x_title)
        .y_desc(y_title)
        .label_style(font(TICK_PX))
        .axis_desc_style(font(DESC_PX))
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(BLACK.mix(0.04))
        .axis_style(BLACK.mix(0.8));
    if !grid {
        mesh.disable_mesh();
    }
    mesh.draw().map_err(render_err)
}

/// Size of the label area left of a chart for the ticks of `ya` [px].
fn y_label_area<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, ya: &AxisMap) -> u32 {
    let tick_w = ya
        .ticks
        .iter()
        .map(|t| text_width(area, &t.1, TICK_PX))
        .max()
        .unwrap_or(20);
    tick_w + DESC_PX as u32 + 22
}

const X_LABEL_AREA: u32 = TICK_PX as u32 + DESC_PX as u32 + 24;
const LEGEND_ROW: i32 = LEGEND_PX as i32 + 8;

/// A legend entry: label, style and colour of a labelled series with something to draw.
type Entry = (String, Style, RGBColor);

impl Figure {
    fn drawable(&self, x: f64, y: f64) -> bool {
        drawable(x, y, self.log_x, self.log_y)
    }

    fn check_series(&self) -> Result<(), PlotError> {
        for s in &self.series {
            if s.x.len() != s.y.len() {
                return Err(PlotError::LengthMismatch {
                    title: self.title.clone(),
                    series: s.label.clone(),
                    x_len: s.x.len(),
                    y_len: s.y.len(),
                });
            }
        }
        if self.log_x && self.series.iter().any(|s| s.style == Style::Bars) {
            return Err(PlotError::Render(format!(
                "figure '{}': bars need a linear x axis",
                self.title
            )));
        }
        Ok(())
    }

    fn extent(&self) -> Result<Extent, PlotError> {
        self.check_series()?;
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        let mut n = 0usize;
        let mut bar_x: Vec<f64> = Vec::new();
        for s in &self.series {
            for (&x, &y) in s.x.iter().zip(&s.y) {
                if self.drawable(x, y) {
                    n += 1;
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                    if s.style == Style::Bars {
                        bar_x.push(x);
                    }
                }
            }
        }
        if n == 0 {
            return Err(PlotError::EmptyData {
                title: self.title.clone(),
            });
        }
        let mut bar_width = 0.0;
        if !bar_x.is_empty() {
            let n_bar_series = self
                .series
                .iter()
                .filter(|s| s.style == Style::Bars)
                .count();
            bar_x.sort_by(f64::total_cmp);
            bar_x.dedup();
            let dx = bar_x
                .windows(2)
                .map(|w| w[1] - w[0])
                .fold(f64::INFINITY, f64::min);
            let dx = if dx.is_finite() {
                dx
            } else if x1 > x0 {
                x1 - x0
            } else {
                1.0
            };
            bar_width = 0.8 * dx / n_bar_series as f64;
            // Room for the outer half bars, and bars start at zero.
            x0 -= 0.5 * dx;
            x1 += 0.5 * dx;
            if !self.log_y {
                y0 = y0.min(0.0);
                y1 = y1.max(0.0);
            }
        }
        let all_lines = self.series.iter().all(|s| s.style == Style::Line);
        let x_margin = if all_lines && x1 > x0 { 0.0 } else { 0.03 };
        let x = match self.x_range {
            Some(r) => check_range(&self.title, "x", r, self.log_x)?,
            None if !bar_x.is_empty() => pad_linear(x0, x1, 0.0),
            None if self.log_x => pad_log_margin(x0, x1, x_margin),
            None => {
                let (a, b) = floor_span(x0, x1, 1e-6 * x0.abs().max(x1.abs()));
                pad_linear(a, b, x_margin)
            }
        };
        let y = match self.y_range {
            Some(r) => check_range(&self.title, "y", r, self.log_y)?,
            None if self.log_y => pad_log(y0, y1),
            None => {
                let floor = self.min_y_span.max(1e-6 * y0.abs().max(y1.abs()));
                let (a, b) = floor_span(y0, y1, floor);
                pad_linear(a, b, self.y_margin)
            }
        };
        Ok(Extent { x, y, bar_width })
    }

    /// The x and y axes of a plot `w` × `h` px.
    fn axes(&self, ext: &Extent, (w, h): (u32, u32)) -> (AxisMap, AxisMap) {
        let n_x = ((w as usize).saturating_sub(120) / 110).clamp(3, 10);
        let n_y = ((h as usize).saturating_sub(100) / 60).clamp(3, 8);
        let xa = if self.log_x {
            AxisMap::log(ext.x.0, ext.x.1, n_x)
        } else {
            AxisMap::linear(ext.x.0, ext.x.1, n_x, self.x_tick_step)
        };
        let ya = if self.log_y {
            // Label every decade when they fit at all.
            let decades = (ext.y.1 / ext.y.0).log10().round().max(1.0) as usize;
            AxisMap::log(ext.y.0, ext.y.1, n_y.max((decades + 1).min(12)))
        } else {
            AxisMap::linear(ext.y.0, ext.y.1, n_y, None)
        };
        (xa, ya)
    }

    /// Labelled series that have at least one drawable point, in drawing order.
    fn legend_entries(&self) -> Vec<Entry> {
        self.series
            .iter()
            .enumerate()
            .filter(|(_, s)| {
                !s.label.is_empty() && s.x.iter().zip(&s.y).any(|(x, y)| self.drawable(*x, *y))
            })
            .map(|(i, s)| (s.label.clone(), s.style, palette(s.color.unwrap_or(i))))
            .collect()
    }

    /// Width and height of the legend box for `entries` [px].
    fn legend_size<DB: DrawingBackend>(
        area: &DrawingArea<DB, Shift>,
        entries: &[Entry],
    ) -> (i32, i32) {
        let w = entries
            .iter()
            .map(|e| text_width(area, &e.0, LEGEND_PX))
            .max()
            .unwrap_or(0);
        (w as i32 + 28 + 24, entries.len() as i32 * LEGEND_ROW + 12)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let ext = self.extent()?;
        let entries = self.legend_entries();
        let outside = self.legend == Legend::Right && entries.len() > 1;
        let legend_w = if outside {
            Self::legend_size(area, &entries).0 as u32 + 12
        } else {
            0
        };
        let (w, h) = area.dim_in_pixel();
        let (xa, ya) = self.axes(&ext, (w.saturating_sub(legend_w), h));
        let mut builder = ChartBuilder::on(area);
        builder
            .margin_top(8)
            .margin_right(24 + legend_w)
            .margin_left(8)
            .margin_bottom(6)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(y_label_area(area, &ya));
        if !self.title.is_empty() {
            builder.caption(&self.title, bold_font(TITLE_PX));
        }
        let mut chart = builder
            .build_cartesian_2d(coord(&xa), coord(&ya))
            .map_err(render_err)?;
        draw_mesh(&mut chart, (&xa, &ya), (&self.x_label, &self.y_label), true)?;
        let occ = self.draw_series(&mut chart, &ext, (&xa, &ya))?;
        if entries.len() < 2 {
            return Ok(());
        }
        if outside {
            let (px, py) = chart.plotting_area().get_pixel_range();
            let (bx, by) = area.get_base_pixel();
            return draw_legend_box(area, (px.end - bx + 12, py.start - by), &entries);
        }
        let corner = match self.legend {
            Legend::Auto => occ.emptiest_corner(Self::legend_size(area, &entries), 10),
            other => other,
        };
        let pos = match corner {
            Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
            Legend::LowerRight => SeriesLabelPosition::LowerRight,
            Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
            Legend::Hidden => return Ok(()),
            _ => SeriesLabelPosition::UpperRight,
        };
        chart
            .configure_series_labels()
            .position(pos)
            .margin(10)
            .legend_area_size(28)
            .label_font(font(LEGEND_PX))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .draw()
            .map_err(render_err)
    }

    /// Draws every series; returns where data was drawn (for the legend placement).
    fn draw_series<DB: DrawingBackend>(
        &self,
        chart: &mut Chart<'_, DB>,
        ext: &Extent,
        (xa, ya): (&AxisMap, &AxisMap),
    ) -> Result<Occupancy, PlotError> {
        let (px_range, py_range) = chart.plotting_area().get_pixel_range();
        let mut occ = Occupancy::new(px_range.clone(), py_range.clone());
        let mut ctx = SeriesContext {
            grid: PixelGrid::new(px_range, py_range),
            bars: self
                .series
                .iter()
                .filter(|s| s.style == Style::Bars)
                .count(),
            bar_index: 0,
            bar_width: ext.bar_width,
            bar_base: if self.log_y {
                ya.lo
            } else {
                0f64.clamp(ya.lo, ya.hi)
            },
        };
        for (i, s) in self.series.iter().enumerate() {
            let color = palette(s.color.unwrap_or(i));
            let pts: Vec<Option<(f64, f64)>> =
                s.x.iter()
                    .zip(&s.y)
                    .map(|(&x, &y)| Some((xa.map(x)?, ya.map(y)?)))
                    .collect();
            let mut labelled = false;
            let mut draw = |chart: &mut Chart<'_, DB>, style: Style| match style {
                Style::Line | Style::LineMarkers => {
                    draw_lines(chart, &pts, s, color, &mut occ, &mut labelled)
                }
                Style::Markers => draw_markers(chart, &pts, s, color, &mut occ, &mut labelled),
                Style::Dots => draw_dots(
                    chart,
                    &pts,
                    (s, color),
                    &mut ctx.grid,
                    &mut occ,
                    &mut labelled,
                ),
                Style::Bars => ctx.draw_bars(chart, &pts, (s, color), &mut occ, &mut labelled),
            };
            draw(chart, s.style)?;
            if s.style == Style::LineMarkers {
                draw(chart, Style::Markers)?;
            }
        }
        Ok(occ)
    }
}

/// What the series of one chart share while they are drawn: the pixel grid of dot clouds and
/// the layout of grouped bars (chart coordinates).
struct SeriesContext {
    grid: PixelGrid,
    bars: usize,
    bar_index: usize,
    bar_width: f64,
    bar_base: f64,
}

fn draw_lines<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    pts: &[Option<(f64, f64)>],
    s: &Series,
    color: RGBColor,
    occ: &mut Occupancy,
    labelled: &mut bool,
) -> Result<(), PlotError> {
    for run in finite_runs(pts) {
        let run: Vec<(f64, f64)> = pts[run].iter().flatten().copied().collect();
        let px: Vec<(i32, i32)> = run.iter().map(|p| chart.backend_coord(p)).collect();
        let thinned = thin_line(&run, &px);
        let tp: Vec<(i32, i32)> = thinned.iter().map(|p| chart.backend_coord(p)).collect();
        tp.windows(2).for_each(|w| occ.mark_segment(w[0], w[1]));
        let a = chart
            .draw_series(LineSeries::new(thinned, color.stroke_width(2)))
            .map_err(render_err)?;
        attach_legend(a, s, color, labelled);
    }
    Ok(())
}

fn draw_markers<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    pts: &[Option<(f64, f64)>],
    s: &Series,
    color: RGBColor,
    occ: &mut Occupancy,
    labelled: &mut bool,
) -> Result<(), PlotError> {
    for p in pts.iter().flatten() {
        occ.mark(chart.backend_coord(p));
    }
    let a = chart
        .draw_series(
            pts.iter()
                .flatten()
                .map(|&p| Circle::new(p, 3, color.filled())),
        )
        .map_err(render_err)?;
    attach_legend(a, s, color, labelled);
    Ok(())
}

/// Dots thinned to one per pixel; sparse clouds (a short sweep) get bigger dots than dense
/// diagrams.
fn draw_dots<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    pts: &[Option<(f64, f64)>],
    (s, color): (&Series, RGBColor),
    grid: &mut PixelGrid,
    occ: &mut Occupancy,
    labelled: &mut bool,
) -> Result<(), PlotError> {
    let mut g = grid.clone();
    let kept: Vec<(f64, f64)> = pts
        .iter()
        .flatten()
        .filter(|p| {
            let q = chart.backend_coord(p);
            g.first_visit(q) && {
                occ.mark(q);
                true
            }
        })
        .copied()
        .collect();
    let r = if kept.len() < 2000 { 2 } else { 1 };
    let a = chart
        .draw_series(kept.into_iter().map(|p| Circle::new(p, r, color.filled())))
        .map_err(render_err)?;
    attach_legend(a, s, color, labelled);
    Ok(())
}

impl SeriesContext {
    /// Vertical bars from the base, grouped side by side with the other bar series.
    fn draw_bars<DB: DrawingBackend>(
        &mut self,
        chart: &mut Chart<'_, DB>,
        pts: &[Option<(f64, f64)>],
        (s, color): (&Series, RGBColor),
        occ: &mut Occupancy,
        labelled: &mut bool,
    ) -> Result<(), PlotError> {
        let off = (self.bar_index as f64 - (self.bars as f64 - 1.0) / 2.0) * self.bar_width;
        let hw = 0.5 * self.bar_width;
        self.bar_index += 1;
        let base = self.bar_base;
        let rects: Vec<[(f64, f64); 2]> = pts
            .iter()
            .flatten()
            .map(|&(x, y)| [(x + off - hw, base), (x + off + hw, y)])
            .collect();
        for r in &rects {
            occ.mark_rect(chart.backend_coord(&r[0]), chart.backend_coord(&r[1]));
        }
        let a = chart
            .draw_series(rects.into_iter().map(|r| Rectangle::new(r, color.filled())))
            .map_err(render_err)?;
        attach_legend(a, s, color, labelled);
        Ok(())
    }
}

/// Draws a legend box for `entries` with its top-left corner at `at` (pixels of `area`).
fn draw_legend_box<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    at: (i32, i32),
    entries: &[Entry],
) -> Result<(), PlotError> {
    let (w, h) = Figure::legend_size(area, entries);
    let (x, y) = at;
    area.draw(&Rectangle::new(
        [(x, y), (x + w, y + h)],
        WHITE.mix(0.85).filled(),
    ))
    .map_err(render_err)?;
    area.draw(&Rectangle::new([(x, y), (x + w, y + h)], BLACK.mix(0.4)))
        .map_err(render_err)?;
    for (i, (label, style, color)) in entries.iter().enumerate() {
        let top = y + 8 + i as i32 * LEGEND_ROW;
        let (kx, ky) = (x + 10, top + LEGEND_PX as i32 / 2);
        let color = *color;
        match style {
            Style::Line | Style::LineMarkers => area.draw(&PathElement::new(
                vec![(kx, ky), (kx + 22, ky)],
                color.stroke_width(3),
            )),
            Style::Markers | Style::Dots => {
                area.draw(&Circle::new((kx + 11, ky), 4, color.filled()))
            }
            Style::Bars => area.draw(&Rectangle::new(
                [(kx + 3, ky - 6), (kx + 19, ky + 6)],
                color.filled(),
            )),
        }
        .map_err(render_err)?;
        area.draw(&Text::new(label.clone(), (kx + 30, top), font(LEGEND_PX)))
            .map_err(render_err)?;
    }
    Ok(())
}

type SeriesAnno<'a, DB> = plotters::chart::SeriesAnno<'a, DB>;

/// Index ranges of maximal runs of consecutive drawable points: a line is broken at a NaN
/// instead of joined across it.
fn finite_runs(pts: &[Option<(f64, f64)>]) -> Vec<Range<usize>> {
    let mut runs = Vec::new();
    let mut start = None;
    for (i, p) in pts.iter().enumerate() {
        match (p.is_some(), start) {
            (true, None) => start = Some(i),
            (false, Some(s0)) => {
                runs.push(s0..i);
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s0) = start {
        runs.push(s0..pts.len());
    }
    runs
}

/// Labels the first drawn part of a series for the legend, with a key matching its style.
fn attach_legend<DB: DrawingBackend>(
    anno: &mut SeriesAnno<'_, DB>,
    s: &Series,
    color: RGBColor,
    labelled: &mut bool,
) {
    if s.label.is_empty() || *labelled {
        return;
    }
    *labelled = true;
    anno.label(s.label.clone());
    match s.style {
        Style::Line | Style::LineMarkers => {
            anno.legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(3))
            });
        }
        Style::Markers | Style::Dots => {
            anno.legend(move |(x, y)| Circle::new((x + 11, y), 4, color.filled()));
        }
        Style::Bars => {
            anno.legend(move |(x, y)| {
                Rectangle::new([(x + 3, y - 6), (x + 19, y + 6)], color.filled())
            });
        }
    }
}

/// Thins a line run without visible change: drops points on the same pixel as the previous
/// kept one, and when x is monotonic and there are many points per pixel column keeps only the
/// first, lowest, highest and last point of each column (M4 decimation).
fn thin_line(run: &[(f64, f64)], px: &[(i32, i32)]) -> Vec<(f64, f64)> {
    let monotonic = run.windows(2).all(|w| w[1].0 >= w[0].0);
    let mut out = Vec::with_capacity(run.len().min(8192));
    if monotonic && run.len() > 2000 {
        let mut i = 0;
        while i < run.len() {
            let col = px[i].0;
            let (mut lo, mut hi, mut j) = (i, i, i);
            while j < run.len() && px[j].0 == col {
                if px[j].1 > px[lo].1 {
                    lo = j; // backend y grows downwards
                }
                if px[j].1 < px[hi].1 {
                    hi = j;
                }
                j += 1;
            }
            let mut idx = [i, lo, hi, j - 1];
            idx.sort_unstable();
            let mut last = usize::MAX;
            for k in idx {
                if k != last {
                    out.push(run[k]);
                    last = k;
                }
            }
            i = j;
        }
    } else {
        let mut last = None;
        for (p, q) in run.iter().zip(px) {
            if last != Some(*q) {
                out.push(*p);
                last = Some(*q);
            }
        }
        // Keep the true end point even if it shares a pixel.
        if out.last() != run.last() {
            out.push(*run.last().unwrap());
        }
    }
    out
}

/// Coarse record of where data was drawn, to place the legend where it hides the least.
struct Occupancy {
    x0: i32,
    y0: i32,
    w: i32,
    h: i32,
    nx: i32,
    ny: i32,
    cells: Vec<bool>,
}

const OCC_CELL: i32 = 6;

impl Occupancy {
    fn new(x: Range<i32>, y: Range<i32>) -> Self {
        let (w, h) = ((x.end - x.start).max(1), (y.end - y.start).max(1));
        let (nx, ny) = (w / OCC_CELL + 1, h / OCC_CELL + 1);
        Occupancy {
            x0: x.start,
            y0: y.start,
            w,
            h,
            nx,
            ny,
            cells: vec![false; (nx * ny) as usize],
        }
    }
    fn mark(&mut self, (x, y): (i32, i32)) {
        let (i, j) = ((x - self.x0) / OCC_CELL, (y - self.y0) / OCC_CELL);
        if x >= self.x0 && y >= self.y0 && i < self.nx && j < self.ny {
            self.cells[(j * self.nx + i) as usize] = true;
        }
    }
    fn mark_segment(&mut self, a: (i32, i32), b: (i32, i32)) {
        let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()) / (OCC_CELL / 2)).clamp(1, 4000);
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let p = (
                a.0 as f64 + t * (b.0 - a.0) as f64,
                a.1 as f64 + t * (b.1 - a.1) as f64,
            );
            self.mark((p.0 as i32, p.1 as i32));
        }
    }
    fn mark_rect(&mut self, a: (i32, i32), b: (i32, i32)) {
        let clamp = |v: i32, lo: i32, n: i32| ((v - lo) / OCC_CELL).clamp(0, n - 1);
        let (i0, i1) = (
            clamp(a.0.min(b.0), self.x0, self.nx),
            clamp(a.0.max(b.0), self.x0, self.nx),
        );
        let (j0, j1) = (
            clamp(a.1.min(b.1), self.y0, self.ny),
            clamp(a.1.max(b.1), self.y0, self.ny),
        );
        for j in j0..=j1 {
            for i in i0..=i1 {
                self.cells[(j * self.nx + i) as usize] = true;
            }
        }
    }
    fn count(&self, x: Range<i32>, y: Range<i32>) -> usize {
        let (i0, i1) = ((x.start - self.x0) / OCC_CELL, (x.end - self.x0) / OCC_CELL);
        let (j0, j1) = ((y.start - self.y0) / OCC_CELL, (y.end - self.y0) / OCC_CELL);
        let mut n = 0;
        for j in j0.max(0)..=j1.min(self.ny - 1) {
            for i in i0.max(0)..=i1.min(self.nx - 1) {
                n += self.cells[(j * self.nx + i) as usize] as usize;
            }
        }
        n
    }
    /// The corner whose legend box of `size` [px], `margin` from the frame, covers least data.
    fn emptiest_corner(&self, size: (i32, i32), margin: i32) -> Legend {
        let (l, r) = (self.x0 + margin, self.x0 + self.w - margin);
        let (t, b) = (self.y0 + margin, self.y0 + self.h - margin);
        let boxes = [
            (Legend::UpperRight, (r - size.0)..r, t..(t + size.1)),
            (Legend::UpperLeft, l..(l + size.0), t..(t + size.1)),
            (Legend::LowerRight, (r - size.0)..r, (b - size.1)..b),
            (Legend::LowerLeft, l..(l + size.0), (b - size.1)..b),
        ];
        let mut best = (usize::MAX, Legend::UpperRight);
        for (pos, x, y) in boxes {
            let n = self.count(x, y);
            if n < best.0 {
                best = (n, pos);
            }
        }
        best.1
    }
}

/// One bit per pixel of the plotting area, for one-point-per-pixel thinning of dot clouds.
#[derive(Clone)]
struct PixelGrid {
    x0: i32,
    y0: i32,
    w: i32,
    h: i32,
    seen: Vec<bool>,
}

impl PixelGrid {
    fn new(x: Range<i32>, y: Range<i32>) -> Self {
        let w = (x.end - x.start).max(1) + 1;
        let h = (y.end - y.start).max(1) + 1;
        PixelGrid {
            x0: x.start,
            y0: y.start,
            w,
            h,
            seen: vec![false; (w * h) as usize],
        }
    }
    /// True the first time a pixel inside the area is visited; false for repeats and outside.
    fn first_visit(&mut self, (x, y): (i32, i32)) -> bool {
        let (i, j) = (x - self.x0, y - self.y0);
        if i < 0 || j < 0 || i >= self.w || j >= self.h {
            return false;
        }
        let k = (j * self.w + i) as usize;
        !std::mem::replace(&mut self.seen[k], true)
    }
}

impl Render for Figure {
    fn validate(&self) -> Result<(), PlotError> {
        self.extent().map(|_| ())
    }
    fn render<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        self.draw(area)
    }
}

impl Render for Panels {
    fn validate(&self) -> Result<(), PlotError> {
        if self.figures.is_empty() {
            return Err(PlotError::EmptyData {
                title: self.title.clone().unwrap_or_default(),
            });
        }
        self.figures.iter().try_for_each(|f| f.validate())
    }
    fn render<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let body = match &self.title {
            Some(t) => area
                .titled(t, bold_font(TITLE_PX + 2.0))
                .map_err(render_err)?,
            None => area.clone(),
        };
        let cells = body.split_evenly((self.rows(), self.columns.max(1)));
        for (f, cell) in self.figures.iter().zip(cells.iter()) {
            f.draw(cell)?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Heatmap rendering
// ---------------------------------------------------------------------------------------------

/// Viridis colour map sampled at 9 points, linearly interpolated; `t` in [0, 1].
fn viridis(t: f64) -> RGBColor {
    const V: [(u8, u8, u8); 9] = [
        (0x44, 0x01, 0x54),
        (0x48, 0x28, 0x78),
        (0x3E, 0x4A, 0x89),
        (0x31, 0x68, 0x8E),
        (0x26, 0x82, 0x8E),
        (0x1F, 0x9E, 0x89),
        (0x35, 0xB7, 0x79),
        (0x6D, 0xCD, 0x59),
        (0xFD, 0xE7, 0x25),
    ];
    let s = t.clamp(0.0, 1.0) * 8.0;
    let i = (s.floor() as usize).min(7);
    let f = s - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
    let (a, b) = (V[i], V[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// `pts` clipped to the box `xr` × `yr`: each segment cut where it leaves the box (segments
/// wholly outside dropped), so that a line drawn over a map stays inside it.
fn clip_polyline(pts: &[(f64, f64)], xr: (f64, f64), yr: (f64, f64)) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        // Liang–Barsky on the segment a + s·(b − a), s ∈ [0, 1].
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut s0, mut s1) = (0.0f64, 1.0f64);
        let mut keep = true;
        for (p, q) in [
            (-dx, a.0 - xr.0),
            (dx, xr.1 - a.0),
            (-dy, a.1 - yr.0),
            (dy, yr.1 - a.1),
        ] {
            if p == 0.0 {
                keep &= q >= 0.0;
            } else if p < 0.0 {
                s0 = s0.max(q / p);
            } else {
                s1 = s1.min(q / p);
            }
        }
        if keep && s0 <= s1 {
            let at = |s: f64| (a.0 + s * dx, a.1 + s * dy);
            if out.last() != Some(&at(s0)) {
                out.push(at(s0));
            }
            out.push(at(s1));
        }
    }
    out
}

/// Cell edges from strictly increasing cell centres (midpoints, ends mirrored).
fn cell_edges(c: &[f64]) -> Vec<f64> {
    if c.len() == 1 {
        return vec![c[0] - 0.5, c[0] + 0.5];
    }
    let mut e = Vec::with_capacity(c.len() + 1);
    e.push(c[0] - 0.5 * (c[1] - c[0]));
    e.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    let n = c.len();
    e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
    e
}

impl Heatmap {
    fn bad(&self, what: String) -> PlotError {
        PlotError::BadGrid {
            title: self.title.clone(),
            what,
        }
    }

    /// Colour range of a continuous map.
    fn color_range(&self) -> Result<(f64, f64), PlotError> {
        if let Some(r) = self.value_range {
            return check_range(&self.title, "colour", r, false);
        }
        let (lo, hi) = self
            .values
            .iter()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        Ok(if hi > lo {
            (lo, hi)
        } else {
            pad_linear(lo, hi, 0.0)
        })
    }

    fn category(&self, v: f64) -> Option<usize> {
        let n = self.categories.as_ref().map_or(0, Vec::len);
        (v.is_finite() && v >= -0.5 && v.round() < n as f64).then(|| v.round() as usize)
    }
}

impl Render for Heatmap {
    fn validate(&self) -> Result<(), PlotError> {
        let (nx, ny) = (self.x.len(), self.y.len());
        if nx == 0 || ny == 0 || self.values.iter().all(|v| !v.is_finite()) {
            return Err(PlotError::EmptyData {
                title: self.title.clone(),
            });
        }
        if self.values.len() != nx * ny {
            return Err(self.bad(format!(
                "{} values for a {ny} (y) × {nx} (x) grid, need {}",
                self.values.len(),
                nx * ny
            )));
        }
        for (name, c, log) in [("x", &self.x, self.log_x), ("y", &self.y, self.log_y)] {
            if c.iter().any(|v| !v.is_finite()) || c.windows(2).any(|w| w[1] <= w[0]) {
                return Err(self.bad(format!(
                    "{name} cell centres must be finite and strictly increasing"
                )));
            }
            if log && c.iter().any(|v| *v <= 0.0) {
                return Err(self.bad(format!("{name} cell centres must be > 0 on a log axis")));
            }
        }
        if let Some(cats) = &self.categories {
            if cats.is_empty() {
                return Err(self.bad("categorical map with no category names".into()));
            }
        } else {
            self.color_range()?;
        }
        Ok(())
    }

    fn render<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let body = if self.title.is_empty() {
            area.clone()
        } else {
            area.titled(&self.title, bold_font(TITLE_PX))
                .map_err(render_err)?
        };
        let (w, h) = body.dim_in_pixel();
        let n_y = ((h as usize).saturating_sub(100) / 60).clamp(3, 8);
        let side_w = self.side_width(area, n_y)?;
        let (main, side) = body.split_horizontally(w.saturating_sub(side_w));
        // Cell edges in chart coordinates (log10 on a log axis: geometric midpoints).
        let chart_of = |c: &[f64], log: bool| -> Vec<f64> {
            c.iter().map(|v| if log { v.log10() } else { *v }).collect()
        };
        let ex = cell_edges(&chart_of(&self.x, self.log_x));
        let ey = cell_edges(&chart_of(&self.y, self.log_y));
        let n_x = ((w.saturating_sub(side_w) as usize).saturating_sub(120) / 110).clamp(3, 10);
        let axis = |e: &[f64], log: bool, n: usize| {
            let (a, b) = (e[0], e[e.len() - 1]);
            if log {
                AxisMap::log(10f64.powf(a), 10f64.powf(b), n)
            } else {
                AxisMap::linear(a, b, n, None)
            }
        };
        let (xa, ya) = (axis(&ex, self.log_x, n_x), axis(&ey, self.log_y, n_y));
        let mut chart = ChartBuilder::on(&main)
            .margin_top(8)
            .margin_left(8)
            .margin_right(12)
            .margin_bottom(6)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(y_label_area(area, &ya))
            .build_cartesian_2d(coord(&xa), coord(&ya))
            .map_err(render_err)?;
        self.draw_cells(&mut chart, &ex, &ey)?;
        draw_mesh(
            &mut chart,
            (&xa, &ya),
            (&self.x_label, &self.y_label),
            false,
        )?;
        self.draw_overlays(
            &mut chart,
            (ex[0], ex[ex.len() - 1]),
            (ey[0], ey[ey.len() - 1]),
        )?;
        match &self.categories {
            Some(cats) => {
                let (_, plot_y) = chart.plotting_area().get_pixel_range();
                draw_categories(&side, plot_y.start - side.get_base_pixel().1, cats)
            }
            None => self.draw_colorbar(&side, side_w, n_y),
        }
    }
}

impl Heatmap {
    /// Width of the colour bar or category legend right of the map [px].
    fn side_width<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        n: usize,
    ) -> Result<u32, PlotError> {
        Ok(match &self.categories {
            Some(c) => {
                c.iter()
                    .map(|s| text_width(area, s, LEGEND_PX))
                    .max()
                    .unwrap_or(40)
                    + 60
            }
            None => {
                let cr = self.color_range()?;
                let cf = TickFormat::for_axis(cr.0, cr.1, n);
                let tick_w = RangedCoordf64::from(cr.0..cr.1)
                    .key_points(n)
                    .into_iter()
                    .map(|v| text_width(area, &cf.format(v), TICK_PX))
                    .max()
                    .unwrap_or(20);
                28 + 8 + tick_w + DESC_PX as u32 + 24
            }
        })
    }

    /// Draws the overlay lines, clipped to the map, each labelled at its last point inside.
    fn draw_overlays<DB: DrawingBackend>(
        &self,
        chart: &mut Chart<'_, DB>,
        xr: (f64, f64),
        yr: (f64, f64),
    ) -> Result<(), PlotError> {
        let to_chart = |v: f64, log: bool| if log { v.log10() } else { v };
        for o in &self.overlays {
            let pts: Vec<(f64, f64)> = o
                .points
                .iter()
                .filter(|(x, y)| !(self.log_x && *x <= 0.0 || self.log_y && *y <= 0.0))
                .map(|&(x, y)| (to_chart(x, self.log_x), to_chart(y, self.log_y)))
                .collect();
            let inside = |p: &(f64, f64)| p.0 >= xr.0 && p.0 <= xr.1 && p.1 >= yr.0 && p.1 <= yr.1;
            let clipped = clip_polyline(&pts, xr, yr);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    clipped.clone(),
                    WHITE.mix(0.85).stroke_width(2),
                )))
                .map_err(render_err)?;
            if let Some(&(x, y)) = clipped.iter().rev().find(|p| inside(p)) {
                use plotters::style::text_anchor::{HPos, Pos, VPos};
                let style = font(LEGEND_PX)
                    .color(&WHITE)
                    .pos(Pos::new(HPos::Right, VPos::Top));
                chart
                    .draw_series(std::iter::once(Text::new(o.label.clone(), (x, y), style)))
                    .map_err(render_err)?;
            }
        }
        Ok(())
    }

    /// Fills every cell between the chart-coordinate edges `ex`, `ey`.
    fn draw_cells<DB: DrawingBackend>(
        &self,
        chart: &mut Chart<'_, DB>,
        ex: &[f64],
        ey: &[f64],
    ) -> Result<(), PlotError> {
        let crange = if self.categories.is_none() {
            self.color_range()?
        } else {
            (0.0, 1.0)
        };
        let nx = self.x.len();
        chart
            .draw_series(self.values.iter().enumerate().map(|(k, &v)| {
                let (ix, iy) = (k % nx, k / nx);
                let c = match &self.categories {
                    Some(_) => self.category(v).map_or(MISSING, palette),
                    None if v.is_finite() => viridis((v - crange.0) / (crange.1 - crange.0)),
                    None => MISSING,
                };
                Rectangle::new([(ex[ix], ey[iy]), (ex[ix + 1], ey[iy + 1])], c.filled())
            }))
            .map_err(render_err)?;
        Ok(())
    }

    fn draw_colorbar<DB: DrawingBackend>(
        &self,
        side: &DrawingArea<DB, Shift>,
        side_w: u32,
        n_y: usize,
    ) -> Result<(), PlotError> {
        let crange = self.color_range()?;
        let cf = TickFormat::for_axis(crange.0, crange.1, n_y);
        let mut bar = ChartBuilder::on(side)
            .margin_top(8)
            .margin_bottom(6)
            .margin_left(4)
            .margin_right(4)
            .x_label_area_size(X_LABEL_AREA)
            .right_y_label_area_size(side_w - 36)
            .build_cartesian_2d(0f64..1f64, crange.0..crange.1)
            .map_err(render_err)?;
        let n = 128;
        let dv = (crange.1 - crange.0) / n as f64;
        bar.draw_series((0..n).map(|i| {
            let v = crange.0 + dv * i as f64;
            Rectangle::new(
                [(0.0, v), (1.0, v + dv)],
                viridis((i as f64 + 0.5) / n as f64).filled(),
            )
        }))
        .map_err(render_err)?;
        let cfmt = |v: &f64| cf.format(*v);
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(n_y)
            .y_label_formatter(&cfmt)
            .y_desc(cf.title(&self.colorbar_label))
            .label_style(font(TICK_PX))
            .axis_desc_style(font(DESC_PX))
            .axis_style(BLACK.mix(0.8))
            .draw()
            .map_err(render_err)
    }
}

/// The legend of a categorical map: one swatch per category, from `top` [px of `side`] down.
fn draw_categories<DB: DrawingBackend>(
    side: &DrawingArea<DB, Shift>,
    top: i32,
    cats: &[String],
) -> Result<(), PlotError> {
    for (i, name) in cats.iter().enumerate() {
        let y = top + 6 + 26 * i as i32;
        side.draw(&Rectangle::new([(6, y), (24, y + 18)], palette(i).filled()))
            .map_err(render_err)?;
        side.draw(&Rectangle::new([(6, y), (24, y + 18)], BLACK.mix(0.5)))
            .map_err(render_err)?;
        side.draw(&Text::new(name.clone(), (32, y + 1), font(LEGEND_PX)))
            .map_err(render_err)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;

    fn png_size(path: &Path) -> (u32, u32) {
        let bytes = std::fs::read(path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG magic bytes");
        let dec = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        (info.width, info.height)
    }

    fn sine(n: usize) -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-4).collect();
        let y = t.iter().map(|t| 2e-5 * (2e3 * t).sin()).collect();
        (t, y)
    }

    #[test]
    fn line_figure_writes_svg_with_text_and_png_of_requested_size() {
        let dir = tempfile::tempdir().unwrap();
        let (t, y) = sine(500);
        let fig = Figure::new("Dynamic transmission error", "time [s]", "DTE [m]")
            .with_series(Series::line("DTE", t.clone(), y.clone()))
            .with_series(Series::markers("samples", t, y).color(1))
            .with_size(800, 500);
        let [svg, png] = fig.save(&dir.path().join("dte")).unwrap();
        assert_eq!(svg, dir.path().join("dte.svg"));
        assert_eq!(png_size(&png), (800, 500));
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("Dynamic transmission error"));
        assert!(text.contains("time [s]"));
        assert!(
            text.contains("DTE [m]"),
            "y title (with scale factor) present"
        );
        assert!(text.contains("×10⁻⁶"), "1e-5 m values are shown scaled");
        assert!(text.contains("samples"), "legend drawn for two series");
        assert!(!text.contains("0.00001"), "no long decimal ticks");
    }

    #[test]
    fn all_nan_figure_is_empty_data_and_writes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let fig = Figure::new("nothing", "x", "y")
            .with_series(Series::line("a", vec![f64::NAN; 4], vec![1.0; 4]))
            .with_series(Series::dots(
                "b",
                vec![1.0, 2.0],
                vec![f64::NAN, f64::INFINITY],
            ));
        let err = fig.save(&dir.path().join("empty")).unwrap_err();
        assert!(
            matches!(err, PlotError::EmptyData { ref title } if title == "nothing"),
            "{err}"
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        let none = Figure::new("no series", "x", "y").save(&dir.path().join("e2"));
        assert!(matches!(none, Err(PlotError::EmptyData { .. })));
    }

    #[test]
    fn length_mismatch_and_bad_range_are_reported() {
        let dir = tempfile::tempdir().unwrap();
        let f =
            Figure::new("m", "x", "y").with_series(Series::line("s", vec![1.0, 2.0], vec![1.0]));
        assert!(matches!(
            f.save(&dir.path().join("m")),
            Err(PlotError::LengthMismatch {
                x_len: 2,
                y_len: 1,
                ..
            })
        ));
        let f = Figure::new("r", "x", "y")
            .with_series(Series::line("s", vec![1.0, 2.0], vec![1.0, 2.0]))
            .with_log_y(true)
            .with_y_range(0.0, 1.0);
        assert!(matches!(
            f.save(&dir.path().join("r")),
            Err(PlotError::InvalidRange { axis: "y", .. })
        ));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn nan_points_are_skipped_and_log_y_with_zero_does_not_panic() {
        let dir = tempfile::tempdir().unwrap();
        let f: Vec<f64> = (0..200).map(|i| i as f64 * 5.0).collect();
        let a: Vec<f64> = f
            .iter()
            .enumerate()
            .map(|(i, &f)| {
                if i == 0 {
                    0.0
                } else if i == 50 {
                    f64::NAN
                } else {
                    1e-6 / (1.0 + (f - 300.0).powi(2) / 100.0)
                }
            })
            .collect();
        let fig = Figure::new("spectrum", "frequency [Hz]", "amplitude [m]")
            .with_series(Series::line("DTE", f, a))
            .with_log_y(true);
        let [_, png] = fig.save(&dir.path().join("spec.v1")).unwrap();
        assert_eq!(
            png,
            dir.path().join("spec.v1.png"),
            "dots in the stem are kept"
        );
        assert_eq!(png_size(&png), (960, 600));
    }

    #[test]
    fn heatmap_continuous_and_categorical_and_panels_write_files() {
        let dir = tempfile::tempdir().unwrap();
        let x: Vec<f64> = (0..30).map(|i| 0.5 + i as f64 * 0.05).collect();
        let y: Vec<f64> = (0..20).map(|j| j as f64 * 1e-6).collect();
        let v: Vec<f64> = (0..600)
            .map(|k| ((k % 30) as f64 * 0.3).sin() * (k / 30) as f64)
            .collect();
        let hm = Heatmap::new("amplitude", "Ω/ω_n [-]", "e [m]", x.clone(), y.clone(), v)
            .with_colorbar_label("rms DTE [µm]");
        let [svg, png] = hm.save(&dir.path().join("hm")).unwrap();
        assert!(svg.exists());
        assert_eq!(png_size(&png), (960, 700));
        let mut cat: Vec<f64> = (0..600).map(|k| ((k % 30) / 10) as f64).collect();
        cat[7] = f64::NAN;
        let regimes = Heatmap::new("regimes", "Ω/ω_n [-]", "e [m]", x, y, cat).with_categories([
            "no impact",
            "single-sided",
            "double-sided",
        ]);
        let [svg, _] = regimes.save(&dir.path().join("reg")).unwrap();
        assert!(std::fs::read_to_string(svg)
            .unwrap()
            .contains("double-sided"));

        let (t, d) = sine(3000);
        let full = Figure::new("full record", "time [s]", "DTE [m]").with_series(Series::line(
            "",
            t.clone(),
            d.clone(),
        ));
        let zoom = full.clone().with_x_range(0.1, 0.12);
        let p = Panels::stacked(vec![full, zoom]).with_title("DTE");
        let [_, png] = p.save(&dir.path().join("panels")).unwrap();
        assert_eq!(png_size(&png), (960, 2 * 430 + 40));
        assert!(matches!(
            Panels::new(2).save(&dir.path().join("none")),
            Err(PlotError::EmptyData { .. })
        ));
    }

    #[test]
    fn bad_heatmap_grid_is_reported() {
        let hm = Heatmap::new("g", "x", "y", vec![1.0, 2.0], vec![1.0, 1.0], vec![0.0; 4]);
        assert!(matches!(hm.validate(), Err(PlotError::BadGrid { .. })));
        let hm = Heatmap::new("g", "x", "y", vec![1.0, 2.0], vec![1.0], vec![0.0; 3]);
        assert!(matches!(hm.validate(), Err(PlotError::BadGrid { .. })));
    }

    #[test]
    fn tick_format_is_short_for_micrometre_and_large_values() {
        let f = TickFormat::for_axis(-2.2e-5, 2.2e-5, 8);
        assert_eq!(f.exp, -6);
        assert_eq!(f.format(1e-5), "10");
        assert_eq!(f.format(0.0), "0");
        let f = TickFormat::for_axis(0.0, 1.0, 6);
        assert_eq!((f.exp, f.format(0.2)), (0, "0.2".to_string()));
        let f = TickFormat::for_axis(0.0, 2.5e8, 6);
        assert_eq!(f.exp, 6);
    }

    #[test]
    fn a_combining_dot_is_drawn_above_its_letter() {
        use ab_glyph::Font;
        let style = plotters_backend::FontStyle::Normal;
        let (g, w) = layout_glyphs("δ̇ [m/s]", style, 17.0, 12.0);
        let (plain, w0) = layout_glyphs("δ [m/s]", style, 17.0, 12.0);
        assert_eq!(
            (g.len(), w),
            (plain.len() + 1, w0),
            "the mark takes no room"
        );
        let font = dejavu_ref(style);
        let ink = |g: &ab_glyph::Glyph| font.outline_glyph(g.clone()).unwrap().px_bounds();
        let (base, dot) = (ink(&g[0]), ink(&g[1]));
        assert!(dot.max.y < base.min.y, "dot {dot:?} above δ {base:?}");
        assert!(dot.min.x >= base.min.x && dot.max.x <= base.max.x);
    }

    #[test]
    fn line_thinning_keeps_column_extremes() {
        let run: Vec<(f64, f64)> = (0..10_000)
            .map(|i| (i as f64, if i == 5_000 { 9.0 } else { (i % 7) as f64 }))
            .collect();
        // 100 pixel columns.
        let to_px = |p: &(f64, f64)| ((p.0 / 100.0) as i32, (-p.1 * 10.0) as i32);
        let px: Vec<(i32, i32)> = run.iter().map(to_px).collect();
        let thin = thin_line(&run, &px);
        assert!(thin.len() <= 400, "{}", thin.len());
        assert!(thin.contains(&(5_000.0, 9.0)), "spike kept");
        assert_eq!(thin.first(), run.first());
        assert_eq!(thin.last(), run.last());
    }

    #[test]
    fn bifurcation_scatter_of_200k_dots_renders_quickly() {
        let dir = tempfile::tempdir().unwrap();
        let mut x = Vec::with_capacity(200_000);
        let mut y = Vec::with_capacity(200_000);
        for i in 0..400 {
            let r = 2.8 + 1.2 * i as f64 / 399.0;
            let mut v = 0.5;
            for _ in 0..200 {
                v = r * v * (1.0 - v);
            }
            for _ in 0..500 {
                v = r * v * (1.0 - v);
                x.push(r);
                y.push(v);
            }
        }
        let fig = Figure::new("logistic map", "r [-]", "x [-]").with_series(Series::dots("", x, y));
        let t0 = std::time::Instant::now();
        fig.save(&dir.path().join("bif")).unwrap();
        let dt = t0.elapsed();
        // Generous bound for an unoptimised debug build on a loaded machine.
        assert!(dt.as_secs_f64() < 3.0, "took {dt:?}");
    }

    /// Renders one figure of each kind into /tmp/plot-examples for visual inspection:
    /// `cargo test --lib output::plot::tests::gallery -- --ignored`.
    #[test]
    #[ignore]
    fn gallery() {
        let out = Path::new("/tmp/plot-examples");
        let (t, d) = sine(20_000);
        let d: Vec<f64> = t
            .iter()
            .zip(&d)
            .map(|(t, d)| d + 4e-6 * (2.4e4 * t).sin() + 1e-5)
            .collect();
        Figure::new("Dynamic transmission error", "time [s]", "DTE [m]")
            .with_series(Series::line("DTE", t.clone(), d.clone()))
            .with_series(Series::line("static", vec![0.0, 2.0], vec![1e-5, 1e-5]))
            .save(&out.join("time_history"))
            .unwrap();
        let full = Figure::new("full record", "time [s]", "DTE [µm]").with_series(Series::line(
            "",
            t.clone(),
            d.iter().map(|v| v * 1e6).collect::<Vec<_>>(),
        ));
        let zoom = full.clone().with_x_range(1.0, 1.05);
        let zoom = Figure {
            title: "zoom".into(),
            ..zoom
        };
        Panels::stacked(vec![full, zoom])
            .with_title("DTE, full record and zoom")
            .save(&out.join("panels"))
            .unwrap();

        let f: Vec<f64> = (0..2000).map(|i| i as f64 * 2.5).collect();
        let a: Vec<f64> = f
            .iter()
            .map(|&f| {
                1e-9 + [
                    (800.0, 1e-5),
                    (1600.0, 2e-6),
                    (2400.0, 5e-7),
                    (1234.0, 3e-8),
                ]
                .iter()
                .map(|(c, h)| h / (1.0 + ((f - c) / 5.0).powi(2)))
                .sum::<f64>()
            })
            .collect();
        Figure::new("DTE spectrum", "frequency [Hz]", "amplitude [m]")
            .with_series(Series::line("DTE", f, a))
            .with_log_y(true)
            .save(&out.join("spectrum"))
            .unwrap();

        let phase: Vec<f64> = (0..12).map(|i| i as f64 * 30.0).collect();
        let mx: Vec<f64> = phase
            .iter()
            .map(|p| 12.0 + 3.0 * (p.to_radians()).cos())
            .collect();
        let mn: Vec<f64> = phase
            .iter()
            .map(|p| -4.0 + 2.0 * (p.to_radians()).sin())
            .collect();
        Figure::new(
            "DTE extremes vs eccentricity phase",
            "phase [deg]",
            "DTE [µm]",
        )
        .with_series(Series::bars("max", phase.clone(), mx))
        .with_series(Series::bars("min", phase, mn))
        .save(&out.join("bars"))
        .unwrap();

        let mut bx = Vec::new();
        let mut by = Vec::new();
        for i in 0..400 {
            let r = 2.8 + 1.2 * i as f64 / 399.0;
            let mut v = 0.5;
            for _ in 0..300 {
                v = r * v * (1.0 - v);
            }
            for _ in 0..500 {
                v = r * v * (1.0 - v);
                bx.push(r);
                by.push(v * 3e-5);
            }
        }
        Figure::new(
            "Bifurcation diagram",
            "Ω/ω_n [-]",
            "DTE at Poincaré section [m]",
        )
        .with_series(Series::dots("", bx, by))
        .save(&out.join("bifurcation"))
        .unwrap();

        let w: Vec<f64> = (0..200).map(|i| 0.5 + i as f64 * 0.005).collect();
        let up: Vec<f64> = w
            .iter()
            .map(|w| 1.0 / ((1.0 - w * w).powi(2) + 0.01).sqrt())
            .collect();
        let down: Vec<f64> = w
            .iter()
            .map(|w| 0.9 / ((1.05 - w * w).powi(2) + 0.012).sqrt())
            .collect();
        Figure::new("Frequency response", "Ω/ω_n [-]", "rms DTE [µm]")
            .with_series(Series::new("sweep up", w.clone(), up, Style::LineMarkers))
            .with_series(Series::new("sweep down", w, down, Style::LineMarkers))
            .save(&out.join("frequency_response"))
            .unwrap();

        let th: Vec<f64> = (0..5000).map(|i| i as f64 * 0.01).collect();
        let px: Vec<f64> = th
            .iter()
            .map(|t| 2e-5 * t.sin() + 5e-6 * (3.1 * t).sin())
            .collect();
        let pv: Vec<f64> = th
            .iter()
            .map(|t| 2e-2 * t.cos() + 1.5e-2 * (3.1 * t).cos())
            .collect();
        let sx: Vec<f64> = px.iter().step_by(63).copied().collect();
        let sv: Vec<f64> = pv.iter().step_by(63).copied().collect();
        Figure::new(
            "Phase portrait and Poincaré map",
            "DTE [m]",
            "DTE rate [m/s]",
        )
        .with_series(Series::line("orbit", px, pv).color(5))
        .with_series(Series::markers("Poincaré", sx, sv).color(1))
        .save(&out.join("phase_portrait"))
        .unwrap();

        let x: Vec<f64> = (0..80).map(|i| 0.5 + i as f64 * 0.0125).collect();
        let y: Vec<f64> = (0..50).map(|j| j as f64 * 2e-6).collect();
        let v: Vec<f64> = (0..4000)
            .map(|k| {
                let (xi, yi) = (x[k % 80], y[k / 80]);
                let r = (xi - 1.0).abs() * 10.0 - yi * 2e5;
                if r > 2.0 {
                    0.0
                } else if r > 0.0 {
                    1.0
                } else {
                    2.0
                }
            })
            .collect();
        Heatmap::new(
            "Impact regimes",
            "Ω/ω_n [-]",
            "eccentricity e [m]",
            x.clone(),
            y.clone(),
            v.clone(),
        )
        .with_categories(["no impact", "single-sided impact", "double-sided impact"])
        .save(&out.join("regime_map"))
        .unwrap();
        let amp: Vec<f64> = (0..4000)
            .map(|k| 1e-5 / (((x[k % 80] - 1.0) * 8.0).powi(2) + 0.1 + y[k / 80] * 1e4))
            .collect();
        Heatmap::new("rms DTE", "Ω/ω_n [-]", "eccentricity e [m]", x, y, amp)
            .with_colorbar_label("rms DTE [m]")
            .save(&out.join("amplitude_map"))
            .unwrap();

        let ang: Vec<f64> = (0..=720).map(|i| i as f64 * 0.05).collect();
        let k: Vec<f64> = ang
            .iter()
            .map(|a| if (a % 20.0) < 7.2 { 5.8e8 } else { 3.6e8 })
            .collect();
        Figure::new("Mesh stiffness", "pinion angle [deg]", "k_m [N/m]")
            .with_series(Series::line("k_m", ang, k))
            .save(&out.join("stiffness"))
            .unwrap();
    }
}
