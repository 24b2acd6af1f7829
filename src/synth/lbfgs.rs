//! L-BFGS as `torch.optim.LBFGS` runs it without a line search (the paper's optimiser): history of 10
//! curvature pairs, the two-loop recursion, the step `lr` times the direction, the first one scaled by
//! `min(1, 1 / |g|_1)`.

/// Minimises `f` (returning value and gradient) from `x` for `iterations` steps; returns the values
/// seen (one per iteration, before its step, and the final one).
pub fn minimise(x: &mut [f32], iterations: usize, lr: f32, mut f: impl FnMut(&[f32]) -> (f32, Vec<f32>)) -> Vec<f32> {
    const HISTORY: usize = 10;
    let dot = |a: &[f32], b: &[f32]| a.iter().zip(b).map(|(p, q)| p * q).sum::<f32>();
    let mut s_hist: Vec<Vec<f32>> = Vec::new();
    let mut y_hist: Vec<Vec<f32>> = Vec::new();
    let (mut value, mut g) = f(x);
    let mut values = vec![value];
    for k in 0..iterations {
        if g.iter().all(|v| v.abs() < 1e-9) || !value.is_finite() {
            break;
        }
        // Two-loop recursion: d = -H g.
        let mut q = g.clone();
        let mut alphas = Vec::with_capacity(s_hist.len());
        for (s, y) in s_hist.iter().zip(&y_hist).rev() {
            let rho = 1.0 / dot(y, s);
            let a = rho * dot(s, &q);
            q.iter_mut().zip(y).for_each(|(qi, yi)| *qi -= a * yi);
            alphas.push((a, rho));
        }
        let gamma = match (s_hist.last(), y_hist.last()) {
            (Some(s), Some(y)) => dot(s, y) / dot(y, y),
            _ => 1.0,
        };
        q.iter_mut().for_each(|v| *v *= gamma);
        for ((s, y), (a, rho)) in s_hist.iter().zip(&y_hist).zip(alphas.into_iter().rev()) {
            let b = rho * dot(y, &q);
            q.iter_mut().zip(s).for_each(|(qi, si)| *qi += (a - b) * si);
        }
        let step = if k == 0 { lr * (1.0 / g.iter().map(|v| v.abs()).sum::<f32>()).min(1.0) } else { lr };
        let s: Vec<f32> = q.iter().map(|d| -d * step).collect();
        x.iter_mut().zip(&s).for_each(|(xi, si)| *xi += si);
        let (new_value, new_g) = f(x);
        let y: Vec<f32> = new_g.iter().zip(&g).map(|(a, b)| a - b).collect();
        // Keep the pair only when it carries positive curvature (as torch does).
        if dot(&y, &s) > 1e-10 {
            if s_hist.len() == HISTORY {
                s_hist.remove(0);
                y_hist.remove(0);
            }
            s_hist.push(s);
            y_hist.push(y);
        }
        value = new_value;
        g = new_g;
        values.push(value);
    }
    values
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converges_on_a_quadratic_with_a_unit_learning_rate() {
        let mut x = vec![3.0, -2.0];
        let values = minimise(&mut x, 20, 1.0, |x| {
            let v = (x[0] - 1.0).powi(2) + 10.0 * (x[1] + 0.5).powi(2);
            (v, vec![2.0 * (x[0] - 1.0), 20.0 * (x[1] + 0.5)])
        });
        assert!(values.last().unwrap() < &1e-4, "{values:?}");
        assert!((x[0] - 1.0).abs() < 1e-2 && (x[1] + 0.5).abs() < 1e-2);
    }

    #[test]
    fn small_learning_rate_takes_small_steps() {
        let mut x = vec![3.0];
        minimise(&mut x, 10, 1e-3, |x| ((x[0] - 1.0).powi(2), vec![2.0 * (x[0] - 1.0)]));
        assert!(x[0] < 3.0 && x[0] > 2.9, "{x:?}");
    }
}
