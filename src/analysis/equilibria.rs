//! Equilibria of the slip- field (section 3): eq. 8, the quartic eq. 9, the
//! closed form eq. 10 and the Jacobian type eq. 11-12.
//!
//! Equilibria sit at y = 0 < v0, so the slip- field applies and friction is
//! +mu_k fn(x): they solve g(x) = x (1 - 1/r) - mu_k fn(x) = 0 (eq. 8).
//! Squaring eq. 8, [x - mu_k (g1 - alpha)]^2 (x^2 + alpha^2) = (x + mu_k alpha)^2,
//! gives the quartic eq. 9, whose fourth root is spurious (the two sides of
//! the unsquared form have opposite signs there).
//!
//! On the paper's printed formulas (checked term by term against the Ferrari
//! solution of eq. 9): eq. 9 and eq. 10 with Upsilon_1, Upsilon_2, Delta,
//! Delta_1, Delta_2 are correct as printed. Two misprints nearby:
//! the sections epsilon_1, epsilon_2 print `x - mu_k alpha` on the left where
//! eq. 8 gives `x + mu_k alpha`; and the printed x_l2 (after eq. 31) pairs
//! `-sqrt(Upsilon_1 + Delta)` with `+Upsilon_2`, which is not a root of the
//! quartic in general; the left-well root x_1 of eq. 10 pairs it with
//! `-Upsilon_2`, and that is what [`crate::analysis::energy`] uses for x_l2.

use nalgebra::{Complex, Matrix4};
use serde::Serialize;

use crate::model::{Params, normal_force, restoring_force};

/// The parameter varied along an equilibrium curve or at a fold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FoldParam {
    /// alpha = H/L (Fig. 2b).
    Alpha,
    /// The kinetic friction coefficient mu_k (Fig. 2c).
    MuK,
}

impl FoldParam {
    /// The name used in output (`alpha`, `mu_k`).
    pub fn name(self) -> &'static str {
        match self {
            FoldParam::Alpha => "alpha",
            FoldParam::MuK => "mu_k",
        }
    }

    /// The parameter set with this parameter replaced by `value`.
    pub fn apply(self, p: &Params, value: f64) -> Params {
        let mut q = *p;
        match self {
            FoldParam::Alpha => q.alpha = value,
            FoldParam::MuK => q.mu_k = value,
        }
        q
    }

    /// This parameter's value in `p`.
    pub fn get(self, p: &Params) -> f64 {
        match self {
            FoldParam::Alpha => p.alpha,
            FoldParam::MuK => p.mu_k,
        }
    }
}

/// Type of an equilibrium from the eigenvalues of eq. 12.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EquilibriumKind {
    /// Real eigenvalues of opposite sign (lambda^2 > 0).
    Saddle,
    /// Imaginary pair (lambda^2 < 0): a centre of the conservative slip- field.
    Centre,
    /// lambda^2 = 0 to rounding: the centre-saddle point itself.
    Degenerate,
}

/// One equilibrium (x, 0) with its Jacobian eigenvalues (eq. 11-12).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Equilibrium {
    /// Abscissa of the equilibrium (y = 0).
    pub x: f64,
    /// Saddle, centre or degenerate.
    pub kind: EquilibriumKind,
    /// The two eigenvalues as (re, im).
    pub eigenvalues: [(f64, f64); 2],
}

/// g(x) = x (1 - 1/r) - mu fn(x): eq. 8 with friction coefficient `mu`.
#[inline]
pub(crate) fn balance(p: &Params, mu: f64, x: f64) -> f64 {
    restoring_force(p, x) - mu * normal_force(p, x)
}

/// dg/dx = 1 - (alpha^2 - mu alpha x) / r^3 (minus the Jacobian entry of eq. 11).
#[inline]
pub(crate) fn balance_slope(p: &Params, mu: f64, x: f64) -> f64 {
    1.0 - lambda_sq_plus_one(p, mu, x)
}

/// (alpha^2 - mu alpha x) / r^3, the lower-left Jacobian entry of eq. 11.
#[inline]
fn lambda_sq_plus_one(p: &Params, mu: f64, x: f64) -> f64 {
    let a = p.alpha;
    let r2 = x * x + a * a;
    (a * a - mu * a * x) / (r2 * r2.sqrt())
}

/// Coefficients [1, A, B, C, D] of the monic quartic eq. 9 with friction `mu`.
pub fn quartic_coefficients(p: &Params, mu: f64) -> [f64; 5] {
    let a = p.alpha;
    let d = a - p.g1;
    [
        1.0,
        2.0 * mu * d,
        a * a - 1.0 + mu * mu * d * d,
        2.0 * mu * a * (a * a - p.g1 * a - 1.0),
        mu * mu * a * a * (d * d - 1.0),
    ]
}

/// The four candidate roots of eq. 9 from the closed form eq. 10, with
/// friction `mu`, in complex arithmetic (casus irreducibilis: with three real
/// equilibria -4 Delta_1^3 + Delta_2^2 < 0 and the cube roots are complex).
///
/// Order: the paper's x_0 (saddle), x_1 (left centre), x_2 (right centre),
/// and the fourth sign combination (+sqrt(Upsilon_1 + Delta),
/// -sqrt(2 Upsilon_1 - Delta + Upsilon_2)), which the paper drops; with
/// three equilibria it is the spurious root of the squaring.
pub fn closed_form_candidates(p: &Params, mu: f64) -> [Complex<f64>; 4] {
    let a = p.alpha;
    let g = p.g1;
    let c = |v: f64| Complex::new(v, 0.0);
    let am = a - g; // (alpha - g1)
    let s = mu * mu * am * am + a * a - 1.0; // mu^2 (alpha-g1)^2 + alpha^2 - 1
    let k = a * a * a - a * a * g - a; // alpha^3 - alpha^2 g1 - alpha
    let ups1 = mu * mu * am * am / 3.0 - 2.0 / 3.0 * (a * a - 1.0);
    let d1 = 12.0 * mu * mu * a * a * ((g - a).powi(2) - 1.0) - 12.0 * mu * mu * am * k + s * s;
    let d2 = 108.0 * mu.powi(4) * a * a * am * am * (am * am - 1.0)
        - 72.0 * mu * mu * a * a * (am * am - 1.0) * s
        - 36.0 * mu * mu * am * k * s
        + 108.0 * mu * mu * k * k
        + 2.0 * s * s * s;
    let cbrt2 = 2f64.cbrt();
    let disc = c(-4.0 * d1 * d1 * d1 + d2 * d2).sqrt();
    let w = (c(d2) + disc).powf(1.0 / 3.0);
    let delta = c(cbrt2 * d1) / (c(3.0) * w) + w / c(3.0 * cbrt2);
    let s1 = (c(ups1) + delta).sqrt();
    let num = 8.0 * mu.powi(3) * (g - a).powi(3) - 16.0 * mu * a * (a * a - g * a - 1.0)
        + 8.0 * mu * am * s;
    let ups2 = c(num) / (c(4.0) * s1);
    let base = c(0.5 * mu * (g - a));
    let inner_minus = (c(2.0 * ups1) - delta - ups2).sqrt();
    let inner_plus = (c(2.0 * ups1) - delta + ups2).sqrt();
    let h = c(0.5);
    [
        base - h * s1 + h * inner_minus,
        base - h * s1 - h * inner_minus,
        base + h * s1 + h * inner_plus,
        base + h * s1 - h * inner_plus,
    ]
}

/// Accepts a candidate root: real to rounding and a root of eq. 8 (not only
/// of the squared eq. 9), to ~1e-9 relative.
fn satisfies_eq8(p: &Params, mu: f64, x: f64) -> bool {
    let scale = restoring_force(p, x).abs() + mu * normal_force(p, x).abs() + x.abs() + 1e-3;
    x.is_finite() && balance(p, mu, x).abs() <= 1e-9 * scale
}

fn sort_dedup(mut xs: Vec<f64>, tol: f64) -> Vec<f64> {
    xs.sort_by(|a, b| a.total_cmp(b));
    xs.dedup_by(|a, b| (*a - *b).abs() <= tol);
    xs
}

/// Real equilibria from the closed form eq. 10 (friction mu_k), sorted
/// ascending: the candidates whose imaginary part is negligible and that
/// satisfy eq. 8. Unpolished, so this is an independent check of
/// [`equilibria_quartic`].
pub fn equilibria_closed_form(p: &Params) -> Vec<f64> {
    closed_form_roots(p, p.mu_k)
}

/// [`equilibria_closed_form`] with friction coefficient `mu` in place of mu_k
/// (mu = mu_s gives the break-away points x_l2, x_r2 of section 4).
pub(crate) fn closed_form_roots(p: &Params, mu: f64) -> Vec<f64> {
    let xs = closed_form_candidates(p, mu)
        .into_iter()
        .filter(|z| z.im.abs() <= 1e-9 * (1.0 + z.re.abs()))
        .map(|z| z.re)
        .filter(|&x| satisfies_eq8(p, mu, x))
        .collect();
    sort_dedup(xs, 1e-9)
}

/// Real roots of the quartic eq. 9 (friction mu_k) that satisfy eq. 8, from
/// the eigenvalues of its companion matrix, each polished by Newton steps on
/// eq. 8; sorted ascending.
pub fn equilibria_quartic(p: &Params) -> Vec<f64> {
    quartic_roots(p, p.mu_k)
}

/// [`equilibria_quartic`] with friction coefficient `mu` in place of mu_k.
pub(crate) fn quartic_roots(p: &Params, mu: f64) -> Vec<f64> {
    let [_, a3, a2, a1, a0] = quartic_coefficients(p, mu);
    if ![a3, a2, a1, a0].iter().all(|v| v.is_finite()) {
        return Vec::new();
    }
    #[rustfmt::skip]
    let companion = Matrix4::new(
        -a3, -a2, -a1, -a0,
        1.0, 0.0, 0.0, 0.0,
        0.0, 1.0, 0.0, 0.0,
        0.0, 0.0, 1.0, 0.0,
    );
    let xs = companion
        .complex_eigenvalues()
        .iter()
        // A near-double root (close to the fold) comes out as a complex pair
        // with a small imaginary part; Newton and the eq. 8 test decide.
        .filter(|z| z.im.abs() <= 1e-6 * (1.0 + z.re.abs()))
        .map(|z| newton_polish(p, mu, z.re))
        .filter(|&x| satisfies_eq8(p, mu, x))
        .collect();
    sort_dedup(xs, 1e-8)
}

/// A few Newton steps on eq. 8, keeping the start if a step misbehaves.
fn newton_polish(p: &Params, mu: f64, x0: f64) -> f64 {
    let mut x = x0;
    for _ in 0..4 {
        let d = balance_slope(p, mu, x);
        if d == 0.0 || !d.is_finite() {
            break;
        }
        let step = balance(p, mu, x) / d;
        if !step.is_finite() || step.abs() > 0.1 {
            break;
        }
        x -= step;
        if step.abs() <= 1e-16 * (1.0 + x.abs()) {
            break;
        }
    }
    x
}

/// The equilibrium at `x` for friction `mu`, typed by eq. 12 (undamped, as
/// the paper: lambda^2 = (alpha^2 - alpha mu x) / r^3 - 1).
pub(crate) fn classify(p: &Params, mu: f64, x: f64) -> Equilibrium {
    let l2 = lambda_sq_plus_one(p, mu, x) - 1.0;
    let tol = 1e-9;
    let (kind, eigenvalues) = if l2 > tol {
        let s = l2.sqrt();
        (EquilibriumKind::Saddle, [(s, 0.0), (-s, 0.0)])
    } else if l2 < -tol {
        let s = (-l2).sqrt();
        (EquilibriumKind::Centre, [(0.0, s), (0.0, -s)])
    } else {
        (EquilibriumKind::Degenerate, [(0.0, 0.0), (0.0, 0.0)])
    };
    Equilibrium {
        x,
        kind,
        eigenvalues,
    }
}

/// The equilibria (x, 0) of eq. 7 for mu_k, sorted by x, from the quartic
/// roots (robust near the fold), each typed by eq. 12.
pub fn equilibria(p: &Params) -> Vec<Equilibrium> {
    equilibria_with_mu(p, p.mu_k)
}

/// [`equilibria`] with friction coefficient `mu` in place of mu_k.
pub fn equilibria_with_mu(p: &Params, mu: f64) -> Vec<Equilibrium> {
    quartic_roots(p, mu)
        .into_iter()
        .map(|x| classify(p, mu, x))
        .collect()
}

/// Equilibria along a one-parameter curve (Fig. 2b: vary alpha; Fig. 2c:
/// vary mu_k): for each value, the value and its equilibria.
pub fn equilibrium_curve(
    p: &Params,
    vary: FoldParam,
    values: &[f64],
) -> Vec<(f64, Vec<Equilibrium>)> {
    values
        .iter()
        .map(|&v| (v, equilibria(&vary.apply(p, v))))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frictionless_equilibria_are_zero_and_plus_minus_sqrt_one_minus_alpha_squared() {
        let p = Params {
            mu_k: 0.0,
            ..Params::default()
        };
        let xs = equilibria_quartic(&p);
        let s = (1.0 - 0.16f64).sqrt();
        assert_eq!(xs.len(), 3, "{xs:?}");
        for (a, b) in xs.iter().zip([-s, 0.0, s]) {
            assert!((a - b).abs() < 1e-12, "{xs:?}");
        }
    }

    #[test]
    fn fourth_closed_form_candidate_is_the_spurious_root_of_the_squaring() {
        let p = Params::default();
        let c = closed_form_candidates(&p, p.mu_k);
        let x3 = c[3].re;
        assert!(c[3].im.abs() < 1e-12);
        // A root of eq. 9 ...
        let k = quartic_coefficients(&p, p.mu_k);
        let q = (((x3 + k[1]) * x3 + k[2]) * x3 + k[3]) * x3 + k[4];
        assert!(q.abs() < 1e-12, "{q}");
        // ... but not of eq. 8.
        assert!(balance(&p, p.mu_k, x3).abs() > 1e-3);
    }

    #[test]
    fn eigenvalues_square_to_the_jacobian_entry() {
        let p = Params::default();
        for e in equilibria(&p) {
            let (re, im) = e.eigenvalues[0];
            let l2 = re * re - im * im;
            let want = lambda_sq_plus_one(&p, p.mu_k, e.x) - 1.0;
            assert!((l2 - want).abs() < 1e-12);
        }
    }

    #[test]
    fn printed_x_l2_sign_pairing_is_not_a_root_and_the_x1_pairing_is() {
        // After eq. 31 the paper pairs -sqrt(Upsilon_1 + Delta) with
        // +Upsilon_2; the left-well root pairs it with -Upsilon_2 (x_1 of eq. 10).
        let p = Params::default();
        let mu = p.mu_s;
        let c = closed_form_candidates(&p, mu);
        let base = 0.5 * mu * (p.g1 - p.alpha);
        let half_s1 = base - 0.5 * (c[0] + c[1]).re;
        let half_inner_plus = 0.5 * (c[2] - c[3]).re;
        let printed = base - half_s1 - half_inner_plus;
        assert!(balance(&p, mu, printed).abs() > 0.1, "{printed}");
        assert!(balance(&p, mu, c[1].re).abs() < 1e-12);
        assert!((c[1].re - -0.6311024101674022).abs() < 1e-12);
    }
}
