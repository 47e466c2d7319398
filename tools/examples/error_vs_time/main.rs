//! Error against run time: every kernel on ordinary and stiff scenes, against the scalar
//! walker (the reference) and, for projections of a constant field, against the exact
//! image.
//!
//! ```text
//! cargo run --release -p spherical-traversal-tools --example error_vs_time -- [--scale S] [--repeats N] [--out DIR] [--font TTF]
//! ```
//! Writes `DIR/error-vs-time.md` (a table) and `DIR/error-vs-time.png` (run time against
//! the largest relative time error, one panel per scene); `DIR` defaults to `docs`.
//! `--scale` multiplies the number of rays of every scene (default 1: 65,536 rays or
//! pixels in most scenes), `--repeats` is the number of timed runs of which the best counts
//! (default 3). The plot's labels need a TrueType font: `--font`, else the first of a few
//! usual system fonts (DejaVu Sans, Liberation Sans, ...).
//!
//! Per scene and kernel, one thread:
//! * walk: the best time of walking every ray (visits counted, not stored); the fraction
//!   of rays whose voxel sequence (or error) differs from the scalar walker's; over the
//!   rays whose sequences agree, the largest and the median difference of a visit's
//!   enter or exit time from the scalar walker's, relative to the ray's time scale
//!   `r_max / |d| + |t_closest|` (the scale of the kernels' documented error bound);
//! * projection (scenes that are a camera's pixels, but for the 1024^3 grid, whose field
//!   would take 8 GB): the best time of a `sum` image of a random field, its largest pixel
//!   difference from the scalar walker's image, and the largest pixel difference of the
//!   image of the field 1 from the exact image (each line's chord through the shells,
//!   computed in double-double), both relative to the image's largest pixel.

mod plot;
mod scenes;

use scenes::Scene;
use spherical_traversal::{Csr, Kernel, Ray, SphericalGrid, Sum, WalkError};
use spherical_traversal_tools::image_difference;
use std::fmt::Write as _;
use std::hint::black_box;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;
use test_support::{Rng, count_visits, line_dd};

/// One kernel on one scene.
pub struct Row {
    pub scene: &'static str,
    pub kernel: Kernel,
    /// Best walk time, milliseconds.
    pub walk_ms: f64,
    /// Visits walked.
    pub visits: usize,
    /// Fraction of rays whose voxel sequence differs from the scalar walker's.
    pub differ: f64,
    /// Largest and median relative time difference from the scalar walker's.
    pub max_time: f64,
    pub median_time: f64,
    /// Projection: best time (ms), largest relative pixel difference from the scalar
    /// image, from the exact image.
    pub projection: Option<(f64, f64, f64)>,
}

struct Options {
    scale: f64,
    repeats: usize,
    out: PathBuf,
    font: Option<PathBuf>,
}

fn options() -> Result<Options, String> {
    let mut o = Options {
        scale: 1.0,
        repeats: 3,
        out: PathBuf::from("docs"),
        font: None,
    };
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let mut value = || args.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--scale" => {
                o.scale = value()?
                    .parse()
                    .ok()
                    .filter(|s: &f64| *s > 0.0 && s.is_finite())
                    .ok_or("--scale takes a positive number")?
            }
            "--repeats" => {
                o.repeats = value()?
                    .parse()
                    .ok()
                    .filter(|&n| n > 0)
                    .ok_or("--repeats takes a positive integer")?
            }
            "--out" => o.out = PathBuf::from(value()?),
            "--font" => o.font = Some(PathBuf::from(value()?)),
            _ => return Err(format!("unknown option {flag}")),
        }
    }
    Ok(o)
}

/// The best of `repeats` timings of `f`, in milliseconds.
fn best_ms(repeats: usize, mut f: impl FnMut()) -> f64 {
    (0..repeats)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64() * 1e3
        })
        .fold(f64::INFINITY, f64::min)
}

/// The scale of `ray`'s times: the time it takes to cross the outer radius plus the
/// magnitude of its time of closest approach to the centre.
fn time_scale(grid: &SphericalGrid, ray: &Ray) -> f64 {
    let rel = ray.origin - grid.center();
    let t_closest = -rel.dot(ray.direction) / ray.direction.length_squared();
    grid.r_max() / ray.direction.length() + t_closest.abs()
}

/// Each ray's error, if any.
fn errors_by_ray(csr: &Csr, n: usize) -> Vec<Option<WalkError>> {
    let mut out = vec![None; n];
    for &(i, e) in &csr.errors {
        out[i] = Some(e);
    }
    out
}

/// The walk columns of `kernel`'s row: differing fraction, largest and median relative
/// time difference from `reference` (the scalar walker's).
fn compare_walks(scene: &Scene, reference: &Csr, got: &Csr) -> (f64, f64, f64) {
    let n = scene.rays.len();
    let (want_err, got_err) = (errors_by_ray(reference, n), errors_by_ray(got, n));
    let mut differ = 0;
    let mut errors = Vec::new();
    for (i, ray) in scene.rays.iter().enumerate() {
        let (a, b) = (got.visits_of(i), reference.visits_of(i));
        let same = want_err[i] == got_err[i]
            && a.len() == b.len()
            && a.iter().zip(b).all(|(x, y)| x.index == y.index);
        if !same {
            differ += 1;
            continue;
        }
        let scale = time_scale(&scene.grid, ray);
        for (x, y) in a.iter().zip(b) {
            errors.push((x.t_enter - y.t_enter).abs() / scale);
            errors.push((x.t_exit - y.t_exit).abs() / scale);
        }
    }
    let max = errors.iter().copied().fold(0.0, f64::max);
    let median = if errors.is_empty() {
        0.0
    } else {
        let mid = errors.len() / 2;
        *errors.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    (differ as f64 / n as f64, max, median)
}

/// The exact image of the field 1: each pixel's line's length inside the shells (in
/// world units; the cameras' lines have unit directions), in double-double.
fn exact_image(scene: &Scene) -> Vec<f64> {
    let grid = &scene.grid;
    let (r0, r_max) = (grid.radial_edges()[0], grid.r_max());
    scene
        .rays
        .iter()
        .map(|ray| {
            let line = line_dd(ray, grid.center());
            let half = |r: f64| line.half(r).map_or(0.0, |h| h.f());
            2.0 * (half(r_max) - half(r0)) * ray.direction.length()
        })
        .collect()
}

/// The projection columns of `scene` for every kernel, if it is a picture with a field
/// of a size that fits in memory.
fn projections(scene: &Scene, repeats: usize) -> Option<Vec<(f64, f64, f64)>> {
    let camera = scene.camera?;
    let voxels: usize = scene.grid.shape().iter().product();
    if voxels > 1 << 27 {
        return None;
    }
    let mut rng = Rng(0xf1e1d);
    let field: Vec<f64> = (0..voxels).map(|_| rng.unit()).collect();
    let ones = vec![1.0; voxels];
    let exact = exact_image(scene);
    let render = |kernel: Kernel, f: &[f64]| {
        let image = scene.grid.projection(camera).kernel(kernel).threads(1);
        image
            .render(&Sum(f))
            .expect("scene camera and field are valid")
            .into_pixels()
    };
    let reference = render(Kernel::Scalar, &field);
    Some(
        Kernel::CONCRETE
            .iter()
            .map(|&kernel| {
                let ms = best_ms(repeats, || {
                    black_box(render(kernel, &field));
                });
                let vs_scalar = image_difference(&render(kernel, &field), &reference);
                let vs_exact = image_difference(&render(kernel, &ones), &exact);
                (ms, vs_scalar, vs_exact)
            })
            .collect(),
    )
}

/// Every kernel's row for `scene`.
fn rows(scene: &Scene, repeats: usize) -> Vec<Row> {
    let csr = |kernel| scene.grid.batch().kernel(kernel).walk_csr(&scene.rays[..]);
    let reference = csr(Kernel::Scalar);
    let projected = projections(scene, repeats);
    Kernel::CONCRETE
        .iter()
        .enumerate()
        .map(|(k, &kernel)| {
            let walk_ms = best_ms(repeats, || {
                count_visits(&scene.grid, &scene.rays, kernel);
            });
            let got = csr(kernel);
            let (differ, max_time, median_time) = compare_walks(scene, &reference, &got);
            Row {
                scene: scene.name,
                kernel,
                walk_ms,
                visits: got.visits.len(),
                differ,
                max_time,
                median_time,
                projection: projected.as_ref().map(|p| p[k]),
            }
        })
        .collect()
}

/// A number for the table: `0` exactly, else three significant digits.
fn sci(x: f64) -> String {
    if x == 0.0 {
        "0".to_string()
    } else {
        format!("{x:.2e}")
    }
}

/// The Markdown report.
fn table(scenes: &[Scene], rows: &[Row], cpu: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Error against run time\n");
    let _ = writeln!(
        s,
        "Written by `cargo run --release -p spherical-traversal-tools --example error_vs_time` (its doc comment defines \
         every column); CPU: {cpu}; one thread; times are the best of the runs. Time \
         differences are relative to each ray's time scale `r_max / |d| + |t_closest|`, \
         over the rays whose voxel sequence is the scalar walker's; pixel differences are \
         relative to the image's largest pixel. The scalar walker is the reference of the \
         walk and `sum` columns, so its row there is 0; its \"exact\" column is its own \
         error. The plot is `error-vs-time.png`.\n"
    );
    for scene in scenes {
        let _ = writeln!(
            s,
            "- **{}**: {} ({} rays).",
            scene.name,
            scene.about,
            scene.rays.len()
        );
    }
    let _ = writeln!(
        s,
        "\n| scene | kernel | walk ms | visits | rays differing | max time diff | median time diff | sum ms | max pixel diff | max pixel error (exact) |"
    );
    let _ = writeln!(s, "|---|---|--:|--:|--:|--:|--:|--:|--:|--:|");
    for r in rows {
        let (pm, ps, pe) = match r.projection {
            Some((ms, vs, ve)) => (format!("{ms:.1}"), sci(vs), sci(ve)),
            None => ("-".into(), "-".into(), "-".into()),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} | {} | {:.4}% | {} | {} | {} | {} | {} |",
            r.scene,
            r.kernel,
            r.walk_ms,
            r.visits,
            100.0 * r.differ,
            sci(r.max_time),
            sci(r.median_time),
            pm,
            ps,
            pe
        );
    }
    s
}

/// The processor's model name, from `/proc/cpuinfo` where there is one.
fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|info| {
            info.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

fn main() -> ExitCode {
    let o = match options() {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let font = match plot::font(o.font.as_deref()) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let scenes = scenes::all(o.scale);
    let mut all = Vec::new();
    for scene in &scenes {
        let start = Instant::now();
        all.extend(rows(scene, o.repeats));
        eprintln!("{}: {:.1} s", scene.name, start.elapsed().as_secs_f64());
    }
    let cpu = cpu_name();
    let md = o.out.join("error-vs-time.md");
    let png = o.out.join("error-vs-time.png");
    let written = std::fs::write(&md, table(&scenes, &all, &cpu))
        .map_err(|e| format!("{}: {e}", md.display()))
        .and_then(|()| plot::write(&png, &scenes, &all, &cpu, font));
    match written {
        Ok(()) => {
            eprintln!("wrote {} and {}", md.display(), png.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
