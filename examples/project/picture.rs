//! Writing images: colour-mapped PNG (`png`, colour maps from `colorous`) and raw `.npy`
//! (`npyz`).

use spherical_traversal::Image;
use std::fs::File;
use std::io::BufWriter;

/// The colour maps `--cmap` knows, by name.
pub const CMAPS: [(&str, colorous::Gradient); 6] = [
    ("inferno", colorous::INFERNO),
    ("magma", colorous::MAGMA),
    ("viridis", colorous::VIRIDIS),
    ("plasma", colorous::PLASMA),
    ("cividis", colorous::CIVIDIS),
    ("greys", colorous::GREYS),
];

/// The colour map called `name`, or why not.
pub fn cmap(name: &str) -> Result<colorous::Gradient, String> {
    CMAPS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, g)| *g)
        .ok_or_else(|| {
            let names: Vec<&str> = CMAPS.iter().map(|(n, _)| *n).collect();
            format!(
                "unknown colour map '{name}' (expected one of: {})",
                names.join(", ")
            )
        })
}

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

/// Writes `image` to `path` as an 8-bit RGB PNG: values mapped over `range` (log10 where
/// `log`) through `gradient`; NaN, and on a log scale values at or below zero, black.
pub fn write_png(
    path: &str,
    image: &Image,
    range: Option<(f64, f64)>,
    log: bool,
    gradient: colorous::Gradient,
) -> Result<(), String> {
    let scale = |v: f64| if log { v.log10() } else { v };
    let mut rgb = Vec::with_capacity(image.pixels().len() * 3);
    for &v in image.pixels() {
        let colour = match range {
            Some((lo, hi)) if v.is_finite() && (!log || v > 0.0) => {
                let span = scale(hi) - scale(lo);
                let t = if span > 0.0 {
                    ((scale(v.max(lo)) - scale(lo)) / span).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                gradient.eval_continuous(t)
            }
            _ => colorous::Color { r: 0, g: 0, b: 0 },
        };
        rgb.extend_from_slice(&[colour.r, colour.g, colour.b]);
    }
    let file = File::create(path).map_err(|e| format!("{path}: {e}"))?;
    let mut encoder = png::Encoder::new(
        BufWriter::new(file),
        image.width() as u32,
        image.height() as u32,
    );
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| format!("{path}: {e}"))?;
    writer
        .write_image_data(&rgb)
        .map_err(|e| format!("{path}: {e}"))?;
    writer.finish().map_err(|e| format!("{path}: {e}"))
}

/// Writes `image` to `path` as a float64 `.npy` array of shape `[PY, PX]`, row 0 first.
pub fn write_npy(path: &str, image: &Image) -> Result<(), String> {
    use npyz::WriterBuilder;
    let file = File::create(path).map_err(|e| format!("{path}: {e}"))?;
    let mut writer = npyz::WriteOptions::new()
        .default_dtype()
        .shape(&[image.height() as u64, image.width() as u64])
        .writer(BufWriter::new(file))
        .begin_nd()
        .map_err(|e| format!("{path}: {e}"))?;
    writer
        .extend(image.pixels().iter().copied())
        .map_err(|e| format!("{path}: {e}"))?;
    writer.finish().map_err(|e| format!("{path}: {e}"))
}
