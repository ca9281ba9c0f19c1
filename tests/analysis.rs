//! Specifications of `sdsweep::analysis` against the paper's numbers
//! (sections 3, 4, 5.1).

use sdsweep::analysis::*;
use sdsweep::model::{Params, normal_force, restoring_force, slip_acceleration};

fn assert_close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        got.is_finite() && (got - want).abs() <= tol,
        "{what}: got {got}, want {want} (tol {tol})"
    );
}

fn v(p: &Params, x: f64) -> f64 {
    potential(p, x).expect("three equilibria")
}

// ---- section 3: equilibria and the centre-saddle fold ----

#[test]
fn fold_alpha_is_0_4955_at_mu_k_0_1() {
    let p = Params {
        mu_k: 0.1,
        g1: 2.0,
        ..Params::default()
    };
    let f = fold_alpha(&p).unwrap();
    assert_eq!(f.parameter, FoldParam::Alpha);
    assert_close("alpha*", f.value, 0.4955, 5e-5);
    assert!(f.residual < 1e-12);
}

#[test]
fn fold_mu_k_is_0_1331_at_alpha_0_4() {
    let p = Params {
        alpha: 0.4,
        g1: 2.0,
        ..Params::default()
    };
    let f = fold_mu_k(&p).unwrap();
    assert_eq!(f.parameter, FoldParam::MuK);
    assert_close("mu_k*", f.value, 0.1331, 5e-5);
    assert!(f.residual < 1e-12);
}

#[test]
fn fold_json_names_the_parameter_in_snake_case() {
    let f = fold_mu_k(&Params::default()).unwrap();
    let j = serde_json::to_value(f).unwrap();
    assert_eq!(j["parameter"], "mu_k");
    assert!(j["value"].as_f64().is_some() && j["x"].as_f64().is_some());
}

#[test]
fn closed_form_equals_companion_matrix_roots_where_there_are_three_equilibria() {
    let mut checked = 0;
    for i in 0..=25 {
        let alpha = 0.2 + 0.25 * i as f64 / 25.0;
        for k in 1..=24 {
            let mu_k = 0.005 * k as f64;
            let p = Params {
                alpha,
                mu_k,
                ..Params::default()
            };
            let q = equilibria_quartic(&p);
            let c = equilibria_closed_form(&p);
            if q.len() != 3 {
                continue;
            }
            assert_eq!(c.len(), 3, "alpha {alpha} mu_k {mu_k}: {c:?} vs {q:?}");
            for (a, b) in c.iter().zip(&q) {
                assert_close(&format!("root at alpha {alpha} mu_k {mu_k}"), *a, *b, 1e-10);
            }
            checked += 1;
        }
    }
    assert!(
        checked > 500,
        "only {checked} grid points had three equilibria"
    );
}

#[test]
fn equilibrium_count_switches_from_3_to_1_across_the_fold() {
    let p = Params {
        mu_k: 0.1,
        ..Params::default()
    };
    let a = fold_alpha(&p).unwrap().value;
    assert_eq!(
        equilibria(&Params {
            alpha: a - 1e-3,
            ..p
        })
        .len(),
        3
    );
    assert_eq!(
        equilibria(&Params {
            alpha: a + 1e-3,
            ..p
        })
        .len(),
        1
    );
    assert_eq!(
        equilibria_closed_form(&Params {
            alpha: a - 1e-3,
            ..p
        })
        .len(),
        3
    );
    assert_eq!(
        equilibria_closed_form(&Params {
            alpha: a + 1e-3,
            ..p
        })
        .len(),
        1
    );
    let p = Params::default();
    let m = fold_mu_k(&p).unwrap().value;
    assert_eq!(
        equilibria(&Params {
            mu_k: m - 1e-3,
            ..p
        })
        .len(),
        3
    );
    assert_eq!(
        equilibria(&Params {
            mu_k: m + 1e-3,
            ..p
        })
        .len(),
        1
    );
}

#[test]
fn default_equilibria_are_centre_saddle_centre_and_satisfy_eq_8() {
    let p = Params::default();
    let e = equilibria(&p);
    let kinds: Vec<_> = e.iter().map(|e| e.kind).collect();
    assert_eq!(
        kinds,
        [
            EquilibriumKind::Centre,
            EquilibriumKind::Saddle,
            EquilibriumKind::Centre
        ]
    );
    assert_close("x1", e[0].x, -0.7894252543234314, 1e-12);
    assert_close("x0", e[1].x, -0.08945741502563469, 1e-12);
    assert_close("x2", e[2].x, 1.030306550948061, 1e-12);
    for q in &e {
        let g = restoring_force(&p, q.x) - p.mu_k * normal_force(&p, q.x);
        assert!(g.abs() < 1e-14, "eq. 8 residual {g} at {}", q.x);
    }
    // Saddle: real pair +-lambda; centres: imaginary pairs.
    assert!(e[1].eigenvalues[0].0 > 0.0 && e[1].eigenvalues[1].0 < 0.0);
    assert!(e[0].eigenvalues[0].1 > 0.0 && e[0].eigenvalues[0].0 == 0.0);
    let j = serde_json::to_value(&e).unwrap();
    assert_eq!(j[1]["kind"], "saddle");
    assert_eq!(j[0]["kind"], "centre");
}

#[test]
fn equilibrium_curve_in_alpha_loses_two_equilibria_past_alpha_star() {
    let p = Params {
        mu_k: 0.1,
        ..Params::default()
    };
    let curve = equilibrium_curve(&p, FoldParam::Alpha, &[0.3, 0.45, 0.55]);
    let counts: Vec<usize> = curve.iter().map(|(_, e)| e.len()).collect();
    assert_eq!(counts, [3, 3, 1]);
    assert_eq!(curve[2].1[0].kind, EquilibriumKind::Centre);
}

// ---- section 4: energies and stick-slip orbits (c = f = 0) ----

#[test]
fn h0_is_the_hamiltonian_at_the_saddle() {
    let p = Params::unforced(0.5);
    let e = energies(&p).unwrap();
    assert_close("h0", e.h0, hamiltonian(&p, e.x0, 0.0), 0.0);
    assert_close("h0", e.h0, -0.3759611157833227, 1e-12);
    assert_close("V(x0)", v(&p, e.x0), 0.0, 1e-15);
}

#[test]
fn e_b_vanishes_at_v0_star_and_e_b_prime_at_v0_star2() {
    let e = energies(&Params::unforced(0.5)).unwrap();
    assert!(e.v0_star2 < e.v0_star);
    let at_star = energies(&Params::unforced(e.v0_star)).unwrap();
    assert_close("E_b(v0*)", at_star.e_b, 0.0, 1e-14);
    let at_star2 = energies(&Params::unforced(e.v0_star2)).unwrap();
    assert_close("E'_b(v0**)", at_star2.e_b_prime, 0.0, 1e-14);
    // Eq. 25 as printed.
    let p = Params::unforced(0.5);
    let (a, x2) = (p.alpha, e.x2);
    let r2 = (x2 * x2 + a * a).sqrt();
    let eq25 = (2.0 * e.h0 - x2 * x2
        + 2.0 * r2
        + 2.0 * p.mu_k * (p.g1 - a) * x2
        + 2.0 * p.mu_k * a * (x2 + r2).ln())
    .sqrt();
    assert_close("v0* (eq. 25)", e.v0_star, eq25, 1e-14);
    // E_b and E'_b differ from each other by v0-independent V(x2) - V(x1).
    assert_close("E_b = v0^2/2 + V(x2)", e.e_b, 0.125 + v(&p, x2), 1e-15);
}

#[test]
fn belt_speeds_0_9_0_5_0_2_fall_in_chi_s1_chi_s2_chi_s3() {
    let regions: Vec<_> = [0.9, 0.5, 0.2]
        .iter()
        .map(|&v0| pure_slip_region(&Params::unforced(v0)).unwrap())
        .collect();
    assert_eq!(
        regions,
        [
            PureSlipRegion::ChiS1,
            PureSlipRegion::ChiS2,
            PureSlipRegion::ChiS3
        ]
    );
}

#[test]
fn stick_points_have_equal_potential_and_x_r1_below_x_r2() {
    for v0 in [0.9, 0.5, 0.2] {
        let p = Params::unforced(v0);
        let e = energies(&p).unwrap();
        assert!(e.gamma_s_valid, "v0 {v0}");
        assert!(e.x_r1 < e.x_r2, "v0 {v0}: {} !< {}", e.x_r1, e.x_r2);
        assert_close(
            &format!("V(x_r1) - V(x_r2), v0 {v0}"),
            v(&p, e.x_r1),
            v(&p, e.x_r2),
            1e-12,
        );
        assert_close("E_s", e.e_s, 0.5 * v0 * v0 + v(&p, e.x_r2), 1e-15);
        // x_r2 is eq. 8 with mu_s, from the closed form too.
        let cf = equilibria_closed_form(&Params { mu_k: p.mu_s, ..p });
        assert_close("x_r2 (closed form)", e.x_r2, *cf.last().unwrap(), 1e-12);
        // The whole stick segment is a real stick.
        for i in 0..=100 {
            let x = e.x_r1 + (e.x_r2 - e.x_r1) * i as f64 / 100.0;
            assert!(restoring_force(&p, x).abs() <= p.mu_s * normal_force(&p, x) + 1e-14);
        }
    }
    let e = energies(&Params::unforced(0.9)).unwrap();
    assert!(
        e.gamma_s_encloses_saddle,
        "at v0 = 0.9 Gamma_s goes round both wells"
    );
    let e = energies(&Params::unforced(0.2)).unwrap();
    assert!(!e.gamma_s_encloses_saddle);
}

#[test]
fn left_stick_slip_orbit_exists_at_v0_0_2_only() {
    let p = Params::unforced(0.2);
    let e = energies(&p).unwrap();
    let (xl1, xl2) = (e.x_l1.unwrap(), e.x_l2.unwrap());
    assert!(xl1 < xl2 && xl2 < e.x0);
    assert_close("V(x_l1) - V(x_l2)", v(&p, xl1), v(&p, xl2), 1e-12);
    assert_close("E'_s", e.e_s_prime.unwrap(), 0.02 + v(&p, xl2), 1e-15);
    let orbits = stick_slip_orbits(&p).unwrap();
    assert_eq!(orbits.len(), 2);
    assert_eq!(orbits[1].well, Well::Left);
    assert!(orbits[1].x_slip_max < e.x0);
    for v0 in [0.9, 0.5] {
        let p = Params::unforced(v0);
        assert_eq!(energies(&p).unwrap().x_l1, None, "v0 {v0}");
        assert_eq!(stick_slip_orbits(&p).unwrap().len(), 1);
    }
}

/// RK4 on the slip- field of eq. 14 from the break-away point (x_end, v0),
/// until y comes back up to v0; returns that x.
fn slip_return_point(p: &Params, x_end: f64) -> f64 {
    let acc = |x: f64, y: f64| slip_acceleration(p, x, y, 0.0, -1.0);
    let (mut x, mut y) = (x_end, p.v0);
    let h = 2e-4;
    let mut below = false;
    for _ in 0..2_000_000 {
        let (k1x, k1y) = (y, acc(x, y));
        let (k2x, k2y) = (y + 0.5 * h * k1y, acc(x + 0.5 * h * k1x, y + 0.5 * h * k1y));
        let (k3x, k3y) = (y + 0.5 * h * k2y, acc(x + 0.5 * h * k2x, y + 0.5 * h * k2y));
        let (k4x, k4y) = (y + h * k3y, acc(x + h * k3x, y + h * k3y));
        let (nx, ny) = (
            x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x),
            y + h / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y),
        );
        if below && ny >= p.v0 {
            // Linear interpolation is enough at this step size.
            let s = (p.v0 - y) / (ny - y);
            return x + s * (nx - x);
        }
        if ny < p.v0 - 1e-9 {
            below = true;
        }
        (x, y) = (nx, ny);
    }
    f64::NAN
}

#[test]
fn slip_from_the_break_away_point_returns_to_the_belt_at_the_closed_form_stick_point() {
    for v0 in [0.9, 0.5, 0.2] {
        let p = Params::unforced(v0);
        for o in stick_slip_orbits(&p).unwrap() {
            let x = slip_return_point(&p, o.x_end);
            assert_close(
                &format!("return point, v0 {v0}, {:?}", o.well),
                x,
                o.x_start,
                1e-6,
            );
        }
    }
}

#[test]
fn pure_slip_region_holds_the_centres_and_not_the_far_field() {
    for v0 in [0.9, 0.5, 0.2] {
        let p = Params::unforced(v0);
        let e = energies(&p).unwrap();
        assert!(in_pure_slip_region(&p, e.x2, 0.0), "v0 {v0}");
        assert!(in_pure_slip_region(&p, e.x2, v0 - 1e-3), "v0 {v0}");
        assert!(!in_pure_slip_region(&p, e.x2, v0), "y < v0 is required");
        assert!(!in_pure_slip_region(&p, 3.0, 0.0));
        assert!(!in_pure_slip_region(&p, -2.5, 0.0));
    }
    // The left centre is pure slip for v0 = 0.9 and 0.5 (inside a homoclinic
    // loop), and for 0.2 only below E'_b (eq. 28).
    for v0 in [0.9, 0.5, 0.2] {
        let p = Params::unforced(v0);
        assert!(in_pure_slip_region(&p, energies(&p).unwrap().x1, 0.0));
    }
    let p = Params::unforced(0.2);
    let e = energies(&p).unwrap();
    let y_edge = (2.0 * (e.e_b_prime - v(&p, e.x1))).sqrt();
    assert!(in_pure_slip_region(&p, e.x1, 0.99 * y_edge));
    assert_close("E'_b level is tangent to the belt", y_edge, 0.2, 1e-12);
    assert!(!in_pure_slip_region(&p, e.x1, -1.01 * y_edge));
    // Below the belt but outside the level E_b tangent to it: not pure slip.
    let p = Params::unforced(0.5);
    let e = energies(&p).unwrap();
    assert!(in_pure_slip_region(&p, e.x2, -0.99 * 0.5));
    assert!(!in_pure_slip_region(&p, e.x2, -1.01 * 0.5));
}

#[test]
fn energies_json_uses_the_paper_names() {
    let j = serde_json::to_value(energies(&Params::unforced(0.2)).unwrap()).unwrap();
    for key in [
        "h0",
        "e_b",
        "e_b_prime",
        "e_s",
        "e_s_prime",
        "x_r1",
        "x_r2",
        "x_l1",
        "x_l2",
        "v0_star",
        "v0_star2",
    ] {
        assert!(j.get(key).is_some(), "missing {key}");
    }
    assert_eq!(j["region"], "chi_s3");
}

#[test]
fn energies_need_three_equilibria() {
    let p = Params {
        alpha: 0.6,
        mu_k: 0.1,
        ..Params::unforced(0.5)
    };
    assert!(matches!(
        energies(&p),
        Err(AnalysisError::NotThreeEquilibria { count: 1, .. })
    ));
    let p = Params {
        alpha: f64::NAN,
        ..Params::unforced(0.5)
    };
    assert!(matches!(
        energies(&p),
        Err(AnalysisError::BadParameter { name: "alpha", .. })
    ));
}

// ---- section 5.1: the sliding region ----

const GRID: (usize, usize, (f64, f64)) = (900, 540, (-3.0, 3.0));

fn topology(f: f64) -> SlidingRegionReport {
    let p = Params::fig12(f);
    sliding_region_topology(&p, GRID.0, GRID.1, GRID.2).unwrap()
}

#[test]
fn sliding_region_at_f_0_is_three_separate_strips() {
    let r = topology(0.0);
    assert_eq!((r.components, r.strips, r.holes), (3, 3, 0), "{r:?}");
    assert!(!r.touches_x_boundary);
    // Unforced, the region ends where |x (1 - 1/r) + c v0| = mu_s fn.
    let (l1, l2) = sliding_boundaries(&Params::fig12(0.0), 0.0, (-3.0, 3.0));
    assert_eq!((l1.len(), l2.len()), (3, 3));
    assert_close("x_min", r.x_min, l2[0].min(l1[0]), 1e-12);
}

#[test]
fn sliding_strips_stay_apart_at_f_0_05() {
    let r = topology(0.05);
    assert_eq!((r.components, r.holes), (3, 0), "{r:?}");
}

#[test]
fn sliding_region_at_f_0_1_is_one_part_enclosing_crossing_ovals() {
    let r = topology(0.1);
    assert_eq!(r.components, 1, "{r:?}");
    assert!(r.holes >= 1, "{r:?}");
}

#[test]
fn sliding_region_at_f_0_6_is_one_ribbon_without_ovals() {
    let r = topology(0.6);
    assert_eq!((r.components, r.strips, r.holes), (1, 1, 0), "{r:?}");
}

#[test]
fn sliding_membership_agrees_with_the_boundaries() {
    let p = Params::fig12(0.3);
    for t in [0.0, 0.7, 2.0, 4.1] {
        let (l1, l2) = sliding_boundaries(&p, t, (-3.0, 3.0));
        let mut all: Vec<f64> = l1.iter().chain(&l2).copied().collect();
        all.sort_by(|a, b| a.total_cmp(b));
        assert!(!in_sliding_region(&p, all[0] - 1e-6, t));
        for w in all.windows(2) {
            // Membership flips across each boundary root.
            let a = in_sliding_region(&p, w[0] - 1e-7, t);
            let b = in_sliding_region(&p, 0.5 * (w[0] + w[1]), t);
            assert_ne!(a, b, "t {t} at {}", w[0]);
        }
    }
}

#[test]
fn paper_fig_10_amplitudes_0_5342_and_0_5535_are_where_the_ovals_vanish_with_c_0_048() {
    let crit = sliding_critical_amplitudes(&Params::fig12(0.0), (-3.0, 3.0));
    let f: Vec<f64> = crit.iter().map(|c| c.f).collect();
    assert_eq!(f.len(), 4, "{crit:?}");
    assert_close("first join", f[0], 0.06691, 1e-5);
    assert_close("second join", f[1], 0.08611, 1e-5);
    assert_close("first oval vanishes", f[2], 0.5342, 1e-4);
    assert_close("last oval vanishes", f[3], 0.5535, 1e-4);
}

#[test]
fn grid_topology_changes_exactly_at_the_closed_form_amplitudes() {
    let p = Params::fig12(0.0);
    let grid = SlidingGrid {
        nx: 600,
        nt: 360,
        x_min: -3.0,
        x_max: 3.0,
    };
    let tr = sliding_region_transitions(&p, 0.0, 0.7, 0.01, 1e-4, &grid).unwrap();
    let crit = sliding_critical_amplitudes(&p, (-3.0, 3.0));
    assert_eq!(tr.len(), crit.len(), "{tr:?}");
    for (t, c) in tr.iter().zip(&crit) {
        assert_close("transition", t.f, c.f, 5e-4);
    }
    let shapes: Vec<(usize, usize)> = tr
        .iter()
        .map(|t| (t.above.components, t.above.holes))
        .collect();
    assert_eq!(shapes, [(2, 1), (1, 2), (1, 1), (1, 0)]);
}

#[test]
fn sliding_topology_rejects_an_empty_grid() {
    let p = Params::fig12(0.1);
    assert!(matches!(
        sliding_region_topology(&p, 0, 10, (-1.0, 1.0)),
        Err(AnalysisError::BadGrid { .. })
    ));
    assert!(sliding_region_topology(&Params { w: 0.0, ..p }, 10, 10, (-1.0, 1.0)).is_err());
}
