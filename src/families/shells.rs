//! Radial shells: spheres `|p - c| = r_k`.
//!
//! Along a ray the radius decreases until the closest approach and increases after it, so
//! the shell index walks inward to the innermost shell the ray reaches, then outward. With
//! impact distance `h`, shell `r > h` is crossed at `s_closest -/+ sqrt((r - h)(r + h)) / |d|`
//! (the factored form keeps full relative accuracy for nearly tangent rays). A shell with
//! `r <= h` is never crossed: a tangent touch is not a crossing.

use super::{Family, LaneFamily, LocalRay};
use crate::grid::edges::search;
use crate::packet::lanes::{Lanes, MAX_LANES, lanes_of};

/// Radial edges in grid-local units.
#[derive(Clone, Debug)]
pub(crate) struct ShellAxis {
    /// `r_0 < r_1 < ... < r_N`, scaled.
    pub radii: Vec<f64>,
}

impl ShellAxis {
    /// Number of shells `N`.
    pub fn bins(&self) -> i32 {
        self.radii.len() as i32 - 1
    }

    /// Outer radius `r_N`.
    pub fn outer(&self) -> f64 {
        self.radii[self.radii.len() - 1]
    }

    /// Shell of radius `r`: `-1` in the hollow core, `N` at or outside the outer sphere.
    pub fn bin(&self, r: f64) -> i32 {
        search(&self.radii, r)
    }

    /// Local times at which the ray enters and leaves the outer sphere, or `None` if it
    /// misses (or only touches) it.
    pub fn span(&self, ray: &LocalRay) -> Option<(f64, f64)> {
        let r = self.outer();
        if ray.h >= r {
            return None;
        }
        let half = ((r - ray.h) * (r + ray.h)).sqrt() * ray.inv_len;
        Some((ray.s_closest - half, ray.s_closest + half))
    }
}

/// The shell family's state along one ray.
#[derive(Clone, Debug)]
pub(crate) struct Shells<'g> {
    pub(crate) radii: &'g [f64],
    pub(crate) h: f64,
    pub(crate) inv_len: f64,
    pub(crate) s_closest: f64,
    pub(crate) n: i32,
    /// Innermost shell the ray reaches (the bin of `h`; `-1` for the core).
    pub(crate) innermost: i32,
    pub(crate) idx: i32,
    pub(crate) outbound: bool,
    pub(crate) next: f64,
}

impl<'g> Shells<'g> {
    /// State at local time `s0` (a point inside or on the outer sphere). The state may lag
    /// by one crossing within rounding of `s0`; the walker advances it.
    pub fn new(axis: &'g ShellAxis, ray: &LocalRay, s0: f64) -> Self {
        let innermost = axis.bin(ray.h);
        let mut idx = axis.bin(ray.at(s0).length()).max(innermost);
        let outbound = s0 >= ray.s_closest || idx == innermost;
        if outbound && idx == axis.bins() {
            // Rounding put a point before the exit outside; lag by one crossing instead.
            idx -= 1;
            idx = idx.max(innermost);
        }
        let mut sh = Shells {
            radii: &axis.radii,
            h: ray.h,
            inv_len: ray.inv_len,
            s_closest: ray.s_closest,
            n: axis.bins(),
            innermost,
            idx,
            outbound,
            next: f64::INFINITY,
        };
        sh.next = sh.crossing_after();
        sh
    }

    /// Half-chord to shell `k`: `sqrt(r_k^2 - h^2) / |d|`, for `r_k > h`.
    #[inline(always)]
    fn half_chord(&self, k: i32) -> f64 {
        let r = self.radii[k as usize];
        ((r - self.h) * (r + self.h)).sqrt() * self.inv_len
    }

    #[inline(always)]
    fn crossing_after(&self) -> f64 {
        if self.outbound {
            if self.idx < self.n {
                self.s_closest + self.half_chord(self.idx + 1)
            } else {
                f64::INFINITY
            }
        } else {
            self.s_closest - self.half_chord(self.idx)
        }
    }
}

impl Family for Shells<'_> {
    #[inline(always)]
    fn next(&self) -> f64 {
        self.next
    }

    #[inline(always)]
    fn advance(&mut self) {
        if self.outbound {
            self.idx += 1;
        } else {
            self.idx -= 1;
            if self.idx == self.innermost {
                self.outbound = true;
            }
        }
        self.next = self.crossing_after();
    }

    #[inline(always)]
    fn bin(&self) -> i32 {
        self.idx
    }

    #[inline(always)]
    fn bins(&self) -> i32 {
        self.n
    }
}

/// The shell family for the lanes of a packet, with the scalar family's arithmetic (so
/// double-precision lanes reproduce it bit for bit).
pub(crate) struct ShellLanes<'g, L> {
    radii: &'g [f64],
    n: i32,
    h: L,
    inv_len: L,
    s_closest: L,
    innermost: [i32; MAX_LANES],
    idx: [i32; MAX_LANES],
    outbound: u32,
    next: L,
}

impl<'g, L: Lanes> ShellLanes<'g, L> {
    /// Lanes from per-lane scalar states (`None`: an unused lane, never advanced).
    pub fn new(axis: &'g ShellAxis, lanes: &[Option<Shells<'g>>]) -> Self {
        let mut h = [0.0; MAX_LANES];
        let mut inv_len = [1.0; MAX_LANES];
        let mut s_c = [0.0; MAX_LANES];
        let mut next = [f64::INFINITY; MAX_LANES];
        let mut innermost = [0; MAX_LANES];
        let mut idx = [axis.bins(); MAX_LANES];
        let mut outbound = 0;
        for (i, sh) in lanes.iter().enumerate() {
            if let Some(sh) = sh {
                h[i] = sh.h;
                inv_len[i] = sh.inv_len;
                s_c[i] = sh.s_closest;
                next[i] = sh.next;
                innermost[i] = sh.innermost;
                idx[i] = sh.idx;
                outbound |= (sh.outbound as u32) << i;
            }
        }
        ShellLanes {
            radii: &axis.radii,
            n: axis.bins(),
            h: L::load(&h),
            inv_len: L::load(&inv_len),
            s_closest: L::load(&s_c),
            innermost,
            idx,
            outbound,
            next: L::load(&next),
        }
    }
}

impl<L: Lanes> LaneFamily<L> for ShellLanes<'_, L> {
    #[inline(always)]
    fn next(&self) -> L {
        self.next
    }

    #[inline(always)]
    fn advance(&mut self, lanes: u32) {
        let mut r = [0.0; MAX_LANES];
        let mut gone = 0u32;
        for i in lanes_of(lanes) {
            let bit = 1 << i;
            if self.outbound & bit != 0 {
                self.idx[i] += 1;
            } else {
                self.idx[i] -= 1;
                if self.idx[i] == self.innermost[i] {
                    self.outbound |= bit;
                }
            }
            let k = if self.outbound & bit != 0 {
                if self.idx[i] >= self.n {
                    gone |= bit;
                    self.n
                } else {
                    self.idx[i] + 1
                }
            } else {
                self.idx[i]
            };
            r[i] = self.radii[k as usize];
        }
        let r = L::load(&r);
        let half = ((r - self.h) * (r + self.h)).sqrt() * self.inv_len;
        let out = L::mask(self.outbound);
        let crossing = L::select(out, self.s_closest + half, self.s_closest - half);
        let crossing = L::select(L::mask(gone), L::splat(f64::INFINITY), crossing);
        self.next = L::select(L::mask(lanes), crossing, self.next);
    }

    #[inline(always)]
    fn bin(&self, i: usize) -> i32 {
        self.idx[i]
    }

    #[inline(always)]
    fn bins(&self) -> i32 {
        self.n
    }
}
