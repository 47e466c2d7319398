//! The command-line contract of `examples/project` (SPEC section 6): the demo's PNG, raw
//! images equal to the library's, `.npy` fields in, and bad options and arrays.

use glam::DVec3;
use spherical_traversal::{Camera, Convention, Edges, Kernel, Max, SphericalGrid, Sum};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fresh empty directory for one run.
fn scratch() -> PathBuf {
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "spherical-traversal-project-{}-{}",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the example in `dir` with `args`.
fn run(dir: &Path, args: &[&str]) -> Output {
    let bin = test_support::example_binary("project", env!("CARGO"), env!("CARGO_MANIFEST_DIR"));
    Command::new(bin)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// The files in `dir`.
fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Writes `values` of shape `shape` to `path` as `.npy`.
fn write_npy<T: npyz::Serialize + npyz::AutoSerialize + Copy>(
    path: &Path,
    shape: &[u64],
    values: &[T],
) {
    use npyz::WriterBuilder;
    let mut w = npyz::WriteOptions::new()
        .default_dtype()
        .shape(shape)
        .writer(fs::File::create(path).unwrap())
        .begin_nd()
        .unwrap();
    w.extend(values.iter().copied()).unwrap();
    w.finish().unwrap();
}

/// The `.npy` file at `path`: its shape and float64 values.
fn read_npy(path: &Path) -> (Vec<u64>, Vec<f64>) {
    let bytes = fs::read(path).unwrap();
    let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
    let shape = npy.shape().to_vec();
    (shape, npy.into_vec::<f64>().unwrap())
}

#[test]
fn the_demo_writes_a_512_square_png_that_is_not_constant() {
    let dir = scratch();
    let out = run(&dir, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(files(&dir), ["projection.png"]);
    let decoder = png::Decoder::new(std::io::BufReader::new(
        fs::File::open(dir.join("projection.png")).unwrap(),
    ));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (512, 512));
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let pixels = &buf[..info.buffer_size()];
    let distinct: std::collections::HashSet<&[u8]> = pixels.chunks(3).collect();
    assert!(distinct.len() > 256, "{} colours", distinct.len());
    // The corners see no grid: black.
    assert_eq!(&pixels[..3], &[0, 0, 0]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("projection.png: log10 scale"), "{stderr}");
}

/// The command line's grid for the raw tests and the same grid built here.
const GRID: &[&str] = &[
    "--convention",
    "physics",
    "--radial",
    "0.2,2,5",
    "--polar",
    "0,3.141592653589793,4",
    "--azimuthal",
    "0,6.283185307179586,6",
];

fn grid() -> SphericalGrid {
    SphericalGrid::builder(Convention::Physics)
        .radial(Edges::uniform(0.2, 2.0, 5))
        .polar(Edges::uniform(0.0, std::f64::consts::PI, 4))
        .azimuthal(Edges::uniform(0.0, std::f64::consts::TAU, 6))
        .build()
        .unwrap()
}

#[test]
fn raw_images_are_the_librarys_bit_for_bit() {
    let dir = scratch();
    let field: Vec<f32> = (0..5 * 4 * 6).map(|k| (k % 7) as f32 * 0.5 + 1.0).collect();
    write_npy(&dir.join("field.npy"), &[5, 4, 6], &field);
    let camera = Camera::orthographic(DVec3::new(1.0, -2.0, 0.5))
        .up(DVec3::Z)
        .look_at(DVec3::new(0.1, 0.0, 0.0))
        .extent(4.0, 3.0)
        .size(32, 24);
    let grid = grid();
    for (integrator, kernel) in [("sum", "scalar"), ("max", "f64x4")] {
        let mut args = GRID.to_vec();
        args.extend([
            "--field",
            "field.npy",
            "--integrator",
            integrator,
            "--view",
            "1,-2,0.5",
            "--up",
            "0,0,1",
            "--look-at",
            "0.1,0,0",
            "--extent",
            "4,3",
            "--size",
            "32x24",
            "--kernel",
            kernel,
            "--threads",
            "2",
            "--raw",
            "image.npy",
        ]);
        let out = run(&dir, &args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let (shape, pixels) = read_npy(&dir.join("image.npy"));
        assert_eq!(shape, [24, 32]);
        let projection = grid
            .projection(camera)
            .kernel(kernel.parse::<Kernel>().unwrap());
        let want = match integrator {
            "sum" => projection.render(&Sum(&field[..])).unwrap(),
            _ => projection.render(&Max(&field[..])).unwrap(),
        };
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&pixels), bits(want.pixels()), "{integrator}");
        assert!(pixels.iter().any(|v| *v > 0.0));
        // Only --raw: no PNG.
        assert_eq!(files(&dir), ["field.npy", "image.npy"]);
    }
}

#[test]
fn models_and_both_outputs() {
    // A uniform model: the centre pixel's column is the ball's diameter less the core's.
    let dir = scratch();
    let mut args = GRID.to_vec();
    args.extend([
        "--model", "uniform", "--size", "9x9", "--raw", "a.npy", "--out", "a.png", "--cmap",
        "viridis",
    ]);
    let out = run(&dir, &args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(files(&dir), ["a.npy", "a.png"]);
    let (shape, pixels) = read_npy(&dir.join("a.npy"));
    assert_eq!(shape, [9, 9]);
    assert!((pixels[4 * 9 + 4] - 3.6).abs() < 1e-12, "{}", pixels[40]);
    assert_eq!(pixels[0], 0.0);
}

#[test]
fn bad_options_and_arrays_exit_with_status_2_say_why_and_write_nothing() {
    let dir = scratch();
    write_npy(&dir.join("short.npy"), &[5, 4, 5], &vec![1.0f64; 100]);
    write_npy(&dir.join("ints.npy"), &[5, 4, 6], &vec![1i32; 120]);
    let mut nan = vec![1.0f32; 120];
    nan[7] = f32::NAN;
    write_npy(&dir.join("nan.npy"), &[5, 4, 6], &nan);
    write_npy(&dir.join("good.npy"), &[5, 4, 6], &vec![1.0f32; 120]);
    let before = files(&dir);
    let cases: &[(&[&str], &str)] = &[
        (
            &["--field", "short.npy"],
            "short.npy: shape [5, 4, 5], the grid's is [5, 4, 6]",
        ),
        (
            &["--field", "ints.npy"],
            "ints.npy: dtype '<i4', expected float32 or float64",
        ),
        (
            &["--field", "nan.npy"],
            "field value at offset 7 is not finite",
        ),
        (&["--field", "missing.npy"], "missing.npy: No such file"),
        (
            &["--model", "uniform", "--view", "0,0,0"],
            "view direction must be non-zero",
        ),
        (
            &["--model", "uniform", "--view", "0,0,1", "--up", "0,0,-3"],
            "up direction must not be parallel to the view",
        ),
        (
            &["--model", "uniform", "--extent", "0,1"],
            "extent 0,1 must be positive and finite",
        ),
        (
            &["--model", "uniform", "--size", "0x4"],
            "image size 0x4 has no pixels or too many",
        ),
        (
            &["--model", "uniform", "--size", "64"],
            "--size expects PXxPY (e.g. 512x512), got '64'",
        ),
        (
            &["--model", "uniform", "--integrator", "median"],
            "--integrator must be sum, max, min, mean or emission-absorption, got 'median'",
        ),
        (
            &["--model", "nebula"],
            "unknown model 'nebula' (expected one of: disc, wind, uniform)",
        ),
        (
            &["--model", "uniform", "--kernel", "f16x32"],
            "unknown kernel 'f16x32'",
        ),
        (
            &["--model", "uniform", "--threads", "0"],
            "--threads must be a positive integer",
        ),
        (
            &["--model", "uniform", "--cmap", "jet"],
            "unknown colour map 'jet'",
        ),
        (
            &["--model", "uniform", "--frobnicate"],
            "unknown option '--frobnicate'",
        ),
        (&["--model", "uniform", "--view"], "--view needs a value"),
        (
            &["--model", "uniform", "--view", "1,2"],
            "--view expects X,Y,Z, got '1,2'",
        ),
        (
            &["--field", "good.npy", "--absorption", "good.npy"],
            "--absorption needs --integrator emission-absorption",
        ),
        (
            &["--field", "good.npy", "--integrator", "emission-absorption"],
            "emission-absorption of a --field needs --absorption FILE.npy",
        ),
        (
            &[
                "--field",
                "good.npy",
                "--integrator",
                "emission-absorption",
                "--absorption",
                "short.npy",
            ],
            "short.npy: shape [5, 4, 5]",
        ),
        (
            &["--field", "good.npy", "--model", "disc"],
            "give --field or --model, not both",
        ),
    ];
    for (extra, reason) in cases {
        let mut args = GRID.to_vec();
        args.extend(*extra);
        args.extend(["--raw", "image.npy", "--out", "image.png"]);
        let out = run(&dir, &args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {stderr}");
        assert!(
            stderr.starts_with("project: ") && stderr.contains(reason),
            "{extra:?}: {stderr}"
        );
        assert_eq!(files(&dir), before, "{extra:?} wrote a file");
    }
    // A model needs a physics-convention grid.
    let out = run(
        &dir,
        &[
            "--radial",
            "0,1,4",
            "--convention",
            "seed",
            "--model",
            "disc",
        ],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("--model needs a physics-convention grid")
    );
    assert_eq!(files(&dir), before);
}
