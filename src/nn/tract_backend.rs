//! tract: pure Rust, runs natively and in wasm32; the fallback when ONNX Runtime is missing.

use std::io::Cursor;
use std::sync::Arc;

use tract_onnx::prelude::*;
use tract_onnx::tract_hir::infer::Factoid;

use super::card::{Dim, ModelCard};
use super::signature::{GraphTensor, Signature};
use super::{NnError, Tensor};

const NAME: &str = "tract";

pub(crate) struct TractModel {
    plan: Arc<TypedRunnableModel>,
    inputs: Vec<String>,
    outputs: Vec<String>,
}

impl TractModel {
    /// Parses and optimises the graph. Free input axes get the card's fixed lengths first, because
    /// tract cannot analyse some graphs (Reshape after a free axis) otherwise.
    pub(crate) fn load(onnx: &[u8], card: &ModelCard) -> Result<(TractModel, Signature), NnError> {
        let file = card.onnx_file();
        let fail = |e: TractError| NnError::Onnx { file: file.clone(), backend: NAME, message: format!("{e:#}") };
        let onnx_reader = tract_onnx::onnx();
        let proto = onnx_reader.proto_model_for_read(&mut Cursor::new(onnx)).map_err(fail)?;
        check_outputs_exist(&proto).map_err(|message| NnError::Onnx { file: file.clone(), backend: NAME, message })?;
        let mut model = onnx_reader.model_for_proto_model(&proto).map_err(fail)?;

        let mut sig = Signature::default();
        let outlets = model.input_outlets().map_err(fail)?.to_vec();
        for (ix, outlet) in outlets.iter().enumerate() {
            let name = model.node(outlet.node).name.clone();
            let fact = model.input_fact(ix).map_err(fail)?;
            let graph = GraphTensor {
                name,
                shape: inference_shape(fact),
                other_dtype: other_dtype(fact.datum_type.concretize()),
            };
            if let Some(pinned) = pinned_shape(card, &graph) {
                model.set_input_fact(ix, InferenceFact::dt_shape(f32::datum_type(), pinned)).map_err(fail)?;
            }
            sig.inputs.push(graph);
        }
        let output_names: Vec<String> = model
            .output_outlets()
            .map_err(fail)?
            .iter()
            .map(|o| model.outlet_label(*o).map_or_else(|| model.node(o.node).name.clone(), str::to_owned))
            .collect();

        // Output shapes come from tract's own analysis: the exporter's declared ones may be missing.
        let typed = model.into_optimized().map_err(fail)?;
        for (ix, name) in output_names.iter().enumerate() {
            let fact = typed.output_fact(ix).map_err(fail)?;
            let shape = fact.shape.iter().map(|d| d.as_i64().and_then(|n| usize::try_from(n).ok())).collect();
            sig.outputs.push(GraphTensor {
                name: name.clone(),
                shape: Some(shape),
                other_dtype: other_dtype(Some(fact.datum_type)),
            });
        }
        let plan = typed.into_runnable().map_err(fail)?;
        let inputs = sig.inputs.iter().map(|g| g.name.clone()).collect();
        Ok((TractModel { plan, inputs, outputs: output_names }, sig))
    }

    pub(crate) fn input_names(&self) -> &[String] {
        &self.inputs
    }

    pub(crate) fn output_names(&self) -> &[String] {
        &self.outputs
    }

    /// Runs with the inputs in graph order; returns the outputs in graph order.
    pub(crate) fn run(&self, inputs: &[&Tensor], file: &str) -> Result<Vec<Tensor>, NnError> {
        let fail = |e: TractError| NnError::Run { file: file.to_owned(), backend: NAME, message: format!("{e:#}") };
        let values = inputs
            .iter()
            .map(|t| tract_onnx::prelude::Tensor::from_shape(&t.shape, &t.data).map(IntoTValue::into_tvalue))
            .collect::<TractResult<TVec<TValue>>>()
            .map_err(fail)?;
        let outputs = self.plan.run(values).map_err(fail)?;
        outputs
            .iter()
            .map(|v| {
                let data = v.try_as_plain_ram()?.as_slice::<f32>()?.to_vec();
                Ok(Tensor { shape: v.shape().to_vec(), data })
            })
            .collect::<TractResult<Vec<Tensor>>>()
            .map_err(fail)
    }
}

fn inference_shape(fact: &InferenceFact) -> Option<Vec<Option<usize>>> {
    if fact.shape.is_open() {
        return None;
    }
    let dims = fact.shape.dims().map(|d| d.concretize().and_then(|d| d.as_i64()).and_then(|n| usize::try_from(n).ok()));
    Some(dims.collect())
}

fn other_dtype(dt: Option<DatumType>) -> Option<String> {
    dt.filter(|dt| *dt != f32::datum_type()).map(|dt| format!("{dt:?}"))
}

/// The card's fixed shape for a graph input with free axes, when the two agree on everything else.
fn pinned_shape(card: &ModelCard, graph: &GraphTensor) -> Option<Vec<usize>> {
    let spec = card.input(&graph.name)?;
    let fixed = spec.fixed_shape()?;
    let free_axes = match &graph.shape {
        None => true,
        Some(dims) => dims.len() == fixed.len() && dims.iter().any(Option::is_none),
    };
    let agrees = graph.shape.as_ref().is_none_or(|dims| {
        dims.iter().zip(&spec.shape).all(|(g, d)| g.is_none() || matches!(d, Dim::Fixed(n) if Some(*n) == *g))
    });
    (free_axes && agrees).then_some(fixed)
}

/// Every graph output is made by something: tract indexes the producers by name without checking.
fn check_outputs_exist(proto: &tract_onnx::pb::ModelProto) -> Result<(), String> {
    let Some(graph) = &proto.graph else { return Err("the file has no graph".into()) };
    let made: std::collections::HashSet<&str> = graph
        .input
        .iter()
        .map(|i| i.name.as_str())
        .chain(graph.initializer.iter().map(|t| t.name.as_str()))
        .chain(graph.node.iter().flat_map(|n| n.output.iter().map(String::as_str)))
        .collect();
    match graph.output.iter().find(|o| !made.contains(o.name.as_str())) {
        Some(o) => Err(format!("graph output `{}` is made by no node", o.name)),
        None => Ok(()),
    }
}
