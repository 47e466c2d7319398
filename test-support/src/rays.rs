//! Rays that the kernel comparisons share: a random mix over a grid, and the stiff and
//! extreme rays of the scalar suite's categories.

use crate::Rng;
use glam::DVec3;
use spherical_traversal::{Ray, SphericalGrid};

/// Random rays: hits and misses, inside starts, clipped ranges, invalid rays, and a few
/// special ones (through the centre, along axes, in coordinate planes).
pub fn mixed_rays(grid: &SphericalGrid, n: usize, seed: u64) -> Vec<Ray> {
    let c = grid.center();
    let mut rng = Rng(seed);
    (0..n)
        .map(|i| match i % 23 {
            3 => Ray::new(c + DVec3::ZERO, DVec3::ZERO),
            7 => Ray::new(c - DVec3::new(20.0, 0.0, 0.0), DVec3::X),
            9 => Ray::new(c + DVec3::new(0.0, 0.0, -15.0), DVec3::new(0.0, 0.0, 2.0)),
            13 => Ray::new(c + DVec3::new(-12.0, 0.0, 1.5), DVec3::new(1.0, 0.0, 0.1)),
            17 => Ray::new(c - DVec3::new(9.0, 7.0, 5.0), DVec3::new(9.0, 7.0, 5.0)),
            _ => {
                let o = c + rng.in_cube(if i % 5 == 0 { 6.0 } else { 25.0 });
                let d = (c + rng.in_cube(9.0) - o) * rng.range(0.01, 10.0);
                let t_begin = rng.range(-0.3, 0.3);
                let t_end = if i % 4 == 0 {
                    t_begin + rng.range(0.1, 2.0)
                } else {
                    f64::INFINITY
                };
                Ray::with_range(o, d, t_begin, t_end)
            }
        })
        .collect()
}

/// The stiff and extreme rays of the scalar suite's categories, for one grid, each with
/// whether single precision can resolve it (rays tangent to a shell to within 1e-10 of
/// its radius cannot: f32 rounds the impact distance onto the shell or past it).
pub fn stiff_rays(grid: &SphericalGrid) -> Vec<(Ray, bool)> {
    let c = grid.center();
    let r = grid.r_max();
    let radii = grid.radial_edges().to_vec();
    let mut out: Vec<(Ray, bool)> = Vec::new();
    let push = |ray: Ray| (ray, true);
    // Through the centre from many directions, axis-aligned and generic.
    for d in [
        DVec3::X,
        DVec3::Y,
        DVec3::Z,
        -DVec3::Z,
        DVec3::ONE,
        DVec3::new(1.0, -1.0, -1.0),
        DVec3::new(0.3, 0.9, -0.2),
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(0.0, 1.0, 1.0),
    ] {
        out.push(push(Ray::new(c - d * (2.0 * r), d)));
    }
    // Tangent and nearly tangent to every shell, from both sides.
    let every = radii.len().div_ceil(16);
    for &rk in radii.iter().step_by(every).filter(|&&x| x > 0.0) {
        for rel in [0.0, 1e-6, -1e-6, 1e-10, -1e-10, 1e-14, -1e-14] {
            let h = rk * (1.0 + rel);
            let resolvable = rel.abs() > 1e-8;
            out.push((
                Ray::new(c + DVec3::new(-2.0 * r, h, 0.0), DVec3::X),
                resolvable,
            ));
            out.push((
                Ray::new(c + DVec3::new(0.0, -2.0 * r, h), DVec3::new(0.0, 1.0, 0.0)),
                resolvable,
            ));
        }
    }
    // Far origins, and direction magnitudes over 60 decades.
    let d = DVec3::new(0.6, 0.7, -0.38).normalize();
    let p = c + DVec3::new(0.1, -0.2, 0.15) * r;
    for far in [1e4, 1e8, 1e12] {
        out.push(push(Ray::new(p - d * (far * r), d)));
    }
    for m in [1e-30, 1e-10, 1e10, 1e30] {
        out.push(push(Ray::new(p - d * (3.0 * r), d * m)));
    }
    // Starting and ending on boundaries and at crossing times; axis-parallel rays; rays
    // in the coordinate planes and grazing them.
    let q = c + DVec3::new(0.0, 0.0, radii[radii.len() / 2]);
    out.push(push(Ray::new(q, DVec3::new(1.0, 0.0, -1.0))));
    out.push(push(Ray::with_range(
        c - DVec3::X * (2.0 * r),
        DVec3::X,
        0.0,
        2.0 * r,
    )));
    out.push(push(Ray::with_range(
        c - DVec3::X * (2.0 * r),
        DVec3::X,
        r,
        2.5 * r,
    )));
    for (o, d) in [
        (DVec3::new(-2.0, 0.3, 0.2), DVec3::X),
        (DVec3::new(0.3, -2.0, 0.2), DVec3::Y),
        (DVec3::new(0.3, 0.2, -2.0), DVec3::Z),
        (DVec3::new(-2.0, 0.0, 0.4), DVec3::X),
        (DVec3::new(-2.0, 0.4, 0.0), DVec3::X),
        (DVec3::new(0.0, -2.0, 0.4), DVec3::Y),
        (DVec3::new(-2.0, 1e-14, 0.4), DVec3::X),
        (DVec3::new(-2.0, -1e-14, 0.4), DVec3::new(1.0, 1e-14, 0.0)),
        (DVec3::new(1e-10, 0.0, -2.0), DVec3::Z),
        (DVec3::new(0.0, 0.0, -2.0), DVec3::Z),
    ] {
        out.push(push(Ray::new(c + o * r, d)));
    }
    out
}
