#!/usr/bin/env bash
# Builds the C ABI in release and installs it under PREFIX (default /usr/local):
# lib/libspherical_traversal_c.{so,a}, include/spherical_traversal.h, the seed's C++ API
# drop-in under include/spherical_traversal/seed/, and lib/pkgconfig/spherical-traversal.pc
# (`pkg-config --cflags --libs spherical-traversal`; `--static` for the static library).
set -euo pipefail
prefix="${1:-/usr/local}"
cd "$(dirname "$0")/.."
cargo build --release -p spherical-traversal-capi
version=$(sed -n 's/^version = "\(.*\)"/\1/p' capi/Cargo.toml | head -1)
install -d "$prefix/lib/pkgconfig" "$prefix/include/spherical_traversal/seed"
install -m 644 target/release/libspherical_traversal_c.a "$prefix/lib/"
install -m 755 target/release/libspherical_traversal_c.so "$prefix/lib/"
install -m 644 capi/include/spherical_traversal.h "$prefix/include/"
install -m 644 capi/include/seed/*.h "$prefix/include/spherical_traversal/seed/"
cat > "$prefix/lib/pkgconfig/spherical-traversal.pc" <<PC
prefix=$prefix
libdir=\${prefix}/lib
includedir=\${prefix}/include

Name: spherical-traversal
Description: Rays through spherical-coordinate voxel grids: walks, packets and projections
Version: $version
Cflags: -I\${includedir} -I\${includedir}/spherical_traversal/seed
Libs: -L\${libdir} -lspherical_traversal_c
Libs.private: -lpthread -ldl -lm
PC
echo "installed under $prefix"
