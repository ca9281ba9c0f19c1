//! What can go wrong on a GPU: finding an adapter, opening a device,
//! building a pipeline, running lanes. Its own file so that the context and
//! the pipeline both use it without importing each other.

/// A failure to find or set up a GPU adapter.
#[derive(Debug, Clone, thiserror::Error)]
pub enum GpuError {
    /// No adapter (matching the filter, if any) was found.
    #[error("no GPU adapter found{0}")]
    NoAdapter(String),
    /// The adapter refused the device request.
    #[error("adapter {adapter}: device request failed: {reason}")]
    Device {
        /// The adapter's description.
        adapter: String,
        /// What the adapter said.
        reason: String,
    },
    /// A shader or pipeline failed validation.
    #[error("shader/pipeline ({variant}): {reason}")]
    Pipeline {
        /// The kernel variant (precision, events, Lyapunov, subgroups).
        variant: String,
        /// What validation said.
        reason: String,
    },
    /// A failure while running (buffer, dispatch, map).
    #[error("{0}")]
    Runtime(String),
    /// Kernel passes ended without their clean exit (a driver's loop limit,
    /// a lost device): the lanes' state may be inside a step. The runner
    /// recomputes the chunk with smaller dispatches, then reports this.
    #[error(
        "GPU kernel passes ended early for {lanes} of the lanes from lane {first} (a driver's loop limit or a lost device); their state is not trusted"
    )]
    Cut {
        /// The first lane of the chunk that was cut.
        first: usize,
        /// How many of its lanes carry the cut mark.
        lanes: usize,
    },
}

impl From<GpuError> for crate::sweep::EngineError {
    fn from(e: GpuError) -> Self {
        crate::sweep::EngineError::Gpu(Box::new(e))
    }
}

/// A chunk's lanes decoded, or why the chunk is refused.
pub(super) type Decoded<L> = Result<Vec<L>, GpuError>;
