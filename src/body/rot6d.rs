//! The 6D rotation representation of Zhou et al. (CVPR 2019): the first two columns of the rotation
//! matrix, continuous where quaternions and Euler angles are not, which is why the networks use it.

use glam::{Mat3, Quat, Vec3};

/// `[c0.x, c0.y, c0.z, c1.x, c1.y, c1.z]`: the first two columns of `q`'s rotation matrix.
pub fn from_quat(q: Quat) -> [f32; 6] {
    let m = Mat3::from_quat(q.normalize());
    let (a, b) = (m.x_axis, m.y_axis);
    [a.x, a.y, a.z, b.x, b.y, b.z]
}

/// The rotation nearest a network's 6D output, by Gram-Schmidt: normalise the first column, make the
/// second orthogonal to it, the third is their cross product. Degenerate input (a zero or parallel
/// column, NaN) falls back to the identity's columns rather than producing NaN.
pub fn to_quat(r: &[f32; 6]) -> Quat {
    let a = Vec3::new(r[0], r[1], r[2]).try_normalize().unwrap_or(Vec3::X);
    let b = Vec3::new(r[3], r[4], r[5]);
    let b = (b - a * a.dot(b)).try_normalize().unwrap_or_else(|| {
        // Any unit vector orthogonal to `a`; the identity's Y when that one works.
        (Vec3::Y - a * a.y).try_normalize().unwrap_or_else(|| a.any_orthonormal_vector())
    });
    Quat::from_mat3(&Mat3::from_cols(a, b, a.cross(b))).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identity_and_degenerate_inputs() {
        assert_eq!(from_quat(Quat::IDENTITY), [1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        assert!(to_quat(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0]).abs_diff_eq(Quat::IDENTITY, 1e-6));
        for bad in [[0.0; 6], [1.0, 0.0, 0.0, 2.0, 0.0, 0.0], [f32::NAN; 6], [0.0, 1.0, 0.0, 0.0, 1.0, 0.0]] {
            let q = to_quat(&bad);
            assert!(q.is_finite() && (q.length() - 1.0).abs() < 1e-5, "{bad:?} -> {q}");
        }
    }
}
