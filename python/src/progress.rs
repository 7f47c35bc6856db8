//! The pipeline's [`Progress`] forwarded to a Python object with
//! `start(stage, total)`, `advance(n)` and `finish()` methods (the package's
//! tqdm or stderr bar).

use pyo3::prelude::*;
use rbfskel_pipeline::Progress;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How often `advance` reaches Python: the ascent reports every vertex
/// from every worker, and each call into Python takes the GIL.
const INTERVAL: Duration = Duration::from_millis(100);

/// Progress that calls a Python object, at most every [`INTERVAL`] while a
/// stage runs. A failing callback is reported as unraisable and the run
/// goes on: a broken bar should not lose the skeleton.
pub struct PyProgress {
    target: Py<PyAny>,
    pending: AtomicU64,
    last: Mutex<Instant>,
}

impl PyProgress {
    /// Progress reported to `target`.
    pub fn new(target: Py<PyAny>) -> Self {
        Self { target, pending: AtomicU64::new(0), last: Mutex::new(Instant::now()) }
    }

    /// Calls `f` on the target with the GIL held, reporting its error.
    fn call(&self, f: impl for<'py> FnOnce(&Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>>) {
        Python::attach(|py| {
            let target = self.target.bind(py);
            if let Err(e) = f(target) {
                e.write_unraisable(py, Some(target));
            }
        });
    }

    fn flush(&self) {
        let n = self.pending.swap(0, Ordering::Relaxed);
        if n > 0 {
            self.call(|t| t.call_method1("advance", (n,)));
        }
    }
}

impl Progress for PyProgress {
    fn start(&self, stage: &str, total: u64) {
        self.pending.store(0, Ordering::Relaxed);
        self.call(|t| t.call_method1("start", (stage, total)));
    }

    fn advance(&self, n: u64) {
        self.pending.fetch_add(n, Ordering::Relaxed);
        // One worker reports; the others only count.
        if let Ok(mut last) = self.last.try_lock() {
            if last.elapsed() >= INTERVAL {
                *last = Instant::now();
                self.flush();
            }
        }
    }

    fn finish(&self) {
        self.flush();
        self.call(|t| t.call_method0("finish"));
    }
}
