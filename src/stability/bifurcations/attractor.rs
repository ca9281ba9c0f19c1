//! Bisections on the attractor reached from the start.

use super::*;

/// The attractor from a start at one value, as a lane run sees it.
#[derive(Clone, Debug)]
pub(super) struct AttractorAt {
    pub(super) value: f64,
    pub(super) summary: LaneSummary,
}

/// What an attractor bisection compares: whether a period was found, the
/// period, whether the attractor sticks, whether it rises above the belt.
pub(super) fn signature(s: &LaneSummary, chaos: bool) -> (bool, u32, bool, bool) {
    if chaos {
        (s.period > 0, 0, false, false)
    } else {
        (
            s.period > 0,
            s.period,
            s.stick_fraction > 0.0,
            s.above_fraction > 0.0,
        )
    }
}

/// A bisection on the attractor reached from `start`: a chaos kind, or a
/// basin switch between coexisting attractors.
pub(super) struct AttractorBisection {
    pub(super) start: (f64, f64),
    pub(super) lo: AttractorAt,
    pub(super) hi: AttractorAt,
    pub(super) chaos: bool,
    /// The two sides' orbits (basin switches): what the kind is read from.
    pub(super) orbits: (Option<Floquet>, Option<Floquet>),
}

impl AttractorBisection {
    pub(super) fn point(&self) -> BifurcationPoint {
        let (lo, hi) = (&self.lo.summary, &self.hi.summary);
        let cyc = |f: &Option<Floquet>| f.as_ref().map(|f| cyclic_sequence(&f.sequence.modes));
        let (a, b) = (cyc(&self.orbits.0), cyc(&self.orbits.1));
        let sticks = |c: &Option<Vec<Mode>>| c.as_ref().map(|c| c.contains(&Mode::Stick));
        let crossing = |c: &Option<Vec<Mode>>| c.as_ref().map(|c| crosses(c));
        let (kind, mechanism) = if self.chaos {
            let kind = if lo.period > 0 {
                Kind::ChaosOnset
            } else {
                Kind::ChaosEnd
            };
            (kind, Mechanism::Attractor)
        } else {
            let kind = if sticks(&a) != sticks(&b) {
                if sticks(&b) == Some(true) {
                    Kind::StickOnset
                } else {
                    Kind::StickEnd
                }
            } else if crossing(&a) != crossing(&b) {
                if crossing(&b) == Some(true) {
                    Kind::CrossingOnset
                } else {
                    Kind::CrossingEnd
                }
            } else {
                Kind::SequenceChange
            };
            (kind, Mechanism::BasinSwitch)
        };
        let seq =
            |f: &Option<Floquet>| f.as_ref().map_or(String::new(), |f| f.sequence.to_string());
        BifurcationPoint {
            value: 0.5 * (self.lo.value + self.hi.value),
            kind,
            mechanism,
            period_before: lo.period,
            period_after: hi.period,
            mult_before: self.orbits.0.as_ref().map(Floquet::dominant),
            mult_after: self.orbits.1.as_ref().map(Floquet::dominant),
            sequence_before: seq(&self.orbits.0),
            sequence_after: seq(&self.orbits.1),
            bracket: self.hi.value - self.lo.value,
        }
    }
}

/// One round of the attractor bisections `active`: the lane at each
/// bracket's middle, from its start, in one engine call.
pub(super) fn attractor_round(
    engine: &(dyn LaneEngine + Send + Sync),
    precision: Precision,
    problem: &Problem,
    opts: &Options,
    all: &[AttractorBisection],
    active: &[usize],
) -> Result<Vec<AttractorAt>, EngineError> {
    let values: Vec<f64> = active
        .iter()
        .map(|&k| 0.5 * (all[k].lo.value + all[k].hi.value))
        .collect();
    let spec = SweepSpec {
        starts: Some(active.iter().map(|&k| all[k].start).collect()),
        ..SweepSpec::one_param(
            problem.base,
            problem.start,
            problem.param,
            values.clone(),
            problem.schedule,
        )
    };
    let results = engine.run(&spec, 0..spec.lanes(), precision)?;
    Ok(results
        .iter()
        .zip(values)
        .map(|(r, value)| AttractorAt {
            value,
            summary: crate::sweep::host_summary(r, problem.schedule.samples, &opts.tol),
        })
        .collect())
}
