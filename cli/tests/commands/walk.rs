//! The command-line contract of `spherical-traversal walk` (SPEC section 5), run on the
//! program that `cargo test` builds.

use std::io::Write;
use std::process::{Command, Output, Stdio};

/// Runs `spherical-traversal walk` with `args`, `stdin` on its standard input.
fn run(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_spherical-traversal"))
        .arg("walk")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // A run that rejects its options exits without reading: ignore the broken pipe.
    let _ = child.stdin.take().unwrap().write_all(stdin.as_bytes());
    child.wait_with_output().unwrap()
}

const SEED_GRID: &[&str] = &[
    "--radial",
    "0,10,4",
    "--polar",
    "0,6.283185307179586,4",
    "--azimuthal",
    "0,6.283185307179586,4",
];

fn parse_groups(line: &str) -> Vec<([u32; 3], f64, f64)> {
    line.split_whitespace()
        .map(|g| {
            let f: Vec<&str> = g.split(',').collect();
            assert_eq!(f.len(), 5, "group {g}");
            (
                [
                    f[0].parse().unwrap(),
                    f[1].parse().unwrap(),
                    f[2].parse().unwrap(),
                ],
                f[3].parse().unwrap(),
                f[4].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn seed_examples_in_seed_indexing() {
    let mut args = SEED_GRID.to_vec();
    args.extend(["--indexing", "seed"]);
    let input: String = test_support::SEED_EXAMPLES
        .iter()
        .map(|e| {
            let [ox, oy, oz] = e.origin;
            let [dx, dy, dz] = e.direction;
            format!("{ox} {oy} {oz} {dx} {dy} {dz} {} {}\n", e.t_begin, e.t_end)
        })
        .collect();
    let out = run(&args, &input);
    assert!(out.status.success());
    let stdout = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 2);
    for (line, example) in lines.iter().zip(&test_support::SEED_EXAMPLES) {
        let voxels: Vec<[u32; 3]> = parse_groups(line).iter().map(|g| g.0).collect();
        assert_eq!(voxels, example.voxels);
    }
}

#[test]
fn times_round_trip_and_match_the_library() {
    use glam::DVec3;
    use spherical_traversal::{Convention, Edges, Ray, SphericalGrid};
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::uniform(0.0, 10.0, 4))
        .polar(Edges::uniform(0.0, std::f64::consts::TAU, 4))
        .azimuthal(Edges::uniform(0.0, std::f64::consts::TAU, 4))
        .build()
        .unwrap();
    let ray = Ray::with_range(
        DVec3::new(-13.0, -12.1, -11.3),
        DVec3::new(1.0, 0.9, 1.1),
        0.0,
        f64::INFINITY,
    );
    let out = run(SEED_GRID, "-13 -12.1 -11.3 1 0.9 1.1 0 inf\n");
    let stdout = String::from_utf8(out.stdout).unwrap();
    let groups = parse_groups(stdout.lines().next().unwrap());
    let visits = grid.walk_vec(&ray).unwrap();
    assert!(!visits.is_empty());
    assert_eq!(groups.len(), visits.len());
    for (g, v) in groups.iter().zip(&visits) {
        assert_eq!(g.0, v.index.to_array());
        assert_eq!(g.1.to_bits(), v.t_enter.to_bits());
        assert_eq!(g.2.to_bits(), v.t_exit.to_bits());
    }
}

#[test]
fn one_line_per_input_line_with_misses_and_errors() {
    // (input line, expected output line); "walk" stands for a non-empty walk.
    let cases = [
        ("0 0 50 1 0 0 0 inf", ""),
        ("1 2 3 0 0 0 0 1", "error: ray direction must not be zero"),
        (
            "foo",
            "error: expected 8 numbers (ox oy oz dx dy dz t_begin t_end), got 1",
        ),
        (
            "",
            "error: expected 8 numbers (ox oy oz dx dy dz t_begin t_end), got 0",
        ),
        (
            "0 0 -20 0 0 1 0",
            "error: expected 8 numbers (ox oy oz dx dy dz t_begin t_end), got 7",
        ),
        (
            "0 0 -20 0 0 1 0 inf 1",
            "error: expected 8 numbers (ox oy oz dx dy dz t_begin t_end), got 9",
        ),
        ("0 0 -20 0 0 x 0 inf", "error: cannot parse 'x' as a number"),
        (
            "-13 -13 -13 1 1 1 5 1",
            "error: t_end (1) is before t_begin (5)",
        ),
        ("nan 0 -20 0 0 1 0 inf", "error: ray origin must be finite"),
        ("0 0 -inf 0 0 1 0 inf", "error: ray origin must be finite"),
        (
            "0 0 -20 0 inf 1 0 inf",
            "error: ray direction must be finite",
        ),
        (
            "0 0 -20 0 0 nan 0 inf",
            "error: ray direction must be finite",
        ),
        (
            "0 0 -20 0 0 1 nan inf",
            "error: t_begin must be finite, got NaN",
        ),
        (
            "0 0 -20 0 0 1 -inf inf",
            "error: t_begin must be finite, got -inf",
        ),
        (
            "0 0 -20 0 0 1 0 nan",
            "error: t_end must be finite or +inf, got NaN",
        ),
        (
            "0 0 -20 0 0 1 0 -inf",
            "error: t_end must be finite or +inf, got -inf",
        ),
        ("0 0 -20 0 0 1 0 inf", "walk"),
        ("0 0 -20 0 0 1 0 5", ""),
    ];
    let input: String = cases.iter().map(|c| format!("{}\n", c.0)).collect();
    let out = run(SEED_GRID, &input);
    assert!(out.status.success());
    assert!(
        out.stderr.is_empty(),
        "{:?}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = stdout.split('\n').collect();
    // One output line per input line (plus the empty string after the last newline).
    assert_eq!(lines.len(), cases.len() + 1, "{stdout:?}");
    assert_eq!(lines[cases.len()], "");
    for ((input, want), got) in cases.iter().zip(&lines) {
        if *want == "walk" {
            assert!(!parse_groups(got).is_empty(), "{input:?}: {got:?}");
        } else {
            assert_eq!(got, want, "{input:?}");
        }
    }
}

#[test]
fn physics_convention_and_explicit_edges() {
    let out = run(
        &[
            "--convention",
            "physics",
            "--radial-edges",
            "0.5,1,2,4",
            "--polar",
            "0,3.141592653589793,2",
            "--azimuthal",
            "0,6.283185307179586,4",
            "--center",
            "1,1,1",
        ],
        "1 1 -9 0 0 1 0 inf\n",
    );
    assert!(out.status.success());
    let stdout = String::from_utf8(out.stdout).unwrap();
    let idx: Vec<[u32; 3]> = parse_groups(stdout.lines().next().unwrap())
        .iter()
        .map(|g| g.0)
        .collect();
    // Straight up the z axis through the centre, missing nothing but the hollow core:
    // theta = pi (bin 1) below the centre, 0 (bin 0) above; phi undefined -> 0 (bin 0).
    assert_eq!(
        idx,
        [
            [2, 1, 0],
            [1, 1, 0],
            [0, 1, 0],
            [0, 0, 0],
            [1, 0, 0],
            [2, 0, 0]
        ]
    );
}

#[test]
fn bad_options_exit_with_status_2_and_say_why() {
    // The grid's own errors, as the library words them, and the options clap rejects, in
    // its words (the option named, the reason after it).
    let ours: [(&[&str], &str); 8] = [
        (
            &["--radial", "0,10,0"],
            "bad grid: the radial axis needs at least one bin",
        ),
        (
            &["--radial-edges", "0,2,1"],
            "bad grid: radial edges must be strictly increasing (edge 1 >= edge 2)",
        ),
        (
            &["--radial", "-1,10,4"],
            "bad grid: radial edges must not be negative, got -1",
        ),
        (
            &["--radial", "0,10,4", "--polar", "0,7,4"],
            "bad grid: polar range [0, 7]: the range must not exceed 2 pi",
        ),
        (
            &[
                "--radial",
                "0,10,4",
                "--convention",
                "physics",
                "--polar",
                "0,4,4",
            ],
            "bad grid: polar range [0, 4]: physics theta edges must lie within [0, pi]",
        ),
        (
            &["--radial", "0,10,4", "--center", "0,nan,0"],
            "bad grid: the grid centre must be finite",
        ),
        (
            &[],
            "--radial MIN,MAX,N or --radial-edges E0,...,EN is required",
        ),
        (
            &["--polar", "0,1,2"],
            "--radial MIN,MAX,N or --radial-edges E0,...,EN is required",
        ),
    ];
    let claps: [(&[&str], &str); 11] = [
        (
            &["--radial", "0,10"],
            "invalid value '0,10' for '--radial <MIN,MAX,N>': expects MIN,MAX,N",
        ),
        (
            &["--radial", "0,x,4"],
            "'--radial <MIN,MAX,N>': cannot parse 'x' as a number",
        ),
        (
            &["--radial", "0,10,4", "--center", "1,2"],
            "'--center <X,Y,Z>': expects X,Y,Z",
        ),
        (
            &["--radial", "0,10,4", "--convention", "cartesian"],
            "invalid value 'cartesian' for '--convention <NAME>'\n  [possible values: seed, physics]",
        ),
        (
            &["--radial", "0,10,4", "--indexing", "backwards"],
            "[possible values: native, seed]",
        ),
        (
            &["--radial", "0,10,4", "--kernel", "nonsense"],
            "invalid value 'nonsense' for '--kernel <NAME>'\n  [possible values: scalar, f64x4, f32x8, f64x8, f32x16, f64-runs, f32-runs, auto]",
        ),
        (
            &["--radial", "0,10,4", "--frobnicate"],
            "unexpected argument '--frobnicate' found",
        ),
        (
            &["--radial", "0,10,4", "--frobnicate=1"],
            "unexpected argument '--frobnicate' found",
        ),
        (
            &["--radial"],
            "a value is required for '--radial <MIN,MAX,N>'",
        ),
        (
            &["--radial", "0,10,4", "--indexing"],
            "a value is required for '--indexing <NAME>'",
        ),
        (
            &["--radial", "0,10,4", "--radial-edges", "0,1"],
            "'--radial <MIN,MAX,N>' cannot be used with '--radial-edges <E0,...,EN>'",
        ),
    ];
    for (args, reason) in ours {
        let out = run(args, "0 0 -20 0 0 1 0 inf\n");
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(out.stdout.is_empty(), "{args:?}");
        let stderr = String::from_utf8(out.stderr).unwrap();
        assert_eq!(stderr, format!("error: {reason}\n"), "{args:?}");
    }
    for (args, reason) in claps {
        let out = run(args, "0 0 -20 0 0 1 0 inf\n");
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(out.stdout.is_empty(), "{args:?}");
        let stderr = String::from_utf8(out.stderr).unwrap();
        assert!(
            stderr.starts_with("error: ") && stderr.contains(reason),
            "{args:?}: {stderr}"
        );
    }
}

#[test]
fn negative_numbers_are_values_and_help_exits_0() {
    // A centre with a negative coordinate is a value, not an option.
    let out = run(
        &["--center", "-1,0,0", "--radial", "0,10,4"],
        "-20 0 0 1 0 0 0 inf\n",
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    let first = parse_groups(stdout.lines().next().unwrap());
    // Along the x axis through the centre at x = -1: enters the outer shell at x = -11.
    assert_eq!(first[0].0, [3, 0, 0]);
    assert_eq!(first[0].1, 9.0);
    let out = run(&["--help"], "");
    assert!(out.status.success());
    let help = String::from_utf8(out.stdout).unwrap();
    for option in [
        "--radial <MIN,MAX,N>",
        "--indexing <NAME>",
        "--list-kernels",
        "Standard input",
    ] {
        assert!(help.contains(option), "{option}: {help}");
    }
}

#[test]
fn list_kernels_names_scalar() {
    let out = run(&["--list-kernels"], "");
    assert!(out.status.success());
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(stdout.lines().any(|l| l == "scalar"));
    let out = run(
        &["--kernel", "scalar", "--radial", "0,1,1"],
        "0 0 -2 0 0 1 0 inf\n",
    );
    assert!(out.status.success());
}

#[test]
fn every_listed_kernel_gives_the_same_output() {
    let out = run(&["--list-kernels"], "");
    let kernels: Vec<String> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect();
    assert!(kernels.len() >= 2, "{kernels:?}");
    let input = "-13 -13 -13 1 1 1 0 30\n-15 15 15 1 -1 -1 0.01 30\n0 0 50 1 0 0 0 inf\nbad\n-9 0.5 0.25 1 0.01 0.02 0 inf\n";
    let reference = run(SEED_GRID, input).stdout;
    let reference = String::from_utf8(reference).unwrap();
    for k in &kernels {
        let mut args = SEED_GRID.to_vec();
        args.extend(["--kernel", k.as_str()]);
        let out = run(&args, input);
        assert!(out.status.success(), "{k}");
        let text = String::from_utf8(out.stdout).unwrap();
        let kernel = k
            .parse::<spherical_traversal::Kernel>()
            .expect("a listed kernel");
        if !kernel.is_double() {
            // Single precision: the same voxels, times within its error bound of the ray's
            // scale (`Kernel`: 4e-6 of r_max / |d| + |t_closest|; r_max = 10 here).
            assert_eq!(text.lines().count(), reference.lines().count(), "{k}");
            for ((a, b), ray) in reference.lines().zip(text.lines()).zip(input.lines()) {
                if a.starts_with("error:") {
                    assert_eq!(a, b, "{k}");
                    continue;
                }
                let v: Vec<f64> = ray.split_whitespace().map(|x| x.parse().unwrap()).collect();
                let (o, d) = ([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
                let dot = |p: [f64; 3], q: [f64; 3]| p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
                let scale = 10.0 / dot(d, d).sqrt() + (dot(o, d) / dot(d, d)).abs();
                let (ga, gb) = (parse_groups(a), parse_groups(b));
                assert_eq!(ga.len(), gb.len(), "{k}: {a} / {b}");
                for (x, y) in ga.iter().zip(&gb) {
                    assert_eq!(x.0, y.0, "{k}");
                    let worst = (x.1 - y.1).abs().max((x.2 - y.2).abs());
                    assert!(worst <= 4e-6 * scale, "{k}: {ray}: {worst:e}");
                }
            }
        } else {
            assert_eq!(text, reference, "kernel {k}");
        }
    }
}

#[test]
fn the_boundary_tie_rule() {
    // Along the x axis, 8 polar sections: the line's first half lies in the polar
    // half-plane at pi, bin 4 above it (the default), 3 below it (the seed's rule).
    let mut args = SEED_GRID.to_vec();
    args[3] = "0,6.283185307179586,8";
    let polar = |extra: &[&str]| -> Vec<u32> {
        let mut all = args.clone();
        all.extend(extra);
        let out = run(&all, "-15 0 0 1 0 0 0 inf\n");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stdout = String::from_utf8(out.stdout).unwrap();
        parse_groups(stdout.lines().next().unwrap())
            .iter()
            .map(|g| g.0[1])
            .collect()
    };
    assert_eq!(polar(&[]), [4, 4, 4, 4, 0, 0, 0, 0]);
    assert_eq!(
        polar(&["--boundary-tie", "above"]),
        [4, 4, 4, 4, 0, 0, 0, 0]
    );
    assert_eq!(
        polar(&["--boundary-tie", "below"]),
        [3, 3, 3, 3, 0, 0, 0, 0]
    );
    let out = run(&["--radial", "0,1,1", "--boundary-tie", "sideways"], "");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("[possible values: above, below]"));
}
