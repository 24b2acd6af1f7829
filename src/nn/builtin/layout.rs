//! Operators that move values without computing new ones: shape changes, transposes, slices, gathers.

use super::value::{Data, Value, axis, strides};

/// The values of `v` at the flat `indices`, as a tensor of `shape`.
fn pick(v: &Value, shape: Vec<usize>, indices: &[usize]) -> Value {
    let data = match &v.data {
        Data::F32(x) => Data::F32(indices.iter().map(|&i| x[i]).collect()),
        Data::I64(x) => Data::I64(indices.iter().map(|&i| x[i]).collect()),
    };
    Value { shape, data }
}

/// Flat source offsets of every element of `out`, where axis `d` of `out` steps `step[d]` through the
/// source from `base`.
fn offsets(out: &[usize], base: isize, step: &[isize]) -> Vec<usize> {
    let n: usize = out.iter().product();
    let mut index = vec![0usize; out.len()];
    let mut at = base;
    let mut v = Vec::with_capacity(n);
    for _ in 0..n {
        v.push(at as usize);
        for d in (0..out.len()).rev() {
            index[d] += 1;
            at += step[d];
            if index[d] < out[d] {
                break;
            }
            at -= step[d] * out[d] as isize;
            index[d] = 0;
        }
    }
    v
}

pub(crate) fn concat(parts: &[&Value], axis_attr: i64) -> Result<Value, String> {
    let first = parts.first().ok_or("Concat of nothing")?;
    let ax = axis(axis_attr, first.shape.len())?;
    for p in parts {
        let same = p.shape.len() == first.shape.len()
            && p.shape.iter().zip(&first.shape).enumerate().all(|(i, (a, b))| i == ax || a == b);
        if !same || p.type_name() != first.type_name() {
            return Err(format!("Concat of shapes {:?} and {:?} along axis {ax}", first.shape, p.shape));
        }
    }
    let outer: usize = first.shape[..ax].iter().product();
    let inner: usize = first.shape[ax + 1..].iter().product();
    let mut shape = first.shape.clone();
    shape[ax] = parts.iter().map(|p| p.shape[ax]).sum();
    macro_rules! join {
        ($variant:ident) => {{
            let mut out = Vec::with_capacity(shape.iter().product());
            for o in 0..outer {
                for p in parts {
                    let Data::$variant(x) = &p.data else { unreachable!("types checked above") };
                    let chunk = p.shape[ax] * inner;
                    out.extend_from_slice(&x[o * chunk..(o + 1) * chunk]);
                }
            }
            Data::$variant(out)
        }};
    }
    let data = match first.data {
        Data::F32(_) => join!(F32),
        Data::I64(_) => join!(I64),
    };
    Ok(Value { shape, data })
}

pub(crate) fn reshape(v: &Value, target: &[i64], allow_zero: bool) -> Result<Value, String> {
    let mut shape = Vec::with_capacity(target.len());
    let mut free = None;
    for (i, &d) in target.iter().enumerate() {
        shape.push(match d {
            -1 if free.is_none() => {
                free = Some(i);
                1
            }
            0 if !allow_zero => *v.shape.get(i).ok_or_else(|| format!("Reshape copies axis {i} of {:?}", v.shape))?,
            d if d >= 0 => d as usize,
            _ => return Err(format!("Reshape to {target:?}")),
        });
    }
    let known: usize = shape.iter().product();
    if let Some(i) = free {
        if known == 0 || !v.len().is_multiple_of(known) {
            return Err(format!("Reshape of {:?} to {target:?}", v.shape));
        }
        shape[i] = v.len() / known;
    }
    if shape.iter().product::<usize>() != v.len() {
        return Err(format!("Reshape of {:?} ({} values) to {target:?}", v.shape, v.len()));
    }
    Ok(v.reshaped(shape))
}

pub(crate) fn transpose(v: &Value, perm: Option<&[i64]>) -> Result<Value, String> {
    let rank = v.shape.len();
    let perm: Vec<usize> = match perm {
        Some(p) => p.iter().map(|&a| axis(a, rank)).collect::<Result<_, _>>()?,
        None => (0..rank).rev().collect(),
    };
    let mut seen = vec![false; rank];
    if perm.len() != rank || perm.iter().any(|&p| std::mem::replace(&mut seen[p], true)) {
        return Err(format!("Transpose of {:?} by {perm:?}", v.shape));
    }
    let own = strides(&v.shape);
    let shape: Vec<usize> = perm.iter().map(|&p| v.shape[p]).collect();
    let step: Vec<isize> = perm.iter().map(|&p| own[p] as isize).collect();
    if rank > 1 && perm[rank - 1] == rank - 1 {
        // The last axis stays last (attention's head split): whole rows move.
        let row = v.shape[rank - 1];
        let starts = offsets(&shape[..rank - 1], 0, &step[..rank - 1]);
        let data = match &v.data {
            Data::F32(x) => Data::F32(starts.iter().flat_map(|&s| &x[s..s + row]).copied().collect()),
            Data::I64(x) => Data::I64(starts.iter().flat_map(|&s| &x[s..s + row]).copied().collect()),
        };
        return Ok(Value { shape, data });
    }
    Ok(pick(v, shape.clone(), &offsets(&shape, 0, &step)))
}

/// The axes before `axis` as rows, the rest as columns (`axis` may equal the rank).
pub(crate) fn flatten(v: &Value, axis_attr: i64) -> Result<Value, String> {
    let rank = v.shape.len() as i64;
    let ax = if axis_attr < 0 { axis_attr + rank } else { axis_attr };
    if !(0..=rank).contains(&ax) {
        return Err(format!("Flatten at axis {axis_attr} of a rank-{rank} tensor"));
    }
    let ax = ax as usize;
    Ok(v.reshaped(vec![v.shape[..ax].iter().product(), v.shape[ax..].iter().product()]))
}

pub(crate) fn unsqueeze(v: &Value, axes: &[i64]) -> Result<Value, String> {
    let rank = v.shape.len() + axes.len();
    let mut axes: Vec<usize> = axes.iter().map(|&a| axis(a, rank)).collect::<Result<_, _>>()?;
    axes.sort_unstable();
    if axes.windows(2).any(|w| w[0] == w[1]) {
        return Err(format!("Unsqueeze repeats an axis in {axes:?}"));
    }
    let mut rest = v.shape.iter();
    let shape = (0..rank).map(|i| if axes.binary_search(&i).is_ok() { 1 } else { *rest.next().expect("rank") });
    Ok(v.reshaped(shape.collect()))
}

pub(crate) fn squeeze(v: &Value, axes: Option<&[i64]>) -> Result<Value, String> {
    let rank = v.shape.len();
    let drop: Vec<usize> = match axes {
        Some(a) => a.iter().map(|&a| axis(a, rank)).collect::<Result<_, _>>()?,
        None => (0..rank).filter(|&i| v.shape[i] == 1).collect(),
    };
    if let Some(&d) = drop.iter().find(|&&d| v.shape[d] != 1) {
        return Err(format!("Squeeze of axis {d} of {:?}", v.shape));
    }
    let shape = v.shape.iter().enumerate().filter(|(i, _)| !drop.contains(i)).map(|(_, &d)| d);
    Ok(v.reshaped(shape.collect()))
}

pub(crate) fn slice(
    v: &Value,
    starts: &[i64],
    ends: &[i64],
    axes: Option<&[i64]>,
    steps: Option<&[i64]>,
) -> Result<Value, String> {
    let rank = v.shape.len();
    let axes: Vec<usize> = match axes {
        Some(a) => a.iter().map(|&a| axis(a, rank)).collect::<Result<_, _>>()?,
        None => (0..starts.len()).collect(),
    };
    if ends.len() != starts.len() || axes.len() != starts.len() || steps.is_some_and(|s| s.len() != starts.len()) {
        return Err("Slice with starts, ends, axes and steps of different lengths".into());
    }
    let own = strides(&v.shape);
    let mut shape = v.shape.clone();
    let mut step: Vec<isize> = own.iter().map(|&s| s as isize).collect();
    let mut base = 0isize;
    for (i, &ax) in axes.iter().enumerate() {
        let dim = v.shape[ax] as i64;
        let s = steps.map_or(1, |s| s[i]);
        if s == 0 {
            return Err("Slice with a step of 0".into());
        }
        // The spec's clamping: negative indices count from the end, then into range for the direction.
        let wrap = |x: i64| if x < 0 { x + dim } else { x };
        let (lo, hi) = if s > 0 { (0, dim) } else { (-1, dim - 1) };
        let start = wrap(starts[i]).clamp(lo, hi);
        let end = wrap(ends[i]).clamp(lo, hi);
        let len = if s > 0 { (end - start + s - 1).div_euclid(s) } else { (start - end - s - 1).div_euclid(-s) };
        shape[ax] = len.max(0) as usize;
        base += start.max(0) as isize * own[ax] as isize;
        step[ax] = s as isize * own[ax] as isize;
    }
    let at = if shape.contains(&0) { Vec::new() } else { offsets(&shape, base, &step) };
    Ok(pick(v, shape, &at))
}

pub(crate) fn gather(v: &Value, indices: &[i64], index_shape: &[usize], axis_attr: i64) -> Result<Value, String> {
    let ax = axis(axis_attr, v.shape.len())?;
    let dim = v.shape[ax] as i64;
    let outer: usize = v.shape[..ax].iter().product();
    let inner: usize = v.shape[ax + 1..].iter().product();
    let rows = indices
        .iter()
        .map(|&i| {
            let j = if i < 0 { i + dim } else { i };
            if (0..dim).contains(&j) { Ok(j as usize) } else { Err(format!("Gather index {i} of an axis of {dim}")) }
        })
        .collect::<Result<Vec<usize>, String>>()?;
    let mut at = Vec::with_capacity(outer * rows.len() * inner);
    for o in 0..outer {
        for &r in &rows {
            let from = (o * v.shape[ax] + r) * inner;
            at.extend(from..from + inner);
        }
    }
    let shape = [&v.shape[..ax], index_shape, &v.shape[ax + 1..]].concat();
    Ok(pick(v, shape, &at))
}

pub(crate) fn shape_of(v: &Value, start: i64, end: Option<i64>) -> Value {
    let rank = v.shape.len() as i64;
    let clamp = |x: i64| (if x < 0 { x + rank } else { x }).clamp(0, rank) as usize;
    let (s, e) = (clamp(start), clamp(end.unwrap_or(rank)));
    let dims: Vec<i64> = v.shape[s..e.max(s)].iter().map(|&d| d as i64).collect();
    Value::i64(vec![dims.len()], dims)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn iota(shape: &[usize]) -> Value {
        let n = shape.iter().product::<usize>();
        Value::f32(shape.to_vec(), (0..n).map(|i| i as f32).collect())
    }

    fn vals(v: &Value) -> Vec<f32> {
        v.as_f32().unwrap().to_vec()
    }

    #[test]
    fn transpose_moves_axes_as_numpy_does() {
        let t = transpose(&iota(&[2, 3]), None).unwrap();
        assert_eq!((t.shape.clone(), vals(&t)), (vec![3, 2], vec![0., 3., 1., 4., 2., 5.]));
        let t = transpose(&iota(&[2, 3, 4]), Some(&[1, 0, 2])).unwrap();
        assert_eq!(t.shape, vec![3, 2, 4]);
        assert_eq!(&vals(&t)[..8], &[0., 1., 2., 3., 12., 13., 14., 15.]);
        assert!(transpose(&iota(&[2, 3]), Some(&[0, 0])).is_err());
    }

    #[test]
    fn slice_clamps_wraps_and_steps_backwards() {
        let v = iota(&[10]);
        let s = |a: i64, b: i64, step: i64| vals(&slice(&v, &[a], &[b], None, Some(&[step])).unwrap());
        assert_eq!(s(2, 5, 1), vec![2., 3., 4.]);
        assert_eq!(s(-3, i64::MAX, 1), vec![7., 8., 9.]);
        assert_eq!(s(0, 10, 4), vec![0., 4., 8.]);
        assert_eq!(s(-1, i64::MIN, -3), vec![9., 6., 3., 0.]);
        assert_eq!(s(5, 2, 1), Vec::<f32>::new());
        let m = slice(&iota(&[3, 4]), &[1], &[3], Some(&[-1]), None).unwrap();
        assert_eq!((m.shape.clone(), vals(&m)), (vec![3, 2], vec![1., 2., 5., 6., 9., 10.]));
    }

    #[test]
    fn reshape_concat_gather_and_squeeze_keep_row_major_order() {
        let r = reshape(&iota(&[2, 3, 2]), &[0, -1], false).unwrap();
        assert_eq!(r.shape, vec![2, 6]);
        assert!(reshape(&iota(&[2, 3]), &[4, -1], false).is_err());
        let c = concat(&[&iota(&[2, 1]), &iota(&[2, 2])], -1).unwrap();
        assert_eq!((c.shape.clone(), vals(&c)), (vec![2, 3], vec![0., 0., 1., 1., 2., 3.]));
        let g = gather(&iota(&[3, 2]), &[2, -3], &[2], 0).unwrap();
        assert_eq!(vals(&g), vec![4., 5., 0., 1.]);
        assert!(gather(&iota(&[3, 2]), &[3], &[1], 0).is_err());
        assert_eq!(squeeze(&iota(&[1, 3, 1]), None).unwrap().shape, vec![3]);
        assert_eq!(flatten(&iota(&[2, 3, 4]), -1).unwrap().shape, vec![6, 4]);
        assert_eq!(flatten(&iota(&[2, 3, 4]), 3).unwrap().shape, vec![24, 1]);
        assert_eq!(unsqueeze(&iota(&[3]), &[0, -1]).unwrap().shape, vec![1, 3, 1]);
        assert_eq!(shape_of(&iota(&[2, 3, 4]), -2, None).data, Data::I64(vec![3, 4]));
    }
}
