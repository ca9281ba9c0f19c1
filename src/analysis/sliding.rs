//! The sliding (stick) region Sigma_s of the forced system on the switching
//! surface y = v0, in the (x, t) plane over one forcing period (section 5.1,
//! eq. 41, 45, 46; Fig. 10, 11).
//!
//! With q = f cos(w t) the region is L2(x) < q < L1(x), where
//! L1(x) = c v0 + x (1 - 1/r) + mu_s fn(x) (eq. 45) and
//! L2(x) = c v0 + x (1 - 1/r) - mu_s fn(x) (eq. 46). Its topology on the
//! cylinder (x, t mod T) can only change when the extremes q = +-f of the
//! forcing pass a local extremum of L1 or L2, i.e. at f = |L1(x_c)| or
//! |L2(x_c)| with L1'(x_c) = 0 or L2'(x_c) = 0 (Morse theory on
//! f cos(w t) - L(x)): [`sliding_critical_amplitudes`] gives those values in
//! closed form, [`sliding_region_transitions`] finds them independently from
//! the grid topology of [`sliding_region_topology`].

use std::collections::VecDeque;

use serde::Serialize;

use super::AnalysisError;
use super::equilibria::{balance, balance_slope};
use super::roots::{brent, scan_roots};
use crate::model::{Params, break_away_margin, forcing, normal_force, static_force};

/// Whether (x, t) on y = v0 is in the sliding region Sigma_s (eq. 41):
/// |f cos(w t) - c v0 - x (1 - 1/r)| < mu_s fn(x).
pub fn in_sliding_region(p: &Params, x: f64, t: f64) -> bool {
    break_away_margin(p, x, forcing(p, t)) < 0.0
}

/// The roots in x, within `x_range`, of the boundaries L1 (eq. 45,
/// F = mu_s fn) and L2 (eq. 46, F = -mu_s fn) at time t, each ascending.
pub fn sliding_boundaries(p: &Params, t: f64, x_range: (f64, f64)) -> (Vec<f64>, Vec<f64>) {
    let q = forcing(p, t);
    let l1 = |x: f64| static_force(p, x, q) - p.mu_s * normal_force(p, x);
    let l2 = |x: f64| static_force(p, x, q) + p.mu_s * normal_force(p, x);
    let n = (((x_range.1 - x_range.0) / 1e-3).ceil() as usize).clamp(100, 1_000_000);
    (
        scan_roots(&l1, x_range.0, x_range.1, n, 1e-14),
        scan_roots(&l2, x_range.0, x_range.1, n, 1e-14),
    )
}

/// Sigma_s sampled on `nx` x-nodes over `x_range` (ends included) and `nt`
/// t-nodes t_j = j T / nt over one forcing period: `mask[j * nx + i]` (x
/// fastest), for drawing; the topology reads its own grid.
pub fn sliding_region_mask(p: &Params, x_range: (f64, f64), nx: usize, nt: usize) -> Vec<bool> {
    let period = p.forcing_period().unwrap_or(f64::NAN);
    let dx = (x_range.1 - x_range.0) / (nx.max(2) - 1) as f64;
    (0..nt)
        .flat_map(|j| {
            let t = period * j as f64 / nt as f64;
            (0..nx).map(move |i| in_sliding_region(p, x_range.0 + dx * i as f64, t))
        })
        .collect()
}

/// The (x, t) grid the topology is read on: `nx` nodes over
/// [`x_min`, `x_max`], `nt` nodes over one period [0, T), periodic in t.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SlidingGrid {
    /// Nodes in x.
    pub nx: usize,
    /// Nodes in t over one period.
    pub nt: usize,
    /// Left end of the x range.
    pub x_min: f64,
    /// Right end of the x range.
    pub x_max: f64,
}

impl Default for SlidingGrid {
    /// 1200 x 720 nodes over x in [-3, 3]: wide enough for the region up to
    /// f of about 1.5 at the paper's parameters, fine enough for Fig. 10.
    fn default() -> Self {
        SlidingGrid {
            nx: 1200,
            nt: 720,
            x_min: -3.0,
            x_max: 3.0,
        }
    }
}

/// The shape of Sigma_s over one period, read on a grid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SlidingRegionReport {
    /// The forcing amplitude it was computed for.
    pub f: f64,
    /// Connected parts of Sigma_s (4-neighbour, t periodic).
    pub components: usize,
    /// Parts that wind once round the t direction (strips, ribbons).
    pub strips: usize,
    /// Crossing ovals enclosed by Sigma_s: bounded parts of the complement
    /// (8-neighbour) that neither reach the x ends nor wind round t.
    pub holes: usize,
    /// Parts of the complement between strips that wind round t (crossing
    /// bands separating strips).
    pub crossing_bands: usize,
    /// Smallest x in Sigma_s over the period (refined on the grid's t nodes).
    pub x_min: f64,
    /// Largest x in Sigma_s over the period.
    pub x_max: f64,
    /// Share of the grid inside Sigma_s.
    pub area_fraction: f64,
    /// Whether Sigma_s reaches the ends of the x range (widen it if so).
    pub touches_x_boundary: bool,
    /// Grid spacing in x.
    pub dx: f64,
    /// Grid spacing in t.
    pub dt: f64,
}

struct Part {
    touches_x_boundary: bool,
    wraps: bool,
}

/// Connected parts of the cells equal to `value` on an nx x nt grid,
/// periodic in t (index j), with a winding test: each cell carries how many
/// times the search wrapped round t to reach it; meeting a cell again with
/// another count means the part winds round the cylinder.
fn parts(mask: &[bool], nx: usize, nt: usize, value: bool, diagonal: bool) -> Vec<Part> {
    let mut lift: Vec<Option<i32>> = vec![None; nx * nt];
    let mut out = Vec::new();
    let mut steps: Vec<(i64, i64)> = vec![(1, 0), (-1, 0), (0, 1), (0, -1)];
    if diagonal {
        steps.extend([(1, 1), (1, -1), (-1, 1), (-1, -1)]);
    }
    let mut queue = VecDeque::new();
    for start in 0..nx * nt {
        if mask[start] != value || lift[start].is_some() {
            continue;
        }
        let mut part = Part {
            touches_x_boundary: false,
            wraps: false,
        };
        lift[start] = Some(0);
        queue.push_back(start);
        while let Some(c) = queue.pop_front() {
            let (i, j) = ((c / nt) as i64, (c % nt) as i64);
            let k = lift[c].unwrap_or(0);
            if i == 0 || i == nx as i64 - 1 {
                part.touches_x_boundary = true;
            }
            for &(di, dj) in &steps {
                let ni = i + di;
                if ni < 0 || ni >= nx as i64 {
                    continue;
                }
                let mut nj = j + dj;
                let mut nk = k;
                if nj < 0 {
                    nj += nt as i64;
                    nk -= 1;
                } else if nj >= nt as i64 {
                    nj -= nt as i64;
                    nk += 1;
                }
                let n = ni as usize * nt + nj as usize;
                if mask[n] != value {
                    continue;
                }
                match lift[n] {
                    None => {
                        lift[n] = Some(nk);
                        queue.push_back(n);
                    }
                    Some(seen) if seen != nk => part.wraps = true,
                    Some(_) => {}
                }
            }
        }
        out.push(part);
    }
    out
}

/// The topology of Sigma_s over one period T = 2 pi / w on an
/// `nx` x `nt` grid over `x_range` (t periodic): its connected parts, the
/// crossing ovals it encloses and its x extent.
pub fn sliding_region_topology(
    p: &Params,
    nx: usize,
    nt: usize,
    x_range: (f64, f64),
) -> Result<SlidingRegionReport, AnalysisError> {
    if nx < 3
        || nt < 3
        || !(x_range.0 < x_range.1)
        || !x_range.0.is_finite()
        || !x_range.1.is_finite()
    {
        return Err(AnalysisError::BadGrid {
            what: "sliding-region grid",
            detail: format!(
                "need nx, nt >= 3 and a finite x range lo < hi, got nx = {nx}, nt = {nt}, x in [{}, {}]",
                x_range.0, x_range.1
            ),
        });
    }
    let period = p.forcing_period().ok_or(AnalysisError::BadParameter {
        name: "w",
        value: p.w,
        allowed: "w > 0 (the region is drawn over one forcing period)",
    })?;
    super::check_params(p)?;
    let dx = (x_range.1 - x_range.0) / (nx - 1) as f64;
    let dt = period / nt as f64;
    let xs: Vec<f64> = (0..nx).map(|i| x_range.0 + dx * i as f64).collect();
    let qs: Vec<f64> = (0..nt).map(|j| forcing(p, dt * j as f64)).collect();
    let mut mask = vec![false; nx * nt];
    for (i, &x) in xs.iter().enumerate() {
        for (j, &q) in qs.iter().enumerate() {
            mask[i * nt + j] = break_away_margin(p, x, q) < 0.0;
        }
    }
    let inside = parts(&mask, nx, nt, true, false);
    let outside = parts(&mask, nx, nt, false, true);
    let count = mask.iter().filter(|&&m| m).count();

    // x extent, refined by Brent along x at the extreme t nodes.
    let (mut x_min, mut x_max) = (f64::NAN, f64::NAN);
    let mut touches = false;
    for j in 0..nt {
        let q = qs[j];
        let g = |x: f64| break_away_margin(p, x, q);
        if let Some(i) = (0..nx).find(|&i| mask[i * nt + j]) {
            let x = if i == 0 {
                touches = true;
                xs[0]
            } else {
                brent(&g, xs[i - 1], xs[i], 1e-14).unwrap_or(xs[i])
            };
            if !(x >= x_min) {
                x_min = x;
            }
        }
        if let Some(i) = (0..nx).rev().find(|&i| mask[i * nt + j]) {
            let x = if i == nx - 1 {
                touches = true;
                xs[nx - 1]
            } else {
                brent(&g, xs[i], xs[i + 1], 1e-14).unwrap_or(xs[i])
            };
            if !(x <= x_max) {
                x_max = x;
            }
        }
    }
    Ok(SlidingRegionReport {
        f: p.f,
        components: inside.len(),
        strips: inside.iter().filter(|c| c.wraps).count(),
        holes: outside
            .iter()
            .filter(|c| !c.touches_x_boundary && !c.wraps)
            .count(),
        crossing_bands: outside
            .iter()
            .filter(|c| !c.touches_x_boundary && c.wraps)
            .count(),
        x_min,
        x_max,
        area_fraction: count as f64 / mask.len() as f64,
        touches_x_boundary: touches,
        dx,
        dt,
    })
}

/// A change of the grid topology of Sigma_s between two close amplitudes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SlidingTransition {
    /// Midpoint of the final bracket: where the change happens.
    pub f: f64,
    /// The topology just below.
    pub below: SlidingRegionReport,
    /// The topology just above.
    pub above: SlidingRegionReport,
}

/// The `sliding-region --format json` report: the topology of Sigma_s
/// over one period on `grid` ([`sliding_region_topology`]) and, with
/// `transitions_to` = F, the amplitudes f in (0, F] where its shape changes
/// (`transitions`: f and the parts and ovals just below and above).
pub fn sliding_region_json(
    p: &Params,
    grid: &SlidingGrid,
    transitions_to: Option<f64>,
) -> Result<serde_json::Value, AnalysisError> {
    let report = sliding_region_topology(p, grid.nx, grid.nt, (grid.x_min, grid.x_max))?;
    let mut out = serde_json::to_value(report).expect("a report serialises");
    if let Some(f_hi) = transitions_to {
        let unforced = Params { f: 0.0, ..*p };
        let tr = sliding_region_transitions(&unforced, 0.0, f_hi, 0.01, 1e-5, grid)?;
        let rows = tr
            .iter()
            .map(|t| {
                serde_json::json!({
                    "f": t.f,
                    "components_below": t.below.components, "components_above": t.above.components,
                    "holes_below": t.below.holes, "holes_above": t.above.holes,
                })
            })
            .collect();
        out["transitions"] = serde_json::Value::Array(rows);
    }
    Ok(out)
}

fn shape(r: &SlidingRegionReport) -> (usize, usize, usize) {
    (r.components, r.holes, r.strips)
}

/// The amplitudes f in [`f_lo`, `f_hi`] where the number of parts, strips or
/// enclosed ovals of Sigma_s changes, on `grid`: a scan in steps of `f_step`,
/// then bisection of each change to `f_tol`. Grid features one cell wide can
/// make extra flickers very close to a real change; compare with
/// [`sliding_critical_amplitudes`].
pub fn sliding_region_transitions(
    p: &Params,
    f_lo: f64,
    f_hi: f64,
    f_step: f64,
    f_tol: f64,
    grid: &SlidingGrid,
) -> Result<Vec<SlidingTransition>, AnalysisError> {
    if !(f_lo < f_hi) || !(f_step > 0.0) || !(f_tol > 0.0) || !f_lo.is_finite() || !f_hi.is_finite()
    {
        return Err(AnalysisError::BadGrid {
            what: "amplitude range",
            detail: format!(
                "need f_lo < f_hi and f_step, f_tol > 0, got [{f_lo}, {f_hi}] step {f_step} tol {f_tol}"
            ),
        });
    }
    let topo = |f: f64| {
        sliding_region_topology(
            &Params { f, ..*p },
            grid.nx,
            grid.nt,
            (grid.x_min, grid.x_max),
        )
    };
    let n = ((f_hi - f_lo) / f_step).ceil() as usize;
    let mut out = Vec::new();
    let mut fa = f_lo;
    let mut ra = topo(fa)?;
    for k in 1..=n {
        let fb = (f_lo + f_step * k as f64).min(f_hi);
        let rb = topo(fb)?;
        if shape(&ra) != shape(&rb) {
            let (mut a, mut b) = (fa, fb);
            let (mut ta, mut tb) = (ra, rb);
            while b - a > f_tol {
                let m = 0.5 * (a + b);
                let tm = topo(m)?;
                if shape(&tm) == shape(&ta) {
                    a = m;
                    ta = tm;
                } else {
                    b = m;
                    tb = tm;
                }
            }
            out.push(SlidingTransition {
                f: 0.5 * (a + b),
                below: ta,
                above: tb,
            });
        }
        fa = fb;
        ra = rb;
    }
    Ok(out)
}

/// An amplitude at which Sigma_s can change topology: the extreme q = +-f of
/// the forcing meets a local extremum of a boundary curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CriticalAmplitude {
    /// The amplitude f = |L(x_c)|.
    pub f: f64,
    /// Where the extremum lies.
    pub x: f64,
    /// `l1` (eq. 45) or `l2` (eq. 46).
    pub boundary: &'static str,
    /// `max` or `min`: the kind of extremum of the boundary q = L(x).
    pub extremum: &'static str,
}

/// The closed-form amplitudes where Sigma_s can change shape: f = |L(x_c)|
/// for each local extremum x_c in `x_range` of L1(x) = c v0 + x (1 - 1/r) +
/// mu_s fn and L2(x) = c v0 + x (1 - 1/r) - mu_s fn; ascending in f.
pub fn sliding_critical_amplitudes(p: &Params, x_range: (f64, f64)) -> Vec<CriticalAmplitude> {
    let mut out = Vec::new();
    for (boundary, mu) in [("l1", -p.mu_s), ("l2", p.mu_s)] {
        let slope = |x: f64| balance_slope(p, mu, x);
        let n = (((x_range.1 - x_range.0) / 1e-3).ceil() as usize).clamp(100, 1_000_000);
        for x in scan_roots(&slope, x_range.0, x_range.1, n, 1e-15) {
            let value = p.c * p.v0 + balance(p, mu, x);
            let curv = balance_slope(p, mu, x + 1e-6) - balance_slope(p, mu, x - 1e-6);
            out.push(CriticalAmplitude {
                f: value.abs(),
                x,
                boundary,
                extremum: if curv < 0.0 { "max" } else { "min" },
            });
        }
    }
    out.sort_by(|a, b| a.f.total_cmp(&b.f));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundaries_bracket_the_sliding_strips_at_f_0() {
        let p = Params::fig12(0.0);
        let (l1, l2) = sliding_boundaries(&p, 0.0, (-3.0, 3.0));
        assert_eq!(l1.len(), 3, "{l1:?}");
        assert_eq!(l2.len(), 3, "{l2:?}");
        let mut all: Vec<f64> = l1.iter().chain(&l2).copied().collect();
        all.sort_by(|a, b| a.total_cmp(b));
        // Inside each strip between consecutive boundary roots.
        assert!(in_sliding_region(&p, 0.5 * (all[0] + all[1]), 0.0));
        assert!(!in_sliding_region(&p, 0.5 * (all[1] + all[2]), 0.0));
    }
}
