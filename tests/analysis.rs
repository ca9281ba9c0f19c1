use sdsweep::analysis::*;
use sdsweep::model::Params;

#[test]
fn probe() {
    let p = Params::default();
    println!("cand {:?}", closed_form_candidates(&p, p.mu_k));
    println!("cf {:?}", equilibria_closed_form(&p));
    println!("q {:?}", equilibria_quartic(&p));
    println!("eq {}", serde_json::to_string(&equilibria(&p)).unwrap());
    println!("fa {:?}", fold_alpha(&Params { mu_k: 0.1, ..p }));
    println!("fm {:?}", fold_mu_k(&p));
    for v0 in [0.9, 0.5, 0.2] {
        let q = Params::unforced(v0);
        println!("v0 {v0}: {}", serde_json::to_string(&energies(&q).unwrap()).unwrap());
        println!("  orbits {:?}", stick_slip_orbits(&q));
    }
    for c in [0.0, 0.048] {
        let q = Params { c, ..Params::fig12(0.0) };
        println!("c={c} crit {:?}", sliding_critical_amplitudes(&q, (-3.0, 3.0)));
        for f in [0.0, 0.05, 0.1, 0.5342, 0.5535, 0.6] {
            let r = sliding_region_topology(&Params { f, ..q }, 1200, 720, (-3.0, 3.0)).unwrap();
            println!("  f {f}: {r:?}");
        }
    }
}
