//! sdsweep: GPU-parallel parameter sweeps of the self-excited SD oscillator
//! with Coulomb friction (stick-slip), checked against an f64 CPU reference.
//!
//! See `ARCHITECTURE.md` for the module map.

pub mod analysis;
pub mod bench;
pub mod classify;
pub mod engine;
pub mod gpu;
pub mod integrate;
pub mod model;
pub mod output;
pub mod paper;
pub mod plot;
pub mod run;
pub mod sweep;
