//! Fig. 4-6 and the unforced phase planes: Hamiltonian levels, stick-slip orbits, pure-slip regions.

use super::*;

/// Gamma'_s (the left well's stick-slip orbit) and its slip level E'_s.
const GAMMA_PRIME_S: Rgb = Rgb(140, 80, 20);

/// x with V(x) = level between `a` (V < level) and `b` (V > level).
pub(super) fn solve_v(v: &dyn Fn(f64) -> f64, level: f64, a: f64, b: f64) -> f64 {
    bisect(&|x| v(x) - level, a, b)
}

/// The interval of the grid run of {V <= level} that holds `x_in`.
pub(super) fn component(v: &dyn Fn(f64) -> f64, level: f64, x_in: f64) -> (f64, f64) {
    let step = 1e-3;
    let walk = |dir: f64| {
        let mut a = x_in;
        for i in 1..=20_000 {
            let b = x_in + dir * step * f64::from(i);
            if v(b) > level {
                return solve_v(v, level, a, b);
            }
            a = b;
        }
        a
    };
    (walk(-1.0), walk(1.0))
}

/// The closed-form stick-slip orbit as a curve: slip on H~ = E from the
/// break-away point round to the return point, then the stick segment.
pub(super) fn orbit_curve(p: &Params, v: &dyn Fn(f64) -> f64, o: &StickSlipOrbit) -> Curve {
    let y = |x: f64| (2.0 * (o.energy - v(x)).max(0.0)).sqrt();
    let n = 400;
    let mut pts = Vec::new();
    let mut stuck = Vec::new();
    let mut push = |a: f64, b: f64, sign: f64, stick: bool, pts: &mut Vec<(f64, f64)>| {
        for x in linspace(a, b, n) {
            pts.push((x, if stick { p.v0 } else { sign * y(x) }));
            stuck.push(stick);
        }
    };
    push(o.x_end, o.x_slip_max, 1.0, false, &mut pts);
    push(o.x_slip_max, o.x_slip_min, -1.0, false, &mut pts);
    push(o.x_slip_min, o.x_start, 1.0, false, &mut pts);
    push(o.x_start, o.x_end, 1.0, true, &mut pts);
    Curve::new(pts).with_stuck(stuck)
}

/// One unforced case of Fig. 4-6: its parameters, energies and closed-form
/// stick-slip orbits.
struct Unforced {
    /// The figure's number.
    n: u32,
    p: Params,
    e: Energies,
    orbits: Vec<StickSlipOrbit>,
}

impl Unforced {
    /// V(x) = H(x, 0) - h0: the potential, zero at the saddle.
    fn v(&self, x: f64) -> f64 {
        analysis::hamiltonian(&self.p, x, 0.0) - self.e.h0
    }
}

pub(super) fn fig4_6(fx: &mut Figures) -> Result<(), PaperError> {
    let cases = [
        (
            4,
            0.9,
            "v0 = 0.9 > v0*: two families of periodic orbits inside the two asymmetric homoclinic orbits (E < 0), \
                  one outside (E > 0) whose outermost member is a stick-slip orbit (stick part green). Starts in chi_s1 \
                  (eq. 19, H~ <= E_b) stay on their pure-slip level; starts outside are attracted by Gamma_s (eq. 22). \
                  In (b) H~ is constant during pure slip (E <= E_b), E_s is the slip level and E_k (green) the stick stage of Gamma_s.",
        ),
        (
            5,
            0.5,
            "v0** < v0 = 0.5 < v0*: the left homoclinic orbit remains, the right one breaks; the unstable manifold of the \
                  saddle enters a stick-slip orbit in the right half plane. Starts in chi_s2 (eq. 27) stay in pure slip, \
                  others (except the saddle's stable manifold) are attracted by Gamma_s.",
        ),
        (
            6,
            0.2,
            "v0 = 0.2 < v0**: both homoclinic orbits break; starts in chi_s3 (eq. 28) stay in pure slip, others are \
                  attracted by a right (Gamma_s, eq. 22) or a left (Gamma'_s, eq. 30) stick-slip orbit; (b) adds E'_b, E'_s, E'_k.",
        ),
    ];
    for (n, v0, paper) in cases {
        fx.progress(&format!("fig{n}a, fig{n}b: unforced stick-slip, v0 = {v0}"));
        let p = Params::unforced(v0);
        let e = analysis::energies(&p).map_err(PaperError::runtime)?;
        let orbits = analysis::stick_slip_orbits(&p).map_err(PaperError::runtime)?;
        let case = Unforced { n, p, e, orbits };
        fig_unforced_a(fx, &case, paper)?;
        fig_unforced_b(fx, &case)?;
    }
    Ok(())
}

/// The name of the stick-slip orbit of a well.
fn orbit_name(w: analysis::Well) -> &'static str {
    match w {
        analysis::Well::Right => "Gamma_s",
        analysis::Well::Left => "Gamma'_s",
    }
}

/// The pure-slip bound of the left well (eq. 19, 27, 28).
pub(super) fn left_bound(e: &Energies) -> f64 {
    match e.region {
        PureSlipRegion::ChiS1 => e.e_b,
        PureSlipRegion::ChiS2 => 0.0,
        PureSlipRegion::ChiS3 => e.e_b_prime,
    }
}

pub(super) fn region_name(r: PureSlipRegion) -> &'static str {
    match r {
        PureSlipRegion::ChiS1 => "chi_s1",
        PureSlipRegion::ChiS2 => "chi_s2",
        PureSlipRegion::ChiS3 => "chi_s3",
    }
}

/// A simulated start of Fig. 4a-6a as drawn and reported.
struct Simulated {
    curve: Curve,
    mark: Mark,
    /// Its line in the index.
    line: String,
}

/// Fig. na: the boundary of chi_s, simulated starts in and outside it and
/// the closed-form stick-slip orbits in the phase plane.
fn fig_unforced_a(fx: &mut Figures, case: &Unforced, paper: &str) -> Result<(), PaperError> {
    let (n, p) = (case.n, &case.p);
    let sched = Schedule::new(400, 0, 25);
    let stepper = Stepper::new(p, &sched);
    let mut csv = Csv::new("curve,t,x,y,mode");
    let mut found = case.energies_text();
    // Boundary of chi_s (grey) and the closed-form orbits (black).
    let mut curves = case.chi_boundary(&mut csv);
    let closed = case.closed_orbits(&mut csv);
    let mut marks = Vec::new();
    for (i, &start) in case.starts().iter().enumerate() {
        let s = case.simulate(&stepper, &mut csv, i, start);
        curves.push(s.curve);
        marks.push(s.mark);
        found.push_str(&s.line);
    }
    // The closed forms on top of the trajectories that end on them.
    curves.extend(closed);
    let id = format!("Fig. {n}a");
    let title = format!(
        "{id}: phase portrait, alpha 0.4, v0 = {}, mu_s 0.1, mu_k 0.05, c = f = 0",
        p.v0
    );
    let stem = format!("fig{n}a");
    let csv_name = fx.csv(&stem, &csv)?;
    let png_name = fx.png(&stem, |path, o| {
        plot::phase_portrait(path, o, &title, &curves, &marks, Some(p.v0))
    })?;
    fx.entry(
        &id,
        &format!("phase portrait, v0 = {}", p.v0),
        vec![png_name, csv_name],
        &format!(
            "alpha = 0.4, g1 = 2, mu_s = 0.1, mu_k = 0.05, v0 = {}, c = f = 0; the PNG draws the starts inside chi_s once round (the CSV holds all 25 periods)",
            p.v0
        ),
        paper,
        found,
    );
    Ok(())
}

impl Unforced {
    /// Starts inside chi_s: at rest halfway up each well towards its bound;
    /// outside: Fig. 7's p0 = (-1.5, 0), a far start on the right, one above
    /// the belt.
    fn starts(&self) -> Vec<(f64, f64)> {
        let e = &self.e;
        let v = |x: f64| self.v(x);
        let mut starts: Vec<(f64, f64)> = Vec::new();
        let right_level = v(e.x2) + 0.5 * (e.e_b - v(e.x2));
        starts.push((solve_v(&v, right_level, e.x2, e.x2 + 4.0), 0.0));
        let left_level = v(e.x1) + 0.5 * (left_bound(e) - v(e.x1));
        starts.push((solve_v(&v, left_level, e.x1 - 4.0, e.x1), 0.0));
        starts.extend([(-1.5, 0.0), (2.0, 0.0), (0.3, self.p.v0 + 0.4)]);
        starts
    }

    /// The equilibria, energies and stick segments of the closed forms, for
    /// the index.
    fn energies_text(&self) -> String {
        let e = &self.e;
        let mut found = format!(
            "Equilibria x1 = {:.5} (centre), x0 = {:.5} (saddle), x2 = {:.5} (centre); h0 = {:.6}; v0* = {:.5}, v0** = {:.5}, \
             so v0 = {} lies in {}. E_b = {:.6}, E'_b = {:.6}; Gamma_s: E_s = {:.6}, stick on [x_r1, x_r2] = [{:.5}, {:.5}]",
            e.x1,
            e.x0,
            e.x2,
            e.h0,
            e.v0_star,
            e.v0_star2,
            self.p.v0,
            region_name(e.region),
            e.e_b,
            e.e_b_prime,
            e.e_s,
            e.x_r1,
            e.x_r2
        );
        if let (Some(es), Some(l1), Some(l2)) = (e.e_s_prime, e.x_l1, e.x_l2) {
            let _ = write!(
                found,
                "; Gamma'_s: E'_s = {es:.6}, stick on [x_l1, x_l2] = [{l1:.5}, {l2:.5}]"
            );
        }
        found.push_str(
            ".\n\nSimulated starts (f64 reference, 400 steps per 2 pi / 1.08, 25 periods):\n\n",
        );
        found
    }

    /// The boundary of the pure-slip region chi_s as grey curves, their
    /// points as CSV rows.
    fn chi_boundary(&self, csv: &mut Csv) -> Vec<Curve> {
        let e = &self.e;
        let v = |x: f64| self.v(x);
        let bound = |level: f64, keep: &dyn Fn(f64) -> bool| -> Vec<Curve> {
            level_curves(&v, level, (-4.0, 4.0), 3000)
                .into_iter()
                .map(|c| {
                    Curve::new(
                        c.into_iter()
                            .map(|(x, y)| {
                                if keep(x) {
                                    (x, y)
                                } else {
                                    (f64::NAN, f64::NAN)
                                }
                            })
                            .collect(),
                    )
                    .with_colour(Rgb(150, 150, 150))
                })
                .collect()
        };
        let mut chi = match e.region {
            PureSlipRegion::ChiS1 => bound(e.e_b, &|_| true),
            _ => {
                let mut c = bound(left_bound(e), &|x| x <= e.x0);
                c.extend(bound(e.e_b, &|x| x > e.x0));
                c
            }
        };
        if let Some(first) = chi.first_mut() {
            first.label = Some(format!("boundary of {}", region_name(e.region)));
        }
        for (i, c) in chi.iter().enumerate() {
            for &(x, y) in c.points.iter().filter(|q| q.0.is_finite()) {
                csv.text(&format!("chi_s_boundary_{i}"))
                    .num(f64::NAN)
                    .num(x)
                    .num(y)
                    .text("")
                    .end();
            }
        }
        chi
    }

    /// The closed-form stick-slip orbits as black curves, their points as
    /// CSV rows.
    fn closed_orbits(&self, csv: &mut Csv) -> Vec<Curve> {
        let v = |x: f64| self.v(x);
        let mut closed = Vec::new();
        for o in &self.orbits {
            let name = orbit_name(o.well);
            // Gamma_s black, Gamma'_s dark brown: two orbits, two colours.
            let colour = match o.well {
                analysis::Well::Right => Rgb::BLACK,
                analysis::Well::Left => GAMMA_PRIME_S,
            };
            let c = orbit_curve(&self.p, &v, o)
                .with_colour(colour)
                .with_label(format!("{name} (closed form)"));
            for (&(x, y), &s) in c.points.iter().zip(&c.stuck) {
                csv.text(name)
                    .num(f64::NAN)
                    .num(x)
                    .num(y)
                    .text(if s { "stick" } else { "slip-" })
                    .end();
            }
            closed.push(c);
        }
        closed
    }

    /// Start `i` at `(x0, y0)` on the f64 reference: its trajectory as CSV
    /// rows, its curve (once round for a closed pure-slip orbit: retraced, it
    /// frays), its mark and its line in the index.
    fn simulate(
        &self,
        stepper: &Stepper,
        csv: &mut Csv,
        i: usize,
        (x0, y0): (f64, f64),
    ) -> Simulated {
        let p = &self.p;
        let inside = self.e.contains_pure_slip(p, x0, y0);
        let mut r = stepper.run(
            LaneState::start(p, x0, y0),
            LaneOptions {
                trajectory: true,
                lyapunov: false,
                sequence: false,
            },
        );
        let tr = r.trajectory.take().unwrap_or_default();
        let name = format!("P{}", i + 1);
        for q in &tr {
            csv.text(&name)
                .num(q.t)
                .num(q.x)
                .num(q.y)
                .text(q.mode.name())
                .end();
        }
        let colour = trajectory_colour(i);
        let label = format!(
            "{name} = {}, {} chi_s",
            pt((x0, y0)),
            if inside { "in" } else { "outside" }
        );
        let once = if inside { first_return(&tr) } else { tr.len() };
        let line = format!(
            "- {name} = {} ({} chi_s): {}; status {}\n",
            pt((x0, y0)),
            if inside { "inside" } else { "outside" },
            self.fate(&r, &tr, (x0, y0)),
            r.final_state.status
        );
        Simulated {
            curve: portrait_curve(&tr[..once], (0.004, 0.002))
                .with_colour(colour)
                .with_label(label),
            mark: Mark {
                x: x0,
                y: y0,
                label: Some(name),
                colour,
                legend: None,
            },
            line,
        }
    }

    /// Where a simulated start ends: on which closed-form orbit, stuck, or
    /// in pure slip on its energy level.
    fn fate(&self, r: &LaneResult, tr: &[TrajectoryPoint], (x0, y0): (f64, f64)) -> String {
        let v = |x: f64| self.v(x);
        match r.last_stick {
            Some((a, b)) => {
                let best = self.orbits.iter().min_by(|o, q| {
                    let d = |o: &&StickSlipOrbit| (o.x_start - a).abs() + (o.x_end - b).abs();
                    d(o).total_cmp(&d(q))
                });
                match best {
                    Some(o) => format!(
                        "ends on {} (last stick on [{a:.6}, {b:.6}]; closed form [{:.6}, {:.6}], differences {:.1e}, {:.1e})",
                        orbit_name(o.well),
                        o.x_start,
                        o.x_end,
                        (a - o.x_start).abs(),
                        (b - o.x_end).abs()
                    ),
                    None => format!("sticks on [{a:.6}, {b:.6}] (no closed-form orbit to compare)"),
                }
            }
            None if tr.iter().any(|q| q.mode == Mode::Stick) => {
                "sticks, but never breaks away again".to_string()
            }
            None => {
                let e0 = v(x0) + 0.5 * y0 * y0;
                let drift = tr
                    .iter()
                    .map(|q| (v(q.x) + 0.5 * q.y * q.y - e0).abs())
                    .fold(0.0, f64::max);
                let above = tr.iter().any(|q| q.mode != Mode::SlipMinus);
                format!(
                    "pure slip{} on H~ = {e0:.6} (largest drift of H~ over the run {drift:.1e})",
                    if above {
                        " (leaves x' < v0!)"
                    } else {
                        ", never reaches x' = v0,"
                    }
                )
            }
        }
    }

    /// The levels of Fig. nb: E_b (and E'_b for chi_s3), and per orbit its
    /// slip level and its stick energy E_k over the stick segment.
    fn energy_levels(&self) -> Result<Vec<EnergyLevel>, PaperError> {
        let (p, e) = (&self.p, &self.e);
        let v = |x: f64| self.v(x);
        let mut levels = Vec::new();
        // One colour per level name in every panel (4b, 5b, 6b): E_b black,
        // E'_b purple, E_s red, E'_s brown as Gamma'_s in the portrait.
        let flat = |label: &str, level: f64, (a, b): (f64, f64)| EnergyLevel {
            label: format!("{label} = {level:.4}"),
            points: vec![(a, level), (b, level)],
            colour: Some(match label {
                "E_b" => Rgb::BLACK,
                "E'_b" => Rgb(140, 60, 180),
                "E_s" => Rgb::RED,
                _ => GAMMA_PRIME_S,
            }),
        };
        levels.push(flat("E_b", e.e_b, component(&v, e.e_b, e.x2)));
        if e.region == PureSlipRegion::ChiS3 {
            levels.push(flat("E'_b", e.e_b_prime, component(&v, e.e_b_prime, e.x1)));
        }
        for o in &self.orbits {
            let right = o.well == analysis::Well::Right;
            let (es, ek) = if right {
                ("E_s", "E_k")
            } else {
                ("E'_s", "E'_k")
            };
            levels.push(flat(es, o.energy, (o.x_slip_min, o.x_slip_max)));
            let mut stick = Vec::new();
            for x in linspace(o.x_start, o.x_end, 100) {
                stick.push((
                    x,
                    analysis::stick_energy(p, x).map_err(PaperError::runtime)?,
                ));
            }
            levels.push(EnergyLevel {
                label: format!("{ek} (stick, x in [{:.3}, {:.3}])", o.x_start, o.x_end),
                points: stick,
                colour: Some(Rgb::STICK_GREEN),
            });
        }
        Ok(levels)
    }

    /// What the index says we found for Fig. nb.
    fn levels_found(&self) -> Result<String, PaperError> {
        let (p, e) = (&self.p, &self.e);
        // E_k equals E_s at both ends of the stick segment and dips inside it.
        let ek_min = linspace(e.x_r1, e.x_r2, 200)
            .into_iter()
            .map(|x| analysis::stick_energy(p, x))
            .try_fold(f64::INFINITY, |m, r| r.map(|v| m.min(v)))
            .map_err(PaperError::runtime)?;
        // E_k at the stick segment's ends against E_s: the closed forms'
        // own check, printed rather than asserted.
        let end_gap = [e.x_r1, e.x_r2]
            .into_iter()
            .map(|x| analysis::stick_energy(p, x).map(|ek| (ek - e.e_s).abs()))
            .try_fold(0.0f64, |m, r| r.map(|d| m.max(d)))
            .map_err(PaperError::runtime)?;
        let meets = if end_gap < 1e-9 {
            format!("meets E_s at both ends (to {end_gap:.1e})")
        } else {
            format!("misses E_s at an end by {end_gap:.1e}")
        };
        let mut found = format!(
            "V(x) has minima V(x1) = {:.6}, V(x2) = {:.6} and the saddle maximum V(x0) = 0. E_b = {:.6}, E_s = {:.6} \
             (E_s {} E_b by {:.2e}); E_k = v0^2/2 + V(x) over [x_r1, x_r2] {meets} and dips to {:.6} inside.",
            self.v(e.x1),
            self.v(e.x2),
            e.e_b,
            e.e_s,
            if e.e_s > e.e_b { ">" } else { "<=" },
            (e.e_s - e.e_b).abs(),
            ek_min
        );
        if let (Some(es), Some(l1), Some(l2)) = (e.e_s_prime, e.x_l1, e.x_l2) {
            let _ = write!(
                found,
                " E'_b = {:.6}, E'_s = {es:.6}, E'_k over [x_l1, x_l2] = [{l1:.5}, {l2:.5}].",
                e.e_b_prime
            );
        }
        Ok(found)
    }
}

/// Fig. nb: the Hamiltonian levels over the potential V(x).
fn fig_unforced_b(fx: &mut Figures, case: &Unforced) -> Result<(), PaperError> {
    let (n, p, e) = (case.n, &case.p, &case.e);
    let lo = case
        .orbits
        .iter()
        .map(|o| o.x_slip_min)
        .fold(e.x1, f64::min)
        - 0.25;
    let hi = case
        .orbits
        .iter()
        .map(|o| o.x_slip_max)
        .fold(e.x2, f64::max)
        + 0.25;
    let xs = linspace(lo, hi, 1200);
    let vs: Vec<f64> = xs.iter().map(|&x| case.v(x)).collect();
    let levels = case.energy_levels()?;
    let mut csv = Csv::new("series,x,value");
    for (&x, &vx) in xs.iter().zip(&vs) {
        csv.text("V").num(x).num(vx).end();
    }
    for l in &levels {
        let name = l.label.split(' ').next().unwrap_or("level");
        for &(x, y) in &l.points {
            csv.text(name).num(x).num(y).end();
        }
    }
    let id = format!("Fig. {n}b");
    let stem = format!("fig{n}b");
    let title = format!("{id}: H~(x, x') levels over V(x), v0 = {}", p.v0);
    let csv_name = fx.csv(&stem, &csv)?;
    let png_name = fx.png(&stem, |path, o| {
        plot::energy_curves(path, o, &title, &xs, &vs, &levels)
    })?;
    fx.entry(
        &id,
        &format!("Hamiltonian levels and V(x), v0 = {}", p.v0),
        vec![png_name, csv_name],
        &format!("alpha = 0.4, g1 = 2, mu_s = 0.1, mu_k = 0.05, v0 = {}, c = f = 0", p.v0),
        "V(x) (blue) is an asymmetric double well (centres at its minima, the saddle at its local maximum); \
         H~ stays constant during pure slip for E <= E_b; E_s is the slip stage and E_k (green) the stick stage of Gamma_s \
         (and E'_b, E'_s, E'_k for Gamma'_s at v0 = 0.2).",
        case.levels_found()?,
    );
    Ok(())
}
