//! The kernel's two forcing paths (issue 12, item 5): on GPUs each aligned
//! step's forcing vector is read from a (cos, sin) table the host computes
//! in f64 and appends to the sweep descriptor; on CPU adapters it is
//! computed by the exact octant reduction. Either path, forced with
//! `GpuEngine::with_forcing_table`, gives the CPU reference's numbers at
//! the tolerances of tests/gpu.rs, and the two agree with each other.
//!
//! The other GPU suites run on the table path with SDSWEEP_FORCING_TABLE=1
//! set (tests/engine_stats.rs's exact upload counts excepted: they count
//! the descriptor without the table's 4 N + 2 reals).

use sdsweep::classify::{PeriodTolerance, period};
use sdsweep::gpu::{self, GpuEngine, PipelineKey, forcing_table_for};
use sdsweep::integrate::{LaneResult, Schedule, Status};
use sdsweep::sweep::{CpuEngine, LaneEngine, Precision};
use std::collections::HashMap;
use wgpu::naga;

mod common;
use common::{FIG12_PERIODIC, context, fig12_sweep, orbit_distance, precisions};

fn tolerance(p: Precision) -> PeriodTolerance {
    PeriodTolerance::for_precision(p == Precision::F32)
}

/// The Poincaré-point and time-share tolerances of tests/gpu.rs's
/// `fig12_periodic_cases_match_the_cpu_reference_in_f32_and_f64` (observed
/// there on lavapipe: f32 points 4.1e-6 and shares 1.6e-6 from the f64
/// reference; f64 points 1.6e-14, shares 6.5e-13).
fn point_and_share_tolerance(p: Precision) -> (f64, f64) {
    if p == Precision::F32 {
        (4e-5, 2e-5)
    } else {
        (1e-12, 1e-11)
    }
}

fn key(precision: Precision, forcing_table: bool) -> PipelineKey {
    PipelineKey {
        precision,
        events: true,
        lyapunov: false,
        subgroups: true,
        test_cut_at: 0,
        forcing_table,
        stream_density: false,
    }
}

#[test]
fn the_table_is_the_default_on_gpus_and_the_octant_reduction_on_cpu_adapters() {
    use wgpu::DeviceType as T;
    // Every device type, with the path it gets; the match stops compiling
    // when wgpu adds a type, so that a new one is decided here.
    let cases = [
        (T::DiscreteGpu, true),
        (T::IntegratedGpu, true),
        (T::VirtualGpu, true),
        (T::Cpu, false),
        (T::Other, false),
    ];
    for (i, &(t, table)) in cases.iter().enumerate() {
        let listed = match t {
            T::DiscreteGpu => 0,
            T::IntegratedGpu => 1,
            T::VirtualGpu => 2,
            T::Cpu => 3,
            T::Other => 4,
        };
        assert_eq!(listed, i, "{t:?} listed once, in order");
        assert_eq!(forcing_table_for(t), table, "{t:?}");
    }
}

#[test]
fn the_builder_forces_either_path_and_the_default_follows_the_adapter() {
    let Some(ctx) = context("forcing_table_builder") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    let device = ctx.adapter_info().device_type;
    match std::env::var("SDSWEEP_FORCING_TABLE").as_deref() {
        Ok("1") => assert!(engine.forcing_table()),
        Ok("0") => assert!(!engine.forcing_table()),
        _ => assert_eq!(engine.forcing_table(), forcing_table_for(device)),
    }
    assert!(engine.clone().with_forcing_table(true).forcing_table());
    assert!(!engine.with_forcing_table(false).forcing_table());
}

#[test]
fn the_table_variant_validates_and_keeps_the_uniform_layout() {
    use gpu::naga_check::*;
    for precision in [Precision::F32, Precision::F64] {
        for table in [true, false] {
            let k = PipelineKey {
                subgroups: !table,
                ..key(precision, table)
            };
            let src = gpu::shader_source(k);
            assert!(src.contains(&format!("const FORCING_TABLE: bool = {table};")));
            let module = parse_and_validate(&src, precision)
                .unwrap_or_else(|e| panic!("{} table {table}: {e}", precision.name()));
            assert_eq!(
                struct_size(&module, "Uniforms"),
                Some(gpu::UNIFORMS_SIZE as u32)
            );
        }
    }
    // The table's offset is the Uniforms field after density_mode (byte 84).
    let u = gpu::Uniforms {
        forcing_table: 0x0102_0304,
        ..Default::default()
    };
    let words: &[u32] = bytemuck::cast_slice(std::slice::from_ref(&u));
    assert_eq!(words.iter().position(|&w| w == 0x0102_0304), Some(21));
    // The tangent starts' offset follows it (byte 88), then the padding.
    let u = gpu::Uniforms {
        tangents: 0x0102_0304,
        ..Default::default()
    };
    let words: &[u32] = bytemuck::cast_slice(std::slice::from_ref(&u));
    assert_eq!(words.iter().position(|&w| w == 0x0102_0304), Some(22));
    let fields: Vec<&str> = gpu::LANE_WGSL
        .split("struct Uniforms {")
        .nth(1)
        .and_then(|s| s.split('}').next())
        .expect("the kernel's Uniforms")
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("//"))
        .collect();
    assert_eq!(
        fields[fields.len() - 4..],
        [
            "density_mode: u32,",
            "forcing_table: u32,",
            "tangents: u32,",
            "pad2: u32,"
        ]
    );
}

/// What one call of each function of a SPIR-V module executes, by name:
/// the instructions of the blocks reachable from its entry, with every
/// call replaced by its callee's count. A branch on a constant (the
/// header's EVENTS, REAL_IS_F64, FORCING_TABLE, folded by naga) follows
/// its live arm only, as the driver's compiler does; any other branch
/// counts both arms. Labels, merge declarations, variables and
/// unconditional branches are bookkeeping, not counted.
fn executed_instructions(words: &[u32]) -> HashMap<String, usize> {
    const OP_NAME: u32 = 5;
    const OP_CONSTANT_TRUE: u32 = 41;
    const OP_CONSTANT_FALSE: u32 = 42;
    const OP_FUNCTION: u32 = 54;
    const OP_FUNCTION_END: u32 = 56;
    const OP_FUNCTION_CALL: u32 = 57;
    const OP_VARIABLE: u32 = 59;
    const OP_LOGICAL_NOT: u32 = 168;
    const OP_LOOP_MERGE: u32 = 246;
    const OP_SELECTION_MERGE: u32 = 247;
    const OP_LABEL: u32 = 248;
    const OP_BRANCH: u32 = 249;
    const OP_BRANCH_CONDITIONAL: u32 = 250;
    const OP_SWITCH: u32 = 251;
    #[derive(Default)]
    struct Block {
        work: usize,
        calls: Vec<u32>,
        next: Vec<u32>,
    }
    let string_at = |ws: &[u32]| -> String {
        let bytes: Vec<u8> = ws.iter().flat_map(|w| w.to_le_bytes()).collect();
        let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
        String::from_utf8_lossy(&bytes[..end]).into_owned()
    };
    let mut names = HashMap::new();
    let mut constant: HashMap<u32, bool> = HashMap::new();
    // function id -> its blocks, the entry block first
    let mut functions: HashMap<u32, Vec<(u32, Block)>> = HashMap::new();
    let mut current: Option<u32> = None;
    let mut i = 5; // after the header
    while i < words.len() {
        let (count, op) = ((words[i] >> 16) as usize, words[i] & 0xffff);
        let o = &words[i + 1..i + count.max(1)];
        i += count.max(1);
        match op {
            OP_NAME => {
                names.insert(o[0], string_at(&o[1..]));
            }
            OP_CONSTANT_TRUE | OP_CONSTANT_FALSE => {
                constant.insert(o[1], op == OP_CONSTANT_TRUE);
            }
            OP_LOGICAL_NOT => {
                if let Some(&v) = constant.get(&o[2]) {
                    constant.insert(o[1], !v);
                }
            }
            OP_FUNCTION => {
                current = Some(o[1]);
                functions.insert(o[1], Vec::new());
            }
            OP_FUNCTION_END => current = None,
            _ => {}
        }
        let Some(f) = current else { continue };
        let blocks = functions.get_mut(&f).expect("current function");
        if op == OP_LABEL {
            blocks.push((o[0], Block::default()));
            continue;
        }
        let Some((_, b)) = blocks.last_mut() else {
            continue; // OpFunction, OpFunctionParameter
        };
        match op {
            OP_FUNCTION_CALL => b.calls.push(o[2]),
            OP_BRANCH => b.next.push(o[0]),
            OP_BRANCH_CONDITIONAL => {
                b.work += 1;
                match constant.get(&o[0]) {
                    Some(&true) => b.next.push(o[1]),
                    Some(&false) => b.next.push(o[2]),
                    None => b.next.extend([o[1], o[2]]),
                }
            }
            OP_SWITCH => {
                b.work += 1;
                b.next.push(o[1]);
                b.next.extend(o[2..].chunks_exact(2).map(|c| c[1]));
            }
            OP_VARIABLE | OP_LOOP_MERGE | OP_SELECTION_MERGE => {}
            _ => b.work += 1,
        }
    }
    fn total(
        f: u32,
        functions: &HashMap<u32, Vec<(u32, Block)>>,
        memo: &mut HashMap<u32, usize>,
    ) -> usize {
        if let Some(&n) = memo.get(&f) {
            return n;
        }
        let blocks: HashMap<u32, &Block> = functions[&f].iter().map(|(l, b)| (*l, b)).collect();
        let mut seen = std::collections::HashSet::new();
        let mut todo = vec![functions[&f][0].0];
        let mut n = 0;
        while let Some(label) = todo.pop() {
            if !seen.insert(label) {
                continue;
            }
            let b = blocks[&label];
            n += b.work;
            for &c in &b.calls {
                n += 1 + total(c, functions, memo);
            }
            todo.extend(&b.next);
        }
        memo.insert(f, n);
        n
    }
    let mut memo = HashMap::new();
    functions
        .keys()
        .filter_map(|&f| Some((names.get(&f)?.clone(), total(f, &functions, &mut memo))))
        .collect()
}

/// SPIR-V instructions (naga's output, bounds checks as wgpu's Vulkan
/// backend asks for them with and without robustBufferAccess2) that
/// step_forcing and one fast step execute on each path: the table's loads
/// must take fewer than the octant reduction. Printed for the record
/// (`--nocapture`).
#[test]
fn the_table_path_takes_fewer_spirv_instructions_per_step() {
    use naga::proc::BoundsCheckPolicy::{Restrict, Unchecked};
    // One fast step: the forcing vector, the aligned forcing from it, the
    // step itself and fast_loop's bookkeeping after it.
    const FAST_STEP: [&str; 6] = [
        "step_forcing",
        "forcing_aligned3",
        "whole_step",
        "spring_stretch",
        "end_step",
        "domain_status",
    ];
    for precision in [Precision::F32, Precision::F64] {
        for buffer in [Unchecked, Restrict] {
            let mut counts = Vec::new();
            for table in [false, true] {
                let src = gpu::shader_source(key(precision, table));
                let module = naga::front::wgsl::parse_str(&src).expect("parses");
                let mut caps =
                    naga::valid::Capabilities::default() | naga::valid::Capabilities::SUBGROUP;
                if precision == Precision::F64 {
                    caps |= naga::valid::Capabilities::FLOAT64;
                }
                let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps)
                    .validate(&module)
                    .expect("validates");
                let mut options = naga::back::spv::Options::default();
                options.flags |= naga::back::spv::WriterFlags::DEBUG;
                options.bounds_check_policies.index = Restrict;
                options.bounds_check_policies.buffer = buffer;
                let words =
                    naga::back::spv::write_vec(&module, &info, &options, None).expect("SPIR-V");
                let n = executed_instructions(&words);
                let step: usize = FAST_STEP.iter().map(|f| n[*f]).sum();
                if table && buffer == Unchecked {
                    let parts: Vec<String> =
                        FAST_STEP.iter().map(|f| format!("{f} {}", n[*f])).collect();
                    eprintln!(
                        "  {} table fast step: {}",
                        precision.name(),
                        parts.join(", ")
                    );
                }
                counts.push((n["step_forcing"], step));
            }
            let ((octants, step_octants), (table, step_table)) = (counts[0], counts[1]);
            eprintln!(
                "  {} (storage bounds {buffer:?}): step_forcing {octants} SPIR-V instructions by octants, {table} from the table; a fast step {step_octants} vs {step_table}",
                precision.name()
            );
            assert!(
                table < octants,
                "{}: {table} vs {octants}",
                precision.name()
            );
            assert_eq!(
                step_octants - octants,
                step_table - table,
                "the rest is the same"
            );
        }
    }
}

/// tests/gpu.rs's Fig. 12 periodic cases, on the path `table` forces, at
/// the same tolerances.
fn fig12_periodic_cases_match_the_reference(table: bool, test: &str) {
    let Some(ctx) = context(test) else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone()).with_forcing_table(table);
    let fs: Vec<f64> = FIG12_PERIODIC.iter().map(|c| c.0).collect();
    let spec = fig12_sweep(&fs, Schedule::new(500, 400, 200));
    let cpu = CpuEngine
        .run(&spec, 0..spec.lanes(), Precision::F64)
        .expect("cpu run");
    for precision in precisions(&ctx, test) {
        let gpu = engine
            .run(&spec, 0..spec.lanes(), precision)
            .expect("gpu run");
        let (point_tol, share_tol) = point_and_share_tolerance(precision);
        for (lane, &(f, expected)) in FIG12_PERIODIC.iter().enumerate() {
            let (g, c) = (&gpu[lane], &cpu[lane]);
            let what = format!("f = {f} ({}, table {table})", precision.name());
            assert_eq!(c.status(), Status::Ok);
            assert_eq!(g.status(), Status::Ok, "{what}");
            assert_eq!(g.samples.len(), 200);
            assert_eq!(
                g.samples.iter().map(|s| s.k).collect::<Vec<_>>(),
                c.samples.iter().map(|s| s.k).collect::<Vec<_>>()
            );
            let pc = period(&c.samples, &PeriodTolerance::default());
            let pg = period(&g.samples, &tolerance(precision));
            assert_eq!(pc, expected, "CPU reference at f = {f}");
            assert_eq!(pg, pc, "period at {what}");
            let d = orbit_distance(g, c, pc);
            let (sg, sc) = (g.stats.stick_fraction(), c.stats.stick_fraction());
            let (ag, ac) = (g.stats.above_fraction(), c.stats.above_fraction());
            eprintln!(
                "  {what}: period {pg}, orbit distance {d:.3e}, stick {:.1e} off, above {:.1e} off",
                (sg - sc).abs(),
                (ag - ac).abs(),
            );
            assert!(d <= point_tol, "{what}: Poincaré points {d:e} apart");
            assert!((sg - sc).abs() <= share_tol, "{what}: stick {sg} vs {sc}");
            assert!((ag - ac).abs() <= share_tol, "{what}: above {ag} vs {ac}");
            match (g.last_stick, c.last_stick) {
                (Some(a), Some(b)) => assert!(
                    (a.0 - b.0).abs().max((a.1 - b.1).abs()) <= 10.0 * point_tol,
                    "{what}: last stick segment {a:?} vs {b:?}"
                ),
                (a, b) => assert_eq!(a.is_some(), b.is_some(), "{what}: last stick segment"),
            }
            assert!(
                (g.stats.sampled_time - c.stats.sampled_time).abs() <= 1e-9 * c.stats.sampled_time
            );
        }
    }
}

#[test]
fn fig12_periodic_cases_match_the_cpu_reference_with_the_forcing_table() {
    fig12_periodic_cases_match_the_reference(true, "fig12_periodic_with_the_forcing_table");
}

#[test]
fn fig12_periodic_cases_match_the_cpu_reference_with_the_octant_reduction() {
    fig12_periodic_cases_match_the_reference(false, "fig12_periodic_with_octants");
}

#[test]
fn stick_is_exact_with_the_forcing_table() {
    let Some(ctx) = context("stick_is_exact_with_the_forcing_table") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone()).with_forcing_table(true);
    common::check_stick_exact_on(&ctx, &engine, "stick_is_exact_with_the_forcing_table");
}

/// Lanes of one sweep on both paths, the same precision: every lane ends
/// the same way, and every lane the octant path finds periodic has the
/// same period on the table path, its Poincaré points and time shares
/// within the f32/f64 tolerances of the reference comparisons.
#[test]
fn the_table_and_the_octant_reduction_agree_on_a_sweep() {
    let Some(ctx) = context("table_and_octants_agree") else {
        return;
    };
    let octants = GpuEngine::new(ctx.clone()).with_forcing_table(false);
    let table = GpuEngine::new(ctx.clone()).with_forcing_table(true);
    let fs: Vec<f64> = (0..64).map(|i| 0.02 + 0.022 * i as f64).collect();
    let spec = fig12_sweep(&fs, Schedule::new(500, 300, 64));
    for precision in precisions(&ctx, "table_and_octants_agree") {
        let a = octants
            .run(&spec, 0..spec.lanes(), precision)
            .expect("octants");
        let b = table.run(&spec, 0..spec.lanes(), precision).expect("table");
        let (point_tol, share_tol) = point_and_share_tolerance(precision);
        let (mut periodic, mut worst) = (0, 0.0f64);
        for (lane, (x, y)) in a.iter().zip(&b).enumerate() {
            let what = format!("lane {lane} (f = {:.3}, {})", fs[lane], precision.name());
            assert_eq!(x.status(), y.status(), "{what}");
            let px = period_of(x, precision);
            if px == 0 {
                continue;
            }
            periodic += 1;
            assert_eq!(period_of(y, precision), px, "{what}: period");
            let d = orbit_distance(x, y, px);
            worst = worst.max(d);
            assert!(d <= point_tol, "{what}: Poincaré points {d:e} apart");
            let (sx, sy) = (x.stats.stick_fraction(), y.stats.stick_fraction());
            let (ax, ay) = (x.stats.above_fraction(), y.stats.above_fraction());
            assert!((sx - sy).abs() <= share_tol, "{what}: stick {sx} vs {sy}");
            assert!((ax - ay).abs() <= share_tol, "{what}: above {ax} vs {ay}");
        }
        eprintln!(
            "  {}: {periodic}/{} lanes periodic, Poincaré points at most {worst:.2e} apart",
            precision.name(),
            fs.len()
        );
        // f up to 0.372 and from 1.142 on: 28 periodic lanes on lavapipe.
        assert!(periodic >= 24, "the sweep must have periodic lanes");
    }
}

fn period_of(r: &LaneResult, p: Precision) -> u32 {
    if r.status() == Status::Ok {
        period(&r.samples, &tolerance(p))
    } else {
        0
    }
}
