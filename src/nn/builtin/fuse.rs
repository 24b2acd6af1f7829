//! Fusions the exported graphs call for: a `torch.nn.Linear` arrives as MatMul by constant weights,
//! then Add of a constant bias, often then Relu. One [`Op::Linear`] step starts its product from the
//! bias and clamps in place, instead of three passes over the activations with two more tensors.

use std::collections::HashMap;

use super::op::Op;
use super::value::Value;
use super::{Source, Step};

/// Rewrites every MatMul-Add(-Relu) chain whose middle values nothing else reads.
pub(super) fn linear(steps: Vec<Step>, constants: &[Value], outputs: &[Source]) -> Vec<Step> {
    let mut uses: HashMap<usize, usize> = HashMap::new();
    let read = steps.iter().flat_map(|s| s.inputs.iter().flatten()).chain(outputs);
    for s in read {
        if let Source::Slot(i) = s {
            *uses.entry(*i).or_default() += 1;
        }
    }
    let only_use = |slot: usize| uses.get(&slot) == Some(&1);
    let weights = |s: &Option<Source>| match s {
        Some(Source::Constant(c)) if constants[*c].shape.len() == 2 && constants[*c].as_f32().is_ok() => Some(*c),
        _ => None,
    };
    let mut steps: Vec<Option<Step>> = steps.into_iter().map(Some).collect();
    let producer: HashMap<usize, usize> =
        steps.iter().enumerate().map(|(i, s)| (s.as_ref().expect("all present").output, i)).collect();
    for i in 0..steps.len() {
        let Some(add) = steps[i].as_ref().filter(|s| matches!(s.op, Op::Binary(super::elementwise::Binary::Add)))
        else {
            continue;
        };
        let [Some(p), Some(q)] = add.inputs[..] else { continue };
        let ((Source::Slot(product), Source::Constant(bias)) | (Source::Constant(bias), Source::Slot(product))) =
            (p, q)
        else {
            continue;
        };
        let Some(&m) = producer.get(&product) else { continue };
        let Some(matmul) = steps[m].as_ref().filter(|s| matches!(s.op, Op::MatMul) && only_use(product)) else {
            continue;
        };
        let Some(w) = weights(&matmul.inputs[1]) else { continue };
        let n = constants[w].shape[1];
        let b = &constants[bias];
        if b.len() != n || b.shape.iter().rev().skip(1).any(|&d| d != 1) || b.as_f32().is_err() {
            continue;
        }
        let mut output = add.output;
        steps[i] = None;
        // A Relu reading only the sum clamps inside the same step.
        let relu = steps[i + 1..].iter().position(|s| {
            s.as_ref().is_some_and(|s| {
                matches!(s.op, Op::Unary(super::elementwise::Unary::Relu))
                    && s.inputs[..] == [Some(Source::Slot(output))]
            })
        });
        let relu = relu.filter(|_| only_use(output)).map(|r| i + 1 + r);
        if let Some(r) = relu {
            output = steps[r].take().expect("found above").output;
        }
        let matmul = steps[m].as_mut().expect("found above");
        matmul.op = Op::Linear { relu: relu.is_some() };
        matmul.inputs = vec![matmul.inputs[0], Some(Source::Constant(w)), Some(Source::Constant(bias))];
        matmul.output = output;
    }
    steps.into_iter().flatten().collect()
}
