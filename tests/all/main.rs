//! The integration tests, one module per concern, in one test binary: the library,
//! `test-support` and the generic code they instantiate are compiled and linked once.
//!
//! Run one module with a filter: `cargo test --test all -- packets::`.

mod accuracy;
mod bad_input;
mod batch;
mod boundary_tie;
mod chord;
mod layers;
mod oracle;
mod packets;
mod project;
mod runs;
mod scenes;
mod seed_examples;
mod seed_suite;
mod seed_workload;
mod stiff;
