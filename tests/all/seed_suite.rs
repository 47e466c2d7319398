//! The seed's own test suite, ported: the 39 cases of its Python suite (inputs and expected
//! voxel lists, cited in `tests/data/seed_suite.txt`, which the Python port reads too) run
//! through our seed-compatible function. 38 give the seed's lists; one is a defect of the
//! seed and asserts our answer (SPEC section 4).

use spherical_traversal::walk_spherical_volume;

/// What a case expects of the walk.
#[derive(Debug)]
enum Expect {
    /// The seed indices, as the suite lists them: radial, polar, azimuthal.
    Voxels([Vec<u32>; 3]),
    /// No voxel.
    Miss,
    /// The walk never steps to radial voxel 0 (outside the sphere, in seed numbering).
    NoRadialZero,
}

/// One case: the suite's inputs (`min_bound` is `[0, 0, 0]` in all of them).
#[derive(Debug)]
struct Case {
    name: String,
    line: u32,
    origin: [f64; 3],
    direction: [f64; 3],
    center: [f64; 3],
    max_bound: [f64; 3],
    sections: [usize; 3],
    times: [f64; 2],
    expect: Expect,
}

/// The case where the seed is wrong: the ray starts at `t_begin = 5` at (2, -1, 0), on the
/// azimuthal edge at angle 0 (the plane z = 0), and moves into z < 0, the last azimuthal
/// bin (3). The seed keeps bin 0 for the whole walk; the voxel of an interval is that of
/// its interior points (SPEC section 2), so ours is 3 throughout.
const DEFECT: &str = "ray_begins_within_sphere_and_begin_time_is_not_zero";

/// Our azimuthal voxels in [`DEFECT`].
const DEFECT_AZIMUTHAL: [u32; 4] = [3, 3, 3, 3];

/// The values of `field`, parsed.
fn values<T: std::str::FromStr, const N: usize>(field: &str, sep: char) -> [T; N]
where
    T::Err: std::fmt::Debug,
{
    let parsed: Vec<T> = field
        .split(sep)
        .map(|v| v.trim().parse().unwrap())
        .collect();
    parsed
        .try_into()
        .unwrap_or_else(|_| panic!("{N} values in '{field}'"))
}

/// The cases of `tests/data/seed_suite.txt`.
fn cases() -> Vec<Case> {
    let text = include_str!("../data/seed_suite.txt");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split(" | ").collect();
            assert_eq!(f.len(), 8, "{l}");
            let [name, line]: [String; 2] = values(f[0], ' ');
            let expect = match f[7] {
                "miss" => Expect::Miss,
                "no-radial-zero" => Expect::NoRadialZero,
                lists => {
                    let [r, p, a]: [String; 3] = values(lists, '/');
                    Expect::Voxels([r, p, a].map(|l| {
                        let values = l.split(',').filter(|v| !v.is_empty());
                        values.map(|v| v.parse().unwrap()).collect()
                    }))
                }
            };
            Case {
                name,
                line: line.parse().unwrap(),
                origin: values(f[1], ' '),
                direction: values(f[2], ' '),
                center: values(f[3], ' '),
                max_bound: values(f[4], ' '),
                sections: values(f[5], ' '),
                times: values(f[6], ' '),
                expect,
            }
        })
        .collect()
}

#[test]
fn the_seed_suites_cases() {
    let cases = cases();
    assert_eq!(cases.len(), 39);
    for case in &cases {
        let what = format!("test_{} (line {})", case.name, case.line);
        let voxels = walk_spherical_volume(
            case.origin,
            case.direction,
            [0.0; 3],
            case.max_bound,
            case.sections[0],
            case.sections[1],
            case.sections[2],
            case.center,
            case.times[0],
            case.times[1],
        )
        .unwrap_or_else(|e| panic!("{what}: {e}"));
        let column = |k: usize| voxels.iter().map(|v| v[k]).collect::<Vec<u32>>();
        match &case.expect {
            Expect::Voxels([radial, polar, azimuthal]) => {
                assert_eq!(&column(0), radial, "{what}: radial");
                assert_eq!(&column(1), polar, "{what}: polar");
                if case.name == DEFECT {
                    assert_eq!(azimuthal, &[0, 0, 0, 0], "{what}: the seed's list");
                    assert_eq!(column(2), DEFECT_AZIMUTHAL, "{what}: azimuthal");
                } else {
                    assert_eq!(&column(2), azimuthal, "{what}: azimuthal");
                }
            }
            Expect::Miss => assert!(voxels.is_empty(), "{what}: {voxels:?}"),
            Expect::NoRadialZero => {
                // The suite checks the entry at index 2 (`voxels[voxels[0].size - 1]`);
                // none is 0 here, and the walk crosses the sphere.
                assert!(voxels.len() > 100, "{what}: {} voxels", voxels.len());
                assert!(voxels.iter().all(|v| (1..=128).contains(&v[0])), "{what}");
            }
        }
    }
}
