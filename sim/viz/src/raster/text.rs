//! Text in a TrueType font: DejaVu Sans (`sim/viz/fonts/`, embedded in the binary, 742 KiB;
//! Bitstream Vera licence beside it), rasterised anti-aliased and kerned by `ab_glyph`, and
//! blended onto a plotters drawing area. Any character the font has draws (é, ∞, σ, µ, ...).
//!
//! Why not plotters' own text (its `ab_glyph` feature and `register_font`)? plotters 0.3.7
//! drops each glyph's left side bearing (uneven letter spacing: "sigm a", "1. 00") and puts
//! the baseline half a font size below the top of the layout box it reports, so capitals
//! stick out above that box and label boxes could not be trusted for layout. Here the box of
//! a line is exact by construction: [`measure`] and [`draw`] share one [`Line`].
//!
//! A line's box is its advance width by the font's line height (ascent above the baseline,
//! descent below), grown to any ink that reaches beyond it, so no pixel of the text falls
//! outside the box. Rotated text ([`Dir::Up`]) reads bottom to top; its box is transposed.

use ab_glyph::{Font, FontRef, OutlinedGlyph, PxScale, ScaleFont, point};
use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, Color, DrawingArea, RGBColor};
use std::sync::OnceLock;

/// The font file (DejaVu Sans 2.37, Debian's fonts-dejavu-core).
static TTF: &[u8] = include_bytes!("../../fonts/DejaVuSans.ttf");

/// The embedded font could not be parsed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the embedded TrueType font cannot be read")]
pub struct FontError;

fn face() -> Result<&'static FontRef<'static>, FontError> {
    static FACE: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FACE.get_or_init(|| FontRef::try_from_slice(TTF).ok())
        .as_ref()
        .ok_or(FontError)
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
    /// Line height (ascent + descent) in pixels.
    pub(crate) px: f32,
    pub(crate) color: RGBColor,
    pub(crate) dir: Dir,
}

impl TextStyle {
    /// Left-to-right text of line height `px`.
    pub(crate) const fn new(px: f32, color: RGBColor) -> Self {
        Self {
            px,
            color,
            dir: Dir::Right,
        }
    }

    /// The same, reading upwards.
    pub(crate) const fn up(self) -> Self {
        Self {
            dir: Dir::Up,
            ..self
        }
    }
}

/// A laid-out line: its glyph outlines and its box (unrotated, origin at the box's top-left).
struct Line {
    glyphs: Vec<OutlinedGlyph>,
    /// Offset of the pen origin (left end of the baseline) from the box's top-left corner.
    origin: (f32, f32),
    /// Box size (px), unrotated: along the text, across it.
    size: (i64, i64),
}

fn lay_out(text: &str, px: f32) -> Result<Line, FontError> {
    let font = face()?;
    let scaled = font.as_scaled(PxScale::from(px.max(1.0)));
    let ascent = scaled.ascent();
    let mut pen = 0.0_f32;
    let mut prev = None;
    let mut glyphs = Vec::new();
    // Ink bounds relative to the pen origin; start with the line box.
    let (mut x0, mut x1, mut y0, mut y1) = (0.0_f32, 0.0_f32, -ascent, -scaled.descent());
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            pen += scaled.kern(p, id);
        }
        prev = Some(id);
        let glyph = id.with_scale_and_position(scaled.scale(), point(pen, 0.0));
        pen += scaled.h_advance(id);
        if let Some(outline) = font.outline_glyph(glyph) {
            let b = outline.px_bounds();
            x0 = x0.min(b.min.x);
            x1 = x1.max(b.max.x);
            y0 = y0.min(b.min.y);
            y1 = y1.max(b.max.y);
            glyphs.push(outline);
        }
    }
    x1 = x1.max(pen);
    let (x0, y0) = (x0.floor(), y0.floor());
    Ok(Line {
        glyphs,
        origin: (-x0, -y0),
        size: ((x1 - x0).ceil() as i64, (y1.ceil() - y0) as i64),
    })
}

/// Size (width, height) in pixels of the box `text` occupies on the canvas.
pub(crate) fn measure(text: &str, style: TextStyle) -> Result<(i64, i64), FontError> {
    if text.is_empty() {
        return Ok((0, 0));
    }
    let (along, across) = lay_out(text, style.px)?.size;
    Ok(match style.dir {
        Dir::Right => (along, across),
        Dir::Up => (across, along),
    })
}

/// Width in pixels of `text` drawn left to right (0 for an empty string).
pub(crate) fn width(text: &str, px: f32) -> Result<i64, FontError> {
    Ok(measure(text, TextStyle::new(px, RGBColor(0, 0, 0)))?.0)
}

/// Line height in pixels of text of size `px` (the height of the box of most strings).
pub(crate) fn line_height(px: f32) -> Result<i64, FontError> {
    Ok(measure("Ag", TextStyle::new(px, RGBColor(0, 0, 0)))?.1)
}

/// Why text could not be drawn.
#[derive(Debug, thiserror::Error)]
pub(crate) enum TextError {
    /// The font could not be read.
    #[error(transparent)]
    Font(#[from] FontError),
    /// The backend refused a pixel.
    #[error("drawing text: {0}")]
    Draw(String),
}

/// Draw `text` with the top-left corner of its box (as [`measure`] gives it) at (`x`, `y`).
pub(crate) fn draw(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    text: &str,
    style: TextStyle,
    x: i64,
    y: i64,
) -> Result<(), TextError> {
    if text.is_empty() {
        return Ok(());
    }
    let line = lay_out(text, style.px)?;
    let along = line.size.0;
    let mut pixels: Vec<(i64, i64, f32)> = Vec::new();
    for g in &line.glyphs {
        let b = g.px_bounds();
        let (gx, gy) = (
            (b.min.x + line.origin.0) as i64,
            (b.min.y + line.origin.1) as i64,
        );
        g.draw(|px, py, c| {
            if c > 0.0 {
                pixels.push((gx + i64::from(px), gy + i64::from(py), c.min(1.0)));
            }
        });
    }
    for (tx, ty, c) in pixels {
        let (px, py) = match style.dir {
            Dir::Right => (x + tx, y + ty),
            Dir::Up => (x + ty, y + along - 1 - tx),
        };
        let (Ok(px), Ok(py)) = (i32::try_from(px), i32::try_from(py)) else {
            continue;
        };
        area.draw_pixel((px, py), &style.color.mix(f64::from(c)))
            .map_err(|e| TextError::Draw(e.to_string()))?;
    }
    Ok(())
}

/// Draw `text` in `fill` with a one-pixel `halo` around it (readable on any colour). The box
/// is that of [`measure`] grown by one pixel on each side, its top-left at (`x`, `y`).
pub(crate) fn draw_with_halo(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    text: &str,
    style: TextStyle,
    halo: RGBColor,
    x: i64,
    y: i64,
) -> Result<(), TextError> {
    let dark = TextStyle {
        color: halo,
        ..style
    };
    for dy in 0..=2 {
        for dx in 0..=2 {
            if (dx, dy) != (1, 1) {
                draw(area, text, dark, x + dx, y + dy)?;
            }
        }
    }
    draw(area, text, style, x + 1, y + 1)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use plotters::prelude::{BLACK, IntoDrawingArea, WHITE};

    /// Draw `text` on a white canvas at (20, 30); return the ink bounds and the canvas size.
    fn ink(text: &str, style: TextStyle) -> Option<(i64, i64, i64, i64)> {
        let (w, h) = (600_u32, 600_u32);
        let mut buf = vec![255_u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            root.fill(&WHITE).unwrap();
            draw(&root, text, style, 20, 30).unwrap();
        }
        let mut b: Option<(i64, i64, i64, i64)> = None;
        for (i, px) in buf.chunks(3).enumerate() {
            if px != [255, 255, 255] {
                let (x, y) = ((i as u32 % w) as i64, (i as u32 / w) as i64);
                b = Some(b.map_or((x, y, x, y), |(a, c, d, e)| {
                    (a.min(x), c.min(y), d.max(x), e.max(y))
                }));
            }
        }
        b
    }

    #[test]
    fn ink_stays_inside_the_measured_box_and_fills_it() {
        for dir in [Dir::Right, Dir::Up] {
            let style = TextStyle {
                dir,
                ..TextStyle::new(20.0, BLACK)
            };
            for text in ["Éjpy∞σµ|", "fjord_(x) [m]", "0.25", "AV Wa Té"] {
                let (w, h) = measure(text, style).unwrap();
                let (x0, y0, x1, y1) = ink(text, style).expect("ink");
                assert!(
                    x0 >= 20 && y0 >= 30,
                    "{text:?} {dir:?}: ink starts before the box"
                );
                assert!(
                    x1 < 20 + w && y1 < 30 + h,
                    "{text:?} {dir:?}: ink ({x1}, {y1}) past the box {w} x {h}"
                );
                // Tight along the text: the box is not much wider than the ink.
                let (ink_along, box_along) = match dir {
                    Dir::Right => (x1 - x0 + 1, w),
                    Dir::Up => (y1 - y0 + 1, h),
                };
                assert!(
                    box_along - ink_along <= 6,
                    "{text:?}: {box_along} vs {ink_along}"
                );
            }
        }
    }

    #[test]
    fn widths_add_up_and_non_ascii_has_glyphs() {
        let a = width("pose error", 17.0).unwrap();
        let b = width("pose error pose error", 17.0).unwrap();
        assert!((b - 2 * a).abs() <= 8, "{a} {b}");
        assert_eq!(width("", 17.0).unwrap(), 0);
        // é, ∞, σ, µ have real glyphs (not the font's .notdef box, glyph 0) and draw ink.
        let font = face().unwrap();
        for c in ['é', '∞', 'σ', 'µ', 'φ', '±'] {
            assert_ne!(font.glyph_id(c).0, 0, "{c} missing from the font");
            assert!(
                ink(&c.to_string(), TextStyle::new(20.0, BLACK)).is_some(),
                "{c}"
            );
        }
        assert_eq!(font.glyph_id('\u{E000}').0, 0);
        assert!(line_height(17.0).unwrap() >= 17);
    }
}
