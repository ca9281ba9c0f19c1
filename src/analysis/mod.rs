//! The paper's closed forms, in f64, each cross-checked by a robust numerical
//! method: equilibria and their type (section 3, eq. 8-13), the centre-saddle
//! fold (alpha*, mu_k*), the Hamiltonian energies and closed-form stick-slip
//! orbits of the unforced undamped system (section 4, eq. 14-32), and the
//! sliding region of the forced system in the (x, t) plane (section 5.1,
//! eq. 41-46).
//!
//! Everything here reads [`crate::model`] for the forces; nothing
//! re-implements them.

// Negated comparisons (`!(a < b)`) are deliberate here: a NaN must fail them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![warn(missing_docs)]

pub mod energy;
pub mod equilibria;
pub mod fold;
mod roots;
pub mod sliding;

pub use energy::{
    Energies, PureSlipRegion, StickSlipOrbit, Well, energies, hamiltonian, in_pure_slip_region,
    potential, pure_slip_region, stick_energy, stick_slip_orbits,
};
pub use equilibria::{
    Equilibrium, EquilibriumKind, FoldParam, closed_form_candidates, equilibria,
    equilibria_closed_form, equilibria_quartic, equilibria_with_mu, equilibrium_curve,
    quartic_coefficients,
};
pub use fold::{Fold, fold_alpha, fold_mu_k};
pub use sliding::{
    CriticalAmplitude, SlidingGrid, SlidingRegionReport, SlidingTransition, in_sliding_region,
    sliding_boundaries, sliding_critical_amplitudes, sliding_region_json, sliding_region_mask,
    sliding_region_topology, sliding_region_transitions,
};

use crate::model::Params;

/// Why an analytic quantity could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// A parameter the analysis needs is not finite or out of its range.
    #[error("{name} = {value} is not allowed here; allowed: {allowed}")]
    BadParameter {
        /// Parameter name as the CLI spells it.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// The quantity needs the three equilibria (two centres and a saddle).
    #[error(
        "{what} needs three equilibria (two centres, one saddle) but eq. 8 has {count} \
         (beyond the centre-saddle fold: lower alpha or mu_k)"
    )]
    NotThreeEquilibria {
        /// Which quantity was asked for.
        what: &'static str,
        /// How many real equilibria eq. 8 has.
        count: usize,
    },
    /// No centre-saddle fold was found in the scanned range.
    #[error(
        "no centre-saddle fold in {parameter} in [{lo}, {hi}]: the equilibrium count never drops from 3 to 1"
    )]
    NoFold {
        /// The parameter that was varied.
        parameter: &'static str,
        /// Scan start.
        lo: f64,
        /// Scan end.
        hi: f64,
    },
    /// An iteration did not converge.
    #[error("{what} did not converge (residual {residual:e})")]
    NoConvergence {
        /// What was being solved.
        what: &'static str,
        /// The last residual.
        residual: f64,
    },
    /// A grid or range argument is empty or degenerate.
    #[error("{what}: {detail}")]
    BadGrid {
        /// Which argument.
        what: &'static str,
        /// What is wrong with it.
        detail: String,
    },
}

/// Checks the parameters the analysis divides by or takes roots of.
pub(crate) fn check_params(p: &Params) -> Result<(), AnalysisError> {
    let checks: [(&'static str, f64, bool, &'static str); 5] = [
        ("alpha", p.alpha, p.alpha > 0.0, "alpha > 0"),
        ("g1", p.g1, p.g1 > 0.0, "g1 > 0"),
        ("mu-k", p.mu_k, p.mu_k >= 0.0, "mu_k >= 0"),
        ("mu-s", p.mu_s, p.mu_s >= 0.0, "mu_s >= 0"),
        ("v0", p.v0, p.v0 >= 0.0, "v0 >= 0"),
    ];
    for (name, value, ok, allowed) in checks {
        if !value.is_finite() || !ok {
            return Err(AnalysisError::BadParameter {
                name,
                value,
                allowed,
            });
        }
    }
    for (name, value) in [("c", p.c), ("f", p.f), ("w", p.w)] {
        if !value.is_finite() {
            return Err(AnalysisError::BadParameter {
                name,
                value,
                allowed: "a finite number",
            });
        }
    }
    Ok(())
}
