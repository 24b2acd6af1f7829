//! The operators that do the arithmetic: matrix products (ndarray's, which run matrixmultiply's
//! SIMD kernels natively and in wasm32 with simd128), softmax, layer normalisation and max reduction.

use ndarray::linalg::general_mat_mul;
use ndarray::{ArrayView2, ArrayViewMut2, ShapeBuilder};

use super::elementwise::{broadcast_shape, broadcast_strides};
use super::value::{Value, axis, strides};

/// Below this many rows a product skips matrixmultiply (see `gemm_into`).
const SMALL_M: usize = 4;

/// `c = alpha a b + c`, with `a` m x k and `b` k x n read at the given (row, column) strides.
#[allow(clippy::too_many_arguments)]
fn gemm_into(
    a: &[f32],
    a_strides: (usize, usize),
    b: &[f32],
    b_strides: (usize, usize),
    c: &mut [f32],
    (m, k, n): (usize, usize, usize),
    alpha: f32,
) {
    if m == 0 || n == 0 {
        return;
    }
    if m <= SMALL_M && b_strides == (n, 1) {
        // A few rows against row-major weights: read each weight once, with no packing (matrixmultiply
        // packs all of B on every call, which costs more than the product itself at batch 1).
        for (kk, w_row) in b.chunks_exact(n).take(k).enumerate() {
            for (i, c_row) in c.chunks_exact_mut(n).enumerate() {
                let s = alpha * a[i * a_strides.0 + kk * a_strides.1];
                for (c, &w) in c_row.iter_mut().zip(w_row) {
                    *c += s * w;
                }
            }
        }
        return;
    }
    let view = |data, strides: (usize, usize), rows, cols| {
        ArrayView2::from_shape((rows, cols).strides(strides), data).expect("the strides stay inside the data")
    };
    let a = view(a, a_strides, m, k);
    let b = view(b, b_strides, k, n);
    let mut c = ArrayViewMut2::from_shape((m, n), c).expect("c is m x n");
    general_mat_mul(alpha, &a, &b, 1.0, &mut c);
}

pub(crate) fn matmul(x: &Value, y: &Value) -> Result<Value, String> {
    let (p, q) = (x.as_f32()?, y.as_f32()?);
    // Rank 1 operands are a row (left) or a column (right), dropped from the result again.
    let xs = if x.shape.len() == 1 { vec![1, x.shape[0]] } else { x.shape.clone() };
    let ys = if y.shape.len() == 1 { vec![y.shape[0], 1] } else { y.shape.clone() };
    if xs.len() < 2 || ys.len() < 2 || xs[xs.len() - 1] != ys[ys.len() - 2] {
        return Err(format!("MatMul of shapes {:?} and {:?}", x.shape, y.shape));
    }
    let (m, k, n) = (xs[xs.len() - 2], xs[xs.len() - 1], ys[ys.len() - 1]);
    let batch = broadcast_shape(&xs[..xs.len() - 2], &ys[..ys.len() - 2])?;
    let count: usize = batch.iter().product();
    let mut out = vec![0.0f32; count * m * n];
    if ys.len() == 2 && xs[..xs.len() - 2].iter().product::<usize>() == count {
        // Weights on the right: the whole batch is one tall product.
        gemm_into(p, (k, 1), q, (n, 1), &mut out, (count * m, k, n), 1.0);
    } else if count > 0 && m * n > 0 {
        let sx = broadcast_strides(&xs[..xs.len() - 2], &batch);
        let sy = broadcast_strides(&ys[..ys.len() - 2], &batch);
        let bstrides = strides(&batch);
        for (b, c) in out.chunks_exact_mut(m * n).enumerate() {
            let (mut ox, mut oy) = (0, 0);
            for d in 0..batch.len() {
                let i = b / bstrides[d] % batch[d];
                ox += i * sx[d];
                oy += i * sy[d];
            }
            gemm_into(&p[ox * m * k..], (k, 1), &q[oy * k * n..], (n, 1), c, (m, k, n), 1.0);
        }
    }
    let mut shape = batch;
    if x.shape.len() > 1 {
        shape.push(m);
    }
    if y.shape.len() > 1 {
        shape.push(n);
    }
    Ok(Value::f32(shape, out))
}

/// `x w + bias`, clamped at 0 when `relu`: x [..., k], w [k, n], bias n values.
pub(crate) fn linear(x: &Value, w: &Value, bias: &Value, relu: bool) -> Result<Value, String> {
    let (p, q, b) = (x.as_f32()?, w.as_f32()?, bias.as_f32()?);
    let (k, n) = (w.shape[0], w.shape[1]);
    if x.shape.last() != Some(&k) || b.len() != n {
        return Err(format!("linear layer of {:?} by {:?} plus {:?}", x.shape, w.shape, bias.shape));
    }
    let rows = p.len() / k.max(1);
    let mut out = Vec::with_capacity(rows * n);
    for _ in 0..rows {
        out.extend_from_slice(b);
    }
    gemm_into(p, (k, 1), q, (n, 1), &mut out, (rows, k, n), 1.0);
    if relu {
        out.iter_mut().for_each(|v| *v = v.max(0.0));
    }
    let mut shape = x.shape.clone();
    *shape.last_mut().expect("rank checked above") = n;
    Ok(Value::f32(shape, out))
}

pub(crate) fn gemm(
    a: &Value,
    b: &Value,
    c: Option<&Value>,
    alpha: f32,
    beta: f32,
    trans_a: bool,
    trans_b: bool,
) -> Result<Value, String> {
    let (p, q) = (a.as_f32()?, b.as_f32()?);
    let [ar, ac] = a.shape[..] else { return Err(format!("Gemm of a rank-{} A", a.shape.len())) };
    let [br, bc] = b.shape[..] else { return Err(format!("Gemm of a rank-{} B", b.shape.len())) };
    // A transposed operand is read with its strides swapped, not copied.
    let (m, k, a_strides) = if trans_a { (ac, ar, (1, ac)) } else { (ar, ac, (ac, 1)) };
    let (kb, n, b_strides) = if trans_b { (bc, br, (1, bc)) } else { (br, bc, (bc, 1)) };
    if k != kb {
        return Err(format!("Gemm of shapes {:?} and {:?} (transA {trans_a}, transB {trans_b})", a.shape, b.shape));
    }
    let mut out = vec![0.0f32; m * n];
    if let Some(c) = c.filter(|_| beta != 0.0 && m * n > 0) {
        let shape = broadcast_shape(&c.shape, &[m, n])?;
        if shape != [m, n] {
            return Err(format!("Gemm's C of shape {:?} does not broadcast to [{m}, {n}]", c.shape));
        }
        let sc = broadcast_strides(&c.shape, &[m, n]);
        let cv = c.as_f32()?;
        for (i, row) in out.chunks_exact_mut(n).enumerate() {
            for (j, o) in row.iter_mut().enumerate() {
                *o = beta * cv[i * sc[0] + j * sc[1]];
            }
        }
    }
    gemm_into(p, a_strides, q, b_strides, &mut out, (m, k, n), alpha);
    Ok(Value::f32(vec![m, n], out))
}

/// (outer, axis length, inner) of `shape` around `ax`.
fn around(shape: &[usize], ax: usize) -> (usize, usize, usize) {
    (shape[..ax].iter().product(), shape[ax], shape[ax + 1..].iter().product())
}

pub(crate) fn softmax(x: &Value, axis_attr: i64) -> Result<Value, String> {
    let ax = axis(axis_attr, x.shape.len())?;
    let (outer, len, inner) = around(&x.shape, ax);
    let mut v = x.as_f32()?.to_vec();
    for o in 0..outer {
        for i in 0..inner {
            let at = |j: usize| o * len * inner + j * inner + i;
            let max = (0..len).map(|j| v[at(j)]).fold(f32::NEG_INFINITY, f32::max);
            let mut sum = 0.0;
            for j in 0..len {
                let e = (v[at(j)] - max).exp();
                v[at(j)] = e;
                sum += e;
            }
            for j in 0..len {
                v[at(j)] /= sum;
            }
        }
    }
    Ok(Value::f32(x.shape.clone(), v))
}

pub(crate) fn layer_norm(
    x: &Value,
    scale: &Value,
    bias: Option<&Value>,
    axis_attr: i64,
    eps: f32,
) -> Result<Value, String> {
    let ax = axis(axis_attr, x.shape.len())?;
    let size: usize = x.shape[ax..].iter().product();
    let (s, b) = (scale.as_f32()?, bias.map(Value::as_f32).transpose()?);
    if s.len() != size || b.is_some_and(|b| b.len() != size) {
        return Err(format!("LayerNormalization of {:?} from axis {ax} with a scale of {:?}", x.shape, scale.shape));
    }
    let mut v = x.as_f32()?.to_vec();
    for row in v.chunks_exact_mut(size.max(1)) {
        let mean = row.iter().sum::<f32>() / size as f32;
        let var = row.iter().map(|&a| (a - mean) * (a - mean)).sum::<f32>() / size as f32;
        let inv = 1.0 / (var + eps).sqrt();
        for (j, a) in row.iter_mut().enumerate() {
            *a = (*a - mean) * inv * s[j] + b.map_or(0.0, |b| b[j]);
        }
    }
    Ok(Value::f32(x.shape.clone(), v))
}

pub(crate) fn reduce_max(x: &Value, axes: Option<&[i64]>, keepdims: bool) -> Result<Value, String> {
    let rank = x.shape.len();
    let reduced: Vec<bool> = match axes {
        Some(a) if !a.is_empty() => {
            let mut r = vec![false; rank];
            for &a in a {
                r[axis(a, rank)?] = true;
            }
            r
        }
        _ => vec![true; rank],
    };
    let kept: Vec<usize> = x.shape.iter().zip(&reduced).map(|(&d, &r)| if r { 1 } else { d }).collect();
    let mut out = vec![f32::NEG_INFINITY; kept.iter().product()];
    // NaN propagates, as in ONNX Runtime.
    let fold = |o: &mut f32, v: f32| {
        if v > *o || v.is_nan() {
            *o = v;
        }
    };
    let v = x.as_f32()?;
    let first = reduced.iter().position(|&r| r).unwrap_or(rank);
    let last = reduced.iter().rposition(|&r| r).map_or(rank, |l| l + 1);
    if reduced[first..last].iter().all(|&r| r) {
        // One run of reduced axes (a PointNet's max over its points): rows of `inner` values.
        let (len, inner): (usize, usize) = (x.shape[first..last].iter().product(), x.shape[last..].iter().product());
        for (o, block) in out.chunks_exact_mut(inner.max(1)).zip(v.chunks_exact((len * inner).max(1))) {
            for row in block.chunks_exact(inner.max(1)) {
                o.iter_mut().zip(row).for_each(|(o, &v)| fold(o, v));
            }
        }
    } else {
        let out_strides = strides(&kept);
        let own = strides(&x.shape);
        for (flat, &v) in v.iter().enumerate() {
            let o: usize =
                (0..rank).filter(|&d| !reduced[d]).map(|d| flat / own[d] % x.shape[d] * out_strides[d]).sum();
            fold(&mut out[o], v);
        }
    }
    let shape =
        if keepdims { kept } else { x.shape.iter().zip(&reduced).filter(|(_, r)| !**r).map(|(&d, _)| d).collect() };
    Ok(Value::f32(shape, out))
}

#[cfg(test)]
mod tests {
    use super::super::elementwise::{Binary, binary};
    use super::super::value::tensor as f;
    use super::*;

    #[test]
    fn matmul_broadcasts_batches_and_drops_vector_axes() {
        let a = f(&[2, 1, 2], &[1., 2., 3., 4.]);
        let b = f(&[2, 1], &[10., 100.]);
        assert_eq!(matmul(&a, &b).unwrap(), f(&[2, 1, 1], &[210., 430.]));
        // A batch on the right only.
        let b2 = f(&[3, 2, 1], &[1., 0., 0., 1., 1., 1.]);
        let r = matmul(&f(&[1, 2], &[5., 7.]), &b2).unwrap();
        assert_eq!(r, f(&[3, 1, 1], &[5., 7., 12.]));
        assert_eq!(matmul(&f(&[2], &[1., 2.]), &f(&[2], &[3., 4.])).unwrap(), f(&[], &[11.]));
        assert!(matmul(&f(&[2, 3], &[0.; 6]), &f(&[2, 3], &[0.; 6])).is_err());
        // Empty axes give empty results, not a panic.
        assert_eq!(matmul(&f(&[2, 0, 3], &[]), &f(&[2, 3, 4], &[0.; 24])).unwrap().shape, vec![2, 0, 4]);
        assert_eq!(matmul(&f(&[1, 3], &[0.; 3]), &f(&[3, 0], &[])).unwrap().shape, vec![1, 0]);
        assert_eq!(
            gemm(&f(&[0, 2], &[]), &f(&[2, 3], &[0.; 6]), None, 1.0, 1.0, false, false).unwrap().shape,
            vec![0, 3]
        );
    }

    #[test]
    fn a_linear_layer_is_matmul_plus_bias_then_relu() {
        let x = f(&[2, 1, 2], &[1., 2., -3., 1.]);
        let w = f(&[2, 3], &[1., 0., 1., 0., 1., 1.]);
        let b = f(&[3], &[0., 1., -1.]);
        let plain = matmul(&x, &w).unwrap();
        let sum = binary(Binary::Add, &plain, &b).unwrap();
        assert_eq!(linear(&x, &w, &b, false).unwrap(), sum);
        assert_eq!(linear(&x, &w, &b, true).unwrap(), f(&[2, 1, 3], &[1., 3., 2., 0., 2., 0.]));
    }

    #[test]
    fn gemm_transposes_and_adds_the_broadcast_bias() {
        let a = f(&[1, 2], &[1., 2.]);
        let w = f(&[3, 2], &[1., 0., 0., 1., 1., 1.]); // [n, k], transB
        let bias = f(&[3], &[0.5, 0.5, 0.5]);
        let r = gemm(&a, &w, Some(&bias), 2.0, 2.0, false, true).unwrap();
        assert_eq!(r, f(&[1, 3], &[3., 5., 7.]));
        let at = f(&[2, 1], &[1., 2.]); // transA
        let wt = f(&[2, 3], &[1., 0., 1., 0., 1., 1.]);
        assert_eq!(gemm(&at, &wt, None, 1.0, 1.0, true, false).unwrap(), f(&[1, 3], &[1., 2., 3.]));
    }

    #[test]
    fn softmax_layer_norm_and_reduce_max_work_along_their_axes() {
        let s = softmax(&f(&[2, 2], &[0., 0., 1., 1.]), 0).unwrap();
        let v = s.as_f32().unwrap();
        assert!((v[0] - 0.26894).abs() < 1e-5 && (v[0] + v[2] - 1.0).abs() < 1e-6);
        let ln = layer_norm(&f(&[1, 2], &[1., 3.]), &f(&[2], &[1., 2.]), Some(&f(&[2], &[0., 1.])), -1, 0.0).unwrap();
        assert_eq!(ln, f(&[1, 2], &[-1., 3.]));
        let m = reduce_max(&f(&[2, 3], &[1., 5., 2., 7., 0., 3.]), Some(&[1]), false).unwrap();
        assert_eq!(m, f(&[2], &[5., 7.]));
        assert_eq!(reduce_max(&f(&[2, 3], &[1., 5., 2., 7., 0., 3.]), None, true).unwrap(), f(&[1, 1], &[7.]));
        // Axes apart (the general path) against one run of axes.
        let cube = f(&[2, 2, 2], &[1., 8., 3., 4., 5., 6., 7., 2.]);
        assert_eq!(reduce_max(&cube, Some(&[0, 2]), false).unwrap(), f(&[2], &[8., 7.]));
        assert_eq!(reduce_max(&cube, Some(&[1]), true).unwrap(), f(&[2, 1, 2], &[3., 8., 7., 6.]));
    }
}
