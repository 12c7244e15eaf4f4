//! `mwfoam._mwfoam`, the compiled core of the `mwfoam` Python package: a thin PyO3 layer over
//! the mwfoam crate, with no physics of its own.
//!
//! - Arrays cross as numpy arrays (`float64`, `int64`, `bool`), copied once each way: into
//!   the crate's foam when one is built, out of it when a result is read.
//! - Relaxations and packings run with the GIL released. Their observer
//!   ([`mwfoam::solver::relax_observed`], [`mwfoam::generate::soft_disk_packing_resumed`])
//!   stops them at the next iteration when a [`Stop`] is set, or when a Python signal handler
//!   raises (Ctrl-C), which it runs every [`SIGNAL_CHECK_EVERY`].
//! - Library errors become Python exceptions carrying the library's message: `ValueError`
//!   for bad input, `OSError` (or `FileNotFoundError`, `PermissionError`) for files.

use mwfoam::analysis;
use mwfoam::bubbles::Bubbles;
use mwfoam::foam::Foam;
use mwfoam::generate::{
    random_unjammed_in, soft_disk_packing_resumed, GenerateError, SoftDiskMinimum, SoftDiskStop,
};
use mwfoam::io::{self, IoError, StateRecord};
use mwfoam::math::Vec2;
use mwfoam::solver::{self, Control, Progress, Scheme, SolveReport, SolverParams};
use mwfoam::space::PeriodicBox;
use mwfoam::study;
use numpy::{AllowTypeChange, PyArray1, PyArrayLike1, PyArrayLike2, PyArrayMethods};
use pyo3::exceptions::{
    PyFileNotFoundError, PyOSError, PyPermissionError, PyRuntimeError, PyUserWarning, PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// How often a running relaxation or packing takes the GIL to run Python's signal handlers.
const SIGNAL_CHECK_EVERY: Duration = Duration::from_millis(50);

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// An I/O error of the library as `OSError` (its file-system failures) or `ValueError` (bad
/// content), with the library's message, which names the file, line or field.
fn io_error(e: IoError) -> PyErr {
    let message = e.to_string();
    match &e {
        IoError::Io { source, .. } => match source.kind() {
            std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
            std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
            _ => PyOSError::new_err(message),
        },
        _ => PyValueError::new_err(message),
    }
}

/// Hand the readers' warnings to Python's `warnings` module.
fn warn_all(py: Python<'_>, warnings: &[String]) -> PyResult<()> {
    let category = py.get_type::<PyUserWarning>();
    for w in warnings {
        let message = std::ffi::CString::new(w.as_str()).map_err(value_error)?;
        PyErr::warn(py, &category, &message, 1)?;
    }
    Ok(())
}

/// A stop token (the library's `mwfoam::study::Stop`): set it (from another thread, a
/// callback or a signal handler), or give it a wall-time limit, and a running relaxation,
/// packing, sweep or ensemble stops at its next iteration. Ctrl-C during such a call sets
/// the token it was given. A token stays set: make a new one for the next call.
#[pyclass(module = "mwfoam", frozen)]
struct Stop {
    token: study::Stop,
}

#[pymethods]
impl Stop {
    /// Stop(walltime=None): with `walltime` (seconds) the token also fires once that much
    /// time has passed from its creation (a sweep or an ensemble then stops as on
    /// `--max-walltime`).
    #[new]
    #[pyo3(signature = (walltime=None))]
    fn new(walltime: Option<f64>) -> PyResult<Self> {
        let token = match walltime {
            None => study::Stop::new(),
            Some(s) => study::Stop::with_walltime(
                Duration::try_from_secs_f64(s)
                    .map_err(|e| PyValueError::new_err(format!("walltime {s}: {e}")))?,
            ),
        };
        Ok(Self { token })
    }

    /// Ask every call watching this token to stop at its next iteration (as Ctrl-C does).
    fn set(&self) {
        self.token.interrupt();
    }

    /// Whether the token fired (set, or past its wall time).
    fn is_set(&self) -> bool {
        self.token.cause().is_some()
    }

    /// Why it fired, as the study files record it (e.g. "stopped by SIGINT"), or None.
    #[getter]
    fn cause(&self) -> Option<String> {
        self.token.cause().map(|c| c.to_string())
    }

    fn __repr__(&self) -> String {
        match self.cause() {
            None => "Stop(is_set=False)".to_string(),
            Some(c) => format!("Stop(is_set=True, cause={c:?})"),
        }
    }
}

/// The token a call watches: the caller's, or a new one.
fn token(stop: Option<&Stop>) -> study::Stop {
    stop.map_or_else(study::Stop::new, |s| s.token.clone())
}

/// An observer of one relaxation that stops it once `stop` fired.
fn stop_when(stop: &study::Stop) -> impl FnMut(&Progress) -> Control + '_ {
    move |_| match stop.cause() {
        Some(_) => Control::Stop,
        None => Control::Continue,
    }
}

/// Run `work` with the GIL released, on a thread of its own, while this (Python's) thread
/// runs the signal handlers every [`SIGNAL_CHECK_EVERY`]: when one raises (Ctrl-C), `stop`
/// is fired, so that the work ends at its next iteration, and the exception is returned
/// beside the work's result, to be raised once the result is in hand.
fn run_watched<T: Send>(
    py: Python<'_>,
    stop: &study::Stop,
    work: impl FnOnce() -> T + Send,
) -> (T, Option<PyErr>) {
    py.detach(|| {
        std::thread::scope(|scope| {
            let caller = std::thread::current();
            let worker = scope.spawn(move || {
                let out = work();
                caller.unpark();
                out
            });
            let mut raised = None;
            while !worker.is_finished() {
                std::thread::park_timeout(SIGNAL_CHECK_EVERY);
                if raised.is_none() && !worker.is_finished() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        stop.interrupt();
                        raised = Some(e);
                    }
                }
            }
            let out = worker
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            (out, raised)
        })
    })
}

/// The solver parameters of a call: the library's defaults but for what the caller gave.
fn solver_params(
    scheme: Option<&str>,
    tolerance: Option<f64>,
    max_iterations: Option<usize>,
    fire_regions: Option<usize>,
) -> PyResult<SolverParams> {
    let mut params = SolverParams::default();
    if let Some(s) = scheme {
        params.scheme = s.parse::<Scheme>().map_err(PyValueError::new_err)?;
    }
    if let Some(t) = tolerance {
        if !(t.is_finite() && t > 0.0) {
            return Err(PyValueError::new_err(format!(
                "tolerance {t} must be finite and > 0"
            )));
        }
        params.tolerances.net_force = t;
    }
    if let Some(k) = max_iterations {
        params.max_iterations = k;
    }
    if let Some(m) = fire_regions {
        params.fire.region_bubbles = m;
    }
    Ok(params)
}

/// Run `f` on a pool of `threads` workers, or on rayon's global pool (all cores) if None.
/// Results never depend on the number (the crate's rule).
fn on_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    match threads {
        None => Ok(f()),
        Some(0) => Err(PyValueError::new_err(
            "threads = 0: need at least one thread",
        )),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| PyValueError::new_err(format!("cannot start the thread pool: {e}")))?;
            Ok(pool.install(f))
        }
    }
}

fn vec2_array<'py>(py: Python<'py>, v: &[Vec2]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f64> = v.iter().flat_map(|p| [p.x, p.y]).collect();
    Ok(PyArray1::from_vec(py, flat)
        .reshape([v.len(), 2])?
        .into_any())
}

fn int_array<'py>(py: Python<'py>, v: impl Iterator<Item = usize>) -> Bound<'py, PyAny> {
    PyArray1::from_vec(py, v.map(|x| x as i64).collect::<Vec<_>>()).into_any()
}

/// A count column with empty rows (`None`: a step that reached no state or no equilibrium,
/// an empty cell in the CSV): integers where no row is empty, else float with NaN in the
/// empty rows, as pandas reads the CSV.
fn counts_or_nan<'py>(py: Python<'py>, counts: Vec<Option<usize>>) -> Bound<'py, PyAny> {
    if counts.iter().all(Option::is_some) {
        int_array(py, counts.into_iter().flatten())
    } else {
        let v = counts.iter().map(|c| c.map_or(f64::NAN, |c| c as f64));
        PyArray1::from_vec(py, v.collect()).into_any()
    }
}

/// The contacts of `record` as a dict of equal-length 1-D arrays (a table: `pandas.DataFrame`
/// takes it as is), in the state file's orientation: `i < j`, `shift_x`, `shift_y` the image
/// of `j`, `x_ij` the deformation of `i`, `x_ji` that of `j`.
fn contacts_table<'py>(py: Python<'py>, record: &StateRecord) -> PyResult<Bound<'py, PyDict>> {
    let d = &record.contact_details;
    let table = PyDict::new(py);
    table.set_item("i", int_array(py, d.iter().map(|c| c.i)))?;
    table.set_item("j", int_array(py, d.iter().map(|c| c.j)))?;
    let shift = |k: usize| d.iter().map(|c| c.shift[k] as i64).collect::<Vec<_>>();
    table.set_item("shift_x", PyArray1::from_vec(py, shift(0)))?;
    table.set_item("shift_y", PyArray1::from_vec(py, shift(1)))?;
    let real = |f: fn(&io::ContactDetail) -> f64| d.iter().map(f).collect::<Vec<_>>();
    table.set_item("force", PyArray1::from_vec(py, real(|c| c.force)))?;
    table.set_item("x_ij", PyArray1::from_vec(py, real(|c| c.x_ij)))?;
    table.set_item("x_ji", PyArray1::from_vec(py, real(|c| c.x_ji)))?;
    Ok(table)
}

/// The last solve of a foam, which `Foam.write` records in a JSON state.
#[derive(Clone)]
struct Solved {
    report: SolveReport,
    params: SolverParams,
}

/// A foam: bubbles (centres, radii) in a periodic box, with their contact network.
///
/// Foam(positions, radii, box): positions an (N, 2) array, radii an (N,) array, box the
/// sides (Lx, Ly), in units of the mean radius R0. The input is checked as a file is
/// (at least 2 bubbles, finite positions, finite positive radii, a positive box, every
/// diameter below half the shorter side, no coincident centres); centres are wrapped into
/// the box. A foam built here has no contacts; `relax` finds them.
#[pyclass(name = "Foam", module = "mwfoam")]
#[derive(Clone)]
struct PyFoam {
    foam: Foam,
    seed: Option<u64>,
    solved: Option<Solved>,
}

impl PyFoam {
    fn new_unsolved(foam: Foam, seed: Option<u64>) -> Self {
        Self {
            foam,
            seed,
            solved: None,
        }
    }

    fn record(&self) -> StateRecord {
        let (report, params) = match &self.solved {
            Some(s) => (Some(&s.report), s.params),
            None => (None, SolverParams::default()),
        };
        StateRecord::new(&self.foam, report, &params, self.seed, None)
    }
}

#[pymethods]
impl PyFoam {
    #[new]
    #[pyo3(signature = (positions, radii, r#box))]
    fn py_new(
        py: Python<'_>,
        positions: PyArrayLike2<'_, f64, AllowTypeChange>,
        radii: PyArrayLike1<'_, f64, AllowTypeChange>,
        r#box: (f64, f64),
    ) -> PyResult<Self> {
        let p = positions.as_array();
        if p.ncols() != 2 {
            return Err(PyValueError::new_err(format!(
                "positions must have shape (N, 2), got ({}, {})",
                p.nrows(),
                p.ncols()
            )));
        }
        let centres: Vec<Vec2> = p
            .rows()
            .into_iter()
            .map(|r| Vec2::new(r[0], r[1]))
            .collect();
        let radii: Vec<f64> = radii.as_array().iter().copied().collect();
        let bx = PeriodicBox::new(r#box.0, r#box.1).map_err(value_error)?;
        let bubbles = Bubbles::new(centres, radii).map_err(value_error)?;
        let foam = Foam::new(bx, bubbles).map_err(value_error)?;
        // The readers' remaining checks (coincident centres) and warnings (a radius column
        // that is a diameter) by the readers' own code: through the record of a state file.
        let record = StateRecord::new(&foam, None, &SolverParams::default(), None, None);
        let loaded = record
            .to_loaded(Path::new("mwfoam.Foam"))
            .map_err(io_error)?;
        warn_all(py, &loaded.warnings)?;
        Ok(Self::new_unsolved(loaded.foam, None))
    }

    /// Bubble centres, an (N, 2) array (a copy).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        vec2_array(py, self.foam.positions())
    }

    /// Undeformed radii R_i, an (N,) array (a copy).
    #[getter]
    fn radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.foam.radii())
    }

    /// Box sides (Lx, Ly).
    #[getter]
    fn r#box(&self) -> (f64, f64) {
        let b = self.foam.periodic_box();
        (b.lx(), b.ly())
    }

    /// Liquid fraction φ = 1 − Σ π R_i² / (Lx Ly).
    #[getter]
    fn phi(&self) -> f64 {
        self.foam.liquid_fraction()
    }

    /// The seed that generated the configuration, if known (recorded by `write`).
    #[getter]
    fn seed(&self) -> Option<u64> {
        self.seed
    }

    /// The contact network as a table (dict of equal-length arrays): `i`, `j` (i < j),
    /// `shift_x`, `shift_y` (image of j), `force` F_ij, `x_ij`, `x_ji` (deformations of i, j).
    #[getter]
    fn contacts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        contacts_table(py, &self.record())
    }

    /// Net force on every bubble, eq. (13), an (N, 2) array.
    fn net_forces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        vec2_array(py, &self.foam.net_forces())
    }

    fn __len__(&self) -> usize {
        self.foam.len()
    }

    fn __repr__(&self) -> String {
        let (lx, ly) = self.r#box();
        format!(
            "Foam(n={}, box=({lx}, {ly}), phi={}, contacts={})",
            self.foam.len(),
            self.foam.liquid_fraction(),
            self.record().contact_details.len()
        )
    }

    /// An independent copy.
    fn copy(&self) -> Self {
        self.clone()
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    /// Relax the foam in place to the Morse–Witten equilibrium, as `mwfoam relax` does.
    ///
    /// phi: if given, the box and centres are first rescaled affinely to this liquid
    /// fraction (radii fixed), with `mwfoam relax`'s continuation where that one step exceeds
    /// the validity limit of eq. (10) (steps of 0.01 in φ, and a start past the limit at its
    /// own φ relaxed wetter first; `iterations` counts every relaxation made); scheme: "fire" (the default), "newton", "lbfgs" or "paper";
    /// tolerance: the largest net force allowed, in γ (default 1e-4, the paper's; the other
    /// equilibrium conditions are checked too); max_iterations: the iteration cap (default
    /// 200 000); fire_regions: FIRE in regions of about that many bubbles, as `mwfoam relax
    /// --fire-regions` (default 0: one region; `sweep`, `ensemble` and `hexagonal` take it
    /// too); threads: worker threads (default all cores; results do not depend on it);
    /// stop: a `Stop` token that ends the relaxation at its next iteration. None means the
    /// library's default.
    ///
    /// Not converging is a result (`converged` False, `stop` and `reason` say why), not an
    /// exception. The GIL is released while it runs. On Ctrl-C (or any exception raised by a
    /// signal handler) it stops at the next iteration, the foam keeps the iterate reached
    /// (relaxing it again continues), and the exception propagates with the interrupted
    /// `Result` as its attribute `result`. Bad arguments raise `ValueError`.
    #[pyo3(signature = (phi=None, scheme=None, tolerance=None, max_iterations=None, threads=None, stop=None, fire_regions=None))]
    #[allow(clippy::too_many_arguments)]
    fn relax(
        &mut self,
        py: Python<'_>,
        phi: Option<f64>,
        scheme: Option<&str>,
        tolerance: Option<f64>,
        max_iterations: Option<usize>,
        threads: Option<usize>,
        stop: Option<PyRef<'_, Stop>>,
        fire_regions: Option<usize>,
    ) -> PyResult<RelaxResult> {
        let params = solver_params(scheme, tolerance, max_iterations, fire_regions)?;
        let stop = token(stop.as_deref());
        let foam = &mut self.foam;
        let (report, raised) = run_watched(py, &stop, || {
            on_threads(threads, || match phi {
                // The report counts every relaxation of a continuation, as `mwfoam relax`'s.
                Some(phi) => solver::relax_at(foam, phi, &params, &mut stop_when(&stop))
                    .map(|walk| SolveReport {
                        iterations: walk.iterations,
                        force_work: walk.force_work,
                        ..walk.report
                    })
                    .map_err(|e| {
                        PyValueError::new_err(format!(
                            "cannot set the liquid fraction to {phi}: {e}"
                        ))
                    }),
                None => Ok(solver::relax_observed(foam, &params, &mut stop_when(&stop))),
            })
        });
        let report = report??;
        // The foam becomes the state it writes (centres wrapped into the box, contacts as
        // stored), as a sweep goes on from each state as written: relaxing it again computes
        // what `mwfoam relax` of the written file computes.
        let record = StateRecord::new(&self.foam, Some(&report), &params, self.seed, None);
        self.foam = record
            .to_loaded(Path::new("mwfoam.Foam.relax"))
            .map_err(io_error)?
            .foam;
        self.solved = Some(Solved { report, params });
        let result = RelaxResult::new(py, self)?;
        match raised {
            None => Ok(result),
            Some(e) => {
                e.value(py).setattr("result", Py::new(py, result)?)?;
                Err(e)
            }
        }
    }

    /// Write the foam: `.json` an mwfoam state (schema mwfoam-state/1, with the outcome and
    /// parameters of the last `relax`, as `mwfoam relax -o` writes it), `.xyz`/`.extxyz`
    /// extended XYZ (ASE, OVITO; with the outcome of the last `relax`, as `mwfoam relax -o
    /// F.xyz` writes it), `.gsd` HOOMD's GSD with the contact network as bonds (through the
    /// `gsd` package, `mwfoam._gsd`). Atomic: a temporary file, then renamed.
    fn write(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        if ext.as_deref() == Some("gsd") {
            return self.write_gsd(py, &path);
        }
        py.detach(|| match ext.as_deref() {
            Some("json") => io::write_state(&path, &self.record()).map_err(io_error),
            Some("xyz") | Some("extxyz") => {
                let extra: Vec<(&str, String)> = self
                    .seed
                    .map(|s| ("seed", s.to_string()))
                    .into_iter()
                    .collect();
                let report = self.solved.as_ref().map(|s| &s.report);
                io::write_state_xyz(&path, &self.foam, report, &extra).map_err(io_error)
            }
            _ => Err(PyValueError::new_err(format!(
                "{}: unknown format: write .json (an mwfoam state), .xyz (extended XYZ) or \
                 .gsd (GSD with the contacts as bonds)",
                path.display()
            ))),
        })
    }
}

impl PyFoam {
    /// The arrays and observables of the state, handed to `mwfoam._gsd.write`, which writes
    /// them through the `gsd` package.
    fn write_gsd(&self, py: Python<'_>, path: &Path) -> PyResult<()> {
        let record = self.record();
        let f = &self.foam;
        let data = PyDict::new(py);
        data.set_item("box", (record.box_sides[0], record.box_sides[1]))?;
        let positions: Vec<Vec2> = record
            .positions
            .iter()
            .map(|p| Vec2::new(p[0], p[1]))
            .collect();
        data.set_item("positions", vec2_array(py, &positions)?)?;
        data.set_item("radii", PyArray1::from_slice(py, &record.radii))?;
        data.set_item("contacts", contacts_table(py, &record)?)?;
        data.set_item("energies", PyArray1::from_slice(py, &record.bubble_energy))?;
        data.set_item("net_forces", vec2_array(py, &f.net_forces())?)?;
        data.set_item(
            "contact_numbers",
            int_array(py, analysis::contact_numbers(f).into_iter()),
        )?;
        data.set_item("rattlers", PyArray1::from_vec(py, analysis::rattlers(f)))?;
        data.set_item("phi", record.phi)?;
        data.set_item("energy_per_bubble", record.energy_per_bubble)?;
        data.set_item("max_net_force", record.max_net_force)?;
        data.set_item("z", record.z)?;
        data.set_item("z_nonrattler", record.z_nonrattler)?;
        data.set_item("z_isostatic", record.z_isostatic)?;
        data.set_item("converged", record.converged)?;
        data.set_item("iterations", record.iterations)?;
        py.import("mwfoam._gsd")?
            .call_method1("write", (path, data))?;
        Ok(())
    }
}

/// The outcome of `Foam.relax`: the solver's report and the observables of the state reached.
///
/// Scalars: `converged`, `stop` (machine-readable: converged, iteration_cap,
/// validity_exceeded, non_finite, diverged, conditions_failed, interrupted), `reason` (the
/// library's sentence), `iterations`, `max_net_force` (γ), `energy_per_bubble` (ε of
/// eq. 18 per bubble, units 4π R0 γ), `z`, `z_nonrattler`, `z_isostatic`, `n_contacts`,
/// `n_rattlers`, `contacts_added`, `contacts_removed`, `kept_start`, `phi`, `scheme`.
/// Per-bubble arrays: `energies` (N,), `net_forces` (N, 2), `contact_numbers` (N,),
/// `rattlers` (N,) bool. `contacts`: the contact table, as `Foam.contacts`.
#[pyclass(name = "Result", module = "mwfoam", frozen, get_all)]
struct RelaxResult {
    converged: bool,
    stop: String,
    reason: String,
    iterations: usize,
    max_net_force: f64,
    energy_per_bubble: f64,
    z: f64,
    z_nonrattler: f64,
    z_isostatic: f64,
    n_contacts: usize,
    n_rattlers: usize,
    contacts_added: usize,
    contacts_removed: usize,
    kept_start: bool,
    phi: f64,
    scheme: String,
    energies: Py<PyAny>,
    net_forces: Py<PyAny>,
    contact_numbers: Py<PyAny>,
    rattlers: Py<PyAny>,
    contacts: Py<PyDict>,
}

impl RelaxResult {
    fn new(py: Python<'_>, foam: &PyFoam) -> PyResult<Self> {
        let solved = foam.solved.as_ref().expect("a result follows a solve");
        let r = &solved.report;
        let record = foam.record();
        let f = &foam.foam;
        Ok(Self {
            converged: r.converged,
            stop: r.stop.code().to_string(),
            reason: r.stop.to_string(),
            iterations: r.iterations,
            max_net_force: r.max_net_force,
            energy_per_bubble: record.energy_per_bubble,
            z: record.z,
            z_nonrattler: record.z_nonrattler,
            z_isostatic: record.z_isostatic,
            n_contacts: record.contact_details.len(),
            n_rattlers: record.n_rattlers.unwrap_or_default(),
            contacts_added: r.contacts_added,
            contacts_removed: r.contacts_removed,
            kept_start: r.kept_start,
            phi: record.phi,
            scheme: r.scheme.name().to_string(),
            energies: PyArray1::from_slice(py, &record.bubble_energy)
                .into_any()
                .unbind(),
            net_forces: vec2_array(py, &f.net_forces())?.unbind(),
            contact_numbers: int_array(py, analysis::contact_numbers(f).into_iter()).unbind(),
            rattlers: PyArray1::from_vec(py, analysis::rattlers(f))
                .into_any()
                .unbind(),
            contacts: contacts_table(py, &record)?.unbind(),
        })
    }
}

#[pymethods]
impl RelaxResult {
    fn __repr__(&self) -> String {
        format!(
            "Result(converged={}, stop={:?}, iterations={}, max_net_force={:e}, \
             energy_per_bubble={:e}, z={}, phi={})",
            if self.converged { "True" } else { "False" },
            self.stop,
            self.iterations,
            self.max_net_force,
            self.energy_per_bubble,
            self.z,
            self.phi
        )
    }
}

/// The `seed=` of an extended XYZ comment line (line 2), as `mwfoam generate` writes it.
fn xyz_seed(path: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(path).ok()?;
    let comment = text.lines().nth(1)?;
    comment.split_whitespace().find_map(|w| {
        let (k, v) = w.split_once('=')?;
        k.eq_ignore_ascii_case("seed")
            .then(|| v.trim_matches('"').parse().ok())
            .flatten()
    })
}

/// Read `path` as `mwfoam relax` reads its input, with the seed the file records.
fn read_input(
    path: &Path,
    box_sides: Option<(f64, f64)>,
) -> Result<(io::Loaded, Option<u64>), IoError> {
    let is = |exts: &[&str]| {
        path.extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| exts.iter().any(|x| e.eq_ignore_ascii_case(x)))
    };
    if is(&["json"]) && box_sides.is_none() {
        io::read_state_record(path).map(|(loaded, rec)| (loaded, rec.seed))
    } else {
        let seed = if is(&["xyz", "extxyz"]) {
            xyz_seed(path)
        } else {
            None
        };
        io::read_input(path, box_sides).map(|loaded| (loaded, seed))
    }
}

/// Read a foam as `mwfoam relax` reads its input: `.json` an mwfoam state (contacts, forces
/// and deformations kept, so relaxing it continues from it), `.xyz`/`.extxyz` extended XYZ,
/// anything else plain `x y r` text, which needs `box=(Lx, Ly)`. The readers' warnings
/// (e.g. a radius column that is a diameter) become Python warnings; errors name the file,
/// line and value.
#[pyfunction]
#[pyo3(signature = (path, r#box=None))]
fn read(py: Python<'_>, path: PathBuf, r#box: Option<(f64, f64)>) -> PyResult<PyFoam> {
    let (loaded, seed) = py.detach(|| read_input(&path, r#box)).map_err(io_error)?;
    warn_all(py, &loaded.warnings)?;
    Ok(PyFoam::new_unsolved(loaded.foam, seed))
}

/// Generate a random foam as `mwfoam generate` does: n bubbles with log-normal radii of
/// coefficient of variation `polydispersity` (mean exactly 1 = R0) at liquid fraction `phi`
/// in a box of aspect Lx/Ly = `aspect`; deterministic for `seed`.
///
/// packed=False: overlap-free and unjammed (φ ≳ 0.17). packed=True: a soft-disk packing at
/// φ, the start of a jammed foam down to φ = 0.13 (relax it at the same φ). The GIL is
/// released; a packing stops on Ctrl-C or `stop` like a relaxation: a set `stop` raises
/// `InterruptedError`, Ctrl-C `KeyboardInterrupt`, and either exception carries the centres
/// reached as its attribute `foam` and the soft-disk FIRE steps of the call as
/// `soft_disk_steps`.
/// `resume=that_foam` (or `read` of an unfinished packing `mwfoam generate --packed` wrote)
/// minimises on from those centres; its radii and box must be, bit for bit, those the other
/// arguments draw (else `ValueError`). A packing stopped before its first step resumes to
/// exactly the uninterrupted one; one stopped later to a minimum of the same disks.
#[pyfunction]
#[pyo3(signature = (n, polydispersity, phi, seed, packed=false, aspect=1.0, stop=None, resume=None))]
#[allow(clippy::too_many_arguments)]
fn generate(
    py: Python<'_>,
    n: usize,
    polydispersity: f64,
    phi: f64,
    seed: u64,
    packed: bool,
    aspect: f64,
    stop: Option<PyRef<'_, Stop>>,
    resume: Option<PyRef<'_, PyFoam>>,
) -> PyResult<PyFoam> {
    if n < 2 {
        return Err(PyValueError::new_err(format!(
            "n = {n}: a foam needs at least 2 bubbles"
        )));
    }
    if resume.is_some() && !packed {
        return Err(PyValueError::new_err(
            "resume= continues a soft-disk packing: give packed=True",
        ));
    }
    let from = resume.as_deref().map(|f| &f.foam);
    let stop = token(stop.as_deref());
    let (made, raised) = run_watched(py, &stop, || {
        if packed {
            soft_disk_packing_resumed(
                n,
                polydispersity,
                phi,
                aspect,
                seed,
                from,
                &mut stop_when(&stop),
            )
            .map(|p| (p.foam, Some(p.minimum)))
        } else {
            random_unjammed_in(n, polydispersity, phi, aspect, seed).map(|f| (f, None))
        }
    });
    let made = made.map_err(|e| {
        PyValueError::new_err(format!(
            "cannot generate {n} bubbles at φ = {phi} with polydispersity {polydispersity}, \
             aspect {aspect} (seed {seed}): {e}"
        ))
    });
    let (foam, minimum) = match (made, raised) {
        (Ok((foam, Some(m))), Some(e)) => return Err(with_centres(py, e, foam, seed, &m)?),
        (Ok(_), Some(e)) | (Err(_), Some(e)) => return Err(e),
        (Ok(made), None) => made,
        (Err(e), None) => return Err(e),
    };
    match minimum {
        Some(m) if m.stop == SoftDiskStop::Interrupted => {
            let e = pyo3::exceptions::PyInterruptedError::new_err(format!(
                "{}; the centres reached are this exception's `foam` \
                 (generate(..., resume=e.foam) goes on)",
                GenerateError::Interrupted {
                    fire_steps: m.fire_steps
                }
            ));
            Err(with_centres(py, e, foam, seed, &m)?)
        }
        _ => Ok(PyFoam::new_unsolved(foam, Some(seed))),
    }
}

/// `e` with the centres a packing reached as its attribute `foam`, and the soft-disk FIRE
/// steps of the call as `soft_disk_steps`.
fn with_centres(
    py: Python<'_>,
    e: PyErr,
    foam: Foam,
    seed: u64,
    minimum: &SoftDiskMinimum,
) -> PyResult<PyErr> {
    let value = e.value(py);
    value.setattr("foam", PyFoam::new_unsolved(foam, Some(seed)))?;
    value.setattr("soft_disk_steps", minimum.fire_steps)?;
    Ok(e)
}

fn study_error(e: study::StudyError) -> PyErr {
    match e {
        study::StudyError::Io(e) => io_error(e),
        e => PyValueError::new_err(e.to_string()),
    }
}

/// An array of Python strings (numpy `str_`).
fn str_array<'py>(py: Python<'py>, v: impl Iterator<Item = String>) -> PyResult<Bound<'py, PyAny>> {
    let list = PyList::new(py, v)?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", "str")?;
    py.import("numpy")?
        .call_method("asarray", (list,), Some(&kwargs))
}

/// Sweep rows as a table in the columns of `sweep.csv` (`wall_s` NaN where unknown), after
/// the columns `lead`.
fn rows_table<'py>(
    py: Python<'py>,
    lead: Vec<(&str, Bound<'py, PyAny>)>,
    rows: &[study::SweepRow],
) -> PyResult<Bound<'py, PyDict>> {
    let t = PyDict::new(py);
    for (name, column) in lead {
        t.set_item(name, column)?;
    }
    let real =
        |f: fn(&study::SweepRow) -> f64| PyArray1::from_vec(py, rows.iter().map(f).collect());
    let count = |f: fn(&study::SweepRow) -> usize| int_array(py, rows.iter().map(f));
    // The measured columns of a step that reached no state are empty in sweep.csv: NaN here.
    let measured = |f: fn(&study::RowState) -> f64| {
        PyArray1::from_vec(
            py,
            rows.iter()
                .map(|r| r.state.as_ref().map_or(f64::NAN, f))
                .collect(),
        )
        .into_any()
    };
    let measured_count = |f: fn(&study::RowState) -> usize| {
        counts_or_nan(py, rows.iter().map(|r| r.state.as_ref().map(f)).collect())
    };
    for name in study::SWEEP_COLUMNS {
        let column = match name {
            "phi" => real(|r| r.phi).into_any(),
            "converged" => {
                PyArray1::from_vec(py, rows.iter().map(|r| r.converged).collect()).into_any()
            }
            "iterations" => count(|r| r.iterations),
            "max_net_force" => measured(|s| s.max_net_force),
            "energy_per_bubble" => measured(|s| s.energy_per_bubble),
            "z" => measured(|s| s.z),
            "z_nonrattler" => measured(|s| s.z_nonrattler),
            "contacts" => measured_count(|s| s.contacts),
            "added" => measured_count(|s| s.added),
            "removed" => measured_count(|s| s.removed),
            "wall_s" => real(|r| r.wall_s.unwrap_or(f64::NAN)).into_any(),
            "z_isostatic" => measured(|s| s.z_isostatic),
            "n_rattlers" => measured_count(|s| s.n_rattlers),
            "stop" => str_array(py, rows.iter().map(|r| r.stop.clone()))?,
            "reason" => str_array(py, rows.iter().map(|r| r.reason.clone()))?,
            other => {
                return Err(PyValueError::new_err(format!(
                    "sweep column {other:?} is not known to this mwfoam package"
                )))
            }
        };
        t.set_item(name, column)?;
    }
    Ok(t)
}

/// Attach `table` to the exception `e` (as its attribute `table`) and return it.
fn with_table(py: Python<'_>, e: PyErr, table: &Bound<'_, PyDict>) -> PyResult<PyErr> {
    e.value(py).setattr("table", table)?;
    Ok(e)
}

/// Sweep the liquid fraction as `mwfoam sweep` does, into the directory `out`: from
/// `phi_from` to `phi_to` (either direction) by `step`, each step rescaling the previous
/// equilibrium affinely and relaxing it again. `start` is a file (read as `read` reads it;
/// `box` for plain text) or a `Foam`.
///
/// Writes `out/sweep.json`, `out/sweep.csv` and `out/state_<phi>.json` per step, as the
/// command line does (the same files but for the `command`/`reproduce` text), and resumes:
/// the same call into the same `out` skips the finished steps and goes on from the last
/// state, also after an interrupted `mwfoam sweep` of the same input and settings; a
/// directory holding another sweep is refused (`ValueError` naming the first difference).
///
/// Returns the table of every finished step (before and now) as a dict of numpy arrays in
/// the columns of sweep.csv (`pandas.DataFrame(table)` takes it). A step that does not
/// converge is a row, not an exception; a step that reached no state (past the validity
/// limit) has NaN in its measured columns and no state file. When `stop` fires, the steps finished so far are
/// returned (the step in progress is abandoned, a rerun redoes it); on Ctrl-C the
/// `KeyboardInterrupt` propagates with that table as its attribute `table`.
#[pyfunction]
#[pyo3(signature = (start, out, phi_from=0.18, phi_to=0.12, step=0.001, scheme=None, tolerance=None, max_iterations=None, threads=None, stop=None, r#box=None, fire_regions=None))]
#[allow(clippy::too_many_arguments)]
fn sweep<'py>(
    py: Python<'py>,
    start: &Bound<'py, PyAny>,
    out: PathBuf,
    phi_from: f64,
    phi_to: f64,
    step: f64,
    scheme: Option<&str>,
    tolerance: Option<f64>,
    max_iterations: Option<usize>,
    threads: Option<usize>,
    stop: Option<PyRef<'py, Stop>>,
    r#box: Option<(f64, f64)>,
    fire_regions: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let params = solver_params(scheme, tolerance, max_iterations, fire_regions)?;
    let phis = study::phi_grid(phi_from, phi_to, step).map_err(study_error)?;
    study::sweep::check_state_names(&phis, step).map_err(study_error)?;
    let (origin, sweep_start) = match start.extract::<PyRef<'py, PyFoam>>() {
        Ok(f) => (
            "a mwfoam.Foam".to_string(),
            study::SweepStart::from_foam(f.foam.clone(), f.seed, "a mwfoam.Foam"),
        ),
        Err(_) => {
            let path: PathBuf = start.extract()?;
            let (loaded, seed) = py.detach(|| read_input(&path, r#box)).map_err(io_error)?;
            warn_all(py, &loaded.warnings)?;
            let bytes = std::fs::read(&path)
                .map_err(|e| PyOSError::new_err(format!("{}: cannot read: {e}", path.display())))?;
            (
                format!("{:?}", path.display().to_string()),
                study::SweepStart::from_file(loaded.foam, seed, &path, &bytes),
            )
        }
    };
    let description = format!(
        "mwfoam.sweep({origin}, {:?}, phi_from={phi_from}, phi_to={phi_to}, step={step}, \
         scheme={:?}, tolerance={}, max_iterations={}, fire_regions={}) (Python)",
        out.display().to_string(),
        params.scheme.name(),
        params.tolerances.net_force,
        params.max_iterations,
        params.fire.region_bubbles
    );
    let spec = study::SweepSpec {
        phis,
        params,
        invocation: study::Invocation::described(description),
    };
    let stop = token(stop.as_deref());
    let (summary, raised) = run_watched(py, &stop, || {
        on_threads(threads, || {
            study::run_sweep(&out, sweep_start, &spec, &stop, &mut ())
        })
    });
    let summary = summary?.map_err(study_error)?;
    let table = rows_table(py, Vec::new(), &summary.rows())?;
    match raised {
        Some(e) => Err(with_table(py, e, &table)?),
        None => Ok(table),
    }
}

/// Run an ensemble as `mwfoam ensemble` does, into the directory `out`: `members` random
/// foams of `n` bubbles (polydispersity CV, member k seeded from the master `seed` by the
/// library's rule), each generated unjammed at `generate_at`, compressed by `compress_step`
/// to `phi_from` and swept to `phi_to` by `step`, with a state kept at `snapshot`. Every
/// argument left None takes the library's default (the paper's ensemble: 1000 × 100
/// bubbles, CV 0.21, seed 1, 0.25 → 0.18 by 0.01, 0.18 → 0.12 by 0.001, snapshot 0.13;
/// scheme "fire", tolerance 1e-4, 200 000 iterations).
///
/// `shard=(index, count)` runs the members k with k % count == index (merge the shards'
/// directories with `mwfoam merge`). Members run in parallel on `threads` (default all
/// cores); results do not depend on it. The files are the command line's; the same call
/// into the same `out` skips complete members (also those of an `mwfoam ensemble` with the
/// same settings), a directory with other settings is refused.
///
/// Returns the sweep rows of every complete member of the shard as one table (dict of
/// numpy arrays): `member`, `seed`, then the columns of sweep.csv. When `stop` fires, the
/// members in progress are abandoned (redone on resume) and the complete ones are
/// returned; on Ctrl-C the `KeyboardInterrupt` propagates with that table as `table`.
/// Members that failed raise `RuntimeError` (after the others ran; a rerun retries them),
/// also with `table`.
#[pyfunction]
#[pyo3(signature = (out, members=None, n=None, polydispersity=None, seed=None, phi_from=None, phi_to=None, step=None, generate_at=None, compress_step=None, snapshot=None, scheme=None, tolerance=None, max_iterations=None, shard=None, threads=None, stop=None, fire_regions=None))]
#[allow(clippy::too_many_arguments)]
fn ensemble<'py>(
    py: Python<'py>,
    out: PathBuf,
    members: Option<usize>,
    n: Option<usize>,
    polydispersity: Option<f64>,
    seed: Option<u64>,
    phi_from: Option<f64>,
    phi_to: Option<f64>,
    step: Option<f64>,
    generate_at: Option<f64>,
    compress_step: Option<f64>,
    snapshot: Option<f64>,
    scheme: Option<&str>,
    tolerance: Option<f64>,
    max_iterations: Option<usize>,
    shard: Option<(usize, usize)>,
    threads: Option<usize>,
    stop: Option<PyRef<'py, Stop>>,
    fire_regions: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = study::EnsembleRequest::default();
    let request = study::EnsembleRequest {
        members: members.unwrap_or(d.members),
        n: n.unwrap_or(d.n),
        polydispersity: polydispersity.unwrap_or(d.polydispersity),
        seed: seed.unwrap_or(d.seed),
        from: phi_from.unwrap_or(d.from),
        to: phi_to.unwrap_or(d.to),
        step: step.unwrap_or(d.step),
        generate_at: generate_at.unwrap_or(d.generate_at),
        compress_step: compress_step.unwrap_or(d.compress_step),
        snapshot: snapshot.unwrap_or(d.snapshot),
        params: solver_params(scheme, tolerance, max_iterations, fire_regions)?,
    };
    let settings = study::EnsembleSettings::new(&request).map_err(study_error)?;
    let shard = match shard {
        None => None,
        Some((index, count)) if count >= 1 && index < count => Some(study::Shard { index, count }),
        Some((index, count)) => {
            return Err(PyValueError::new_err(format!(
                "shard ({index}, {count}): need count ≥ 1 and 0 ≤ index < count"
            )))
        }
    };
    let description = format!("{} (Python: mwfoam.ensemble)", settings.command());
    let stop = token(stop.as_deref());
    let (summary, raised) = run_watched(py, &stop, || {
        on_threads(threads, || {
            study::run_ensemble(&settings, shard, &out, &stop, &description, &())
        })
    });
    let summary = summary?.map_err(study_error)?;
    let value = settings.to_value();
    let complete: Vec<(usize, Vec<study::SweepRow>)> = (0..settings.members)
        .filter(|&k| shard.is_none_or(|s| s.contains(k)))
        .filter_map(|k| {
            study::ensemble::complete_member_rows(&out, k, &settings, &value).map(|r| (k, r))
        })
        .collect();
    let per_row = |f: &dyn Fn(usize) -> usize| {
        complete
            .iter()
            .flat_map(|(k, rows)| std::iter::repeat_n(f(*k), rows.len()))
            .collect::<Vec<_>>()
    };
    let member = int_array(py, per_row(&|k| k).into_iter());
    let seeds: Vec<u64> = complete
        .iter()
        .flat_map(|(k, rows)| {
            std::iter::repeat_n(study::member_seed(settings.master_seed, *k), rows.len())
        })
        .collect();
    let rows: Vec<study::SweepRow> = complete.into_iter().flat_map(|(_, r)| r).collect();
    let lead = vec![
        ("member", member),
        ("seed", PyArray1::from_vec(py, seeds).into_any()),
    ];
    let table = rows_table(py, lead, &rows)?;
    if let Some(e) = raised {
        return Err(with_table(py, e, &table)?);
    }
    if let Some((k, e)) = summary.failed.first() {
        let message = format!(
            "{} of {} members failed (rerun to retry them); first: member {k}: {e}",
            summary.failed.len(),
            summary.in_shard - summary.skipped
        );
        return Err(with_table(py, PyRuntimeError::new_err(message), &table)?);
    }
    Ok(table)
}

/// The hexagonal foam of Figure 6a as `mwfoam hexagonal` runs it: a `cols` × `rows`
/// monodisperse lattice stepped down from the wet limit φc = 1 − π/(2√3) by `step` in
/// Δφ = φc − φ up to `to`, each step relaxed from the previous one and compared with the
/// analytic Morse–Witten solution, Princen's exact result and eq. (20). With `out`, also
/// writes the command line's files there (hexagonal.csv, hexagonal.md, eps_hexagonal.svg,
/// eps_hexagonal.csv).
///
/// Returns the table of every step (dict of numpy arrays, `pandas.DataFrame(table)`) in
/// the columns of hexagonal.csv: a step that did not converge is a row whose `force`,
/// `force_spread`, `energy_per_bubble` and deviations are NaN (it has no equilibrium), as
/// are `force_analytic` and `energy_morse_witten` past the validity limit (Δφ ≈ 0.02937).
/// On `stop` or Ctrl-C the study ends at its next iteration with nothing written, raising
/// `RuntimeError` resp. `KeyboardInterrupt`.
#[pyfunction]
#[pyo3(signature = (out=None, cols=6, rows=6, step=0.001, to=0.03, scheme=None, tolerance=None, max_iterations=None, threads=None, stop=None, fire_regions=None))]
#[allow(clippy::too_many_arguments)]
fn hexagonal<'py>(
    py: Python<'py>,
    out: Option<PathBuf>,
    cols: usize,
    rows: usize,
    step: f64,
    to: f64,
    scheme: Option<&str>,
    tolerance: Option<f64>,
    max_iterations: Option<usize>,
    threads: Option<usize>,
    stop: Option<PyRef<'py, Stop>>,
    fire_regions: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = study::HexagonalSpec {
        cols,
        rows,
        step,
        to,
        params: solver_params(scheme, tolerance, max_iterations, fire_regions)?,
    };
    spec.check().map_err(study_error)?;
    let stop = token(stop.as_deref());
    let (result, raised) = run_watched(py, &stop, || {
        on_threads(threads, || match &out {
            Some(dir) => study::run_hexagonal(&spec, dir, &stop, &mut ()).map(|o| o.rows),
            None => study::hexagonal::hexagonal_steps(&spec, &stop, &mut ()),
        })
    });
    if let Some(e) = raised {
        return Err(e);
    }
    let steps = result?.map_err(|e| match e {
        study::StudyError::Stopped(cause) => {
            PyRuntimeError::new_err(format!("hexagonal: {cause}; nothing was written"))
        }
        e => study_error(e),
    })?;
    let t = PyDict::new(py);
    let real = |f: &dyn Fn(&study::HexagonalRow) -> Option<f64>| {
        PyArray1::from_vec(py, steps.iter().map(|r| f(r).unwrap_or(f64::NAN)).collect()).into_any()
    };
    for name in study::hexagonal::HEXAGONAL_COLUMNS {
        let column = match name {
            "dphi" => real(&|r| Some(r.dphi)),
            "phi" => real(&|r| Some(r.phi)),
            "converged" => {
                PyArray1::from_vec(py, steps.iter().map(|r| r.converged).collect()).into_any()
            }
            "stop" => str_array(py, steps.iter().map(|r| r.stop.code().to_string()))?,
            "iterations" => int_array(py, steps.iter().map(|r| r.iterations)),
            "contacts" => counts_or_nan(py, steps.iter().map(|r| r.contacts).collect()),
            "force" => real(&|r| r.force),
            "force_spread" => real(&|r| r.force_spread),
            "energy_per_bubble" => real(&|r| r.energy_per_bubble),
            "force_analytic" => real(&|r| r.force_analytic),
            "energy_morse_witten" => real(&|r| r.energy_morse_witten),
            "energy_princen" => real(&|r| Some(r.energy_princen)),
            "energy_eq20" => real(&|r| Some(r.energy_eq20)),
            "rel_dev_morse_witten" => real(&|r| r.rel_dev_morse_witten()),
            "rel_dev_princen" => real(&|r| r.rel_dev_princen()),
            other => {
                return Err(PyValueError::new_err(format!(
                    "hexagonal column {other:?} is not known to this mwfoam package"
                )))
            }
        };
        t.set_item(name, column)?;
    }
    Ok(t)
}

#[pymodule]
fn _mwfoam(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyFoam>()?;
    m.add_class::<RelaxResult>()?;
    m.add_class::<Stop>()?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(generate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(ensemble, m)?)?;
    m.add_function(wrap_pyfunction!(hexagonal, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
