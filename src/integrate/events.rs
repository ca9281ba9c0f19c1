//! Root location inside a step: the switching event (x' = v0) and the
//! break-away event (|F| = mu_s fn), in the lane float.

use crate::model::Real;

/// A bracket [lo, hi] with f(lo) > 0 >= f(hi) or f(lo) <= 0 < f(hi).
#[derive(Clone, Copy, Debug)]
pub struct RootBracket<R: Real = f64> {
    /// Lower end.
    pub lo: R,
    /// Upper end.
    pub hi: R,
    /// f(lo).
    pub f_lo: R,
    /// f(hi).
    pub f_hi: R,
}

/// Most function evaluations one event may take (the kernel's
/// `MAX_ITERATIONS`, the same constant).
pub const MAX_ITERATIONS: u32 = 80;

/// The Illinois variant of regula falsi: superlinear like the secant, never
/// leaves the bracket. Returns an exact zero of f if it meets one, else the
/// smallest bracket end at which f has reached the sign of f(hi): the event
/// time, to about one ulp of hi (an ulp of the lane float `R`: the
/// tolerance is 2 eps(R) |hi|, as in the GPU kernel).
#[inline]
pub fn find_root<R: Real>(f: impl Fn(R) -> R, b: RootBracket<R>) -> R {
    let RootBracket {
        mut lo,
        mut hi,
        mut f_lo,
        mut f_hi,
    } = b;
    let reached = |v: R, target: R| (v <= R::ZERO) == (target <= R::ZERO);
    let half = R::from_f64(0.5);
    let target = f_hi;
    let tol = R::from_f64(2.0) * R::EPSILON * hi.abs().max(R::MIN_POSITIVE);
    let mut side = 0i8;
    for _ in 0..MAX_ITERATIONS {
        if hi - lo <= tol {
            break;
        }
        let mut m = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
        if !(m > lo && m < hi) {
            m = half * (lo + hi);
        }
        let fm = f(m);
        if fm == R::ZERO {
            return m;
        }
        if reached(fm, target) {
            hi = m;
            f_hi = fm;
            if side == -1 {
                f_lo *= half;
            }
            side = -1;
        } else {
            lo = m;
            f_lo = fm;
            if side == 1 {
                f_hi *= half;
            }
            side = 1;
        }
    }
    hi
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_a_simple_root_to_an_ulp() {
        let r = find_root(
            |x| 2.0 - x * x,
            RootBracket {
                lo: 0.0,
                hi: 2.0,
                f_lo: 2.0,
                f_hi: -2.0,
            },
        );
        assert!((r - 2f64.sqrt()).abs() <= 4.0 * f64::EPSILON, "{r}");
    }

    #[test]
    fn finds_a_simple_root_to_an_f32_ulp() {
        let r = find_root(
            |x: f32| 2.0 - x * x,
            RootBracket {
                lo: 0.0,
                hi: 2.0,
                f_lo: 2.0,
                f_hi: -2.0,
            },
        );
        assert!((r - 2f32.sqrt()).abs() <= 4.0 * f32::EPSILON, "{r}");
    }
}
