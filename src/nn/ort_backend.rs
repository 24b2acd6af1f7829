//! ONNX Runtime through `ort` (native only), loaded at run time from the PyPI wheel's dylib.
//!
//! The library is looked for once per process: `ORT_DYLIB_PATH`, then the repository's `.venv`
//! (relative to the working directory, then to the checkout this crate was built from). When none
//! loads, `Backend::default_native()` picks the built-in interpreter and the reason is logged; nothing here panics on a
//! missing library, because no `ort` call is made before one has loaded. `SCENEWALK_ORT=off` turns
//! ONNX Runtime off (to compare with the built-in interpreter, or to test the fallback).

use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use ort::environment::Environment;
use ort::session::{Session, SessionInputValue, SessionInputs};
use ort::value::{Outlet, TensorElementType, TensorRef, ValueType};

use super::signature::{GraphTensor, Signature};
use super::{NnError, Tensor};

const NAME: &str = "ONNX Runtime";

struct Loaded {
    env: Environment,
    path: PathBuf,
}

static LOADED: OnceLock<Result<Loaded, String>> = OnceLock::new();

/// Where the dylib is looked for, in order.
pub fn dylib_candidates() -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Some(p) = std::env::var_os("ORT_DYLIB_PATH").filter(|p| !p.is_empty()) {
        out.push(PathBuf::from(p));
    }
    let mut roots = Vec::new();
    if let Ok(cwd) = std::env::current_dir() {
        roots.push(cwd);
    }
    roots.push(PathBuf::from(env!("CARGO_MANIFEST_DIR")));
    roots.dedup();
    for root in roots {
        out.extend(venv_dylibs(&root.join(".venv")));
    }
    out
}

/// `libonnxruntime.so*` under `<venv>/lib/python3*/site-packages/onnxruntime/capi/`.
fn venv_dylibs(venv: &Path) -> Vec<PathBuf> {
    let Ok(pythons) = std::fs::read_dir(venv.join("lib")) else { return Vec::new() };
    let mut found = Vec::new();
    for python in pythons.flatten() {
        let capi = python.path().join("site-packages/onnxruntime/capi");
        let Ok(files) = std::fs::read_dir(&capi) else { continue };
        for f in files.flatten() {
            let name = f.file_name().to_string_lossy().into_owned();
            let is_lib =
                name.starts_with("libonnxruntime.so") || name == "libonnxruntime.dylib" || name == "onnxruntime.dll";
            if is_lib && !name.contains("providers") {
                found.push(f.path());
            }
        }
    }
    found.sort();
    found
}

fn load() -> Result<Loaded, String> {
    if std::env::var("SCENEWALK_ORT").is_ok_and(|v| v == "off" || v == "0") {
        return Err("turned off by SCENEWALK_ORT".to_owned());
    }
    let candidates = dylib_candidates();
    if candidates.is_empty() {
        return Err(
            "no libonnxruntime found: set ORT_DYLIB_PATH or install the onnxruntime wheel into .venv".to_owned()
        );
    }
    let mut tried = Vec::new();
    for path in candidates {
        let path = std::path::absolute(&path).unwrap_or(path);
        // A bad library must not take the app down: ort asserts on a few malformed ones.
        let attempt =
            std::panic::catch_unwind(|| ort::init_from(&path).map(|b| b.with_name("scenewalk").with_telemetry(false)));
        match attempt {
            Ok(Ok(builder)) => match builder.build() {
                Ok(env) => return Ok(Loaded { env, path }),
                Err(e) => tried.push(format!("{}: {e}", path.display())),
            },
            Ok(Err(e)) => tried.push(e.to_string()),
            Err(_) => tried.push(format!("{}: loading panicked", path.display())),
        }
    }
    Err(tried.join("; "))
}

fn loaded() -> Result<&'static Loaded, NnError> {
    LOADED.get_or_init(load).as_ref().map_err(|reason| NnError::Unavailable { backend: NAME, reason: reason.clone() })
}

/// Whether ONNX Runtime loaded (tries once per process).
pub fn is_available() -> bool {
    loaded().is_ok()
}

/// The dylib that loaded, for status lines and reports.
pub fn dylib_path() -> Option<&'static Path> {
    loaded().ok().map(|l| l.path.as_path())
}

/// Why ONNX Runtime is not available, if it is not.
pub fn unavailable_reason() -> Option<String> {
    loaded().err().map(|e| e.to_string())
}

pub(crate) struct OrtModel {
    // `Session::run` takes `&mut self`; the lock keeps `Model::run(&self)` usable across threads.
    session: Mutex<Session>,
    inputs: Vec<String>,
    outputs: Vec<String>,
}

impl OrtModel {
    pub(crate) fn load(onnx: &[u8], file: &str) -> Result<(OrtModel, Signature), NnError> {
        let loaded = loaded()?;
        let fail = |message: String| NnError::Onnx { file: file.to_owned(), backend: NAME, message };
        let mut builder = Session::builder(&loaded.env).map_err(|e| fail(e.to_string()))?;
        if let Some(n) = intra_threads() {
            builder = builder.with_intra_threads(n).map_err(|e| fail(e.to_string()))?;
        }
        let session = builder.commit_from_memory(onnx).map_err(|e| fail(e.to_string()))?;
        let sig = Signature {
            inputs: session.inputs().iter().map(graph_tensor).collect(),
            outputs: session.outputs().iter().map(graph_tensor).collect(),
        };
        let inputs = sig.inputs.iter().map(|g| g.name.clone()).collect();
        let outputs = sig.outputs.iter().map(|g| g.name.clone()).collect();
        Ok((OrtModel { session: Mutex::new(session), inputs, outputs }, sig))
    }

    pub(crate) fn input_names(&self) -> &[String] {
        &self.inputs
    }

    pub(crate) fn output_names(&self) -> &[String] {
        &self.outputs
    }

    /// Runs with the inputs in graph order; returns the outputs in graph order.
    pub(crate) fn run(&self, inputs: &[&Tensor], file: &str) -> Result<Vec<Tensor>, NnError> {
        let fail = |message: String| NnError::Run { file: file.to_owned(), backend: NAME, message };
        let mut values: Vec<(Cow<'_, str>, SessionInputValue<'_>)> = Vec::with_capacity(inputs.len());
        for (name, t) in self.inputs.iter().zip(inputs) {
            let view =
                TensorRef::from_array_view((t.shape.as_slice(), t.data.as_slice())).map_err(|e| fail(e.to_string()))?;
            values.push((Cow::Borrowed(name.as_str()), view.into()));
        }
        // A panic elsewhere while holding the lock leaves the session itself intact.
        let mut session = self.session.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        let outputs = session.run(SessionInputs::from(values)).map_err(|e| fail(e.to_string()))?;
        let mut out = Vec::with_capacity(self.outputs.len());
        for name in &self.outputs {
            let value = outputs.get(name).ok_or_else(|| fail(format!("no output `{name}`")))?;
            let (shape, data) = value.try_extract_tensor::<f32>().map_err(|e| fail(format!("output `{name}`: {e}")))?;
            let shape = shape.iter().map(|&d| usize::try_from(d).unwrap_or(0)).collect();
            out.push(Tensor { shape, data: data.to_vec() });
        }
        Ok(out)
    }
}

/// ONNX Runtime's intra-op threads: 1 unless `SCENEWALK_ORT_THREADS` says otherwise (0 = its own
/// default, one per core). One thread measured faster on every model here (2 busy cores): the pool's
/// spinning competes with the app's own threads.
fn intra_threads() -> Option<usize> {
    match std::env::var("SCENEWALK_ORT_THREADS").ok().and_then(|v| v.parse::<usize>().ok()) {
        Some(0) => None,
        Some(n) => Some(n),
        None => Some(1),
    }
}

fn graph_tensor(outlet: &Outlet) -> GraphTensor {
    let (shape, other_dtype) = match outlet.dtype() {
        ValueType::Tensor { ty, shape, .. } => {
            let dims = shape.iter().map(|&d| usize::try_from(d).ok()).collect();
            (Some(dims), (*ty != TensorElementType::Float32).then(|| format!("{ty}")))
        }
        other => (None, Some(format!("{other:?}"))),
    };
    GraphTensor { name: outlet.name().to_owned(), shape, other_dtype }
}
