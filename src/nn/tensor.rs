//! The one tensor type the models take and give: f32, row-major, with its shape.

use super::NnError;

#[derive(Debug, Clone, PartialEq)]
pub struct Tensor {
    pub shape: Vec<usize>,
    pub data: Vec<f32>,
}

impl Tensor {
    /// Refuses data whose length is not the product of the shape.
    pub fn new(shape: Vec<usize>, data: Vec<f32>) -> Result<Tensor, NnError> {
        let t = Tensor { shape, data };
        t.check_len()?;
        Ok(t)
    }

    pub fn zeros(shape: Vec<usize>) -> Tensor {
        let n = shape.iter().product();
        Tensor { shape, data: vec![0.0; n] }
    }

    pub fn len(&self) -> usize {
        self.data.len()
    }

    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    pub(crate) fn check_len(&self) -> Result<(), NnError> {
        let expected: usize = self.shape.iter().product();
        if expected == self.data.len() {
            Ok(())
        } else {
            Err(NnError::TensorData { shape: self.shape.clone(), expected, found: self.data.len() })
        }
    }

    /// The largest absolute difference to `other`, or `None` when the shapes differ.
    pub fn max_abs_diff(&self, other: &Tensor) -> Option<f32> {
        if self.shape != other.shape || self.data.len() != other.data.len() {
            return None;
        }
        // A NaN on one side only is an infinite difference, not one `max` silently skips.
        let diff = |(a, b): (&f32, &f32)| match (a.is_nan(), b.is_nan()) {
            (false, false) => (a - b).abs(),
            (true, true) => 0.0,
            _ => f32::INFINITY,
        };
        Some(self.data.iter().zip(&other.data).map(diff).fold(0.0, f32::max))
    }
}
