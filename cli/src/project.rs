//! `spherical-traversal project` (SPEC section 6): a field on a spherical grid, read from a
//! `.npy` file or made by a model, integrated along every pixel's line of an orthographic
//! or pinhole camera, written as a colour-mapped PNG and/or the raw float64 image.
//!
//! Without grid options, `--field` or `--model` it renders the demo scene (a disc with
//! spiral arms in a clumpy wind, on log-spaced shells around a hollow core) seen obliquely,
//! on a log scale. Renders longer than a second show a progress bar on standard error.

use crate::Failure;
use crate::arrays::{self, Values};
use crate::grid::{CONVENTIONS, GridArgs, choice, named, numbers, vector};
use crate::{picture, scene};
use clap::builder::{PossibleValue, TypedValueParser};
use glam::DVec3;
use indicatif::{ProgressBar, ProgressDrawTarget};
use spherical_traversal::{Builtin, Camera, CameraParts, Convention, Image, Kernel, SphericalGrid};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The options of `project`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    grid: GridArgs,
    /// The angles' convention [default: physics]
    #[arg(long, value_name = "NAME", value_parser = choice(CONVENTIONS),
          help_heading = "Grid (radians for angles)")]
    convention: Option<Convention>,

    /// The field: a float32 or float64 .npy array of shape [n_radial, n_polar,
    /// n_azimuthal], C order (radial 0 innermost)
    #[arg(
        long,
        value_name = "FILE.npy",
        conflicts_with = "model",
        help_heading = "Field"
    )]
    field: Option<PathBuf>,
    /// A built-in field sampled at the voxels' centres (physics grids) [default: disc]
    #[arg(long, value_name = "NAME", value_parser = choice(scene::MODELS),
          help_heading = "Field")]
    model: Option<scene::Model>,
    /// The absorption coefficient k (same shape), for emission-absorption [default with
    /// --model: half the field]
    #[arg(long, value_name = "FILE.npy", help_heading = "Field")]
    absorption: Option<PathBuf>,

    /// What each pixel's line adds up (dl: a visit's length)
    #[arg(long, value_name = "NAME", default_value = "sum", help_heading = "Integrator",
          value_parser = integrators())]
    integrator: Builtin,
    /// emission-absorption: stop a line once its transmittance is below T (0: never)
    #[arg(long, value_name = "T", value_parser = unit_interval, help_heading = "Integrator")]
    stop_below: Option<f64>,

    /// The orthographic camera's viewing direction (need not be unit) [default: 0,0,1; the
    /// demo's 0.35,1,-0.5]
    #[arg(long, value_name = "DX,DY,DZ", value_parser = vector, allow_hyphen_values = true,
          help_heading = "Camera")]
    view: Option<DVec3>,
    /// The image's up direction [default: 0,1,0, or 1,0,0 along y; the demo's 0,0,1]
    #[arg(long, value_name = "UX,UY,UZ", value_parser = vector, allow_hyphen_values = true,
          help_heading = "Camera")]
    up: Option<DVec3>,
    /// The centre of the image (orthographic) or the point looked at (pinhole) [default:
    /// the grid's centre]
    #[arg(long, value_name = "X,Y,Z", value_parser = vector, allow_hyphen_values = true,
          help_heading = "Camera")]
    look_at: Option<DVec3>,
    /// The orthographic image's world width and height (one number: square) [default: the
    /// grid's outer diameter]
    #[arg(long, value_name = "W[,H]", value_parser = extent, help_heading = "Camera")]
    extent: Option<(f64, f64)>,
    /// A pinhole camera at this point, looking at --look-at, instead of an orthographic one
    #[arg(long, value_name = "X,Y,Z", value_parser = vector, allow_hyphen_values = true,
          conflicts_with_all = ["view", "extent"], help_heading = "Camera")]
    eye: Option<DVec3>,
    /// The pinhole camera's field of view from the image's top to its bottom, in degrees
    /// [default: 30]
    #[arg(long, value_name = "DEGREES", value_parser = degrees, requires = "eye",
          help_heading = "Camera")]
    fov: Option<f64>,
    /// The image's pixels, columns x rows
    #[arg(long, value_name = "PXxPY", value_parser = size, default_value = "512x512",
          help_heading = "Camera")]
    size: (usize, usize),

    /// The walker (every kernel the library has; auto: f64-runs for images from outside
    /// the grid, within 1e-12 of the scalar walker's; scalar, f64x4 and f64x8: bit for bit)
    #[arg(long, value_name = "NAME", default_value = "auto", help_heading = "Run",
          value_parser = named::<Kernel, _>(Kernel::ALL.iter().map(|k| k.name())))]
    kernel: Kernel,
    /// Threads to render on [default: every core]
    #[arg(long, value_name = "N", value_parser = positive, help_heading = "Run")]
    threads: Option<usize>,

    /// The colour-mapped PNG [default: projection.png, unless only --raw is given]
    #[arg(long, value_name = "FILE.png", help_heading = "Output")]
    out: Option<PathBuf>,
    /// The image as a float64 .npy array [PY, PX], row 0 at the top
    #[arg(long, value_name = "FILE.npy", help_heading = "Output")]
    raw: Option<PathBuf>,
    /// Colours on a log scale over 4 decades below the largest pixel (the demo's default)
    #[arg(long, help_heading = "Output")]
    log: bool,
    /// The PNG's colour map
    #[arg(long, value_name = "NAME", default_value = "inferno", help_heading = "Output",
          value_parser = choice(picture::CMAPS))]
    cmap: colorous::Gradient,
    /// No colour bar (the strip below the image with the colour map and its range)
    #[arg(long, help_heading = "Output")]
    no_colorbar: bool,
}

/// The built-in integrators' names, each with what it computes in `--help`.
fn integrators() -> impl TypedValueParser<Value = Builtin> {
    named(
        Builtin::ALL
            .iter()
            .map(|b| PossibleValue::new(b.name()).help(b.summary())),
    )
}

/// `value` as `W,H` or `W` (square), positive widths, or why not.
fn extent(value: &str) -> Result<(f64, f64), String> {
    match numbers(value)?[..] {
        [w] => Ok((w, w)),
        [w, h] => Ok((w, h)),
        _ => Err("expects W,H or W".into()),
    }
}

/// `value` as `PXxPY`, or why not.
fn size(value: &str) -> Result<(usize, usize), String> {
    let bad = || "expects PXxPY (e.g. 512x512)".to_string();
    let (x, y) = value.split_once('x').ok_or_else(bad)?;
    let px = x.trim().parse::<usize>().map_err(|_| bad())?;
    let py = y.trim().parse::<usize>().map_err(|_| bad())?;
    Ok((px, py))
}

/// `value` as a number in `[0, 1]`, or why not.
fn unit_interval(value: &str) -> Result<f64, String> {
    value
        .parse::<f64>()
        .ok()
        .filter(|t| (0.0..=1.0).contains(t))
        .ok_or_else(|| "must be a number in [0, 1]".into())
}

/// `value` as an angle in degrees in `(0, 180)`, or why not.
fn degrees(value: &str) -> Result<f64, String> {
    value
        .parse::<f64>()
        .ok()
        .filter(|d| *d > 0.0 && *d < 180.0)
        .ok_or_else(|| "must be a number of degrees in (0, 180)".into())
}

/// `value` as a positive integer, or why not.
fn positive(value: &str) -> Result<usize, String> {
    value
        .parse::<usize>()
        .ok()
        .filter(|&n| n > 0)
        .ok_or_else(|| "must be a positive integer".into())
}

/// The demo's view and up directions.
const DEMO_VIEW: DVec3 = DVec3::new(0.35, 1.0, -0.5);
const DEMO_UP: DVec3 = DVec3::Z;

/// A render's inputs, checked.
struct Scene {
    grid: SphericalGrid,
    field: Values,
    absorption: Option<Vec<f64>>,
    camera: Camera,
    /// Whether it is the demo scene (its defaults: a log scale).
    demo: bool,
}

/// The grid, fields and camera `args` describe, or why not.
fn scene(args: &Args) -> Result<Scene, String> {
    let custom_grid = args.grid.any(args.convention);
    let demo = !custom_grid && args.field.is_none() && args.model.is_none();
    let grid = if custom_grid {
        args.grid
            .build(args.convention.unwrap_or(Convention::Physics))?
    } else {
        scene::demo_grid().with_boundary_tie(args.grid.boundary_tie)
    };
    let ea = args.integrator == Builtin::EmissionAbsorption;
    if args.absorption.is_some() && !ea {
        return Err("--absorption needs --integrator emission-absorption".into());
    }
    if args.stop_below.is_some() && !ea {
        return Err("--stop-below needs --integrator emission-absorption".into());
    }
    let field = match &args.field {
        Some(path) => arrays::read_field(path, grid.shape())?,
        None => Values::F64(scene::field(&grid, args.model.unwrap_or_default())?),
    };
    let absorption = match (&args.absorption, &field) {
        (Some(path), _) => Some(arrays::read_field(path, grid.shape())?.into_f64()),
        (None, _) if !ea => None,
        (None, _) if args.field.is_some() => {
            return Err("emission-absorption of a --field needs --absorption FILE.npy".into());
        }
        (None, Values::F64(v)) => Some(v.iter().map(|f| 0.5 * f).collect()),
        (None, Values::F32(v)) => Some(v.iter().map(|f| 0.5 * f64::from(*f)).collect()),
    };
    // The demo's view and up where none is given (clap refuses the parts that do not fit
    // the kind of camera).
    let ortho_demo = demo && args.eye.is_none();
    let camera = CameraParts {
        view: args.view.or(ortho_demo.then_some(DEMO_VIEW)),
        eye: args.eye,
        look_at: args.look_at,
        extent: args.extent,
        fov_y: args.fov.map(f64::to_radians),
        up: args.up.or(demo.then_some(DEMO_UP)),
        size: Some(args.size),
    }
    .camera(&grid)
    .map_err(|e| e.to_string())?;
    Ok(Scene {
        grid,
        field,
        absorption,
        camera,
        demo,
    })
}

/// Renders the scene's field with the chosen integrator (walkers compiled in the library),
/// with a progress bar on standard error once the render has taken more than a second.
fn render(scene: &Scene, args: &Args) -> Result<Image, String> {
    let mut integrator = args
        .integrator
        .over(scene.field.as_field())
        .stop_below(args.stop_below.unwrap_or(0.0));
    if let Some(k) = &scene.absorption {
        integrator = integrator.absorption(&k[..]);
    }
    let start = Instant::now();
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
    let shown = std::sync::Once::new();
    let progress = |done: usize, total: usize| {
        if start.elapsed() > Duration::from_secs(1) {
            shown.call_once(|| {
                bar.set_length(total as u64);
                bar.set_draw_target(ProgressDrawTarget::stderr());
            });
        }
        bar.set_position(done as u64);
    };
    let image = scene
        .grid
        .projection(scene.camera)
        .kernel(args.kernel)
        .threads(args.threads.unwrap_or(0))
        .render_builtin_with_progress(&integrator, &progress);
    bar.finish_and_clear();
    image.map_err(|e| e.to_string())
}

/// Renders and writes the image `args` ask for.
pub fn run(args: Args) -> Result<(), Failure> {
    let scene = scene(&args).map_err(Failure::Input)?;
    let start = Instant::now();
    let image = render(&scene, &args).map_err(Failure::Input)?;
    let rendered = start.elapsed();
    if let Some(path) = &args.raw {
        arrays::write_image(path, &image).map_err(Failure::Io)?;
    }
    let png = match &args.out {
        Some(path) => Some(path.as_path()),
        None if args.raw.is_some() => None,
        None => Some(Path::new("projection.png")),
    };
    let Some(path) = png else {
        return Ok(());
    };
    let log = args.log || scene.demo;
    let range = picture::range(&image, log);
    let style = picture::Style {
        range,
        log,
        gradient: args.cmap,
        colour_bar: !args.no_colorbar,
    };
    let bar = picture::write_png(path, &image, &style).map_err(Failure::Io)?;
    let name = path.display();
    let scale = if log { "log10 scale" } else { "linear scale" };
    match range {
        Some((lo, hi)) => eprintln!(
            "{name}: {}x{} in {:.0} ms ({}), {scale} from {lo:.3e} to {hi:.3e}{}",
            image.width(),
            image.height(),
            rendered.as_secs_f64() * 1e3,
            args.kernel,
            match bar {
                picture::Bar::Drawn | picture::Bar::Off => "",
                picture::Bar::TooNarrow => " (no colour bar: the image is too narrow for it)",
            },
        ),
        None => eprintln!("{name}: no pixel has a value (all black)"),
    }
    Ok(())
}
