//! Golden vectors (`<name>.golden.json`): inputs and the PyTorch outputs written at export, replayed
//! by the tests and benchmarks.
//!
//! Accepted layouts: `{"inputs": [{"name", "shape", "data"}], "outputs": [...]}` (what
//! `training/scenewalk_training/export.py` writes; other keys such as `tolerance` are ignored), the
//! same with `{name: T}` maps instead of lists, a list of such cases, or `{"cases": [...]}`; each `T`
//! is `{"shape": [..], "data": [flat or nested]}` or a nested list.

use serde_json::Value;

use super::{NnError, Tensor};

#[derive(Debug, Clone, PartialEq)]
pub struct GoldenCase {
    pub inputs: Vec<(String, Tensor)>,
    pub outputs: Vec<(String, Tensor)>,
}

impl GoldenCase {
    /// The inputs in the shape `Model::run` takes.
    pub fn run_inputs(&self) -> Vec<(&str, Tensor)> {
        self.inputs.iter().map(|(n, t)| (n.as_str(), t.clone())).collect()
    }
}

/// Parses a golden file; `file` only labels errors.
pub fn parse_golden(text: &str, file: &str) -> Result<Vec<GoldenCase>, NnError> {
    let err = |message: String| NnError::Golden { file: file.to_owned(), message };
    let root: Value = serde_json::from_str(text).map_err(|e| err(e.to_string()))?;
    let cases = match &root {
        Value::Array(cases) => cases.iter().collect(),
        Value::Object(o) => match o.get("cases") {
            Some(Value::Array(cases)) => cases.iter().collect(),
            _ => vec![&root],
        },
        _ => return Err(err("expected an object or a list of cases".to_owned())),
    };
    cases.into_iter().map(|c| case(c).map_err(err)).collect()
}

fn case(v: &Value) -> Result<GoldenCase, String> {
    Ok(GoldenCase { inputs: tensors(v, "inputs")?, outputs: tensors(v, "outputs")? })
}

fn tensors(case: &Value, key: &str) -> Result<Vec<(String, Tensor)>, String> {
    let named =
        |name: &str, v: &Value| tensor(v).map(|t| (name.to_owned(), t)).map_err(|e| format!("{key}.{name}: {e}"));
    match case.get(key) {
        Some(Value::Object(map)) => map.iter().map(|(name, v)| named(name, v)).collect(),
        Some(Value::Array(items)) => items
            .iter()
            .enumerate()
            .map(|(i, v)| match v.get("name").and_then(Value::as_str) {
                Some(name) => named(name, v),
                None => Err(format!("{key}[{i}] has no `name`")),
            })
            .collect(),
        _ => Err(format!("no `{key}` list or object")),
    }
}

fn tensor(v: &Value) -> Result<Tensor, String> {
    let (declared, data) = match v {
        Value::Object(o) => {
            let data = o.get("data").ok_or("no `data`")?;
            let shape = match o.get("shape") {
                Some(s) => Some(serde_json::from_value::<Vec<usize>>(s.clone()).map_err(|e| format!("shape: {e}"))?),
                None => None,
            };
            (shape, data)
        }
        other => (None, other),
    };
    let mut flat = Vec::new();
    let nested = nested_shape(data)?;
    flatten(data, &mut flat)?;
    let shape = declared.unwrap_or(nested);
    Tensor::new(shape, flat).map_err(|e| e.to_string())
}

/// The shape of a (rectangular) nested list; a number is a scalar.
fn nested_shape(v: &Value) -> Result<Vec<usize>, String> {
    match v {
        Value::Array(items) => {
            let mut shape = vec![items.len()];
            if let Some(first) = items.first() {
                shape.extend(nested_shape(first)?);
            }
            Ok(shape)
        }
        Value::Number(_) | Value::Null => Ok(Vec::new()),
        other => Err(format!("expected numbers, found {other}")),
    }
}

fn flatten(v: &Value, out: &mut Vec<f32>) -> Result<(), String> {
    match v {
        Value::Array(items) => items.iter().try_for_each(|i| flatten(i, out)),
        Value::Number(n) => {
            out.push(n.as_f64().ok_or("number out of range")? as f32);
            Ok(())
        }
        // json.dumps writes NaN as a bare token serde rejects; some writers use null for it instead.
        Value::Null => {
            out.push(f32::NAN);
            Ok(())
        }
        other => Err(format!("expected numbers, found {other}")),
    }
}
