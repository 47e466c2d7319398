//! Command-line projections (SPEC section 6).
//!
//! ```text
//! cargo run --release --example project -- [OPTIONS]
//!
//! grid options of the walk example (--center, --radial, --radial-edges, --polar, ...,
//!   --convention; default physics); default: the demo grid
//! --field FILE.npy | --model NAME   f32 or f64 [n_radial, n_polar, n_azimuthal], C order;
//!                                   or a built-in field: disc (default), wind, uniform
//! --absorption FILE.npy             kappa, same shape, for emission-absorption
//!                                   (default with --model: 0.5 times the field)
//! --integrator sum|max|min|mean|emission-absorption    default sum
//! --stop-below T                    emission-absorption: stop a line once its
//!                                   transmittance is below T, in [0, 1] (default 0: never)
//! --view DX,DY,DZ                   default 0,0,1 (the demo: 0.35,1,-0.5)
//! --up UX,UY,UZ                     default 0,1,0, or 1,0,0 along y (the demo: 0,0,1)
//! --look-at X,Y,Z                   default the grid centre
//! --extent W,H                      default the grid's outer diameter, square
//! --size PXxPY                      default 512x512
//! --kernel NAME                     default auto
//! --threads N                       default all cores
//! --out FILE.png                    default projection.png (unless only --raw is given)
//! --log                             log colour scale (4 decades; the demo's default)
//! --cmap NAME                       inferno (default), magma, viridis, plasma, cividis, greys
//! --raw FILE.npy                    the image as float64 [PY, PX], row 0 at the top
//! ```
//!
//! With no options it renders the built-in demo (a disc with spiral arms in a clumpy wind,
//! log-spaced shells around a hollow core, seen obliquely) to `projection.png`. A bad
//! option or array prints the reason on standard error, writes nothing and exits with
//! status 2. Renders longer than a second show a progress bar on standard error.

#[path = "../cli/grid_options.rs"]
mod grid_options;
mod picture;
mod scene;

use glam::DVec3;
use grid_options::{GridOptions, numbers, vector};
use indicatif::{ProgressBar, ProgressDrawTarget};
use spherical_traversal::{
    Builtin, Camera, Convention, Image, Kernel, SphericalGrid, UnknownKernel,
};
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// A field read from a file or made by a model.
enum Field {
    F32(Vec<f32>),
    F64(Vec<f64>),
}

/// Everything a run needs, checked.
struct Options {
    grid: SphericalGrid,
    field: Field,
    absorption: Option<Vec<f64>>,
    stop_below: f64,
    kind: Builtin,
    camera: Camera,
    kernel: Kernel,
    threads: usize,
    png: Option<String>,
    log: bool,
    cmap: colorous::Gradient,
    raw: Option<String>,
}

/// The options that take a value, besides the grid's.
const VALUE_OPTIONS: [&str; 15] = [
    "--field",
    "--model",
    "--absorption",
    "--integrator",
    "--stop-below",
    "--view",
    "--up",
    "--look-at",
    "--extent",
    "--size",
    "--kernel",
    "--threads",
    "--out",
    "--cmap",
    "--raw",
];

/// `value` as `W,H`, or why not.
fn pair(option: &str, value: &str) -> Result<(f64, f64), String> {
    match numbers(option, value)?[..] {
        [w, h] => Ok((w, h)),
        _ => Err(format!("{option} expects W,H, got '{value}'")),
    }
}

/// `value` as `PXxPY`, or why not.
fn size(value: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--size expects PXxPY (e.g. 512x512), got '{value}'");
    let (x, y) = value.split_once('x').ok_or_else(bad)?;
    let px = x.trim().parse::<usize>().map_err(|_| bad())?;
    let py = y.trim().parse::<usize>().map_err(|_| bad())?;
    Ok((px, py))
}

/// The `.npy` array in `path`: f32 or f64, C order, of shape `shape`; or why not.
fn read_npy(path: &str, shape: [usize; 3]) -> Result<Field, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
    let npy = npyz::NpyFile::new(&bytes[..]).map_err(|e| format!("{path}: {e}"))?;
    let got: Vec<u64> = npy.shape().to_vec();
    if got != shape.map(|n| n as u64) {
        return Err(format!(
            "{path}: shape {got:?}, the grid's is {shape:?} ([n_radial, n_polar, n_azimuthal])"
        ));
    }
    if npy.order() != npyz::Order::C {
        return Err(format!("{path}: Fortran order; save it in C order"));
    }
    let size = match npy.dtype() {
        npyz::DType::Plain(t) if t.type_char() == npyz::TypeChar::Float => t.size_field(),
        other => {
            return Err(format!(
                "{path}: dtype {}, expected float32 or float64",
                other.descr()
            ));
        }
    };
    let read = |e: std::io::Error| format!("{path}: {e}");
    match size {
        4 => Ok(Field::F32(npy.into_vec::<f32>().map_err(read)?)),
        8 => Ok(Field::F64(npy.into_vec::<f64>().map_err(read)?)),
        _ => Err(format!(
            "{path}: a {size}-byte float, expected float32 or float64"
        )),
    }
}

/// The run's options, or why they are not valid.
fn parse_args(args: &[String]) -> Result<Options, String> {
    let demo = args.is_empty();
    let mut grid_opts = GridOptions::default();
    let mut given = std::collections::HashMap::<&str, String>::new();
    let mut log = demo;
    let mut i = 0;
    while i < args.len() {
        let arg = &args[i];
        let (name, inline) = match arg.split_once('=') {
            Some((n, v)) if n.starts_with("--") => (n, Some(v.to_string())),
            _ => (arg.as_str(), None),
        };
        if name == "--log" {
            log = true;
            i += 1;
            continue;
        }
        let known = VALUE_OPTIONS
            .iter()
            .chain(&grid_options::NAMES)
            .find(|n| **n == name);
        let Some(&name) = known else {
            return Err(format!("unknown option '{arg}'"));
        };
        let value = match inline {
            Some(v) => v,
            None => {
                // The next argument, unless it is another option.
                i += 1;
                args.get(i)
                    .filter(|v| !v.starts_with("--"))
                    .cloned()
                    .ok_or_else(|| format!("{name} needs a value"))?
            }
        };
        if grid_options::NAMES.contains(&name) {
            grid_opts.set(name, &value)?;
        } else {
            given.insert(name, value);
        }
        i += 1;
    }
    let custom_grid = grid_opts.any();
    let grid = if custom_grid {
        grid_opts.build(Convention::Physics)?
    } else {
        scene::demo_grid()
    };
    let kind = match given.get("--integrator").map(String::as_str) {
        None | Some("sum") => Builtin::Sum,
        Some("mean") => Builtin::Mean,
        Some("max") => Builtin::Max,
        Some("min") => Builtin::Min,
        Some("emission-absorption") => Builtin::EmissionAbsorption,
        Some(other) => {
            return Err(format!(
                "--integrator must be sum, max, min, mean or emission-absorption, got '{other}'"
            ));
        }
    };
    if given.contains_key("--field") && given.contains_key("--model") {
        return Err("give --field or --model, not both".into());
    }
    let field = match given.get("--field") {
        Some(path) => read_npy(path, grid.shape())?,
        None => {
            let name = given.get("--model").map_or("disc", String::as_str);
            Field::F64(scene::field(&grid, name)?)
        }
    };
    let absorption = match (given.get("--absorption"), kind) {
        (Some(_), k) if k != Builtin::EmissionAbsorption => {
            return Err("--absorption needs --integrator emission-absorption".into());
        }
        (Some(path), _) => Some(match read_npy(path, grid.shape())? {
            Field::F32(v) => v.into_iter().map(f64::from).collect(),
            Field::F64(v) => v,
        }),
        (None, Builtin::EmissionAbsorption) if given.contains_key("--field") => {
            return Err("emission-absorption of a --field needs --absorption FILE.npy".into());
        }
        (None, Builtin::EmissionAbsorption) => match &field {
            Field::F64(v) => Some(v.iter().map(|f| 0.5 * f).collect()),
            Field::F32(_) => unreachable!("models are f64"),
        },
        (None, _) => None,
    };
    let stop_below = match (given.get("--stop-below"), kind) {
        (Some(_), k) if k != Builtin::EmissionAbsorption => {
            return Err("--stop-below needs --integrator emission-absorption".into());
        }
        (Some(v), _) => v
            .parse::<f64>()
            .ok()
            .filter(|t| (0.0..=1.0).contains(t))
            .ok_or_else(|| format!("--stop-below must be a number in [0, 1], got '{v}'"))?,
        (None, _) => 0.0,
    };
    let default_view = if demo {
        DVec3::new(0.35, 1.0, -0.5)
    } else {
        DVec3::Z
    };
    let view = match given.get("--view") {
        Some(v) => vector("--view", v)?,
        None => default_view,
    };
    let mut camera = Camera::orthographic(view);
    match given.get("--up") {
        Some(v) => camera = camera.up(vector("--up", v)?),
        None if demo => camera = camera.up(DVec3::Z),
        None => {}
    }
    if let Some(v) = given.get("--look-at") {
        camera = camera.look_at(vector("--look-at", v)?);
    }
    if let Some(v) = given.get("--extent") {
        let (w, h) = pair("--extent", v)?;
        camera = camera.extent(w, h);
    }
    if let Some(v) = given.get("--size") {
        let (px, py) = size(v)?;
        camera = camera.size(px, py);
    }
    let kernel = match given.get("--kernel") {
        Some(v) => v.parse().map_err(|e: UnknownKernel| e.to_string())?,
        None => Kernel::Auto,
    };
    let threads = match given.get("--threads") {
        Some(v) => v
            .parse::<usize>()
            .ok()
            .filter(|&n| n > 0)
            .ok_or_else(|| format!("--threads must be a positive integer, got '{v}'"))?,
        None => 0,
    };
    let raw = given.get("--raw").cloned();
    let png = match given.get("--out") {
        Some(path) => Some(path.clone()),
        None if raw.is_some() => None,
        None => Some("projection.png".to_string()),
    };
    let cmap = picture::cmap(given.get("--cmap").map_or("inferno", String::as_str))?;
    Ok(Options {
        grid,
        field,
        absorption,
        stop_below,
        kind,
        camera,
        kernel,
        threads,
        png,
        log,
        cmap,
        raw,
    })
}

/// Renders the field with the chosen integrator (walkers compiled in the library), with a
/// progress bar on standard error once the render has taken more than a second.
fn render(opts: &Options) -> Result<Image, String> {
    let field = match &opts.field {
        Field::F32(v) => spherical_traversal::Field::F32(v),
        Field::F64(v) => spherical_traversal::Field::F64(v),
    };
    let mut integrator = opts.kind.over(field).stop_below(opts.stop_below);
    if let Some(k) = &opts.absorption {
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
    let image = opts
        .grid
        .projection(opts.camera)
        .kernel(opts.kernel)
        .threads(opts.threads)
        .render_builtin_with_progress(&integrator, &progress);
    bar.finish_and_clear();
    image.map_err(|e| e.to_string())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let fail = |msg: String| {
        eprintln!("project: {msg}");
        ExitCode::from(2)
    };
    let opts = match parse_args(&args) {
        Ok(opts) => opts,
        Err(msg) => return fail(msg),
    };
    let start = Instant::now();
    let image = match render(&opts) {
        Ok(image) => image,
        Err(msg) => return fail(msg),
    };
    let rendered = start.elapsed();
    if let Some(path) = &opts.raw
        && let Err(msg) = picture::write_npy(path, &image)
    {
        eprintln!("project: {msg}");
        return ExitCode::FAILURE;
    }
    let range = picture::range(&image, opts.log);
    if let Some(path) = &opts.png {
        if let Err(msg) = picture::write_png(path, &image, range, opts.log, opts.cmap) {
            eprintln!("project: {msg}");
            return ExitCode::FAILURE;
        }
        let scale = if opts.log {
            "log10 scale"
        } else {
            "linear scale"
        };
        match range {
            Some((lo, hi)) => eprintln!(
                "project: {}x{} in {:.0} ms ({}); {path}: {scale} from {lo:.3e} to {hi:.3e}",
                image.width(),
                image.height(),
                rendered.as_secs_f64() * 1e3,
                opts.kernel,
            ),
            None => eprintln!("project: {path}: no pixel has a value (all black)"),
        }
    }
    ExitCode::SUCCESS
}
