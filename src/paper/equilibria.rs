//! Fig. 2 and 3: equilibria, fold points and the phase portraits around them.

use super::*;

/// One panel of Fig. 2: the equilibria over one parameter, and its fold.
struct Fig2Panel<'a> {
    stem: &'static str,
    id: &'static str,
    vary: FoldParam,
    base: Params,
    range: (f64, f64),
    fold: &'a analysis::Fold,
    /// The fold's name, "alpha*" or "mu_k*".
    star: &'static str,
    /// The fold value the paper gives.
    paper_value: f64,
    params: &'static str,
}

pub(super) fn fig2(fx: &mut Figures) -> Result<(analysis::Fold, analysis::Fold), PaperError> {
    fx.progress("fig2b, fig2c: equilibrium branches and the centre-saddle points");
    let base_b = Params {
        mu_k: 0.1,
        ..Params::default()
    };
    let base_c = Params::default();
    let fold_b = analysis::fold_alpha(&base_b).map_err(PaperError::runtime)?;
    let fold_c = analysis::fold_mu_k(&base_c).map_err(PaperError::runtime)?;
    let panels = [
        Fig2Panel {
            stem: "fig2b",
            id: "Fig. 2b",
            vary: FoldParam::Alpha,
            base: base_b,
            range: (0.02, 1.0),
            fold: &fold_b,
            star: "alpha*",
            paper_value: 0.4955,
            params: "mu_k = 0.1, g1 = 2, alpha in [0.02, 1]",
        },
        Fig2Panel {
            stem: "fig2c",
            id: "Fig. 2c",
            vary: FoldParam::MuK,
            base: base_c,
            range: (0.0, 0.2),
            fold: &fold_c,
            star: "mu_k*",
            paper_value: 0.1331,
            params: "alpha = 0.4, g1 = 2, mu_k in [0, 0.2]",
        },
    ];
    for panel in &panels {
        fig2_panel(fx, panel)?;
    }
    Ok((fold_b, fold_c))
}

/// Draws one panel of Fig. 2 and adds its entry.
fn fig2_panel(fx: &mut Figures, panel: &Fig2Panel) -> Result<(), PaperError> {
    let (fold, star, vary) = (panel.fold, panel.star, panel.vary);
    let values = linspace(panel.range.0, panel.range.1, 600);
    let curve = analysis::equilibrium_curve(&panel.base, vary, &values);
    let (csv, branches) = equilibrium_branches(vary, &curve, fold);
    let marks = [Mark {
        x: fold.value,
        y: fold.x,
        label: Some(format!("{star} = {:.4}", fold.value)),
        colour: Rgb::BLUE,
        legend: None,
    }];
    let title = format!(
        "{}: equilibria x vs {} ({})",
        panel.id,
        vary.name(),
        panel.params
    );
    let csv_name = fx.csv(panel.stem, &csv)?;
    let png_name = fx.png(panel.stem, |p, o| {
        plot::equilibrium_curves(p, o, &title, vary.name(), &branches, &marks)
    })?;
    let paper_value = panel.paper_value;
    let found = format!(
        "{star} = {:.6} (x = {:.6}, residual {:.1e}); {}. {}",
        fold.value,
        fold.x,
        fold.residual,
        super::verdict::rounding_verdict(star, fold.value, paper_value, 4),
        count_sentence(star, fold.value, &curve)
    );
    fx.entry(
        panel.id,
        &format!("equilibrium bifurcation in the x-{} plane", vary.name()),
        vec![png_name, csv_name],
        panel.params,
        &format!("Saddles dashed, centres solid; the centre-saddle bifurcation at {star} = {paper_value}."),
        found,
    );
    Ok(())
}

/// How many equilibria the curve has on each side of the fold, in words
/// from the counts: "Below alpha*: three equilibria (...); above it one".
fn count_sentence(star: &str, fold: f64, curve: &[(f64, Vec<analysis::Equilibrium>)]) -> String {
    let counts = |side: &dyn Fn(f64) -> bool| -> Vec<usize> {
        let mut c: Vec<usize> = curve
            .iter()
            .filter(|(v, _)| side(*v))
            .map(|(_, e)| e.len())
            .collect();
        c.sort_unstable();
        c.dedup();
        c
    };
    let words = |c: &[usize]| -> String {
        match c {
            [1] => "one centre".into(),
            [3] => "three equilibria (two centres solid, the saddle dashed)".into(),
            [] => "no value drawn".into(),
            many => format!(
                "{} equilibria depending on the value",
                many.iter()
                    .map(usize::to_string)
                    .collect::<Vec<_>>()
                    .join(" or ")
            ),
        }
    };
    format!(
        "Below {star}: {}; above it {}.",
        words(&counts(&|v| v < fold)),
        words(&counts(&|v| v > fold))
    )
}

/// The equilibria along `curve` as CSV rows (the fold last), and as three
/// branches ending at the fold: the centre that survives it, the centre
/// that merges with the saddle there, and the saddle.
fn equilibrium_branches(
    vary: FoldParam,
    curve: &[(f64, Vec<analysis::Equilibrium>)],
    fold: &analysis::Fold,
) -> (Csv, [Branch; 3]) {
    let mut csv = Csv::new(&format!("{},x,kind", vary.name()));
    let (mut left3, mut saddle, mut right3) = (Vec::new(), Vec::new(), Vec::new());
    let mut single = Vec::new();
    for (v, eqs) in curve {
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
    let branch = |points, saddle| Branch { points, saddle };
    let branches = [
        branch(surviving, false),
        branch(merging, false),
        branch(saddle, true),
    ];
    (csv, branches)
}

// ---------------------------------------------------------------- Fig. 3

/// One panel of Fig. 3: the level curves of H at one alpha.
struct Fig3Panel {
    stem: &'static str,
    id: &'static str,
    alpha: f64,
    /// Whether alpha is the fold's, where a centre and the saddle merge.
    at_fold: bool,
    /// What the paper's panel shows.
    paper: &'static str,
}

/// The equilibria a panel of Fig. 3 marks.
struct Fig3Equilibria {
    /// All of them, as [`analysis::equilibria()`] gives them.
    all: Vec<analysis::Equilibrium>,
    centres: Vec<f64>,
    saddle: Option<f64>,
    /// The centre and the saddle merged (the panel at the fold).
    centre_saddle: Option<f64>,
}

impl Fig3Equilibria {
    fn of(p: &Params, fold: &analysis::Fold, at_fold: bool) -> Self {
        let all = analysis::equilibria(p);
        let mut centres: Vec<f64> = Vec::new();
        let mut saddle = None;
        let mut centre_saddle = None;
        if at_fold {
            centre_saddle = Some(fold.x);
            centres.extend(
                all.iter()
                    .map(|e| e.x)
                    .filter(|x| (x - fold.x).abs() > 1e-3),
            );
        } else {
            for e in &all {
                match e.kind {
                    analysis::EquilibriumKind::Saddle => saddle = Some(e.x),
                    _ => centres.push(e.x),
                }
            }
        }
        Fig3Equilibria {
            all,
            centres,
            saddle,
            centre_saddle,
        }
    }
}

pub(super) fn fig3(fx: &mut Figures, fold: &analysis::Fold) -> Result<(), PaperError> {
    fx.progress("fig3a-c: Hamiltonian level curves through the centre-saddle bifurcation");
    let panels = [
        Fig3Panel {
            stem: "fig3a",
            id: "Fig. 3a",
            alpha: 0.4,
            at_fold: false,
            paper: "two centres (black) and a saddle (green) joined by two homoclinic orbits",
        },
        Fig3Panel {
            stem: "fig3b",
            id: "Fig. 3b",
            alpha: fold.value,
            at_fold: true,
            paper: "alpha = 0.4955: the centre-saddle point (blue) on one homoclinic orbit",
        },
        Fig3Panel {
            stem: "fig3c",
            id: "Fig. 3c",
            alpha: 0.55,
            at_fold: false,
            paper: "alpha = 0.55: the homoclinic orbit has vanished, one centre",
        },
    ];
    for panel in &panels {
        fig3_panel(fx, panel, fold)?;
    }
    Ok(())
}

/// Draws one panel of Fig. 3 and adds its entry.
fn fig3_panel(
    fx: &mut Figures,
    panel: &Fig3Panel,
    fold: &analysis::Fold,
) -> Result<(), PaperError> {
    let alpha = panel.alpha;
    let p = Params {
        alpha,
        mu_k: 0.1,
        v0: 1.0,
        c: 0.0,
        f: 0.0,
        ..Params::default()
    };
    let h = |x: f64| analysis::hamiltonian(&p, x, 0.0);
    let eqs = Fig3Equilibria::of(&p, fold, panel.at_fold);
    let mut csv = Csv::new("kind,energy,curve,x,y");
    let curves = level_curve_rows(&mut csv, &h, &fig3_levels(&p, &h, &eqs), p.v0);
    let marks = equilibrium_marks(&mut csv, &h, &eqs);
    let title = format!(
        "{}: level curves of H (eq. 15), alpha = {alpha:.4}, mu_k = 0.1, v0 = 1",
        panel.id
    );
    let csv_name = fx.csv(panel.stem, &csv)?;
    let png_name = fx.png(panel.stem, |path, o| {
        plot::phase_portrait(path, o, &title, &curves, &marks, Some(p.v0))
    })?;
    fx.entry(
        panel.id,
        &format!("centre-saddle bifurcation, alpha = {alpha:.4}"),
        vec![png_name, csv_name],
        &format!("alpha = {alpha}, mu_k = 0.1, g1 = 2, v0 = 1 (curves cut at x' = v0, where eq. 14 stops holding)"),
        panel.paper,
        fig3_found(&eqs, fold, &h),
    );
    Ok(())
}

/// The energies Fig. 3 draws level curves at, each named "level" or
/// "homoclinic": two inside each centre's well below the separatrix, the
/// separatrix, three above it; with no separatrix, five over the one well.
fn fig3_levels(
    p: &Params,
    h: &dyn Fn(f64) -> f64,
    eqs: &Fig3Equilibria,
) -> Vec<(&'static str, f64)> {
    let h_min = eqs
        .centres
        .iter()
        .map(|&x| h(x))
        .fold(f64::INFINITY, f64::min);
    let sep = eqs.saddle.or(eqs.centre_saddle).map(h);
    let top = h_min + 0.5 * p.v0 * p.v0 * 1.15;
    let mut levels: Vec<(&str, f64)> = Vec::new();
    if let Some(hs) = sep {
        for &c in &eqs.centres {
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
    levels
}

/// The level curves of H at `levels` over x in [-3, 3]: their points as
/// CSV rows, and as curves cut at x' = `v0` (homoclinic ones red).
fn level_curve_rows(
    csv: &mut Csv,
    h: &dyn Fn(f64) -> f64,
    levels: &[(&str, f64)],
    v0: f64,
) -> Vec<Curve> {
    let mut curves = Vec::new();
    for (i, &(kind, e)) in levels.iter().enumerate() {
        let colour = if kind == "homoclinic" {
            Rgb::RED
        } else {
            Rgb(60, 60, 60)
        };
        for (j, c) in level_curves(h, e, (-3.0, 3.0), 2400)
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
                    if y <= v0 {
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
    curves
}

/// The equilibria as CSV rows and labelled marks: centres black, the
/// saddle green, the centre-saddle point blue.
fn equilibrium_marks(csv: &mut Csv, h: &dyn Fn(f64) -> f64, eqs: &Fig3Equilibria) -> Vec<Mark> {
    let centres = eqs
        .centres
        .iter()
        .map(|&c| ("centre", "centre", c, Rgb::BLACK));
    let saddle = eqs.saddle.map(|s| ("saddle", "saddle", s, SADDLE_GREEN));
    let merged = eqs
        .centre_saddle
        .map(|s| ("centre_saddle", "centre-saddle", s, Rgb::BLUE));
    let mut marks = Vec::new();
    for (kind, label, x, colour) in centres.chain(saddle).chain(merged) {
        csv.text(kind).num(h(x)).text("").num(x).num(0.0).end();
        marks.push(Mark {
            x,
            y: 0.0,
            label: Some(label.into()),
            colour,
            legend: None,
        });
    }
    marks
}

/// What the index says we found for one panel of Fig. 3.
fn fig3_found(eqs: &Fig3Equilibria, fold: &analysis::Fold, h: &dyn Fn(f64) -> f64) -> String {
    let n = eqs.all.len();
    let mut found = format!(
        "{} {}: {}.",
        n,
        if n == 1 { "equilibrium" } else { "equilibria" },
        eqs.all
            .iter()
            .map(|e| format!("{} at x = {:.5}", kind_name(e.kind), e.x))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if let Some(s) = eqs.saddle {
        let _ = write!(
            found,
            " Saddle level h0 = H(x0, 0) = {:.6}: its level curve is the pair of homoclinic loops (red).",
            h(s)
        );
    }
    if eqs.centre_saddle.is_some() {
        let _ = write!(
            found,
            " Drawn at our alpha* = {:.6} ({}): the saddle and the left centre merge at x = {:.5}; \
             the level through it (red) is the one homoclinic orbit.",
            fold.value,
            super::verdict::rounding_verdict("alpha*", fold.value, 0.4955, 4),
            fold.x
        );
    }
    if eqs.saddle.is_none() && eqs.centre_saddle.is_none() {
        found.push_str(" No saddle, no homoclinic orbit: every level curve is a closed orbit round the one centre.");
    }
    found
}
