//! Fig. 10 and 11: the stick region of the forced system, its boundaries and topology.

use super::*;

/// The boundary curves L1, L2 (eq. 45, 46) over one period as (x, t)
/// curves: t = acos(L(x) / f) / w and its mirror T - t, per x-interval
/// where |L(x)| <= f. The two branches join where L = -f (t = T/2) and
/// are left apart where L = +f (t = 0 and T: the seam of the cylinder).
pub(super) fn boundary_curves(p: &Params, range: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let period = std::f64::consts::TAU / p.w;
    let xs = linspace(range.0, range.1, 4000);
    let mut out = Vec::new();
    for sign in [1.0, -1.0] {
        // L(x) = c v0 + x (1 - 1/r) +- mu_s fn(x): the forcing value q on the boundary.
        let u = |x: f64| {
            (p.c * p.v0 + model::restoring_force(p, x) + sign * p.mu_s * model::normal_force(p, x))
                / p.f
        };
        let us: Vec<f64> = xs.iter().map(|&x| u(x)).collect();
        let mut i = 0;
        while i < xs.len() {
            if us[i].abs() > 1.0 {
                i += 1;
                continue;
            }
            let a = i;
            while i < xs.len() && us[i].abs() <= 1.0 {
                i += 1;
            }
            // Exact ends where |u| = 1, and whether each end joins the branches.
            let end = |inside: usize, outside: usize| {
                let s = us[outside].signum();
                let x = bisect(&|x| u(x) - s, xs[inside], xs[outside]);
                (x, s < 0.0)
            };
            let lo = (a > 0).then(|| end(a, a - 1));
            let hi = (i < xs.len()).then(|| end(i - 1, i));
            let mut run: Vec<f64> = lo.iter().map(|e| e.0).collect();
            run.extend_from_slice(&xs[a..i]);
            run.extend(hi.iter().map(|e| e.0));
            let t = |x: f64| u(x).clamp(-1.0, 1.0).acos() / p.w;
            let first: Vec<(f64, f64)> = run.iter().map(|&x| (x, t(x))).collect();
            let second: Vec<(f64, f64)> = run.iter().map(|&x| (x, period - t(x))).collect();
            let joins = (lo.is_some_and(|e| e.1), hi.is_some_and(|e| e.1));
            let rev = |v: &[(f64, f64)]| v.iter().rev().copied().collect::<Vec<_>>();
            match joins {
                (true, true) => {
                    let mut c = first.clone();
                    c.extend(rev(&second));
                    c.push(first[0]);
                    out.push(c);
                }
                (true, false) => {
                    let mut c = rev(&first);
                    c.extend(second);
                    out.push(c);
                }
                (false, true) => {
                    let mut c = first;
                    c.extend(rev(&second));
                    out.push(c);
                }
                (false, false) => {
                    out.push(first);
                    out.push(second);
                }
            }
        }
    }
    out
}

pub(super) fn topology_text(r: &analysis::SlidingRegionReport) -> String {
    format!(
        "{} part(s), {} winding strip(s), {} crossing oval(s), {} crossing band(s); x in [{:.4}, {:.4}]; {:.1}% of the grid",
        r.components,
        r.strips,
        r.holes,
        r.crossing_bands,
        r.x_min,
        r.x_max,
        100.0 * r.area_fraction
    )
}

/// The forcing amplitudes of Fig. 10a-f.
const FIG10_F: [f64; 6] = [0.0, 0.05, 0.1, 0.5342, 0.5535, 0.6];

/// One forcing period of `p`: the t range of every sliding-region panel.
fn forcing_period(p: &Params) -> f64 {
    std::f64::consts::TAU / p.w
}

/// The roots of L1 (eq. 45) and L2 (eq. 46) in `range` at 361 times over
/// one period of `p`, as CSV rows `t,boundary,x`, after `f` when given.
fn boundary_rows(csv: &mut Csv, p: &Params, range: (f64, f64), f: Option<f64>) {
    for t in linspace(0.0, forcing_period(p), 361) {
        let (l1, l2) = analysis::sliding_boundaries(p, t, range);
        for (name, roots) in [("L1", l1), ("L2", l2)] {
            for x in roots {
                if let Some(f) = f {
                    csv.num(f);
                }
                csv.num(t).text(name).num(x).end();
            }
        }
    }
}

/// A sliding-region PNG: the stick region of a case sampled on an (x, t)
/// grid over one period, curves over it.
struct RegionPanel<'a> {
    stem: &'a str,
    title: &'a str,
    /// The x range.
    range: (f64, f64),
    /// Samples in x and in t.
    grid: (usize, usize),
    overlays: &'a [Curve],
}

/// Draws `panel` for the stick region of `p`; returns the file name.
fn region_png(fx: &Figures, panel: &RegionPanel, p: &Params) -> Result<String, PaperError> {
    let (nx, nt) = panel.grid;
    let inside = analysis::sliding_region_mask(p, panel.range, nx, nt);
    let region = plot::SlidingRegion {
        x_range: panel.range,
        t_range: (0.0, forcing_period(p)),
        nx,
        nt,
        inside: &inside,
        overlays: panel.overlays,
    };
    fx.png(panel.stem, |path, o| {
        plot::sliding_region(path, o, panel.title, &region)
    })
}

pub(super) fn fig10_11(fx: &mut Figures) -> Result<(), PaperError> {
    fx.progress("fig10a-f, fig11: sliding regions and their transitions");
    let base = Params::fig12(0.0);
    let grid = SlidingGrid::default();
    let transitions = analysis::sliding_region_transitions(&base, 0.0, 0.7, 0.01, 1e-6, &grid)
        .map_err(PaperError::runtime)?;
    let critical = analysis::sliding_critical_amplitudes(&base, (grid.x_min, grid.x_max));
    let mut found = String::from(
        "| f | shape of the stick region (grid 1200 x 720 over x in [-3, 3], one period) |\n|---|---|\n",
    );
    for (k, &f) in FIG10_F.iter().enumerate() {
        let shape = fig10_panel(fx, k, f, &grid, &transitions)?;
        let _ = writeln!(found, "| {f} | {shape} |");
    }
    found.push_str(&transitions_table(&transitions, &critical));
    fx.entry(
        "Fig. 10",
        "where the sliding region changes shape",
        Vec::new(),
        "as Fig. 10a-f, f scanned over [0, 0.7] in steps of 0.01",
        "Three strips (f = 0) bend (0.05), join into one multiply connected region with crossing ovals (0.1), \
         the ovals grow and the region becomes one ribbon (0.5342, 0.5535, 0.6); the paper's panels sit close to \
         the changes (expected at f = 0.066907, 0.086107, 0.534260, 0.553460).",
        found,
    );
    fig11(fx)
}

/// Fig. 10a-f, panel `k` at forcing amplitude `f`: draws it and adds its
/// entry; returns the shape of its stick region in words.
fn fig10_panel(
    fx: &mut Figures,
    k: usize,
    f: f64,
    grid: &SlidingGrid,
    transitions: &[analysis::SlidingTransition],
) -> Result<String, PaperError> {
    let p = Params::fig12(f);
    let letter = (b'a' + k as u8) as char;
    let stem = format!("fig10{letter}");
    let range = (-2.0, 2.0);
    let mut csv = Csv::new("t,boundary,x");
    boundary_rows(&mut csv, &p, range, None);
    let title = format!("Fig. 10{letter}: stick region in (x, t), f = {f}");
    let panel = RegionPanel {
        stem: &stem,
        title: &title,
        range,
        grid: (800, 400),
        overlays: &[],
    };
    let csv_name = fx.csv(&stem, &csv)?;
    let png_name = region_png(fx, &panel, &p)?;
    let topo = analysis::sliding_region_topology(&p, grid.nx, grid.nt, (grid.x_min, grid.x_max))
        .map_err(PaperError::runtime)?;
    let mut found = format!(
        "{}; {}",
        topology_text(&topo),
        super::verdict::region_verdict(&fig10_claim(k), topo.components, topo.holes)
    );
    if let Some(t) = transitions
        .iter()
        .min_by(|a, b| (a.f - f).abs().total_cmp(&(b.f - f).abs()))
        && (t.f - f).abs() < 0.01
    {
        let _ = write!(
            found,
            ". The nearest change of shape is at f = {:.6} ({} part(s), {} oval(s) below; {} part(s), {} oval(s) above): \
             this panel sits {:.1e} {} it.",
            t.f,
            t.below.components,
            t.below.holes,
            t.above.components,
            t.above.holes,
            (t.f - f).abs(),
            if f < t.f { "below" } else { "above" }
        );
    }
    fx.entry(
        &format!("Fig. 10{letter}"),
        &format!("sliding region, f = {f}"),
        vec![png_name, csv_name],
        &format!("alpha 0.4, v0 0.2, g1 2, w 1.08, mu_s 0.1, c 0.048, f = {f}; grey: Sigma_s (eq. 41), CSV: roots of L1 (eq. 45) and L2 (eq. 46) at 361 times"),
        fig10_paper(k),
        found,
    );
    Ok(topology_text(&topo))
}

/// What the paper claims of Fig. 10's panel `k`, as the verdict reads it:
/// three separate strips (a, b), one region with crossing ovals (c), one
/// region (d, e, as the ovals grow and vanish), one ribbon without ovals (f).
fn fig10_claim(k: usize) -> super::verdict::RegionClaim {
    let (parts, ovals) = match k {
        0 | 1 => (3, Some(false)),
        2 => (1, Some(true)),
        3 | 4 => (1, None),
        _ => (1, Some(false)),
    };
    super::verdict::RegionClaim { parts, ovals }
}

/// What the paper says of Fig. 10's panel `k`.
fn fig10_paper(k: usize) -> &'static str {
    match k {
        0 => "f = 0: three separate parallel strips.",
        1 => "f = 0.05: the strips bend but stay separate.",
        2 => {
            "f = 0.1: the strips join into one multiply connected region with irregular white ovals (crossing regions)."
        }
        3 | 4 => {
            "The ovals grow with f; the region becomes a single ribbon-like strip (Fig. 10d-f)."
        }
        _ => "f = 0.6: a single ribbon.",
    }
}

/// The shape changes found on the grid, each beside the nearest closed-form
/// critical amplitude, as a markdown table.
fn transitions_table(
    transitions: &[analysis::SlidingTransition],
    critical: &[analysis::CriticalAmplitude],
) -> String {
    let mut found = String::from(
        "\nShape changes on f in [0, 0.7] (grid topology, bisected to 1e-6), and the nearest closed-form critical amplitude (extremum of L1 or L2 meeting q = +-f):\n\n| f (grid) | below | above | closed form | extremum |\n|---|---|---|---|---|\n",
    );
    for t in transitions {
        let near = critical
            .iter()
            .min_by(|a, b| (a.f - t.f).abs().total_cmp(&(b.f - t.f).abs()));
        let shape = |r: &analysis::SlidingRegionReport| {
            format!("{} part(s), {} oval(s)", r.components, r.holes)
        };
        let _ = writeln!(
            found,
            "| {:.6} | {} | {} | {} | {} |",
            t.f,
            shape(&t.below),
            shape(&t.above),
            near.map_or("-".into(), |c| format!("{:.6}", c.f)),
            near.map_or("-".into(), |c| format!(
                "{} {} at x = {:.4}",
                c.boundary, c.extremum, c.x
            ))
        );
    }
    found
}

/// Fig. 11: the boundaries for f = 1, 2, 4 overlaid on the stick region of
/// f = 1.
fn fig11(fx: &mut Figures) -> Result<(), PaperError> {
    let range11 = (-6.0, 6.0);
    let mut csv = Csv::new("f,t,boundary,x");
    let mut overlays = Vec::new();
    let mut found = String::new();
    let mut shapes = Vec::new();
    for (f, colour, name) in [
        (1.0, Rgb::BLACK, "black"),
        (2.0, Rgb::RED, "red"),
        (4.0, Rgb::BLUE, "blue"),
    ] {
        let p = Params::fig12(f);
        boundary_rows(&mut csv, &p, range11, Some(f));
        for (i, c) in boundary_curves(&p, range11).into_iter().enumerate() {
            let mut curve = Curve::new(c).with_colour(colour);
            if i == 0 {
                curve = curve.with_label(format!("f = {f} (L1, L2)"));
            }
            overlays.push(curve);
        }
        let topo = analysis::sliding_region_topology(&p, 1200, 720, range11)
            .map_err(PaperError::runtime)?;
        let _ = writeln!(found, "- f = {f} ({name}): {}", topology_text(&topo));
        shapes.push((
            f,
            topo.components,
            topo.area_fraction,
            topo.x_max - topo.x_min,
        ));
    }
    // Grey: the stick region of f = 1, for orientation.
    let panel = RegionPanel {
        stem: "fig11",
        title: "Fig. 11: boundaries L1, L2 for f = 1 (black, region grey), 2 (red), 4 (blue)",
        range: range11,
        grid: (1200, 400),
        overlays: &overlays,
    };
    let csv_name = fx.csv("fig11", &csv)?;
    let png_name = region_png(fx, &panel, &Params::fig12(1.0))?;
    let _ = write!(
        found,
        "\n{} Its boundaries are the curves f cos(w t) = L1,2(x).",
        super::verdict::ribbon_sentence(&shapes)
    );
    fx.entry(
        "Fig. 11",
        "sliding regions for large f",
        vec![png_name, csv_name],
        "as Fig. 10, f = 1, 2, 4, x in [-6, 6]; CSV: roots of L1, L2 at 361 times per f",
        "As f increases the ribbon-like strip involutes into a narrowed, fluctuating sliding region (f = 1 black, 2 red, 4 blue).",
        found,
    );
    Ok(())
}
