//! The `celhull` Python package's extension module (`celhull._celhull`): a thin layer that turns
//! Python arguments into the library's [`OptionSet`], [`BakeOptions`] and batch jobs and calls
//! the library, as the command line does. No bake logic lives here.
//!
//! Keyword options are the command line's long names with underscores, taken from the library's
//! own settings table ([`OptionSet::settings`]): a new bake setting needs no change here.
//! Every bake runs with the GIL released, so Python threads bake in parallel.

use celhull::frontend::batch::{self as library_batch, FileReport, Job, Report, Settings, Status};
use celhull::settings::config::{self, Config};
use celhull::settings::options::BadKind;
use celhull::{BakeOptions, LoadOptions, OptionSet};
use pyo3::exceptions::{PyException, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::pybacked::PyBackedBytes;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::Value;
use std::path::{Path, PathBuf};

pyo3::create_exception!(
    celhull,
    Error,
    PyException,
    "Bad input or an output that could not be written: the command line's one-line message \
     (the file, then the problem). For a failed bake, `report` holds the file's report entry."
);

/// The Python name of a setting (`width-frac` -> `width_frac`).
fn py_name(key: &str) -> String {
    key.replace('-', "_")
}

/// The flags the messages of the library name, longest first (so that `--width-frac` is not
/// taken for `--width`).
fn flags() -> Vec<String> {
    let mut keys: Vec<String> = OptionSet::settings().into_iter().map(|s| s.key).collect();
    keys.extend(["exclude-material".into(), "exclude-mesh".into()]);
    keys.sort_by_key(|k| std::cmp::Reverse(k.len()));
    keys
}

/// A library message about options with its flags (`--width-frac`) as Python names.
fn python_message(message: &str) -> String {
    let mut out = message.to_string();
    for key in flags() {
        out = out.replace(&format!("--{key}"), &py_name(&key));
    }
    out
}

/// A Python option value as the JSON value a config would give (None: not given).
fn json_value(name: &str, value: &Bound<'_, PyAny>) -> PyResult<Option<Value>> {
    if value.is_none() {
        return Ok(None);
    }
    // bool before int: a Python bool is an int.
    if value.is_instance_of::<PyBool>() {
        return Ok(Some(Value::Bool(value.extract()?)));
    }
    if value.is_instance_of::<PyInt>() {
        let n: i64 = value
            .extract()
            .map_err(|_| PyValueError::new_err(format!("{name}={value}: out of range")))?;
        return Ok(Some(Value::from(n)));
    }
    if value.is_instance_of::<PyFloat>() {
        let x: f64 = value.extract()?;
        return serde_json::Number::from_f64(x)
            .map(|n| Some(Value::Number(n)))
            .ok_or_else(|| PyValueError::new_err(format!("{name}={x}: must be a finite number")));
    }
    if value.is_instance_of::<PyString>() {
        return Ok(Some(Value::String(value.extract()?)));
    }
    Err(PyTypeError::new_err(format!(
        "{name}: expected a number, a string or a bool, got {}",
        value.get_type().name()?
    )))
}

/// The settings given as keyword arguments, checked name by name against the settings table.
fn option_set(function: &str, options: Option<&Bound<'_, PyDict>>) -> PyResult<OptionSet> {
    let mut values = Vec::new();
    if let Some(options) = options {
        for (name, value) in options.iter() {
            let name: String = name.extract()?;
            if let Some(v) = json_value(&name, &value)? {
                values.push((name.replace('_', "-"), v, value));
            }
        }
    }
    let pairs: Vec<(String, Value)> = values
        .iter()
        .map(|(k, v, _)| (k.clone(), v.clone()))
        .collect();
    OptionSet::from_values(&pairs).map_err(|bad| {
        let name = py_name(&bad.key);
        let given = values
            .iter()
            .find(|(k, _, _)| *k == bad.key)
            .and_then(|(_, _, v)| v.repr().ok())
            .map(|r| r.to_string())
            .unwrap_or_default();
        match bad.kind {
            BadKind::Unknown => PyTypeError::new_err(format!(
                "{function}() got an unexpected keyword argument '{name}' (celhull options: {})",
                OptionSet::settings()
                    .iter()
                    .map(|s| py_name(&s.key))
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
            BadKind::Type => {
                PyTypeError::new_err(format!("{name}={given}: {}", python_message(&bad.message)))
            }
            BadKind::Value => {
                PyValueError::new_err(format!("{name}={given}: {}", python_message(&bad.message)))
            }
        }
    })
}

/// What every bake call takes besides the settings.
struct Request {
    set: OptionSet,
    base: BakeOptions,
    config: Option<Config>,
    load: LoadOptions,
}

impl Request {
    fn new(
        function: &str,
        config: Option<PathBuf>,
        allow_external: bool,
        exclude_material: Vec<String>,
        exclude_mesh: Vec<String>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Request> {
        let set = option_set(function, options)?;
        let base = config::command_line_base(&set, &exclude_material, &exclude_mesh)
            .map_err(|e| PyValueError::new_err(python_message(&e)))?;
        let config = config
            .map(|p| Config::load(&p))
            .transpose()
            .map_err(|e| Error::new_err(e.to_string()))?;
        Ok(Request {
            set,
            base,
            config,
            load: LoadOptions { allow_external },
        })
    }

    /// The options of one input: the base, the config's layers for it, then the settings.
    fn options_for(&self, input: &Path) -> BakeOptions {
        config::options_for(self.config.as_ref(), input, &self.base, &self.set)
    }
}

/// One of the library's report types as Python objects, through its JSON: exactly what a
/// reader of `--report` gets from `json.load`.
fn to_python<'py>(py: Python<'py>, json: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(json).map_err(|e| PyValueError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// Python objects (report entries) as one of the library's report types, through JSON.
fn from_python<T: serde::de::DeserializeOwned>(value: &Bound<'_, PyAny>) -> PyResult<T> {
    let text: String = value
        .py()
        .import("json")?
        .call_method1("dumps", (value,))?
        .extract()?;
    serde_json::from_str(&text).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// celhull.Error for a failed file, with its report entry as `report`.
fn file_error(py: Python<'_>, report: &FileReport) -> PyErr {
    let message = report
        .error
        .clone()
        .unwrap_or_else(|| format!("{}: failed", report.input));
    let err = Error::new_err(message);
    if let Ok(entry) = to_python(py, report) {
        let _ = err.value(py).setattr("report", entry);
    }
    err
}

/// Inputs: one path, or a list or tuple of paths, folders and globs.
fn inputs_of(value: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    let one = |v: &Bound<'_, PyAny>| -> PyResult<String> {
        let path: PathBuf = v.extract()?;
        Ok(path.to_string_lossy().into_owned())
    };
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        value.try_iter()?.map(|v| one(&v?)).collect()
    } else {
        Ok(vec![one(value)?])
    }
}

/// Bake `input` (.gltf, .glb, .vrm or .obj) into `output` (.glb, .vrm or .gltf), as
/// `celhull bake INPUT -o OUTPUT`, and return the file's entry of the `--report` JSON.
///
/// Options are the command line's long names with underscores (`width=`, `width_frac=`,
/// `color=`, `hull_as=`, ...; see `celhull.OPTIONS`). `config` names a `celhull.toml` (none is
/// looked for). An output that is current is left alone (`status` "up-to-date") unless
/// `force`. Raises `celhull.Error` for bad input (nothing is written), `TypeError` or
/// `ValueError` for a bad option. The GIL is released while it bakes.
#[pyfunction]
#[pyo3(signature = (input, output, *, config=None, force=false, allow_external=false, exclude_material=Vec::new(), exclude_mesh=Vec::new(), **options))]
#[allow(clippy::too_many_arguments)]
fn bake<'py>(
    py: Python<'py>,
    input: PathBuf,
    output: PathBuf,
    config: Option<PathBuf>,
    force: bool,
    allow_external: bool,
    exclude_material: Vec<String>,
    exclude_mesh: Vec<String>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let request = Request::new(
        "bake",
        config,
        allow_external,
        exclude_material,
        exclude_mesh,
        options,
    )?;
    if library_batch::same_file(&input, &output) {
        return Err(PyValueError::new_err(format!(
            "{}: the output is the input; give another output",
            output.display()
        )));
    }
    let job = Job {
        options: request.options_for(&input),
        input,
        output,
    };
    let settings = Settings {
        load: request.load.clone(),
        force,
        ..Settings::default()
    };
    let report = py.detach(|| library_batch::bake_file(&job, &settings));
    if report.status == Status::Failed {
        return Err(file_error(py, &report));
    }
    to_python(py, &report)
}

/// Bake a model held in memory and return the baked GLB: the bytes `celhull bake NAME -o
/// x.glb` writes for a file `name` holding `data` (GLB, glTF JSON, or OBJ when `name` ends in
/// `.obj`). `name` anchors relative URIs and names the model in errors. Returns the GLB and
/// the report entry (`output` empty).
#[pyfunction]
#[pyo3(signature = (data, name=PathBuf::from("model.glb"), *, config=None, allow_external=false, exclude_material=Vec::new(), exclude_mesh=Vec::new(), **options))]
#[allow(clippy::too_many_arguments)]
fn bake_bytes<'py>(
    py: Python<'py>,
    data: PyBackedBytes,
    name: PathBuf,
    config: Option<PathBuf>,
    allow_external: bool,
    exclude_material: Vec<String>,
    exclude_mesh: Vec<String>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyBytes>, Bound<'py, PyAny>)> {
    let request = Request::new(
        "bake_bytes",
        config,
        allow_external,
        exclude_material,
        exclude_mesh,
        options,
    )?;
    let options = request.options_for(&name);
    let load = request.load.clone();
    let result = py.detach(|| library_batch::bake_bytes(&data, &name, &options, &load));
    match result {
        Ok((glb, report)) => Ok((PyBytes::new(py, &glb), to_python(py, &report)?)),
        Err(e) => Err(Error::new_err(e.to_string())),
    }
}

/// Remove everything celhull added (as `celhull strip INPUT -o OUTPUT`); returns what was
/// removed: `primitives`, `meshes`, `materials` and `bytes`.
#[pyfunction]
#[pyo3(signature = (input, output, *, allow_external=false))]
fn strip<'py>(
    py: Python<'py>,
    input: PathBuf,
    output: PathBuf,
    allow_external: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let load = LoadOptions { allow_external };
    let result = py.detach(|| -> celhull::Result<celhull::StripReport> {
        let mut doc = celhull::asset::load::load(&input, &load)?;
        let report = celhull::strip(&mut doc)?;
        doc.save(&output, &celhull::SaveOptions::default())?;
        Ok(report)
    });
    let report = result.map_err(|e| Error::new_err(e.to_string()))?;
    let out = PyDict::new(py);
    out.set_item("primitives", report.primitives)?;
    out.set_item("meshes", report.meshes)?;
    out.set_item("materials", report.materials)?;
    out.set_item("bytes", report.bytes)?;
    Ok(out)
}

/// What is in a model: the object `celhull inspect PATH --json` prints.
#[pyfunction]
#[pyo3(signature = (path, *, allow_external=false))]
fn inspect<'py>(
    py: Python<'py>,
    path: PathBuf,
    allow_external: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let load = LoadOptions { allow_external };
    let summary = py
        .detach(|| {
            let doc = celhull::asset::load::load(&path, &load)?;
            celhull::frontend::inspect::inspect(&doc)
        })
        .map_err(|e| Error::new_err(e.to_string()))?;
    to_python(py, &summary)
}

/// Bake many files (paths, folders, globs) into `out_dir`, mirroring their tree, as `celhull
/// bake INPUTS --out-dir OUT_DIR --report R`, and return the report (schema `celhull-report`).
/// A bad file does not stop the others: it is `failed` in the report. `threads`: files baked
/// at once (default: one per core).
#[pyfunction]
#[pyo3(signature = (inputs, out_dir, config=None, suffix=None, force=false, threads=None, *, allow_external=false, exclude_material=Vec::new(), exclude_mesh=Vec::new(), **options))]
#[allow(clippy::too_many_arguments)]
fn batch<'py>(
    py: Python<'py>,
    inputs: &Bound<'py, PyAny>,
    out_dir: PathBuf,
    config: Option<PathBuf>,
    suffix: Option<String>,
    force: bool,
    threads: Option<usize>,
    allow_external: bool,
    exclude_material: Vec<String>,
    exclude_mesh: Vec<String>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    if threads == Some(0) {
        return Err(PyValueError::new_err("threads=0: give at least 1"));
    }
    let request = Request::new(
        "batch",
        config,
        allow_external,
        exclude_material,
        exclude_mesh,
        options,
    )?;
    let inputs = inputs_of(inputs)?;
    let suffix = suffix.unwrap_or_default();
    let settings = Settings {
        load: request.load.clone(),
        in_place: false,
        force,
        workers: threads.unwrap_or(0),
    };
    let report = py.detach(|| -> Result<Report, String> {
        let jobs = library_batch::jobs(
            &inputs,
            &out_dir,
            &suffix,
            request.config.as_ref(),
            &request.base,
            &request.set,
        )?;
        Ok(library_batch::run(&jobs, &settings, &library_batch::Quiet))
    });
    to_python(py, &report.map_err(Error::new_err)?)
}

/// The (input, output) pairs `batch` (and `celhull bake INPUTS --out-dir OUT_DIR`) would bake,
/// in its order: for spreading a batch over other workers.
#[pyfunction]
#[pyo3(signature = (inputs, out_dir, suffix=None))]
fn plan(
    inputs: &Bound<'_, PyAny>,
    out_dir: PathBuf,
    suffix: Option<String>,
) -> PyResult<Vec<(String, String)>> {
    let inputs = inputs_of(inputs)?;
    let jobs = library_batch::jobs(
        &inputs,
        &out_dir,
        &suffix.unwrap_or_default(),
        None,
        &BakeOptions::default(),
        &OptionSet::default(),
    )
    .map_err(Error::new_err)?;
    Ok(jobs
        .into_iter()
        .map(|j| {
            (
                j.input.display().to_string(),
                j.output.display().to_string(),
            )
        })
        .collect())
}

/// A `--report` object over file entries baked apart (by `bake` on other workers): the
/// summary summed as a batch sums it. `ms`: the whole run's wall time; `workers`: how many
/// baked at once.
#[pyfunction]
#[pyo3(signature = (files, ms=0.0, workers=1))]
fn report<'py>(
    py: Python<'py>,
    files: &Bound<'py, PyAny>,
    ms: f64,
    workers: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let files: Vec<FileReport> = from_python(files)?;
    to_python(py, &Report::new(files, ms, workers))
}

/// Check bake options as `bake` would (`TypeError` or `ValueError` naming the option, and
/// `celhull.Error` for a bad config), baking nothing: for a driver that sends bakes elsewhere.
#[pyfunction]
#[pyo3(signature = (*, config=None, exclude_material=Vec::new(), exclude_mesh=Vec::new(), **options))]
fn check_options(
    config: Option<PathBuf>,
    exclude_material: Vec<String>,
    exclude_mesh: Vec<String>,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<()> {
    Request::new(
        "check_options",
        config,
        false,
        exclude_material,
        exclude_mesh,
        options,
    )
    .map(|_| ())
}

/// Every bake option the keyword arguments take, by Python name, with its help text (and
/// the values it takes), from the library's settings table.
fn options_table(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let table = PyDict::new(py);
    for s in OptionSet::settings() {
        let help = if s.values.is_empty() {
            s.help
        } else {
            format!("{} (one of: {})", s.help, s.values.join(", "))
        };
        table.set_item(py_name(&s.key), help)?;
    }
    Ok(table)
}

/// celhull: bake inverted-hull cel outlines into glTF, GLB, VRM and OBJ assets.
#[pymodule]
fn _celhull(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("Error", m.py().get_type::<Error>())?;
    m.add("OPTIONS", options_table(m.py())?)?;
    m.add_function(wrap_pyfunction!(bake, m)?)?;
    m.add_function(wrap_pyfunction!(bake_bytes, m)?)?;
    m.add_function(wrap_pyfunction!(strip, m)?)?;
    m.add_function(wrap_pyfunction!(inspect, m)?)?;
    m.add_function(wrap_pyfunction!(batch, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(report, m)?)?;
    m.add_function(wrap_pyfunction!(check_options, m)?)?;
    Ok(())
}
