//! Hamiltonian energies and the closed-form stick-slip orbits of the
//! unforced, undamped system (section 4, eq. 14-32). Uses alpha, g1, mu_s,
//! mu_k and v0; c and f are taken as zero whatever `Params` says.
//!
//! Below the belt (y < v0) the motion is the Hamiltonian flow of eq. 14 with
//! H = y^2/2 + x^2/2 - r - mu_k (g1 - alpha) x - mu_k alpha ln(x + r)
//! (eq. 15). Shifted by h0 = H(x0, 0) (eq. 17) it reads
//! H~ = y^2/2 + V(x).
//!
//! Stick-slip orbit Gamma_s (eq. 22): the mass sticks (y = v0, x growing)
//! until the spring beats static friction at x_r2, the upward root of
//! x (1 - 1/r) = mu_s fn (eq. 8 with mu_s), slips below the belt on
//! H~ = E_s = v0^2/2 + V(x_r2) (eq. 23), turns round, and meets y = v0 again
//! at the first x where V(x) = V(x_r2) that it reaches on its way back. That
//! is the smallest root of V(x) = V(x_r2) inside the connected x-interval of
//! {V <= E_s} that holds x_r2 (the paper's "smallest root"; other roots in a
//! well the orbit never visits do not count). Gamma'_s (eq. 30, 31) is the
//! same construction in the left well from x_l2, the left upward root of
//! eq. 8 with mu_s; it exists only if its slip part stays left of the saddle.
//! Each stick segment is checked to be a real stick: |x (1 - 1/r)| <= mu_s fn
//! on all of it.

use serde::Serialize;

use super::equilibria::{balance, quartic_roots};
use super::roots::{brent, scan_roots};
use super::{AnalysisError, check_params};
use crate::model::{Params, normal_force, restoring_force};

/// The Hamiltonian H(x, y) of eq. 15 (not shifted by h0).
pub fn hamiltonian(p: &Params, x: f64, y: f64) -> f64 {
    let a = p.alpha;
    let r = (x * x + a * a).sqrt();
    // ln(x + r) = ln(alpha) + asinh(x / alpha), without the cancellation of
    // x + r for large negative x.
    let ln_x_r = a.ln() + (x / a).asinh();
    0.5 * y * y + 0.5 * x * x - r - p.mu_k * (p.g1 - a) * x - p.mu_k * a * ln_x_r
}

/// The potential V(x) = H(x, 0) - h0 of section 4 (Fig. 4b-6b); errors when
/// there is no saddle to define h0.
pub fn potential(p: &Params, x: f64) -> Result<f64, AnalysisError> {
    let (x0, _, _) = three_equilibria(p, "potential V(x)")?;
    Ok(hamiltonian(p, x, 0.0) - hamiltonian(p, x0, 0.0))
}

/// E_k of eq. 24 (E'_k of eq. 32): the energy v0^2/2 + V(x) of the stick
/// stage at x.
pub fn stick_energy(p: &Params, x: f64) -> Result<f64, AnalysisError> {
    Ok(0.5 * p.v0 * p.v0 + potential(p, x)?)
}

/// Which potential well a stick-slip orbit's stick segment lies in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Well {
    /// Right of the saddle: Gamma_s (eq. 22).
    Right,
    /// Left of the saddle: Gamma'_s (eq. 30).
    Left,
}

/// A closed-form stick-slip orbit: slip on H~ = `energy` below the belt,
/// stick on y = v0 for x in [`x_start`, `x_end`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StickSlipOrbit {
    /// Right (Gamma_s) or left (Gamma'_s).
    pub well: Well,
    /// E_s (eq. 23) or E'_s (eq. 31).
    pub energy: f64,
    /// Where sticking begins: x_r1 or x_l1.
    pub x_start: f64,
    /// Where the mass breaks away: x_r2 or x_l2.
    pub x_end: f64,
    /// Leftmost x of the slip part (turning point, y = 0).
    pub x_slip_min: f64,
    /// Rightmost x of the slip part (turning point, y = 0).
    pub x_slip_max: f64,
    /// Whether the slip part goes round the saddle (both wells).
    pub encloses_saddle: bool,
}

/// Which pure-slip region applies for the belt speed (eq. 19, 27, 28).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PureSlipRegion {
    /// v0 >= v0*: H~ <= E_b (eq. 19), both homoclinic loops inside.
    ChiS1,
    /// v0** <= v0 < v0*: left loop H~ <= 0, right part H~ <= E_b (eq. 27).
    ChiS2,
    /// v0 < v0**: left part H~ <= E'_b, right part H~ <= E_b (eq. 28).
    ChiS3,
}

/// The energies, stick points and critical belt speeds of section 4.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Energies {
    /// The saddle (eq. 10).
    pub x0: f64,
    /// The left centre.
    pub x1: f64,
    /// The right centre.
    pub x2: f64,
    /// h0 = H(x0, 0) (eq. 17).
    pub h0: f64,
    /// E_b = v0^2/2 + V(x2) (eq. 20): the pure-slip level tangent to y = v0.
    pub e_b: f64,
    /// E'_b = v0^2/2 + V(x1) (eq. 29).
    pub e_b_prime: f64,
    /// v0* (eq. 25): the belt speed where E_b = 0.
    pub v0_star: f64,
    /// v0** (eq. 26): the belt speed where E'_b = 0.
    pub v0_star2: f64,
    /// Which pure-slip region applies at this v0.
    pub region: PureSlipRegion,
    /// x_r2: break-away point of Gamma_s, right upward root of eq. 8 with mu_s.
    pub x_r2: f64,
    /// x_r1: where Gamma_s's slip part returns to y = v0.
    pub x_r1: f64,
    /// E_s = v0^2/2 + V(x_r2) (eq. 23).
    pub e_s: f64,
    /// Whether the stick segment [x_r1, x_r2] of Gamma_s is a real stick.
    pub gamma_s_valid: bool,
    /// Whether Gamma_s goes round both wells.
    pub gamma_s_encloses_saddle: bool,
    /// x_l2: left upward root of eq. 8 with mu_s (None if mu_s is past the fold).
    pub x_l2: Option<f64>,
    /// x_l1: where Gamma'_s returns to y = v0 (None if Gamma'_s does not exist).
    pub x_l1: Option<f64>,
    /// E'_s = v0^2/2 + V(x_l2) (eq. 31), when Gamma'_s exists.
    pub e_s_prime: Option<f64>,
}

fn three_equilibria(p: &Params, what: &'static str) -> Result<(f64, f64, f64), AnalysisError> {
    check_params(p)?;
    let xs = quartic_roots(p, p.mu_k);
    if xs.len() != 3 {
        return Err(AnalysisError::NotThreeEquilibria {
            what,
            count: xs.len(),
        });
    }
    Ok((xs[1], xs[0], xs[2]))
}

/// The connected interval of {v <= level} that holds `x_in` (v(x_in) <= level).
fn component(v: &dyn Fn(f64) -> f64, level: f64, x_in: f64) -> Option<(f64, f64)> {
    let g = |x: f64| v(x) - level;
    let step = 1e-3;
    let mut ends = [0.0; 2];
    for (k, dir) in [-1.0, 1.0].into_iter().enumerate() {
        let mut a = x_in;
        let mut found = None;
        for i in 1..=200_000 {
            let b = x_in + dir * step * i as f64;
            if g(b) > 0.0 {
                found = brent(&g, a, b, 1e-15);
                break;
            }
            a = b;
        }
        ends[k] = found?;
    }
    Some((ends[0], ends[1]))
}

/// Builds the stick-slip orbit that breaks away at `x_break`, if it exists.
fn orbit_from(
    p: &Params,
    v: &dyn Fn(f64) -> f64,
    x0: f64,
    x_break: f64,
    well: Well,
) -> Option<(StickSlipOrbit, bool)> {
    let level = 0.5 * p.v0 * p.v0 + v(x_break);
    let (lo, hi) = component(v, level, x_break)?;
    let vb = v(x_break);
    let g = |x: f64| v(x) - vb;
    let n = (((x_break - lo) / 2e-4).ceil() as usize).clamp(200, 200_000);
    let x_start = *scan_roots(&g, lo, x_break, n, 1e-15).first()?;
    if !(x_start < x_break - 1e-12) {
        return None;
    }
    // A real stick: |F| = |x (1 - 1/r)| <= mu_s fn on the whole segment.
    let m = 400;
    let stick_ok = (0..=m).all(|i| {
        let x = x_start + (x_break - x_start) * i as f64 / m as f64;
        restoring_force(p, x).abs() <= p.mu_s * normal_force(p, x) * (1.0 + 1e-12) + 1e-14
    });
    let orbit = StickSlipOrbit {
        well,
        energy: level,
        x_start,
        x_end: x_break,
        x_slip_min: lo,
        x_slip_max: hi,
        encloses_saddle: lo < x0 && x0 < hi,
    };
    Some((orbit, stick_ok))
}

/// Every energy, stick point and critical speed of section 4 for these
/// parameters (c = f = 0 assumed). Errors unless eq. 8 has three equilibria.
pub fn energies(p: &Params) -> Result<Energies, AnalysisError> {
    let (x0, x1, x2) = three_equilibria(p, "the energies of section 4")?;
    let h0 = hamiltonian(p, x0, 0.0);
    let v = |x: f64| hamiltonian(p, x, 0.0) - h0;
    let half_v0_sq = 0.5 * p.v0 * p.v0;
    let e_b = half_v0_sq + v(x2);
    let e_b_prime = half_v0_sq + v(x1);
    let v0_star = (-2.0 * v(x2)).max(0.0).sqrt();
    let v0_star2 = (-2.0 * v(x1)).max(0.0).sqrt();
    let region = if p.v0 >= v0_star {
        PureSlipRegion::ChiS1
    } else if p.v0 >= v0_star2 {
        PureSlipRegion::ChiS2
    } else {
        PureSlipRegion::ChiS3
    };

    let s = quartic_roots(p, p.mu_s);
    let (x_r2, x_l2) = match s.len() {
        3 => (s[2], Some(s[0])),
        1 => (s[0], None),
        n => {
            return Err(AnalysisError::NotThreeEquilibria {
                what: "the break-away points x_r2, x_l2 (eq. 8 with mu_s)",
                count: n,
            });
        }
    };
    // x_r2 must be an upward crossing of x (1 - 1/r) - mu_s fn.
    debug_assert!(balance(p, p.mu_s, x_r2 + 1e-6) > 0.0);
    let (gs, gamma_s_valid) =
        orbit_from(p, &v, x0, x_r2, Well::Right).ok_or(AnalysisError::NoConvergence {
            what: "return point x_r1 of Gamma_s",
            residual: f64::NAN,
        })?;

    let left = x_l2.and_then(|xl| orbit_from(p, &v, x0, xl, Well::Left));
    let left = left.filter(|(o, ok)| *ok && o.x_slip_max < x0);
    Ok(Energies {
        x0,
        x1,
        x2,
        h0,
        e_b,
        e_b_prime,
        v0_star,
        v0_star2,
        region,
        x_r2,
        x_r1: gs.x_start,
        e_s: gs.energy,
        gamma_s_valid,
        gamma_s_encloses_saddle: gs.encloses_saddle,
        x_l2,
        x_l1: left.map(|(o, _)| o.x_start),
        e_s_prime: left.map(|(o, _)| o.energy),
    })
}

/// The closed-form stick-slip orbits that exist and stick for real: Gamma_s
/// (right well, or round both wells) and, where it exists, Gamma'_s (left).
pub fn stick_slip_orbits(p: &Params) -> Result<Vec<StickSlipOrbit>, AnalysisError> {
    let (x0, _, _) = three_equilibria(p, "the stick-slip orbits")?;
    let h0 = hamiltonian(p, x0, 0.0);
    let v = |x: f64| hamiltonian(p, x, 0.0) - h0;
    let s = quartic_roots(p, p.mu_s);
    let mut out = Vec::new();
    if let Some(&xr) = s.last()
        && let Some((o, true)) = orbit_from(p, &v, x0, xr, Well::Right)
    {
        out.push(o);
    }
    if s.len() == 3
        && let Some((o, true)) = orbit_from(p, &v, x0, s[0], Well::Left)
        && o.x_slip_max < x0
    {
        out.push(o);
    }
    Ok(out)
}

/// Which pure-slip region (chi_s1, chi_s2, chi_s3) applies at this v0.
pub fn pure_slip_region(p: &Params) -> Result<PureSlipRegion, AnalysisError> {
    Ok(energies(p)?.region)
}

impl Energies {
    /// Whether (x, y) lies in the pure-slip region (eq. 19, 27, 28) and below
    /// the belt (y < v0). Eq. 27 and 28 are applied exactly as printed. For
    /// eq. 19 the point must also lie in the x-interval of {V <= E_b} that
    /// holds x2 (the inside of the closed level curve tangent to y = v0 at
    /// (x2, v0)); with V growing like x^2/2 that interval is the whole set,
    /// so the check only guards odd parameters.
    pub fn contains_pure_slip(&self, p: &Params, x: f64, y: f64) -> bool {
        if !(y < p.v0) {
            return false;
        }
        let e = hamiltonian(p, x, y) - self.h0;
        match self.region {
            PureSlipRegion::ChiS1 => {
                if e > self.e_b {
                    return false;
                }
                let v = |s: f64| hamiltonian(p, s, 0.0) - self.h0;
                component(&v, self.e_b, self.x2).is_some_and(|(lo, hi)| lo <= x && x <= hi)
            }
            PureSlipRegion::ChiS2 => {
                if x <= self.x0 {
                    e <= 0.0
                } else {
                    e <= self.e_b
                }
            }
            PureSlipRegion::ChiS3 => {
                if x < self.x0 {
                    e <= self.e_b_prime
                } else if x > self.x0 {
                    e <= self.e_b
                } else {
                    false
                }
            }
        }
    }
}

/// Whether (x, y) is in the pure-slip region chi_s of this v0 (and y < v0);
/// false when the energies cannot be formed (no three equilibria).
pub fn in_pure_slip_region(p: &Params, x: f64, y: f64) -> bool {
    energies(p).is_ok_and(|e| e.contains_pure_slip(p, x, y))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hamiltonian_is_conserved_by_the_slip_minus_field() {
        // dH/dx = x (1 - 1/r) - mu_k fn = -y' of eq. 14.
        let p = Params::unforced(0.5);
        for x in [-1.5, -0.3, 0.0, 0.7, 2.0] {
            let h = 1e-6;
            let dh = (hamiltonian(&p, x + h, 0.0) - hamiltonian(&p, x - h, 0.0)) / (2.0 * h);
            assert!((dh - balance(&p, p.mu_k, x)).abs() < 1e-8, "{x}");
        }
    }

    #[test]
    fn equilibria_are_not_in_pure_slip_region_above_the_belt() {
        let p = Params::unforced(0.5);
        assert!(!in_pure_slip_region(&p, 0.5, 0.6));
    }
}
