//! The committed C header is the one cbindgen generates from the crate: regenerate it with
//! `ST_BLESS=1 cargo test -p spherical-traversal-capi --test header`.

use std::path::Path;

#[test]
fn the_committed_header_is_up_to_date() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header")
        .write(&mut generated);
    let path = dir.join("include/spherical_traversal.h");
    if std::env::var_os("ST_BLESS").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "include/spherical_traversal.h is stale: regenerate it with \
         ST_BLESS=1 cargo test -p spherical-traversal-capi --test header"
    );
}
