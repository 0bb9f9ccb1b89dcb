//! Line plots with percentile bands, as PNG: one curve per series (median line with point
//! markers, the p10–p90 band shaded in the series' colour), "nice" axis ticks with labels,
//! axis titles, a title and a legend. Text uses the bitmap font of [`crate::raster`].
//!
//! Geometry: a fixed 960 x 600 px canvas; the data range is padded by 5 % on each side (a
//! degenerate range is widened to ±1 unit, or ±10 % of the value); larger y is up. The band
//! between two consecutive points is the quadrilateral between their (p10, p90) intervals,
//! linear in x, filled column by column; points with equal x draw their interval as a
//! vertical bar.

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

const W: i64 = 960;
const H: i64 = 600;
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

/// Draw the plot.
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
    let mut img = RgbImage::from_pixel(W as u32, H as u32, WHITE);
    let area = Rect {
        x: LEFT,
        y: TOP,
        w: W - LEFT - RIGHT,
        h: H - TOP - BOTTOM,
    };
    let px = |x: f64| area.x + ((x - x0) / (x1 - x0) * (area.w - 1) as f64).round() as i64;
    let py =
        |y: f64| area.bottom() - 1 - ((y - y0) / (y1 - y0) * (area.h - 1) as f64).round() as i64;
    let all = Rect::of_image(&img);
    let text_h = GLYPH_H * TEXT_SCALE;
    // Grid lines and ticks.
    let xt = nice_ticks(x0, x1);
    let yt = nice_ticks(y0, y1);
    for t in &xt {
        let x = px(t.value);
        fill_rect(
            &mut img,
            Rect {
                x,
                y: area.y,
                w: 1,
                h: area.h,
            },
            GRID,
        );
        fill_rect(
            &mut img,
            Rect {
                x,
                y: area.bottom(),
                w: 1,
                h: 6,
            },
            BLACK,
        );
        let tw = text_width(&t.label, TEXT_SCALE);
        draw_text(
            &mut img,
            all,
            x - tw / 2,
            area.bottom() + 10,
            &t.label,
            TextStyle::new(BLACK),
        );
    }
    let mut widest = 0;
    for t in &yt {
        let y = py(t.value);
        fill_rect(
            &mut img,
            Rect {
                x: area.x,
                y,
                w: area.w,
                h: 1,
            },
            GRID,
        );
        fill_rect(
            &mut img,
            Rect {
                x: area.x - 6,
                y,
                w: 6,
                h: 1,
            },
            BLACK,
        );
        let tw = text_width(&t.label, TEXT_SCALE);
        widest = widest.max(tw);
        draw_text(
            &mut img,
            all,
            area.x - 10 - tw,
            y - text_h / 2 + 2,
            &t.label,
            TextStyle::new(BLACK),
        );
    }
    // Bands first, then lines and markers on top.
    for (i, s) in plot.series.iter().enumerate() {
        let c = light(colour(i));
        for k in 0..s.x.len() {
            let ok = |j: usize| s.x[j].is_finite() && s.p10[j].is_finite() && s.p90[j].is_finite();
            if !ok(k) {
                continue;
            }
            let (xa, la, ha) = (px(s.x[k]), py(s.p10[k]), py(s.p90[k]));
            fill_rect(
                &mut img,
                Rect {
                    x: xa - 1,
                    y: ha.min(la),
                    w: 3,
                    h: (la - ha).abs() + 1,
                },
                c,
            );
            if k + 1 < s.x.len() && ok(k + 1) {
                let (xb, lb, hb) = (px(s.x[k + 1]), py(s.p10[k + 1]), py(s.p90[k + 1]));
                let (from, to) = (xa.min(xb), xa.max(xb));
                for x in from..=to {
                    let t = if xb == xa {
                        0.0
                    } else {
                        (x - xa) as f64 / (xb - xa) as f64
                    };
                    let lo = la as f64 + t * (lb - la) as f64;
                    let hi = ha as f64 + t * (hb - ha) as f64;
                    let (a, b) = (lo.min(hi).round() as i64, lo.max(hi).round() as i64);
                    for y in a..=b {
                        put(&mut img, area, x, y, c);
                    }
                }
            }
        }
    }
    for (i, s) in plot.series.iter().enumerate() {
        let c = colour(i);
        let pts: Vec<(i64, i64)> =
            s.x.iter()
                .zip(&s.median)
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|(x, y)| (px(*x), py(*y)))
                .collect();
        for w in pts.windows(2) {
            line(&mut img, area, w[0], w[1], c);
        }
        for &(x, y) in &pts {
            fill_rect(
                &mut img,
                Rect {
                    x: x - 3,
                    y: y - 3,
                    w: 7,
                    h: 7,
                },
                c,
            );
        }
    }
    frame(&mut img, area, BLACK);
    // Titles.
    let tw = text_width(plot.title, TEXT_SCALE);
    draw_text(
        &mut img,
        all,
        (W - tw) / 2,
        15,
        plot.title,
        TextStyle::new(BLACK),
    );
    let xw = text_width(plot.x_label, TEXT_SCALE);
    draw_text(
        &mut img,
        all,
        area.x + (area.w - xw) / 2,
        area.bottom() + 40,
        plot.x_label,
        TextStyle::new(BLACK),
    );
    let yw = text_width(plot.y_label, TEXT_SCALE);
    let ystyle = TextStyle {
        dir: Dir::Up,
        ..TextStyle::new(BLACK)
    };
    draw_text(
        &mut img,
        all,
        (area.x - 20 - widest - text_h).max(2),
        area.y + (area.h - yw) / 2,
        plot.y_label,
        ystyle,
    );
    // Legend (top right, inside the plot): a swatch of band and line per series.
    let rows: Vec<String> = plot
        .series
        .iter()
        .map(|s| s.label.clone())
        .chain(std::iter::once("line: median, band: p10-p90".to_string()))
        .collect();
    let lw = rows
        .iter()
        .map(|r| text_width(r, TEXT_SCALE))
        .max()
        .unwrap_or(0)
        + 44;
    let lh = rows.len() as i64 * (text_h + 6) + 8;
    let lx = area.right() - lw - 8;
    let ly = area.y + 8;
    fill_rect(
        &mut img,
        Rect {
            x: lx,
            y: ly,
            w: lw,
            h: lh,
        },
        WHITE,
    );
    frame(
        &mut img,
        Rect {
            x: lx,
            y: ly,
            w: lw,
            h: lh,
        },
        BLACK,
    );
    for (i, r) in rows.iter().enumerate() {
        let y = ly + 6 + i as i64 * (text_h + 6);
        if i < plot.series.len() {
            let c = colour(i);
            fill_rect(
                &mut img,
                Rect {
                    x: lx + 6,
                    y,
                    w: 28,
                    h: text_h - 2,
                },
                light(c),
            );
            fill_rect(
                &mut img,
                Rect {
                    x: lx + 6,
                    y: y + text_h / 2 - 2,
                    w: 28,
                    h: 3,
                },
                c,
            );
        }
        draw_text(&mut img, all, lx + 40, y, r, TextStyle::new(BLACK));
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
