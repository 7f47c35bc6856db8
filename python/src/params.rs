//! The keywords of `rbfskel.skeletonize`: the CLI's flags with underscores,
//! read into [`Params`] on top of [`Params::default`], and parameter errors
//! worded in keyword terms.

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat};
use rbfskel_pipeline::{ParamError, Params};

/// Each keyword and the path in [`Params`] it sets, which is how
/// [`ParamError`] names a parameter. The order is the CLI's.
pub const KEYWORDS: &[(&str, &str)] = &[
    ("rbf_radius", "fit.rbf_radius"),
    ("lambda_surf", "fit.lambda.surf"),
    ("lambda_ex", "fit.lambda.ex"),
    ("offset", "fit.constraints.offset"),
    ("step", "shrink.step"),
    ("refinements", "shrink.refinements"),
    ("max_steps", "shrink.max_steps"),
    ("max_turn", "shrink.max_turn"),
    ("cluster_range", "cluster_range"),
    ("snake_alpha", "snake.alpha"),
    ("snake_beta", "snake.beta"),
    ("snake_gamma", "snake.gamma"),
    ("max_memory", "max_memory_bytes"),
    ("no_prune", "prune.enabled"),
    ("no_centre", "centre.enabled"),
    ("no_centre_clusters", "centre.clusters"),
    ("no_centre_flat", "centre.flat"),
    ("spur_factor", "prune.spur_factor"),
    ("pou_spacing", "fit.sample_spacing"),
    ("csrbf_support", "fit.csrbf.support"),
    ("max_edge", "fit.max_edge"),
    ("sheet_points", "fit.thin_sample_max_points"),
    ("no_thin_split", "fit.thin_split_max_triangles"),
    ("no_straighten", "straighten.enabled"),
    ("no_extend", "extend.enabled"),
];

/// A parameter error in keyword terms: `lambda_surf must be a positive
/// number, got 0`, as the CLI says it with `--lambda-surf`.
pub fn param_message(e: &ParamError) -> String {
    let name = KEYWORDS.iter().find(|(_, p)| *p == e.param).map_or(e.param, |(k, _)| k);
    format!("{name} must be {}, got {}", e.rule, e.value)
}

/// The parameters the keywords in `kwargs` ask for, on top of the defaults.
/// An unknown keyword is a `TypeError` naming it, as Python's own are; a
/// value of the wrong type a `TypeError`, one out of its range a
/// `ValueError` (the range checks are [`Params::validate`]'s, run later).
pub fn from_kwargs(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Params> {
    let mut p = Params::default();
    let Some(kwargs) = kwargs else { return Ok(p) };
    for (key, value) in kwargs.iter() {
        let key: String = key.extract()?;
        apply(&mut p, &key, &value)?;
    }
    Ok(p)
}

fn apply(p: &mut Params, key: &str, v: &Bound<'_, PyAny>) -> PyResult<()> {
    match key {
        "rbf_radius" => p.fit.rbf_radius = optional(v, |v| float(key, v))?,
        "lambda_surf" => p.fit.lambda.surf = float(key, v)?,
        "lambda_ex" => p.fit.lambda.ex = float(key, v)?,
        "offset" => p.fit.constraints.offset = float(key, v)?,
        "step" => p.shrink.step = float(key, v)?,
        "refinements" => p.shrink.refinements = int(key, v)?,
        "max_steps" => p.shrink.max_steps = int(key, v)?,
        "max_turn" => p.shrink.max_turn = float(key, v)?,
        "cluster_range" => p.cluster_range = optional(v, |v| float(key, v))?,
        "snake_alpha" => p.snake.alpha = float(key, v)?,
        "snake_beta" => p.snake.beta = float(key, v)?,
        "snake_gamma" => p.snake.gamma = float(key, v)?,
        "max_memory" => p.max_memory_bytes = optional(v, |v| int(key, v))?,
        "no_prune" => p.prune.enabled = !boolean(key, v)?,
        "no_centre" => p.centre.enabled = !boolean(key, v)?,
        "no_centre_clusters" => p.centre.clusters = !boolean(key, v)?,
        "no_centre_flat" => p.centre.flat = !boolean(key, v)?,
        "spur_factor" => p.prune.spur_factor = float(key, v)?,
        "pou_spacing" => p.fit.sample_spacing = float(key, v)?,
        "csrbf_support" => p.fit.csrbf.support = float(key, v)?,
        "max_edge" => p.fit.max_edge = float(key, v)?,
        "sheet_points" => p.fit.thin_sample_max_points = int(key, v)?,
        "no_thin_split" => {
            if boolean(key, v)? {
                p.fit.thin_split_max_triangles = 0;
            }
        }
        "no_straighten" => p.straighten.enabled = !boolean(key, v)?,
        // As the CLI's flag: neither the leaf walk nor the trace.
        "no_extend" => {
            let on = !boolean(key, v)?;
            p.extend.enabled = on;
            p.trace.enabled = on;
        }
        _ => {
            let names: Vec<&str> = KEYWORDS.iter().map(|(k, _)| *k).collect();
            return Err(PyTypeError::new_err(format!(
                "skeletonize() got an unexpected keyword argument '{key}'; the parameters are solver, threads, \
                 progress, {}",
                names.join(", ")
            )));
        }
    }
    Ok(())
}

/// The default of every keyword, `None` where the mesh decides.
pub fn defaults<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let p = Params::default();
    let d = PyDict::new(py);
    d.set_item("solver", p.fit.solver.name())?;
    d.set_item("rbf_radius", p.fit.rbf_radius)?;
    d.set_item("lambda_surf", p.fit.lambda.surf)?;
    d.set_item("lambda_ex", p.fit.lambda.ex)?;
    d.set_item("offset", p.fit.constraints.offset)?;
    d.set_item("step", p.shrink.step)?;
    d.set_item("refinements", p.shrink.refinements)?;
    d.set_item("max_steps", p.shrink.max_steps)?;
    d.set_item("max_turn", p.shrink.max_turn)?;
    d.set_item("cluster_range", p.cluster_range)?;
    d.set_item("snake_alpha", p.snake.alpha)?;
    d.set_item("snake_beta", p.snake.beta)?;
    d.set_item("snake_gamma", p.snake.gamma)?;
    d.set_item("max_memory", p.max_memory_bytes)?;
    d.set_item("no_prune", !p.prune.enabled)?;
    d.set_item("no_centre", !p.centre.enabled)?;
    d.set_item("no_centre_clusters", !p.centre.clusters)?;
    d.set_item("no_centre_flat", !p.centre.flat)?;
    d.set_item("spur_factor", p.prune.spur_factor)?;
    d.set_item("pou_spacing", p.fit.sample_spacing)?;
    d.set_item("csrbf_support", p.fit.csrbf.support)?;
    d.set_item("max_edge", p.fit.max_edge)?;
    d.set_item("sheet_points", p.fit.thin_sample_max_points)?;
    d.set_item("no_thin_split", p.fit.thin_split_max_triangles == 0)?;
    d.set_item("no_straighten", !p.straighten.enabled)?;
    d.set_item("no_extend", !p.extend.enabled)?;
    Ok(d)
}

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type().name().map_or_else(|_| "?".into(), |n| n.to_string())
}

fn optional<T>(v: &Bound<'_, PyAny>, f: impl FnOnce(&Bound<'_, PyAny>) -> PyResult<T>) -> PyResult<Option<T>> {
    if v.is_none() {
        Ok(None)
    } else {
        f(v).map(Some)
    }
}

/// A real number; `True` is not one here, though Python lets it be 1.
fn float(key: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    if v.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!("{key} must be a number, got bool")));
    }
    v.extract::<f64>().map_err(|_| PyTypeError::new_err(format!("{key} must be a number, got {}", type_name(v))))
}

/// A whole number in `T`'s range: a float, even 3.0, is refused, as the
/// CLI refuses `--max-steps 3.5`.
fn int<T: TryFrom<i128>>(key: &str, v: &Bound<'_, PyAny>) -> PyResult<T> {
    if v.is_instance_of::<PyBool>() || v.is_instance_of::<PyFloat>() {
        return Err(PyTypeError::new_err(format!("{key} must be an integer, got {}", type_name(v))));
    }
    let i: i128 =
        v.extract().map_err(|_| PyTypeError::new_err(format!("{key} must be an integer, got {}", type_name(v))))?;
    T::try_from(i).map_err(|_| {
        let what = if i < 0 { "a non-negative integer" } else { "a smaller integer" };
        PyValueError::new_err(format!("{key} must be {what}, got {i}"))
    })
}

fn boolean(key: &str, v: &Bound<'_, PyAny>) -> PyResult<bool> {
    v.extract::<bool>().map_err(|_| PyTypeError::new_err(format!("{key} must be True or False, got {}", type_name(v))))
}
