//! Root location inside a step: the switching event (x' = v0) and the
//! break-away event (|F| = mu_s fn).

/// A bracket [lo, hi] with f(lo) > 0 >= f(hi) or f(lo) <= 0 < f(hi).
#[derive(Clone, Copy, Debug)]
pub struct RootBracket {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// f(lo).
    pub f_lo: f64,
    /// f(hi).
    pub f_hi: f64,
}

/// Most function evaluations one event may take.
const MAX_ITERATIONS: u32 = 80;

/// The Illinois variant of regula falsi: superlinear like the secant, never
/// leaves the bracket. Returns an exact zero of f if it meets one, else the
/// smallest bracket end at which f has reached the sign of f(hi): the event
/// time, to about one ulp of hi.
#[inline]
pub fn find_root(f: impl Fn(f64) -> f64, b: RootBracket) -> f64 {
    let RootBracket {
        mut lo,
        mut hi,
        mut f_lo,
        mut f_hi,
    } = b;
    let reached = |v: f64, target: f64| (v <= 0.0) == (target <= 0.0);
    let target = f_hi;
    let tol = 2.0 * f64::EPSILON * hi.abs().max(f64::MIN_POSITIVE);
    let mut side = 0i8;
    for _ in 0..MAX_ITERATIONS {
        if hi - lo <= tol {
            break;
        }
        let mut m = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
        if !(m > lo && m < hi) {
            m = 0.5 * (lo + hi);
        }
        let fm = f(m);
        if fm == 0.0 {
            return m;
        }
        if reached(fm, target) {
            hi = m;
            f_hi = fm;
            if side == -1 {
                f_lo *= 0.5;
            }
            side = -1;
        } else {
            lo = m;
            f_lo = fm;
            if side == 1 {
                f_hi *= 0.5;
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
}
