//! The seed document's benchmark workload, walked once per configuration with the scalar
//! walker: prints the voxels visited and the time taken (one thread).
//!
//! ```text
//! cargo run --release -p spherical-traversal-tools --example seed_workload -- [RAYS_PER_SIDE [SECTIONS [KERNEL [physics]]]]
//! ```
//! Without arguments it runs all six rows of the seed's table. With `physics`, the same
//! rays walk a physics-convention grid of the same size (theta cones over `[0, pi]`, phi
//! planes over `[0, 2 pi]`), which exercises the cone family. The criterion benchmark
//! (`cargo bench -p spherical-traversal-tools --bench packets`) measures the same workload properly; this example is
//! for counts and quick profiling.

use spherical_traversal::{Convention, Edges, Kernel, SphericalGrid};
use spherical_traversal_tools::{RADIUS, grid, rays};
use std::f64::consts::{PI, TAU};
use std::hint::black_box;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

fn main() {
    let raw: Vec<String> = std::env::args().skip(1).collect();
    let physics = raw.get(3).is_some_and(|c| c == "physics");
    let kernel = raw
        .get(2)
        .map_or(Ok(Kernel::Scalar), |k| k.parse())
        .expect("a kernel name");
    let args: Vec<usize> = raw
        .iter()
        .take(2)
        .map(|a| a.parse().expect("sizes are integers"))
        .collect();
    let sides: Vec<usize> = args.first().map_or(vec![128, 256, 512], |&x| vec![x]);
    let sections: Vec<usize> = args.get(1).map_or(vec![64, 128], |&y| vec![y]);
    for &y in &sections {
        let grid = if physics {
            SphericalGrid::builder(Convention::Physics)
                .radial(Edges::uniform(0.0, RADIUS, y))
                .polar(Edges::uniform(0.0, PI, y))
                .azimuthal(Edges::uniform(0.0, TAU, y))
                .build()
                .expect("valid grid")
        } else {
            grid(y)
        };
        for &x in &sides {
            let rays = rays(x);
            let total = AtomicUsize::new(0);
            let start = Instant::now();
            grid.batch()
                .kernel(kernel)
                .threads(1)
                .for_each_ray(&rays[..], |_, v| {
                    let v = v.expect("valid ray");
                    total.fetch_add(black_box(v).len(), Ordering::Relaxed);
                });
            let total = total.into_inner();
            let secs = start.elapsed().as_secs_f64();
            println!(
                "{} {x}x{y}{}: {total} voxels, {:.1} ms, {:.2} ns/voxel",
                kernel.name(),
                if physics { " physics" } else { "" },
                secs * 1e3,
                secs * 1e9 / total as f64
            );
        }
    }
}
