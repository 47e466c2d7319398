//! A randomised stress test of the whole library, for long runs beyond the property tests.
//!
//! ```text
//! cargo run --release -p spherical-traversal-tools --example fuzz -- [SEED [SECONDS]]
//! ```
//!
//! For `SECONDS` (default 60) it builds random grids (`random.rs`: both conventions, every
//! kind of edges, scales from subnormal to near overflow, hollow cores and sectors, about
//! one in five invalid on purpose) and walks batches of random rays through them (ragged
//! counts, sometimes one shared direction), each step under `catch_unwind` and a watchdog
//! (a call that takes over two seconds ends the run as a hang). It checks:
//!
//! * grids and rays: invalid ones are errors, valid ones are not (the walk errors are the
//!   ray's own, `StepLimit` never, `OutOfRange` only at extreme scales);
//! * every walk, of every kernel: the invariants of SPEC section 2 (`checks.rs`);
//! * the scalar walk against the geometry and the tests' reference walk (`checks.rs`), and
//!   its invariance under exact scalings by powers of two (of grid and ray together, and of
//!   the direction against the times);
//! * every kernel against the scalar walk: bit for bit for the `f64` kernels (and `Auto`),
//!   time in the grid within 1e-3 of `r_max / |d|` for the `f32` kernels away from
//!   boundaries; the batch API's CSR, per-ray callback and sampler forms against each other;
//! * the seed-compatible function on random, partly invalid arguments: no panic.
//!
//! It prints the findings by kind, each with a count and the first case as code, then
//! exits with status 1 if any kind is outside the expected ones (`expected`).

mod checks;
mod random;

use checks::{
    Findings, axis_distance, check_geometry, check_visits, clear_of_boundaries, err_kind,
    grid_err_kind, slen,
};
use random::{GridSpec, Rng};
use spherical_traversal::{
    Edges, Kernel, Ray, SphericalGrid, Visit, WalkError, walk_spherical_volume,
};
use std::collections::BTreeMap;
use std::f64::consts::{PI, TAU};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};
use test_support as common;
use test_support::ray_code;
use test_support::same_bits;

/// The message and backtrace of the last panic.
static PANIC_INFO: Mutex<Option<String>> = Mutex::new(None);
/// What the run is doing now, as code (printed if it hangs).
static CURRENT: Mutex<String> = Mutex::new(String::new());
/// When the current call started (milliseconds since the run's start, plus one), or 0.
static START_MS: AtomicU64 = AtomicU64::new(0);

/// Kinds of finding that the run expects, so that they do not fail it: cases where the
/// tests' classifier (floating-point angles) or reference walk cannot say which voxel a
/// point is in, and the `f32` kernels' documented error.
///
/// * Lines through the centre or a fan's axis (to 1e-9 of the radius): every angle is
///   near there, and a point's angle rounds to either side of the edges it lies on; such a
///   line nearly parallel to a boundary crosses it at an angle near 0, where SPEC section
///   2's accuracy bound allows the crossing anywhere along the chord.
/// * Lines within 1e-6 rad of parallel to a fan edge's plane: the crossing of that plane
///   is ill-conditioned, in the walker and the reference walk alike (SPEC section 2's
///   accuracy bound, `4 eps ((r_max / |d|) / sin(alpha) + |t|)`, passes the time check's
///   `1e-9 r_max / |d|` below `sin(alpha)` of about 1e-6; `tests/all/accuracy.rs` checks
///   the walker against that bound on such crossings, to 256 bits); and, for the
///   reference walk's voxel sequence only, lines within 1e-6 of the radius of tangent to
///   a shell, whose chord there the reference knows only to about the square root of its
///   error.
/// * Voxel sequences that differ from the reference walk's only in visits shorter than
///   1e-6 of `r_max / |d|` (low priority): crossings closer than the reference's own
///   error may come in either order, and a line within rounding of tangent to a shell
///   may dip into it or not.
/// * None of the `f32` kernels' time in the grid: the documented exceptions of their
///   bound are left out of that check; their visit counts are only statistics.
pub fn expected(kind: &str) -> bool {
    kind.contains("(line through the centre)")
        || kind.contains("(line through a fan axis)")
        || kind.contains("(line nearly parallel to a fan plane)")
        || kind.contains("(line near tangent to a shell)")
        || kind.starts_with("(low priority)")
}

/// Milliseconds since `epoch`, plus one (so never 0).
fn now_ms(epoch: Instant) -> u64 {
    epoch.elapsed().as_millis() as u64 + 1
}

/// The run's state: its findings and counts.
struct Run {
    epoch: Instant,
    rng: Rng,
    found: Findings,
    stats: BTreeMap<String, usize>,
    grids: usize,
    rays: usize,
    visits: usize,
    /// Largest relative difference in time in the grid of an `f32` kernel, and its case.
    f32_worst: (f64, String),
}

/// Every kernel, `Auto` included.
const KERNELS: [Kernel; 6] = [
    Kernel::F64x4,
    Kernel::F32x8,
    Kernel::F64x8,
    Kernel::F32x16,
    Kernel::Scalar,
    Kernel::Auto,
];

impl Run {
    /// Runs `f` under `catch_unwind` and the watchdog, `desc` saying what it is; returns
    /// how long it took, or the panic's message and backtrace.
    fn timed(&self, desc: String, f: &mut dyn FnMut()) -> Result<Duration, String> {
        *CURRENT.lock().unwrap() = desc;
        *PANIC_INFO.lock().unwrap() = None;
        let t0 = Instant::now();
        START_MS.store(now_ms(self.epoch), Ordering::SeqCst);
        let r = catch_unwind(AssertUnwindSafe(f));
        START_MS.store(0, Ordering::SeqCst);
        match r {
            Ok(()) => Ok(t0.elapsed()),
            Err(_) => Err(PANIC_INFO.lock().unwrap().take().unwrap_or_default()),
        }
    }

    /// Adds one to the statistic `key`.
    fn count(&mut self, key: String) {
        *self.stats.entry(key).or_default() += 1;
    }

    /// One random grid and a batch of rays through it.
    fn round(&mut self) {
        let spec = random::grid(&mut self.rng);
        let Some(g) = self.build(&spec) else { return };
        self.grids += 1;
        let gcode = spec.code();
        let cl = common::Classifier::new(&g);
        let n = 1 + self.rng.below(40);
        let shared = self.rng.chance(0.2).then(|| {
            let scale = self.rng.pick(&[1.0, 1e-300, 1e300, g.r_max()]);
            self.rng.direction() * scale
        });
        let rays: Vec<Ray> = (0..n)
            .map(|_| random::ray(&mut self.rng, &g, shared))
            .collect();
        self.rays += rays.len();
        let scalar: Vec<_> = rays
            .iter()
            .map(|r| self.scalar_walk(&g, &cl, &gcode, r))
            .collect();
        if self.rng.chance(0.3) {
            self.scalings(&spec, &g, &rays, &scalar);
        }
        for k in KERNELS {
            self.kernel(&g, &cl, &gcode, &rays, &scalar, k);
        }
        if self.rng.chance(0.1) {
            let k = self.rng.pick(&KERNELS);
            self.sampler(&g, &gcode, &rays, k);
        }
        if self.rng.chance(0.1) {
            let k = self.rng.pick(&KERNELS);
            self.callback(&g, &gcode, &rays, k);
        }
    }

    /// Builds `spec`: the grid if it is valid and built, after filing a finding if the
    /// build panicked or disagreed with the spec's validity.
    fn build(&mut self, spec: &GridSpec) -> Option<SphericalGrid> {
        let gcode = spec.code();
        let mut built = None;
        if let Err(p) = self.timed(format!("build:\n{gcode}"), &mut || {
            built = Some(spec.try_build())
        }) {
            let kind = format!("PANIC in build: {}", p.lines().next().unwrap_or(""));
            self.found.add(kind, || format!("{gcode}\n{p}"));
            return None;
        }
        match (built.unwrap(), spec.bad) {
            (Ok(_), Some(why)) => {
                self.found
                    .add(format!("build Ok for invalid grid ({why})"), || gcode);
                None
            }
            (Err(e), None) => {
                self.count(format!("build err: {}", grid_err_kind(&e)));
                None
            }
            (Err(_), Some(_)) => None,
            (Ok(g), None) => Some(g),
        }
    }

    /// The scalar walk of `ray`, checked (`StepLimit` stands in for a panic).
    fn scalar_walk(
        &mut self,
        g: &SphericalGrid,
        cl: &common::Classifier,
        gcode: &str,
        ray: &Ray,
    ) -> Result<Vec<Visit>, WalkError> {
        let ex = |m: &str| format!("let grid = {gcode}?;\nlet ray = {};\n{m}", ray_code(ray));
        let mut out = None;
        match self.timed(ex("walk_vec"), &mut || out = Some(g.walk_vec(ray))) {
            Err(p) => {
                let kind = format!("PANIC walk_vec: {}", p.lines().next().unwrap_or(""));
                self.found.add(kind, || ex(&p));
                return Err(WalkError::StepLimit);
            }
            Ok(el) if el > Duration::from_millis(500) => {
                self.found
                    .add("SLOW walk_vec (> 0.5 s)".into(), || ex(&format!("{el:?}")));
            }
            Ok(_) => {}
        }
        let r = out.unwrap();
        if let Err(p) = self.timed(ex("time_tolerance"), &mut || {
            let _ = g.time_tolerance(ray);
        }) {
            let kind = format!("PANIC time_tolerance: {}", p.lines().next().unwrap_or(""));
            self.found.add(kind, || ex(&p));
        }
        match (&r, ray.validate().err()) {
            (Ok(_), Some(e)) => self.found.add(
                format!("walk Ok for invalid ray ({})", err_kind(&e)),
                || ex(""),
            ),
            (Err(e), Some(w)) if err_kind(e) != err_kind(&w) => self.found.add(
                format!("wrong error {} for {}", err_kind(e), err_kind(&w)),
                || ex(""),
            ),
            (Err(e), None) => {
                let k = err_kind(e);
                self.count(format!("valid ray err {k}"));
                if k == "StepLimit" {
                    self.found.add(
                        "scalar: StepLimit (internal error) on valid ray".into(),
                        || ex(""),
                    );
                }
                if k == "OutOfRange" {
                    // Plausible only where the scales are extreme.
                    let rel = slen(ray.origin - g.center()) / g.r_max();
                    let ts = g.r_max() / slen(ray.direction);
                    if rel < 1e10 && ts > 1e-250 && ts < 1e250 {
                        self.found
                            .add("scalar: OutOfRange on a moderate ray".into(), || {
                                ex(&format!("rel dist {rel:e}, r/|d| {ts:e}"))
                            });
                    }
                }
            }
            _ => {}
        }
        if let Ok(v) = &r {
            self.visits += v.len();
            check_visits(g, ray, v, "scalar", &mut self.found, &ex);
            if ray.validate().is_ok() {
                check_geometry(g, cl, ray, v, &mut self.found, &ex);
            }
            let mut buf = vec![];
            let _ = g.walk_into(ray, &mut buf);
            if !same_bits(&buf, v) {
                self.found
                    .add("walk_into differs from walk_vec".into(), || ex(""));
            }
        }
        r
    }

    /// The scalar walks again after exact scalings by powers of two: of the grid and the
    /// rays together (the same walks), and of the directions against the times (the same
    /// walks in rescaled time).
    fn scalings(
        &mut self,
        spec: &GridSpec,
        g: &SphericalGrid,
        rays: &[Ray],
        scalar: &[Result<Vec<Visit>, WalkError>],
    ) {
        let gcode = spec.code();
        let k = self.rng.below(1800) as i32 - 900;
        let m = self.rng.below(1800) as i32 - 900;
        let sk = |x: f64, k: i32| x * 2f64.powi(k);
        // Scaled values stay normal and finite.
        let stays_normal = |v: f64, k: i32| {
            v == 0.0 || !v.is_finite() || {
                let a = sk(v, k).abs();
                a > 1e-290 && a < 1e290 && v.abs() > 1e-290
            }
        };
        let mut vals: Vec<f64> = g.radial_edges().to_vec();
        vals.extend(g.center().to_array());
        for r in rays {
            vals.extend(r.origin.to_array());
            vals.extend(r.direction.to_array());
        }
        let scale_edges = |e: &Edges, k: i32| match e {
            Edges::Uniform { lo, hi, n } => Edges::uniform(sk(*lo, k), sk(*hi, k), *n),
            // `lo * (hi / lo)^(j / n)`: scaled exactly with `lo` and `hi`.
            Edges::LogSpaced { lo, hi, n } => Edges::log_spaced(sk(*lo, k), sk(*hi, k), *n),
            Edges::Explicit(v) => Edges::explicit(v.iter().map(|&x| sk(x, k)).collect::<Vec<_>>()),
        };
        if vals.iter().all(|&v| stays_normal(v, k)) {
            let mut sp = spec.clone();
            sp.center = spec.center * 2f64.powi(k);
            sp.radial = scale_edges(&spec.radial, k);
            match sp.try_build() {
                Ok(g2) => {
                    for (ray, want) in rays.iter().zip(scalar) {
                        let r2 = Ray::with_range(
                            ray.origin * 2f64.powi(k),
                            ray.direction * 2f64.powi(k),
                            ray.t_begin,
                            ray.t_end,
                        );
                        let got = g2.walk_vec(&r2);
                        let same = match (want, &got) {
                            (Ok(a), Ok(b)) => same_bits(a, b),
                            (Err(a), Err(b)) => err_kind(a) == err_kind(b),
                            _ => false,
                        };
                        if !same {
                            let kind =
                                "scalar: not invariant under exact 2^k scaling of grid + ray";
                            self.found.add(kind.into(), || {
                                format!(
                                    "k = {k}\n\
                                    let grid = {gcode}?;\n\
                                    let ray = {};\n\
                                    scaled grid = {}?;\n\
                                    scaled ray = {};\n\
                                    original {want:?}\n\
                                    scaled {got:?}",
                                    ray_code(ray),
                                    sp.code(),
                                    ray_code(&r2)
                                )
                            });
                        }
                    }
                }
                Err(_) => self
                    .found
                    .add("build fails after exact 2^k scaling".into(), || {
                        format!("k = {k}\n{gcode}\n{}", sp.code())
                    }),
            }
        }
        let dir_ok = rays.iter().all(|r| {
            r.direction.to_array().iter().all(|&v| stays_normal(v, m))
                && [r.t_begin, r.t_end].iter().all(|&v| stays_normal(v, -m))
        });
        if !dir_ok {
            return;
        }
        for (ray, want) in rays.iter().zip(scalar) {
            let r2 = Ray::with_range(
                ray.origin,
                ray.direction * 2f64.powi(m),
                sk(ray.t_begin, -m),
                sk(ray.t_end, -m),
            );
            let (Ok(a), Ok(b)) = (want, g.walk_vec(&r2)) else {
                continue;
            };
            let back: Vec<Visit> = b
                .iter()
                .map(|v| Visit {
                    index: v.index,
                    t_enter: sk(v.t_enter, m),
                    t_exit: sk(v.t_exit, m),
                })
                .collect();
            // Times that the scaling would take below the normal range are not compared.
            let normal = |t: f64| t == 0.0 || (t.abs() > 1e-280 && sk(t, -m).abs() > 1e-280);
            let normal_times = a.iter().all(|v| normal(v.t_enter) && normal(v.t_exit));
            if !same_bits(a, &back) && normal_times {
                let kind = "scalar: not invariant under exact 2^m scaling of the direction";
                self.found.add(kind.into(), || {
                    format!(
                        "m = {m}\n\
                        let grid = {gcode}?;\n\
                        let ray = {};\n\
                        scaled ray = {};\n\
                        original {a:?}\n\
                        scaled (times rescaled) {back:?}",
                        ray_code(ray),
                        ray_code(&r2)
                    )
                });
            }
        }
    }

    /// Kernel `k`'s batch walk of `rays` against the scalar walks.
    fn kernel(
        &mut self,
        g: &SphericalGrid,
        cl: &common::Classifier,
        gcode: &str,
        rays: &[Ray],
        scalar: &[Result<Vec<Visit>, WalkError>],
        k: Kernel,
    ) {
        let listed: String = rays
            .iter()
            .map(|r| format!("    {},\n", ray_code(r)))
            .collect();
        let desc =
            format!("batch kernel {k:?}\nlet grid = {gcode}?;\nlet rays = vec![\n{listed}];");
        let mut csr = None;
        let csr = match self.timed(desc.clone(), &mut || {
            csr = Some(g.batch().kernel(k).threads(1).walk_csr(rays))
        }) {
            Err(p) => {
                let kind = format!("PANIC batch {k:?}: {}", p.lines().next().unwrap_or(""));
                self.found.add(kind, || format!("{desc}\n{p}"));
                return;
            }
            Ok(el) => {
                if el > Duration::from_millis(500) * (rays.len() as u32).max(1) {
                    self.found.add(format!("SLOW batch {k:?}"), || desc.clone());
                }
                csr.unwrap()
            }
        };
        let errs: BTreeMap<usize, WalkError> = csr.errors.iter().copied().collect();
        for (i, (ray, want)) in rays.iter().zip(scalar).enumerate() {
            let ex = |m: &str| {
                format!(
                    "kernel {k:?}, ray {i} of a batch of {} (rays before it may matter for \
                    packets)\n\
                    let grid = {gcode}?;\n\
                    let ray = {};\n\
                    {m}",
                    rays.len(),
                    ray_code(ray)
                )
            };
            let got: Result<&[Visit], WalkError> = match errs.get(&i) {
                Some(e) => Err(*e),
                None => Ok(csr.visits_of(i)),
            };
            match (want, got) {
                (Ok(w), Ok(gv)) => {
                    check_visits(g, ray, gv, &format!("{k:?}"), &mut self.found, &ex);
                    if k.is_double() {
                        self.double_kernel(k, w, gv, &ex);
                    } else {
                        self.single_kernel(g, cl, ray, k, w, gv, &ex);
                    }
                }
                (Err(a), Err(b)) if err_kind(a) != err_kind(&b) => {
                    let kind = format!("{k:?}: error {} vs scalar {}", err_kind(&b), err_kind(a));
                    self.found.add(kind, || ex(""));
                }
                (Err(_), Err(_)) => {}
                (Ok(w), Err(b)) => self.found.add(
                    format!("{k:?}: Err {} where scalar Ok", err_kind(&b)),
                    || ex(&format!("scalar {w:?}")),
                ),
                (Err(a), Ok(gv)) => self.found.add(
                    format!("{k:?}: Ok where scalar Err {}", err_kind(a)),
                    || ex(&format!("kernel {gv:?}")),
                ),
            }
        }
    }

    /// A double-precision kernel's walk `gv` against the scalar walk `w`: bit for bit.
    fn double_kernel(&mut self, k: Kernel, w: &[Visit], gv: &[Visit], ex: &dyn Fn(&str) -> String) {
        if same_bits(w, gv) {
            return;
        }
        let zero_sign_only = |a: f64, b: f64| a.to_bits() == b.to_bits() || a == b;
        let only_zero_sign = w.len() == gv.len()
            && w.iter().zip(gv).all(|(a, b)| {
                a.index == b.index
                    && zero_sign_only(a.t_enter, b.t_enter)
                    && zero_sign_only(a.t_exit, b.t_exit)
            });
        if only_zero_sign {
            let kind = format!("{k:?}: differs from scalar only in the sign of a zero time");
            self.found
                .add(kind, || ex(&format!("scalar {w:?}\nkernel {gv:?}")));
            return;
        }
        let diff_idx = w.iter().map(|x| x.index).ne(gv.iter().map(|x| x.index));
        let what = if diff_idx {
            "voxel sequence"
        } else {
            "times only"
        };
        self.found.add(
            format!("{k:?}: not bit-identical to scalar ({what})"),
            || {
                let j = w
                    .iter()
                    .zip(gv)
                    .position(|(a, b)| !same_bits(&[*a], &[*b]))
                    .unwrap_or(w.len().min(gv.len()));
                ex(&format!(
                    "lens {} vs {}; first difference at visit {j}: scalar {:?} kernel {:?}",
                    w.len(),
                    gv.len(),
                    w.get(j),
                    gv.get(j)
                ))
            },
        );
    }

    /// A single-precision kernel's walk `gv` against the scalar walk `w`: time in the grid
    /// within 1e-3 of `r_max / |d|` where both walks stay 1e-5 (of the radius, or radians)
    /// away from every boundary, and the line from tangency, the centre and fan axes.
    #[allow(clippy::too_many_arguments)]
    fn single_kernel(
        &mut self,
        g: &SphericalGrid,
        cl: &common::Classifier,
        ray: &Ray,
        k: Kernel,
        w: &[Visit],
        gv: &[Visit],
        ex: &dyn Fn(&str) -> String,
    ) {
        let tw: f64 = w.iter().map(|x| x.t_exit - x.t_enter).sum();
        let tg: f64 = gv.iter().map(|x| x.t_exit - x.t_enter).sum();
        let ts = g.r_max() / slen(ray.direction);
        let rel = (tw - tg).abs() / ts;
        if rel.is_finite() && rel > self.f32_worst.0 {
            self.f32_worst = (rel, ex(&format!("scalar {w:?}\nkernel {gv:?}")));
        }
        let line = common::line_dd(ray, g.center());
        let r = g.r_max();
        // The documented exceptions of the f32 bound (`crate::packet`) are left out:
        // visits of either walk near a boundary, and lines near tangent to a shell or near
        // the centre or a fan's axis.
        let midpoint_clear = |x: &Visit| {
            let p = line.at_rel(0.5 * (x.t_enter + x.t_exit));
            clear_of_boundaries(cl, p, r, 1e-5)
        };
        let clear = w.iter().chain(gv).all(midpoint_clear)
            && line.h() > 1e-5 * r
            && axis_distance(g, ray) > 1e-5 * r
            && g.radial_edges()
                .iter()
                .all(|&e| (e - line.h()).abs() > 1e-5 * r);
        if (rel.is_nan() || rel > 1e-3) && clear {
            let kind = format!("{k:?}: time in grid differs from scalar by > 1e-3 r/|d|");
            self.found.add(kind, || {
                ex(&format!("rel {rel:e}\nscalar {w:?}\nkernel {gv:?}"))
            });
        }
        if w.len() != gv.len() {
            self.count(format!("{k:?} visit count differs"));
        }
    }

    /// The sampler form with kernel `k`: no panic, the same errors as the CSR form, and
    /// each ray's summed visit lengths bit for bit the CSR's.
    fn sampler(&mut self, g: &SphericalGrid, gcode: &str, rays: &[Ray], k: Kernel) {
        let csr = g.batch().kernel(k).threads(1).walk_csr(rays);
        let mut res = None;
        if let Err(p) = self.timed(format!("sample {k:?}\n{gcode}"), &mut || {
            res = Some(g.batch().kernel(k).threads(1).sample(
                rays,
                || vec![0.0f64; rays.len()],
                |acc, i, _v, t0, t1| acc[i] += t1 - t0,
            ));
        }) {
            let kind = format!("PANIC sample {k:?}: {}", p.lines().next().unwrap_or(""));
            self.found.add(kind, || format!("{gcode}\n{p}"));
            return;
        }
        let (accs, errs) = res.unwrap();
        if errs.len() != csr.errors.len() {
            self.found.add(
                format!("sample errors differ from walk_csr ({k:?})"),
                || gcode.into(),
            );
        }
        for (i, ray) in rays.iter().enumerate() {
            let a: f64 = accs.iter().map(|a| a[i]).sum();
            let mut b = 0.0;
            for v in csr.visits_of(i) {
                b += v.t_exit - v.t_enter;
            }
            if a.to_bits() != b.to_bits() && !(a.is_nan() && b.is_nan()) {
                self.found
                    .add(format!("sample sums differ from walk_csr ({k:?})"), || {
                        format!("{gcode}\nray {}: {a:e} vs {b:e}", ray_code(ray))
                    });
            }
        }
    }

    /// The per-ray callback form with kernel `k` against the CSR form.
    fn callback(&mut self, g: &SphericalGrid, gcode: &str, rays: &[Ray], k: Kernel) {
        let csr = g.batch().kernel(k).threads(1).walk_csr(rays);
        type Got = Vec<Option<Result<Vec<Visit>, WalkError>>>;
        let got: Mutex<Got> = Mutex::new(vec![None; rays.len()]);
        let _ = self.timed(format!("for_each_ray {k:?}\n{gcode}"), &mut || {
            g.batch().kernel(k).threads(1).for_each_ray(rays, |i, r| {
                got.lock().unwrap()[i] = Some(r.map(|v| v.to_vec()));
            })
        });
        let got = got.into_inner().unwrap();
        for (i, ray) in rays.iter().enumerate() {
            let err = csr.errors.iter().find(|e| e.0 == i).map(|e| e.1);
            let same = match (&got[i], err) {
                (Some(Err(e)), Some(b)) => err_kind(e) == err_kind(&b),
                (Some(Ok(v)), None) => same_bits(v, csr.visits_of(i)),
                _ => false,
            };
            if !same {
                self.found.add(
                    format!("for_each_ray differs from walk_csr ({k:?})"),
                    || {
                        format!(
                            "{gcode}\nray {}\nfor_each {:?}\ncsr {err:?} {:?}",
                            ray_code(ray),
                            got[i],
                            csr.visits_of(i)
                        )
                    },
                );
            }
        }
    }

    /// The seed-compatible function on random, partly invalid arguments: no panic.
    fn seed_function(&mut self) {
        for _ in 0..2000 {
            let rng = &mut self.rng;
            let o = rng.direction() * rng.pick(&[13.0, 1e300, 0.0, 5.0]);
            let d = rng.direction() * rng.pick(&[1.0, 1e-300, 0.0]);
            let nr = rng.pick(&[0usize, 1, 4, 64]);
            let np = rng.pick(&[0usize, 1, 4, 64]);
            let na = rng.pick(&[0usize, 1, 4]);
            let max_bound = [
                rng.pick(&[10.0, 0.0, -1.0, f64::NAN]),
                rng.pick(&[TAU, PI, 7.0]),
                TAU,
            ];
            let min_bound = [rng.pick(&[0.0, 5.0, 10.0]), rng.pick(&[0.0, -1.0]), 0.0];
            let c = [0.0, rng.pick(&[0.0, 1e300]), 0.0];
            let tb = rng.pick(&[0.0, 30.0, f64::NAN]);
            let te = rng.pick(&[30.0, 0.0, f64::INFINITY]);
            let desc = format!(
                "walk_spherical_volume({:?}, {:?}, {min_bound:?}, {max_bound:?}, {nr}, {np}, \
                {na}, {c:?}, {tb:?}, {te:?})",
                o.to_array(),
                d.to_array()
            );
            if let Err(p) = self.timed(desc.clone(), &mut || {
                let _ = walk_spherical_volume(
                    o.to_array(),
                    d.to_array(),
                    min_bound,
                    max_bound,
                    nr,
                    np,
                    na,
                    c,
                    tb,
                    te,
                );
            }) {
                let kind = format!(
                    "PANIC walk_spherical_volume: {}",
                    p.lines().next().unwrap_or("")
                );
                self.found.add(kind, || format!("{desc}\n{p}"));
            }
        }
    }
}

/// `s` cut to at most `n` bytes.
fn truncate(s: &str, n: usize) -> String {
    if s.len() <= n {
        return s.to_string();
    }
    let mut e = n;
    while !s.is_char_boundary(e) {
        e -= 1;
    }
    format!("{}\n...[truncated]", &s[..e])
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seed: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1);
    let seconds: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(60.0);
    let epoch = Instant::now();
    std::panic::set_hook(Box::new(|info| {
        let bt = std::backtrace::Backtrace::force_capture();
        *PANIC_INFO.lock().unwrap() = Some(format!("{info}\n{bt}"));
    }));
    // The watchdog: a call that runs over two seconds is a hang.
    std::thread::spawn(move || {
        loop {
            std::thread::sleep(Duration::from_millis(100));
            let start = START_MS.load(Ordering::SeqCst);
            if start != 0 && now_ms(epoch) - start > 2000 {
                let cur = CURRENT.lock().map(|c| c.clone()).unwrap_or_default();
                println!("=== HANG (> 2 s) ===\n{cur}");
                std::process::exit(3);
            }
        }
    });
    let mut run = Run {
        epoch,
        rng: Rng(seed.wrapping_mul(0x2545F4914F6CDD1D) ^ 0xdead_beef),
        found: Findings::default(),
        stats: BTreeMap::new(),
        grids: 0,
        rays: 0,
        visits: 0,
        f32_worst: (0.0, String::new()),
    };
    while epoch.elapsed().as_secs_f64() < seconds {
        run.round();
    }
    run.seed_function();
    println!(
        "seed {seed}: {} grids, {} rays, {} scalar visits, {:.1} s",
        run.grids,
        run.rays,
        run.visits,
        epoch.elapsed().as_secs_f64()
    );
    for (k, v) in &run.stats {
        println!("  stat {k}: {v}");
    }
    println!(
        "  f32 worst time-in-grid diff / (r/|d|): {:e}",
        run.f32_worst.0
    );
    if std::env::var("SHOW_F32").is_ok() {
        println!("{}", run.f32_worst.1);
    }
    let mut unexpected = 0;
    for (kind, (n, ex)) in &run.found.map {
        let tag = if expected(kind) {
            "expected"
        } else {
            "UNEXPECTED"
        };
        println!("\n### [{n}x, {tag}] {kind}\n{}", truncate(ex, 20000));
        unexpected += usize::from(!expected(kind));
    }
    println!("\n{unexpected} unexpected kinds of finding");
    if unexpected > 0 {
        std::process::exit(1);
    }
}
