//! Acclaim ASF (skeleton) + AMC (motion) import, as written by Vicon for CMU and HDM05.
//!
//! Forward kinematics follow the CMU/Acclaim convention: per bone, C = Euler(axis) in the axis order
//! given ("XYZ": R = Rz·Ry·Rx, rotating about the static X axis first), M = the AMC dof values composed
//! the same way in the dof order given ("rx ry rz": x first, then y, then z, static axes), the global
//! rotation L = L_parent · C · M · C⁻¹, and the bone end = bone start + L · (direction · length).
//! The root is the same with C = Euler(orientation) in the :root axis order.
//!
//! Mapping to [`SourceClip`]: one joint per bone at the bone's START (the parent bone's end), plus the
//! joint `root` first; joint rest frames are world-aligned, so a joint's local rotation is
//! L_parent⁻¹ · L = C · M · C⁻¹, its offset is the parent bone's direction · length (zero for bones
//! that hang off the root), and a leaf bone's end is its `end_site`. `root` carries the AMC root
//! translation (absolute, as FULLY-SPECIFIED files store it; the ASF :root position is its rest value
//! and fills any translation the :root order does not animate).
//!
//! Units: metres = value × (1 / `:units length`) × 0.0254 (for HDM05's length 0.45 as its README says;
//! `length` defaults to 1.0, i.e. inches). Angles are degrees unless the ASF says `angle rad`; an AMC
//! `:RADIANS` / `:DEGREES` header line overrides that for the motion. Translation dofs on bones other
//! than the root and the `l` (stretch) dof are read and ignored: no CMU or HDM05 file uses them.

use std::{collections::HashMap, path::Path};

use glam::{Quat, Vec3};

use super::{
    error::MotionError,
    load::{file_label, file_stem, read_text},
    source::{SourceClip, SourceFormat, SourceJoint, SourceSkeleton},
};

/// The frame rate used when a file name does not give one: 120 fps, the rate of HDM05 and of CMU.
pub const DEFAULT_FPS: f32 = 120.0;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dof {
    Tx,
    Ty,
    Tz,
    Rx,
    Ry,
    Rz,
    /// Bone stretch; read and ignored.
    L,
}

impl Dof {
    fn parse(s: &str) -> Option<Dof> {
        Some(match s.to_ascii_lowercase().as_str() {
            "tx" => Dof::Tx,
            "ty" => Dof::Ty,
            "tz" => Dof::Tz,
            "rx" => Dof::Rx,
            "ry" => Dof::Ry,
            "rz" => Dof::Rz,
            "l" => Dof::L,
            _ => return None,
        })
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct AsfBone {
    pub name: String,
    /// Unit vector, in the ASF's (world) axes at rest.
    pub direction: Vec3,
    /// In ASF length units.
    pub length: f32,
    /// The `axis` angles about x, y, z, in radians.
    pub axis: Vec3,
    /// The `axis` order, first-applied axis first (0 = x).
    pub axis_order: [usize; 3],
    /// The AMC value order of this bone.
    pub dofs: Vec<Dof>,
    /// Index of the parent bone; `None` when it hangs off the root.
    pub parent: Option<usize>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct AsfSkeleton {
    pub name: String,
    /// Metres per ASF length unit: 0.0254 / `:units length`.
    pub metres_per_unit: f32,
    /// Whether angles are in degrees (`:units angle deg`, the default).
    pub degrees: bool,
    pub root_order: Vec<Dof>,
    pub root_axis_order: [usize; 3],
    /// ASF length units.
    pub root_position: Vec3,
    /// Radians.
    pub root_orientation: Vec3,
    /// Parents first (depth first from the root, children in :hierarchy order).
    pub bones: Vec<AsfBone>,
}

impl AsfSkeleton {
    pub fn bone(&self, name: &str) -> Option<usize> {
        self.bones.iter().position(|b| b.name == name)
    }
}

/// The rotation of angles (x, y, z) applied about static axes in `order`, first axis first.
fn euler_static(angles: Vec3, order: [usize; 3]) -> Quat {
    order.iter().fold(Quat::IDENTITY, |q, &a| Quat::from_axis_angle(Vec3::AXES[a], angles[a]) * q)
}

fn parse_order(s: &str) -> Option<[usize; 3]> {
    let axes: Vec<usize> = s
        .chars()
        .map(|c| match c.to_ascii_uppercase() {
            'X' => Some(0),
            'Y' => Some(1),
            'Z' => Some(2),
            _ => None,
        })
        .collect::<Option<_>>()?;
    match axes[..] {
        [a, b, c] if a != b && b != c && a != c => Some([a, b, c]),
        _ => None,
    }
}

struct Line<'a> {
    no: usize,
    words: Vec<&'a str>,
}

fn numbers<const N: usize>(l: &Line<'_>, from: usize, file: &str) -> Result<[f32; N], MotionError> {
    let mut out = [0.0; N];
    for (k, v) in out.iter_mut().enumerate() {
        let w = l
            .words
            .get(from + k)
            .ok_or_else(|| MotionError::parse(file, l.no, format!("'{}' needs {N} numbers", l.words[0])))?;
        *v = w.parse::<f32>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
            MotionError::parse(file, l.no, format!("'{w}' is not a finite number (in '{}')", l.words[0]))
        })?;
    }
    Ok(out)
}

/// Parse an ASF skeleton; `file` names the errors.
pub fn parse_asf(text: &str, file: &str) -> Result<AsfSkeleton, MotionError> {
    // Group lines by section; '#' starts a comment.
    let mut sections: HashMap<String, Vec<Line<'_>>> = HashMap::new();
    let mut current: Option<String> = None;
    let mut name = String::new();
    for (i, raw) in text.lines().enumerate() {
        let words: Vec<&str> = raw.split('#').next().unwrap_or("").split_whitespace().collect();
        let Some(first) = words.first() else { continue };
        if let Some(section) = first.strip_prefix(':') {
            let section = section.to_ascii_lowercase();
            if section == "name" {
                name = words[1..].join(" ");
            }
            sections.entry(section.clone()).or_default();
            current = Some(section);
        } else if let Some(s) = &current {
            sections.entry(s.clone()).or_default().push(Line { no: i + 1, words });
        }
    }
    let need = |s: &str| {
        sections.get(s).ok_or_else(|| MotionError::MissingSection { file: file.to_owned(), section: format!(":{s}") })
    };
    let (root, bonedata, hierarchy) = (need("root")?, need("bonedata")?, need("hierarchy")?);

    let mut length_unit = 1.0f32;
    let mut degrees = true;
    for l in sections.get("units").map(Vec::as_slice).unwrap_or(&[]) {
        match (l.words[0], l.words.get(1)) {
            ("length", _) => length_unit = numbers::<1>(l, 1, file)?[0],
            ("angle", Some(a)) if a.eq_ignore_ascii_case("deg") => degrees = true,
            ("angle", Some(a)) if a.eq_ignore_ascii_case("rad") => degrees = false,
            ("angle", _) => return Err(MotionError::parse(file, l.no, "angle unit must be 'deg' or 'rad'")),
            _ => {}
        }
    }
    if length_unit <= 0.0 {
        return Err(MotionError::invalid(file, format!(":units length {length_unit} is not positive")));
    }
    let angle = |v: Vec3| if degrees { v * std::f32::consts::PI / 180.0 } else { v };

    let mut root_order = vec![Dof::Tx, Dof::Ty, Dof::Tz, Dof::Rx, Dof::Ry, Dof::Rz];
    let mut root_axis_order = [0, 1, 2];
    let (mut root_position, mut root_orientation) = (Vec3::ZERO, Vec3::ZERO);
    for l in root {
        match l.words[0] {
            "order" => {
                root_order = l.words[1..]
                    .iter()
                    .map(|w| {
                        Dof::parse(w).ok_or_else(|| MotionError::parse(file, l.no, format!("unknown root dof '{w}'")))
                    })
                    .collect::<Result<_, _>>()?;
            }
            "axis" => {
                let w = l.words.get(1).copied().unwrap_or("");
                root_axis_order = parse_order(w).ok_or_else(|| {
                    MotionError::parse(file, l.no, format!("root axis '{w}' is not an order like XYZ"))
                })?;
            }
            "position" => root_position = Vec3::from(numbers::<3>(l, 1, file)?),
            "orientation" => root_orientation = angle(Vec3::from(numbers::<3>(l, 1, file)?)),
            _ => {}
        }
    }

    let bones = parse_bonedata(bonedata, file, &angle)?;
    let bones = link_hierarchy(bones, hierarchy, file)?;
    Ok(AsfSkeleton {
        name,
        metres_per_unit: 0.0254 / length_unit,
        degrees,
        root_order,
        root_axis_order,
        root_position,
        root_orientation,
        bones,
    })
}

/// A bone between `begin` and `end`: what it has said so far.
#[derive(Default)]
struct OpenBone {
    begin: usize,
    name: Option<String>,
    direction: Option<Vec3>,
    length: Option<f32>,
    axis: Vec3,
    axis_order: Option<[usize; 3]>,
    dofs: Vec<Dof>,
}

impl OpenBone {
    fn finish(self, file: &str) -> Result<AsfBone, MotionError> {
        let missing = |what: &str| MotionError::parse(file, self.begin, format!("bone without {what}"));
        let direction = self.direction.ok_or_else(|| missing("a direction"))?;
        Ok(AsfBone {
            name: self.name.clone().ok_or_else(|| missing("a name"))?,
            // The spec defines a unit vector; files round it.
            direction: direction.try_normalize().unwrap_or(Vec3::ZERO),
            length: self.length.ok_or_else(|| missing("a length"))?,
            axis: self.axis,
            axis_order: self.axis_order.unwrap_or([0, 1, 2]),
            dofs: self.dofs,
            parent: None,
        })
    }
}

fn parse_bonedata(lines: &[Line<'_>], file: &str, angle: &dyn Fn(Vec3) -> Vec3) -> Result<Vec<AsfBone>, MotionError> {
    let mut bones: Vec<AsfBone> = Vec::new();
    let mut open: Option<OpenBone> = None;
    for l in lines {
        let key = l.words[0];
        if key == "begin" {
            if open.is_some() {
                return Err(MotionError::parse(file, l.no, "'begin' inside a bone (missing 'end')"));
            }
            open = Some(OpenBone { begin: l.no, ..Default::default() });
            continue;
        }
        let Some(bone) = open.as_mut() else {
            return Err(MotionError::parse(file, l.no, format!("'{key}' outside a begin/end bone")));
        };
        match key {
            "end" => {
                let begin = bone.begin;
                let bone = open.take().map(|b| b.finish(file)).transpose()?;
                if let Some(bone) = bone {
                    if bones.iter().any(|b| b.name == bone.name) {
                        return Err(MotionError::parse(file, begin, format!("bone '{}' is declared twice", bone.name)));
                    }
                    bones.push(bone);
                }
            }
            "name" => {
                let n = l.words.get(1).ok_or_else(|| MotionError::parse(file, l.no, "'name' without a name"))?;
                bone.name = Some((*n).to_owned());
            }
            "direction" => bone.direction = Some(Vec3::from(numbers::<3>(l, 1, file)?)),
            "length" => bone.length = Some(numbers::<1>(l, 1, file)?[0]),
            "axis" => {
                bone.axis = angle(Vec3::from(numbers::<3>(l, 1, file)?));
                let w = l.words.get(4).copied().unwrap_or("XYZ");
                bone.axis_order = Some(
                    parse_order(w)
                        .ok_or_else(|| MotionError::parse(file, l.no, format!("axis order '{w}' is not like XYZ")))?,
                );
            }
            "dof" => {
                bone.dofs = l.words[1..]
                    .iter()
                    .map(|w| Dof::parse(w).ok_or_else(|| MotionError::parse(file, l.no, format!("unknown dof '{w}'"))))
                    .collect::<Result<_, _>>()?;
            }
            // id, limits and their continuation lines, bodymass, cofmass: not needed for kinematics.
            _ => {}
        }
    }
    if let Some(bone) = open {
        return Err(MotionError::parse(file, bone.begin, "bone without 'end' (is the file truncated?)"));
    }
    if bones.is_empty() {
        return Err(MotionError::Empty { file: file.to_owned(), what: "bones in :bonedata".into() });
    }
    Ok(bones)
}

/// Set parents from :hierarchy and order the bones depth first from the root.
fn link_hierarchy(bones: Vec<AsfBone>, lines: &[Line<'_>], file: &str) -> Result<Vec<AsfBone>, MotionError> {
    let index: HashMap<&str, usize> = bones.iter().enumerate().map(|(i, b)| (b.name.as_str(), i)).collect();
    // children[0] is the root's, children[i + 1] bone i's.
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); bones.len() + 1];
    let mut has_parent = vec![false; bones.len()];
    let lookup = |name: &str, line: usize| {
        index.get(name).copied().ok_or_else(|| MotionError::UnknownJoint {
            file: file.to_owned(),
            line,
            name: name.into(),
        })
    };
    for l in lines {
        if matches!(l.words[0], "begin" | "end") {
            continue;
        }
        let parent = if l.words[0] == "root" { 0 } else { lookup(l.words[0], l.no)? + 1 };
        for &child in &l.words[1..] {
            if child == "root" {
                return Err(MotionError::parse(file, l.no, "the root cannot be a child"));
            }
            let c = lookup(child, l.no)?;
            if std::mem::replace(&mut has_parent[c], true) {
                return Err(MotionError::parse(file, l.no, format!("bone '{child}' has a second parent")));
            }
            children[parent].push(c);
        }
    }
    // Depth first from the root; an explicit stack keeps deep chains off the call stack.
    let mut order: Vec<(usize, Option<usize>)> = Vec::with_capacity(bones.len());
    let mut stack: Vec<(usize, Option<usize>)> = children[0].iter().rev().map(|&c| (c, None)).collect();
    while let Some((b, parent)) = stack.pop() {
        let at = order.len();
        order.push((b, parent));
        stack.extend(children[b + 1].iter().rev().map(|&c| (c, Some(at))));
    }
    if order.len() != bones.len() {
        let reached: Vec<bool> = (0..bones.len()).map(|b| order.iter().any(|(o, _)| *o == b)).collect();
        let lost: Vec<&str> = (0..bones.len()).filter(|&b| !reached[b]).map(|b| bones[b].name.as_str()).collect();
        return Err(MotionError::invalid(
            file,
            format!("bones not reachable from the root in :hierarchy: {}", lost.join(", ")),
        ));
    }
    let mut bones: Vec<Option<AsfBone>> = bones.into_iter().map(Some).collect();
    Ok(order
        .into_iter()
        .map(|(b, parent)| {
            let mut bone = bones[b].take().unwrap_or_else(|| unreachable!("each bone is visited once"));
            bone.parent = parent;
            bone
        })
        .collect())
}

/// The frame rate in an HDM05 file name (`HDM_bd_squat1Reps_001_120` -> 120); `None` for other names,
/// whose rate the caller must know (CMU and HDM05 are both 120 fps: [`DEFAULT_FPS`]).
pub fn fps_from_name(stem: &str) -> Option<f32> {
    if !stem.starts_with("HDM_") {
        return None;
    }
    let fps: f32 = stem.rsplit('_').next()?.parse().ok()?;
    (fps > 0.0 && fps <= 1000.0).then_some(fps)
}

/// Parse AMC text against its skeleton; `name` names the clip and the errors.
pub fn parse_amc(text: &str, name: &str, asf: &AsfSkeleton, fps: f32) -> Result<SourceClip, MotionError> {
    parse_amc_labelled(text, name, name, asf, fps)
}

/// Load an ASF + AMC pair; the frame rate comes from an HDM05 name, else [`DEFAULT_FPS`].
pub fn load_amc(asf_path: impl AsRef<Path>, amc_path: impl AsRef<Path>) -> Result<SourceClip, MotionError> {
    load_amc_with_fps(asf_path, amc_path, None)
}

/// [`load_amc`] with the frame rate given (`None`: from the name, else [`DEFAULT_FPS`]).
pub fn load_amc_with_fps(
    asf_path: impl AsRef<Path>,
    amc_path: impl AsRef<Path>,
    fps: Option<f32>,
) -> Result<SourceClip, MotionError> {
    let (asf_path, amc_path) = (asf_path.as_ref(), amc_path.as_ref());
    let asf = parse_asf(&read_text(asf_path)?, &file_label(asf_path))?;
    let stem = file_stem(amc_path);
    let fps = fps.or_else(|| fps_from_name(&stem)).unwrap_or(DEFAULT_FPS);
    parse_amc_labelled(&read_text(amc_path)?, &stem, &file_label(amc_path), &asf, fps)
}

pub(crate) fn parse_amc_labelled(
    text: &str,
    name: &str,
    file: &str,
    asf: &AsfSkeleton,
    fps: f32,
) -> Result<SourceClip, MotionError> {
    if !super::source::FPS_RANGE.contains(&fps) {
        return Err(MotionError::invalid(file, format!("a frame rate of {fps} fps is not 1 to 1000 fps")));
    }
    let index: HashMap<&str, usize> = asf.bones.iter().enumerate().map(|(i, b)| (b.name.as_str(), i)).collect();
    let mut degrees = asf.degrees;
    // Per frame: the root's values, then each bone's, in dof order; zeros (rest) where a frame omits a bone.
    let mut frames: Vec<(Vec<f32>, Vec<Vec<f32>>)> = Vec::new();
    let blank = || (vec![0.0; asf.root_order.len()], asf.bones.iter().map(|b| vec![0.0; b.dofs.len()]).collect());
    let mut seen = vec![false; asf.bones.len() + 1];
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let words: Vec<&str> = raw.split_whitespace().collect();
        let Some(first) = words.first() else { continue };
        if first.starts_with('#') {
            continue;
        }
        if let Some(keyword) = first.strip_prefix(':') {
            match keyword.to_ascii_uppercase().as_str() {
                "DEGREES" => degrees = true,
                "RADIANS" => degrees = false,
                _ => {}
            }
            continue;
        }
        if words.len() == 1 && first.parse::<u64>().is_ok() {
            frames.push(blank());
            seen.iter_mut().for_each(|s| *s = false);
            continue;
        }
        let frame = frames.len().saturating_sub(1);
        let Some((root_values, bone_values)) = frames.last_mut() else {
            return Err(MotionError::parse(file, line, format!("'{first}' before the first frame number")));
        };
        let (slot, target) = if *first == "root" {
            (0, root_values)
        } else {
            let b = *index.get(first).ok_or_else(|| MotionError::UnknownJoint {
                file: file.to_owned(),
                line,
                name: (*first).to_owned(),
            })?;
            (b + 1, &mut bone_values[b])
        };
        if std::mem::replace(&mut seen[slot], true) {
            return Err(MotionError::parse(file, line, format!("'{first}' appears twice in frame {frame}")));
        }
        if words.len() - 1 != target.len() {
            return Err(MotionError::ChannelCount {
                file: file.to_owned(),
                frame,
                line: Some(line),
                expected: target.len(),
                found: words.len() - 1,
            });
        }
        for (v, w) in target.iter_mut().zip(&words[1..]) {
            *v = w.parse().map_err(|_| MotionError::parse(file, line, format!("'{w}' is not a number")))?;
            if !v.is_finite() {
                let what = format!("a value of '{first}'");
                return Err(MotionError::NonFinite { file: file.to_owned(), frame, line: Some(line), what });
            }
        }
    }
    if frames.is_empty() {
        return Err(MotionError::Empty { file: file.to_owned(), what: "frames".into() });
    }
    let clip = to_clip(asf, name, fps, degrees, &frames);
    clip.validate()?;
    Ok(clip)
}

fn to_clip(asf: &AsfSkeleton, name: &str, fps: f32, degrees: bool, frames: &[(Vec<f32>, Vec<Vec<f32>>)]) -> SourceClip {
    let s = asf.metres_per_unit;
    let to_rad = if degrees { std::f32::consts::PI / 180.0 } else { 1.0 };
    let mut joints =
        vec![SourceJoint { name: "root".into(), parent: None, offset: asf.root_position * s, end_site: None }];
    let mut is_parent = vec![false; asf.bones.len()];
    for b in &asf.bones {
        if let Some(p) = b.parent {
            is_parent[p] = true;
        }
    }
    for (i, b) in asf.bones.iter().enumerate() {
        let (parent, offset) = match b.parent {
            Some(p) => (p + 1, asf.bones[p].direction * asf.bones[p].length * s),
            None => (0, Vec3::ZERO),
        };
        let end_site = (!is_parent[i]).then(|| b.direction * b.length * s);
        joints.push(SourceJoint { name: b.name.clone(), parent: Some(parent), offset, end_site });
    }
    let c: Vec<Quat> = asf.bones.iter().map(|b| euler_static(b.axis, b.axis_order)).collect();
    let c_root = euler_static(asf.root_orientation, asf.root_axis_order);

    // Rotation dofs compose in the order listed, each about a static axis (later ones multiply on the left).
    let motion = |dofs: &[Dof], values: &[f32]| {
        dofs.iter().zip(values).fold(Quat::IDENTITY, |q, (d, v)| match d {
            Dof::Rx => Quat::from_rotation_x(v * to_rad) * q,
            Dof::Ry => Quat::from_rotation_y(v * to_rad) * q,
            Dof::Rz => Quat::from_rotation_z(v * to_rad) * q,
            _ => q,
        })
    };
    let mut translations = Vec::with_capacity(frames.len());
    let mut rotations = Vec::with_capacity(frames.len());
    for (root_values, bone_values) in frames {
        let mut root_t = asf.root_position;
        for (d, v) in asf.root_order.iter().zip(root_values) {
            match d {
                Dof::Tx => root_t.x = *v,
                Dof::Ty => root_t.y = *v,
                Dof::Tz => root_t.z = *v,
                _ => {}
            }
        }
        let mut t = Vec::with_capacity(joints.len());
        let mut r = Vec::with_capacity(joints.len());
        t.push(root_t * s);
        r.push((c_root * motion(&asf.root_order, root_values) * c_root.inverse()).normalize());
        for (i, b) in asf.bones.iter().enumerate() {
            t.push(joints[i + 1].offset);
            r.push((c[i] * motion(&b.dofs, &bone_values[i]) * c[i].inverse()).normalize());
        }
        translations.push(t);
        rotations.push(r);
    }
    SourceClip {
        name: name.to_owned(),
        format: SourceFormat::Amc,
        skeleton: SourceSkeleton { joints },
        fps,
        translations,
        rotations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // length 0.0254 makes one ASF unit one metre (the fixtures are shared with the fuzzing harness).
    const ASF: &str = include_str!("../../tests/fixtures/motion/tiny.asf");
    const AMC: &str = include_str!("../../tests/fixtures/motion/tiny.amc");

    #[test]
    fn parses_skeleton_and_units() {
        let asf = parse_asf(ASF, "t.asf").unwrap();
        assert_eq!(asf.name, "TEST");
        assert!((asf.metres_per_unit - 1.0).abs() < 1e-6);
        assert_eq!(asf.bones.len(), 3);
        assert_eq!(asf.bones[0].direction, Vec3::Y);
        assert_eq!(asf.bones[1].parent, Some(0));
        assert_eq!(asf.bones[2].dofs, vec![Dof::Rz, Dof::Rx]);
        let hdm = ASF.replace("length 0.0254", "length 0.45");
        let asf = parse_asf(&hdm, "t.asf").unwrap();
        assert!((asf.metres_per_unit - 0.0254 / 0.45).abs() < 1e-9);
    }

    #[test]
    fn forward_kinematics_follow_acclaim() {
        let asf = parse_asf(ASF, "t.asf").unwrap();
        let clip = parse_amc(AMC, "t", &asf, 120.0).unwrap();
        assert_eq!(clip.frame_count(), 2);
        let names: Vec<&str> = clip.skeleton.joints.iter().map(|j| j.name.as_str()).collect();
        assert_eq!(names, ["root", "up", "arm", "twist"]);
        let p = clip.joint_positions(0);
        assert!(p[1].abs_diff_eq(Vec3::Y, 1e-6) && p[2].abs_diff_eq(Vec3::new(0.0, 2.0, 0.0), 1e-6), "{p:?}");
        let e = clip.end_site_positions(0);
        assert!(e[0].1.abs_diff_eq(Vec3::new(0.5, 2.0, 0.0), 1e-6), "{e:?}");
        // Frame 2: root Ry 90, up Rx 90 (world x), arm Rz 90 inside its Rz 90 axis frame.
        let p = clip.joint_positions(1);
        assert!(p[2].abs_diff_eq(Vec3::new(1.0, 1.0, 0.0), 1e-5), "{p:?}");
        let e = clip.end_site_positions(1);
        assert!(e[0].1.abs_diff_eq(Vec3::new(1.5, 1.0, 0.0), 1e-5), "{e:?}");
        // "dof rz rx": z first, then x, both about static axes.
        let expected = Quat::from_rotation_x(90f32.to_radians()) * Quat::from_rotation_z(90f32.to_radians());
        assert!(clip.rotations[1][3].abs_diff_eq(expected, 1e-6));
    }

    #[test]
    fn fps_from_hdm05_names_only() {
        assert_eq!(fps_from_name("HDM_bd_squat1Reps_001_120"), Some(120.0));
        assert_eq!(fps_from_name("01_15"), None);
    }

    #[test]
    fn missing_sections_are_named() {
        for section in [":root", ":bonedata", ":hierarchy"] {
            let cut = ASF.replace(section, ":dropped");
            match parse_asf(&cut, "t.asf") {
                Err(MotionError::MissingSection { section: s, .. }) => assert_eq!(s, section),
                other => panic!("{section}: {other:?}"),
            }
        }
        let e = parse_asf(&ASF.replace("    up arm twist\n", "    up arm\n"), "t.asf").unwrap_err();
        assert!(e.to_string().contains("twist"), "{e}");
        let e = parse_asf(&ASF.replace("up arm twist", "up arm ghost"), "t.asf").unwrap_err();
        assert!(matches!(e, MotionError::UnknownJoint { line: 46, .. }), "{e}");
        let e = parse_asf(&ASF[..ASF.find("name twist").unwrap()], "t.asf").unwrap_err();
        assert!(matches!(e, MotionError::MissingSection { .. } | MotionError::Parse { .. }), "{e}");
        let e = parse_asf(&ASF.replace("length 0.5", "length x"), "t.asf").unwrap_err();
        assert!(matches!(e, MotionError::Parse { line: 31, .. }), "{e}");
    }

    #[test]
    fn malformed_amc_gives_clear_errors() {
        let asf = parse_asf(ASF, "t.asf").unwrap();
        let e = parse_amc(&AMC.replace("arm 90", "elbow 90"), "t", &asf, 120.0).unwrap_err();
        assert!(matches!(&e, MotionError::UnknownJoint { name, line: 12, .. } if name == "elbow"), "{e}");
        let e = parse_amc(&AMC.replace("up 90 0 0", "up 90 0"), "t", &asf, 120.0).unwrap_err();
        assert!(matches!(e, MotionError::ChannelCount { frame: 1, expected: 3, found: 2, .. }), "{e}");
        let e = parse_amc(&AMC.replace("up 90 0 0", "up 90 zero 0"), "t", &asf, 120.0).unwrap_err();
        assert!(matches!(e, MotionError::Parse { line: 11, .. }), "{e}");
        let e = parse_amc(&AMC.replace("up 90 0 0", "up 90 nan 0"), "t", &asf, 120.0).unwrap_err();
        assert!(matches!(e, MotionError::NonFinite { frame: 1, .. }), "{e}");
        let e = parse_amc(":FULLY-SPECIFIED\n:DEGREES\n", "t", &asf, 120.0).unwrap_err();
        assert!(matches!(e, MotionError::Empty { .. }), "{e}");
        let e = parse_amc(":DEGREES\nroot 0 0 0 0 0 0\n", "t", &asf, 120.0).unwrap_err();
        assert!(e.to_string().contains("before the first frame"), "{e}");
    }
}
