//! `fwt._native`: the compiled part of the Python package `fwt` (docs/python.md).
//!
//! Thin bindings: every function loads, checks and computes with the fwt crates
//! (`fwt_sim::case::Case::load`, `fwt_sim::runner::{run_with_sink, run_with_extra_sink, check}`,
//! `fwt_bvp2d::sweep::solve_pose`, `fwt_ident::pipeline::identify`) and only converts
//! arguments and results; the Python layer (`fwt/__init__.py`) wraps the plain dicts returned
//! here into the `Results` / `CheckSummary` / `StateSpaceModel` objects.
//!
//! Errors: every error becomes `fwt.FwtError` (a case-file problem `fwt.CaseError`, with the
//! attributes `file` and `key`) whose message is the text the `fwt-sim` CLI prints after
//! `error: ` (`{e:#}` of the error chain).
// `!(x > 0.0)` rejects NaN along with non-positive values, as in the fwt crates.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::path::{Path, PathBuf};

use faer::Mat;
use num_complex::Complex64;
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use fwt_bvp2d::analytical::StepSettings;
use fwt_bvp2d::bem::BemSettings;
use fwt_bvp2d::geometry::Pose;
use fwt_bvp2d::sweep::{Method, solve_pose};
use fwt_ident::modal::{PruneRule, UnstableRule};
use fwt_ident::pipeline::{IdentSettings, identify};
use fwt_ident::{FrequencyResponse, StateSpace};
use fwt_sim::case::Case;
use fwt_sim::output::ChannelInfo;
use fwt_sim::runner::{MemorySink, check as check_case, run_with_extra_sink, run_with_sink};

create_exception!(
    fwt,
    FwtError,
    PyException,
    "Any error of the fwt package; the message is the one `fwt-sim` prints after `error: `."
);
create_exception!(
    fwt,
    CaseError,
    FwtError,
    "A case-file problem; the attributes `file` and `key` name the case file and the key."
);

/// The Python exception of an error chain: `CaseError` when a `fwt_sim::case::CaseError` is in
/// the chain, else `FwtError`; the message is `{e:#}`, as the CLI prints it.
fn py_err(e: anyhow::Error) -> PyErr {
    let message = format!("{e:#}");
    match e
        .chain()
        .find_map(|c| c.downcast_ref::<fwt_sim::case::CaseError>())
    {
        Some(ce) => Python::attach(|py| {
            let err = CaseError::new_err(message);
            let value = err.value(py);
            // Attribute setting on a fresh exception instance cannot fail in practice.
            let _ = value.setattr("file", ce.file.display().to_string());
            let _ = value.setattr("key", ce.key.clone());
            err
        }),
        None => FwtError::new_err(message),
    }
}

fn fwt_err(message: impl Into<String>) -> PyErr {
    FwtError::new_err(message.into())
}

/// A TOML basic string (for strings inside lists).
fn toml_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// The value text of one `--set key=value` override. A str is passed as typed on the command
/// line (so `"4 deg"` stays a string and `"60"` becomes 60, as with `--set`); bools, ints,
/// floats and lists/tuples of them (or of strings) are written as TOML.
fn override_value(v: &Bound<'_, PyAny>, top: bool) -> PyResult<String> {
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(b.is_true().to_string());
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(v.str()?.to_string());
    }
    if let Ok(f) = v.cast::<PyFloat>() {
        return Ok(format!("{:?}", f.value()));
    }
    if let Ok(s) = v.cast::<PyString>() {
        let s = s.to_str()?;
        return Ok(if top { s.to_string() } else { toml_string(s) });
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<String> = v
            .try_iter()?
            .map(|item| override_value(&item?, false))
            .collect::<PyResult<_>>()?;
        return Ok(format!("[{}]", items.join(", ")));
    }
    Err(fwt_err(format!(
        "set: cannot pass a value of type {} as a case value (use a str, bool, int, float or list)",
        v.get_type().name()?
    )))
}

/// The `set={...}` dict as `key.path=value` strings, in the dict's order.
fn overrides(set: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<String>> {
    let Some(set) = set else {
        return Ok(Vec::new());
    };
    set.iter()
        .map(|(k, v)| {
            let key: String = k.extract().map_err(|_| {
                fwt_err("set: keys must be dotted key strings, e.g. 'initial.pitch'")
            })?;
            Ok(format!("{key}={}", override_value(&v, true)?))
        })
        .collect()
}

fn load(case: &Path, set: Option<&Bound<'_, PyDict>>) -> PyResult<Case> {
    let overrides = overrides(set)?;
    Case::load(case, &overrides).map_err(|e| py_err(e.into()))
}

fn channel_lists(channels: &[ChannelInfo]) -> (Vec<String>, Vec<String>, Vec<String>) {
    (
        channels.iter().map(|c| c.name.clone()).collect(),
        channels.iter().map(|c| c.unit.clone()).collect(),
        channels.iter().map(|c| c.group.clone()).collect(),
    )
}

/// Runs a case; returns a dict: `time` (n,), `data` (channels, n), `channels`, `units`,
/// `groups` (without `Time`), `summary` (the CLI's summary line), `files`, `simulated_time`,
/// `wall_time`.
#[pyfunction]
#[pyo3(signature = (case, set=None, out=None, progress=false))]
fn run<'py>(
    py: Python<'py>,
    case: PathBuf,
    set: Option<&Bound<'py, PyDict>>,
    out: Option<PathBuf>,
    progress: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let case = load(&case, set)?;
    let mut sink = MemorySink::default();
    let summary = py
        .detach(|| match &out {
            Some(dir) => run_with_extra_sink(&case, dir, progress, &mut sink),
            None => run_with_sink(&case, &mut sink, progress),
        })
        .map_err(py_err)?;
    let n = sink.time.len();
    let m = sink.channels.len();
    let data = Array2::from_shape_fn((m, n), |(k, i)| sink.rows[i][k]);
    let (names, units, groups) = channel_lists(&sink.channels);
    let d = PyDict::new(py);
    d.set_item("time", Array1::from(sink.time).into_pyarray(py))?;
    d.set_item("data", data.into_pyarray(py))?;
    d.set_item("channels", names)?;
    d.set_item("units", units)?;
    d.set_item("groups", groups)?;
    d.set_item("summary", summary.line())?;
    d.set_item("notes", case.notes.clone())?;
    d.set_item(
        "files",
        summary
            .files
            .iter()
            .map(|f| f.display().to_string())
            .collect::<Vec<_>>(),
    )?;
    d.set_item("simulated_time", summary.simulated_time)?;
    d.set_item("wall_time", summary.wall_time)?;
    Ok(d)
}

/// Validates a case as `fwt-sim check` does; returns a dict: `line` (the CLI's output), `case`,
/// `duration`, `dt`, `channels`, `units`, `groups`.
#[pyfunction]
#[pyo3(signature = (case, set=None))]
fn check<'py>(
    py: Python<'py>,
    case: PathBuf,
    set: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let case = load(&case, set)?;
    let summary = py.detach(|| check_case(&case)).map_err(py_err)?;
    let (names, units, groups) = channel_lists(&summary.channels);
    let d = PyDict::new(py);
    d.set_item("line", summary.line())?;
    d.set_item("case", summary.path.display().to_string())?;
    d.set_item("duration", summary.duration)?;
    d.set_item("dt", summary.dt)?;
    d.set_item("channels", names)?;
    d.set_item("units", units)?;
    d.set_item("groups", groups)?;
    Ok(d)
}

/// A closed 2D body section (`fwt_bvp2d::geometry::Section`): a polygon in body coordinates
/// (x', z') from the reference point, and the earth position (x0, z0) of the reference point at
/// zero pose (m).
#[pyclass(module = "fwt", frozen)]
struct Section {
    inner: fwt_bvp2d::geometry::Section,
}

fn section(r: fwt_bvp2d::error::Result<fwt_bvp2d::geometry::Section>) -> PyResult<Section> {
    r.map(|inner| Section { inner })
        .map_err(|e| py_err(anyhow::Error::new(e).context("section")))
}

#[pymethods]
impl Section {
    /// Rectangle `width` x `height` (m), bottom at body z' = `bottom`, centred on x' = 0.
    #[staticmethod]
    fn rectangle(
        width: f64,
        height: f64,
        bottom: f64,
        reference_point: [f64; 2],
    ) -> PyResult<Self> {
        section(fwt_bvp2d::geometry::Section::rectangle(
            width,
            height,
            bottom,
            reference_point,
        ))
    }

    /// Rectangle with corners rounded to `radius` (m), `arc_segments` chords per quarter arc.
    #[staticmethod]
    fn rounded_rectangle(
        width: f64,
        height: f64,
        radius: f64,
        bottom: f64,
        arc_segments: usize,
        reference_point: [f64; 2],
    ) -> PyResult<Self> {
        section(fwt_bvp2d::geometry::Section::rounded_rectangle(
            width,
            height,
            radius,
            bottom,
            arc_segments,
            reference_point,
        ))
    }

    /// Isosceles triangle, apex down at body z' = `apex`, horizontal top `width` (m).
    #[staticmethod]
    fn triangle(width: f64, height: f64, apex: f64, reference_point: [f64; 2]) -> PyResult<Self> {
        section(fwt_bvp2d::geometry::Section::triangle(
            width,
            height,
            apex,
            reference_point,
        ))
    }

    /// Polygon from its vertices [(x', z'), ...] (m), either orientation, not closed.
    #[staticmethod]
    fn polygon(vertices: Vec<[f64; 2]>, reference_point: [f64; 2]) -> PyResult<Self> {
        section(fwt_bvp2d::geometry::Section::polygon(
            vertices,
            reference_point,
        ))
    }

    /// Polygon from a text file of `x z` lines (m).
    #[staticmethod]
    fn from_file(path: PathBuf, reference_point: [f64; 2]) -> PyResult<Self> {
        section(fwt_bvp2d::geometry::Section::from_file(
            &path,
            reference_point,
        ))
    }

    /// The vertices in body coordinates (clockwise), shape (n, 2).
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        let v = self.inner.vertices();
        Array2::from_shape_fn((v.len(), 2), |(i, j)| v[i][j]).into_pyarray(py)
    }

    /// The earth position (x0, z0) of the reference point at zero pose (m).
    #[getter]
    fn reference_point(&self) -> (f64, f64) {
        let r = self.inner.reference_point();
        (r[0], r[1])
    }

    fn __repr__(&self) -> String {
        format!(
            "Section({} vertices, reference_point = ({}, {}))",
            self.inner.vertices().len(),
            self.inner.reference_point()[0],
            self.inner.reference_point()[1]
        )
    }
}

fn settings_error(method: &str, key: &str, known: &[&str]) -> PyErr {
    fwt_err(format!(
        "settings: unknown {method} setting `{key}`, expected one of {}",
        known.join(", ")
    ))
}

/// The method of `fwt.bvp2d`: defaults of `BemSettings` / `StepSettings`, changed by the
/// `settings` dict (the keys of the `[bem]` / `[analytical]` tables of a bvp2d case).
fn method(name: &str, settings: Option<&Bound<'_, PyDict>>, rho: f64, g: f64) -> PyResult<Method> {
    let items: Vec<(String, Bound<'_, PyAny>)> = match settings {
        Some(d) => d
            .iter()
            .map(|(k, v)| Ok((k.extract::<String>()?, v)))
            .collect::<PyResult<_>>()?,
        None => Vec::new(),
    };
    match name {
        "bem" => {
            let mut s = BemSettings {
                rho,
                g,
                ..Default::default()
            };
            const KNOWN: [&str; 7] = [
                "body_element",
                "corner_element",
                "free_surface_element",
                "far_field_element",
                "growth",
                "truncation_distance",
                "modes",
            ];
            for (k, v) in items {
                match k.as_str() {
                    "body_element" => s.body_element = v.extract()?,
                    "corner_element" => s.corner_element = v.extract()?,
                    "free_surface_element" => s.free_surface_element = v.extract()?,
                    "far_field_element" => s.far_field_element = v.extract()?,
                    "growth" => s.growth = v.extract()?,
                    "truncation_distance" => s.truncation_distance = v.extract()?,
                    "modes" => s.modes = v.extract()?,
                    other => return Err(settings_error("bem", other, &KNOWN)),
                }
            }
            Ok(Method::Bem(s))
        }
        "analytical" => {
            let mut s = StepSettings {
                rho,
                g,
                ..Default::default()
            };
            const KNOWN: [&str; 3] = ["steps", "default_steps", "modes"];
            for (k, v) in items {
                match k.as_str() {
                    "steps" => s.steps = v.extract()?,
                    "default_steps" => s.default_steps = v.extract()?,
                    "modes" => s.modes = v.extract()?,
                    other => return Err(settings_error("analytical", other, &KNOWN)),
                }
            }
            Ok(Method::Analytical(s))
        }
        other => Err(fwt_err(format!(
            "method: unknown method `{other}`, expected `bem` or `analytical`"
        ))),
    }
}

/// 2D coefficients of `section` at `pose` = (xi1 m, xi3 m, xi5 deg) over `omega` (rad/s);
/// returns a dict of arrays (see `fwt.bvp2d`).
#[pyfunction]
#[pyo3(signature = (section, pose, omega, depth, method="bem", rho=1025.0, g=9.81, settings=None))]
#[allow(clippy::too_many_arguments)]
fn bvp2d<'py>(
    py: Python<'py>,
    section: &Section,
    pose: [f64; 3],
    omega: Vec<f64>,
    depth: f64,
    method: &str,
    rho: f64,
    g: f64,
    settings: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    if let Some(w) = omega.iter().find(|w| !(**w > 0.0)) {
        return Err(fwt_err(format!(
            "omega: frequencies must be > 0 rad/s, got {w}"
        )));
    }
    let m = self::method(method, settings, rho, g)?;
    let p = Pose::from_degrees(pose[0], pose[1], pose[2]);
    let r = py
        .detach(|| solve_pose(&section.inner, p, depth, &m, &omega, &[]))
        .map_err(|e| {
            py_err(anyhow::Error::new(e).context(format!(
                "method {} at pose xi1 = {} m, xi3 = {} m, xi5 = {} deg",
                m.name(),
                pose[0],
                pose[1],
                pose[2]
            )))
        })?;
    let n = r.coefficients.len();
    let c = &r.coefficients;
    let d = PyDict::new(py);
    d.set_item(
        "omega",
        Array1::from_iter(c.iter().map(|c| c.omega)).into_pyarray(py),
    )?;
    d.set_item(
        "wavenumber",
        Array1::from_iter(c.iter().map(|c| c.wavenumber)).into_pyarray(py),
    )?;
    d.set_item(
        "added_mass",
        Array3::from_shape_fn((n, 3, 3), |(k, i, j)| c[k].added_mass[i][j]).into_pyarray(py),
    )?;
    d.set_item(
        "damping",
        Array3::from_shape_fn((n, 3, 3), |(k, i, j)| c[k].damping[i][j]).into_pyarray(py),
    )?;
    d.set_item(
        "excitation",
        Array2::from_shape_fn((n, 3), |(k, i)| c[k].excitation[i]).into_pyarray(py),
    )?;
    d.set_item(
        "excitation_haskind",
        Array2::from_shape_fn((n, 3), |(k, i)| c[k].excitation_haskind[i]).into_pyarray(py),
    )?;
    let h = &r.hydrostatics;
    let hd = PyDict::new(py);
    hd.set_item("area", h.area)?;
    hd.set_item("centre_of_buoyancy", h.centre_of_buoyancy.to_vec())?;
    hd.set_item("waterline", h.waterline.to_vec())?;
    hd.set_item("buoyancy", h.buoyancy.to_vec())?;
    hd.set_item(
        "stiffness",
        Array2::from_shape_fn((3, 3), |(i, j)| h.stiffness[i][j]).into_pyarray(py),
    )?;
    d.set_item("hydrostatics", hd)?;
    d.set_item("dofs", fwt_bvp2d::coefficients::DOFS.to_vec())?;
    d.set_item("method", m.name())?;
    Ok(d)
}

fn to_py_mat<'py>(py: Python<'py>, m: &Mat<f64>) -> Bound<'py, numpy::PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

fn from_py_mat(a: &PyReadonlyArray2<'_, f64>) -> Mat<f64> {
    let v = a.as_array();
    Mat::from_fn(v.nrows(), v.ncols(), |i, j| v[[i, j]])
}

fn poles<'py>(py: Python<'py>, p: &[Complex64]) -> Bound<'py, numpy::PyArray1<Complex64>> {
    Array1::from(p.to_vec()).into_pyarray(py)
}

/// Identifies a state-space model from a frequency response (`fwt_ident::pipeline::identify`);
/// returns a dict (see `fwt.ident`).
#[pyfunction]
#[pyo3(signature = (omega, frf, order, *, kf=None, ku=None, weight_above=None,
    high_frequency_weight=1.0, spike_factor=None, spike_weight=1.0, unstable="reflect",
    prune_min_damping=None, prune_min_frequency=0.0, prune_floor_damping=0.0, time_advance=0.0,
    estimate_d=false, refit_sweeps=2, refine_iterations=50, enforce_passivity=false,
    metric_band=(0.0, f64::INFINITY)))]
#[allow(clippy::too_many_arguments)]
fn ident<'py>(
    py: Python<'py>,
    omega: PyReadonlyArray1<'py, f64>,
    frf: PyReadonlyArray3<'py, Complex64>,
    order: usize,
    kf: Option<Vec<f64>>,
    ku: Option<Vec<f64>>,
    weight_above: Option<f64>,
    high_frequency_weight: f64,
    spike_factor: Option<f64>,
    spike_weight: f64,
    unstable: &str,
    prune_min_damping: Option<f64>,
    prune_min_frequency: f64,
    prune_floor_damping: f64,
    time_advance: f64,
    estimate_d: bool,
    refit_sweeps: usize,
    refine_iterations: usize,
    enforce_passivity: bool,
    metric_band: (f64, f64),
) -> PyResult<Bound<'py, PyDict>> {
    let omega = omega.as_array().to_vec();
    let k = frf.as_array();
    let (nf, p, m) = k.dim();
    if nf != omega.len() {
        return Err(fwt_err(format!(
            "frf: {nf} frequency samples for {} frequencies (shape must be (frequencies, outputs, inputs))",
            omega.len()
        )));
    }
    let samples: Vec<Mat<Complex64>> = (0..nf)
        .map(|f| Mat::from_fn(p, m, |i, j| k[[f, i, j]]))
        .collect();
    let unstable = match unstable {
        "reflect" => UnstableRule::Reflect,
        "remove" => UnstableRule::Remove,
        other => {
            return Err(fwt_err(format!(
                "unstable: expected \"reflect\" or \"remove\", found \"{other}\""
            )));
        }
    };
    let settings = IdentSettings {
        order,
        high_frequency_weight: weight_above.map(|w| (w, high_frequency_weight)),
        spike_weight: spike_factor.map(|f| (f, spike_weight)),
        kf: kf.unwrap_or_else(|| vec![1.0; p]),
        ku: ku.unwrap_or_else(|| vec![1.0; m]),
        unstable,
        prune: prune_min_damping.map(|z| PruneRule {
            min_damping_ratio: z,
            min_frequency: prune_min_frequency,
            floor_damping_ratio: prune_floor_damping,
        }),
        time_advance,
        estimate_d,
        refit_sweeps,
        refine_iterations,
        enforce_passivity,
        metric_band,
    };
    let id = py
        .detach(|| -> anyhow::Result<_> {
            let data = FrequencyResponse::new(omega, samples)?;
            // As `fwt-sim ident`: sequential dense kernels give the same model on every machine
            // (the SVD blocking depends on the thread count); the previous setting is restored.
            let before = faer::get_global_parallelism();
            faer::set_global_parallelism(faer::Par::Seq);
            let id = identify(&data, &settings);
            faer::set_global_parallelism(before);
            Ok(id?)
        })
        .map_err(py_err)?;
    let model = &id.model;
    let d = PyDict::new(py);
    d.set_item("A", to_py_mat(py, &model.a))?;
    d.set_item("B", to_py_mat(py, &model.b))?;
    d.set_item("C", to_py_mat(py, &model.c))?;
    d.set_item("D", to_py_mat(py, &model.d))?;
    d.set_item("time_advance", model.time_advance)?;
    d.set_item(
        "poles",
        poles(py, &model.poles().map_err(|e| py_err(e.into()))?),
    )?;
    d.set_item("pruned_poles", poles(py, &id.pruned_poles))?;
    d.set_item("unstable_poles", poles(py, &id.unstable_poles))?;
    d.set_item(
        "singular_values",
        Array1::from(id.singular_values.clone()).into_pyarray(py),
    )?;
    d.set_item("entry_errors", to_py_mat(py, &id.entry_errors))?;
    d.set_item("entry_errors_all", to_py_mat(py, &id.entry_errors_all))?;
    Ok(d)
}

/// The frequency response `C (iωI − A)⁻¹ B + D` of a model at `omega` (rad/s), shape
/// (frequencies, outputs, inputs) (`fwt_ident::StateSpace::freq_responses`).
#[pyfunction]
#[allow(non_snake_case)]
fn freq_response<'py>(
    py: Python<'py>,
    A: PyReadonlyArray2<'py, f64>,
    B: PyReadonlyArray2<'py, f64>,
    C: PyReadonlyArray2<'py, f64>,
    D: PyReadonlyArray2<'py, f64>,
    omega: Vec<f64>,
) -> PyResult<Bound<'py, numpy::PyArray3<Complex64>>> {
    let model = StateSpace::new(
        from_py_mat(&A),
        from_py_mat(&B),
        from_py_mat(&C),
        from_py_mat(&D),
    )
    .map_err(|e| py_err(e.into()))?;
    let k = model.freq_responses(&omega);
    let (p, m) = (model.n_outputs(), model.n_inputs());
    Ok(Array3::from_shape_fn((omega.len(), p, m), |(f, i, j)| k[f][(i, j)]).into_pyarray(py))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("FwtError", py.get_type::<FwtError>())?;
    m.add("CaseError", py.get_type::<CaseError>())?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(bvp2d, m)?)?;
    m.add_function(wrap_pyfunction!(ident, m)?)?;
    m.add_function(wrap_pyfunction!(freq_response, m)?)?;
    m.add_class::<Section>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
