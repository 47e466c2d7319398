//! `spherical-traversal`: projections of fields on spherical grids to images (`project`,
//! SPEC section 6) and walks of rays read from standard input (`walk`, section 5).
//!
//! Exit status: 0 on success, 2 for bad options or input (the reason on standard error,
//! no file written), 1 when an output cannot be written or standard input cannot be read.

mod arrays;
mod grid;
mod picture;
mod project;
mod scene;
mod walk;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Rays through spherical-coordinate voxel grids (radial shells x polar sections x
/// azimuthal sections): images of fields integrated along lines of sight, and the voxels
/// each ray visits with its entry and exit times.
#[derive(Parser, Debug)]
#[command(name = "spherical-traversal", version, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Render a field on a spherical grid to a PNG and/or a .npy image (with no options:
    /// the demo, to projection.png)
    Project(Box<project::Args>),
    /// Walk rays read from standard input, one per line, printing each one's voxels with
    /// entry and exit times
    Walk(Box<walk::Args>),
}

/// Why a command stopped.
#[derive(Debug)]
pub enum Failure {
    /// Bad options or input: exit status 2.
    Input(String),
    /// An output that cannot be written, or input that cannot be read: exit status 1.
    Io(String),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let done = match cli.command {
        Command::Project(args) => project::run(*args),
        Command::Walk(args) => walk::run(*args),
    };
    match done {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
        Err(Failure::Io(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::FAILURE
        }
    }
}
