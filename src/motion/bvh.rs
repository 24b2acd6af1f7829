//! BVH (Biovision hierarchy) import: HIERARCHY with ROOT / JOINT / End Site, OFFSET, CHANNELS with any
//! subset and order of the six channels on any joint, MOTION with Frames / Frame Time and one line per frame.
//!
//! Conventions, as the format is commonly read (Blender, MotionBuilder):
//! - rotation channels listed left to right are intrinsic rotations: R = R_first * R_second * R_third;
//! - a position channel replaces that component of the joint's OFFSET (Bandai-Namco writes all six
//!   channels on every joint, with position values equal to the offsets except on the moving Hips);
//! - several ROOT blocks are accepted (each starts a tree); joints come in file order, parents first.

use std::path::Path;

use glam::{Quat, Vec3};

use super::{
    error::MotionError,
    load::{file_label, file_stem, read_text},
    source::{SourceClip, SourceFormat, SourceJoint, SourceSkeleton},
};

/// A human is 1-2 m tall: a first-frame pose more than this many file units across is taken to be in
/// centimetres (see [`detect_unit_scale`]).
pub const CENTIMETRE_THRESHOLD: f32 = 10.0;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Channel {
    Position(usize),
    Rotation(usize),
}

impl Channel {
    fn parse(s: &str) -> Option<Channel> {
        let axis = match s.as_bytes().first()? {
            b'X' | b'x' => 0,
            b'Y' | b'y' => 1,
            b'Z' | b'z' => 2,
            _ => return None,
        };
        match s[1..].to_ascii_lowercase().as_str() {
            "position" => Some(Channel::Position(axis)),
            "rotation" => Some(Channel::Rotation(axis)),
            _ => None,
        }
    }
}

/// Parse BVH text; `name` names the clip and the errors; lengths are multiplied by `unit_scale`
/// (metres per file unit: 0.01 for centimetres).
pub fn parse_bvh(text: &str, name: &str, unit_scale: f32) -> Result<SourceClip, MotionError> {
    let mut clip = parse_in_file_units(text, name, name)?;
    apply_scale(&mut clip, name, unit_scale)?;
    Ok(clip)
}

/// Load a BVH file, detecting its unit with [`detect_unit_scale`].
pub fn load_bvh(path: impl AsRef<Path>) -> Result<SourceClip, MotionError> {
    load_bvh_with_scale(path, None)
}

/// Load a BVH file; `unit_scale` (metres per file unit) overrides the detection when given.
pub fn load_bvh_with_scale(path: impl AsRef<Path>, unit_scale: Option<f32>) -> Result<SourceClip, MotionError> {
    let path = path.as_ref();
    from_text(&read_text(path)?, &file_stem(path), &file_label(path), unit_scale)
}

/// BVH text named `name`, errors naming `file`; `unit_scale` overrides the unit detection when given.
pub(crate) fn from_text(
    text: &str,
    name: &str,
    file: &str,
    unit_scale: Option<f32>,
) -> Result<SourceClip, MotionError> {
    let mut clip = parse_in_file_units(text, name, file)?;
    let scale = unit_scale.unwrap_or_else(|| detect_unit_scale(&clip));
    apply_scale(&mut clip, file, scale)?;
    Ok(clip)
}

/// Metres per file unit of a clip still in file units. The rule: take the first frame's joint positions
/// (without root joints, which may sit far from the body, as Bandai's fixed joint_Root does) and the
/// largest side of their bounding box; a human is 1-2 m, so more than [`CENTIMETRE_THRESHOLD`] units
/// means centimetres (0.01), otherwise metres (1.0). A skeleton under 10 cm in centimetres would be
/// misread: pass the scale explicitly for such files.
pub fn detect_unit_scale(clip: &SourceClip) -> f32 {
    if clip.frame_count() == 0 {
        return 1.0;
    }
    let positions = clip.joint_positions(0);
    let body: Vec<_> = clip.skeleton.joints.iter().zip(&positions).filter(|(j, _)| j.parent.is_some()).collect();
    let points: Vec<Vec3> =
        if body.is_empty() { positions.clone() } else { body.into_iter().map(|(_, p)| *p).collect() };
    let (lo, hi) =
        points.iter().fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    if (hi - lo).max_element() > CENTIMETRE_THRESHOLD { 0.01 } else { 1.0 }
}

fn apply_scale(clip: &mut SourceClip, file: &str, scale: f32) -> Result<(), MotionError> {
    if !(scale.is_finite() && scale > 0.0) {
        return Err(MotionError::invalid(file, format!("unit scale {scale} is not a positive number")));
    }
    clip.scale_lengths(scale);
    clip.validate()
}

struct Token<'a> {
    text: &'a str,
    line: usize,
}

enum Open {
    Joint(usize),
    EndSite(usize),
}

struct Hierarchy {
    joints: Vec<SourceJoint>,
    channels: Vec<Vec<Channel>>,
}

fn parse_in_file_units(text: &str, name: &str, file: &str) -> Result<SourceClip, MotionError> {
    let lines: Vec<&str> = text.lines().collect();
    let motion_at = lines
        .iter()
        .position(|l| l.split_whitespace().next() == Some("MOTION"))
        .ok_or_else(|| MotionError::parse(file, lines.len(), "no MOTION section (is the file truncated?)"))?;
    let tokens: Vec<Token<'_>> = lines[..motion_at]
        .iter()
        .enumerate()
        .flat_map(|(i, l)| l.split_whitespace().map(move |t| Token { text: t, line: i + 1 }))
        .collect();
    let hierarchy = parse_hierarchy(&tokens, file, motion_at + 1)?;
    let (fps, values) = parse_motion(&lines, motion_at + 1, &hierarchy, file)?;

    let mut translations = Vec::with_capacity(values.len());
    let mut rotations = Vec::with_capacity(values.len());
    for frame in &values {
        let mut at = 0;
        let mut t = Vec::with_capacity(hierarchy.joints.len());
        let mut r = Vec::with_capacity(hierarchy.joints.len());
        for (joint, channels) in hierarchy.joints.iter().zip(&hierarchy.channels) {
            let mut pos = joint.offset;
            let mut rot = Quat::IDENTITY;
            for c in channels {
                let v = frame[at];
                at += 1;
                match *c {
                    Channel::Position(a) => pos[a] = v,
                    Channel::Rotation(a) => rot *= Quat::from_axis_angle(Vec3::AXES[a], v.to_radians()),
                }
            }
            t.push(pos);
            r.push(rot.normalize());
        }
        translations.push(t);
        rotations.push(r);
    }
    Ok(SourceClip {
        name: name.to_owned(),
        format: SourceFormat::Bvh,
        skeleton: SourceSkeleton { joints: hierarchy.joints },
        fps,
        translations,
        rotations,
    })
}

fn parse_hierarchy(tokens: &[Token<'_>], file: &str, motion_line: usize) -> Result<Hierarchy, MotionError> {
    let mut it = tokens.iter();
    match it.next() {
        Some(t) if t.text == "HIERARCHY" => {}
        Some(t) => return Err(MotionError::parse(file, t.line, format!("expected HIERARCHY, found '{}'", t.text))),
        None => return Err(MotionError::parse(file, motion_line, "expected HIERARCHY before MOTION")),
    }
    let mut h = Hierarchy { joints: Vec::new(), channels: Vec::new() };
    let mut open: Vec<Open> = Vec::new();
    let last_line = tokens.last().map_or(motion_line, |t| t.line);
    while let Some(tok) = it.next() {
        match tok.text {
            "ROOT" | "JOINT" => {
                let parent = match (tok.text, open.last()) {
                    ("ROOT", None) => None,
                    ("JOINT", Some(Open::Joint(p))) => Some(*p),
                    ("ROOT", Some(_)) => return Err(MotionError::parse(file, tok.line, "ROOT inside another joint")),
                    ("JOINT", None) => return Err(MotionError::parse(file, tok.line, "JOINT outside any ROOT")),
                    _ => return Err(MotionError::parse(file, tok.line, "JOINT inside an End Site")),
                };
                let name = next_token(&mut it, file, "a joint name", tok)?;
                let brace = next_token(&mut it, file, "'{'", name)?;
                if brace.text != "{" {
                    return Err(MotionError::parse(file, brace.line, format!("expected '{{', found '{}'", brace.text)));
                }
                if h.joints.iter().any(|j| j.name == name.text) {
                    return Err(MotionError::parse(
                        file,
                        name.line,
                        format!("joint '{}' is declared twice", name.text),
                    ));
                }
                h.joints.push(SourceJoint { name: name.text.to_owned(), parent, offset: Vec3::ZERO, end_site: None });
                h.channels.push(Vec::new());
                open.push(Open::Joint(h.joints.len() - 1));
            }
            "End" => {
                let site = next_token(&mut it, file, "'Site'", tok)?;
                let brace = next_token(&mut it, file, "'{'", site)?;
                if site.text != "Site" || brace.text != "{" {
                    return Err(MotionError::parse(file, tok.line, "expected 'End Site {'"));
                }
                let Some(Open::Joint(owner)) = open.last() else {
                    return Err(MotionError::parse(file, tok.line, "End Site outside a joint"));
                };
                if h.joints[*owner].end_site.is_some() {
                    return Err(MotionError::parse(file, tok.line, "a second End Site in one joint"));
                }
                let owner = *owner;
                // Marks the end site present; its OFFSET fills it in.
                h.joints[owner].end_site = Some(Vec3::ZERO);
                open.push(Open::EndSite(owner));
            }
            "OFFSET" => {
                let mut v = Vec3::ZERO;
                for a in 0..3 {
                    let t = next_token(&mut it, file, "three OFFSET numbers", tok)?;
                    v[a] = number(t, file)?;
                }
                match open.last() {
                    Some(Open::Joint(j)) => h.joints[*j].offset = v,
                    Some(Open::EndSite(j)) => h.joints[*j].end_site = Some(v),
                    None => return Err(MotionError::parse(file, tok.line, "OFFSET outside a joint")),
                }
            }
            "CHANNELS" => {
                let Some(Open::Joint(j)) = open.last() else {
                    return Err(MotionError::parse(file, tok.line, "CHANNELS outside a joint"));
                };
                let j = *j;
                let n = next_token(&mut it, file, "a channel count", tok)?;
                let count: usize = n.text.parse().map_err(|_| {
                    MotionError::parse(file, n.line, format!("channel count '{}' is not a number", n.text))
                })?;
                if count > 6 {
                    return Err(MotionError::parse(file, n.line, format!("{count} channels on one joint (at most 6)")));
                }
                let mut channels = Vec::with_capacity(count);
                for _ in 0..count {
                    let c = next_token(&mut it, file, "a channel name", n)?;
                    let ch = Channel::parse(c.text)
                        .ok_or_else(|| MotionError::parse(file, c.line, format!("unknown channel '{}'", c.text)))?;
                    channels.push(ch);
                }
                h.channels[j] = channels;
            }
            "}" => {
                if open.pop().is_none() {
                    return Err(MotionError::parse(file, tok.line, "'}' without a matching '{'"));
                }
            }
            other => return Err(MotionError::parse(file, tok.line, format!("unexpected '{other}' in HIERARCHY"))),
        }
    }
    if !open.is_empty() {
        return Err(MotionError::parse(file, last_line, format!("{} unclosed '{{' before MOTION", open.len())));
    }
    if h.joints.is_empty() {
        return Err(MotionError::Empty { file: file.to_owned(), what: "joints in HIERARCHY".into() });
    }
    Ok(h)
}

fn next_token<'t, 'a>(
    it: &mut std::slice::Iter<'t, Token<'a>>,
    file: &str,
    what: &str,
    after: &Token<'_>,
) -> Result<&'t Token<'a>, MotionError> {
    it.next().ok_or_else(|| MotionError::parse(file, after.line, format!("expected {what} after '{}'", after.text)))
}

fn number(t: &Token<'_>, file: &str) -> Result<f32, MotionError> {
    match t.text.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(MotionError::parse(file, t.line, format!("'{}' is not a finite number", t.text))),
        Err(_) => Err(MotionError::parse(file, t.line, format!("'{}' is not a number", t.text))),
    }
}

/// The frame rate and each frame's channel values, checked for count and finiteness.
fn parse_motion(lines: &[&str], first: usize, h: &Hierarchy, file: &str) -> Result<(f32, Vec<Vec<f32>>), MotionError> {
    let mut rest = lines.iter().enumerate().skip(first).map(|(i, l)| (i + 1, l.trim())).filter(|(_, l)| !l.is_empty());
    let (line, frames_line) = rest.next().ok_or_else(|| MotionError::parse(file, first, "MOTION without 'Frames:'"))?;
    let frames: usize = frames_line
        .strip_prefix("Frames:")
        .and_then(|v| v.trim().parse().ok())
        .ok_or_else(|| MotionError::parse(file, line, format!("expected 'Frames: <count>', found '{frames_line}'")))?;
    let (line, time_line) = rest.next().ok_or_else(|| MotionError::parse(file, line, "no 'Frame Time:' line"))?;
    let frame_time: f32 = time_line
        .strip_prefix("Frame Time:")
        .and_then(|v| v.trim().parse().ok())
        .filter(|t: &f32| super::source::FPS_RANGE.contains(&(1.0 / t)))
        .ok_or_else(|| {
            MotionError::parse(
                file,
                line,
                format!("expected 'Frame Time: <seconds>' of 0.001 to 1 (1 to 1000 fps), found '{time_line}'"),
            )
        })?;
    if frames == 0 {
        return Err(MotionError::Empty { file: file.to_owned(), what: "frames (Frames: 0)".into() });
    }
    let expected: usize = h.channels.iter().map(Vec::len).sum();
    let names: Vec<(usize, Channel)> =
        h.channels.iter().enumerate().flat_map(|(j, cs)| cs.iter().map(move |c| (j, *c))).collect();
    // The declared count is untrusted: reserve no more than the lines that are there.
    let mut values = Vec::with_capacity(frames.min(lines.len()));
    let mut last = line;
    for (line, text) in rest.by_ref().take(frames) {
        last = line;
        let frame = values.len();
        let mut row = Vec::with_capacity(expected);
        for tok in text.split_whitespace() {
            let v: f32 = tok
                .parse()
                .map_err(|_| MotionError::parse(file, line, format!("frame {frame}: '{tok}' is not a number")))?;
            if !v.is_finite() {
                let (j, c) = names.get(row.len()).copied().unwrap_or((0, Channel::Position(0)));
                let what = format!("channel {} ({} {:?})", row.len(), h.joints[j].name, c);
                return Err(MotionError::NonFinite { file: file.to_owned(), frame, line: Some(line), what });
            }
            row.push(v);
        }
        if row.len() != expected {
            return Err(MotionError::ChannelCount {
                file: file.to_owned(),
                frame,
                line: Some(line),
                expected,
                found: row.len(),
            });
        }
        values.push(row);
    }
    if values.len() < frames {
        return Err(MotionError::parse(
            file,
            last,
            format!("'Frames: {frames}' but only {} frame lines follow (is the file truncated?)", values.len()),
        ));
    }
    let extra = rest.count();
    if extra > 0 {
        log::warn!("{file}: {extra} lines after the {frames} declared frames were ignored");
    }
    Ok((1.0 / frame_time, values))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::EulerRot;

    const TINY: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
  JOINT Leg
  {
    OFFSET 0 -50 0
    CHANNELS 2 Xrotation Yposition
  }
}
MOTION
Frames: 2
Frame Time: 0.5
0 100 0 0 0 0 0 0 0 0 -40
1 100 0 90 0 0 30 40 50 90 -45
";

    #[test]
    fn a_frame_rate_no_capture_has_is_refused() {
        // 1e-30 s a frame once asked the resampler for 10^15 frames (an allocation abort).
        for bad in ["1e-30", "0", "-0.5", "nan", "30"] {
            let text = TINY.replace("Frame Time: 0.5", &format!("Frame Time: {bad}"));
            let e = parse_bvh(&text, "tiny", 0.01).unwrap_err().to_string();
            assert!(e.contains("1 to 1000 fps"), "{bad}: {e}");
        }
    }

    #[test]
    fn parses_a_tiny_file() {
        let clip = parse_bvh(TINY, "tiny", 0.01).unwrap();
        assert_eq!(clip.skeleton.joints.len(), 3);
        assert_eq!(clip.frame_count(), 2);
        assert!((clip.fps - 2.0).abs() < 1e-6);
        assert!(clip.skeleton.joints[1].end_site.unwrap().abs_diff_eq(Vec3::new(0.0, 0.05, 0.0), 1e-7));
        let p = clip.joint_positions(0);
        assert!(p[0].abs_diff_eq(Vec3::new(0.0, 1.0, 0.0), 1e-6));
        assert!(p[1].abs_diff_eq(Vec3::new(0.0, 1.1, 0.0), 1e-6));
        // Yposition replaces the offset's y.
        assert!(p[2].abs_diff_eq(Vec3::new(0.0, 0.6, 0.0), 1e-6), "{p:?}");
        // Frame 1: the root turns 90 degrees about Z, so Spine (+Y) points along -X.
        let p = clip.joint_positions(1);
        assert!(p[1].abs_diff_eq(Vec3::new(0.01 - 0.1, 1.0, 0.0), 1e-5), "{p:?}");
    }

    #[test]
    fn rotation_channels_are_intrinsic_in_listed_order() {
        let clip = parse_bvh(TINY, "tiny", 0.01).unwrap();
        let (z, x, y) = (30f32.to_radians(), 40f32.to_radians(), 50f32.to_radians());
        let expected = Quat::from_rotation_z(z) * Quat::from_rotation_x(x) * Quat::from_rotation_y(y);
        assert!(clip.rotations[1][1].abs_diff_eq(expected, 1e-6));
        assert!(clip.rotations[1][1].abs_diff_eq(Quat::from_euler(EulerRot::ZXY, z, x, y), 1e-6));
    }

    #[test]
    fn detects_centimetres() {
        let cm = parse_bvh(TINY, "tiny", 1.0).unwrap();
        assert_eq!(detect_unit_scale(&cm), 0.01);
        let mut m = cm.clone();
        m.scale_lengths(0.01);
        assert_eq!(detect_unit_scale(&m), 1.0);
    }

    #[test]
    fn truncated_file_is_an_error() {
        let cut = &TINY[..TINY.find("JOINT Leg").unwrap()];
        let e = parse_bvh(cut, "cut", 1.0).unwrap_err();
        assert!(e.to_string().contains("MOTION"), "{e}");
        let e = parse_bvh(&format!("{cut}MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 0 0 0 0 0 0\n"), "cut", 1.0);
        assert!(e.unwrap_err().to_string().contains("unclosed"));
        let no_frames = TINY.replace("1 100 0 90 0 0 30 40 50 90 -45\n", "");
        let e = parse_bvh(&no_frames, "t", 1.0).unwrap_err();
        assert!(e.to_string().contains("truncated"), "{e}");
        let e = parse_bvh(&TINY.replace("Frames: 2", "Frames: 0"), "t", 1.0).unwrap_err();
        assert!(matches!(e, MotionError::Empty { .. }), "{e}");
    }

    #[test]
    fn wrong_channel_count_names_the_frame_and_line() {
        let bad = TINY.replace("1 100 0 90 0 0 30 40 50 90 -45", "1 100 0 90 0 0 30 40 50 90");
        match parse_bvh(&bad, "bad", 1.0) {
            Err(MotionError::ChannelCount { frame: 1, line: Some(25), expected: 11, found: 10, .. }) => {}
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn non_numbers_and_nan_are_errors() {
        let e = parse_bvh(&TINY.replace("0 100 0 0", "0 abc 0 0"), "t", 1.0).unwrap_err();
        assert!(matches!(e, MotionError::Parse { line: 24, .. }), "{e}");
        let e = parse_bvh(&TINY.replace("0 100 0 0", "0 NaN 0 0"), "t", 1.0).unwrap_err();
        assert!(matches!(e, MotionError::NonFinite { frame: 0, .. }), "{e}");
        assert!(e.to_string().contains("Hips"), "{e}");
        let e = parse_bvh(&TINY.replace("OFFSET 0 10 0", "OFFSET 0 x 0"), "t", 1.0).unwrap_err();
        assert!(matches!(e, MotionError::Parse { line: 8, .. }), "{e}");
        let e = parse_bvh(&TINY.replace("Frame Time: 0.5", "Frame Time: -1"), "t", 1.0).unwrap_err();
        assert!(e.to_string().contains("Frame Time"), "{e}");
        let e =
            parse_bvh(&TINY.replace("Zrotation Xrotation Yrotation\n", "Zrotation Xrotation Wrotation\n"), "t", 1.0);
        assert!(e.unwrap_err().to_string().contains("Wrotation"));
        assert!(parse_bvh("", "empty", 1.0).is_err());
        assert!(parse_bvh("HIERARCHY\nMOTION\nFrames: 1\nFrame Time: 0.1\n\n", "t", 1.0).is_err());
    }
}
