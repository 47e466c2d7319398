//! What the timing examples time: a whole batch walked on one thread.

use spherical_traversal::{Kernel, Ray, SphericalGrid};
use std::hint::black_box;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Walks every ray of `rays` with `kernel` on one thread and returns the number of visits
/// (each ray's visits passed through `black_box`, so that none of the work is left out).
pub fn count_visits(grid: &SphericalGrid, rays: &[Ray], kernel: Kernel) -> usize {
    let count = AtomicUsize::new(0);
    grid.batch()
        .kernel(kernel)
        .threads(1)
        .for_each_ray(rays, |_, visits| {
            let n = visits.map_or(0, |v| black_box(v).len());
            count.fetch_add(n, Ordering::Relaxed);
        });
    count.into_inner()
}
