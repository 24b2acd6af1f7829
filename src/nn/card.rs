//! Model cards (`models/<name>.json`): what a network takes and gives, and where it came from.
//!
//! Only `name`, `inputs` and `outputs` are required; the provenance fields are kept as JSON so a card
//! written by a newer exporter still loads, and fields this struct does not name land in `extra`.

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Serialize};
use serde_json::Value;
use sha2::{Digest, Sha256};

use super::NnError;

/// One axis of a tensor in a card: a fixed length, or a named free axis (e.g. `"batch"`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Dim {
    Fixed(usize),
    Symbol(String),
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Dim::Fixed(n) => write!(f, "{n}"),
            Dim::Symbol(s) => f.write_str(s),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TensorSpec {
    pub name: String,
    pub shape: Vec<Dim>,
    #[serde(default = "float32")]
    pub dtype: String,
    /// Free text some exporters add (units, layout).
    #[serde(default, skip_serializing_if = "Option::is_none", alias = "description")]
    pub doc: Option<String>,
}

fn float32() -> String {
    "float32".to_owned()
}

impl TensorSpec {
    pub fn is_float32(&self) -> bool {
        matches!(self.dtype.as_str(), "float32" | "f32" | "float" | "torch.float32")
    }

    /// The shape when every axis is fixed.
    pub fn fixed_shape(&self) -> Option<Vec<usize>> {
        self.shape
            .iter()
            .map(|d| match d {
                Dim::Fixed(n) => Some(*n),
                Dim::Symbol(_) => None,
            })
            .collect()
    }

    /// Whether a concrete shape fits this spec (named axes take any length).
    pub fn accepts(&self, shape: &[usize]) -> bool {
        shape.len() == self.shape.len()
            && self.shape.iter().zip(shape).all(|(d, &n)| match d {
                Dim::Fixed(m) => *m == n,
                Dim::Symbol(_) => true,
            })
    }

    pub fn shape_text(&self) -> String {
        let dims: Vec<String> = self.shape.iter().map(Dim::to_string).collect();
        format!("[{}]", dims.join(", "))
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelCard {
    pub name: String,
    /// The ONNX file name next to the card; `<name>.onnx` when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// Hex sha256 of the ONNX file; checked at load when present.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sha256: Option<String>,
    pub inputs: Vec<TensorSpec>,
    pub outputs: Vec<TensorSpec>,
    #[serde(default, alias = "normalization", skip_serializing_if = "Option::is_none")]
    pub normalisation: Option<Value>,
    #[serde(
        default,
        alias = "licenses",
        alias = "license",
        alias = "licence",
        skip_serializing_if = "Option::is_none"
    )]
    pub licences: Option<Value>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub config: Option<Value>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metrics: Option<Value>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commit: Option<Value>,
    #[serde(flatten)]
    pub extra: BTreeMap<String, Value>,
}

impl ModelCard {
    /// Parses a card; `file` only labels errors.
    pub fn from_json(text: &str, file: &str) -> Result<ModelCard, NnError> {
        serde_json::from_str(text).map_err(|e| NnError::Card { file: file.to_owned(), message: e.to_string() })
    }

    /// The ONNX file this card describes, for messages and for `Model::from_dir`.
    pub fn onnx_file(&self) -> String {
        self.file.clone().unwrap_or_else(|| format!("{}.onnx", self.name))
    }

    /// The sha256 the card claims, wherever the exporter put it (top level or `onnx_sha256`).
    pub fn expected_sha256(&self) -> Option<String> {
        let nested = || {
            ["onnx_sha256", "file_sha256"]
                .iter()
                .find_map(|k| self.extra.get(*k).and_then(Value::as_str).map(str::to_owned))
        };
        self.sha256.clone().or_else(nested).map(|s| s.trim().to_ascii_lowercase())
    }

    /// Refuses bytes whose sha256 differs from the card's; passes when the card has none.
    pub fn check_sha256(&self, onnx: &[u8]) -> Result<(), NnError> {
        let Some(expected) = self.expected_sha256() else { return Ok(()) };
        let found = sha256_hex(onnx);
        if found == expected { Ok(()) } else { Err(NnError::Sha256 { file: self.onnx_file(), expected, found }) }
    }

    pub fn input(&self, name: &str) -> Option<&TensorSpec> {
        self.inputs.iter().find(|t| t.name == name)
    }
}

pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}
