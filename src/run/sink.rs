//! What the chunk loop ([`super::run_chunks`]) hands finished lanes to: a
//! sink that renders each lane as text, so that a chunk is the same text
//! whether it was computed now or read back from a run directory.

use super::RunError;
use super::rows::{RowDestination, RowSink};
use crate::classify::{LaneSummary, PeriodTolerance};
use crate::integrate::LaneResult;
use crate::stability::Floquet;
use crate::sweep::density::DensityGrid;

/// Where the chunk loop puts finished lanes. Each lane is rendered as text
/// ([`LaneSink::lane`]); a chunk's text either goes on at once
/// ([`LaneSink::flush`], no run directory) or is taken
/// ([`LaneSink::take`]) into the run directory's chunk files, whose texts
/// come back, every chunk in order, through [`LaneSink::append`].
pub trait LaneSink {
    /// The file kinds of a chunk, in the order [`LaneSink::take`] gives
    /// their texts (a run directory names its chunk files by them).
    fn kinds(&self) -> Vec<String>;

    /// Whether the engine must read the lanes' samples back.
    fn keeps_samples(&self) -> bool;

    /// Renders one finished lane (`coords`: its axis values), with its
    /// orbit's stability where the sink asks for it
    /// ([`LaneSink::multipliers`]; None otherwise, and for a lane without a
    /// period).
    fn lane(&mut self, coords: &[f64], lane: usize, r: &LaneResult, floquet: Option<&Floquet>);

    /// The tolerance to find periods with when the sink renders each
    /// periodic lane's Floquet multipliers: the chunk loop then refines
    /// their orbits ([`crate::stability::floquet`]) and hands them to
    /// [`LaneSink::lane`].
    fn multipliers(&self) -> Option<PeriodTolerance> {
        None
    }

    /// The tolerance to classify with when a lane's summary is all the
    /// sink renders of it: the engine then returns summaries alone
    /// ([`crate::sweep::LaneEngine::summarise`]), handed to
    /// [`LaneSink::summary`].
    fn summary_only(&self) -> Option<PeriodTolerance> {
        None
    }

    /// Renders one lane from its summary (a [`LaneSink::summary_only`] sink).
    fn summary(&mut self, coords: &[f64], lane: usize, s: &LaneSummary) {
        let _ = (coords, lane, s);
    }

    /// The text rendered since the last take or flush, one per kind.
    fn take(&mut self) -> Vec<Vec<u8>>;

    /// Goes on with finished text, one per kind, as `take` gave it.
    fn append(&mut self, rows: &[Vec<u8>]) -> Result<(), RunError>;

    /// Goes on with the text rendered since the last take or flush.
    fn flush(&mut self) -> Result<(), RunError>;

    /// The density grid the engine fills, if the sink keeps one.
    fn density(&self) -> Option<&DensityGrid> {
        None
    }

    /// The density grid, to be filled.
    fn density_mut(&mut self) -> Option<&mut DensityGrid> {
        None
    }
}

impl<D: RowDestination> LaneSink for RowSink<D> {
    fn kinds(&self) -> Vec<String> {
        self.out.kinds()
    }

    fn keeps_samples(&self) -> bool {
        // Samples are written, or classified (the summary's period).
        self.rows.sample_table().is_some() || self.rows.summary_table().is_some()
    }

    fn lane(&mut self, coords: &[f64], lane: usize, r: &LaneResult, floquet: Option<&Floquet>) {
        self.rows.lane(coords, lane, r, None, floquet);
    }

    fn multipliers(&self) -> Option<PeriodTolerance> {
        self.rows.multipliers()
    }

    fn summary_only(&self) -> Option<PeriodTolerance> {
        self.rows.summary_only()
    }

    fn summary(&mut self, coords: &[f64], lane: usize, s: &LaneSummary) {
        self.rows.summary_lane(coords, lane, s);
    }

    fn take(&mut self) -> Vec<Vec<u8>> {
        self.rows.take()
    }

    fn append(&mut self, rows: &[Vec<u8>]) -> Result<(), RunError> {
        self.out.append(rows)
    }

    fn flush(&mut self) -> Result<(), RunError> {
        let rows = self.rows.take();
        self.out.append(&rows)
    }

    fn density(&self) -> Option<&DensityGrid> {
        self.density.as_ref()
    }

    fn density_mut(&mut self) -> Option<&mut DensityGrid> {
        self.density.as_mut()
    }
}
