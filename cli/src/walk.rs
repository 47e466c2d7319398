//! `spherical-traversal walk` (SPEC section 5): rays from standard input, one per line
//! (`ox oy oz dx dy dz t_begin t_end`, `inf` allowed); on standard output one line per
//! input line: space-separated `i,j,k,t_enter,t_exit` groups (times round-trip to the same
//! f64), an empty line for a miss, or `error: reason` for an invalid ray.

use crate::Failure;
use crate::grid::{CONVENTIONS, GridArgs, choice, named};
use glam::DVec3;
use spherical_traversal::{Convention, Indexing, Kernel, Ray, Visit};
use std::io::{self, BufRead, BufWriter, Write};

/// The options of `walk`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Standard input: one ray per line, `ox oy oz dx dy dz t_begin t_end` \
    (`inf` allowed). Standard output: one line per input line, the ray's visits as \
    space-separated `i,j,k,t_enter,t_exit` groups (times that parse back to the same f64), \
    an empty line for a miss, or `error: reason` for an invalid ray (the run goes on)."
)]
pub struct Args {
    #[command(flatten)]
    grid: GridArgs,
    /// The angles' convention
    #[arg(long, value_name = "NAME", value_parser = choice(CONVENTIONS), default_value = "seed",
          help_heading = "Grid (radians for angles)")]
    convention: Convention,
    /// Voxel numbering: native (radial 0 innermost) or the seed document's (1 outermost)
    #[arg(long, value_name = "NAME", value_parser = choice(INDEXINGS), default_value = "native",
          help_heading = "Walk")]
    indexing: Indexing,
    /// The walker: the scalar one, or packets; every kernel gives the scalar walker's
    /// visits (the f32 ones within their bound)
    #[arg(long, value_name = "NAME", default_value = "scalar", help_heading = "Walk",
          value_parser = named::<Kernel, _>(Kernel::ALL.iter().map(|k| k.name())))]
    kernel: Kernel,
    /// Print the kernel names, one per line, and exit
    #[arg(long, help_heading = "Walk")]
    list_kernels: bool,
}

/// The voxel numberings by name.
const INDEXINGS: &[(&str, Indexing)] = &[("native", Indexing::Native), ("seed", Indexing::Seed)];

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

/// Writes one ray's visits as `i,j,k,t_enter,t_exit` groups (`radial_bins`: the grid's,
/// for seed indexing).
fn format_visits(visits: &[Visit], indexing: Indexing, radial_bins: u32, out: &mut String) {
    for (k, visit) in visits.iter().enumerate() {
        let [i, j, k2] = match indexing {
            Indexing::Native => visit.index.to_array(),
            Indexing::Seed => visit.index.to_seed(radial_bins),
        };
        if k > 0 {
            out.push(' ');
        }
        out.push_str(&format!("{i},{j},{k2},{},{}", visit.t_enter, visit.t_exit));
    }
}

/// Walks the rays of standard input and prints their visits.
pub fn run(args: Args) -> Result<(), Failure> {
    if args.list_kernels {
        for k in Kernel::ALL {
            println!("{k}");
        }
        return Ok(());
    }
    let grid = args.grid.build(args.convention).map_err(Failure::Input)?;
    let mut lines = Vec::new();
    for line in io::stdin().lock().lines() {
        match line {
            Ok(l) => lines.push(parse_ray(&l)),
            Err(e) => return Err(Failure::Io(format!("reading standard input: {e}"))),
        }
    }
    // Walk the valid rays as one batch with the chosen kernel; print in input order.
    let rays: Vec<Ray> = lines
        .iter()
        .filter_map(|l| l.as_ref().ok().copied())
        .collect();
    let csr = grid.batch().kernel(args.kernel).walk_csr(&rays[..]);
    let mut errors = csr.errors.iter().peekable();
    let mut out = BufWriter::new(io::stdout().lock());
    let mut text = String::new();
    let mut ray_index = 0;
    let radial_bins = grid.radial_bins();
    for line in &lines {
        text.clear();
        match line {
            Err(reason) => text.push_str(&format!("error: {reason}")),
            Ok(_) => {
                match errors.next_if(|e| e.0 == ray_index) {
                    Some((_, e)) => text.push_str(&format!("error: {e}")),
                    None => format_visits(
                        csr.visits_of(ray_index),
                        args.indexing,
                        radial_bins,
                        &mut text,
                    ),
                }
                ray_index += 1;
            }
        }
        if writeln!(out, "{text}").is_err() {
            return Ok(()); // downstream closed the pipe
        }
    }
    // A closed pipe is not a failure either.
    let _ = out.flush();
    Ok(())
}
