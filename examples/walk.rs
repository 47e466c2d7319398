//! Command-line walker (SPEC section 5).
//!
//! ```text
//! cargo run --release --example walk -- [OPTIONS] < rays.txt
//!
//! --center X,Y,Z                          default 0,0,0
//! --radial MIN,MAX,N | --radial-edges E0,E1,...,EN      (required)
//! --polar MIN,MAX,N  | --polar-edges ...   default: one bin over the full range
//! --azimuthal MIN,MAX,N | --azimuthal-edges ...         default: one bin over 2 pi
//! --convention seed|physics               default seed
//! --indexing native|seed                  default native
//! --kernel NAME                           default scalar; see --list-kernels
//! --list-kernels                          print the kernel names, one per line
//! ```
//!
//! Standard input: one ray per line, `ox oy oz dx dy dz t_begin t_end` (`inf` allowed).
//! Standard output: one line per input line: space-separated `i,j,k,t_enter,t_exit` groups
//! (times round-trip to the same f64), an empty line for a miss, or `error: reason` for an
//! invalid ray. A bad option prints the reason on standard error and exits with status 2.

#[path = "cli/grid_options.rs"]
mod grid_options;

use glam::DVec3;
use grid_options::GridOptions;
use spherical_traversal::{Convention, Indexing, Kernel, Ray, SphericalGrid, UnknownKernel, Visit};
use std::io::{self, BufRead, BufWriter, Write};
use std::process::ExitCode;

struct Options {
    grid: SphericalGrid,
    indexing: Indexing,
    kernel: Kernel,
}

enum Parsed {
    Run(Box<Options>),
    ListKernels,
}

/// The options that take a value: the grid's and these.
const VALUE_OPTIONS: [&str; 2] = ["--indexing", "--kernel"];

fn parse_args(args: &[String]) -> Result<Parsed, String> {
    let mut grid = GridOptions::default();
    let mut indexing = Indexing::Native;
    let mut list = false;
    let mut kernel = Kernel::Scalar;
    let mut i = 0;
    while i < args.len() {
        let arg = &args[i];
        let (name, inline) = match arg.split_once('=') {
            Some((n, v)) if n.starts_with("--") => (n, Some(v.to_string())),
            _ => (arg.as_str(), None),
        };
        if name == "--list-kernels" {
            list = true;
            i += 1;
            continue;
        }
        if !VALUE_OPTIONS.contains(&name) && !grid_options::NAMES.contains(&name) {
            return Err(format!("unknown option '{arg}'"));
        }
        let value = match inline {
            Some(v) => v,
            None => {
                i += 1;
                args.get(i)
                    .cloned()
                    .ok_or_else(|| format!("{name} needs a value"))?
            }
        };
        match name {
            "--indexing" => {
                indexing = match value.as_str() {
                    "native" => Indexing::Native,
                    "seed" => Indexing::Seed,
                    _ => return Err(format!("--indexing must be native or seed, got '{value}'")),
                }
            }
            "--kernel" => {
                kernel = value.parse().map_err(|e: UnknownKernel| e.to_string())?;
            }
            _ => grid.set(name, &value)?,
        }
        i += 1;
    }
    if list {
        return Ok(Parsed::ListKernels);
    }
    let grid = grid.build(Convention::Seed)?;
    Ok(Parsed::Run(Box::new(Options {
        grid,
        indexing,
        kernel,
    })))
}

/// The ray of one input line, or the reason it is not one.
fn parse_ray(line: &str) -> Result<Ray, String> {
    let fields: Vec<&str> = line.split_whitespace().collect();
    if fields.len() != 8 {
        return Err(format!(
            "expected 8 numbers (ox oy oz dx dy dz t_begin t_end), got {}",
            fields.len()
        ));
    }
    let mut v = [0.0; 8];
    for (slot, field) in v.iter_mut().zip(&fields) {
        *slot = field
            .parse::<f64>()
            .map_err(|_| format!("cannot parse '{field}' as a number"))?;
    }
    Ok(Ray::with_range(
        DVec3::new(v[0], v[1], v[2]),
        DVec3::new(v[3], v[4], v[5]),
        v[6],
        v[7],
    ))
}

/// Writes one ray's visits as `i,j,k,t_enter,t_exit` groups.
fn format_visits(opts: &Options, visits: &[Visit], out: &mut String) {
    let n = opts.grid.radial_bins();
    for (k, visit) in visits.iter().enumerate() {
        let [i, j, k2] = match opts.indexing {
            Indexing::Native => visit.index.to_array(),
            Indexing::Seed => visit.index.to_seed(n),
        };
        if k > 0 {
            out.push(' ');
        }
        out.push_str(&format!("{i},{j},{k2},{},{}", visit.t_enter, visit.t_exit));
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let opts = match parse_args(&args) {
        Ok(Parsed::ListKernels) => {
            for k in Kernel::ALL {
                println!("{k}");
            }
            return ExitCode::SUCCESS;
        }
        Ok(Parsed::Run(opts)) => opts,
        Err(msg) => {
            eprintln!("walk: {msg}");
            return ExitCode::from(2);
        }
    };
    let mut lines = Vec::new();
    for line in io::stdin().lock().lines() {
        match line {
            Ok(l) => lines.push(parse_ray(&l)),
            Err(e) => {
                eprintln!("walk: reading standard input: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    // Walk the valid rays as one batch with the chosen kernel; print in input order.
    let rays: Vec<Ray> = lines
        .iter()
        .filter_map(|l| l.as_ref().ok().copied())
        .collect();
    let csr = opts.grid.batch().kernel(opts.kernel).walk_csr(&rays[..]);
    let mut errors = csr.errors.iter().peekable();
    let mut out = BufWriter::new(io::stdout().lock());
    let mut text = String::new();
    let mut ray_index = 0;
    for line in &lines {
        text.clear();
        match line {
            Err(reason) => text.push_str(&format!("error: {reason}")),
            Ok(_) => {
                match errors.next_if(|e| e.0 == ray_index) {
                    Some((_, e)) => text.push_str(&format!("error: {e}")),
                    None => format_visits(&opts, csr.visits_of(ray_index), &mut text),
                }
                ray_index += 1;
            }
        }
        if writeln!(out, "{text}").is_err() {
            return ExitCode::SUCCESS; // downstream closed the pipe
        }
    }
    if out.flush().is_err() {
        return ExitCode::SUCCESS;
    }
    ExitCode::SUCCESS
}
