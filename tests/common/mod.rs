//! The GPU context every GPU test file shares: one per process, a loud skip
//! without an adapter, a failure instead under SDSWEEP_REQUIRE_GPU=1.

#![allow(dead_code)]

use sdsweep::gpu::{self, GpuContext};
use sdsweep::sweep::Precision;
use std::sync::{Arc, Once};

/// The paper's start (x, x') = (0.12, 0.01).
pub const FIG12_START: (f64, f64) = (0.12, 0.01);

/// Points XDG_RUNTIME_DIR at a private directory (lavapipe warns otherwise).
pub fn quiet_lavapipe() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let dir = std::env::temp_dir().join(format!("sdsweep-xdg-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700));
        }
        // SAFETY: set once, before any thread of this process starts wgpu.
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
    });
}

/// The shared context, or `None` (after a loud skip line) without an
/// adapter; panics instead under SDSWEEP_REQUIRE_GPU=1.
pub fn context(test: &str) -> Option<Arc<GpuContext>> {
    quiet_lavapipe();
    match GpuContext::shared() {
        Ok(ctx) => Some(ctx),
        Err(e) if gpu::require_gpu() => panic!("{test}: SDSWEEP_REQUIRE_GPU=1 but {e}"),
        Err(e) => {
            eprintln!("SKIPPED {test}: {e} (set SDSWEEP_REQUIRE_GPU=1 to fail instead)");
            None
        }
    }
}

/// The precisions this adapter runs: f32, and f64 where it has SHADER_F64.
pub fn precisions(ctx: &GpuContext, test: &str) -> Vec<Precision> {
    if ctx.supports_f64() {
        vec![Precision::F32, Precision::F64]
    } else {
        eprintln!(
            "SKIPPED f64 part of {test}: {} has no SHADER_F64",
            ctx.describe()
        );
        vec![Precision::F32]
    }
}
