//! SAR image panels as PNG, drawn with plotters on its bitmap backend: heatmaps in dB with
//! axes in metres, "nice" tick labels, a shared colour bar, titles and object markers; and
//! what the line plots ([`crate::plot`]) share with them: the colour map, the ticks, the
//! text (module `text`: a TrueType font) and the collision-avoiding placement of labels.
//!
//! Geometry: each panel keeps its true aspect ratio (metres per pixel are equal horizontally
//! and vertically), the larger plot dimension is [`TARGET_PLOT_PX`] pixels, larger vertical
//! coordinates are drawn at the top and larger horizontal coordinates at the right. Each data
//! sample is the centre of a cell, so the plotted area extends half a cell beyond the first
//! and last sample centres. Pixels are bilinearly interpolated (in dB, after clamping to the
//! colour range); NaN samples are drawn grey. The colour map is matplotlib's viridis (256
//! entries). Markers are white open circles with a centre cross, outlined in black, drawn
//! clipped to the plot; their labels (white with a black halo) are placed inside the plot
//! where they cover no other label or marker (`place_label`).

pub(crate) mod text;

use image::{Rgb, RgbImage};
use plotters::coord::Shift;
use plotters::prelude::{
    BLACK, BitMapBackend, BitMapElement, Circle, Color, DrawingArea, IntoDrawingArea, PathElement,
    RGBColor, Rectangle, WHITE,
};
use std::path::{Path, PathBuf};
use text::TextStyle;

/// Size in pixels of the larger plot dimension of each panel (the other follows the aspect).
pub const TARGET_PLOT_PX: u32 = 600;

/// Largest canvas width or height (px) [`render`] will allocate.
pub const MAX_CANVAS_PX: u32 = 16_384;

/// Line height (px) of tick labels, axis titles and panel titles.
pub(crate) const TEXT_PX: f32 = 18.0;
/// Line height (px) of marker labels.
const MARKER_TEXT_PX: f32 = 17.0;
/// Generic padding around plot elements (px).
const PAD: i64 = 10;
/// Tick mark length (px).
const TICK_LEN: i64 = 6;
/// Gap between a tick mark and its label (px).
const TICK_GAP: i64 = 4;
/// Width of the colour bar (px).
const BAR_W: i64 = 22;
/// Minimum height of the colour bar (px), so its ticks stay readable next to flat panels.
const MIN_BAR_H: i64 = 160;
/// Radius of a marker circle (px).
const MARKER_R: i32 = 8;
/// Half the size of the square a marker symbol covers, outline included (px).
const MARKER_REACH: i64 = MARKER_R as i64 + 3;

/// Colour of NaN samples.
const NAN_GREY: Rgb<u8> = Rgb([128, 128, 128]);

/// One heatmap panel.
#[derive(Debug, Clone, Copy)]
pub struct Heatmap<'a> {
    /// Values in dB, row-major: `values_db[r * cols + c]`. NaN draws grey; infinities saturate.
    pub values_db: &'a [f32],
    /// Number of rows (vertical samples).
    pub rows: usize,
    /// Number of columns (horizontal samples).
    pub cols: usize,
    /// Horizontal world coordinate (m) of the centre of column 0 and of column `cols - 1`.
    /// With a single column, the midpoint is its centre and the cell is as wide as a row is
    /// tall (1 m if there is also a single row).
    pub h_range_m: (f64, f64),
    /// Vertical world coordinate (m) of the centre of row 0 and of row `rows - 1`. Larger
    /// vertical coordinates are drawn at the top, so row 0 is at the bottom if
    /// `v_range_m.0 < v_range_m.1`. A single row is treated like a single column.
    pub v_range_m: (f64, f64),
    /// Label under the horizontal axis, e.g. `"y [m]"`.
    pub h_label: &'a str,
    /// Label left of the vertical axis (drawn rotated, reading upwards), e.g. `"z [m]"`.
    pub v_label: &'a str,
    /// Title above the panel (any character of the font: é, ∞, σ, µ, ...).
    pub title: &'a str,
    /// Colour scale limits (dB): values <= `.0` get the lowest colour, >= `.1` the highest.
    /// Must be finite with `.0 < .1`.
    pub db_range: (f32, f32),
    /// Markers: (horizontal m, vertical m, label), drawn as white open circles with a dark
    /// outline and the label beside them. Markers outside the plot or non-finite are skipped.
    pub markers: &'a [(f64, f64, String)],
    /// An RGB panel instead: three planes in dB, each shaped like `values_db`, drawn as the
    /// red, green and blue intensities (black at `db_range.0`, full at `db_range.1`); the
    /// colour bar is then a grey ramp (a channel's intensity), and `values_db` only sets
    /// the shape.
    pub rgb_db: Option<[&'a [f32]; 3]>,
}

/// Errors from [`render`] and [`save_png`].
#[derive(Debug, thiserror::Error)]
pub enum RasterError {
    /// No panels were given.
    #[error("no panels to render")]
    NoPanels,
    /// A panel has zero rows or zero columns.
    #[error("panel {panel}: empty image ({rows} rows x {cols} columns)")]
    Empty {
        /// Index of the panel in the slice passed to [`render`].
        panel: usize,
        /// Rows of the panel.
        rows: usize,
        /// Columns of the panel.
        cols: usize,
    },
    /// `values_db.len()` is not `rows * cols`.
    #[error("panel {panel}: expected {expected} values (rows x cols), got {got}")]
    ShapeMismatch {
        /// Index of the panel in the slice passed to [`render`].
        panel: usize,
        /// `rows * cols` (saturating).
        expected: usize,
        /// `values_db.len()`.
        got: usize,
    },
    /// A range (or a quantity derived from it, such as the extent) is NaN or infinite.
    #[error("panel {panel}: the {axis} range is not finite")]
    NonFiniteRange {
        /// Index of the panel in the slice passed to [`render`].
        panel: usize,
        /// Which range: `"horizontal"`, `"vertical"` or `"dB"`.
        axis: &'static str,
    },
    /// A range is empty: `lo >= hi` for the dB range, or first and last sample coincide.
    #[error("panel {panel}: the {axis} range is empty")]
    DegenerateRange {
        /// Index of the panel in the slice passed to [`render`].
        panel: usize,
        /// Which range: `"horizontal"`, `"vertical"` or `"dB"`.
        axis: &'static str,
    },
    /// The canvas would exceed [`MAX_CANVAS_PX`] in width or height (e.g. a huge title).
    #[error("image would be too large: {width} x {height} px")]
    TooLarge {
        /// Required width (px).
        width: u64,
        /// Required height (px).
        height: u64,
    },
    /// Drawing failed (the font could not be read, or plotters refused an element).
    #[error("drawing the image: {0}")]
    Draw(String),
    /// Encoding or writing the PNG failed.
    #[error("cannot write PNG {}", path.display())]
    Write {
        /// Destination path.
        path: PathBuf,
        /// Underlying encoder or I/O error.
        #[source]
        source: image::ImageError,
    },
}

impl From<text::FontError> for RasterError {
    fn from(e: text::FontError) -> Self {
        Self::Draw(e.to_string())
    }
}

impl From<text::TextError> for RasterError {
    fn from(e: text::TextError) -> Self {
        Self::Draw(e.to_string())
    }
}

/// A plotters drawing area on an RGB buffer.
pub(crate) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// A plotters error as text (its types carry the backend's lifetime).
pub(crate) fn draw_error(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// Pixel coordinate for plotters (saturating).
pub(crate) fn px(v: i64) -> i32 {
    i32::try_from(v).unwrap_or(if v < 0 { i32::MIN } else { i32::MAX })
}

/// Run `draw` on a white `width` x `height` canvas and return the picture.
pub(crate) fn canvas<E: From<String>>(
    width: u32,
    height: u32,
    draw: impl FnOnce(&Area<'_>) -> Result<(), E>,
) -> Result<RgbImage, E> {
    let len = (width as usize)
        .saturating_mul(height as usize)
        .saturating_mul(3);
    let mut buf = vec![255_u8; len];
    {
        let root = BitMapBackend::with_buffer_and_format(&mut buf, (width, height))
            .map_err(|e| E::from(draw_error(e)))?
            .into_drawing_area();
        draw(&root)?;
        root.present().map_err(|e| E::from(draw_error(e)))?;
    }
    RgbImage::from_raw(width, height, buf)
        .ok_or_else(|| E::from("canvas buffer of the wrong size".to_owned()))
}

impl From<String> for RasterError {
    fn from(e: String) -> Self {
        Self::Draw(e)
    }
}

/// Render panels side by side, left to right, with a colour bar labelled "dB" at the right.
///
/// Consecutive panels with the same `db_range` share one colour bar (the usual case: a single
/// bar at the far right); if the range changes between panels, each run of equal ranges gets
/// its own bar, so no panel is shown against a wrong scale. Each panel has its own axes, ticks,
/// labels, title and markers, and keeps its true aspect ratio with its larger plot dimension at
/// [`TARGET_PLOT_PX`] pixels.
pub fn render(panels: &[Heatmap<'_>]) -> Result<RgbImage, RasterError> {
    let layout = layout(panels)?;
    let (width, height) = (
        u32::try_from(layout.width).unwrap_or(u32::MAX),
        u32::try_from(layout.height).unwrap_or(u32::MAX),
    );
    canvas(width, height, |root| {
        for (panel, lay) in panels.iter().zip(&layout.panels) {
            draw_panel(root, panel, lay)?;
        }
        for bar in &layout.bars {
            draw_colour_bar(root, bar)?;
        }
        Ok::<(), RasterError>(())
    })
}

/// [`render`] and save the result as a PNG file at `path`.
pub fn save_png(panels: &[Heatmap<'_>], path: &Path) -> Result<(), RasterError> {
    let img = render(panels)?;
    img.save_with_format(path, image::ImageFormat::Png)
        .map_err(|source| RasterError::Write {
            path: path.to_path_buf(),
            source,
        })
}

// ---------------------------------------------------------------------------------------------
// Geometry and layout
// ---------------------------------------------------------------------------------------------

/// Axis-aligned pixel rectangle; `x`/`y` inclusive, `right`/`bottom` exclusive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Rect {
    pub(crate) x: i64,
    pub(crate) y: i64,
    pub(crate) w: i64,
    pub(crate) h: i64,
}

impl Rect {
    pub(crate) const fn new(x: i64, y: i64, w: i64, h: i64) -> Self {
        Self { x, y, w, h }
    }

    pub(crate) fn right(self) -> i64 {
        self.x.saturating_add(self.w)
    }

    pub(crate) fn bottom(self) -> i64 {
        self.y.saturating_add(self.h)
    }

    /// Whether the two rectangles share a pixel.
    pub(crate) fn intersects(self, o: Self) -> bool {
        self.x < o.right() && o.x < self.right() && self.y < o.bottom() && o.y < self.bottom()
    }

    /// Whether `self` lies wholly inside `outer`.
    pub(crate) fn inside(self, outer: Self) -> bool {
        self.x >= outer.x
            && self.y >= outer.y
            && self.right() <= outer.right()
            && self.bottom() <= outer.bottom()
    }

    /// Whether the pixel (`x`, `y`) is in the rectangle.
    pub(crate) fn contains(self, x: i64, y: i64) -> bool {
        x >= self.x && x < self.right() && y >= self.y && y < self.bottom()
    }

    /// Square of half-size `r` around (`cx`, `cy`).
    pub(crate) fn around(cx: i64, cy: i64, r: i64) -> Self {
        Self {
            x: cx - r,
            y: cy - r,
            w: 2 * r + 1,
            h: 2 * r + 1,
        }
    }

    /// Corners for plotters: top-left and bottom-right pixel, both inclusive.
    pub(crate) fn corners(self) -> [(i32, i32); 2] {
        [
            (px(self.x), px(self.y)),
            (px(self.right() - 1), px(self.bottom() - 1)),
        ]
    }
}

/// Where a label of `size` (w, h) px goes near the point `at`: the best box that lies inside
/// `bounds` and overlaps none of `taken`, or `None` if there is none.
///
/// Candidates sit right, left, above and below the point and on the four diagonals, `gap` px
/// from it, then on rings 2, 3, ... [`LABEL_RINGS`] gaps out; a candidate that crosses the edge
/// of `bounds` is slid back inside (so a label next to the frame moves inward instead of being
/// clipped). Among the free candidates the one with the lowest cost wins: its distance from
/// the point plus `penalty(box)` (e.g. how much of a curve it would cover), ties in the order
/// above.
pub(crate) fn place_label(
    bounds: Rect,
    at: (i64, i64),
    size: (i64, i64),
    gap: i64,
    taken: &[Rect],
    penalty: impl Fn(Rect) -> f64,
) -> Option<Rect> {
    let (w, h) = size;
    if w > bounds.w || h > bounds.h {
        return None;
    }
    let (cx, cy) = at;
    let mut best: Option<(f64, Rect)> = None;
    for ring in 1..=LABEL_RINGS {
        let d = gap * ring;
        let candidates = [
            (cx + d, cy - h / 2),
            (cx - d - w, cy - h / 2),
            (cx - w / 2, cy - d - h),
            (cx - w / 2, cy + d),
            (cx + d * 7 / 10, cy - d * 7 / 10 - h),
            (cx - d * 7 / 10 - w, cy - d * 7 / 10 - h),
            (cx + d * 7 / 10, cy + d * 7 / 10),
            (cx - d * 7 / 10 - w, cy + d * 7 / 10),
        ];
        for (order, (x, y)) in candidates.into_iter().enumerate() {
            let r = Rect::new(
                x.min(bounds.right() - w).max(bounds.x),
                y.min(bounds.bottom() - h).max(bounds.y),
                w,
                h,
            );
            if !r.inside(bounds) || taken.iter().any(|t| t.intersects(r)) {
                continue;
            }
            let dx = (cx - cx.clamp(r.x, r.right() - 1)) as f64;
            let dy = (cy - cy.clamp(r.y, r.bottom() - 1)) as f64;
            let cost = dx.hypot(dy) + penalty(r) + 0.1 * order as f64;
            if best.is_none_or(|(c, _)| cost < c) {
                best = Some((cost, r));
            }
        }
    }
    best.map(|(_, r)| r)
}

/// Rings of candidate positions [`place_label`] tries around a point.
pub(crate) const LABEL_RINGS: i64 = 6;

/// Mapping between sample index and world coordinate along one axis, and the plotted extent.
#[derive(Debug, Clone, Copy)]
struct AxisMap {
    /// World coordinate (m) of sample 0.
    origin: f64,
    /// Signed world step (m) per sample.
    step: f64,
    /// Smallest plotted world coordinate (m): edge of the outermost cell.
    min: f64,
    /// Largest plotted world coordinate (m).
    max: f64,
}

impl AxisMap {
    fn span(&self) -> f64 {
        self.max - self.min
    }
}
/// Signed sample step of an axis with `n` samples, or `None` for a single sample.
fn axis_step(
    n: usize,
    range: (f64, f64),
    panel: usize,
    axis: &'static str,
) -> Result<Option<f64>, RasterError> {
    if !(range.0.is_finite() && range.1.is_finite()) {
        return Err(RasterError::NonFiniteRange { panel, axis });
    }
    if n < 2 {
        return Ok(None);
    }
    let step = (range.1 - range.0) / (n - 1) as f64;
    if !step.is_finite() {
        Err(RasterError::NonFiniteRange { panel, axis })
    } else if step == 0.0 {
        Err(RasterError::DegenerateRange { panel, axis })
    } else {
        Ok(Some(step))
    }
}

/// Build an axis map from a validated range and step (`fallback_cell` for a single sample).
fn axis_map(
    range: (f64, f64),
    step: Option<f64>,
    fallback_cell: f64,
    panel: usize,
    axis: &'static str,
) -> Result<AxisMap, RasterError> {
    let (origin, step, lo, hi) = match step {
        Some(s) => (range.0, s, range.0.min(range.1), range.0.max(range.1)),
        None => {
            let mid = range.0 / 2.0 + range.1 / 2.0;
            (mid, fallback_cell, mid, mid)
        }
    };
    let half = step.abs() / 2.0;
    let (min, max) = (lo - half, hi + half);
    if !(min.is_finite() && max.is_finite() && (max - min).is_finite()) {
        return Err(RasterError::NonFiniteRange { panel, axis });
    }
    if max - min <= 0.0 {
        return Err(RasterError::DegenerateRange { panel, axis });
    }
    Ok(AxisMap {
        origin,
        step,
        min,
        max,
    })
}

/// Validate a panel and compute its horizontal and vertical axis maps.
fn validate(panel: &Heatmap<'_>, index: usize) -> Result<(AxisMap, AxisMap), RasterError> {
    if panel.rows == 0 || panel.cols == 0 {
        return Err(RasterError::Empty {
            panel: index,
            rows: panel.rows,
            cols: panel.cols,
        });
    }
    let expected = panel.rows.saturating_mul(panel.cols);
    let planes = panel.rgb_db.iter().flatten();
    for v in std::iter::once(&panel.values_db).chain(planes) {
        if v.len() != expected {
            return Err(RasterError::ShapeMismatch {
                panel: index,
                expected,
                got: v.len(),
            });
        }
    }
    let (lo, hi) = panel.db_range;
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(RasterError::NonFiniteRange {
            panel: index,
            axis: "dB",
        });
    }
    if lo >= hi {
        return Err(RasterError::DegenerateRange {
            panel: index,
            axis: "dB",
        });
    }
    let h_step = axis_step(panel.cols, panel.h_range_m, index, "horizontal")?;
    let v_step = axis_step(panel.rows, panel.v_range_m, index, "vertical")?;
    let h_fallback = v_step.map_or(1.0, f64::abs);
    let v_fallback = h_step.map_or(1.0, f64::abs);
    let h = axis_map(panel.h_range_m, h_step, h_fallback, index, "horizontal")?;
    let v = axis_map(panel.v_range_m, v_step, v_fallback, index, "vertical")?;
    Ok((h, v))
}

/// One axis tick: world value and its printed label.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tick {
    pub(crate) value: f64,
    pub(crate) label: String,
}

/// Placement of one panel on the canvas.
#[derive(Debug, Clone)]
struct PanelLayout {
    /// Left edge of the rotated vertical-axis label (px).
    v_label_x: i64,
    /// The heatmap area (px).
    plot: Rect,
    h: AxisMap,
    v: AxisMap,
    h_ticks: Vec<Tick>,
    v_ticks: Vec<Tick>,
}

/// Placement of one colour bar.
#[derive(Debug, Clone)]
struct BarLayout {
    /// The gradient area (px).
    rect: Rect,
    lo: f32,
    hi: f32,
    ticks: Vec<Tick>,
    /// A grey ramp (an RGB panel's channel intensity) instead of the colour map.
    grey: bool,
}

/// Placement of everything on the canvas.
#[derive(Debug, Clone)]
struct Layout {
    width: i64,
    height: i64,
    panels: Vec<PanelLayout>,
    bars: Vec<BarLayout>,
}

/// Width (px) of `text` in the tick and title font.
fn text_w(text: &str) -> Result<i64, RasterError> {
    Ok(text::width(text, TEXT_PX)?)
}

/// Widest label among `ticks` (px).
fn max_label_width(ticks: &[Tick]) -> Result<i64, RasterError> {
    ticks
        .iter()
        .map(|t| text_w(&t.label))
        .try_fold(0, |m, w| Ok(m.max(w?)))
}

/// Top of every plot (px): below the title line.
fn plot_top() -> Result<i64, RasterError> {
    Ok(PAD + text::line_height(TEXT_PX)? + 8)
}

/// Lay out panels and colour bars; validates every panel.
fn layout(panels: &[Heatmap<'_>]) -> Result<Layout, RasterError> {
    if panels.is_empty() {
        return Err(RasterError::NoPanels);
    }
    let line_h = text::line_height(TEXT_PX)?;
    let top = plot_top()?;
    let bottom_margin = TICK_LEN + TICK_GAP + line_h + 6 + line_h + PAD;
    let target = f64::from(TARGET_PLOT_PX);

    let mut x = 0_i64;
    let mut height = 0_i64;
    let mut group_plot_h = 0_i64;
    let mut out_panels = Vec::with_capacity(panels.len());
    let mut bars = Vec::new();
    for (i, panel) in panels.iter().enumerate() {
        let (h, v) = validate(panel, i)?;
        let longest = h.span().max(v.span());
        let plot_w = (target * h.span() / longest).round().clamp(1.0, target) as i64;
        let plot_h = (target * v.span() / longest).round().clamp(1.0, target) as i64;
        let h_ticks = nice_ticks(h.min, h.max);
        let v_ticks = nice_ticks(v.min, v.max);

        let v_label_w = if panel.v_label.is_empty() {
            0
        } else {
            line_h + 6
        };
        let axis_left = max_label_width(&v_ticks)? + TICK_GAP + TICK_LEN;
        let mut left = PAD + v_label_w + axis_left;
        let mut right = PAD.max(max_label_width(&h_ticks)? / 2 + 4);
        let widest_text = text_w(panel.title)?
            .max(text_w(panel.h_label)?)
            .saturating_add(2 * PAD);
        if widest_text > plot_w {
            let half_excess = (widest_text - plot_w + 1) / 2;
            left = left.max(half_excess);
            right = right.max(half_excess);
        }
        let plot = Rect::new(x.saturating_add(left), top, plot_w, plot_h);
        out_panels.push(PanelLayout {
            v_label_x: plot.x - axis_left - v_label_w,
            plot,
            h,
            v,
            h_ticks,
            v_ticks,
        });
        x = x
            .saturating_add(left)
            .saturating_add(plot_w)
            .saturating_add(right);
        height = height.max(top + plot_h + bottom_margin);
        group_plot_h = group_plot_h.max(plot_h);

        let next_differs = panels.get(i + 1).is_none_or(|n| {
            n.db_range != panel.db_range || n.rgb_db.is_some() != panel.rgb_db.is_some()
        });
        if next_differs {
            let (lo, hi) = panel.db_range;
            let ticks = nice_ticks(f64::from(lo), f64::from(hi));
            let bar_h = group_plot_h.max(MIN_BAR_H);
            let rect = Rect::new(x.saturating_add(PAD), top, BAR_W, bar_h);
            let label_w = max_label_width(&ticks)?.max(text_w("dB")? / 2);
            x = rect
                .right()
                .saturating_add(TICK_LEN + TICK_GAP + label_w + PAD);
            height = height.max(rect.bottom() + line_h / 2 + PAD);
            bars.push(BarLayout {
                rect,
                lo,
                hi,
                ticks,
                grey: panel.rgb_db.is_some(),
            });
            group_plot_h = 0;
        }
    }
    let max = i64::from(MAX_CANVAS_PX);
    if x > max || height > max {
        return Err(RasterError::TooLarge {
            width: u64::try_from(x).unwrap_or(u64::MAX),
            height: u64::try_from(height).unwrap_or(u64::MAX),
        });
    }
    Ok(Layout {
        width: x.max(1),
        height: height.max(1),
        panels: out_panels,
        bars,
    })
}

// ---------------------------------------------------------------------------------------------
// Ticks
// ---------------------------------------------------------------------------------------------

/// "Nice" ticks within `[lo, hi]`: 1, 2 or 5 x 10^k apart (2.5 x 10^k if none of those
/// gives 4 to 7 ticks), as close to 5 or 6 ticks as possible.
pub(crate) fn nice_ticks(lo: f64, hi: f64) -> Vec<Tick> {
    let span = hi - lo;
    if !(lo.is_finite() && hi.is_finite() && span.is_finite() && span > 0.0) {
        return Vec::new();
    }
    let k0 = span.log10().floor() as i32;
    // (score, step, exponent, first index, last index)
    let mut best: Option<(f64, f64, i32, f64, f64)> = None;
    for k in (k0.saturating_sub(2)..=k0.saturating_add(1)).rev() {
        // 2.5 only when 1, 2 and 5 cannot give 4 to 7 ticks; it needs one more decimal.
        for (m, exp, extra) in [
            (5.0, k, 0.0),
            (2.5, k - 1, 5.0),
            (2.0, k, 0.0),
            (1.0, k, 0.0),
        ] {
            let step = m * 10_f64.powi(k);
            if !(step.is_finite() && step > 0.0) {
                continue;
            }
            let first = (lo / step - 1e-9).ceil();
            let last = (hi / step + 1e-9).floor();
            let count = last - first + 1.0;
            if !(count.is_finite() && count >= 1.0) {
                continue;
            }
            let penalty = if (4.0..=7.0).contains(&count) {
                extra
            } else {
                10.0
            };
            let score = (count - 5.5).abs() + penalty;
            if best.is_none_or(|b| score < b.0) {
                best = Some((score, step, exp, first, last));
            }
        }
    }
    let Some((_, step, exp, first, last)) = best else {
        return Vec::new();
    };
    let count = (last - first + 1.0).clamp(0.0, 50.0) as usize;
    let sci = exp < -4 || lo.abs().max(hi.abs()) >= 1e6;
    (0..count)
        .map(|i| {
            let mut value = (first + i as f64) * step;
            if value.abs() < step * 1e-6 {
                value = 0.0;
            }
            Tick {
                value,
                label: tick_label(value, exp, sci),
            }
        })
        .collect()
}

/// Print a tick value with as many decimals as a step of 10^`exp` needs.
fn tick_label(value: f64, exp: i32, sci: bool) -> String {
    if sci {
        if value == 0.0 {
            return "0".to_owned();
        }
        let magnitude = value.abs().log10().floor() as i32;
        let decimals = magnitude.saturating_sub(exp).clamp(0, 12) as usize;
        format!("{value:.decimals$e}")
    } else {
        let decimals = exp.saturating_neg().clamp(0, 12) as usize;
        format!("{value:.decimals$}")
    }
}

// ---------------------------------------------------------------------------------------------

// ---------------------------------------------------------------------------------------------
// Drawing
// ---------------------------------------------------------------------------------------------

/// Viridis colour for `v` on the scale `[lo, hi]`; NaN is grey.
pub(crate) fn colormap(v: f32, lo: f32, hi: f32) -> Rgb<u8> {
    if v.is_nan() {
        return NAN_GREY;
    }
    let t = (f64::from(v) - f64::from(lo)) / (f64::from(hi) - f64::from(lo));
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let last = VIRIDIS.len() - 1;
    let index = ((t * VIRIDIS.len() as f64).floor() as usize).min(last);
    Rgb(VIRIDIS.get(index).copied().unwrap_or(VIRIDIS[last]))
}

/// Grey level of `v` on the scale `[lo, hi]`: 0 at or below `lo`, 255 at or above `hi`;
/// NaN is mid-grey.
fn intensity(v: f32, lo: f32, hi: f32) -> u8 {
    if v.is_nan() {
        return NAN_GREY.0[0];
    }
    let t = ((v - lo) / (hi - lo)).clamp(0.0, 1.0);
    (t * 255.0).round() as u8
}

/// The pixel colour at fractional (row, column): the colour map of `values_db`, or the
/// three planes of an RGB panel as intensities.
fn colour_at(panel: &Heatmap<'_>, fr: f64, fc: f64) -> Rgb<u8> {
    let (lo, hi) = panel.db_range;
    match panel.rgb_db {
        None => colormap(sample(panel, panel.values_db, fr, fc), lo, hi),
        Some(planes) => Rgb(planes.map(|p| intensity(sample(panel, p, fr, fc), lo, hi))),
    }
}

/// Bilinearly interpolated value of `values` (shaped as `panel`) at fractional (row,
/// column), after clamping samples to the colour range; falls back to the nearest sample if
/// a contributing sample is NaN.
fn sample(panel: &Heatmap<'_>, values: &[f32], fr: f64, fc: f64) -> f32 {
    let (lo, hi) = panel.db_range;
    let at = |r: usize, c: usize| -> f32 {
        let v = values
            .get(r.saturating_mul(panel.cols).saturating_add(c))
            .copied()
            .unwrap_or(f32::NAN);
        if v.is_nan() { v } else { v.max(lo).min(hi) }
    };
    let fraction = |f: f64, base: usize| {
        let t = f - base as f64;
        if t.is_finite() {
            t.clamp(0.0, 1.0)
        } else {
            0.0
        }
    };
    let (r0, c0) = (fr.floor() as usize, fc.floor() as usize);
    let r1 = (r0 + 1).min(panel.rows.saturating_sub(1));
    let c1 = (c0 + 1).min(panel.cols.saturating_sub(1));
    let (tr, tc) = (fraction(fr, r0), fraction(fc, c0));
    let mut acc = 0.0_f64;
    for (r, wr) in [(r0, 1.0 - tr), (r1, tr)] {
        for (c, wc) in [(c0, 1.0 - tc), (c1, tc)] {
            let w = wr * wc;
            if w <= 0.0 {
                continue;
            }
            let v = at(r, c);
            if v.is_nan() {
                let r = if tr < 0.5 { r0 } else { r1 };
                let c = if tc < 0.5 { c0 } else { c1 };
                return at(r, c);
            }
            acc += w * f64::from(v);
        }
    }
    acc as f32
}

/// Pixel offset (0..`len`) of world coordinate `value` on an axis drawn over `len` pixels,
/// increasing with the pixel index when `increasing`.
fn world_to_px(axis: &AxisMap, value: f64, len: i64, increasing: bool) -> i64 {
    let t = (value - axis.min) / axis.span();
    let t = if increasing { t } else { 1.0 - t };
    ((t * len as f64).floor() as i64).clamp(0, (len - 1).max(0))
}

/// A filled rectangle (drawing helper).
pub(crate) fn fill(area: &Area<'_>, r: Rect, color: RGBColor) -> Result<(), String> {
    if r.w <= 0 || r.h <= 0 {
        return Ok(());
    }
    area.draw(&Rectangle::new(r.corners(), color.filled()))
        .map_err(draw_error)
}

/// A 1-px frame just outside `r`.
pub(crate) fn frame(area: &Area<'_>, r: Rect, color: RGBColor) -> Result<(), String> {
    let outer = Rect::new(r.x - 1, r.y - 1, r.w + 2, r.h + 2);
    area.draw(&Rectangle::new(outer.corners(), color.stroke_width(1)))
        .map_err(draw_error)
}

/// An RGB bitmap of `w` x `h` px whose pixel (x, y) is `f(x, y)`, blitted at (`x0`, `y0`).
fn blit(
    area: &Area<'_>,
    (x0, y0): (i64, i64),
    (w, h): (i64, i64),
    mut f: impl FnMut(i64, i64) -> Rgb<u8>,
) -> Result<(), String> {
    let mut bytes = Vec::with_capacity(usize::try_from(w * h * 3).unwrap_or(0));
    for y in 0..h {
        for x in 0..w {
            bytes.extend_from_slice(&f(x, y).0);
        }
    }
    let size = (u32::try_from(w).unwrap_or(0), u32::try_from(h).unwrap_or(0));
    let element = BitMapElement::with_owned_buffer((px(x0), px(y0)), size, bytes)
        .ok_or_else(|| "bitmap of the wrong size".to_owned())?;
    area.draw(&element).map_err(draw_error)
}

/// Draw one panel: heatmap with markers, frame, ticks, labels and title.
fn draw_panel(root: &Area<'_>, panel: &Heatmap<'_>, lay: &PanelLayout) -> Result<(), RasterError> {
    let plot = lay.plot;
    let (h, v) = (&lay.h, &lay.v);
    let black = TextStyle::new(TEXT_PX, BLACK);
    let line_h = text::line_height(TEXT_PX)?;

    // Heatmap, then markers and their labels on a canvas of the plot's size: clipped to it.
    let max_c = panel.cols.saturating_sub(1) as f64;
    let max_r = panel.rows.saturating_sub(1) as f64;
    let fcs: Vec<f64> = (0..plot.w)
        .map(|px| {
            let x = h.min + (px as f64 + 0.5) / plot.w as f64 * h.span();
            ((x - h.origin) / h.step).clamp(0.0, max_c)
        })
        .collect();
    let frs: Vec<f64> = (0..plot.h)
        .map(|py| {
            let y = v.max - (py as f64 + 0.5) / plot.h as f64 * v.span();
            ((y - v.origin) / v.step).clamp(0.0, max_r)
        })
        .collect();
    let (w, hgt) = (
        u32::try_from(plot.w).unwrap_or(1),
        u32::try_from(plot.h).unwrap_or(1),
    );
    let inner = canvas(w, hgt, |area| {
        blit(area, (0, 0), (plot.w, plot.h), |x, y| {
            colour_at(panel, frs[y as usize], fcs[x as usize])
        })?;
        draw_markers(area, panel, lay)
    })?;
    blit(root, (plot.x, plot.y), (plot.w, plot.h), |x, y| {
        *inner.get_pixel(x as u32, y as u32)
    })?;
    frame(root, plot, BLACK)?;

    // Horizontal ticks and labels (a label that would touch the previous one is skipped).
    let mut last_right = i64::MIN;
    for tick in &lay.h_ticks {
        let tx = plot.x + world_to_px(h, tick.value, plot.w, true);
        fill(root, Rect::new(tx, plot.bottom() + 1, 1, TICK_LEN), BLACK)?;
        let tw = text_w(&tick.label)?;
        let lx = tx - tw / 2;
        if lx > last_right.saturating_add(6) {
            text::draw(
                root,
                &tick.label,
                black,
                lx,
                plot.bottom() + 1 + TICK_LEN + TICK_GAP,
            )?;
            last_right = lx + tw;
        }
    }
    // Vertical ticks and labels (from the bottom up).
    let mut last_top = i64::MAX;
    for tick in &lay.v_ticks {
        let ty = plot.y + world_to_px(v, tick.value, plot.h, false);
        fill(
            root,
            Rect::new(plot.x - 1 - TICK_LEN, ty, TICK_LEN, 1),
            BLACK,
        )?;
        let tw = text_w(&tick.label)?;
        let ly = ty - line_h / 2;
        if ly + line_h + 2 < last_top {
            let lx = plot.x - 1 - TICK_LEN - TICK_GAP - tw;
            text::draw(root, &tick.label, black, lx, ly)?;
            last_top = ly;
        }
    }

    // Axis labels and title.
    let h_label_y = plot.bottom() + 1 + TICK_LEN + TICK_GAP + line_h + 6;
    let centre_x = plot.x + plot.w / 2;
    let hw = text_w(panel.h_label)?;
    text::draw(root, panel.h_label, black, centre_x - hw / 2, h_label_y)?;
    let vw = text_w(panel.v_label)?;
    let v_label_y = (plot.y + plot.h / 2 - vw / 2).max(0);
    text::draw(root, panel.v_label, black.up(), lay.v_label_x, v_label_y)?;
    let tw = text_w(panel.title)?;
    text::draw(root, panel.title, black, centre_x - tw / 2, PAD)?;
    Ok(())
}

/// Markers of a panel, on a canvas the size of its plot (coordinates relative to the plot):
/// symbols first, then labels where they cover no other label or symbol.
fn draw_markers(
    area: &Area<'_>,
    panel: &Heatmap<'_>,
    lay: &PanelLayout,
) -> Result<(), RasterError> {
    let local = Rect {
        x: 0,
        y: 0,
        ..lay.plot
    };
    let centres: Vec<((i64, i64), &str)> = panel
        .markers
        .iter()
        .filter_map(|(mh, mv, label)| {
            marker_centre(lay, *mh, *mv)
                .map(|(cx, cy)| ((cx - lay.plot.x, cy - lay.plot.y), label.as_str()))
        })
        .collect();
    for ((cx, cy), _) in &centres {
        draw_marker_symbol(area, *cx, *cy)?;
    }
    let boxes = marker_label_boxes(local, &centres)?;
    let style = TextStyle::new(MARKER_TEXT_PX, WHITE);
    for ((_, label), r) in centres.iter().zip(&boxes) {
        if let Some(r) = r {
            text::draw_with_halo(area, label, style, BLACK, r.x, r.y)?;
        }
    }
    Ok(())
}

/// Label boxes (with their halo) of markers centred at `centres` in `plot`: inside it and
/// clear of every symbol and of each other; `None` for an empty label or one that finds no
/// free place (it is left out rather than drawn over another).
fn marker_label_boxes(
    plot: Rect,
    centres: &[((i64, i64), &str)],
) -> Result<Vec<Option<Rect>>, RasterError> {
    let mut taken: Vec<Rect> = centres
        .iter()
        .map(|((cx, cy), _)| Rect::around(*cx, *cy, MARKER_REACH))
        .collect();
    let style = TextStyle::new(MARKER_TEXT_PX, WHITE);
    let mut out = Vec::with_capacity(centres.len());
    for (c, label) in centres {
        if label.is_empty() {
            out.push(None);
            continue;
        }
        let (w, h) = text::measure(label, style)?;
        let r = place_label(plot, *c, (w + 2, h + 2), MARKER_REACH + 4, &taken, |_| 0.0);
        if let Some(r) = r {
            taken.push(r);
        }
        out.push(r);
    }
    Ok(out)
}

/// Draw one marker symbol (open white circle with a small centre cross, outlined in black)
/// centred on pixel (`cx`, `cy`).
fn draw_marker_symbol(area: &Area<'_>, cx: i64, cy: i64) -> Result<(), String> {
    let c = (px(cx), px(cy));
    let arm = |len: i32| {
        [
            [(c.0 - len, c.1), (c.0 + len, c.1)],
            [(c.0, c.1 - len), (c.0, c.1 + len)],
        ]
    };
    area.draw(&Circle::new(c, MARKER_R, BLACK.stroke_width(4)))
        .map_err(draw_error)?;
    for a in arm(4) {
        area.draw(&PathElement::new(a, BLACK.stroke_width(3)))
            .map_err(draw_error)?;
    }
    area.draw(&Circle::new(c, MARKER_R, WHITE.stroke_width(2)))
        .map_err(draw_error)?;
    for a in arm(3) {
        area.draw(&PathElement::new(a, WHITE.stroke_width(1)))
            .map_err(draw_error)?;
    }
    Ok(())
}

/// Draw a colour bar with its frame, dB ticks and the "dB" label above it.
fn draw_colour_bar(root: &Area<'_>, bar: &BarLayout) -> Result<(), RasterError> {
    let r = bar.rect;
    let (lo, hi) = (f64::from(bar.lo), f64::from(bar.hi));
    let black = TextStyle::new(TEXT_PX, BLACK);
    let line_h = text::line_height(TEXT_PX)?;
    blit(root, (r.x, r.y), (r.w, r.h), |_, y| {
        let t = 1.0 - (y as f64 + 0.5) / r.h as f64;
        let v = (lo + t * (hi - lo)) as f32;
        if bar.grey {
            let g = intensity(v, bar.lo, bar.hi);
            Rgb([g, g, g])
        } else {
            colormap(v, bar.lo, bar.hi)
        }
    })?;
    frame(root, r, BLACK)?;
    let axis = AxisMap {
        origin: lo,
        step: 1.0,
        min: lo,
        max: hi,
    };
    let mut last_top = i64::MAX;
    for tick in &bar.ticks {
        let ty = r.y + world_to_px(&axis, tick.value, r.h, false);
        fill(root, Rect::new(r.right() + 1, ty, TICK_LEN, 1), BLACK)?;
        let ly = ty - line_h / 2;
        if ly + line_h + 2 < last_top {
            text::draw(
                root,
                &tick.label,
                black,
                r.right() + 1 + TICK_LEN + TICK_GAP,
                ly,
            )?;
            last_top = ly;
        }
    }
    let lw = text_w("dB")?;
    text::draw(root, "dB", black, r.x + r.w / 2 - lw / 2, r.y - line_h - 2)?;
    Ok(())
}

/// Pixel centre of a marker inside the plot, or `None` when it is outside or non-finite.
fn marker_centre(lay: &PanelLayout, mh: f64, mv: f64) -> Option<(i64, i64)> {
    let plot = lay.plot;
    let (h, v) = (&lay.h, &lay.v);
    if !(mh.is_finite() && mv.is_finite()) || mh < h.min || mh > h.max || mv < v.min || mv > v.max {
        return None;
    }
    let cx = plot.x as f64 + (mh - h.min) / h.span() * plot.w as f64;
    let cy = plot.y as f64 + top_fraction(v, mv) * plot.h as f64;
    // Snap to a pixel so the centre cross is symmetric.
    Some((cx.floor() as i64, cy.floor() as i64))
}

/// Fraction (0 at the top, 1 at the bottom) of the plot height at vertical coordinate `mv`.
fn top_fraction(v: &AxisMap, mv: f64) -> f64 {
    (v.max - mv) / v.span()
}

/// Matplotlib's viridis colour map, 256 entries from low to high (sRGB, 8 bit).
#[rustfmt::skip]
const VIRIDIS: [[u8; 3]; 256] = [
    [68, 1, 84], [68, 2, 86], [69, 4, 87], [69, 5, 89], [70, 7, 90], [70, 8, 92],
    [70, 10, 93], [70, 11, 94], [71, 13, 96], [71, 14, 97], [71, 16, 99], [71, 17, 100],
    [71, 19, 101], [72, 20, 103], [72, 22, 104], [72, 23, 105], [72, 24, 106], [72, 26, 108],
    [72, 27, 109], [72, 28, 110], [72, 29, 111], [72, 31, 112], [72, 32, 113], [72, 33, 115],
    [72, 35, 116], [72, 36, 117], [72, 37, 118], [72, 38, 119], [72, 40, 120], [72, 41, 121],
    [71, 42, 122], [71, 44, 122], [71, 45, 123], [71, 46, 124], [71, 47, 125], [70, 48, 126],
    [70, 50, 126], [70, 51, 127], [70, 52, 128], [69, 53, 129], [69, 55, 129], [69, 56, 130],
    [68, 57, 131], [68, 58, 131], [68, 59, 132], [67, 61, 132], [67, 62, 133], [66, 63, 133],
    [66, 64, 134], [66, 65, 134], [65, 66, 135], [65, 68, 135], [64, 69, 136], [64, 70, 136],
    [63, 71, 136], [63, 72, 137], [62, 73, 137], [62, 74, 137], [62, 76, 138], [61, 77, 138],
    [61, 78, 138], [60, 79, 138], [60, 80, 139], [59, 81, 139], [59, 82, 139], [58, 83, 139],
    [58, 84, 140], [57, 85, 140], [57, 86, 140], [56, 88, 140], [56, 89, 140], [55, 90, 140],
    [55, 91, 141], [54, 92, 141], [54, 93, 141], [53, 94, 141], [53, 95, 141], [52, 96, 141],
    [52, 97, 141], [51, 98, 141], [51, 99, 141], [50, 100, 142], [50, 101, 142], [49, 102, 142],
    [49, 103, 142], [49, 104, 142], [48, 105, 142], [48, 106, 142], [47, 107, 142], [47, 108, 142],
    [46, 109, 142], [46, 110, 142], [46, 111, 142], [45, 112, 142], [45, 113, 142], [44, 113, 142],
    [44, 114, 142], [44, 115, 142], [43, 116, 142], [43, 117, 142], [42, 118, 142], [42, 119, 142],
    [42, 120, 142], [41, 121, 142], [41, 122, 142], [41, 123, 142], [40, 124, 142], [40, 125, 142],
    [39, 126, 142], [39, 127, 142], [39, 128, 142], [38, 129, 142], [38, 130, 142], [38, 130, 142],
    [37, 131, 142], [37, 132, 142], [37, 133, 142], [36, 134, 142], [36, 135, 142], [35, 136, 142],
    [35, 137, 142], [35, 138, 141], [34, 139, 141], [34, 140, 141], [34, 141, 141], [33, 142, 141],
    [33, 143, 141], [33, 144, 141], [33, 145, 140], [32, 146, 140], [32, 146, 140], [32, 147, 140],
    [31, 148, 140], [31, 149, 139], [31, 150, 139], [31, 151, 139], [31, 152, 139], [31, 153, 138],
    [31, 154, 138], [30, 155, 138], [30, 156, 137], [30, 157, 137], [31, 158, 137], [31, 159, 136],
    [31, 160, 136], [31, 161, 136], [31, 161, 135], [31, 162, 135], [32, 163, 134], [32, 164, 134],
    [33, 165, 133], [33, 166, 133], [34, 167, 133], [34, 168, 132], [35, 169, 131], [36, 170, 131],
    [37, 171, 130], [37, 172, 130], [38, 173, 129], [39, 173, 129], [40, 174, 128], [41, 175, 127],
    [42, 176, 127], [44, 177, 126], [45, 178, 125], [46, 179, 124], [47, 180, 124], [49, 181, 123],
    [50, 182, 122], [52, 182, 121], [53, 183, 121], [55, 184, 120], [56, 185, 119], [58, 186, 118],
    [59, 187, 117], [61, 188, 116], [63, 188, 115], [64, 189, 114], [66, 190, 113], [68, 191, 112],
    [70, 192, 111], [72, 193, 110], [74, 193, 109], [76, 194, 108], [78, 195, 107], [80, 196, 106],
    [82, 197, 105], [84, 197, 104], [86, 198, 103], [88, 199, 101], [90, 200, 100], [92, 200, 99],
    [94, 201, 98], [96, 202, 96], [99, 203, 95], [101, 203, 94], [103, 204, 92], [105, 205, 91],
    [108, 205, 90], [110, 206, 88], [112, 207, 87], [115, 208, 86], [117, 208, 84], [119, 209, 83],
    [122, 209, 81], [124, 210, 80], [127, 211, 78], [129, 211, 77], [132, 212, 75], [134, 213, 73],
    [137, 213, 72], [139, 214, 70], [142, 214, 69], [144, 215, 67], [147, 215, 65], [149, 216, 64],
    [152, 216, 62], [155, 217, 60], [157, 217, 59], [160, 218, 57], [162, 218, 55], [165, 219, 54],
    [168, 219, 52], [170, 220, 50], [173, 220, 48], [176, 221, 47], [178, 221, 45], [181, 222, 43],
    [184, 222, 41], [186, 222, 40], [189, 223, 38], [192, 223, 37], [194, 223, 35], [197, 224, 33],
    [200, 224, 32], [202, 225, 31], [205, 225, 29], [208, 225, 28], [210, 226, 27], [213, 226, 26],
    [216, 226, 25], [218, 227, 25], [221, 227, 24], [223, 227, 24], [226, 228, 24], [229, 228, 25],
    [231, 228, 25], [234, 229, 26], [236, 229, 27], [239, 229, 28], [241, 229, 29], [244, 230, 30],
    [246, 230, 32], [248, 230, 33], [251, 231, 35], [253, 231, 37],
];

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    fn panel<'a>(values: &'a [f32], rows: usize, cols: usize) -> Heatmap<'a> {
        Heatmap {
            values_db: values,
            rows,
            cols,
            h_range_m: (-0.25, 0.25),
            v_range_m: (0.0, 0.4),
            h_label: "y [m]",
            v_label: "z [m]",
            title: "test",
            db_range: (-40.0, 0.0),
            markers: &[],
            rgb_db: None,
        }
    }

    fn count(img: &RgbImage, r: Rect, color: [u8; 3]) -> usize {
        let mut n = 0;
        for y in r.y.max(0)..r.bottom().min(i64::from(img.height())) {
            for x in r.x.max(0)..r.right().min(i64::from(img.width())) {
                if img.get_pixel(x as u32, y as u32).0 == color {
                    n += 1;
                }
            }
        }
        n
    }

    fn non_white(img: &RgbImage, r: Rect) -> usize {
        let mut n = 0;
        for y in r.y.max(0)..r.bottom().min(i64::from(img.height())) {
            for x in r.x.max(0)..r.right().min(i64::from(img.width())) {
                if img.get_pixel(x as u32, y as u32).0 != [255, 255, 255] {
                    n += 1;
                }
            }
        }
        n
    }

    #[test]
    fn a_non_ascii_title_renders() {
        let values = vec![-20.0_f32; 12];
        let titled = Heatmap {
            title: "Écran ∞: σ = 5 µm",
            ..panel(&values, 3, 4)
        };
        let untitled = Heatmap {
            title: "",
            ..titled
        };
        let lay = layout(&[titled]).unwrap();
        let plot = lay.panels[0].plot;
        // The title line (tick labels at the top of the plot reach a little above it).
        let band = Rect::new(
            0,
            0,
            lay.width,
            plot.y - text::line_height(TEXT_PX).unwrap() / 2 - 2,
        );
        let (a, b) = (render(&[titled]).unwrap(), render(&[untitled]).unwrap());
        assert_eq!(a.dimensions(), b.dimensions());
        assert!(non_white(&a, band) > 100, "no title ink");
        // Only the "dB" over the colour bar is above an untitled plot.
        let left_of_bar = Rect {
            w: lay.bars[0].rect.x,
            ..band
        };
        assert_eq!(non_white(&b, left_of_bar), 0);
        // Not the font's .notdef boxes: real glyphs.
        let missing = Heatmap {
            title: "\u{E000}cran \u{E001}: \u{E002} = 5 \u{E003}m",
            ..titled
        };
        assert_ne!(render(&[missing]).unwrap().as_raw(), a.as_raw());
    }

    #[test]
    fn marker_labels_stay_inside_the_plot_and_apart() {
        let plot = Rect::new(0, 0, 300, 200);
        // Markers at the corners, at the edges and in a tight cluster.
        let pts = [
            (1, 1),
            (299, 1),
            (1, 199),
            (299, 199),
            (150, 0),
            (150, 100),
            (160, 104),
            (170, 96),
            (0, 100),
        ];
        let names: Vec<String> = (0..pts.len())
            .map(|i| format!("long object name {i}"))
            .collect();
        let centres: Vec<((i64, i64), &str)> = pts
            .iter()
            .zip(&names)
            .map(|(p, n)| (*p, n.as_str()))
            .collect();
        let boxes = marker_label_boxes(plot, &centres).unwrap();
        let placed: Vec<Rect> = boxes.iter().flatten().copied().collect();
        assert!(
            placed.len() >= 7,
            "only {} of 9 labels placed",
            placed.len()
        );
        for (i, r) in placed.iter().enumerate() {
            assert!(r.inside(plot), "label {r:?} leaves the plot {plot:?}");
            for o in &placed[i + 1..] {
                assert!(!r.intersects(*o), "{r:?} and {o:?} overlap");
            }
            for (c, _) in &centres {
                let sym = Rect::around(c.0, c.1, MARKER_REACH);
                assert!(!r.intersects(sym), "{r:?} covers the marker at {c:?}");
            }
        }
    }

    #[test]
    fn neighbouring_labels_do_not_overlap() {
        let plot = Rect::new(0, 0, 600, 400);
        // Two markers 40 px apart (the label of the first cannot go right), and a lone one.
        let centres = [
            ((200, 200), "sphere1"),
            ((240, 200), "sphere2"),
            ((400, 300), "plate"),
        ];
        let b = marker_label_boxes(plot, &centres).unwrap();
        let (a, b, c) = (b[0].unwrap(), b[1].unwrap(), b[2].unwrap());
        assert!(!a.intersects(b), "{a:?} and {b:?} overlap");
        for r in [a, b, c] {
            for ((x, y), _) in centres {
                assert!(
                    !r.intersects(Rect::around(x, y, MARKER_REACH)),
                    "{r:?} on ({x}, {y})"
                );
            }
        }
        // The lone label is right of its marker, as close as the symbol allows, centred.
        assert_eq!(c.x, 400 + MARKER_REACH + 4, "{c:?}");
        assert!((c.y + c.h / 2 - 300).abs() <= 1, "{c:?}");
    }

    #[test]
    fn markers_and_labels_draw_inside_the_plot_only() {
        // Dark image: a marker label is white-on-black, a marker is white; nothing of them
        // may spill over the frame even for a marker in the corner.
        let values = vec![-40.0_f32; 48];
        let markers = vec![
            (-0.25, 0.4, "corner marker with a long label".to_owned()),
            (0.0, 0.2, "centre".to_owned()),
        ];
        let mut p = panel(&values, 6, 8);
        p.markers = &markers;
        let img = render(&[p]).unwrap();
        let plot = layout(&[p]).unwrap().panels[0].plot;
        let mut white_inside = 0;
        for y in 0..img.height() {
            for x in 0..img.width() {
                let c = img.get_pixel(x, y).0;
                let inside = plot.contains(i64::from(x), i64::from(y));
                if inside && c == [255, 255, 255] {
                    white_inside += 1;
                }
                // Outside the plot, only black, white and grey (text, ticks, frame) or the
                // colour bar: no marker outline spilling out next to the plot.
                let near = !inside
                    && i64::from(x) >= plot.x - 6
                    && i64::from(x) < plot.right() + 6
                    && i64::from(y) >= plot.y - 6
                    && i64::from(y) < plot.y;
                if near {
                    assert!(
                        c == [255, 255, 255] || c == [0, 0, 0],
                        "spill at ({x}, {y}): {c:?}"
                    );
                }
            }
        }
        assert!(
            white_inside > 100,
            "markers and labels drawn: {white_inside}"
        );
    }

    #[test]
    fn shape_mismatch_is_an_error() {
        let values = vec![0.0_f32; 11];
        let err = render(&[panel(&values, 3, 4)]).unwrap_err();
        assert!(
            matches!(
                err,
                RasterError::ShapeMismatch {
                    panel: 0,
                    expected: 12,
                    got: 11
                }
            ),
            "{err:?}"
        );
    }

    #[test]
    fn bad_inputs_are_errors_not_panics() {
        let values = vec![0.0_f32; 12];
        assert!(matches!(render(&[]), Err(RasterError::NoPanels)));
        assert!(matches!(
            render(&[panel(&[], 0, 4)]),
            Err(RasterError::Empty { .. })
        ));
        let mut p = panel(&values, 3, 4);
        p.db_range = (0.0, 0.0);
        assert!(matches!(
            render(&[p]),
            Err(RasterError::DegenerateRange { axis: "dB", .. })
        ));
        p.db_range = (f32::NAN, 0.0);
        assert!(matches!(
            render(&[p]),
            Err(RasterError::NonFiniteRange { axis: "dB", .. })
        ));
        let mut p = panel(&values, 3, 4);
        p.h_range_m = (f64::NAN, 1.0);
        assert!(matches!(
            render(&[p]),
            Err(RasterError::NonFiniteRange { .. })
        ));
        p.h_range_m = (-f64::MAX, f64::MAX);
        assert!(matches!(
            render(&[p]),
            Err(RasterError::NonFiniteRange { .. })
        ));
        p.h_range_m = (1.0, 1.0);
        assert!(matches!(
            render(&[p]),
            Err(RasterError::DegenerateRange { .. })
        ));
        let title = "x".repeat(5000);
        let mut p = panel(&values, 3, 4);
        p.title = &title;
        assert!(matches!(render(&[p]), Err(RasterError::TooLarge { .. })));
        let mut p = panel(&values, 12, 1);
        p.db_range = (-40.0, 0.0);
        assert!(render(&[p]).is_ok());
    }

    #[test]
    fn odd_but_valid_inputs_render() {
        let weird = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30, -1e30, 0.0];
        let markers = vec![
            (f64::NAN, 0.0, "nan".to_owned()),
            (1e300, 0.0, "far".to_owned()),
            (
                0.0,
                0.2,
                "a very long marker label that cannot fit anywhere".to_owned(),
            ),
            (0.25, 0.4, "corner \u{00e9}\u{221e}".to_owned()),
        ];
        let mut p = panel(&weird, 2, 3);
        p.markers = &markers;
        p.title = "";
        p.h_label = "";
        p.v_label = "";
        assert!(render(&[p]).is_ok());
        let one = [5.0_f32];
        let mut single = panel(&one, 1, 1);
        single.h_range_m = (3.0, 3.0);
        single.v_range_m = (-1.0, -1.0);
        assert!(render(&[single]).is_ok());
        let mut extreme = panel(&weird, 3, 2);
        extreme.h_range_m = (1e-300, 2e-300);
        extreme.v_range_m = (1e12, -1e12);
        extreme.db_range = (-1e30, 1e30);
        assert!(render(&[extreme, p, single]).is_ok());
        let mut thin = panel(&weird, 1, 6);
        thin.h_range_m = (0.0, 1000.0);
        assert!(render(&[thin]).is_ok());
    }

    #[test]
    fn gradient_ends_match_colormap_ends() {
        let (rows, cols) = (10, 50);
        let values: Vec<f32> = (0..rows * cols)
            .map(|i| -40.0 + 40.0 * (i % cols) as f32 / (cols - 1) as f32)
            .collect();
        let p = panel(&values, rows, cols);
        let img = render(&[p]).unwrap();
        let plot = layout(&[p]).unwrap().panels[0].plot;
        let mid = (plot.y + plot.h / 2) as u32;
        let left = img.get_pixel(plot.x as u32, mid).0;
        let right = img.get_pixel((plot.right() - 1) as u32, mid).0;
        assert_eq!(left, VIRIDIS[0]);
        assert_eq!(right, VIRIDIS[255]);
        assert_eq!(left, [68, 1, 84]);
        assert_eq!(right, [253, 231, 37]);
        // Monotone along the row: the green channel of viridis increases with the value.
        let greens: Vec<u8> = (plot.x..plot.right())
            .map(|x| img.get_pixel(x as u32, mid).0[1])
            .collect();
        assert!(greens.windows(2).all(|w| w[0] <= w[1]));
        // True aspect ratio: 0.5 m wide (+ half cells) vs 0.4 m tall (+ half cells).
        let aspect = plot.w as f64 / plot.h as f64;
        let expected = (0.5 + 0.5 / 49.0) / (0.4 + 0.4 / 9.0);
        assert!((aspect - expected).abs() < 0.01, "{aspect} vs {expected}");
        assert_eq!(plot.w.max(plot.h), i64::from(TARGET_PLOT_PX));
    }

    #[test]
    fn colormap_clamps_and_greys_nan() {
        assert_eq!(colormap(-100.0, -40.0, 0.0).0, VIRIDIS[0]);
        assert_eq!(colormap(f32::NEG_INFINITY, -40.0, 0.0).0, VIRIDIS[0]);
        assert_eq!(colormap(10.0, -40.0, 0.0).0, VIRIDIS[255]);
        assert_eq!(colormap(f32::INFINITY, -40.0, 0.0).0, VIRIDIS[255]);
        assert_eq!(colormap(f32::NAN, -40.0, 0.0), NAN_GREY);
    }

    fn hot_row_image(hot_row: usize, v_range_m: (f64, f64)) -> (RgbImage, Rect) {
        let (rows, cols) = (20, 20);
        let mut values = vec![-40.0_f32; rows * cols];
        for v in &mut values[hot_row * cols..(hot_row + 1) * cols] {
            *v = 0.0;
        }
        let mut p = panel(&values, rows, cols);
        p.v_range_m = v_range_m;
        let img = render(&[p]).unwrap();
        let plot = layout(&[p]).unwrap().panels[0].plot;
        (img.clone(), plot)
    }

    fn halves(plot: Rect) -> (Rect, Rect) {
        let upper = Rect {
            h: plot.h / 2,
            ..plot
        };
        let lower = Rect {
            y: plot.y + plot.h / 2,
            h: plot.h - plot.h / 2,
            ..plot
        };
        (upper, lower)
    }

    #[test]
    fn larger_vertical_coordinates_are_at_the_top() {
        // Last row has the largest v: it must be in the upper half.
        let (img, plot) = hot_row_image(19, (0.0, 0.4));
        let (upper, lower) = halves(plot);
        assert!(count(&img, upper, VIRIDIS[255]) > 0);
        assert_eq!(count(&img, lower, VIRIDIS[255]), 0);
        // Row 0 with an increasing range is at the bottom.
        let (img, plot) = hot_row_image(0, (0.0, 0.4));
        let (upper, lower) = halves(plot);
        assert_eq!(count(&img, upper, VIRIDIS[255]), 0);
        assert!(count(&img, lower, VIRIDIS[255]) > 0);
        // A decreasing range puts row 0 at the top.
        let (img, plot) = hot_row_image(0, (0.4, 0.0));
        let (upper, lower) = halves(plot);
        assert!(count(&img, upper, VIRIDIS[255]) > 0);
        assert_eq!(count(&img, lower, VIRIDIS[255]), 0);
    }

    #[test]
    fn ticks_are_nice() {
        let labels =
            |lo, hi| -> Vec<String> { nice_ticks(lo, hi).into_iter().map(|t| t.label).collect() };
        assert_eq!(labels(-40.0, 0.0), ["-40", "-30", "-20", "-10", "0"]);
        assert_eq!(labels(-0.25, 0.25), ["-0.2", "-0.1", "0.0", "0.1", "0.2"]);
        assert_eq!(
            labels(0.25, 0.55),
            ["0.25", "0.30", "0.35", "0.40", "0.45", "0.50", "0.55"]
        );
        assert_eq!(
            labels(0.0, 1000.0),
            ["0", "200", "400", "600", "800", "1000"]
        );
        assert_eq!(
            labels(-0.01, 0.013),
            ["-0.010", "-0.005", "0.000", "0.005", "0.010"]
        );
        assert_eq!(
            labels(-3.7, 12.9),
            ["-2.5", "0.0", "2.5", "5.0", "7.5", "10.0", "12.5"]
        );
        for (lo, hi) in [
            (0.0, 1.0),
            (-3.7, 12.9),
            (0.001, 0.0013),
            (-1e-7, 3e-7),
            (5e8, 9e8),
        ] {
            let n = nice_ticks(lo, hi).len();
            assert!((4..=7).contains(&n), "{lo}..{hi}: {n} ticks");
        }
        for i in 0..3000 {
            let span = 10_f64.powf(f64::from(i) / 300.0 - 5.0);
            let lo = -span * f64::from(i % 7) / 10.0;
            let n = nice_ticks(lo, lo + span).len();
            assert!((4..=7).contains(&n), "{lo}..{}: {n} ticks", lo + span);
        }
        assert!(nice_ticks(1.0, 1.0).is_empty());
        assert!(nice_ticks(f64::NAN, 1.0).is_empty());
        assert_eq!(labels(-1e-7, 3e-7)[0], "-1e-7");
    }

    #[test]
    fn equal_ranges_share_one_bar_and_different_ranges_get_their_own() {
        let values = vec![-20.0_f32; 12];
        let a = panel(&values, 3, 4);
        assert_eq!(layout(&[a, a]).unwrap().bars.len(), 1);
        let b = Heatmap {
            db_range: (-30.0, 0.0),
            ..a
        };
        assert_eq!(layout(&[a, b]).unwrap().bars.len(), 2);
    }

    #[test]
    fn png_round_trips() {
        let values: Vec<f32> = (0..48).map(|i| -(i as f32)).collect();
        let markers = vec![(0.0, 0.2, "T1".to_owned())];
        let mut p = panel(&values, 6, 8);
        p.markers = &markers;
        let img = render(&[p]).unwrap();
        let path = std::env::temp_dir().join(format!("raster-test-{}.png", std::process::id()));
        save_png(&[p], &path).unwrap();
        let back = image::open(&path).unwrap().to_rgb8();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(back.dimensions(), img.dimensions());
        assert_eq!(back.as_raw(), img.as_raw());
        let err = save_png(&[p], Path::new("/nonexistent-dir/x.png")).unwrap_err();
        assert!(matches!(err, RasterError::Write { .. }));
    }
}
