//! Engines as the CLI chooses them (`backend`, `precision`, `adapter`
//! through `engine::select`), kept for the process so that a notebook's
//! second sweep does not open the adapter again; and a call's run: the
//! library's work on a worker thread with the GIL released, while the
//! calling thread wakes every 50 ms to run Python's signal handlers
//! (Ctrl-C) and the progress callback. A stop asked for there makes the
//! engine refuse its next call, so the sweep ends at the next chunk.

use crate::errors::Failure;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sdsweep::classify::PeriodTolerance;
use sdsweep::engine::{Backend, PrecisionChoice, Selected};
use sdsweep::sweep::density::DensityGrid;
use sdsweep::sweep::{
    EngineError, EngineResult, EngineStats, GridRef, LaneEngine, Lanes, Summaries,
};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// An engine chosen once: the library's choice and what it says of it.
struct Chosen {
    key: (String, String, Option<String>),
    selected: Arc<Selected>,
    said: Said,
}

/// What the library says of a choice: for `auto` without a GPU, the reason
/// it fell back to the CPU; and its notes for the user (`adapter="all"`
/// running f32 because one adapter lacks f64), a sentence each.
#[derive(Clone, Debug, Default)]
pub struct Said {
    fell_back: Option<String>,
    notes: Vec<String>,
}

static CHOSEN: Mutex<Vec<Chosen>> = Mutex::new(Vec::new());

fn backend(name: &str) -> Result<Backend, Failure> {
    match name {
        "auto" => Ok(Backend::Auto),
        "gpu" => Ok(Backend::Gpu),
        "cpu" => Ok(Backend::Cpu),
        _ => Err(Failure::Input(format!(
            "--backend {name}: allowed: auto, gpu, cpu"
        ))),
    }
}

fn precision(name: &str) -> Result<PrecisionChoice, Failure> {
    match name {
        "auto" => Ok(PrecisionChoice::Auto),
        "f32" => Ok(PrecisionChoice::F32),
        "f64" => Ok(PrecisionChoice::F64),
        _ => Err(Failure::Input(format!(
            "--precision {name}: allowed: auto, f32, f64"
        ))),
    }
}

/// The engine `backend`, `precision` and `adapter` ask for (made on first
/// use, with the GIL released), and what the library says of the choice.
pub fn select(
    py: Python<'_>,
    choice: &(String, String, Option<String>),
) -> Result<(Arc<Selected>, Said), Failure> {
    let key = choice.clone();
    let (bk, pk) = (backend(&choice.0)?, precision(&choice.1)?);
    let adapter = choice.2.as_deref();
    py.detach(|| {
        let mut chosen = CHOSEN.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(c) = chosen.iter().find(|c| c.key == key) {
            return Ok((c.selected.clone(), c.said.clone()));
        }
        let s = sdsweep::engine::select(bk, pk, adapter)?;
        let c = Chosen {
            key,
            selected: Arc::new(s.selected),
            said: Said {
                fell_back: s.fell_back.map(|e| e.to_string()),
                notes: s.notes,
            },
        };
        let out = (c.selected.clone(), c.said.clone());
        chosen.push(c);
        Ok(out)
    })
}

/// `out` with its `engine` entry ([`describe`]), as every sweep returns it.
pub fn with_engine<'py>(
    py: Python<'py>,
    out: Bound<'py, PyDict>,
    sel: &Selected,
    said: Said,
) -> PyResult<Bound<'py, PyDict>> {
    out.set_item("engine", describe(py, sel, &said)?)?;
    Ok(out)
}

/// What a result says of its engine: `backend` (gpu/cpu), `adapter`
/// (what ran the lanes), `precision`, `precision_reason`, `fell_back`,
/// `notes` (a list of sentences, empty but where the choice needs one).
pub fn describe<'py>(py: Python<'py>, sel: &Selected, said: &Said) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("backend", sel.backend)?;
    d.set_item("adapter", sel.engine.describe())?;
    d.set_item("precision", sel.precision.name())?;
    d.set_item("precision_reason", sel.precision_reason)?;
    d.set_item("fell_back", said.fell_back.as_deref())?;
    d.set_item("notes", &said.notes)?;
    Ok(d)
}

/// `engine_info(backend, precision, adapter)`: the engine a sweep with
/// these choices runs on.
#[pyfunction]
#[pyo3(signature = (backend="auto", precision="auto", adapter=None))]
pub fn engine_info<'py>(
    py: Python<'py>,
    backend: &str,
    precision: &str,
    adapter: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let choice = (
        backend.into(),
        precision.into(),
        adapter.map(str::to_string),
    );
    let (sel, said) = select(py, &choice)?;
    describe(py, &sel, &said)
}

/// A call's stop flag, the exception that asked for it, and its progress.
#[derive(Clone, Default)]
pub struct Control {
    stop: Arc<AtomicBool>,
    error: Arc<Mutex<Option<PyErr>>>,
    /// Lanes done and lanes in all (0: not known yet).
    pub done: Arc<AtomicU64>,
    /// Lanes of the whole call.
    pub total: Arc<AtomicU64>,
}

impl Control {
    /// Whether the call was asked to stop.
    pub fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    fn stop_with(&self, e: PyErr) {
        self.error
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .get_or_insert(e);
        self.stop.store(true, Ordering::Relaxed);
    }

    /// The engine failure a stopped call's next engine call returns.
    pub fn refusal() -> EngineError {
        EngineError::Spec("interrupted".into())
    }

    /// The Python exception that stopped the call, else `other`.
    pub fn or(&self, other: Failure) -> Failure {
        match self.error.lock().unwrap_or_else(|p| p.into_inner()).take() {
            Some(e) => Failure::Python(e),
            None => other,
        }
    }

    /// A chunk-loop event: the lane counts the progress callback reads.
    pub fn event(&self, e: sdsweep::run::ChunkEvent) {
        use sdsweep::run::ChunkEvent;
        match e {
            ChunkEvent::Start { lanes, .. } => self.total.store(lanes, Ordering::Relaxed),
            ChunkEvent::Advance(n) => {
                self.done.fetch_add(n, Ordering::Relaxed);
            }
            ChunkEvent::Finish | ChunkEvent::Notice(_) => {}
        }
    }

    /// A `Selected` whose engine is `sel`'s, refusing every call once the
    /// call was asked to stop.
    pub fn engine(&self, sel: &Arc<Selected>) -> Selected {
        Selected {
            engine: Box::new(Stoppable {
                inner: sel.clone(),
                stop: self.stop.clone(),
            }),
            precision: sel.precision,
            backend: sel.backend,
            precision_reason: sel.precision_reason,
        }
    }
}

/// An engine that refuses to start work once its call was stopped.
struct Stoppable {
    inner: Arc<Selected>,
    stop: Arc<AtomicBool>,
}

impl Stoppable {
    fn check(&self) -> Result<(), EngineError> {
        if self.stop.load(Ordering::Relaxed) {
            Err(Control::refusal())
        } else {
            Ok(())
        }
    }
}

impl LaneEngine for Stoppable {
    fn describe(&self) -> String {
        self.inner.engine.describe()
    }

    fn run_lanes(&self, lanes: Lanes) -> EngineResult {
        self.check()?;
        self.inner.engine.run_lanes(lanes)
    }

    fn density_lanes(&self, lanes: Lanes, grid: &mut DensityGrid, keep: bool) -> EngineResult {
        self.check()?;
        self.inner.engine.density_lanes(lanes, grid, keep)
    }

    fn summarise_lanes(&self, lanes: Lanes, tol: &PeriodTolerance, grid: GridRef) -> Summaries {
        self.check()?;
        self.inner.engine.summarise_lanes(lanes, tol, grid)
    }

    fn stats(&self) -> EngineStats {
        self.inner.engine.stats()
    }
}

/// Runs `work` on a worker thread with the GIL released; this thread
/// wakes every 50 ms to run Python's signal handlers and `progress(done,
/// total)` (lanes; called when the count changes). An exception from
/// either stops the call at its next engine call and is raised once the
/// worker has returned.
pub fn run<T: Send>(
    py: Python<'_>,
    control: &Control,
    progress: Option<Py<PyAny>>,
    work: impl FnOnce() -> Result<T, Failure> + Send,
) -> Result<T, Failure> {
    let result = py.detach(|| {
        std::thread::scope(|scope| {
            // The worker wakes this thread when it is done, so a short
            // sweep does not wait out the polling interval.
            let caller = std::thread::current();
            let worker = scope.spawn(move || {
                let done = work();
                caller.unpark();
                done
            });
            let mut shown = (u64::MAX, u64::MAX);
            loop {
                let finished = worker.is_finished();
                if !control.stopped() {
                    Python::attach(|py| {
                        if let Err(e) = py.check_signals() {
                            control.stop_with(e);
                            return;
                        }
                        let now = (
                            control.done.load(Ordering::Relaxed),
                            control.total.load(Ordering::Relaxed),
                        );
                        if let Some(cb) = &progress
                            && now != shown
                            && now.1 > 0
                        {
                            shown = now;
                            if let Err(e) = cb.call1(py, now) {
                                control.stop_with(e);
                            }
                        }
                    });
                }
                if finished {
                    break;
                }
                std::thread::park_timeout(Duration::from_millis(50));
            }
            worker
                .join()
                .unwrap_or_else(|_| Err(Failure::Runtime("the sweep's thread panicked".into())))
        })
    });
    match result {
        Err(f) => Err(control.or(f)),
        Ok(v) => match control
            .error
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .take()
        {
            // Stopped after the last engine call: the exception still wins.
            Some(e) => Err(Failure::Python(e)),
            None => Ok(v),
        },
    }
}
