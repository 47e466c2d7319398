//! The command-line contract of `spherical-traversal project` (SPEC section 6): the demo's
//! PNG and its colour bar, raw images equal to the library's (orthographic and pinhole),
//! `.npy` fields in, and bad options and arrays.

use glam::DVec3;
use spherical_traversal::{Builtin, Camera, Convention, Edges, Kernel, Max, SphericalGrid, Sum};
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

/// Runs `spherical-traversal project` in `dir` with `args`.
fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spherical-traversal"))
        .arg("project")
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

/// The PNG at `path`: width, height and RGB bytes.
fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// The colour map's colour at `t`.
fn colour(gradient: colorous::Gradient, t: f64) -> [u8; 3] {
    let c = gradient.eval_continuous(t);
    [c.r, c.g, c.b]
}

#[test]
fn the_demo_writes_a_512_square_image_with_a_colour_bar_below() {
    let dir = scratch();
    let out = run(&dir, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(files(&dir), ["projection.png"]);
    let (width, height, pixels) = read_png(&dir.join("projection.png"));
    assert_eq!(width, 512);
    assert!(height > 512 + 20 && height < 512 + 80, "{height}");
    let image = &pixels[..512 * 512 * 3];
    let distinct: std::collections::HashSet<&[u8]> = image.chunks(3).collect();
    assert!(distinct.len() > 256, "{} colours", distinct.len());
    // The corners see no grid: black.
    assert_eq!(&image[..3], &[0, 0, 0]);
    // The bar: some row of the strip runs from the colour map's first colour to its last,
    // through its middle one.
    let row = |r: usize| &pixels[r * 512 * 3..(r + 1) * 512 * 3];
    let bar_row = (512..height as usize)
        .map(row)
        .find(|r| r.chunks(3).any(|p| p == colour(colorous::INFERNO, 1.0)))
        .expect("a row of the colour bar");
    let lit: Vec<&[u8]> = bar_row.chunks(3).filter(|p| *p != [0, 0, 0]).collect();
    assert_eq!(lit[0], colour(colorous::INFERNO, 0.0));
    assert_eq!(*lit.last().unwrap(), colour(colorous::INFERNO, 1.0));
    assert!(lit.len() > 400, "{}", lit.len());
    // Labels: white glyphs below the bar.
    let strip = &pixels[512 * 512 * 3..];
    assert!(strip.chunks(3).any(|p| p == [255, 255, 255]));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("projection.png: 512x512 in "), "{stderr}");
    assert!(stderr.contains("log10 scale from "), "{stderr}");
}

#[test]
fn demo_options_keep_the_demo_camera_and_no_colorbar_leaves_the_image_alone() {
    // Any option but the scene's keeps the demo's view, up and log scale: the demo at
    // another size is the demo's image, resampled by its camera.
    let dir = scratch();
    let small = run(
        &dir,
        &["--size", "64x48", "--raw", "demo.npy", "--out", "demo.png"],
    );
    assert!(
        small.status.success(),
        "{}",
        String::from_utf8_lossy(&small.stderr)
    );
    let (_, demo) = read_npy(&dir.join("demo.npy"));
    let raw = |name: &str, extra: &[&str]| {
        let mut args = vec!["--model", "disc", "--size", "64x48", "--raw", name];
        args.extend(extra);
        let out = run(&dir, &args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        read_npy(&dir.join(name)).1
    };
    // The demo is the disc model seen along (0.35, 1, -0.5) with up +z ...
    let explicit = raw("explicit.npy", &["--view", "0.35,1,-0.5", "--up", "0,0,1"]);
    assert_eq!(demo, explicit);
    // ... while a --model makes the scene a plain one, seen along +z.
    let plain = raw("plain.npy", &[]);
    assert_eq!(plain, raw("along-z.npy", &["--view", "0,0,1"]));
    assert_ne!(demo, plain);
    let stderr = String::from_utf8_lossy(&small.stderr);
    assert!(stderr.contains("log10 scale"), "{stderr}");
    // No colour bar: the PNG is the image's size.
    let out = run(
        &dir,
        &["--size", "64x48", "--no-colorbar", "--out", "bare.png"],
    );
    assert!(out.status.success());
    let (w, h, _) = read_png(&dir.join("bare.png"));
    assert_eq!((w, h), (64, 48));
    // Too narrow for the labels: no bar, and the message says so.
    let out = run(&dir, &["--size", "16x16", "--out", "narrow.png"]);
    assert!(out.status.success());
    let (w, h, _) = read_png(&dir.join("narrow.png"));
    assert_eq!((w, h), (16, 16));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no colour bar"));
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
            "invalid value '64' for '--size <PXxPY>': expects PXxPY (e.g. 512x512)",
        ),
        (
            &["--model", "uniform", "--integrator", "median"],
            "invalid value 'median' for '--integrator <NAME>'\n  [possible values: sum, mean, max, min, voxel-sum, emission-absorption]",
        ),
        (
            &["--model", "nebula"],
            "invalid value 'nebula' for '--model <NAME>'\n  [possible values: disc, wind, uniform]",
        ),
        (
            &["--model", "uniform", "--kernel", "f16x32"],
            "invalid value 'f16x32' for '--kernel <NAME>'",
        ),
        (
            &["--model", "uniform", "--threads", "0"],
            "invalid value '0' for '--threads <N>': must be a positive integer",
        ),
        (
            &["--model", "uniform", "--cmap", "jet"],
            "invalid value 'jet' for '--cmap <NAME>'\n  [possible values: inferno, magma, viridis, plasma, cividis, greys]",
        ),
        (
            &["--model", "uniform", "--frobnicate"],
            "unexpected argument '--frobnicate' found",
        ),
        (
            &["--model", "uniform", "--stop-below", "0.5"],
            "--stop-below needs --integrator emission-absorption",
        ),
        (
            &[
                "--model",
                "uniform",
                "--integrator",
                "emission-absorption",
                "--stop-below",
                "2",
            ],
            "invalid value '2' for '--stop-below <T>': must be a number in [0, 1]",
        ),
        (
            &["--model", "uniform", "--fov", "40"],
            "the following required arguments were not provided:\n  --eye <X,Y,Z>",
        ),
        (
            &["--model", "uniform", "--eye", "0,0,5", "--view", "0,0,1"],
            "the argument '--eye <X,Y,Z>' cannot be used with '--view <DX,DY,DZ>'",
        ),
        (
            &["--model", "uniform", "--eye", "0,0,5", "--extent", "2"],
            "the argument '--eye <X,Y,Z>' cannot be used with '--extent <W[,H]>'",
        ),
        (
            &["--model", "uniform", "--eye", "0,0,5", "--fov", "180"],
            "invalid value '180' for '--fov <DEGREES>': must be a number of degrees in (0, 180)",
        ),
        (
            &["--model", "uniform", "--eye", "0,0,0", "--look-at", "0,0,0"],
            "view direction must be non-zero",
        ),
        (
            &["--model", "uniform", "--view", "1,2"],
            "invalid value '1,2' for '--view <DX,DY,DZ>': expects X,Y,Z",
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
            "the argument '--field <FILE.npy>' cannot be used with '--model <NAME>'",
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
            stderr.starts_with("error: ") && stderr.contains(reason),
            "{extra:?}: {stderr}"
        );
        assert_eq!(files(&dir), before, "{extra:?} wrote a file");
    }
    // An option without its value (values may start with '-': negative numbers).
    let mut args = GRID.to_vec();
    args.extend(["--model", "uniform", "--raw", "image.npy", "--view"]);
    let out = run(&dir, &args);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.starts_with("error: a value is required for '--view <DX,DY,DZ>'"),
        "{stderr}"
    );
    assert_eq!(files(&dir), before);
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

#[test]
fn pinhole_images_are_the_librarys_bit_for_bit() {
    // From inside the grid and from outside it, with and without a field of view.
    let dir = scratch();
    let field: Vec<f64> = (0..5 * 4 * 6).map(|k| 1.0 + (k % 5) as f64).collect();
    write_npy(&dir.join("field.npy"), &[5, 4, 6], &field);
    let grid = grid();
    let cases: [(&[&str], Camera); 3] = [
        (
            &[
                "--eye",
                "0.5,-0.3,0.1",
                "--look-at",
                "1,1,0.5",
                "--fov",
                "100",
            ],
            Camera::perspective(DVec3::new(0.5, -0.3, 0.1), DVec3::new(1.0, 1.0, 0.5))
                .fov_y(100f64.to_radians()),
        ),
        (
            &["--eye", "0,-6,1", "--up", "0,0,1"],
            Camera::perspective(DVec3::new(0.0, -6.0, 1.0), DVec3::ZERO).up(DVec3::Z),
        ),
        (
            &["--eye", "-0,0,-5", "--fov", "45"],
            Camera::perspective(DVec3::new(0.0, 0.0, -5.0), DVec3::ZERO).fov_y(45f64.to_radians()),
        ),
    ];
    for (camera_args, camera) in cases {
        let mut args = GRID.to_vec();
        args.extend(camera_args);
        args.extend([
            "--field",
            "field.npy",
            "--size",
            "24x16",
            "--raw",
            "image.npy",
        ]);
        args.extend(["--kernel", "scalar"]);
        let out = run(&dir, &args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let (shape, pixels) = read_npy(&dir.join("image.npy"));
        assert_eq!(shape, [16, 24]);
        let want = grid
            .projection(camera.size(24, 16))
            .kernel(Kernel::Scalar)
            .render(&Sum(&field[..]))
            .unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&pixels), bits(want.pixels()), "{camera_args:?}");
        assert!(pixels.iter().any(|v| *v > 0.0), "{camera_args:?}");
    }
}

#[test]
fn help_lists_every_integrator_kernel_and_option() {
    let out = Command::new(env!("CARGO_BIN_EXE_spherical-traversal"))
        .args(["project", "--help"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let help = String::from_utf8(out.stdout).unwrap();
    for builtin in Builtin::ALL {
        let line = format!("- {}: ", builtin.name());
        assert!(help.contains(&line), "{line}: {help}");
    }
    for kernel in Kernel::ALL {
        assert!(help.contains(kernel.name()), "{kernel}: {help}");
    }
    for option in [
        "--field <FILE.npy>",
        "--eye <X,Y,Z>",
        "--fov <DEGREES>",
        "--no-colorbar",
        "--raw <FILE.npy>",
    ] {
        assert!(help.contains(option), "{option}: {help}");
    }
    let out = Command::new(env!("CARGO_BIN_EXE_spherical-traversal"))
        .arg("--help")
        .output()
        .unwrap();
    let help = String::from_utf8(out.stdout).unwrap();
    assert!(help.contains("project") && help.contains("walk"), "{help}");
    // No subcommand: the usage, status 2.
    let out = Command::new(env!("CARGO_BIN_EXE_spherical-traversal"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}
