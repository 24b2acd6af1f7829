//! ONNX inference behind one small interface: a model card, a [`Model`] that checks the card against
//! the file at load, and [`Tensor`]s of f32 in and out.
//!
//! Two runtimes: ONNX Runtime (`ort`, native only, loaded at run time) and the built-in interpreter
//! (`builtin/`, pure Rust, native and wasm32). [`Backend::default_native`] takes ONNX Runtime when
//! its library loads (faster on the transformer decoders), else the built-in one.
//!
//! Checks: `cargo test --test nn` (golden vectors of every card in `models/` and
//! `tests/fixtures/nn/`, on both runtimes), `cargo bench --bench nn`, and the interpreter in wasm32
//! under node: `tools/nn-wasm-bench/run.sh`.

mod builtin;
mod card;
mod error;
mod golden;
#[cfg(not(target_arch = "wasm32"))]
pub mod ort_backend;
mod signature;
mod tensor;

pub use card::{Dim, ModelCard, TensorSpec, sha256_hex};
pub use error::NnError;
pub use golden::{GoldenCase, parse_golden};
pub use tensor::Tensor;

use builtin::BuiltinModel;
#[cfg(not(target_arch = "wasm32"))]
use ort_backend::OrtModel;

/// Which runtime executes a model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Backend {
    Builtin,
    Ort,
}

impl Backend {
    pub fn name(self) -> &'static str {
        match self {
            Backend::Builtin => builtin::NAME,
            Backend::Ort => "ONNX Runtime",
        }
    }

    /// A short name for file names and benchmark ids.
    pub fn id(self) -> &'static str {
        match self {
            Backend::Builtin => "builtin",
            Backend::Ort => "ort",
        }
    }

    /// ONNX Runtime when its library loads (faster on the transformer decoders), else the built-in
    /// interpreter; the built-in one on wasm32, where `ort` does not build.
    pub fn default_native() -> Backend {
        #[cfg(not(target_arch = "wasm32"))]
        {
            if ort_backend::is_available() {
                return Backend::Ort;
            }
            static NOTE: std::sync::Once = std::sync::Once::new();
            NOTE.call_once(|| {
                let reason = ort_backend::unavailable_reason().unwrap_or_default();
                log::info!("nn: using the built-in interpreter, ONNX Runtime is not available ({reason})");
            });
        }
        Backend::Builtin
    }

    /// The backends that can run in this process.
    pub fn available() -> Vec<Backend> {
        #[cfg(not(target_arch = "wasm32"))]
        if ort_backend::is_available() {
            return vec![Backend::Builtin, Backend::Ort];
        }
        vec![Backend::Builtin]
    }
}

enum Runner {
    Builtin(BuiltinModel),
    #[cfg(not(target_arch = "wasm32"))]
    Ort(OrtModel),
}

/// A loaded network whose graph matched its card.
pub struct Model {
    card: ModelCard,
    runner: Runner,
}

impl Model {
    /// Loads `onnx` on `backend` after checking it against `card`: sha256 (when the card has one),
    /// then input and output names, shapes and types.
    pub fn load(onnx: &[u8], card: ModelCard, backend: Backend) -> Result<Model, NnError> {
        card.check_sha256(onnx)?;
        let file = card.onnx_file();
        let name = backend.name();
        let failed = |message| NnError::Onnx { file: file.clone(), backend: name, message };
        let loaded = crate::guard::catch(|| Model::load_on(onnx, &file, backend));
        let (runner, sig) = loaded.map_err(|panic| failed(format!("the runtime failed on this file: {panic}")))??;
        signature::check(&card, &sig)?;
        Ok(Model { card, runner })
    }

    fn load_on(onnx: &[u8], file: &str, backend: Backend) -> Result<(Runner, signature::Signature), NnError> {
        Ok(match backend {
            Backend::Builtin => {
                let (m, sig) = BuiltinModel::load(onnx, file)?;
                (Runner::Builtin(m), sig)
            }
            #[cfg(not(target_arch = "wasm32"))]
            Backend::Ort => {
                let (m, sig) = OrtModel::load(onnx, file)?;
                (Runner::Ort(m), sig)
            }
            #[cfg(target_arch = "wasm32")]
            Backend::Ort => {
                let reason = format!("{file}: ONNX Runtime is not built for wasm32; use Backend::Builtin");
                return Err(NnError::Unavailable { backend: "ONNX Runtime", reason });
            }
        })
    }

    /// Loads `<dir>/<name>.json` and the ONNX file it names.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn from_dir(dir: &std::path::Path, name: &str, backend: Backend) -> Result<Model, NnError> {
        let read = |path: std::path::PathBuf| {
            std::fs::read(&path).map_err(|source| NnError::Io { path: path.display().to_string(), source })
        };
        let card_path = dir.join(format!("{name}.json"));
        let text = read(card_path.clone())?;
        let text = String::from_utf8_lossy(&text);
        let card = ModelCard::from_json(&text, &card_path.display().to_string())?;
        let onnx = read(dir.join(card.onnx_file()))?;
        Model::load(&onnx, card, backend)
    }

    /// A model from its ONNX bytes and card JSON fetched elsewhere (the web app fetches `models/`);
    /// `card_label` names the card in errors.
    pub fn from_bytes(onnx: &[u8], card_json: &str, card_label: &str, backend: Backend) -> Result<Model, NnError> {
        let card = ModelCard::from_json(card_json, card_label)?;
        Model::load(onnx, card, backend)
    }

    /// A network of the app natively: `<name>` from [`models_dir`]. (The web app fetches them.)
    #[cfg(not(target_arch = "wasm32"))]
    pub fn named(name: &str, backend: Backend) -> Result<Model, NnError> {
        Model::from_dir(&models_dir(), name, backend)
    }

    pub fn card(&self) -> &ModelCard {
        &self.card
    }

    pub fn backend(&self) -> Backend {
        match self.runner {
            Runner::Builtin(_) => Backend::Builtin,
            #[cfg(not(target_arch = "wasm32"))]
            Runner::Ort(_) => Backend::Ort,
        }
    }

    /// Runs the network. Every card input must be given once, by name, with a shape the card allows;
    /// the outputs come back in the card's order.
    pub fn run(&self, inputs: &[(&str, Tensor)]) -> Result<Vec<Tensor>, NnError> {
        let file = self.card.onnx_file();
        let bad = |message: String| NnError::Inputs { file: file.clone(), message };
        for (name, t) in inputs {
            let Some(spec) = self.card.input(name) else {
                let known: Vec<&str> = self.card.inputs.iter().map(|s| s.name.as_str()).collect();
                return Err(bad(format!("unknown input `{name}` (inputs: {})", known.join(", "))));
            };
            t.check_len()?;
            if !spec.accepts(&t.shape) {
                return Err(bad(format!("`{name}` has shape {:?}, the card says {}", t.shape, spec.shape_text())));
            }
        }
        let graph_inputs = match &self.runner {
            Runner::Builtin(m) => m.input_names(),
            #[cfg(not(target_arch = "wasm32"))]
            Runner::Ort(m) => m.input_names(),
        };
        let mut ordered = Vec::with_capacity(graph_inputs.len());
        for name in graph_inputs {
            let mut given = inputs.iter().filter(|(n, _)| n == name);
            let Some((_, t)) = given.next() else { return Err(bad(format!("missing input `{name}`"))) };
            if given.next().is_some() {
                return Err(bad(format!("input `{name}` given twice")));
            }
            ordered.push(t);
        }
        let ran = crate::guard::catch(|| match &self.runner {
            Runner::Builtin(m) => m.run(&ordered, &file).map(|o| (o, m.output_names())),
            #[cfg(not(target_arch = "wasm32"))]
            Runner::Ort(m) => m.run(&ordered, &file).map(|o| (o, m.output_names())),
        });
        let (outputs, names) = ran.map_err(|panic| NnError::Run {
            file: file.clone(),
            backend: self.backend().name(),
            message: format!("the runtime failed: {panic}"),
        })??;
        // Card order, which the load-time check guarantees is a permutation of the graph's.
        let mut by_name: Vec<(String, Tensor)> = names.iter().cloned().zip(outputs).collect();
        let mut out = Vec::with_capacity(self.card.outputs.len());
        for spec in &self.card.outputs {
            let Some(ix) = by_name.iter().position(|(n, _)| *n == spec.name) else {
                return Err(NnError::Run {
                    file,
                    backend: self.backend().name(),
                    message: format!("no output `{}`", spec.name),
                });
            };
            out.push(by_name.swap_remove(ix).1);
        }
        Ok(out)
    }
}

/// Where `Model::named` looks natively: `SCENEWALK_MODELS_DIR`, else `./models`, else the checkout's.
#[cfg(not(target_arch = "wasm32"))]
pub fn models_dir() -> std::path::PathBuf {
    if let Some(dir) = std::env::var_os("SCENEWALK_MODELS_DIR").filter(|d| !d.is_empty()) {
        return dir.into();
    }
    let local = std::path::PathBuf::from("models");
    if local.is_dir() { local } else { std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models") }
}
