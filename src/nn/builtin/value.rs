//! The tensors flowing through the interpreter: float (f32, which also holds float16 and float64
//! values) or integer (i64, which holds every integer type and bool), row-major with their shape.

use super::proto::{TensorProto, dtype};

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Data {
    F32(Vec<f32>),
    I64(Vec<i64>),
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Value {
    pub shape: Vec<usize>,
    pub data: Data,
}

impl Value {
    pub fn f32(shape: Vec<usize>, data: Vec<f32>) -> Value {
        debug_assert_eq!(shape.iter().product::<usize>(), data.len());
        Value { shape, data: Data::F32(data) }
    }

    pub fn i64(shape: Vec<usize>, data: Vec<i64>) -> Value {
        debug_assert_eq!(shape.iter().product::<usize>(), data.len());
        Value { shape, data: Data::I64(data) }
    }

    pub fn len(&self) -> usize {
        match &self.data {
            Data::F32(v) => v.len(),
            Data::I64(v) => v.len(),
        }
    }

    pub fn type_name(&self) -> &'static str {
        match self.data {
            Data::F32(_) => "float",
            Data::I64(_) => "integer",
        }
    }

    pub fn as_f32(&self) -> Result<&[f32], String> {
        match &self.data {
            Data::F32(v) => Ok(v),
            Data::I64(_) => Err(format!("expected a float tensor, got an integer one of shape {:?}", self.shape)),
        }
    }

    pub fn as_i64(&self) -> Result<&[i64], String> {
        match &self.data {
            Data::I64(v) => Ok(v),
            Data::F32(_) => Err(format!("expected an integer tensor, got a float one of shape {:?}", self.shape)),
        }
    }

    /// The same values under another shape of the same size.
    pub fn reshaped(&self, shape: Vec<usize>) -> Value {
        Value { shape, data: self.data.clone() }
    }

    /// Reads an initializer or a `Constant`'s tensor.
    pub fn from_proto(t: &TensorProto) -> Result<Value, String> {
        if t.data_location == 1 {
            return Err(format!("tensor `{}` keeps its data in an external file", t.name));
        }
        let shape = t
            .dims
            .iter()
            .map(|&d| usize::try_from(d).map_err(|_| format!("tensor `{}` has the negative dimension {d}", t.name)))
            .collect::<Result<Vec<usize>, String>>()?;
        let n = shape.iter().try_fold(1usize, |n, &d| n.checked_mul(d));
        let n = n.ok_or_else(|| format!("tensor `{}` of shape {shape:?} is too large", t.name))?;
        let raw = &t.raw_data;
        let size = |width: usize| {
            if !raw.is_empty() && raw.len() != n * width {
                return Err(format!("tensor `{}`: {} bytes of data for shape {shape:?}", t.name, raw.len()));
            }
            Ok(!raw.is_empty())
        };
        let value = match t.data_type {
            dtype::FLOAT => Data::F32(if size(4)? {
                raw.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect()
            } else {
                t.float_data.clone()
            }),
            dtype::FLOAT16 => Data::F32(if size(2)? {
                raw.chunks_exact(2).map(|b| half::f16::from_le_bytes([b[0], b[1]]).to_f32()).collect()
            } else {
                // The bit patterns sit in int32_data, one per value; the truncation keeps the 16 bits.
                t.int32_data.iter().map(|&bits| half::f16::from_bits(bits as u16).to_f32()).collect()
            }),
            dtype::DOUBLE => Data::F32(if size(8)? {
                raw.chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")) as f32).collect()
            } else {
                t.double_data.iter().map(|&d| d as f32).collect()
            }),
            dtype::INT8 => Data::I64(if size(1)? {
                raw.iter().map(|&b| i64::from(b as i8)).collect()
            } else {
                t.int32_data.iter().map(|&v| i64::from(v)).collect()
            }),
            dtype::UINT8 | dtype::BOOL => Data::I64(if size(1)? {
                raw.iter().map(|&b| i64::from(b)).collect()
            } else {
                t.int32_data.iter().map(|&v| i64::from(v)).collect()
            }),
            dtype::INT32 => Data::I64(if size(4)? {
                raw.chunks_exact(4).map(|b| i64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]]))).collect()
            } else {
                t.int32_data.iter().map(|&v| i64::from(v)).collect()
            }),
            dtype::INT64 => Data::I64(if size(8)? {
                raw.chunks_exact(8).map(|b| i64::from_le_bytes(b.try_into().expect("8 bytes"))).collect()
            } else {
                t.int64_data.clone()
            }),
            other => {
                return Err(format!(
                    "tensor `{}` is {}, which the interpreter does not read",
                    t.name,
                    dtype::name(other)
                ));
            }
        };
        let value = Value { shape, data: value };
        if value.len() != n {
            return Err(format!("tensor `{}`: {} values for shape {:?}", t.name, value.len(), value.shape));
        }
        Ok(value)
    }
}

/// A float tensor from literals, for the kernels' tests.
#[cfg(test)]
pub(crate) fn tensor(shape: &[usize], data: &[f32]) -> Value {
    Value::f32(shape.to_vec(), data.to_vec())
}

/// Row-major strides of `shape`.
pub(crate) fn strides(shape: &[usize]) -> Vec<usize> {
    let mut s = vec![1; shape.len()];
    for i in (0..shape.len().saturating_sub(1)).rev() {
        s[i] = s[i + 1] * shape[i + 1];
    }
    s
}

/// An axis attribute (negative counts from the end) as an index below `rank`.
pub(crate) fn axis(a: i64, rank: usize) -> Result<usize, String> {
    let r = rank as i64;
    let ix = if a < 0 { a + r } else { a };
    if (0..r).contains(&ix) { Ok(ix as usize) } else { Err(format!("axis {a} is outside a rank-{rank} tensor")) }
}
