//! Scene specialisation: walks that leave out what a grid does not need report what the
//! general walk reports, bit for bit, for every kernel (`GridBuilder::specialise`).

use glam::DVec3;
use spherical_traversal::{
    Camera, Convention, Csr, Edges, GridBuilder, Kernel, Ray, SphericalGrid, Sum,
};
use std::f64::consts::{PI, TAU};
use test_support::{bits, mixed_rays, stiff_rays};

/// Grids with at least one angular axis of one bin over its whole range, each built as
/// `(specialised, general)`.
fn grids() -> Vec<(&'static str, SphericalGrid, SphericalGrid)> {
    let b = SphericalGrid::builder;
    let both = |make: &dyn Fn(bool) -> SphericalGrid| (make(true), make(false));
    let mut out = Vec::new();
    let mut add = |name, (s, g)| out.push((name, s, g));
    add(
        "seed shells only",
        both(&|on| {
            b(Convention::Seed)
                .radial(Edges::uniform(0.0, 10.0, 16))
                .specialise(on)
                .build()
                .unwrap()
        }),
    );
    add(
        "physics hollow shells only",
        both(&|on| {
            b(Convention::Physics)
                .center(DVec3::new(1.0, -2.0, 0.5))
                .radial(Edges::log_spaced(0.5, 10.0, 9))
                .polar(Edges::explicit([0.0, PI]))
                .specialise(on)
                .build()
                .unwrap()
        }),
    );
    add(
        "physics axisymmetric",
        both(&|on| {
            b(Convention::Physics)
                .radial(Edges::uniform(0.0, 10.0, 12))
                .polar(Edges::uniform(0.0, PI, 9))
                .specialise(on)
                .build()
                .unwrap()
        }),
    );
    add(
        "physics axisymmetric cap",
        both(&|on| {
            b(Convention::Physics)
                .radial(Edges::explicit([1.0, 2.0, 2.5, 6.0, 10.0]))
                .polar(Edges::uniform(0.3, 2.5, 4))
                .azimuthal(Edges::uniform(-1.0, -1.0 + TAU, 1))
                .specialise(on)
                .build()
                .unwrap()
        }),
    );
    add(
        "seed polar fans only",
        both(&|on| {
            b(Convention::Seed)
                .radial(Edges::uniform(0.0, 10.0, 10))
                .polar(Edges::uniform(0.0, TAU, 12))
                .specialise(on)
                .build()
                .unwrap()
        }),
    );
    add(
        "seed polar sector, whole azimuth",
        both(&|on| {
            b(Convention::Seed)
                .radial(Edges::uniform(2.0, 10.0, 6))
                .polar(Edges::uniform(-0.7, 2.9, 5))
                .azimuthal(Edges::uniform(0.5, 0.5 + TAU, 1))
                .specialise(on)
                .build()
                .unwrap()
        }),
    );
    add(
        "physics whole theta, azimuthal fans",
        both(&|on| {
            b(Convention::Physics)
                .radial(Edges::uniform(0.0, 10.0, 8))
                .azimuthal(Edges::uniform(0.0, TAU, 11))
                .specialise(on)
                .build()
                .unwrap()
        }),
    );
    out
}

fn csr(grid: &SphericalGrid, rays: &[Ray], kernel: Kernel) -> Csr {
    grid.batch().kernel(kernel).chunk(37).walk_csr(rays)
}

#[test]
fn specialised_walks_are_the_general_walks_bit_for_bit() {
    for (name, special, general) in grids() {
        let mut rays = mixed_rays(&special, 3001, 0x5ce0e);
        rays.extend(stiff_rays(&special).into_iter().map(|(ray, _)| ray));
        let hits = special.batch().kernel(Kernel::Scalar).walk_csr(&rays[..]);
        let hits = (0..rays.len())
            .filter(|&i| !hits.visits_of(i).is_empty())
            .count();
        assert!(hits > 800, "{name}: only {hits} hits");
        for &kernel in Kernel::ALL {
            let (s, g) = (csr(&special, &rays, kernel), csr(&general, &rays, kernel));
            assert_eq!(s.errors, g.errors, "{name} {kernel}");
            for (i, ray) in rays.iter().enumerate() {
                assert_eq!(
                    bits(s.visits_of(i)),
                    bits(g.visits_of(i)),
                    "{name} {kernel} ray {i}: {ray:?}"
                );
            }
        }
        // The scalar walker one ray at a time, outside any batch.
        for ray in &rays {
            assert_eq!(
                special.walk_vec(ray).map(|v| bits(&v)),
                general.walk_vec(ray).map(|v| bits(&v)),
                "{name} scalar {ray:?}"
            );
        }
    }
}

#[test]
fn specialised_projections_are_the_general_projections_bit_for_bit() {
    for (name, special, general) in grids() {
        let field: Vec<f64> = (0..special.shape().iter().product::<usize>())
            .map(|k| 1.0 + (k % 7) as f64 * 0.25)
            .collect();
        let camera = Camera::orthographic(DVec3::new(1.0, -0.1, -0.05))
            .up(DVec3::Z)
            .extent(24.0, 24.0)
            .size(40, 40);
        for &kernel in Kernel::ALL {
            let render = |grid: &SphericalGrid| {
                let image = grid.projection(camera).kernel(kernel).render(&Sum(&field));
                image.unwrap().into_pixels()
            };
            let (s, g) = (render(&special), render(&general));
            let bits = |img: &[f64]| img.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&s), bits(&g), "{name} {kernel}");
            assert!(s.iter().any(|&x| x > 0.0), "{name}: an empty image");
        }
    }
}

#[test]
fn specialisation_is_on_by_default_and_can_be_turned_off() {
    let grid = |b: GridBuilder| b.radial(Edges::uniform(0.0, 1.0, 4));
    assert!(
        grid(SphericalGrid::builder(Convention::Seed))
            .build()
            .unwrap()
            .is_specialised()
    );
    let off = grid(SphericalGrid::builder(Convention::Seed)).specialise(false);
    assert!(!off.build().unwrap().is_specialised());
}
