//! The report's plot: per scene, each kernel's walk time against its largest relative
//! time difference from the scalar walker (log axis; the kernels that reproduce it bit for
//! bit sit on the axis' floor, marked "0").

use super::Row;
use super::scenes::Scene;
use plotters::prelude::*;
use plotters::style::FontStyle;
use spherical_traversal::Kernel;
use std::path::Path;

/// Where the plot's labels' font is looked for when none is given.
const SYSTEM_FONTS: [&str; 5] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
];

/// The largest time difference the plot shows as such; 0 is drawn here.
const FLOOR: f64 = 1e-17;

/// The bytes of the font at `path`, or of the first system font found.
pub fn font(path: Option<&Path>) -> Result<&'static [u8], String> {
    let candidates: Vec<&Path> = match path {
        Some(p) => vec![p],
        None => SYSTEM_FONTS.iter().map(Path::new).collect(),
    };
    for p in &candidates {
        if let Ok(bytes) = std::fs::read(p) {
            return Ok(Box::leak(bytes.into_boxed_slice()));
        }
    }
    Err(match path {
        Some(p) => format!("cannot read the font {}", p.display()),
        None => format!(
            "no font for the plot's labels among {}; give one with --font",
            SYSTEM_FONTS.join(", ")
        ),
    })
}

/// The kernel's colour (by lane count) and whether its marker is filled circle (f64) or a
/// triangle (f32).
fn style(kernel: Kernel) -> (RGBColor, bool) {
    match kernel {
        Kernel::F64x4 => (RGBColor(31, 119, 180), true),
        Kernel::F32x8 => (RGBColor(44, 160, 44), false),
        Kernel::F64x8 => (RGBColor(44, 160, 44), true),
        Kernel::F32x16 => (RGBColor(214, 39, 40), false),
        _ => (BLACK, true),
    }
}

type DrawResult<T> = Result<T, String>;

fn draw_err<E: std::fmt::Debug>(e: E) -> String {
    format!("drawing the plot: {e:?}")
}

/// Draws the plot of `rows` into an RGB buffer of `size`.
fn draw(
    buf: &mut [u8],
    size: (u32, u32),
    scenes: &[Scene],
    rows: &[Row],
    cpu: &str,
) -> DrawResult<()> {
    let root = BitMapBackend::with_buffer(buf, size).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err)?;
    let (head, body) = root.split_vertically(44);
    head.draw_text(
        &format!("Walk time against the largest relative time difference from the scalar walker ({cpu}, one thread)"),
        &("sans-serif", 20).into_font().color(&BLACK),
        (16, 14),
    )
    .map_err(draw_err)?;
    let panels = body.split_evenly((2, scenes.len().div_ceil(2)));
    for (k, (panel, scene)) in panels.iter().zip(scenes).enumerate() {
        let mine: Vec<&Row> = rows.iter().filter(|r| r.scene == scene.name).collect();
        let x_max = mine.iter().map(|r| r.walk_ms).fold(0.0, f64::max) * 1.15;
        let mut chart = ChartBuilder::on(panel)
            .caption(scene.name, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..x_max.max(1e-3), (FLOOR / 3.0..1e-2).log_scale())
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .x_desc("walk time (ms)")
            .y_desc("max rel. time difference")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_labels(6)
            .y_label_formatter(&|y| {
                if *y <= FLOOR * 1.01 {
                    "0".to_string()
                } else {
                    format!("{y:.0e}")
                }
            })
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(draw_err)?;
        chart
            .draw_series(std::iter::once(Text::new(
                "0: bit for bit",
                (x_max * 0.02, FLOOR * 2.5),
                ("sans-serif", 13).into_font().color(&RGBColor(90, 90, 90)),
            )))
            .map_err(draw_err)?;
        for r in mine {
            let (colour, double) = style(r.kernel);
            let at = (r.walk_ms, r.max_time.max(FLOOR));
            let name = r.kernel.to_string();
            let legend = k == 0;
            if double {
                let s = chart
                    .draw_series(std::iter::once(Circle::new(at, 6, colour.filled())))
                    .map_err(draw_err)?;
                if legend {
                    s.label(name)
                        .legend(move |(x, y)| Circle::new((x, y), 6, colour.filled()));
                }
            } else {
                let s = chart
                    .draw_series(std::iter::once(TriangleMarker::new(at, 8, colour.filled())))
                    .map_err(draw_err)?;
                if legend {
                    s.label(name)
                        .legend(move |(x, y)| TriangleMarker::new((x, y), 8, colour.filled()));
                }
            }
        }
        if k == 0 {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .draw()
                .map_err(draw_err)?;
        }
    }
    root.present().map_err(draw_err)
}

/// Writes the plot of `rows` to `path` as a PNG, its labels in `font`.
pub fn write(
    path: &Path,
    scenes: &[Scene],
    rows: &[Row],
    cpu: &str,
    font: &'static [u8],
) -> DrawResult<()> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, font)
        .map_err(|_| "the font is not a TrueType font plotters can read".to_string())?;
    let size = (1800u32, 900u32);
    let mut buf = vec![0u8; (size.0 * size.1 * 3) as usize];
    draw(&mut buf, size, scenes, rows, cpu)?;
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), size.0, size.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder
        .write_header()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    writer
        .write_image_data(&buf)
        .map_err(|e| format!("{}: {e}", path.display()))
}
