//! Minimal PNG plotting for SAR images: heatmaps in dB with axes in metres, "nice" tick
//! labels, a shared colour bar, titles and object markers.
//!
//! Only the `image` crate (PNG) and std are used. Text is drawn with an embedded bitmap font
//! (5 x 7 pixel glyphs plus two rows for descenders), scaled by an integer factor, so no font
//! files are needed. The colour map is matplotlib's viridis (256 entries).
//!
//! Geometry: each panel keeps its true aspect ratio (metres per pixel are equal horizontally
//! and vertically), the larger plot dimension is about [`TARGET_PLOT_PX`] pixels, larger
//! vertical coordinates are drawn at the top and larger horizontal coordinates at the right.
//! Each data sample is the centre of a cell, so the plotted area extends half a cell beyond
//! the first and last sample centres. Pixels are bilinearly interpolated (in dB, after
//! clamping to the colour range); NaN samples are drawn grey.

use std::path::{Path, PathBuf};

use image::{Rgb, RgbImage};

/// Size in pixels of the larger plot dimension of each panel (the other follows the aspect).
pub const TARGET_PLOT_PX: u32 = 600;

/// Largest canvas width or height (px) [`render`] will allocate.
pub const MAX_CANVAS_PX: u32 = 16_384;

/// Integer scale factor of the 5 x 7 bitmap font.
pub(crate) const TEXT_SCALE: i64 = 2;
/// Glyph cell width in font pixels.
const GLYPH_W: i64 = 5;
/// Glyph cell height in font pixels, including two rows of descenders.
pub(crate) const GLYPH_H: i64 = 9;
/// Height of capitals and digits in font pixels.
const CAP_H: i64 = 7;
/// Horizontal advance per character in font pixels (glyph plus one column of spacing).
const ADVANCE: i64 = GLYPH_W + 1;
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
const MARKER_R: f64 = 8.0;

const WHITE: Rgb<u8> = Rgb([255, 255, 255]);
const BLACK: Rgb<u8> = Rgb([0, 0, 0]);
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
    /// Title above the panel.
    pub title: &'a str,
    /// Colour scale limits (dB): values <= `.0` get the lowest colour, >= `.1` the highest.
    /// Must be finite with `.0 < .1`.
    pub db_range: (f32, f32),
    /// Markers: (horizontal m, vertical m, label), drawn as white open circles with a dark
    /// outline and the label beside them. Markers outside the plot or non-finite are skipped.
    pub markers: &'a [(f64, f64, String)],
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
    let mut img = RgbImage::from_pixel(width, height, WHITE);
    for (panel, lay) in panels.iter().zip(&layout.panels) {
        draw_panel(&mut img, panel, lay);
    }
    for bar in &layout.bars {
        draw_colour_bar(&mut img, bar);
    }
    Ok(img)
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
    pub(crate) fn right(self) -> i64 {
        self.x.saturating_add(self.w)
    }

    pub(crate) fn bottom(self) -> i64 {
        self.y.saturating_add(self.h)
    }

    fn contains(self, x: i64, y: i64) -> bool {
        x >= self.x && x < self.right() && y >= self.y && y < self.bottom()
    }

    pub(crate) fn of_image(img: &RgbImage) -> Self {
        Self {
            x: 0,
            y: 0,
            w: i64::from(img.width()),
            h: i64::from(img.height()),
        }
    }
}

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
    if panel.values_db.len() != expected {
        return Err(RasterError::ShapeMismatch {
            panel: index,
            expected,
            got: panel.values_db.len(),
        });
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
}

/// Placement of everything on the canvas.
#[derive(Debug, Clone)]
struct Layout {
    width: i64,
    height: i64,
    panels: Vec<PanelLayout>,
    bars: Vec<BarLayout>,
}

/// Width (px) of `text` at `scale`.
pub(crate) fn text_width(text: &str, scale: i64) -> i64 {
    let n = i64::try_from(text.chars().count()).unwrap_or(i64::MAX);
    if n == 0 {
        0
    } else {
        n.saturating_mul(ADVANCE * scale).saturating_sub(scale)
    }
}

/// Widest label among `ticks` (px).
fn max_label_width(ticks: &[Tick]) -> i64 {
    ticks
        .iter()
        .map(|t| text_width(&t.label, TEXT_SCALE))
        .max()
        .unwrap_or(0)
}

/// Top of every plot (px): below the title line.
fn plot_top() -> i64 {
    PAD + GLYPH_H * TEXT_SCALE + 8
}

/// Lay out panels and colour bars; validates every panel.
fn layout(panels: &[Heatmap<'_>]) -> Result<Layout, RasterError> {
    if panels.is_empty() {
        return Err(RasterError::NoPanels);
    }
    let s = TEXT_SCALE;
    let line_h = GLYPH_H * s;
    let cap_h = CAP_H * s;
    let top = plot_top();
    let bottom_margin = TICK_LEN + TICK_GAP + cap_h + 8 + line_h + PAD;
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
        let axis_left = max_label_width(&v_ticks) + TICK_GAP + TICK_LEN;
        let mut left = PAD + v_label_w + axis_left;
        let mut right = PAD.max(max_label_width(&h_ticks) / 2 + 4);
        let widest_text = text_width(panel.title, s)
            .max(text_width(panel.h_label, s))
            .saturating_add(2 * PAD);
        if widest_text > plot_w {
            let half_excess = (widest_text - plot_w + 1) / 2;
            left = left.max(half_excess);
            right = right.max(half_excess);
        }
        let plot = Rect {
            x: x.saturating_add(left),
            y: top,
            w: plot_w,
            h: plot_h,
        };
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

        let next_differs = panels
            .get(i + 1)
            .is_none_or(|n| n.db_range != panel.db_range);
        if next_differs {
            let (lo, hi) = panel.db_range;
            let ticks = nice_ticks(f64::from(lo), f64::from(hi));
            let bar_h = group_plot_h.max(MIN_BAR_H);
            let rect = Rect {
                x: x.saturating_add(PAD),
                y: top,
                w: BAR_W,
                h: bar_h,
            };
            let label_w = max_label_width(&ticks).max(text_width("dB", s) / 2);
            x = rect
                .right()
                .saturating_add(TICK_LEN + TICK_GAP + label_w + PAD);
            height = height.max(rect.bottom() + cap_h + PAD);
            bars.push(BarLayout {
                rect,
                lo,
                hi,
                ticks,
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
// Drawing
// ---------------------------------------------------------------------------------------------

/// Set one pixel if it lies inside `clip` and the image.
pub(crate) fn put(img: &mut RgbImage, clip: Rect, x: i64, y: i64, color: Rgb<u8>) {
    if !clip.contains(x, y) {
        return;
    }
    if let (Ok(x), Ok(y)) = (u32::try_from(x), u32::try_from(y))
        && let Some(p) = img.get_pixel_mut_checked(x, y)
    {
        *p = color;
    }
}

/// Fill a rectangle, clipped to the image.
pub(crate) fn fill_rect(img: &mut RgbImage, r: Rect, color: Rgb<u8>) {
    let clip = Rect::of_image(img);
    let (x0, x1) = (r.x.max(0), r.right().min(clip.w));
    let (y0, y1) = (r.y.max(0), r.bottom().min(clip.h));
    for y in y0..y1 {
        for x in x0..x1 {
            put(img, clip, x, y, color);
        }
    }
}

/// Draw a 1-px frame just outside `r`.
pub(crate) fn frame(img: &mut RgbImage, r: Rect, color: Rgb<u8>) {
    fill_rect(
        img,
        Rect {
            x: r.x - 1,
            y: r.y - 1,
            w: r.w + 2,
            h: 1,
        },
        color,
    );
    fill_rect(
        img,
        Rect {
            x: r.x - 1,
            y: r.bottom(),
            w: r.w + 2,
            h: 1,
        },
        color,
    );
    fill_rect(
        img,
        Rect {
            x: r.x - 1,
            y: r.y,
            w: 1,
            h: r.h,
        },
        color,
    );
    fill_rect(
        img,
        Rect {
            x: r.right(),
            y: r.y,
            w: 1,
            h: r.h,
        },
        color,
    );
}

/// Text direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Dir {
    /// Left to right.
    Right,
    /// Bottom to top (rotated 90 degrees counter-clockwise).
    Up,
}

/// How to draw a string.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TextStyle {
    pub(crate) scale: i64,
    pub(crate) dir: Dir,
    pub(crate) color: Rgb<u8>,
}

impl TextStyle {
    pub(crate) const fn new(color: Rgb<u8>) -> Self {
        Self {
            scale: TEXT_SCALE,
            dir: Dir::Right,
            color,
        }
    }
}

/// Draw `text` with the top-left corner of its box at (`x`, `y`), clipped to `clip`.
///
/// The box is `text_width` wide and `GLYPH_H * scale` tall for [`Dir::Right`], transposed
/// for [`Dir::Up`].
pub(crate) fn draw_text(
    img: &mut RgbImage,
    clip: Rect,
    x: i64,
    y: i64,
    text: &str,
    style: TextStyle,
) {
    let scale = style.scale.max(1);
    let len = text_width(text, scale);
    for (i, ch) in text.chars().enumerate() {
        let base = i64::try_from(i)
            .unwrap_or(i64::MAX)
            .saturating_mul(ADVANCE * scale);
        let past_clip = match style.dir {
            Dir::Right => x.saturating_add(base) >= clip.right(),
            Dir::Up => y.saturating_add(len).saturating_sub(base) < clip.y,
        };
        if past_clip {
            break;
        }
        for (gy, row) in (0_i64..).zip(glyph(ch)) {
            for (gx, byte) in (0_i64..).zip(row.bytes()) {
                if byte != b'#' {
                    continue;
                }
                for sy in 0..scale {
                    for sx in 0..scale {
                        let along = base + gx * scale + sx;
                        let across = gy * scale + sy;
                        let (px, py) = match style.dir {
                            Dir::Right => (x + along, y + across),
                            Dir::Up => (x + across, y + len - 1 - along),
                        };
                        put(img, clip, px, py, style.color);
                    }
                }
            }
        }
    }
}

/// Draw white text with a one-pixel black outline (readable on any colour).
fn draw_outlined_text(img: &mut RgbImage, clip: Rect, x: i64, y: i64, text: &str) {
    for dy in -1..=1 {
        for dx in -1..=1 {
            if (dx, dy) != (0, 0) {
                draw_text(img, clip, x + dx, y + dy, text, TextStyle::new(BLACK));
            }
        }
    }
    draw_text(img, clip, x, y, text, TextStyle::new(WHITE));
}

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

/// Bilinearly interpolated value at fractional (row, column), after clamping samples to the
/// colour range; falls back to the nearest sample if a contributing sample is NaN.
fn sample(panel: &Heatmap<'_>, fr: f64, fc: f64) -> f32 {
    let (lo, hi) = panel.db_range;
    let at = |r: usize, c: usize| -> f32 {
        let v = panel
            .values_db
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

/// Draw one panel: heatmap, frame, ticks, labels, title and markers.
fn draw_panel(img: &mut RgbImage, panel: &Heatmap<'_>, lay: &PanelLayout) {
    let whole = Rect::of_image(img);
    let plot = lay.plot;
    let (h, v) = (&lay.h, &lay.v);
    let s = TEXT_SCALE;
    let cap_h = CAP_H * s;
    let black = TextStyle::new(BLACK);

    // Heatmap.
    let max_c = panel.cols.saturating_sub(1) as f64;
    let max_r = panel.rows.saturating_sub(1) as f64;
    let fcs: Vec<f64> = (0..plot.w)
        .map(|px| {
            let x = h.min + (px as f64 + 0.5) / plot.w as f64 * h.span();
            ((x - h.origin) / h.step).clamp(0.0, max_c)
        })
        .collect();
    for py in 0..plot.h {
        let y = v.max - (py as f64 + 0.5) / plot.h as f64 * v.span();
        let fr = ((y - v.origin) / v.step).clamp(0.0, max_r);
        for (px, &fc) in (0_i64..).zip(&fcs) {
            let value = sample(panel, fr, fc);
            let color = colormap(value, panel.db_range.0, panel.db_range.1);
            put(img, whole, plot.x + px, plot.y + py, color);
        }
    }
    frame(img, plot, BLACK);

    // Horizontal ticks and labels.
    let mut last_right = i64::MIN;
    for tick in &lay.h_ticks {
        let tx = plot.x + world_to_px(h, tick.value, plot.w, true);
        fill_rect(
            img,
            Rect {
                x: tx,
                y: plot.bottom() + 1,
                w: 1,
                h: TICK_LEN,
            },
            BLACK,
        );
        let tw = text_width(&tick.label, s);
        let lx = tx - tw / 2;
        if lx > last_right.saturating_add(2 * s) {
            draw_text(
                img,
                whole,
                lx,
                plot.bottom() + 1 + TICK_LEN + TICK_GAP,
                &tick.label,
                black,
            );
            last_right = lx + tw;
        }
    }
    // Vertical ticks and labels (from the bottom up).
    let mut last_top = i64::MAX;
    for tick in &lay.v_ticks {
        let ty = plot.y + world_to_px(v, tick.value, plot.h, false);
        fill_rect(
            img,
            Rect {
                x: plot.x - 1 - TICK_LEN,
                y: ty,
                w: TICK_LEN,
                h: 1,
            },
            BLACK,
        );
        let tw = text_width(&tick.label, s);
        let ly = ty - cap_h / 2;
        if ly + cap_h + 2 * s < last_top {
            let lx = plot.x - 1 - TICK_LEN - TICK_GAP - tw;
            draw_text(img, whole, lx, ly, &tick.label, black);
            last_top = ly;
        }
    }

    // Axis labels and title.
    let h_label_y = plot.bottom() + 1 + TICK_LEN + TICK_GAP + cap_h + 8;
    let centre_x = plot.x + plot.w / 2;
    let hw = text_width(panel.h_label, s);
    draw_text(
        img,
        whole,
        centre_x - hw / 2,
        h_label_y,
        panel.h_label,
        black,
    );
    let vw = text_width(panel.v_label, s);
    let up = TextStyle {
        dir: Dir::Up,
        ..black
    };
    let v_label_y = (plot.y + plot.h / 2 - vw / 2).max(0);
    draw_text(img, whole, lay.v_label_x, v_label_y, panel.v_label, up);
    let tw = text_width(panel.title, s);
    draw_text(img, whole, centre_x - tw / 2, PAD, panel.title, black);

    // Markers: symbols first, then labels placed where they cover no other label or
    // symbol (right, left, above, below, in that order of preference).
    let placed: Vec<((i64, i64), &str)> = panel
        .markers
        .iter()
        .filter_map(|(mh, mv, label)| marker_centre(lay, *mh, *mv).map(|c| (c, label.as_str())))
        .collect();
    for ((cx, cy), _) in &placed {
        draw_marker_symbol(img, lay.plot, *cx, *cy);
    }
    let reach = (MARKER_R + 3.0) as i64;
    let mut taken: Vec<(i64, i64, i64, i64)> = placed
        .iter()
        .map(|((cx, cy), _)| (cx - reach, cy - reach, cx + reach, cy + reach))
        .collect();
    for ((cx, cy), label) in &placed {
        if label.is_empty() {
            continue;
        }
        let r = label_rect(lay.plot, *cx, *cy, label, &taken);
        draw_outlined_text(img, lay.plot, r.0, r.1, label);
        taken.push(r);
    }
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

/// Where a marker's label goes: (left, top, right, bottom) in pixels, inside the plot,
/// preferring right, left, above, below, and avoiding the rectangles in `taken`.
fn label_rect(
    plot: Rect,
    cx: i64,
    cy: i64,
    label: &str,
    taken: &[(i64, i64, i64, i64)],
) -> (i64, i64, i64, i64) {
    let s = TEXT_SCALE;
    let (tw, th) = (text_width(label, s), GLYPH_H * s);
    let gap = (MARKER_R + 8.0) as i64;
    let mid = cy - CAP_H * s / 2;
    let candidates = [
        (cx + gap, mid),
        (cx - gap - tw, mid),
        (cx - tw / 2, cy - gap - th),
        (cx - tw / 2, cy + gap),
    ];
    let fit = |(x, y): (i64, i64)| {
        let x = x.min(plot.right() - 2 - tw).max(plot.x + 2);
        let y = y.min(plot.bottom() - 2 - th).max(plot.y + 2);
        (x, y, x + tw, y + th)
    };
    let overlaps = |r: &(i64, i64, i64, i64)| {
        taken
            .iter()
            .filter(|t| !(t.0 <= cx && cx <= t.2 && t.1 <= cy && cy <= t.3))
            .any(|t| r.0 < t.2 && t.0 < r.2 && r.1 < t.3 && t.1 < r.3)
    };
    candidates
        .iter()
        .map(|c| fit(*c))
        .find(|r| !overlaps(r))
        .unwrap_or_else(|| fit(candidates[0]))
}

/// Draw one marker symbol (open white circle with a small centre cross, outlined in
/// black) centred on pixel (icx, icy), clipped to the plot.
fn draw_marker_symbol(img: &mut RgbImage, plot: Rect, icx: i64, icy: i64) {
    let reach = (MARKER_R + 3.0) as i64;
    for dy in -reach..=reach {
        for dx in -reach..=reach {
            let (fx, fy) = (dx as f64, dy as f64);
            let ring = (fx.hypot(fy) - MARKER_R).abs();
            let arm = |along: f64, across: f64| across.abs() <= 0.5 && along.abs() <= 3.0;
            let thick_arm = |along: f64, across: f64| across.abs() <= 1.5 && along.abs() <= 4.0;
            let color = if ring <= 1.0 || arm(fx, fy) || arm(fy, fx) {
                WHITE
            } else if ring <= 2.2 || thick_arm(fx, fy) || thick_arm(fy, fx) {
                BLACK
            } else {
                continue;
            };
            put(img, plot, icx + dx, icy + dy, color);
        }
    }
}

/// Fraction (0 at the top, 1 at the bottom) of the plot height at vertical coordinate `mv`.
fn top_fraction(v: &AxisMap, mv: f64) -> f64 {
    (v.max - mv) / v.span()
}

/// Draw a colour bar with its frame, dB ticks and the "dB" label above it.
fn draw_colour_bar(img: &mut RgbImage, bar: &BarLayout) {
    let whole = Rect::of_image(img);
    let r = bar.rect;
    let (lo, hi) = (f64::from(bar.lo), f64::from(bar.hi));
    let s = TEXT_SCALE;
    let cap_h = CAP_H * s;
    let black = TextStyle::new(BLACK);
    for py in 0..r.h {
        let t = 1.0 - (py as f64 + 0.5) / r.h as f64;
        let value = (lo + t * (hi - lo)) as f32;
        fill_rect(
            img,
            Rect {
                x: r.x,
                y: r.y + py,
                w: r.w,
                h: 1,
            },
            colormap(value, bar.lo, bar.hi),
        );
    }
    frame(img, r, BLACK);
    let axis = AxisMap {
        origin: lo,
        step: 1.0,
        min: lo,
        max: hi,
    };
    let mut last_top = i64::MAX;
    for tick in &bar.ticks {
        let ty = r.y + world_to_px(&axis, tick.value, r.h, false);
        fill_rect(
            img,
            Rect {
                x: r.right() + 1,
                y: ty,
                w: TICK_LEN,
                h: 1,
            },
            BLACK,
        );
        let ly = ty - cap_h / 2;
        if ly + cap_h + 2 * s < last_top {
            draw_text(
                img,
                whole,
                r.right() + 1 + TICK_LEN + TICK_GAP,
                ly,
                &tick.label,
                black,
            );
            last_top = ly;
        }
    }
    let lw = text_width("dB", s);
    draw_text(
        img,
        whole,
        r.x + r.w / 2 - lw / 2,
        r.y - cap_h - 8,
        "dB",
        black,
    );
}

// ---------------------------------------------------------------------------------------------
// Font
// ---------------------------------------------------------------------------------------------

/// Glyph rows, top to bottom: `#` is ink. Rows 0-6 hold capitals and digits (baseline under
/// row 6); rows 7-8 hold descenders.
type Glyph = [&'static str; 9];

/// Drawn for characters not in [`FONT`]: a small box.
const UNKNOWN_GLYPH: Glyph = [
    ".....", "#####", "#...#", "#...#", "#...#", "#...#", "#####", ".....", ".....",
];

/// Look up the glyph of `ch` (a box for unknown characters).
fn glyph(ch: char) -> &'static Glyph {
    FONT.iter()
        .find(|(c, _)| *c == ch)
        .map_or(&UNKNOWN_GLYPH, |(_, g)| g)
}

/// The embedded 5 x 7 font (plus descenders).
#[rustfmt::skip]
const FONT: &[(char, Glyph)] = &[
    (' ', [".....", ".....", ".....", ".....", ".....", ".....", ".....", ".....", "....."]),
    ('0', [".###.", "#...#", "#..##", "#.#.#", "##..#", "#...#", ".###.", ".....", "....."]),
    ('1', ["..#..", ".##..", "..#..", "..#..", "..#..", "..#..", ".###.", ".....", "....."]),
    ('2', [".###.", "#...#", "....#", "...#.", "..#..", ".#...", "#####", ".....", "....."]),
    ('3', [".###.", "#...#", "....#", "..##.", "....#", "#...#", ".###.", ".....", "....."]),
    ('4', ["...#.", "..##.", ".#.#.", "#..#.", "#####", "...#.", "...#.", ".....", "....."]),
    ('5', ["#####", "#....", "####.", "....#", "....#", "#...#", ".###.", ".....", "....."]),
    ('6', ["..##.", ".#...", "#....", "####.", "#...#", "#...#", ".###.", ".....", "....."]),
    ('7', ["#####", "....#", "...#.", "..#..", ".#...", ".#...", ".#...", ".....", "....."]),
    ('8', [".###.", "#...#", "#...#", ".###.", "#...#", "#...#", ".###.", ".....", "....."]),
    ('9', [".###.", "#...#", "#...#", ".####", "....#", "...#.", ".##..", ".....", "....."]),
    ('.', [".....", ".....", ".....", ".....", ".....", ".##..", ".##..", ".....", "....."]),
    (',', [".....", ".....", ".....", ".....", ".....", ".##..", ".##..", "..#..", ".#..."]),
    (':', [".....", ".##..", ".##..", ".....", ".##..", ".##..", ".....", ".....", "....."]),
    (';', [".....", ".##..", ".##..", ".....", ".##..", ".##..", "..#..", ".#...", "....."]),
    ('-', [".....", ".....", ".....", ".###.", ".....", ".....", ".....", ".....", "....."]),
    ('+', [".....", "..#..", "..#..", "#####", "..#..", "..#..", ".....", ".....", "....."]),
    ('=', [".....", ".....", "#####", ".....", "#####", ".....", ".....", ".....", "....."]),
    ('_', [".....", ".....", ".....", ".....", ".....", ".....", ".....", "#####", "....."]),
    ('/', ["....#", "....#", "...#.", "..#..", ".#...", "#....", "#....", ".....", "....."]),
    ('[', [".###.", ".#...", ".#...", ".#...", ".#...", ".#...", ".###.", ".....", "....."]),
    (']', [".###.", "...#.", "...#.", "...#.", "...#.", "...#.", ".###.", ".....", "....."]),
    ('(', ["...#.", "..#..", ".#...", ".#...", ".#...", "..#..", "...#.", ".....", "....."]),
    (')', [".#...", "..#..", "...#.", "...#.", "...#.", "..#..", ".#...", ".....", "....."]),
    ('%', ["##...", "##..#", "...#.", "..#..", ".#...", "#..##", "...##", ".....", "....."]),
    ('!', ["..#..", "..#..", "..#..", "..#..", "..#..", ".....", "..#..", ".....", "....."]),
    ('?', [".###.", "#...#", "....#", "...#.", "..#..", ".....", "..#..", ".....", "....."]),
    ('\'', ["..#..", "..#..", ".#...", ".....", ".....", ".....", ".....", ".....", "....."]),
    ('*', [".....", "..#..", "#.#.#", ".###.", "#.#.#", "..#..", ".....", ".....", "....."]),
    ('<', ["...#.", "..#..", ".#...", "#....", ".#...", "..#..", "...#.", ".....", "....."]),
    ('>', [".#...", "..#..", "...#.", "....#", "...#.", "..#..", ".#...", ".....", "....."]),
    ('|', ["..#..", "..#..", "..#..", "..#..", "..#..", "..#..", "..#..", "..#..", "....."]),
    ('#', [".#.#.", ".#.#.", "#####", ".#.#.", "#####", ".#.#.", ".#.#.", ".....", "....."]),
    ('A', [".###.", "#...#", "#...#", "#####", "#...#", "#...#", "#...#", ".....", "....."]),
    ('B', ["####.", "#...#", "#...#", "####.", "#...#", "#...#", "####.", ".....", "....."]),
    ('C', [".###.", "#...#", "#....", "#....", "#....", "#...#", ".###.", ".....", "....."]),
    ('D', ["###..", "#..#.", "#...#", "#...#", "#...#", "#..#.", "###..", ".....", "....."]),
    ('E', ["#####", "#....", "#....", "####.", "#....", "#....", "#####", ".....", "....."]),
    ('F', ["#####", "#....", "#....", "####.", "#....", "#....", "#....", ".....", "....."]),
    ('G', [".###.", "#...#", "#....", "#.###", "#...#", "#...#", ".####", ".....", "....."]),
    ('H', ["#...#", "#...#", "#...#", "#####", "#...#", "#...#", "#...#", ".....", "....."]),
    ('I', [".###.", "..#..", "..#..", "..#..", "..#..", "..#..", ".###.", ".....", "....."]),
    ('J', ["..###", "...#.", "...#.", "...#.", "...#.", "#..#.", ".##..", ".....", "....."]),
    ('K', ["#...#", "#..#.", "#.#..", "##...", "#.#..", "#..#.", "#...#", ".....", "....."]),
    ('L', ["#....", "#....", "#....", "#....", "#....", "#....", "#####", ".....", "....."]),
    ('M', ["#...#", "##.##", "#.#.#", "#.#.#", "#...#", "#...#", "#...#", ".....", "....."]),
    ('N', ["#...#", "#...#", "##..#", "#.#.#", "#..##", "#...#", "#...#", ".....", "....."]),
    ('O', [".###.", "#...#", "#...#", "#...#", "#...#", "#...#", ".###.", ".....", "....."]),
    ('P', ["####.", "#...#", "#...#", "####.", "#....", "#....", "#....", ".....", "....."]),
    ('Q', [".###.", "#...#", "#...#", "#...#", "#.#.#", "#..#.", ".##.#", ".....", "....."]),
    ('R', ["####.", "#...#", "#...#", "####.", "#.#..", "#..#.", "#...#", ".....", "....."]),
    ('S', [".####", "#....", "#....", ".###.", "....#", "....#", "####.", ".....", "....."]),
    ('T', ["#####", "..#..", "..#..", "..#..", "..#..", "..#..", "..#..", ".....", "....."]),
    ('U', ["#...#", "#...#", "#...#", "#...#", "#...#", "#...#", ".###.", ".....", "....."]),
    ('V', ["#...#", "#...#", "#...#", "#...#", "#...#", ".#.#.", "..#..", ".....", "....."]),
    ('W', ["#...#", "#...#", "#...#", "#.#.#", "#.#.#", "#.#.#", ".#.#.", ".....", "....."]),
    ('X', ["#...#", "#...#", ".#.#.", "..#..", ".#.#.", "#...#", "#...#", ".....", "....."]),
    ('Y', ["#...#", "#...#", ".#.#.", "..#..", "..#..", "..#..", "..#..", ".....", "....."]),
    ('Z', ["#####", "....#", "...#.", "..#..", ".#...", "#....", "#####", ".....", "....."]),
    ('a', [".....", ".....", ".###.", "....#", ".####", "#...#", ".####", ".....", "....."]),
    ('b', ["#....", "#....", "#.##.", "##..#", "#...#", "#...#", "####.", ".....", "....."]),
    ('c', [".....", ".....", ".###.", "#....", "#....", "#...#", ".###.", ".....", "....."]),
    ('d', ["....#", "....#", ".##.#", "#..##", "#...#", "#...#", ".####", ".....", "....."]),
    ('e', [".....", ".....", ".###.", "#...#", "#####", "#....", ".###.", ".....", "....."]),
    ('f', ["..##.", ".#..#", ".#...", "###..", ".#...", ".#...", ".#...", ".....", "....."]),
    ('g', [".....", ".....", ".####", "#...#", "#...#", "#...#", ".####", "....#", ".###."]),
    ('h', ["#....", "#....", "#.##.", "##..#", "#...#", "#...#", "#...#", ".....", "....."]),
    ('i', ["..#..", ".....", ".##..", "..#..", "..#..", "..#..", ".###.", ".....", "....."]),
    ('j', ["...#.", ".....", "..##.", "...#.", "...#.", "...#.", "...#.", "#..#.", ".##.."]),
    ('k', ["#....", "#....", "#..#.", "#.#..", "##...", "#.#..", "#..#.", ".....", "....."]),
    ('l', [".##..", "..#..", "..#..", "..#..", "..#..", "..#..", ".###.", ".....", "....."]),
    ('m', [".....", ".....", "##.#.", "#.#.#", "#.#.#", "#.#.#", "#.#.#", ".....", "....."]),
    ('n', [".....", ".....", "#.##.", "##..#", "#...#", "#...#", "#...#", ".....", "....."]),
    ('o', [".....", ".....", ".###.", "#...#", "#...#", "#...#", ".###.", ".....", "....."]),
    ('p', [".....", ".....", "####.", "#...#", "#...#", "#...#", "####.", "#....", "#...."]),
    ('q', [".....", ".....", ".####", "#...#", "#...#", "#...#", ".####", "....#", "....#"]),
    ('r', [".....", ".....", "#.##.", "##..#", "#....", "#....", "#....", ".....", "....."]),
    ('s', [".....", ".....", ".####", "#....", ".###.", "....#", "####.", ".....", "....."]),
    ('t', [".#...", ".#...", "###..", ".#...", ".#...", ".#..#", "..##.", ".....", "....."]),
    ('u', [".....", ".....", "#...#", "#...#", "#...#", "#..##", ".##.#", ".....", "....."]),
    ('v', [".....", ".....", "#...#", "#...#", "#...#", ".#.#.", "..#..", ".....", "....."]),
    ('w', [".....", ".....", "#...#", "#...#", "#.#.#", "#.#.#", ".#.#.", ".....", "....."]),
    ('x', [".....", ".....", "#...#", ".#.#.", "..#..", ".#.#.", "#...#", ".....", "....."]),
    ('y', [".....", ".....", "#...#", "#...#", "#...#", "#...#", ".####", "....#", ".###."]),
    ('z', [".....", ".....", "#####", "...#.", "..#..", ".#...", "#####", ".....", "....."]),
];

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

    #[test]
    fn neighbouring_labels_do_not_overlap() {
        // Two markers 40 px apart: the first label goes right, so the second (whose right
        // side is taken by nothing, but whose left is the first label) must not cover it.
        let plot = Rect {
            x: 0,
            y: 0,
            w: 600,
            h: 400,
        };
        let reach = (MARKER_R + 3.0) as i64;
        let sym = |cx: i64, cy: i64| (cx - reach, cy - reach, cx + reach, cy + reach);
        let mut taken = vec![sym(200, 200), sym(240, 200)];
        let a = label_rect(plot, 200, 200, "sphere1", &taken);
        taken.push(a);
        let b = label_rect(plot, 240, 200, "sphere2", &taken);
        let overlap = a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3;
        assert!(!overlap, "{a:?} and {b:?} overlap");
        // Neither covers the other marker's symbol.
        for (r, other) in [(a, sym(240, 200)), (b, sym(200, 200))] {
            assert!(!(r.0 < other.2 && other.0 < r.2 && r.1 < other.3 && other.1 < r.3));
        }
    }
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
    fn text_puts_dark_pixels_where_drawn() {
        let mut img = RgbImage::from_pixel(200, 60, WHITE);
        let clip = Rect::of_image(&img);
        draw_text(&mut img, clip, 10, 10, "Ag1.-[m]", TextStyle::new(BLACK));
        let w = text_width("Ag1.-[m]", TEXT_SCALE);
        let boxed = Rect {
            x: 10,
            y: 10,
            w,
            h: GLYPH_H * TEXT_SCALE,
        };
        let inside = count(&img, boxed, [0, 0, 0]);
        let total = count(&img, clip, [0, 0, 0]);
        assert!(inside > 50, "{inside}");
        assert_eq!(inside, total, "ink outside the text box");
        // Rendering a title puts ink above the plot; no title leaves it blank.
        let values = vec![-20.0_f32; 12];
        let titled = panel(&values, 3, 4);
        let plot = layout(&[titled]).unwrap().panels[0].plot;
        let band = Rect {
            x: plot.x,
            y: PAD,
            w: plot.w,
            h: GLYPH_H * TEXT_SCALE,
        };
        assert!(count(&render(&[titled]).unwrap(), band, [0, 0, 0]) > 20);
        let untitled = Heatmap {
            title: "",
            ..titled
        };
        assert_eq!(count(&render(&[untitled]).unwrap(), band, [0, 0, 0]), 0);
    }

    #[test]
    fn font_is_complete_and_well_formed() {
        let needed = "0123456789.-+ [](),:=/_abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ";
        for ch in needed.chars() {
            assert!(FONT.iter().any(|(c, _)| *c == ch), "missing glyph {ch:?}");
        }
        for (c, g) in FONT {
            assert!(
                g.iter()
                    .all(|r| r.len() == 5 && r.bytes().all(|b| b == b'.' || b == b'#'))
            );
            assert_eq!(
                FONT.iter().filter(|(d, _)| d == c).count(),
                1,
                "duplicate {c:?}"
            );
        }
        assert_eq!(glyph('\u{00e9}'), &UNKNOWN_GLYPH);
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
