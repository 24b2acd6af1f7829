//! Reading the poses of a skinned, animated GLB back (what [`super::gltf_export::clip_to_glb`] writes).
//!
//! The skin is that of the first skinned mesh node (else the first skin), the animation the first one
//! that moves the skin's joints. Poses are sampled at every key time of its joint channels: per skin
//! joint the local rotation (its node's own when not animated), and `root` the translation of the
//! skin's first joint, the root in our convention. Scale channels and other nodes are ignored, and so
//! are the joints' translations but the root's: they are the skeleton's offsets.

use glam::{Quat, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::animation::{Interpolation, Property};

use crate::body::Pose;

#[derive(Debug, thiserror::Error)]
pub enum GlbImportError {
    #[error("not a valid glTF binary: {0}")]
    Parse(String),
    #[error("the file has no skin (the poses are those of a skinned mesh's joints)")]
    NoSkin,
    #[error("the file has no animation of its skin's joints")]
    NoAnimation,
    #[error("animation channel of joint '{joint}': {reason}")]
    Channel { joint: String, reason: String },
}

/// Per skin joint its name, and the poses at the animation's key times.
pub fn glb_to_poses(bytes: &[u8]) -> Result<(Vec<String>, Vec<Pose>), GlbImportError> {
    let gltf = crate::gltf_check::open(bytes).map_err(GlbImportError::Parse)?;
    let blob = gltf.blob.as_deref().unwrap_or(&[]);
    let skin = gltf.nodes().find_map(|n| n.mesh().and(n.skin())).or_else(|| gltf.skins().next());
    let joints: Vec<gltf::Node<'_>> = skin.ok_or(GlbImportError::NoSkin)?.joints().collect();
    if joints.is_empty() {
        return Err(GlbImportError::NoSkin);
    }
    let names: Vec<String> =
        joints.iter().map(|n| n.name().map_or_else(|| format!("node{}", n.index()), str::to_owned)).collect();
    let joint_of = |node: &gltf::Node<'_>| joints.iter().position(|j| j.index() == node.index());

    let animation = gltf
        .animations()
        .find(|a| a.channels().any(|c| joint_of(&c.target().node()).is_some()))
        .ok_or(GlbImportError::NoAnimation)?;
    let mut rotations: Vec<Option<Track<Quat>>> = vec![None; joints.len()];
    let mut root: Option<Track<Vec3>> = None;
    for channel in animation.channels() {
        let Some(j) = joint_of(&channel.target().node()) else { continue };
        let failed = |reason: String| GlbImportError::Channel { joint: names[j].clone(), reason };
        match channel.target().property() {
            Property::Rotation => rotations[j] = Some(read_rotations(&channel, blob).map_err(failed)?),
            Property::Translation if j == 0 => root = Some(read_translations(&channel, blob).map_err(failed)?),
            _ => {}
        }
    }

    let times = key_times(rotations.iter().flatten().map(|t| &t.times).chain(root.iter().map(|t| &t.times)));
    let rest: Vec<(Vec3, Quat)> = joints
        .iter()
        .map(|n| {
            let (t, r, _) = n.transform().decomposed();
            (Vec3::from(t), Quat::from_array(r))
        })
        .collect();
    let poses = times
        .iter()
        .map(|&t| Pose {
            root: root.as_ref().map_or(rest[0].0, |track| track.sample(t)),
            rotations: rotations
                .iter()
                .zip(&rest)
                .map(|(track, &(_, r))| track.as_ref().map_or(r, |track| track.sample(t)))
                .map(|q| q.normalize())
                .collect(),
        })
        .collect();
    Ok((names, poses))
}

/// Keyframes of one channel: strictly increasing times, and per time one value (three for cubic
/// splines: in-tangent, value, out-tangent).
#[derive(Clone, Debug)]
struct Track<T> {
    times: Vec<f32>,
    values: Vec<T>,
    interpolation: Interpolation,
}

trait Keyframe: Copy + std::ops::Mul<f32, Output = Self> + std::ops::Add<Output = Self> {
    fn lerp(self, other: Self, u: f32) -> Self;
    /// What a spline sum needs to be a value again (unit length for rotations).
    fn fix(self) -> Self;
}

impl Keyframe for Vec3 {
    fn lerp(self, other: Vec3, u: f32) -> Vec3 {
        Vec3::lerp(self, other, u)
    }
    fn fix(self) -> Vec3 {
        self
    }
}

impl Keyframe for Quat {
    fn lerp(self, other: Quat, u: f32) -> Quat {
        self.slerp(other, u)
    }
    fn fix(self) -> Quat {
        self.normalize()
    }
}

impl<T: Keyframe> Track<T> {
    /// The glTF interpolation of the channel at `t`, clamped to its first and last keys.
    fn sample(&self, t: f32) -> T {
        let cubic = self.interpolation == Interpolation::CubicSpline;
        let value = |k: usize| if cubic { self.values[3 * k + 1] } else { self.values[k] };
        let last = self.times.len() - 1;
        // Index of the last key at or before t.
        let k = self.times.partition_point(|&key| key <= t);
        if k == 0 {
            return value(0);
        }
        let k = k - 1;
        if k >= last {
            return value(last);
        }
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let u = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        match self.interpolation {
            Interpolation::Step => value(k),
            Interpolation::Linear => value(k).lerp(value(k + 1), u),
            Interpolation::CubicSpline => {
                // The glTF spec's Hermite spline: out-tangent of key k, in-tangent of key k + 1.
                let d = t1 - t0;
                let (u2, u3) = (u * u, u * u * u);
                (value(k) * (2.0 * u3 - 3.0 * u2 + 1.0)
                    + self.values[3 * k + 2] * (d * (u3 - 2.0 * u2 + u))
                    + value(k + 1) * (-2.0 * u3 + 3.0 * u2)
                    + self.values[3 * (k + 1)] * (d * (u3 - u2)))
                    .fix()
            }
        }
    }
}

/// Every key time of the channels, in order; times a microsecond apart count as one.
fn key_times<'a>(tracks: impl Iterator<Item = &'a Vec<f32>>) -> Vec<f32> {
    let mut times: Vec<f32> = tracks.flatten().copied().collect();
    times.sort_by(f32::total_cmp);
    times.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    times
}

fn read_rotations(channel: &gltf::animation::Channel<'_>, blob: &[u8]) -> Result<Track<Quat>, String> {
    let allowed = [DataType::F32, DataType::I8, DataType::U8, DataType::I16, DataType::U16];
    let times = read_times(channel, blob, Dimensions::Vec4, &allowed)?;
    let reader = channel.reader(|b| bin_only(b, blob));
    let Some(gltf::animation::util::ReadOutputs::Rotations(rotations)) = reader.read_outputs() else {
        return Err("the rotations could not be read".into());
    };
    let values: Vec<Quat> = rotations.into_f32().map(Quat::from_array).collect();
    if values.iter().any(|q| !q.is_finite() || q.length_squared() < 1e-12) {
        return Err("a rotation is zero or not finite".into());
    }
    track(channel, times, values)
}

fn read_translations(channel: &gltf::animation::Channel<'_>, blob: &[u8]) -> Result<Track<Vec3>, String> {
    let times = read_times(channel, blob, Dimensions::Vec3, &[DataType::F32])?;
    let reader = channel.reader(|b| bin_only(b, blob));
    let Some(gltf::animation::util::ReadOutputs::Translations(translations)) = reader.read_outputs() else {
        return Err("the translations could not be read".into());
    };
    let values: Vec<Vec3> = translations.map(Vec3::from).collect();
    if values.iter().any(|v| !v.is_finite()) {
        return Err("a translation is not finite".into());
    }
    track(channel, times, values)
}

/// The channel's key times, after checking both of its accessors can be read as glTF says.
fn read_times(
    channel: &gltf::animation::Channel<'_>,
    blob: &[u8],
    output: Dimensions,
    output_types: &[DataType],
) -> Result<Vec<f32>, String> {
    let sampler = channel.sampler();
    check_accessor(&sampler.input(), blob, Dimensions::Scalar, &[DataType::F32]).map_err(|e| format!("input {e}"))?;
    check_accessor(&sampler.output(), blob, output, output_types).map_err(|e| format!("output {e}"))?;
    let times: Vec<f32> =
        channel.reader(|b| bin_only(b, blob)).read_inputs().ok_or("the key times could not be read")?.collect();
    if times.iter().any(|t| !t.is_finite()) || times.windows(2).any(|w| w[0] >= w[1]) {
        return Err("key times are not finite and strictly increasing".into());
    }
    Ok(times)
}

fn track<T>(channel: &gltf::animation::Channel<'_>, times: Vec<f32>, values: Vec<T>) -> Result<Track<T>, String> {
    let interpolation = channel.sampler().interpolation();
    let per_key = if interpolation == Interpolation::CubicSpline { 3 } else { 1 };
    if values.len() != times.len() * per_key {
        return Err(format!("{} values for {} keys ({interpolation:?})", values.len(), times.len()));
    }
    Ok(Track { times, values, interpolation })
}

/// What the gltf crate's readers assume (and would panic or misread on otherwise): a dense accessor of
/// the expected shape whose data lies inside the GLB's binary chunk.
fn check_accessor(
    accessor: &gltf::Accessor<'_>,
    blob: &[u8],
    dimensions: Dimensions,
    types: &[DataType],
) -> Result<(), String> {
    if accessor.sparse().is_some() {
        return Err("is sparse (not supported)".into());
    }
    if accessor.dimensions() != dimensions || !types.contains(&accessor.data_type()) {
        let (d, t) = (accessor.dimensions(), accessor.data_type());
        return Err(format!("is {d:?} of {t:?}, expected {dimensions:?} of {types:?}"));
    }
    let count = accessor.count();
    if count == 0 {
        return Err("is empty".into());
    }
    let view = accessor.view().ok_or("has no buffer view")?;
    if !matches!(view.buffer().source(), gltf::buffer::Source::Bin) {
        return Err("is in an external buffer (only the GLB's own is read)".into());
    }
    let size = accessor.size();
    let stride = view.stride().unwrap_or(size);
    let end = (count - 1).checked_mul(stride).and_then(|n| n.checked_add(accessor.offset() + size));
    if stride < size || end.is_none_or(|end| end > view.length()) {
        return Err("does not fit its buffer view".into());
    }
    if view.offset().checked_add(view.length()).is_none_or(|end| end > blob.len()) {
        return Err("lies beyond the binary chunk".into());
    }
    Ok(())
}

/// The GLB's own binary chunk; external buffers are not read.
fn bin_only<'s>(buffer: gltf::Buffer<'_>, blob: &'s [u8]) -> Option<&'s [u8]> {
    match buffer.source() {
        gltf::buffer::Source::Bin => Some(blob),
        gltf::buffer::Source::Uri(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(interpolation: Interpolation, values: Vec<Vec3>) -> Track<Vec3> {
        Track { times: vec![0.0, 1.0, 3.0], values, interpolation }
    }

    #[test]
    fn samples_follow_the_gltf_interpolations() {
        let keys = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        let linear = track(Interpolation::Linear, keys.clone());
        assert_eq!(linear.sample(-1.0), Vec3::ZERO);
        assert_eq!(linear.sample(0.5), Vec3::X * 0.5);
        assert!(linear.sample(2.0).abs_diff_eq(Vec3::new(0.5, 0.5, 0.0), 1e-6));
        assert_eq!(linear.sample(9.0), Vec3::Y);
        let step = track(Interpolation::Step, keys);
        assert_eq!((step.sample(0.99), step.sample(1.0), step.sample(2.9)), (Vec3::ZERO, Vec3::X, Vec3::X));
        // Zero tangents: the keys themselves, and a smoothstep between them.
        let z = Vec3::ZERO;
        let cubic = track(Interpolation::CubicSpline, vec![z, z, z, z, Vec3::X, z, z, Vec3::Y, z]);
        assert_eq!((cubic.sample(0.0), cubic.sample(1.0), cubic.sample(3.0)), (z, Vec3::X, Vec3::Y));
        assert!(cubic.sample(0.25).abs_diff_eq(Vec3::X * 0.15625, 1e-6));
    }

    #[test]
    fn rotations_interpolate_the_short_way() {
        let a = Quat::from_rotation_y(0.2);
        let b = -Quat::from_rotation_y(0.4);
        let t = Track { times: vec![0.0, 1.0], values: vec![a, b], interpolation: Interpolation::Linear };
        assert!(t.sample(0.5).angle_between(Quat::from_rotation_y(0.3)) < 1e-5);
        assert_eq!(key_times([vec![0.0, 1.0], vec![0.5, 1.0 + 1e-8]].iter()), vec![0.0, 0.5, 1.0]);
    }
}
