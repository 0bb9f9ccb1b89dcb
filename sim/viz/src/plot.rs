//! Line plots with percentile bands, as PNG, drawn with plotters on its bitmap backend: one
//! curve per series (median line with point markers, the p10–p90 band shaded in the series'
//! colour), "nice" axis ticks with labels and grid lines, axis titles, a title and a legend.
//! Text is DejaVu Sans (the text of [`crate::raster`]), so titles may hold é, ∞, σ, µ.
//!
//! Geometry: a 960 x 600 px plot (wider if the title or a legend line needs it), the legend
//! rows below; the data range is padded by 5 % on each side (a degenerate range is widened to
//! ±1 unit, or ±10 % of the value); larger y is up. The band between two consecutive points
//! is the quadrilateral between their (p10, p90) intervals, linear in x; each point also
//! draws its interval as a 3 px vertical bar (visible where points share an x).
//!
//! Point labels (e.g. the setting a point stands for) are written in the series' colour on a
//! light box. Each is placed by `raster::place_label`: inside the plot area, clear
//! of every other label and every point marker, as close to its point as that allows and
//! preferring places that cover no curve; one placed away from its point gets a thin leader
//! line to it. A label that finds no free place at all is left out rather than drawn over
//! another.

use crate::raster::{
    Area, Rect, TEXT_PX, canvas, draw_error, fill, frame, nice_ticks, place_label, px,
    text::{self, FontError, TextError, TextStyle},
};
use image::RgbImage;
use plotters::coord::CoordTranslate;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::{
    BLACK, Cartesian2d, Color, LineSeries, PathElement, Polygon, RGBColor, Rectangle, WHITE,
};
use std::path::{Path, PathBuf};

/// One curve: per point x, the median of y and its 10th and 90th percentiles.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// x of each point (plot units).
    pub x: Vec<f64>,
    /// Median y (plot units).
    pub median: Vec<f64>,
    /// 10th percentile of y.
    pub p10: Vec<f64>,
    /// 90th percentile of y.
    pub p90: Vec<f64>,
    /// Text beside each point (e.g. the setting it stands for); empty for none.
    pub point_labels: Vec<String>,
}

/// A plot.
#[derive(Debug, Clone, Copy)]
pub struct LinePlot<'a> {
    /// Title, above the plot.
    pub title: &'a str,
    /// x-axis title (with its unit).
    pub x_label: &'a str,
    /// y-axis title (with its unit).
    pub y_label: &'a str,
    /// The curves.
    pub series: &'a [Series],
}

/// Why a plot could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// No finite point in any series.
    #[error("nothing to plot: no finite point")]
    NoData,
    /// A series' vectors differ in length.
    #[error("series {0:?}: x, median, p10 and p90 differ in length")]
    Ragged(String),
    /// Drawing failed (the font could not be read, or plotters refused an element).
    #[error("drawing the plot: {0}")]
    Draw(String),
    /// Encoding or writing the PNG failed.
    #[error("cannot write PNG {}", path.display())]
    Write {
        /// Destination.
        path: PathBuf,
        /// The cause.
        #[source]
        source: image::ImageError,
    },
}

impl From<String> for PlotError {
    fn from(e: String) -> Self {
        Self::Draw(e)
    }
}

impl From<FontError> for PlotError {
    fn from(e: FontError) -> Self {
        Self::Draw(e.to_string())
    }
}

impl From<TextError> for PlotError {
    fn from(e: TextError) -> Self {
        Self::Draw(e.to_string())
    }
}

/// Smallest canvas width (px); wider when the title or a legend line needs it.
const MIN_W: i64 = 960;
/// Height of the plot part of the canvas (px); the legend adds its rows below.
const PLOT_H: i64 = 600;
const RIGHT: i64 = 30;
const TOP: i64 = 50;
const BOTTOM: i64 = 80;
/// Line height (px) of point labels.
const LABEL_PX: f32 = 15.0;
/// Padding (px) inside a point label's box, around its text.
const LABEL_PAD: i64 = 2;
/// Half the size (px) of a point marker (a 7 x 7 square).
const MARKER_HALF: i64 = 3;
const GRID: RGBColor = RGBColor(225, 225, 225);
const LEGEND_KEY: &str = "line: median, band: 10th to 90th percentile";

/// Colour of series `i` (matplotlib's tab10).
fn colour(i: usize) -> RGBColor {
    const TAB10: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ];
    let (r, g, b) = TAB10[i % 10];
    RGBColor(r, g, b)
}

/// `c` at 25 % over white.
fn light(c: RGBColor) -> RGBColor {
    let f = |v: u8| (255.0 - 0.25 * (255.0 - f64::from(v))).round() as u8;
    RGBColor(f(c.0), f(c.1), f(c.2))
}

fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        let p = 0.05 * (hi - lo);
        (lo - p, hi + p)
    } else {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - d, hi + d)
    }
}

/// Data to pixel mapping of the plot area (plotters' Cartesian coordinates).
type Coord = Cartesian2d<RangedCoordf64, RangedCoordf64>;

/// Where everything goes.
struct Geometry {
    width: i64,
    height: i64,
    /// The plot area inside the frame (px).
    area: Rect,
    coord: Coord,
    x_range: (f64, f64),
    y_range: (f64, f64),
    /// Legend rows: the series' labels, then the key to line and band.
    legend: Vec<String>,
    line_h: i64,
}

impl Geometry {
    fn to_px(&self, x: f64, y: f64) -> (i64, i64) {
        let (a, b) = self.coord.translate(&(x, y));
        (i64::from(a), i64::from(b))
    }
}

fn geometry(plot: &LinePlot<'_>) -> Result<Geometry, PlotError> {
    for s in plot.series {
        let n = s.x.len();
        if s.median.len() != n || s.p10.len() != n || s.p90.len() != n {
            return Err(PlotError::Ragged(s.label.clone()));
        }
    }
    let finite = |v: &f64| v.is_finite();
    let xs: Vec<f64> = plot
        .series
        .iter()
        .flat_map(|s| s.x.iter().copied())
        .filter(finite)
        .collect();
    let ys: Vec<f64> = plot
        .series
        .iter()
        .flat_map(|s| s.p10.iter().chain(&s.p90).chain(&s.median).copied())
        .filter(finite)
        .collect();
    if xs.is_empty() || ys.is_empty() {
        return Err(PlotError::NoData);
    }
    let mm = |v: &[f64]| {
        v.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(*x), b.max(*x))
            })
    };
    let (x0, x1) = {
        let (a, b) = mm(&xs);
        padded(a, b)
    };
    let (y0, y1) = {
        let (a, b) = mm(&ys);
        padded(a, b)
    };
    let line_h = text::line_height(TEXT_PX)?;
    let legend: Vec<String> = plot
        .series
        .iter()
        .map(|s| s.label.clone())
        .chain(std::iter::once(LEGEND_KEY.to_owned()))
        .collect();
    let widest_tick = nice_ticks(y0, y1)
        .iter()
        .map(|t| text::width(&t.label, TEXT_PX))
        .try_fold(0, |m, w| Ok::<i64, FontError>(m.max(w?)))?;
    // y title, gap, tick labels, gap, tick marks.
    let left = (10 + line_h + 12 + widest_tick + 16).max(90);
    let legend_w = legend
        .iter()
        .map(|r| text::width(r, TEXT_PX))
        .try_fold(0, |m, w| Ok::<i64, FontError>(m.max(w?)))?
        + 44;
    let width = MIN_W
        .max(legend_w + left + RIGHT)
        .max(text::width(plot.title, TEXT_PX)? + 20);
    let height = PLOT_H + legend.len() as i64 * (line_h + 6) + 20;
    let area = Rect::new(left, TOP, width - left - RIGHT, PLOT_H - TOP - BOTTOM);
    let coord = Coord::new(
        x0..x1,
        y0..y1,
        (
            px(area.x)..px(area.right() - 1),
            px(area.bottom() - 1)..px(area.y),
        ),
    );
    Ok(Geometry {
        width,
        height,
        area,
        coord,
        x_range: (x0, x1),
        y_range: (y0, y1),
        legend,
        line_h,
    })
}

/// Pixel positions of the finite points of a series' median: (index, x, y).
fn median_points(g: &Geometry, s: &Series) -> Vec<(usize, i64, i64)> {
    (0..s.x.len())
        .filter(|&k| s.x[k].is_finite() && s.median[k].is_finite())
        .map(|k| {
            let (x, y) = g.to_px(s.x[k], s.median[k]);
            (k, x, y)
        })
        .collect()
}

/// A point label where [`render`] draws it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PlacedLabel {
    /// Series index.
    pub(crate) series: usize,
    /// Point index in the series.
    pub(crate) point: usize,
    /// Pixel of the point.
    pub(crate) at: (i64, i64),
    /// The label's box, padding included (px).
    pub(crate) rect: Rect,
}

/// Lay out the point labels: one entry per non-empty label of a finite point, with `false`
/// where no free place was found (that label is left out).
fn point_labels(plot: &LinePlot<'_>, g: &Geometry) -> Result<Vec<(PlacedLabel, bool)>, PlotError> {
    let points: Vec<Vec<(usize, i64, i64)>> =
        plot.series.iter().map(|s| median_points(g, s)).collect();
    // Obstacles: every point marker, with a pixel of margin.
    let mut taken: Vec<Rect> = points
        .iter()
        .flatten()
        .map(|&(_, x, y)| Rect::around(x, y, MARKER_HALF + 1))
        .collect();
    // Soft obstacles: samples along every median line, every 2 px.
    let mut samples: Vec<(i64, i64)> = Vec::new();
    for pts in &points {
        for w in pts.windows(2) {
            let (a, b) = ((w[0].1, w[0].2), (w[1].1, w[1].2));
            let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()) / 2).max(1);
            for k in 0..=n {
                let t = k as f64 / n as f64;
                samples.push((
                    a.0 + ((b.0 - a.0) as f64 * t).round() as i64,
                    a.1 + ((b.1 - a.1) as f64 * t).round() as i64,
                ));
            }
        }
    }
    let covered = |r: Rect| samples.iter().filter(|&&(x, y)| r.contains(x, y)).count() as f64;
    let bounds = Rect::new(g.area.x + 2, g.area.y + 2, g.area.w - 4, g.area.h - 4);
    let style = TextStyle::new(LABEL_PX, BLACK);
    let mut out = Vec::new();
    for (si, (s, pts)) in plot.series.iter().zip(&points).enumerate() {
        for &(k, x, y) in pts {
            let Some(label) = s.point_labels.get(k).filter(|l| !l.is_empty()) else {
                continue;
            };
            let (w, h) = text::measure(label, style)?;
            let size = (w + 2 * LABEL_PAD, h + 2 * LABEL_PAD);
            let found = place_label(bounds, (x, y), size, 6, &taken, |r| 4.0 * covered(r));
            let rect = found.unwrap_or(Rect::new(x + 6, y - size.1 / 2, size.0, size.1));
            if found.is_some() {
                taken.push(rect);
            }
            out.push((
                PlacedLabel {
                    series: si,
                    point: k,
                    at: (x, y),
                    rect,
                },
                found.is_some(),
            ));
        }
    }
    Ok(out)
}

/// Draw the plot: axes and curves on top, the legend (one row per series, then the key
/// to line and band) below the x-axis title.
pub fn render(plot: &LinePlot<'_>) -> Result<RgbImage, PlotError> {
    let g = geometry(plot)?;
    let labels = point_labels(plot, &g)?;
    let (w, h) = (
        u32::try_from(g.width).unwrap_or(u32::MAX),
        u32::try_from(g.height).unwrap_or(u32::MAX),
    );
    canvas(w, h, |root| draw(root, plot, &g, &labels))
}

fn draw(
    root: &Area<'_>,
    plot: &LinePlot<'_>,
    g: &Geometry,
    labels: &[(PlacedLabel, bool)],
) -> Result<(), PlotError> {
    let area = g.area;
    let black = TextStyle::new(TEXT_PX, BLACK);
    let chart = root.apply_coord_spec(g.coord.clone());
    // Grid lines, ticks and tick labels.
    for t in &nice_ticks(g.x_range.0, g.x_range.1) {
        let (x, _) = g.to_px(t.value, g.y_range.0);
        fill(root, Rect::new(x, area.y, 1, area.h), GRID)?;
        fill(root, Rect::new(x, area.bottom(), 1, 6), BLACK)?;
        let tw = text::width(&t.label, TEXT_PX)?;
        text::draw(root, &t.label, black, x - tw / 2, area.bottom() + 9)?;
    }
    let mut widest = 0;
    for t in &nice_ticks(g.y_range.0, g.y_range.1) {
        let (_, y) = g.to_px(g.x_range.0, t.value);
        fill(root, Rect::new(area.x, y, area.w, 1), GRID)?;
        fill(root, Rect::new(area.x - 6, y, 6, 1), BLACK)?;
        let tw = text::width(&t.label, TEXT_PX)?;
        widest = widest.max(tw);
        text::draw(root, &t.label, black, area.x - 10 - tw, y - g.line_h / 2)?;
    }
    // Bands first, then lines and markers.
    for (i, s) in plot.series.iter().enumerate() {
        let c = light(colour(i)).filled();
        let ok = |j: usize| s.x[j].is_finite() && s.p10[j].is_finite() && s.p90[j].is_finite();
        for k in (0..s.x.len()).filter(|&k| ok(k)) {
            let (xa, la) = g.to_px(s.x[k], s.p10[k]);
            let (_, ha) = g.to_px(s.x[k], s.p90[k]);
            fill(
                root,
                Rect::new(xa - 1, ha.min(la), 3, (la - ha).abs() + 1),
                light(colour(i)),
            )?;
            if k + 1 < s.x.len() && ok(k + 1) {
                let quad = vec![
                    (s.x[k], s.p10[k]),
                    (s.x[k + 1], s.p10[k + 1]),
                    (s.x[k + 1], s.p90[k + 1]),
                    (s.x[k], s.p90[k]),
                ];
                chart.draw(&Polygon::new(quad, c)).map_err(draw_error)?;
            }
        }
    }
    for (i, s) in plot.series.iter().enumerate() {
        let c = colour(i);
        let pts: Vec<(f64, f64)> = median_points(g, s)
            .iter()
            .map(|&(k, _, _)| (s.x[k], s.median[k]))
            .collect();
        for e in LineSeries::new(pts.iter().copied(), c.stroke_width(3)) {
            chart.draw(&e).map_err(draw_error)?;
        }
        for &(_, x, y) in &median_points(g, s) {
            fill(root, Rect::around(x, y, MARKER_HALF), c)?;
        }
    }
    frame(root, area, BLACK)?;
    // Point labels: a leader line if away from the point, a light box, the text.
    let style = TextStyle::new(LABEL_PX, BLACK);
    for (l, placed) in labels {
        if !placed {
            continue;
        }
        let c = colour(l.series);
        let r = l.rect;
        let (cx, cy) = (
            l.at.0.clamp(r.x, r.right() - 1),
            l.at.1.clamp(r.y, r.bottom() - 1),
        );
        if (cx - l.at.0).abs().max((cy - l.at.1).abs()) > 12 {
            let path = vec![(px(l.at.0), px(l.at.1)), (px(cx), px(cy))];
            root.draw(&PathElement::new(path, c.mix(0.7).stroke_width(1)))
                .map_err(draw_error)?;
        }
        root.draw(&Rectangle::new(r.corners(), WHITE.mix(0.8).filled()))
            .map_err(draw_error)?;
        let label = &plot.series[l.series].point_labels[l.point];
        text::draw(
            root,
            label,
            TextStyle { color: c, ..style },
            r.x + LABEL_PAD,
            r.y + LABEL_PAD,
        )?;
    }
    // Titles.
    let tw = text::width(plot.title, TEXT_PX)?;
    text::draw(root, plot.title, black, (g.width - tw) / 2, 14)?;
    let xw = text::width(plot.x_label, TEXT_PX)?;
    text::draw(
        root,
        plot.x_label,
        black,
        area.x + (area.w - xw) / 2,
        area.bottom() + 40,
    )?;
    let yw = text::width(plot.y_label, TEXT_PX)?;
    let yx = (area.x - 20 - widest - g.line_h).max(2);
    text::draw(
        root,
        plot.y_label,
        black.up(),
        yx,
        area.y + (area.h - yw) / 2,
    )?;
    // Legend below: a swatch of band and line per series.
    let row_h = g.line_h + 6;
    for (i, r) in g.legend.iter().enumerate() {
        let y = PLOT_H + 4 + i as i64 * row_h;
        if i < plot.series.len() {
            let c = colour(i);
            fill(root, Rect::new(area.x, y + 2, 28, g.line_h - 4), light(c))?;
            fill(root, Rect::new(area.x, y + g.line_h / 2 - 1, 28, 3), c)?;
        }
        text::draw(root, r, black, area.x + 36, y)?;
    }
    Ok(())
}

/// [`render`] and save as PNG.
pub fn save_png(plot: &LinePlot<'_>, path: &Path) -> Result<(), PlotError> {
    render(plot)?
        .save_with_format(path, image::ImageFormat::Png)
        .map_err(|source| PlotError::Write {
            path: path.to_path_buf(),
            source,
        })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    fn series() -> Series {
        Series {
            label: "a".into(),
            x: vec![0.0, 1.0, 2.0],
            median: vec![0.0, -1.0, -4.0],
            p10: vec![-0.5, -2.0, -6.0],
            p90: vec![0.5, 0.0, -2.0],
            point_labels: vec!["1".into(), "2".into(), "3".into()],
        }
    }

    fn plot(s: &[Series]) -> LinePlot<'_> {
        LinePlot {
            title: "t",
            x_label: "x [mm]",
            y_label: "y [dB]",
            series: s,
        }
    }

    fn count(img: &RgbImage, want: RGBColor) -> usize {
        img.pixels()
            .filter(|p| p.0 == [want.0, want.1, want.2])
            .count()
    }

    #[test]
    fn the_band_is_shaded_and_the_median_drawn() {
        let s = [series()];
        let img = render(&plot(&s)).unwrap();
        assert!(count(&img, colour(0)) > 100, "median line");
        assert!(count(&img, light(colour(0))) > 1000, "band");
        // The expected size: 960 wide, 600 plus two legend rows tall.
        let g = geometry(&plot(&s)).unwrap();
        assert_eq!(img.dimensions(), (960, g.height as u32));
        assert_eq!(g.height, PLOT_H + 2 * (g.line_h + 6) + 20);
    }

    #[test]
    fn png_has_the_expected_size() {
        let s = [series()];
        let path = std::env::temp_dir().join(format!("plot-test-{}.png", std::process::id()));
        save_png(&plot(&s), &path).unwrap();
        let back = image::open(&path).unwrap().to_rgb8();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(back.dimensions(), render(&plot(&s)).unwrap().dimensions());
        assert_eq!(back.width(), 960);
        let err = save_png(&plot(&s), Path::new("/nonexistent-dir/x.png")).unwrap_err();
        assert!(matches!(err, PlotError::Write { .. }));
    }

    /// Points crowded at the corners and edges of the data range, each with a long label.
    fn crowded() -> Vec<Series> {
        let xs = vec![0.0, 0.0, 0.02, 1.0, 1.0, 0.98, 0.5, 0.5, 0.51];
        let ys = vec![0.0, 1.0, 0.02, 0.0, 1.0, 0.99, 1.0, 0.0, 0.01];
        let labels: Vec<String> = (0..xs.len())
            .map(|i| format!("{:.2e}", 1e-4 * i as f64))
            .collect();
        let a = Series {
            label: "errors.phase_center_sigma_m [m]: 0 to 0.001".into(),
            x: xs.clone(),
            median: ys.clone(),
            p10: ys.iter().map(|y| y - 0.01).collect(),
            p90: ys.iter().map(|y| y + 0.01).collect(),
            point_labels: labels.clone(),
        };
        let b = Series {
            label: "σ_z ∞".into(),
            median: ys.iter().map(|y| 1.0 - y).collect(),
            p10: ys.iter().map(|y| 0.99 - y).collect(),
            p90: ys.iter().map(|y| 1.01 - y).collect(),
            ..a.clone()
        };
        vec![a, b]
    }

    #[test]
    fn point_labels_stay_inside_the_frame_and_apart() {
        let s = crowded();
        let p = plot(&s);
        let g = geometry(&p).unwrap();
        let labels = point_labels(&p, &g).unwrap();
        assert_eq!(labels.len(), 18);
        let placed: Vec<&PlacedLabel> = labels
            .iter()
            .filter(|(_, ok)| *ok)
            .map(|(l, _)| l)
            .collect();
        assert!(
            placed.len() >= 16,
            "only {} of 18 labels placed",
            placed.len()
        );
        let markers: Vec<Rect> = s
            .iter()
            .flat_map(|s| median_points(&g, s))
            .map(|(_, x, y)| Rect::around(x, y, MARKER_HALF))
            .collect();
        for (i, l) in placed.iter().enumerate() {
            assert!(
                l.rect.inside(g.area),
                "label {:?} leaves the frame {:?}",
                l.rect,
                g.area
            );
            for o in &placed[i + 1..] {
                assert!(
                    !l.rect.intersects(o.rect),
                    "{:?} and {:?} overlap",
                    l.rect,
                    o.rect
                );
            }
            for m in &markers {
                assert!(!l.rect.intersects(*m), "{:?} covers a marker {m:?}", l.rect);
            }
        }
        // A label's box holds its text: measured at the label size, plus padding.
        let (w, h) = text::measure("0.00e0", TextStyle::new(LABEL_PX, BLACK)).unwrap();
        let first = placed
            .iter()
            .find(|l| l.series == 0 && l.point == 0)
            .unwrap();
        assert_eq!(
            (first.rect.w, first.rect.h),
            (w + 2 * LABEL_PAD, h + 2 * LABEL_PAD)
        );
    }

    #[test]
    fn nothing_is_drawn_right_of_the_frame() {
        // Labels next to the right edge used to run past the frame and be cut off there.
        let s = crowded();
        let p = plot(&s);
        let g = geometry(&p).unwrap();
        let img = render(&p).unwrap();
        let strip_x = g.area.right() + 2;
        for y in 0..(PLOT_H as u32 - 10) {
            for x in strip_x as u32..img.width() {
                assert_eq!(img.get_pixel(x, y).0, [255, 255, 255], "ink at ({x}, {y})");
            }
        }
    }

    #[test]
    fn a_non_ascii_title_renders() {
        let s = [series()];
        let with = |title: &'static str| render(&LinePlot { title, ..plot(&s) }).unwrap();
        // Only non-ASCII; and the same count of characters the font lacks (its .notdef box).
        let (empty, greek, missing) = (
            with(""),
            with("é ∞ σ µ"),
            with("\u{E000} \u{E001} \u{E002} \u{E003}"),
        );
        let band = |img: &RgbImage| -> Vec<[u8; 3]> {
            (0..TOP as u32 - 5)
                .flat_map(|y| (0..img.width()).map(move |x| (x, y)))
                .map(|(x, y)| img.get_pixel(x, y).0)
                .collect()
        };
        assert!(band(&empty).iter().all(|p| *p == [255, 255, 255]));
        let inked = band(&greek)
            .iter()
            .filter(|p| **p != [255, 255, 255])
            .count();
        assert!(inked > 50, "{inked}");
        assert_ne!(band(&greek), band(&missing));
        assert_eq!(greek.dimensions(), empty.dimensions());
    }

    #[test]
    fn bad_inputs_are_errors() {
        let mut s = series();
        s.p10.pop();
        let e = render(&plot(&[s]));
        assert!(matches!(e, Err(PlotError::Ragged(_))));
        let nan = Series {
            label: "n".into(),
            x: vec![f64::NAN],
            median: vec![1.0],
            p10: vec![1.0],
            p90: vec![1.0],
            point_labels: Vec::new(),
        };
        let e = render(&plot(&[nan]));
        assert!(matches!(e, Err(PlotError::NoData)));
    }
}
