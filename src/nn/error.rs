//! Errors of the inference layer: each names the model file, the tensor and what was expected.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum NnError {
    /// The motion-matching database beside the models (its own reader's message).
    #[error("{0}")]
    Matching(String),

    #[error("{path}: {source}")]
    Io { path: String, source: std::io::Error },

    #[error("model card {file}: {message}")]
    Card { file: String, message: String },

    #[error("{file}: sha256 is {found}, the model card says {expected}; re-export the model or fix the card")]
    Sha256 { file: String, expected: String, found: String },

    #[error("{file}: {kind} tensors differ from the model card: card has [{expected}], file has [{found}]")]
    TensorNames { file: String, kind: &'static str, expected: String, found: String },

    #[error("{file}: {kind} `{tensor}` has shape {found}, the model card says {expected}")]
    TensorShape { file: String, kind: &'static str, tensor: String, expected: String, found: String },

    #[error("{file}: {kind} `{tensor}` is {found}, the model card says {expected}; only float32 is supported")]
    TensorType { file: String, kind: &'static str, tensor: String, expected: String, found: String },

    #[error("{file}: not a model {backend} can load: {message}")]
    Onnx { file: String, backend: &'static str, message: String },

    #[error("{file}: inputs do not match the model: {message}")]
    Inputs { file: String, message: String },

    #[error("{file}: {backend} failed to run: {message}")]
    Run { file: String, backend: &'static str, message: String },

    #[error("tensor of shape {shape:?} needs {expected} values, got {found}")]
    TensorData { shape: Vec<usize>, expected: usize, found: usize },

    #[error("{backend} is not available: {reason}")]
    Unavailable { backend: &'static str, reason: String },

    #[error("golden vectors {file}: {message}")]
    Golden { file: String, message: String },

    #[error("the {name} network is not loaded yet")]
    NotLoaded { name: &'static str },

    #[error(
        "could not fetch {url}: {reason} (the site serves the models next to the wasm: build it with web/build.sh)"
    )]
    Fetch { url: String, reason: String },
}
