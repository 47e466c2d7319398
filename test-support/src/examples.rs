//! The example binaries, for the command-line tests.

use std::path::PathBuf;
use std::process::Command;
use std::sync::Mutex;

/// The path of example `name` built for the running test's profile, brought up to date
/// first (`cargo test` builds the examples; `cargo test --test NAME` alone does not, and
/// would run a stale one).
/// `cargo` and `manifest_dir` are the test crate's `env!("CARGO")` and
/// `env!("CARGO_MANIFEST_DIR")`.
pub fn example_binary(name: &str, cargo: &str, manifest_dir: &str) -> PathBuf {
    // Tests run from target/<profile>/deps; examples live in target/<profile>/examples.
    let exe = std::env::current_exe().expect("the test binary has a path");
    let profile_dir = exe
        .parent()
        .and_then(|deps| deps.parent())
        .expect("tests run from target/<profile>/deps");
    let bin = profile_dir
        .join("examples")
        .join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    // Once per example and test binary.
    static BUILT: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    if !built.iter().any(|b| b == name) {
        // The test's own profile, so that the example links the library the test was
        // built with instead of building it again: `cargo test` builds with `test`
        // (directory `debug`); other profiles are their directory's name.
        let profile = match profile_dir.file_name().and_then(|n| n.to_str()) {
            Some("debug") | None => "test",
            Some(other) => other,
        };
        let status = Command::new(cargo)
            .args(["build", "--example", name, "--profile", profile])
            .current_dir(manifest_dir)
            .status()
            .expect("cargo runs");
        assert!(
            status.success() && bin.exists(),
            "cannot build {}",
            bin.display()
        );
        built.push(name.to_string());
    }
    bin
}
