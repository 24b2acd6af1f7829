//! The tensors an ONNX graph declares, as a backend reads them, and the check against the model card.

use super::NnError;
use super::card::{Dim, ModelCard, TensorSpec};

/// One graph input or output. `shape` is `None` when the rank is unknown, an axis `None` when free.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct GraphTensor {
    pub name: String,
    pub shape: Option<Vec<Option<usize>>>,
    /// The element type's name when it is not float32; `None` for float32 or unknown.
    pub other_dtype: Option<String>,
}

#[derive(Debug, Clone, Default)]
pub(crate) struct Signature {
    pub inputs: Vec<GraphTensor>,
    pub outputs: Vec<GraphTensor>,
}

/// Refuses a card that names other tensors, other shapes or other types than the graph.
pub(crate) fn check(card: &ModelCard, sig: &Signature) -> Result<(), NnError> {
    let file = card.onnx_file();
    for (kind, specs, found) in [("input", &card.inputs, &sig.inputs), ("output", &card.outputs, &sig.outputs)] {
        check_names(&file, kind, specs, found)?;
        for spec in specs {
            let Some(graph) = found.iter().find(|g| g.name == spec.name) else { continue };
            check_tensor(&file, kind, spec, graph)?;
        }
    }
    Ok(())
}

fn check_names(file: &str, kind: &'static str, specs: &[TensorSpec], found: &[GraphTensor]) -> Result<(), NnError> {
    let mut expected: Vec<&str> = specs.iter().map(|s| s.name.as_str()).collect();
    let mut have: Vec<&str> = found.iter().map(|g| g.name.as_str()).collect();
    expected.sort_unstable();
    have.sort_unstable();
    if expected == have {
        return Ok(());
    }
    // Keep the declared order in the message: it is what a reader compares with the export script.
    let list = |v: Vec<&str>| v.join(", ");
    Err(NnError::TensorNames {
        file: file.to_owned(),
        kind,
        expected: list(specs.iter().map(|s| s.name.as_str()).collect()),
        found: list(found.iter().map(|g| g.name.as_str()).collect()),
    })
}

fn check_tensor(file: &str, kind: &'static str, spec: &TensorSpec, graph: &GraphTensor) -> Result<(), NnError> {
    if !spec.is_float32() || graph.other_dtype.is_some() {
        return Err(NnError::TensorType {
            file: file.to_owned(),
            kind,
            tensor: spec.name.clone(),
            expected: spec.dtype.clone(),
            found: graph.other_dtype.clone().unwrap_or_else(|| "float32".to_owned()),
        });
    }
    let Some(shape) = &graph.shape else { return Ok(()) };
    let fits = shape.len() == spec.shape.len()
        && spec.shape.iter().zip(shape).all(|(d, g)| match (d, g) {
            (Dim::Fixed(n), Some(m)) => n == m,
            // A free graph axis takes the card's length (the run is then given that length).
            (_, None) => true,
            // The card promises a free axis the file does not have.
            (Dim::Symbol(_), Some(_)) => false,
        });
    if fits {
        return Ok(());
    }
    Err(NnError::TensorShape {
        file: file.to_owned(),
        kind,
        tensor: spec.name.clone(),
        expected: spec.shape_text(),
        found: graph_shape_text(shape),
    })
}

fn graph_shape_text(shape: &[Option<usize>]) -> String {
    let dims: Vec<String> = shape.iter().map(|d| d.map_or_else(|| "?".to_owned(), |n| n.to_string())).collect();
    format!("[{}]", dims.join(", "))
}
