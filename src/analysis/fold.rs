//! The centre-saddle bifurcation (section 3, Fig. 2b, 2c, 3) as a double root
//! of eq. 8: G(x, q) = 0 and dG/dx(x, q) = 0, q = alpha or mu_k.
//!
//! A scan of the equilibrium count brackets the fold (count 3 -> 1), bisection
//! narrows the bracket, and a 2D Newton iteration on (G, G_x) converges to the
//! fold itself (its Jacobian [[0, G_q], [G_xx, G_xq]] is regular at a generic
//! fold), to a residual of 1e-13.

use serde::Serialize;

use super::equilibria::{FoldParam, balance, balance_slope, quartic_roots};
use super::{AnalysisError, check_params};
use crate::model::Params;

/// A centre-saddle point: the parameter value and where the centre and the
/// saddle merge.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Fold {
    /// Which parameter was varied (`alpha` or `mu_k`).
    pub parameter: FoldParam,
    /// Its value at the fold (alpha* or mu_k*).
    pub value: f64,
    /// Abscissa of the merging equilibria.
    pub x: f64,
    /// max(|G|, |G_x|) at the returned point.
    pub residual: f64,
}

/// alpha*: the centre-saddle point in alpha for the given mu_k and g1
/// (0.4955 at mu_k = 0.1, g1 = 2).
pub fn fold_alpha(p: &Params) -> Result<Fold, AnalysisError> {
    check_params(p)?;
    fold(p, FoldParam::Alpha, 0.02, 3.0)
}

/// mu_k*: the centre-saddle point in mu_k for the given alpha and g1
/// (0.1331 at alpha = 0.4, g1 = 2). mu_s plays no part.
pub fn fold_mu_k(p: &Params) -> Result<Fold, AnalysisError> {
    check_params(p)?;
    fold(p, FoldParam::MuK, 0.0, 2.0)
}

fn count(p: &Params, vary: FoldParam, q: f64) -> usize {
    let pq = vary.apply(p, q);
    quartic_roots(&pq, pq.mu_k).len()
}

fn fold(p: &Params, vary: FoldParam, lo: f64, hi: f64) -> Result<Fold, AnalysisError> {
    let n = 600;
    let at = |i: usize| lo + (hi - lo) * i as f64 / n as f64;
    let mut bracket = None;
    let mut prev = count(p, vary, at(0));
    for i in 1..=n {
        let c = count(p, vary, at(i));
        if prev == 3 && c < 3 {
            bracket = Some((at(i - 1), at(i)));
            break;
        }
        prev = c;
    }
    let (mut a, mut b) = bracket.ok_or(AnalysisError::NoFold {
        parameter: vary.name(),
        lo,
        hi,
    })?;
    while b - a > 1e-7 {
        let m = 0.5 * (a + b);
        if count(p, vary, m) == 3 {
            a = m;
        } else {
            b = m;
        }
    }
    // Start x at the closest pair of the three roots on the 3-root side.
    let pa = vary.apply(p, a);
    let xs = quartic_roots(&pa, pa.mu_k);
    let mut x = 0.5 * (xs[0] + xs[1]);
    if xs.len() == 3 && xs[2] - xs[1] < xs[1] - xs[0] {
        x = 0.5 * (xs[1] + xs[2]);
    }
    let mut q = 0.5 * (a + b);

    let resid = |x: f64, q: f64| {
        let pq = vary.apply(p, q);
        [balance(&pq, pq.mu_k, x), balance_slope(&pq, pq.mu_k, x)]
    };
    let mut r = resid(x, q);
    for _ in 0..50 {
        // Central-difference Jacobian: the residual is exact, so Newton still
        // converges to the true fold.
        let hx = 1e-6 * (1.0 + x.abs());
        let hq = 1e-6 * (1.0 + q.abs());
        let (rxp, rxm) = (resid(x + hx, q), resid(x - hx, q));
        let (rqp, rqm) = (resid(x, q + hq), resid(x, q - hq));
        let j = [
            [
                (rxp[0] - rxm[0]) / (2.0 * hx),
                (rqp[0] - rqm[0]) / (2.0 * hq),
            ],
            [
                (rxp[1] - rxm[1]) / (2.0 * hx),
                (rqp[1] - rqm[1]) / (2.0 * hq),
            ],
        ];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if det == 0.0 || !det.is_finite() {
            break;
        }
        let dx = (r[0] * j[1][1] - r[1] * j[0][1]) / det;
        let dq = (j[0][0] * r[1] - j[1][0] * r[0]) / det;
        x -= dx;
        q -= dq;
        r = resid(x, q);
        if dx.abs() < 1e-15 && dq.abs() < 1e-15 {
            break;
        }
    }
    let residual = r[0].abs().max(r[1].abs());
    if !(residual <= 1e-13) || (q - 0.5 * (a + b)).abs() > 1e-4 {
        return Err(AnalysisError::NoConvergence {
            what: "centre-saddle fold (2D Newton on G = G_x = 0)",
            residual,
        });
    }
    Ok(Fold {
        parameter: vary,
        value: q,
        x,
        residual,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fold_in_alpha_merges_the_saddle_with_the_left_centre() {
        let p = Params {
            mu_k: 0.1,
            ..Params::default()
        };
        let f = fold_alpha(&p).unwrap();
        assert!(f.x < 0.0, "{f:?}");
        assert!((f.value - 0.4955).abs() < 5e-5, "{f:?}");
    }
}
