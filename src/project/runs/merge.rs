//! The merge of a packet's runs in lanes: each lane merges its own line's three runs
//! (the earliest next event of the three, every family whose next event is at that time
//! crossing with it), so the lanes are independent chains; the integrator's state is in
//! lanes too.

use super::line::{Bins, Runs, Start};
use super::view::Family;
use crate::project::integrate::LaneIntegrator;
use crate::simd::{Lanes, MAX_LANES};

/// The lanes of `starts` (one per lane; lanes past its length idle).
#[inline(always)]
fn lanes_of<L: Lanes>(starts: &[Start], f: impl Fn(&Start) -> f64, idle: f64) -> L {
    let mut a = [idle; MAX_LANES];
    for (x, s) in a.iter_mut().zip(starts) {
        *x = f(s);
    }
    L::load(&a)
}

/// Merges the lines of `starts` (at most `L::WIDTH`, their runs in `runs`), integrating
/// each visit of at least `tol` (shorter ones join the next visit, as the walkers join
/// crossings within their event tolerance); returns each lane's pixel and, where
/// `MIRROR`, the pixel of the line's mirror image through the centre (every family's
/// [`Family::mirror`] set; the integrator never stops): the same visits, backwards, in the
/// mirror images of their voxels.
#[inline(always)]
pub(super) fn merge<L: Lanes, S: LaneIntegrator, const MIRROR: bool>(
    integrator: &S,
    runs: &Runs<L::Scalar>,
    families: &[Family; 3],
    starts: &[Start],
    tol: f64,
) -> ([f64; MAX_LANES], [f64; MAX_LANES]) {
    // Lanes past the lines idle at every run's first sentinel (`Start::IDLE`).
    let tables = [&runs.shells, &runs.polar, &runs.azimuthal];
    let mut at: [L; 3] = std::array::from_fn(|k| lanes_of(starts, |s| s.at[k] as f64, 0.0));
    let bin0: [L; 3] = std::array::from_fn(|k| lanes_of(starts, |s| s.bin[k], -1.0));
    let mut cur: [L; 3] = std::array::from_fn(|k| families[k].contribution(bin0[k], true));
    let mut cur_m: [L; 3] = std::array::from_fn(|k| {
        if MIRROR {
            families[k].mirrored_contribution(bin0[k])
        } else {
            cur[k]
        }
    });
    let bins: [[L; 5]; 3] = std::array::from_fn(|k| {
        let b = |f: fn(&Bins) -> f64| lanes_of(starts, |s| f(&s.bins[k]), f(&Start::IDLE.bins[k]));
        [
            b(|b| b.mid),
            b(|b| b.c1),
            b(|b| b.d1),
            b(|b| b.c2),
            b(|b| b.d2),
        ]
    });
    let mut t0: L = lanes_of(starts, |s| s.t, 0.0);
    let mut state = integrator.lanes_start::<L>();
    let mut state_m = integrator.lanes_start::<L>();
    let stops = integrator.stops();
    let (zero, one, inf, tol) = (
        L::splat(0.0),
        L::splat(1.0),
        L::splat(f64::INFINITY),
        L::splat(tol),
    );
    let mut stopped = L::mask(0);
    let mut next_of: [L; 3] = std::array::from_fn(|k| L::gather(&tables[k].t, at[k]));
    // Families no line of the packet crosses (a fan whose axis the view is parallel to,
    // an axis of one bin) are left out of the steps.
    let crossed: [bool; 3] = std::array::from_fn(|k| L::any(next_of[k].lt(inf)));
    loop {
        let next = next_of[0].min(next_of[1]).min(next_of[2]);
        let live = next.lt(inf) & !stopped;
        if !L::any(live) {
            break;
        }
        let offset = cur[0] + cur[1] + cur[2];
        let inside = zero.le(offset);
        let dl = next - t0;
        let keep = live & inside & tol.le(dl);
        integrator.lanes_visit(&mut state, offset, dl, keep);
        if MIRROR {
            let offset_m = cur_m[0] + cur_m[1] + cur_m[2];
            integrator.lanes_visit_back(&mut state_m, offset_m, dl, keep);
        }
        if stops {
            stopped = stopped | (keep & integrator.lanes_done(&state));
        }
        t0 = L::select(!inside | keep, t0.max(next), t0);
        for k in 0..3 {
            if !crossed[k] {
                continue;
            }
            let crosses = next_of[k].eq(next) & live;
            let [mid, c1, d1, c2, d2] = bins[k];
            let bin = match k {
                // Shells: inbound (down by one) then outbound (up by one).
                0 => L::select(at[k].lt(mid), c1 - at[k], c2 + at[k]),
                // The azimuthal fan: one sweep.
                2 => d1.mul_add(at[k], c1),
                _ => L::select(at[k].lt(mid), d1.mul_add(at[k], c1), d2.mul_add(at[k], c2)),
            };
            // Shells' bins never wrap (only a fan's gaps run over turns).
            cur[k] = L::select(crosses, families[k].contribution(bin, k != 0), cur[k]);
            if MIRROR {
                let image = families[k].mirrored_contribution(bin);
                cur_m[k] = L::select(crosses, image, cur_m[k]);
            }
            next_of[k] = L::gather_where(&tables[k].t, at[k] + one, crosses, next_of[k]);
            at[k] = L::select(crosses, at[k] + one, at[k]);
        }
    }
    let mut out = ([0.0; MAX_LANES], [0.0; MAX_LANES]);
    for lane in 0..starts.len() {
        out.0[lane] = integrator.finish(&integrator.lane_state(&state, lane));
        if MIRROR {
            out.1[lane] = integrator.finish(&integrator.lane_state(&state_m, lane));
        }
    }
    out
}
