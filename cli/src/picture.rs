//! Colour-mapped PNG images (`png`, colour maps from `colorous`) with a colour bar below
//! them: the colour map from the range's low end to its high end, labelled with both
//! values (glyphs of `font8x8`).

use spherical_traversal::Image;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

/// The colour maps `--cmap` knows, by name.
pub const CMAPS: &[(&str, colorous::Gradient)] = &[
    ("inferno", colorous::INFERNO),
    ("magma", colorous::MAGMA),
    ("viridis", colorous::VIRIDIS),
    ("plasma", colorous::PLASMA),
    ("cividis", colorous::CIVIDIS),
    ("greys", colorous::GREYS),
];

/// Decades below the brightest pixel that a log scale shows.
const DECADES: f64 = 4.0;

/// The range of values the colours span: finite pixels from the smallest to the largest
/// (log scale: positive ones, at most [`DECADES`] below the largest). `None` where no
/// pixel has a colour.
pub fn range(image: &Image, log: bool) -> Option<(f64, f64)> {
    let shown = image
        .pixels()
        .iter()
        .copied()
        .filter(|v| v.is_finite() && (!log || *v > 0.0));
    let (lo, hi) = shown.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo > hi {
        return None;
    }
    Some(if log {
        (lo.max(hi * 10f64.powf(-DECADES)), hi)
    } else {
        (lo, hi)
    })
}

/// How values become colours.
pub struct Style {
    /// The values from the colour map's first colour to its last (`None`: all black).
    pub range: Option<(f64, f64)>,
    /// Colours linear in `log10` of the value.
    pub log: bool,
    /// The colour map.
    pub gradient: colorous::Gradient,
    /// Whether to draw the colour bar below the image.
    pub colour_bar: bool,
}

impl Style {
    /// The colour of value `v`: black for NaN and, on a log scale, for values at or
    /// below zero.
    fn colour(&self, v: f64) -> [u8; 3] {
        let Some((lo, hi)) = self.range else {
            return BLACK;
        };
        if !v.is_finite() || (self.log && v <= 0.0) {
            return BLACK;
        }
        let scale = |v: f64| if self.log { v.log10() } else { v };
        let span = scale(hi) - scale(lo);
        let t = if span > 0.0 {
            ((scale(v.max(lo)) - scale(lo)) / span).clamp(0.0, 1.0)
        } else {
            1.0
        };
        self.at(t)
    }

    /// The colour map's colour at `t` in `[0, 1]`.
    fn at(&self, t: f64) -> [u8; 3] {
        let c = self.gradient.eval_continuous(t);
        [c.r, c.g, c.b]
    }
}

const BLACK: [u8; 3] = [0, 0, 0];
const WHITE: [u8; 3] = [255, 255, 255];

/// Whether the PNG got its colour bar.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bar {
    /// Drawn below the image.
    Drawn,
    /// Not asked for, or no pixel has a colour.
    Off,
    /// Asked for, but the image is narrower than its labels.
    TooNarrow,
}

/// The colour bar's layout, in font pixels (each [`GLYPH`] wide and high, scaled by the
/// strip's `scale`): a margin, the bar, a gap, one row of labels, a margin.
const MARGIN: usize = 4;
const BAR: usize = 8;
const GAP: usize = 3;
const GLYPH: usize = 8;

/// The colour bar for an image `width` pixels wide: RGB rows, `width` pixels each, or
/// `None` where its labels do not fit.
fn colour_bar(width: usize, style: &Style) -> Option<Vec<u8>> {
    let (lo, hi) = style.range?;
    let low = format!("{lo:.3e}");
    let high = format!("{hi:.3e}");
    let middle = if style.log { "log scale" } else { "linear" };
    // Glyphs at twice their size where they fit, else at their own; the middle label only
    // where there is room for it.
    let needed = |scale: usize, with_middle: bool| {
        let chars = low.len() + high.len() + if with_middle { middle.len() + 4 } else { 2 };
        (2 * MARGIN + chars * GLYPH) * scale
    };
    let (scale, with_middle) = [(2, true), (1, true), (1, false)]
        .into_iter()
        .find(|&(s, m)| needed(s, m) <= width)?;
    let margin = MARGIN * scale;
    let rows = (2 * MARGIN + BAR + GAP + GLYPH) * scale;
    let mut strip = vec![0u8; rows * width * 3];
    let mut put = |row: usize, col: usize, colour: [u8; 3]| {
        let at = (row * width + col) * 3;
        strip[at..at + 3].copy_from_slice(&colour);
    };
    // The bar: the first column the colour of `lo`, the last of `hi`.
    let (first, last) = (margin, width - 1 - margin);
    for col in first..=last {
        let colour = style.at((col - first) as f64 / (last - first) as f64);
        for row in margin..margin + BAR * scale {
            put(row, col, colour);
        }
    }
    let top = margin + (BAR + GAP) * scale;
    let text_width = |s: &str| s.len() * GLYPH * scale;
    let mut label = |text: &str, left: usize| {
        for (n, ch) in text.chars().enumerate() {
            let glyph = font8x8::legacy::BASIC_LEGACY[(ch as usize).min(127)];
            for (y, bits) in glyph.iter().enumerate() {
                for x in 0..GLYPH {
                    if bits >> x & 1 == 1 {
                        for (dy, dx) in (0..scale).flat_map(|a| (0..scale).map(move |b| (a, b))) {
                            let col = left + (n * GLYPH + x) * scale + dx;
                            put(top + y * scale + dy, col, WHITE);
                        }
                    }
                }
            }
        }
    };
    label(&low, first);
    label(&high, last + 1 - text_width(&high));
    if with_middle {
        label(middle, (width - text_width(middle)) / 2);
    }
    Some(strip)
}

/// Writes `image` to `path` as an 8-bit RGB PNG, its values coloured by `style`, with the
/// colour bar below it where `style` asks for one and it fits.
pub fn write_png(path: &Path, image: &Image, style: &Style) -> Result<Bar, String> {
    let width = image.width();
    let mut rgb: Vec<u8> = image
        .pixels()
        .iter()
        .flat_map(|&v| style.colour(v))
        .collect();
    let bar = match style.colour_bar.then(|| colour_bar(width, style)) {
        Some(Some(strip)) => {
            rgb.extend_from_slice(&strip);
            Bar::Drawn
        }
        Some(None) if style.range.is_some() => Bar::TooNarrow,
        _ => Bar::Off,
    };
    let height = rgb.len() / (3 * width);
    let name = path.display();
    let file = File::create(path).map_err(|e| format!("{name}: {e}"))?;
    let mut encoder = png::Encoder::new(BufWriter::new(file), width as u32, height as u32);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| format!("{name}: {e}"))?;
    writer
        .write_image_data(&rgb)
        .map_err(|e| format!("{name}: {e}"))?;
    writer.finish().map_err(|e| format!("{name}: {e}"))?;
    Ok(bar)
}
