//! The attractor atlas (SPEC section 10) through the library: coexisting
//! attractors near f = 0.373 with their basin fractions, the basin map's
//! two attractors at f = 0.06 with its fractions, ids that persist along
//! branches and through a period doubling, the same atlas however the lanes
//! are chunked, random starts, and GPU against the CPU reference.

mod common;

use sdsweep::atlas::{Atlas, AtlasSpec, AtlasValue, DEFAULT_MATCH_DISTANCE, Direction, Starts};
use sdsweep::classify::labels::{AttractorKind, DEFAULT_MATCH_TOLERANCE};
use sdsweep::engine::Selected;
use sdsweep::integrate::Schedule;
use sdsweep::model::{Param, Params};
use sdsweep::sweep::{CpuEngine, Precision};

fn cpu() -> Selected {
    Selected {
        engine: Box::new(CpuEngine),
        precision: Precision::F64,
        backend: "cpu",
        precision_reason: "asked",
    }
}

fn spec(values: Vec<f64>, starts: Starts) -> AtlasSpec {
    AtlasSpec {
        params: Params::fig12(0.0),
        param: Param::F,
        values,
        starts,
        schedule: Schedule::default(),
        p_max: 50,
        match_tol: DEFAULT_MATCH_TOLERANCE,
        match_distance: DEFAULT_MATCH_DISTANCE,
        direction: Direction::Up,
    }
}

fn grid(nx: usize, ny: usize) -> Starts {
    Starts::Grid {
        x: common::grid(-2.0, 2.0, nx, true),
        y: common::grid(-1.5, 1.5, ny, true),
    }
}

fn run(spec: &AtlasSpec, sel: &Selected, chunk: usize) -> Atlas {
    sdsweep::run::atlas(spec, sel, chunk).expect("the atlas runs")
}

/// Every share of a value: its attractors', then unsettled and lost.
fn total_share(v: &AtlasValue) -> f64 {
    let a: f64 = v.attractors.iter().map(|a| a.fraction(v.lanes).0).sum();
    a + sdsweep::atlas::share(v.unsettled, v.lanes).0 + sdsweep::atlas::share(v.lost, v.lanes).0
}

fn show(atlas: &Atlas) {
    for v in &atlas.values {
        for a in &v.attractors {
            let (p, se) = a.fraction(v.lanes);
            eprintln!(
                "f = {}: #{} {:?} P{} {p:.4} +- {se:.4} mult_max {:?}",
                v.value,
                a.id,
                a.kind,
                a.period,
                a.stability.as_ref().map(|s| s.mult_max)
            );
        }
        eprintln!(
            "f = {}: unsettled {}, lost {} of {}",
            v.value, v.unsettled, v.lost, v.lanes
        );
    }
}

#[test]
fn period_4_and_period_8_coexist_at_0_373_with_fractions_well_above_their_errors() {
    let s = spec(vec![0.373], grid(32, 24));
    let atlas = run(&s, &cpu(), usize::MAX);
    show(&atlas);
    let v = &atlas.values[0];
    assert_eq!(v.lanes, 32 * 24);
    for period in [4, 8] {
        let a = v
            .attractors
            .iter()
            .find(|a| a.kind == AttractorKind::Periodic && a.period == period)
            .unwrap_or_else(|| panic!("no period-{period} attractor"));
        let (p, se) = a.fraction(v.lanes);
        assert!(p > 10.0 * se && p > 0.2, "P{period}: {p} +- {se}");
        let st = a
            .stability
            .as_ref()
            .expect("a periodic attractor's multipliers");
        assert!(
            st.converged && st.mult_max < 1.0,
            "an attractor is stable: {st:?}"
        );
        assert!(st.sequence.contains("stick"), "{st:?}");
        assert_eq!(a.points.len(), period as usize);
    }
    assert!((total_share(v) - 1.0).abs() < 1e-12, "{}", total_share(v));
    // Both orbits stick once per cycle of the forcing they repeat after,
    // and the basins share a boundary, so the basin entropy is positive.
    let m = v.metrics.as_ref().expect("a grid has metrics");
    let e = m.entropy.as_ref().expect("entropy on a 32 x 24 grid");
    assert!(e.boundary_boxes > 0 && e.entropy > 0.1, "{e:?}");
}

#[test]
fn at_0_06_the_atlas_has_the_basin_maps_two_attractors_and_its_fractions() {
    let (nx, ny) = (16, 12);
    let s = spec(vec![0.06], grid(nx, ny));
    let atlas = run(&s, &cpu(), 50);
    let basin = sdsweep::sweep::maps::BasinSpec {
        params: Params::fig12(0.06),
        x: common::grid(-2.0, 2.0, nx, true),
        y: common::grid(-1.5, 1.5, ny, true),
        schedule: s.schedule,
        p_max: s.p_max,
        match_tol: s.match_tol,
    };
    let (labelling, _) = sdsweep::sweep::maps::basins_fractions(
        &CpuEngine,
        &basin.sweep(),
        Precision::F64,
        &cpu().tolerance(s.p_max),
        s.match_tol,
        64,
        |_| {},
    )
    .expect("the basin map runs");
    let v = &atlas.values[0];
    assert_eq!(labelling.attractors.len(), 2, "{labelling:?}");
    assert_eq!(v.attractors.len(), 2);
    let (fractions, lost) = labelling.fractions();
    for (a, (b, fb)) in v
        .attractors
        .iter()
        .zip(labelling.attractors.iter().zip(&fractions))
    {
        assert_eq!((a.kind, a.period, a.lanes), (b.kind, b.period, b.lanes));
        assert_eq!(a.fraction(v.lanes).0, *fb);
        assert_eq!(a.points, b.points);
    }
    assert_eq!((v.lost, v.unsettled), (0, 0));
    // The binomial error of a share p of n lanes: sqrt(p (1 - p) / n).
    for a in &v.attractors {
        let (p, se) = a.fraction(v.lanes);
        assert!((se - (p * (1.0 - p) / v.lanes as f64).sqrt()).abs() < 1e-15);
        assert!(se > 0.02 && se < 0.05, "{se}");
    }
    assert_eq!(lost, 0.0);
    // One P1 slides in the left well, the other sticks in the right one.
    let sticks: Vec<bool> = v
        .attractors
        .iter()
        .map(|a| a.stick_fraction > 0.0)
        .collect();
    assert!(
        sticks.contains(&true) && sticks.contains(&false),
        "{sticks:?}"
    );
    // The metrics are those of the basin map's labels.
    let m = sdsweep::atlas::ValueMetrics::of(&labelling.labels, nx, ny);
    assert_eq!(v.metrics.as_ref(), Some(&m));
}

/// The id of the attractor at `value` whose points lie within `d` of `z`.
fn id_near(atlas: &Atlas, value: usize, z: (f64, f64), d: f64) -> Option<(i32, u32)> {
    atlas.values[value].attractors.iter().find_map(|a| {
        a.points
            .iter()
            .any(|p| (p.0 - z.0).abs().max((p.1 - z.1).abs()) < d)
            .then_some((a.id, a.period))
    })
}

/// Which (value, label) pairs share an id: the branches, whatever the ids.
fn branches(atlas: &Atlas) -> Vec<Vec<(usize, i32)>> {
    let mut b: Vec<Vec<(usize, i32)>> = atlas
        .ids()
        .iter()
        .map(|&id| {
            atlas
                .values
                .iter()
                .enumerate()
                .flat_map(|(i, v)| {
                    v.attractors
                        .iter()
                        .filter(move |a| a.id == id)
                        .map(move |a| (i, a.label))
                })
                .collect()
        })
        .collect();
    b.sort();
    b
}

#[test]
fn ids_persist_along_a_branch_and_through_its_period_doubling() {
    // Eleven values across the first period doubling (f = 0.3422612), from
    // starts around the paper's (0.12, 0.01).
    let starts = Starts::Grid {
        x: vec![-0.1, 0.1, 0.3],
        y: vec![-0.1, 0.1],
    };
    let values = common::grid(0.331, 0.351, 11, true);
    let s = spec(values.clone(), starts);
    let atlas = run(&s, &cpu(), usize::MAX);
    show(&atlas);
    // The P1 orbit most starts reach at f = 0.331 (another P1 ends at
    // 0.335), and where its branch is at each value.
    let first = &atlas.values[0];
    let p1 = first
        .attractors
        .iter()
        .filter(|a| a.period == 1)
        .max_by_key(|a| a.lanes)
        .expect("a P1 orbit at f = 0.331");
    let mut z = p1.points[0];
    for (i, f) in values.iter().enumerate() {
        let (id, period) = id_near(&atlas, i, z, 0.1)
            .unwrap_or_else(|| panic!("no attractor near {z:?} at f = {f}"));
        assert_eq!(id, p1.id, "f = {f}: the branch keeps its id");
        assert_eq!(period, if *f < 0.3422612 { 1 } else { 2 }, "f = {f}");
        let a = atlas.values[i]
            .attractors
            .iter()
            .find(|a| a.id == id)
            .unwrap();
        z = a.points[0];
    }
    // The pictures' legend names the branch by both its periods, in the
    // order f meets them.
    let legend = sdsweep::atlas::pictures::legend(&atlas);
    let name = &legend.iter().find(|(id, _)| *id == p1.id).unwrap().1;
    assert_eq!(name, &format!("#{} P1 -> P2", p1.id), "{legend:?}");
    // Walked the other way the branches are the same; so are they when
    // the lanes come in chunks of 5.
    let down = run(
        &AtlasSpec {
            direction: Direction::Down,
            ..s.clone()
        },
        &cpu(),
        usize::MAX,
    );
    assert_eq!(branches(&down), branches(&atlas));
    let chunked = run(&s, &cpu(), 5);
    assert_eq!(
        sdsweep::run::atlas_csv(&chunked),
        sdsweep::run::atlas_csv(&atlas)
    );
    // Over f = 0.05 .. 0.08 both P1 orbits exist throughout: two ids.
    let low = run(
        &spec(common::grid(0.05, 0.08, 4, true), grid(6, 4)),
        &cpu(),
        usize::MAX,
    );
    show(&low);
    assert_eq!(low.ids(), vec![0, 1]);
    assert!(low.values.iter().all(|v| v.attractors.len() == 2));
}

#[test]
fn seeded_random_starts_estimate_the_grids_fractions() {
    let random = Starts::Random {
        count: 300,
        x: (-2.0, 2.0),
        y: (-1.5, 1.5),
        seed: 11,
    };
    let r = run(&spec(vec![0.06], random), &cpu(), usize::MAX);
    let g = run(&spec(vec![0.06], grid(20, 15)), &cpu(), usize::MAX);
    let left = |a: &Atlas| {
        let v = &a.values[0];
        let att = v
            .attractors
            .iter()
            .find(|x| x.stick_fraction == 0.0)
            .unwrap();
        att.fraction(v.lanes)
    };
    let ((pr, ser), (pg, _)) = (left(&r), left(&g));
    eprintln!("random {pr} +- {ser}, grid {pg}");
    assert!(
        (pr - pg).abs() < 3.0 * ser,
        "random {pr} +- {ser}, grid {pg}"
    );
    assert!(
        r.values[0].metrics.is_none(),
        "random starts have no grid metrics"
    );
}

#[test]
fn gpu_and_cpu_atlases_are_equal_on_a_small_case() {
    let Some(ctx) = common::context("gpu_and_cpu_atlases_are_equal_on_a_small_case") else {
        return;
    };
    let s = spec(vec![0.06, 0.35], grid(8, 6));
    let reference = run(&s, &cpu(), usize::MAX);
    for precision in common::precisions(&ctx, "gpu atlas") {
        let gpu = Selected {
            engine: Box::new(sdsweep::gpu::GpuEngine::new(ctx.clone())),
            precision,
            backend: "gpu",
            precision_reason: "asked",
        };
        let atlas = run(&s, &gpu, 20);
        for (a, b) in atlas.values.iter().zip(&reference.values) {
            let key = |v: &AtlasValue| -> Vec<_> {
                v.attractors
                    .iter()
                    .map(|a| (a.id, a.kind, a.period, a.lanes))
                    .collect()
            };
            assert_eq!(key(a), key(b), "{precision:?} at f = {}", a.value);
            assert_eq!((a.unsettled, a.lost), (b.unsettled, b.lost));
            let tol = if precision == Precision::F64 {
                1e-9
            } else {
                2e-3
            };
            for (x, y) in a.attractors.iter().zip(&b.attractors) {
                let d = sdsweep::atlas::matching::hausdorff(&x.points, &y.points);
                assert!(d < tol, "{precision:?} f = {}: points {d}", a.value);
            }
        }
    }
}

#[test]
fn a_lane_still_closing_in_on_an_orbit_did_not_settle_and_a_chaotic_one_did() {
    use sdsweep::classify::labels::{Labeller, LaneObservation, UNSETTLED, still_settling};
    use sdsweep::classify::{LaneSummary, PeriodTolerance, period};
    use sdsweep::integrate::{LaneStats, Sample, Status};
    use sdsweep::model::Mode;
    let sample = |k: usize, x: f64, y: f64| Sample {
        k: k as u64,
        x,
        y,
        mode: Mode::SlipPlus,
    };
    // A period-2 orbit approached as 0.95^k: no period within 1e-6 after
    // 100 samples (the last offset is 6e-5), but closing in.
    let closing: Vec<Sample> = (0..100)
        .map(|k| {
            let side = if k % 2 == 0 { 0.5 } else { -0.7 };
            let off = 0.01 * 0.95f64.powi(k as i32) * if k % 4 < 2 { 1.0 } else { -1.0 };
            sample(k, side + off, 0.3 * side - off)
        })
        .collect();
    assert_eq!(period(&closing, &PeriodTolerance::default()), 0);
    assert!(still_settling(&closing, 64));
    // The logistic map at r = 4 (chaotic): its q-step distances stay large.
    let mut u = 0.3;
    let chaotic: Vec<Sample> = (0..100)
        .map(|k| {
            u = 4.0 * u * (1.0 - u);
            sample(k, u, 1.0 - u)
        })
        .collect();
    assert!(!still_settling(&chaotic, 64));
    // The labeller: the closing lane is unsettled, the chaotic one an attractor.
    let mut l = Labeller::new(1e-3);
    for samples in [&closing, &chaotic] {
        l.push(&LaneObservation {
            summary: LaneSummary::with_period(0, &LaneStats::default(), Status::Ok, 100),
            samples,
            last_stick: None,
            autonomous: false,
            saddle_x: None,
        });
    }
    let out = l.finish();
    assert_eq!(out.labels, vec![UNSETTLED, 0]);
    assert_eq!((out.unsettled, out.attractors.len()), (1, 1));
    assert_eq!(out.unsettled_fraction(), 0.5);
}
