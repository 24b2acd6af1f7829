//! The built-in ONNX interpreter: the two dozen operators our exported graphs use (`op.rs`), run in
//! the graph's order on f32 and i64 tensors. Every node whose inputs are all constants (the int8 and
//! float16 weights' dequantisation, shape arithmetic) is computed once at load, and each linear layer
//! becomes one step (`fuse.rs`).
//!
//! Why not tract everywhere: tract was 10 of the web build's 19.6 MB of wasm (issue 12's goal is 15)
//! for graphs that need none of its generality, and the matrix products here are matrixmultiply's
//! kernels, as fast in wasm32 (simd128) and natively.

mod elementwise;
mod fuse;
mod layout;
mod linalg;
mod op;
mod proto;
mod value;

use std::collections::HashMap;

use prost::Message;

use op::Op;
use proto::{ValueInfoProto, dtype};
use value::Value;

use super::signature::{GraphTensor, Signature};
use super::{NnError, Tensor};

pub(crate) const NAME: &str = "the built-in interpreter";

/// Where a node reads a value: a constant (an initializer or a folded node), or a slot of the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Source {
    Constant(usize),
    Slot(usize),
}

#[derive(Debug)]
struct Step {
    op: Op,
    name: String,
    inputs: Vec<Option<Source>>,
    output: usize,
}

pub(crate) struct BuiltinModel {
    constants: Vec<Value>,
    steps: Vec<Step>,
    /// Slot count: the graph inputs first, then one per step.
    slots: usize,
    inputs: Vec<String>,
    outputs: Vec<String>,
    output_sources: Vec<Source>,
}

impl BuiltinModel {
    pub(crate) fn load(onnx: &[u8], file: &str) -> Result<(BuiltinModel, Signature), NnError> {
        let fail = |message: String| NnError::Onnx { file: file.to_owned(), backend: NAME, message };
        let model = proto::ModelProto::decode(onnx).map_err(|e| fail(format!("not an ONNX protobuf: {e}")))?;
        if let Some(old) =
            model.opset_import.iter().find(|o| (o.domain.is_empty() || o.domain == "ai.onnx") && o.version < 13)
        {
            return Err(fail(format!("opset {} (the interpreter reads opset 13 and newer)", old.version)));
        }
        let graph = model.graph.ok_or_else(|| fail("the file has no graph".into()))?;

        let mut names: HashMap<String, Source> = HashMap::new();
        let mut constants = Vec::new();
        for t in &graph.initializer {
            constants.push(Value::from_proto(t).map_err(&fail)?);
            names.insert(t.name.clone(), Source::Constant(constants.len() - 1));
        }
        // Old exporters list the initializers among the inputs too; those are not fed.
        let graph_inputs: Vec<&ValueInfoProto> = graph.input.iter().filter(|i| !names.contains_key(&i.name)).collect();
        for (slot, i) in graph_inputs.iter().enumerate() {
            names.insert(i.name.clone(), Source::Slot(slot));
        }

        let mut steps = Vec::new();
        let mut slots = graph_inputs.len();
        for node in &graph.node {
            let label =
                if node.name.is_empty() { node.op_type.clone() } else { format!("{} ({})", node.name, node.op_type) };
            let op = Op::parse(node).map_err(|m| fail(format!("node {label}: {m}")))?;
            let inputs = node
                .input
                .iter()
                .map(|n| match n.as_str() {
                    "" => Ok(None),
                    n => names
                        .get(n)
                        .copied()
                        .map(Some)
                        .ok_or_else(|| fail(format!("node {label} reads `{n}`, which nothing before it makes"))),
                })
                .collect::<Result<Vec<_>, _>>()?;
            let [out, rest @ ..] = &node.output[..] else { return Err(fail(format!("node {label} has no output"))) };
            if let Some(extra) = rest.iter().find(|o| !o.is_empty() && is_used(&graph, o)) {
                return Err(fail(format!(
                    "node {label}: its output `{extra}` is used, and only the first is computed"
                )));
            }
            if inputs.iter().flatten().all(|s| matches!(s, Source::Constant(_))) {
                let args: Vec<Option<&Value>> = inputs.iter().map(|s| s.map(|s| constant(&constants, s))).collect();
                let v = op.eval(&args).map_err(|m| fail(format!("node {label}: {m}")))?;
                constants.push(v);
                names.insert(out.clone(), Source::Constant(constants.len() - 1));
            } else {
                steps.push(Step { op, name: label, inputs, output: slots });
                names.insert(out.clone(), Source::Slot(slots));
                slots += 1;
            }
        }

        let mut sig = Signature::default();
        for i in &graph_inputs {
            sig.inputs.push(graph_tensor(i));
        }
        let mut output_sources = Vec::new();
        for o in &graph.output {
            let source = names
                .get(&o.name)
                .copied()
                .ok_or_else(|| fail(format!("graph output `{}` is made by no node", o.name)))?;
            output_sources.push(source);
            sig.outputs.push(graph_tensor(o));
        }
        let mut steps = fuse::linear(steps, &constants, &output_sources);
        let constants = drop_unused(constants, &mut steps, &mut output_sources);
        let model = BuiltinModel {
            constants,
            steps,
            slots,
            inputs: sig.inputs.iter().map(|g| g.name.clone()).collect(),
            outputs: sig.outputs.iter().map(|g| g.name.clone()).collect(),
            output_sources,
        };
        Ok((model, sig))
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
        let mut slots: Vec<Option<Value>> = vec![None; self.slots];
        for (slot, t) in inputs.iter().enumerate() {
            slots[slot] = Some(Value::f32(t.shape.clone(), t.data.clone()));
        }
        for step in &self.steps {
            let args: Vec<Option<&Value>> = step.inputs.iter().map(|s| s.map(|s| self.read(&slots, s))).collect();
            let v = step.op.eval(&args).map_err(|m| fail(format!("node {}: {m}", step.name)))?;
            slots[step.output] = Some(v);
        }
        self.output_sources
            .iter()
            .zip(&self.outputs)
            .map(|(&s, name)| {
                let v = self.read(&slots, s);
                let data = v.as_f32().map_err(|m| fail(format!("output `{name}`: {m}")))?.to_vec();
                Ok(Tensor { shape: v.shape.clone(), data })
            })
            .collect()
    }

    fn read<'a>(&'a self, slots: &'a [Option<Value>], s: Source) -> &'a Value {
        match s {
            Source::Constant(c) => &self.constants[c],
            Source::Slot(i) => slots[i].as_ref().expect("the graph order fills every slot before it is read"),
        }
    }
}

fn constant(constants: &[Value], s: Source) -> &Value {
    match s {
        Source::Constant(c) => &constants[c],
        Source::Slot(_) => unreachable!("only called on constant sources"),
    }
}

fn is_used(graph: &proto::GraphProto, name: &str) -> bool {
    graph.node.iter().any(|n| n.input.iter().any(|i| i == name)) || graph.output.iter().any(|o| o.name == name)
}

/// Keeps the constants the steps and outputs read (the int8 weights are gone once dequantised).
fn drop_unused(constants: Vec<Value>, steps: &mut [Step], outputs: &mut [Source]) -> Vec<Value> {
    let sources = steps.iter_mut().flat_map(|s| s.inputs.iter_mut().flatten()).chain(outputs.iter_mut());
    let mut renumber: HashMap<usize, usize> = HashMap::new();
    let mut kept_order = Vec::new();
    for s in sources {
        if let Source::Constant(c) = s {
            let next = renumber.len();
            let new = *renumber.entry(*c).or_insert_with(|| {
                kept_order.push(*c);
                next
            });
            *c = new;
        }
    }
    let mut constants: Vec<Option<Value>> = constants.into_iter().map(Some).collect();
    kept_order.into_iter().map(|c| constants[c].take().expect("each kept once")).collect()
}

fn graph_tensor(v: &ValueInfoProto) -> GraphTensor {
    let tensor = v.r#type.as_ref().and_then(|t| t.tensor_type.as_ref());
    let shape = tensor
        .and_then(|t| t.shape.as_ref())
        .map(|s| s.dim.iter().map(|d| usize::try_from(d.dim_value).ok().filter(|&n| n > 0)).collect());
    let other_dtype = tensor.map(|t| t.elem_type).filter(|&t| t != dtype::FLOAT && t != 0).map(dtype::name);
    GraphTensor { name: v.name.clone(), shape, other_dtype }
}

#[cfg(test)]
mod tests;
