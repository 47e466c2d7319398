//! The command-line contracts (SPEC sections 5 and 6), run on the program `cargo test`
//! builds, one module per command in one test binary.

mod project;
mod walk;
