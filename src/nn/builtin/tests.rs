//! The loader on graphs built here: folding, fusing, and the errors a wrong file gets.

use prost::Message;

use super::proto::{
    Dimension, GraphProto, ModelProto, NodeProto, OperatorSetIdProto, TensorProto, TensorShapeProto, TypeProto,
    TypeProtoTensor, ValueInfoProto, dtype,
};
use super::{BuiltinModel, Op};
use crate::nn::Tensor;

fn value_info(name: &str, dims: &[i64]) -> ValueInfoProto {
    let dim = dims.iter().map(|&d| Dimension { dim_value: d, dim_param: String::new() }).collect();
    let tensor_type = TypeProtoTensor { elem_type: dtype::FLOAT, shape: Some(TensorShapeProto { dim }) };
    ValueInfoProto { name: name.into(), r#type: Some(TypeProto { tensor_type: Some(tensor_type) }) }
}

fn node(op: &str, inputs: &[&str], output: &str) -> NodeProto {
    NodeProto {
        input: inputs.iter().map(|s| (*s).into()).collect(),
        output: vec![output.into()],
        name: output.into(),
        op_type: op.into(),
        ..Default::default()
    }
}

fn tensor(name: &str, dims: &[i64], data_type: i32, raw: Vec<u8>) -> TensorProto {
    TensorProto { name: name.into(), dims: dims.to_vec(), data_type, raw_data: raw, ..Default::default() }
}

/// y = relu(x w + b) with w stored as int8 times a scale, the way `compress.py` writes weights.
fn linear_model(nodes: Vec<NodeProto>) -> Vec<u8> {
    let w_i8: Vec<u8> = [1i8, -2, 3, 4, -5, 6].iter().map(|&v| v as u8).collect();
    let initializer = vec![
        tensor("w_i8", &[2, 3], dtype::INT8, w_i8),
        tensor("scale", &[], dtype::FLOAT, 0.5f32.to_le_bytes().to_vec()),
        tensor("b", &[3], dtype::FLOAT, [1f32, -10., 0.].iter().flat_map(|v| v.to_le_bytes()).collect()),
    ];
    let graph = GraphProto {
        node: nodes,
        initializer,
        input: vec![value_info("x", &[1, 2])],
        output: vec![value_info("y", &[1, 3])],
    };
    let opset = vec![OperatorSetIdProto { domain: String::new(), version: 17 }];
    ModelProto { graph: Some(graph), opset_import: opset }.encode_to_vec()
}

fn linear_nodes() -> Vec<NodeProto> {
    let mut cast = node("Cast", &["w_i8"], "w_f");
    cast.attribute.push(super::proto::AttributeProto { name: "to".into(), i: 1, ..Default::default() });
    vec![
        cast,
        node("Mul", &["w_f", "scale"], "w"),
        node("MatMul", &["x", "w"], "xw"),
        node("Add", &["b", "xw"], "sum"),
        node("Relu", &["sum"], "y"),
    ]
}

#[test]
fn dequantisation_folds_and_a_linear_layer_runs_as_one_step() {
    let (model, sig) = BuiltinModel::load(&linear_model(linear_nodes()), "linear.onnx").unwrap();
    assert_eq!(model.steps.len(), 1, "{:?}", model.steps);
    assert!(matches!(model.steps[0].op, Op::Linear { relu: true }));
    // Only the dequantised weights and the bias remain.
    assert_eq!(model.constants.len(), 2);
    assert_eq!(sig.inputs[0].shape, Some(vec![Some(1), Some(2)]));
    let x = Tensor::new(vec![1, 2], vec![2.0, 1.0]).unwrap();
    let y = model.run(&[&x], "linear.onnx").unwrap();
    // w = 0.5 [[1, -2, 3], [4, -5, 6]]: x w = [3, -4.5, 6], plus b = [4, -14.5, 6], relu.
    assert_eq!(y[0], Tensor::new(vec![1, 3], vec![4.0, 0.0, 6.0]).unwrap());
}

#[test]
fn a_product_read_twice_is_not_fused() {
    let mut nodes = linear_nodes();
    nodes.pop();
    nodes.push(node("Add", &["sum", "xw"], "y"));
    let (model, _) = BuiltinModel::load(&linear_model(nodes), "linear.onnx").unwrap();
    assert!(model.steps.iter().any(|s| matches!(s.op, Op::MatMul)), "{:?}", model.steps);
    let x = Tensor::new(vec![1, 2], vec![2.0, 1.0]).unwrap();
    let y = model.run(&[&x], "linear.onnx").unwrap();
    assert_eq!(y[0].data, vec![7.0, -19.0, 12.0]);
}

/// The export refuses any operator outside `ALLOWED_OPS`; each of those must load here.
#[test]
fn every_operator_the_export_allows_is_supported() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/training/scenewalk_training/export.py");
    let text = std::fs::read_to_string(path).unwrap();
    let start = text.find("ALLOWED_OPS = {").expect("export.py defines ALLOWED_OPS");
    let set = &text[start..start + text[start..].find('}').unwrap()];
    let ops: Vec<&str> = set.split('"').skip(1).step_by(2).collect();
    assert!(ops.len() >= 20 && ops.contains(&"MatMul"), "{ops:?}");
    for op in ops {
        let mut n = node(op, &[], "y");
        // The attributes without a default.
        let attr = |name: &str, i: i64| super::proto::AttributeProto { name: name.into(), i, ..Default::default() };
        n.attribute = match op {
            "Concat" => vec![attr("axis", 0)],
            "Cast" => vec![attr("to", 1)],
            "Constant" => vec![attr("value_int", 3)],
            _ => vec![],
        };
        if let Err(e) = Op::parse(&n) {
            panic!("{op}: {e}");
        }
    }
}

#[test]
fn unsupported_and_broken_graphs_name_what_is_wrong() {
    let err = |nodes: Vec<NodeProto>| BuiltinModel::load(&linear_model(nodes), "bad.onnx").err().unwrap().to_string();
    let mut nodes = linear_nodes();
    nodes[4] = node("Elu", &["sum"], "y");
    let e = err(nodes);
    assert!(e.contains("bad.onnx") && e.contains("operator Elu is not supported"), "{e}");
    let mut nodes = linear_nodes();
    nodes.swap(2, 3);
    assert!(err(nodes).contains("node sum (Add) reads `xw`, which nothing before it makes"));
    let mut nodes = linear_nodes();
    nodes.pop();
    assert!(err(nodes).contains("graph output `y` is made by no node"));
    let e = BuiltinModel::load(b"\x08\x96\x01 not a protobuf", "junk.onnx").err().unwrap().to_string();
    assert!(e.contains("junk.onnx") && e.contains("not an ONNX protobuf"), "{e}");
}
