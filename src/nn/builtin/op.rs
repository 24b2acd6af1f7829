//! The ONNX operators the interpreter runs (opset 13-17 semantics), their attributes read once at load,
//! and the dispatch to the kernels. Anything else is refused at load by name.

use super::elementwise::{self, Binary, Unary};
use super::proto::{AttributeProto, NodeProto, dtype};
use super::value::{Data, Value};
use super::{layout, linalg};

#[derive(Debug, Clone)]
pub(crate) enum Op {
    Binary(Binary),
    Unary(Unary),
    Identity,
    Cast {
        to_float: bool,
    },
    Constant(Value),
    MatMul,
    /// MatMul by 2-D weights plus a bias over the last axis, then Relu when `relu` (made by `fuse.rs`).
    Linear {
        relu: bool,
    },
    Gemm {
        alpha: f32,
        beta: f32,
        trans_a: bool,
        trans_b: bool,
    },
    Softmax {
        axis: i64,
    },
    LayerNorm {
        axis: i64,
        epsilon: f32,
    },
    ReduceMax {
        axes: Option<Vec<i64>>,
        keepdims: bool,
    },
    Concat {
        axis: i64,
    },
    Reshape {
        allow_zero: bool,
    },
    Transpose {
        perm: Option<Vec<i64>>,
    },
    Flatten {
        axis: i64,
    },
    Unsqueeze,
    Squeeze,
    Slice,
    Gather {
        axis: i64,
    },
    Shape {
        start: i64,
        end: Option<i64>,
    },
}

impl Op {
    /// Reads a node's operator and attributes.
    pub fn parse(node: &NodeProto) -> Result<Op, String> {
        if !node.domain.is_empty() && node.domain != "ai.onnx" {
            return Err(format!("operator domain `{}` is not supported", node.domain));
        }
        let attr = |name: &str| node.attribute.iter().find(|a| a.name == name);
        let int = |name: &str, default: i64| attr(name).map_or(default, |a| a.i);
        let float = |name: &str, default: f32| attr(name).map_or(default, |a| a.f);
        let ints = |name: &str| attr(name).map(|a| a.ints.clone());
        Ok(match node.op_type.as_str() {
            "Add" => Op::Binary(Binary::Add),
            "Sub" => Op::Binary(Binary::Sub),
            "Mul" => Op::Binary(Binary::Mul),
            "Div" => Op::Binary(Binary::Div),
            "Mod" => Op::Binary(if int("fmod", 0) == 1 { Binary::Fmod } else { Binary::Mod }),
            "Relu" => Op::Unary(Unary::Relu),
            "Sigmoid" => Op::Unary(Unary::Sigmoid),
            "Sqrt" => Op::Unary(Unary::Sqrt),
            "Sin" => Op::Unary(Unary::Sin),
            "Cos" => Op::Unary(Unary::Cos),
            "Flatten" => Op::Flatten { axis: int("axis", 1) },
            "Identity" => Op::Identity,
            "Cast" => {
                let to = int("to", 0) as i32;
                match to {
                    dtype::FLOAT => Op::Cast { to_float: true },
                    dtype::INT64 => Op::Cast { to_float: false },
                    other => return Err(format!("Cast to {} is not supported", dtype::name(other))),
                }
            }
            "Constant" => Op::Constant(constant(&node.attribute)?),
            "MatMul" => Op::MatMul,
            "Gemm" => Op::Gemm {
                alpha: float("alpha", 1.0),
                beta: float("beta", 1.0),
                trans_a: int("transA", 0) != 0,
                trans_b: int("transB", 0) != 0,
            },
            "Softmax" => Op::Softmax { axis: int("axis", -1) },
            "LayerNormalization" => {
                if int("stash_type", 1) != 1 {
                    return Err("LayerNormalization with a stash_type other than float32".into());
                }
                Op::LayerNorm { axis: int("axis", -1), epsilon: float("epsilon", 1e-5) }
            }
            "ReduceMax" => Op::ReduceMax { axes: ints("axes"), keepdims: int("keepdims", 1) != 0 },
            "Concat" => Op::Concat { axis: attr("axis").ok_or("Concat without an axis")?.i },
            "Reshape" => Op::Reshape { allow_zero: int("allowzero", 0) != 0 },
            "Transpose" => Op::Transpose { perm: ints("perm") },
            "Unsqueeze" => Op::Unsqueeze,
            "Squeeze" => Op::Squeeze,
            "Slice" => Op::Slice,
            "Gather" => Op::Gather { axis: int("axis", 0) },
            "Shape" => Op::Shape { start: int("start", 0), end: attr("end").map(|a| a.i) },
            other => return Err(format!("operator {other} is not supported by the built-in interpreter")),
        })
    }

    /// Runs the operator; `inputs` holds `None` for an input the node leaves out (an empty name).
    pub fn eval(&self, inputs: &[Option<&Value>]) -> Result<Value, String> {
        let need = |i: usize| inputs.get(i).copied().flatten().ok_or_else(|| format!("input {i} is missing"));
        let opt = |i: usize| inputs.get(i).copied().flatten();
        match self {
            Op::Binary(b) => elementwise::binary(*b, need(0)?, need(1)?),
            Op::Unary(u) => elementwise::unary(*u, need(0)?),
            Op::Identity => Ok(need(0)?.clone()),
            Op::Cast { to_float } => Ok(cast(need(0)?, *to_float)),
            Op::Constant(v) => Ok(v.clone()),
            Op::MatMul => linalg::matmul(need(0)?, need(1)?),
            Op::Linear { relu } => linalg::linear(need(0)?, need(1)?, need(2)?, *relu),
            Op::Gemm { alpha, beta, trans_a, trans_b } => {
                linalg::gemm(need(0)?, need(1)?, opt(2), *alpha, *beta, *trans_a, *trans_b)
            }
            Op::Softmax { axis } => linalg::softmax(need(0)?, *axis),
            Op::LayerNorm { axis, epsilon } => linalg::layer_norm(need(0)?, need(1)?, opt(2), *axis, *epsilon),
            Op::ReduceMax { axes, keepdims } => {
                // Opset 18 moved the axes from the attribute to the second input.
                let axes = match opt(1) {
                    Some(v) => Some(v.as_i64()?.to_vec()),
                    None => axes.clone(),
                };
                linalg::reduce_max(need(0)?, axes.as_deref(), *keepdims)
            }
            Op::Concat { axis } => {
                let parts: Vec<&Value> = inputs.iter().flatten().copied().collect();
                layout::concat(&parts, *axis)
            }
            Op::Reshape { allow_zero } => layout::reshape(need(0)?, need(1)?.as_i64()?, *allow_zero),
            Op::Transpose { perm } => layout::transpose(need(0)?, perm.as_deref()),
            Op::Flatten { axis } => layout::flatten(need(0)?, *axis),
            Op::Unsqueeze => layout::unsqueeze(need(0)?, need(1)?.as_i64()?),
            Op::Squeeze => layout::squeeze(need(0)?, opt(1).map(Value::as_i64).transpose()?),
            Op::Slice => layout::slice(
                need(0)?,
                need(1)?.as_i64()?,
                need(2)?.as_i64()?,
                opt(3).map(Value::as_i64).transpose()?,
                opt(4).map(Value::as_i64).transpose()?,
            ),
            Op::Gather { axis } => layout::gather(need(0)?, need(1)?.as_i64()?, &need(1)?.shape, *axis),
            Op::Shape { start, end } => Ok(layout::shape_of(need(0)?, *start, *end)),
        }
    }
}

fn cast(v: &Value, to_float: bool) -> Value {
    let data = match (&v.data, to_float) {
        (Data::F32(x), true) => Data::F32(x.clone()),
        (Data::I64(x), true) => Data::F32(x.iter().map(|&i| i as f32).collect()),
        // Towards zero, as ONNX Runtime does (the spec leaves out-of-range values undefined).
        (Data::F32(x), false) => Data::I64(x.iter().map(|&f| f as i64).collect()),
        (Data::I64(x), false) => Data::I64(x.clone()),
    };
    Value { shape: v.shape.clone(), data }
}

/// A `Constant` node's value, whichever of its attributes holds it.
fn constant(attrs: &[AttributeProto]) -> Result<Value, String> {
    let a = attrs.first().ok_or("Constant without a value")?;
    match a.name.as_str() {
        "value" => Value::from_proto(a.t.as_ref().ok_or("Constant `value` without a tensor")?),
        "value_float" => Ok(Value::f32(vec![], vec![a.f])),
        "value_floats" => Ok(Value::f32(vec![a.floats.len()], a.floats.clone())),
        "value_int" => Ok(Value::i64(vec![], vec![a.i])),
        "value_ints" => Ok(Value::i64(vec![a.ints.len()], a.ints.clone())),
        other => Err(format!("Constant with `{other}` is not supported")),
    }
}
