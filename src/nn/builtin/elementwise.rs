//! Element-wise operators with numpy broadcasting.

use super::value::{Data, Value, strides};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Binary {
    Add,
    Sub,
    Mul,
    Div,
    /// Integer modulo with the divisor's sign (`fmod = 0`).
    Mod,
    /// C's fmod: the dividend's sign (`fmod = 1`).
    Fmod,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Unary {
    Relu,
    Sigmoid,
    Sqrt,
    Sin,
    Cos,
}

pub(crate) fn unary(u: Unary, x: &Value) -> Result<Value, String> {
    let v = x.as_f32()?;
    let out = match u {
        Unary::Relu => v.iter().map(|&a| a.max(0.0)).collect(),
        Unary::Sigmoid => v.iter().map(|&a| 1.0 / (1.0 + (-a).exp())).collect(),
        Unary::Sqrt => v.iter().map(|&a| a.sqrt()).collect(),
        Unary::Sin => v.iter().map(|&a| a.sin()).collect(),
        Unary::Cos => v.iter().map(|&a| a.cos()).collect(),
    };
    Ok(Value::f32(x.shape.clone(), out))
}

pub(crate) fn binary(b: Binary, x: &Value, y: &Value) -> Result<Value, String> {
    let shape = broadcast_shape(&x.shape, &y.shape)?;
    // One `broadcast` per operator, so each loop inlines its arithmetic.
    let data = match (&x.data, &y.data) {
        (Data::F32(p), Data::F32(q)) => Data::F32(match b {
            Binary::Add => broadcast(p, &x.shape, q, &y.shape, &shape, |a, b| a + b),
            Binary::Sub => broadcast(p, &x.shape, q, &y.shape, &shape, |a, b| a - b),
            Binary::Mul => broadcast(p, &x.shape, q, &y.shape, &shape, |a, b| a * b),
            Binary::Div => broadcast(p, &x.shape, q, &y.shape, &shape, |a, b| a / b),
            Binary::Fmod => broadcast(p, &x.shape, q, &y.shape, &shape, |a, b| a % b),
            Binary::Mod => return Err("Mod on floats needs fmod = 1".into()),
        }),
        (Data::I64(p), Data::I64(q)) => {
            if matches!(b, Binary::Div | Binary::Mod | Binary::Fmod) && q.contains(&0) {
                return Err("integer division by zero".into());
            }
            // Shape arithmetic, folded at load: not worth a loop per operator.
            let f: fn(i64, i64) -> i64 = match b {
                Binary::Add => |a, b| a.wrapping_add(b),
                Binary::Sub => |a, b| a.wrapping_sub(b),
                Binary::Mul => |a, b| a.wrapping_mul(b),
                Binary::Div => |a, b| a.wrapping_div(b),
                Binary::Fmod => |a, b| a.wrapping_rem(b),
                Binary::Mod => |a, b| {
                    let r = a.wrapping_rem(b);
                    if r != 0 && ((r < 0) != (b < 0)) { r + b } else { r }
                },
            };
            Data::I64(broadcast(p, &x.shape, q, &y.shape, &shape, f))
        }
        _ => return Err(format!("{b:?} of a {} and a {} tensor", x.type_name(), y.type_name())),
    };
    Ok(Value { shape, data })
}

pub(crate) fn broadcast_shape(a: &[usize], b: &[usize]) -> Result<Vec<usize>, String> {
    let rank = a.len().max(b.len());
    let dim = |s: &[usize], i: usize| if i + s.len() < rank { 1 } else { s[i + s.len() - rank] };
    (0..rank)
        .map(|i| match (dim(a, i), dim(b, i)) {
            (p, q) if p == q => Ok(p),
            (1, q) => Ok(q),
            (p, 1) => Ok(p),
            _ => Err(format!("shapes {a:?} and {b:?} do not broadcast")),
        })
        .collect()
}

/// `f` over the broadcast of `a` and `b` to `out`. The cases the graphs spend their time in (same
/// shapes, a scalar, a bias over the last axes) are plain loops.
fn broadcast<T: Copy>(a: &[T], ash: &[usize], b: &[T], bsh: &[usize], out: &[usize], f: impl Fn(T, T) -> T) -> Vec<T> {
    let n: usize = out.iter().product();
    if a.len() == n && b.len() == n {
        return a.iter().zip(b).map(|(&p, &q)| f(p, q)).collect();
    }
    if b.len() == 1 {
        return a.iter().map(|&p| f(p, b[0])).collect();
    }
    if a.len() == 1 {
        return b.iter().map(|&q| f(a[0], q)).collect();
    }
    if a.len() == n && is_suffix(bsh, out) {
        return a.chunks_exact(b.len()).flat_map(|row| row.iter().zip(b).map(|(&p, &q)| f(p, q))).collect();
    }
    if b.len() == n && is_suffix(ash, out) {
        return b.chunks_exact(a.len()).flat_map(|row| a.iter().zip(row).map(|(&p, &q)| f(p, q))).collect();
    }
    let sa = broadcast_strides(ash, out);
    let sb = broadcast_strides(bsh, out);
    let mut index = vec![0usize; out.len()];
    let (mut ia, mut ib) = (0usize, 0usize);
    let mut v = Vec::with_capacity(n);
    for _ in 0..n {
        v.push(f(a[ia], b[ib]));
        // Odometer over `out`, moving both source offsets with it.
        for d in (0..out.len()).rev() {
            index[d] += 1;
            ia += sa[d];
            ib += sb[d];
            if index[d] < out[d] {
                break;
            }
            ia -= sa[d] * out[d];
            ib -= sb[d] * out[d];
            index[d] = 0;
        }
    }
    v
}

/// `shape` (leading ones aside) equals the trailing axes of `out`.
fn is_suffix(shape: &[usize], out: &[usize]) -> bool {
    let trimmed = &shape[shape.iter().position(|&d| d != 1).unwrap_or(shape.len())..];
    trimmed.len() <= out.len() && out.ends_with(trimmed)
}

/// Strides of `shape` read as `out` (0 along the broadcast axes).
pub(crate) fn broadcast_strides(shape: &[usize], out: &[usize]) -> Vec<usize> {
    let own = strides(shape);
    let pad = out.len() - shape.len();
    (0..out.len()).map(|i| if i < pad || shape[i - pad] == 1 { 0 } else { own[i - pad] }).collect()
}

#[cfg(test)]
mod tests {
    use super::super::value::tensor as f;
    use super::*;

    #[test]
    fn broadcasting_follows_numpy() {
        let a = f(&[2, 3], &[1., 2., 3., 4., 5., 6.]);
        let bias = f(&[3], &[10., 20., 30.]);
        assert_eq!(binary(Binary::Add, &a, &bias).unwrap(), f(&[2, 3], &[11., 22., 33., 14., 25., 36.]));
        let col = f(&[2, 1], &[1., 2.]);
        assert_eq!(binary(Binary::Mul, &a, &col).unwrap(), f(&[2, 3], &[1., 2., 3., 8., 10., 12.]));
        // Both sides broadcast: [2, 1] against [1, 3].
        let row = f(&[1, 3], &[1., 2., 3.]);
        assert_eq!(binary(Binary::Sub, &col, &row).unwrap(), f(&[2, 3], &[0., -1., -2., 1., 0., -1.]));
        assert!(binary(Binary::Add, &a, &f(&[2], &[1., 2.])).unwrap_err().contains("do not broadcast"));
    }

    #[test]
    fn integer_mod_takes_the_divisor_sign_and_fmod_the_dividend_sign() {
        let a = Value::i64(vec![4], vec![-7, 7, -7, 7]);
        let b = Value::i64(vec![4], vec![3, -3, -3, 3]);
        assert_eq!(binary(Binary::Mod, &a, &b).unwrap().data, Data::I64(vec![2, -2, -1, 1]));
        assert_eq!(binary(Binary::Fmod, &a, &b).unwrap().data, Data::I64(vec![-1, 1, -1, 1]));
        assert!(binary(Binary::Div, &a, &Value::i64(vec![], vec![0])).unwrap_err().contains("by zero"));
    }
}
