//! Bracketing root finders shared by the analysis modules.

/// Brent's method on [a, b] with f(a) f(b) <= 0, to an absolute x tolerance.
pub(crate) fn brent(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64, xtol: f64) -> Option<f64> {
    let mut fa = f(a);
    let mut fb = f(b);
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    if !(fa.is_finite() && fb.is_finite()) || fa.signum() == fb.signum() {
        return None;
    }
    let mut c = a;
    let mut fc = fa;
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if fb.signum() == fc.signum() {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * xtol;
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb == 0.0 {
            return Some(b);
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut pp, mut q);
            if a == c {
                pp = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qa = fa / fc;
                let r = fb / fc;
                pp = s * (2.0 * m * qa * (qa - r) - (b - a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if pp > 0.0 {
                q = -q;
            } else {
                pp = -pp;
            }
            if 2.0 * pp < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = pp / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol * m.signum() };
        fb = f(b);
    }
    Some(b)
}

/// Every sign change of `f` on a uniform grid of `n` intervals over [lo, hi],
/// each refined by Brent to `xtol`; ascending. Tangent (even) roots between
/// grid points are missed, which is why callers choose `n` generously.
pub(crate) fn scan_roots(
    f: &dyn Fn(f64) -> f64,
    lo: f64,
    hi: f64,
    n: usize,
    xtol: f64,
) -> Vec<f64> {
    let mut out = Vec::new();
    if !(lo < hi) || n == 0 {
        return out;
    }
    let h = (hi - lo) / n as f64;
    let mut xa = lo;
    let mut fa = f(xa);
    for i in 1..=n {
        let xb = if i == n { hi } else { lo + h * i as f64 };
        let fb = f(xb);
        if fa == 0.0 {
            if out.last().is_none_or(|&l: &f64| (l - xa).abs() > xtol) {
                out.push(xa);
            }
        } else if fa.signum() != fb.signum()
            && fb != 0.0
            && let Some(r) = brent(f, xa, xb, xtol)
        {
            out.push(r);
        }
        xa = xb;
        fa = fb;
    }
    if fa == 0.0 && out.last().is_none_or(|&l: &f64| (l - xa).abs() > xtol) {
        out.push(xa);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brent_finds_cube_root_of_two() {
        let r = brent(&|x| x * x * x - 2.0, 0.0, 2.0, 1e-15).unwrap();
        assert!((r - 2f64.cbrt()).abs() < 1e-14);
    }

    #[test]
    fn scan_finds_every_simple_root_of_a_cubic() {
        let r = scan_roots(
            &|x| (x - 0.1) * (x + 0.5) * (x - 1.3),
            -2.0,
            2.0,
            100,
            1e-14,
        );
        assert_eq!(r.len(), 3);
        for (a, b) in r.iter().zip([-0.5, 0.1, 1.3]) {
            assert!((a - b).abs() < 1e-13);
        }
    }
}
