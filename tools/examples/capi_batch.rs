//! The seed workload as one CSR batch, from Rust (`Batch::walk_csr`) and through the C ABI
//! (`st_walk_batch`, called as a C host calls it): the best of `REPEATS` alternating runs
//! of each, and their ratio.
//!
//! ```text
//! cargo run --release -p spherical-traversal-tools --example capi_batch -- [RAYS_PER_SIDE [SECTIONS [KERNEL [THREADS [REPEATS]]]]]
//! ```
//! Defaults: 512 rays per side, 64 sections, `auto`, every core, 7 repeats.

use spherical_traversal::Kernel;
use spherical_traversal_c as c;
use spherical_traversal_tools::{RADIUS, rays};
use std::ffi::CString;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let number =
        |i: usize, default: usize| args.get(i).map_or(default, |a| a.parse().expect("a count"));
    let (side, sections) = (number(0, 512), number(1, 64));
    let kernel: Kernel = args
        .get(2)
        .map_or("auto", String::as_str)
        .parse()
        .expect("a kernel");
    let (threads, repeats) = (number(3, 0), number(4, 7));
    let rays = rays(side);
    let c_rays: Vec<c::st_ray> = rays
        .iter()
        .map(|r| c::st_ray {
            origin: r.origin.to_array(),
            direction: r.direction.to_array(),
            t_begin: r.t_begin,
            t_end: r.t_end,
        })
        .collect();
    let uniform = |lo: f64, hi: f64| c::st_axis {
        kind: c::ST_AXIS_UNIFORM,
        lo,
        hi,
        n: sections,
        edges: std::ptr::null(),
    };
    let desc = c::st_grid_desc {
        convention: c::ST_CONVENTION_SEED,
        center: [0.0; 3],
        radial: uniform(0.0, RADIUS),
        polar: uniform(0.0, std::f64::consts::TAU),
        azimuthal: uniform(0.0, std::f64::consts::TAU),
        boundary_tie: c::ST_TIE_ABOVE,
    };
    let mut grid = std::ptr::null_mut();
    // SAFETY: `desc` and `grid` are valid; the axes are uniform (no edge pointers).
    assert_eq!(unsafe { c::st_grid_create(&desc, &mut grid) }, c::ST_OK);
    let rust_grid = spherical_traversal_tools::grid(sections);
    let name = CString::new(kernel.name()).expect("a kernel name");
    let (mut rust, mut ffi) = (f64::INFINITY, f64::INFINITY);
    let mut visits = (0, 0);
    for _ in 0..repeats {
        let start = Instant::now();
        let csr = rust_grid
            .batch()
            .kernel(kernel)
            .threads(threads)
            .walk_csr(&rays[..]);
        rust = rust.min(start.elapsed().as_secs_f64());
        visits.0 = csr.visits.len();
        drop(csr);
        let start = Instant::now();
        let mut out = std::ptr::null_mut();
        // SAFETY: the grid is live, `c_rays` holds `len` rays, `name` is NUL-terminated.
        let status = unsafe {
            c::st_walk_batch(
                grid,
                c_rays.as_ptr(),
                c_rays.len(),
                name.as_ptr(),
                threads,
                &mut out,
            )
        };
        ffi = ffi.min(start.elapsed().as_secs_f64());
        assert_eq!(status, c::ST_OK);
        // SAFETY: `out` is the live result of the call above, freed once.
        unsafe {
            visits.1 = *c::st_csr_offsets(out).add(c::st_csr_rays(out));
            c::st_csr_free(out);
        }
    }
    // SAFETY: created above, destroyed once.
    unsafe { c::st_grid_destroy(grid) };
    assert_eq!(visits.0, visits.1);
    println!(
        "{side}x{sections}, {kernel}, {} visits: Rust {:.1} ms, C ABI {:.1} ms, ratio {:.3}",
        visits.0,
        rust * 1e3,
        ffi * 1e3,
        ffi / rust
    );
}
