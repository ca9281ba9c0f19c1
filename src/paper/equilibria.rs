//! Fig. 2 and 3: equilibria, fold points and the phase portraits around them.

use super::*;

pub(super) fn fig2(fx: &mut Figures) -> Result<(analysis::Fold, analysis::Fold), PaperError> {
    fx.progress("fig2b, fig2c: equilibrium branches and the centre-saddle points");
    let base_b = Params {
        mu_k: 0.1,
        ..Params::default()
    };
    let base_c = Params::default();
    let fold_b = analysis::fold_alpha(&base_b).map_err(PaperError::runtime)?;
    let fold_c = analysis::fold_mu_k(&base_c).map_err(PaperError::runtime)?;
    let cases = [
        (
            "fig2b",
            "Fig. 2b",
            FoldParam::Alpha,
            base_b,
            (0.02, 1.0),
            &fold_b,
            "alpha*",
            0.4955,
            "mu_k = 0.1, g1 = 2, alpha in [0.02, 1]",
        ),
        (
            "fig2c",
            "Fig. 2c",
            FoldParam::MuK,
            base_c,
            (0.0, 0.2),
            &fold_c,
            "mu_k*",
            0.1331,
            "alpha = 0.4, g1 = 2, mu_k in [0, 0.2]",
        ),
    ];
    for (stem, id, vary, base, (lo, hi), fold, star, paper_value, params) in cases {
        let values = linspace(lo, hi, 600);
        let curve = analysis::equilibrium_curve(&base, vary, &values);
        let mut csv = Csv::new(&format!("{},x,kind", vary.name()));
        let (mut left3, mut saddle, mut right3) = (Vec::new(), Vec::new(), Vec::new());
        let mut single = Vec::new();
        for (v, eqs) in &curve {
            for e in eqs {
                csv.num(*v).num(e.x).text(kind_name(e.kind)).end();
            }
            match eqs.len() {
                3 => {
                    left3.push((*v, eqs[0].x));
                    saddle.push((*v, eqs[1].x));
                    right3.push((*v, eqs[2].x));
                }
                1 => single.push((*v, eqs[0].x)),
                // Two roots: the double root itself, to rounding.
                _ => {}
            }
        }
        csv.num(fold.value).num(fold.x).text("centre_saddle").end();
        // The saddle merges with the centre nearer to the fold; the other
        // centre continues as the single equilibrium.
        let near = |b: &Vec<(f64, f64)>| b.last().map_or(f64::INFINITY, |p| (p.1 - fold.x).abs());
        let left_merges = near(&left3) < near(&right3);
        let fold_pt = (fold.value, fold.x);
        saddle.push(fold_pt);
        let (mut merging, mut surviving) = if left_merges {
            (left3, right3)
        } else {
            (right3, left3)
        };
        merging.push(fold_pt);
        surviving.extend(single);
        for b in [&mut merging, &mut surviving, &mut saddle] {
            b.sort_by(|p, q| p.0.total_cmp(&q.0));
        }
        let branches = [
            Branch {
                points: surviving,
                saddle: false,
            },
            Branch {
                points: merging,
                saddle: false,
            },
            Branch {
                points: saddle,
                saddle: true,
            },
        ];
        let marks = [Mark {
            x: fold.value,
            y: fold.x,
            label: Some(format!("{star} = {:.4}", fold.value)),
            colour: Rgb::BLUE,
        }];
        let title = format!("{id}: equilibria x vs {} ({params})", vary.name());
        let csv_name = fx.csv(stem, &csv)?;
        let png_name = fx.png(stem, |p, o| {
            plot::equilibrium_curves(p, o, &title, vary.name(), &branches, &marks)
        })?;
        let found = format!(
            "{star} = {:.6} (x = {:.6}, residual {:.1e}); the paper's {paper_value} is {star} rounded to 4 \
             digits (difference {:.1e}). Below {star}: three equilibria (two centres solid, the saddle \
             dashed); above it one centre.",
            fold.value,
            fold.x,
            fold.residual,
            (fold.value - paper_value).abs()
        );
        fx.entry(
            id,
            &format!("equilibrium bifurcation in the x-{} plane", vary.name()),
            vec![png_name, csv_name],
            params,
            &format!("Saddles dashed, centres solid; the centre-saddle bifurcation at {star} = {paper_value}."),
            found,
        );
    }
    Ok((fold_b, fold_c))
}

// ---------------------------------------------------------------- Fig. 3

pub(super) fn fig3(fx: &mut Figures, fold: &analysis::Fold) -> Result<(), PaperError> {
    fx.progress("fig3a-c: Hamiltonian level curves through the centre-saddle bifurcation");
    let cases = [
        (
            "fig3a",
            "Fig. 3a",
            0.4,
            false,
            "two centres (black) and a saddle (green) joined by two homoclinic orbits",
        ),
        (
            "fig3b",
            "Fig. 3b",
            fold.value,
            true,
            "alpha = 0.4955: the centre-saddle point (blue) on one homoclinic orbit",
        ),
        (
            "fig3c",
            "Fig. 3c",
            0.55,
            false,
            "alpha = 0.55: the homoclinic orbit has vanished, one centre",
        ),
    ];
    for (stem, id, alpha, at_fold, paper) in cases {
        let p = Params {
            alpha,
            mu_k: 0.1,
            v0: 1.0,
            c: 0.0,
            f: 0.0,
            ..Params::default()
        };
        let h = |x: f64| analysis::hamiltonian(&p, x, 0.0);
        let eqs = analysis::equilibria(&p);
        let mut centres: Vec<f64> = Vec::new();
        let mut saddle = None;
        let mut centre_saddle = None;
        if at_fold {
            centre_saddle = Some(fold.x);
            centres.extend(
                eqs.iter()
                    .map(|e| e.x)
                    .filter(|x| (x - fold.x).abs() > 1e-3),
            );
        } else {
            for e in &eqs {
                match e.kind {
                    analysis::EquilibriumKind::Saddle => saddle = Some(e.x),
                    _ => centres.push(e.x),
                }
            }
        }
        let h_min = centres.iter().map(|&x| h(x)).fold(f64::INFINITY, f64::min);
        let sep = saddle.or(centre_saddle).map(h);
        let top = h_min + 0.5 * p.v0 * p.v0 * 1.15;
        let mut levels: Vec<(&str, f64)> = Vec::new();
        if let Some(hs) = sep {
            for &c in &centres {
                let hc = h(c);
                if hc < hs {
                    levels.push(("level", hc + 0.35 * (hs - hc)));
                    levels.push(("level", hc + 0.7 * (hs - hc)));
                }
            }
            levels.push(("homoclinic", hs));
            for k in 1..=3 {
                levels.push(("level", hs + (top - hs) * f64::from(k) / 3.0));
            }
        } else {
            for k in 1..=5 {
                levels.push(("level", h_min + (top - h_min) * f64::from(k) / 5.0));
            }
        }
        let mut csv = Csv::new("kind,energy,curve,x,y");
        let mut curves = Vec::new();
        for (i, &(kind, e)) in levels.iter().enumerate() {
            let colour = if kind == "homoclinic" {
                Rgb::RED
            } else {
                Rgb(60, 60, 60)
            };
            for (j, c) in level_curves(&h, e, (-3.0, 3.0), 2400)
                .into_iter()
                .enumerate()
            {
                for &(x, y) in &c {
                    csv.text(kind)
                        .num(e)
                        .int(format!("{i}.{j}"))
                        .num(x)
                        .num(y)
                        .end();
                }
                // Eq. 14 holds below the belt only: cut the curves at x' = v0.
                let pts: Vec<(f64, f64)> = c
                    .iter()
                    .map(|&(x, y)| {
                        if y <= p.v0 {
                            (x, y)
                        } else {
                            (f64::NAN, f64::NAN)
                        }
                    })
                    .collect();
                let mut curve = Curve::new(pts).with_colour(colour);
                if kind == "homoclinic" && j == 0 {
                    curve = curve.with_label(format!("H = h0 = {:.4} (homoclinic)", e));
                }
                curves.push(curve);
            }
        }
        let mut marks = Vec::new();
        for &c in &centres {
            csv.text("centre").num(h(c)).text("").num(c).num(0.0).end();
            marks.push(Mark {
                x: c,
                y: 0.0,
                label: Some("centre".into()),
                colour: Rgb::BLACK,
            });
        }
        if let Some(s) = saddle {
            csv.text("saddle").num(h(s)).text("").num(s).num(0.0).end();
            marks.push(Mark {
                x: s,
                y: 0.0,
                label: Some("saddle".into()),
                colour: SADDLE_GREEN,
            });
        }
        if let Some(s) = centre_saddle {
            csv.text("centre_saddle")
                .num(h(s))
                .text("")
                .num(s)
                .num(0.0)
                .end();
            marks.push(Mark {
                x: s,
                y: 0.0,
                label: Some("centre-saddle".into()),
                colour: Rgb::BLUE,
            });
        }
        let title =
            format!("{id}: level curves of H (eq. 15), alpha = {alpha:.4}, mu_k = 0.1, v0 = 1");
        let csv_name = fx.csv(stem, &csv)?;
        let png_name = fx.png(stem, |path, o| {
            plot::phase_portrait(path, o, &title, &curves, &marks, Some(p.v0))
        })?;
        let mut found = format!(
            "{} {}: {}.",
            eqs.len(),
            if eqs.len() == 1 {
                "equilibrium"
            } else {
                "equilibria"
            },
            eqs.iter()
                .map(|e| format!("{} at x = {:.5}", kind_name(e.kind), e.x))
                .collect::<Vec<_>>()
                .join(", ")
        );
        if let Some(s) = saddle {
            let _ = write!(
                found,
                " Saddle level h0 = H(x0, 0) = {:.6}: its level curve is the pair of homoclinic loops (red).",
                h(s)
            );
        }
        if at_fold {
            let _ = write!(
                found,
                " Drawn at our alpha* = {:.6} (the paper's 0.4955 rounded): the saddle and the left centre merge at x = {:.5}; \
                 the level through it (red) is the one homoclinic orbit.",
                fold.value, fold.x
            );
        }
        if saddle.is_none() && centre_saddle.is_none() {
            found.push_str(" No saddle, no homoclinic orbit: every level curve is a closed orbit round the one centre.");
        }
        fx.entry(
            id,
            &format!("centre-saddle bifurcation, alpha = {alpha:.4}"),
            vec![png_name, csv_name],
            &format!("alpha = {alpha}, mu_k = 0.1, g1 = 2, v0 = 1 (curves cut at x' = v0, where eq. 14 stops holding)"),
            paper,
            found,
        );
    }
    Ok(())
}

// ---------------------------------------------------------------- Fig. 4-6
