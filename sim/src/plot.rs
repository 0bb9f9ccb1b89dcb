//! Line plots with percentile bands, as PNG: one curve per series (median line with point
//! markers, the p10–p90 band shaded in the series' colour), "nice" axis ticks with labels,
//! axis titles, a title and a legend. Text uses the bitmap font of [`crate::raster`].
//!
//! Geometry: a 960 x 600 px plot (wider if a legend line needs it), the legend rows below; the data range is padded by 5 % on each side (a
//! degenerate range is widened to ±1 unit, or ±10 % of the value); larger y is up. The band
//! between two consecutive points is the quadrilateral between their (p10, p90) intervals,
//! linear in x, filled column by column; points with equal x draw their interval as a
//! vertical bar. Each point may carry a short label in the series' colour (1x font).

use crate::raster::{
    Dir, GLYPH_H, Rect, TEXT_SCALE, TextStyle, draw_text, fill_rect, frame, nice_ticks, put,
    text_width,
};
use image::{Rgb, RgbImage};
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

/// Smallest canvas width (px); wider when a legend line needs it.
const MIN_W: i64 = 960;
/// Height of the plot part of the canvas (px); the legend adds its rows below.
const PLOT_H: i64 = 600;
const LEFT: i64 = 120;
const RIGHT: i64 = 30;
const TOP: i64 = 50;
const BOTTOM: i64 = 80;
const WHITE: Rgb<u8> = Rgb([255, 255, 255]);
const BLACK: Rgb<u8> = Rgb([0, 0, 0]);
const GRID: Rgb<u8> = Rgb([225, 225, 225]);

/// Colour of series `i` (matplotlib's tab10).
fn colour(i: usize) -> Rgb<u8> {
    const TAB10: [[u8; 3]; 10] = [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [127, 127, 127],
        [188, 189, 34],
        [23, 190, 207],
    ];
    Rgb(TAB10[i % 10])
}

/// `c` at 25 % over white.
fn light(c: Rgb<u8>) -> Rgb<u8> {
    Rgb(c
        .0
        .map(|v| (255.0 - 0.25 * (255.0 - f64::from(v))).round() as u8))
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

fn rect(x: i64, y: i64, w: i64, h: i64) -> Rect {
    Rect { x, y, w, h }
}

/// Draw the plot: axes and curves on top, the legend (one row per series, then the key
/// to line and band) below the x-axis title.
pub fn render(plot: &LinePlot<'_>) -> Result<RgbImage, PlotError> {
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
    let text_h = GLYPH_H * TEXT_SCALE;
    let row_h = text_h + 6;
    let legend: Vec<String> = plot
        .series
        .iter()
        .map(|s| s.label.clone())
        .chain(std::iter::once(
            "line: median, band: 10th to 90th percentile".to_string(),
        ))
        .collect();
    let legend_w = legend
        .iter()
        .map(|r| text_width(r, TEXT_SCALE))
        .max()
        .unwrap_or(0)
        + 44;
    let width = MIN_W
        .max(legend_w + LEFT + RIGHT)
        .max(text_width(plot.title, TEXT_SCALE) + 20);
    let height = PLOT_H + legend.len() as i64 * row_h + 20;
    let mut img = RgbImage::from_pixel(
        u32::try_from(width).unwrap_or(u32::MAX),
        u32::try_from(height).unwrap_or(u32::MAX),
        WHITE,
    );
    let area = rect(LEFT, TOP, width - LEFT - RIGHT, PLOT_H - TOP - BOTTOM);
    let px = |x: f64| area.x + ((x - x0) / (x1 - x0) * (area.w - 1) as f64).round() as i64;
    let py =
        |y: f64| area.bottom() - 1 - ((y - y0) / (y1 - y0) * (area.h - 1) as f64).round() as i64;
    let all = Rect::of_image(&img);
    let black = TextStyle::new(BLACK);
    // Grid lines, ticks and tick labels.
    for t in &nice_ticks(x0, x1) {
        let x = px(t.value);
        fill_rect(&mut img, rect(x, area.y, 1, area.h), GRID);
        fill_rect(&mut img, rect(x, area.bottom(), 1, 6), BLACK);
        let tw = text_width(&t.label, TEXT_SCALE);
        draw_text(
            &mut img,
            all,
            x - tw / 2,
            area.bottom() + 10,
            &t.label,
            black,
        );
    }
    let mut widest = 0;
    for t in &nice_ticks(y0, y1) {
        let y = py(t.value);
        fill_rect(&mut img, rect(area.x, y, area.w, 1), GRID);
        fill_rect(&mut img, rect(area.x - 6, y, 6, 1), BLACK);
        let tw = text_width(&t.label, TEXT_SCALE);
        widest = widest.max(tw);
        draw_text(
            &mut img,
            all,
            area.x - 10 - tw,
            y - text_h / 2 + 2,
            &t.label,
            black,
        );
    }
    // Bands first, then lines, markers and point labels on top.
    for (i, s) in plot.series.iter().enumerate() {
        let c = light(colour(i));
        let ok = |j: usize| s.x[j].is_finite() && s.p10[j].is_finite() && s.p90[j].is_finite();
        for k in (0..s.x.len()).filter(|&k| ok(k)) {
            let (xa, la, ha) = (px(s.x[k]), py(s.p10[k]), py(s.p90[k]));
            fill_rect(
                &mut img,
                rect(xa - 1, ha.min(la), 3, (la - ha).abs() + 1),
                c,
            );
            if k + 1 < s.x.len() && ok(k + 1) {
                let (xb, lb, hb) = (px(s.x[k + 1]), py(s.p10[k + 1]), py(s.p90[k + 1]));
                for x in xa.min(xb)..=xa.max(xb) {
                    let t = if xb == xa {
                        0.0
                    } else {
                        (x - xa) as f64 / (xb - xa) as f64
                    };
                    let lo = la as f64 + t * (lb - la) as f64;
                    let hi = ha as f64 + t * (hb - ha) as f64;
                    for y in lo.min(hi).round() as i64..=lo.max(hi).round() as i64 {
                        put(&mut img, area, x, y, c);
                    }
                }
            }
        }
    }
    for (i, s) in plot.series.iter().enumerate() {
        let c = colour(i);
        let pts: Vec<(i64, i64, Option<&String>)> = (0..s.x.len())
            .filter(|&k| s.x[k].is_finite() && s.median[k].is_finite())
            .map(|k| (px(s.x[k]), py(s.median[k]), s.point_labels.get(k)))
            .collect();
        for w in pts.windows(2) {
            line(&mut img, area, (w[0].0, w[0].1), (w[1].0, w[1].1), c);
        }
        for &(x, y, label) in &pts {
            fill_rect(&mut img, rect(x - 3, y - 3, 7, 7), c);
            if let Some(t) = label {
                draw_text(&mut img, area, x + 6, y - 14, t, TextStyle::new(c));
            }
        }
    }
    frame(&mut img, area, BLACK);
    // Titles.
    let tw = text_width(plot.title, TEXT_SCALE);
    draw_text(&mut img, all, (width - tw) / 2, 15, plot.title, black);
    let xw = text_width(plot.x_label, TEXT_SCALE);
    let xl = area.x + (area.w - xw) / 2;
    draw_text(&mut img, all, xl, area.bottom() + 40, plot.x_label, black);
    let yw = text_width(plot.y_label, TEXT_SCALE);
    let ystyle = TextStyle {
        dir: Dir::Up,
        ..black
    };
    let yx = (area.x - 20 - widest - text_h).max(2);
    draw_text(
        &mut img,
        all,
        yx,
        area.y + (area.h - yw) / 2,
        plot.y_label,
        ystyle,
    );
    // Legend below: a swatch of band and line per series.
    let ly = PLOT_H + 4;
    for (i, r) in legend.iter().enumerate() {
        let y = ly + i as i64 * row_h;
        if i < plot.series.len() {
            let c = colour(i);
            fill_rect(&mut img, rect(LEFT, y, 28, text_h - 2), light(c));
            fill_rect(&mut img, rect(LEFT, y + text_h / 2 - 2, 28, 3), c);
        }
        draw_text(&mut img, all, LEFT + 36, y, r, black);
    }
    Ok(img)
}

/// A 3 px wide line from `a` to `b`, clipped to `clip`.
fn line(img: &mut RgbImage, clip: Rect, a: (i64, i64), b: (i64, i64), c: Rgb<u8>) {
    let n = (b.0 - a.0).abs().max((b.1 - a.1).abs()).max(1);
    for k in 0..=n {
        let t = k as f64 / n as f64;
        let x = a.0 + ((b.0 - a.0) as f64 * t).round() as i64;
        let y = a.1 + ((b.1 - a.1) as f64 * t).round() as i64;
        for d in -1..=1 {
            put(img, clip, x + d, y, c);
            put(img, clip, x, y + d, c);
        }
    }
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

    #[test]
    fn the_band_is_shaded_and_the_median_drawn() {
        let s = [series()];
        let img = render(&LinePlot {
            title: "t",
            x_label: "x [mm]",
            y_label: "y [dB]",
            series: &s,
        })
        .unwrap();
        let (c, l) = (colour(0), light(colour(0)));
        let count = |want: Rgb<u8>| img.pixels().filter(|p| **p == want).count();
        assert!(count(c) > 100, "median line");
        assert!(count(l) > 1000, "band");
    }

    #[test]
    fn bad_inputs_are_errors() {
        let mut s = series();
        s.p10.pop();
        let e = render(&LinePlot {
            title: "t",
            x_label: "x",
            y_label: "y",
            series: &[s],
        });
        assert!(matches!(e, Err(PlotError::Ragged(_))));
        let nan = Series {
            label: "n".into(),
            x: vec![f64::NAN],
            median: vec![1.0],
            p10: vec![1.0],
            p90: vec![1.0],
            point_labels: Vec::new(),
        };
        let e = render(&LinePlot {
            title: "t",
            x_label: "x",
            y_label: "y",
            series: &[nan],
        });
        assert!(matches!(e, Err(PlotError::NoData)));
    }
}
