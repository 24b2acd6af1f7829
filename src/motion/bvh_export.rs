//! Any [`SourceClip`] as BVH text, in CENTIMETRES (what BVH viewers expect; [`super::bvh::load_bvh`]
//! detects it and reads metres back).
//!
//! The root gets six channels (Xposition Yposition Zposition Zrotation Xrotation Yrotation), other joints
//! the three rotations in that ZXY order, or six when their translation changes over the clip; a joint
//! with three channels has its (constant) translation as OFFSET. Joints are written depth first, so a
//! re-imported clip may list them in another order than the source: match them by name. Whitespace in
//! names becomes '_'. Every leaf gets an End Site (its `end_site`, else a zero offset) because some
//! readers require one; `end_site`s of inner joints are written too.

use std::fmt::Write as _;

use glam::{EulerRot, Quat, Vec3};

use super::source::SourceClip;

/// A translation that moves less than this (metres) over the clip is written as a fixed OFFSET.
const FIXED_TRANSLATION_M: f32 = 1e-6;
const CM_PER_M: f32 = 100.0;

pub fn write_bvh(clip: &SourceClip) -> String {
    let joints = &clip.skeleton.joints;
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); joints.len()];
    for (j, joint) in joints.iter().enumerate() {
        if let Some(p) = joint.parent {
            children[p].push(j);
        }
    }
    let moves: Vec<bool> = (0..joints.len())
        .map(|j| {
            joints[j].parent.is_none()
                || clip.translations.iter().any(|t| t[j].distance(clip.translations[0][j]) > FIXED_TRANSLATION_M)
        })
        .collect();

    let mut out = String::from("HIERARCHY\n");
    let mut order = Vec::with_capacity(joints.len());
    // Depth first with an explicit stack: Some(j) opens joint j, None closes the innermost.
    let mut stack: Vec<(Option<usize>, usize)> =
        (0..joints.len()).rev().filter(|&j| joints[j].parent.is_none()).map(|j| (Some(j), 0)).collect();
    while let Some((item, depth)) = stack.pop() {
        let pad = "  ".repeat(depth);
        let Some(j) = item else {
            let _ = writeln!(out, "{pad}}}");
            continue;
        };
        order.push(j);
        let keyword = if joints[j].parent.is_none() { "ROOT" } else { "JOINT" };
        let offset = if moves[j] || clip.frame_count() == 0 { joints[j].offset } else { clip.translations[0][j] };
        let _ =
            writeln!(out, "{pad}{keyword} {}\n{pad}{{\n{pad}  OFFSET {}", bvh_name(&joints[j].name, j), vec3(offset));
        let channels = if moves[j] {
            "6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
        } else {
            "3 Zrotation Xrotation Yrotation"
        };
        let _ = writeln!(out, "{pad}  CHANNELS {channels}");
        if joints[j].end_site.is_some() || children[j].is_empty() {
            let end = joints[j].end_site.unwrap_or(Vec3::ZERO);
            let _ = writeln!(out, "{pad}  End Site\n{pad}  {{\n{pad}    OFFSET {}\n{pad}  }}", vec3(end));
        }
        stack.push((None, depth));
        stack.extend(children[j].iter().rev().map(|&c| (Some(c), depth + 1)));
    }

    let _ = writeln!(out, "MOTION\nFrames: {}\nFrame Time: {:.8}", clip.frame_count(), 1.0 / clip.fps);
    for f in 0..clip.frame_count() {
        let mut line = Vec::with_capacity(order.len() * 6);
        for &j in &order {
            if moves[j] {
                line.push(vec3(clip.translations[f][j]));
            }
            line.push(zxy_degrees(clip.rotations[f][j]));
        }
        let _ = writeln!(out, "{}", line.join(" "));
    }
    out
}

fn bvh_name(name: &str, j: usize) -> String {
    let n: String = name.chars().map(|c| if c.is_whitespace() || c == '{' || c == '}' { '_' } else { c }).collect();
    if n.is_empty() { format!("joint{j}") } else { n }
}

/// A length in metres as centimetres.
fn vec3(v: Vec3) -> String {
    let v = v * CM_PER_M;
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

/// BVH's intrinsic Z, X, Y angles in degrees: glam's EulerRot::ZXY is the same intrinsic order
/// (R = Rz * Rx * Ry), which the round-trip test checks.
fn zxy_degrees(q: Quat) -> String {
    let (z, x, y) = q.normalize().to_euler(EulerRot::ZXY);
    format!("{} {} {}", num(z.to_degrees()), num(x.to_degrees()), num(y.to_degrees()))
}

/// Six decimals (a micrometre in centimetres, a micro-degree), trailing zeros trimmed.
fn num(v: f32) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" || s.is_empty() { "0".to_owned() } else { s.to_owned() }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::{
        bvh::parse_bvh,
        source::{SourceFormat, SourceJoint, SourceSkeleton},
    };

    fn clip() -> SourceClip {
        let joint = |name: &str, parent, offset, end_site| SourceJoint { name: name.into(), parent, offset, end_site };
        let joints = vec![
            joint("root", None, Vec3::ZERO, None),
            joint("left leg", Some(0), Vec3::new(0.1, -0.1, 0.0), None),
            joint("spine", Some(0), Vec3::new(0.0, 0.2, 0.0), Some(Vec3::new(0.0, 0.3, 0.0))),
            joint("slider", Some(2), Vec3::new(0.0, 0.1, 0.0), None),
        ];
        let frames = 5;
        let translations = (0..frames)
            .map(|f| {
                let t = f as f32 * 0.1;
                vec![Vec3::new(t, 1.0, 0.0), joints[1].offset, joints[2].offset, Vec3::new(0.0, 0.1 + t, 0.0)]
            })
            .collect();
        let rotations = (0..frames)
            .map(|f| {
                let a = f as f32 * 0.7;
                vec![
                    Quat::from_euler(EulerRot::YXZ, a, 0.3, -a),
                    Quat::from_rotation_x(a),
                    // f = 2 and 3 pass close to ZXY's gimbal lock (x = 90 degrees).
                    Quat::from_euler(EulerRot::ZXY, 0.2, a, 1.0),
                    Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), a),
                ]
            })
            .collect();
        SourceClip {
            name: "t".into(),
            format: SourceFormat::DeepMimic,
            skeleton: SourceSkeleton { joints },
            fps: 30.0,
            translations,
            rotations,
        }
    }

    #[test]
    fn round_trip_keeps_world_positions() {
        let src = clip();
        let text = write_bvh(&src);
        assert!(text.contains("JOINT left_leg") && text.contains("CHANNELS 3 Zrotation Xrotation Yrotation"));
        let back = parse_bvh(&text, "t", 0.01).unwrap();
        assert!((back.fps - 30.0).abs() < 1e-3);
        assert_eq!(back.frame_count(), src.frame_count());
        for f in 0..src.frame_count() {
            let (a, b) = (src.joint_positions(f), back.joint_positions(f));
            for (j, joint) in src.skeleton.joints.iter().enumerate() {
                let k = back.skeleton.index(&joint.name.replace(' ', "_")).unwrap();
                assert!(a[j].distance(b[k]) < 1e-5, "frame {f} {}: {} vs {}", joint.name, a[j], b[k]);
            }
            let (ea, eb) = (src.end_site_positions(f), back.end_site_positions(f));
            let spine = |e: &[(usize, Vec3)], k| e.iter().find(|(j, _)| *j == k).unwrap().1;
            let k = back.skeleton.index("spine").unwrap();
            assert!(spine(&ea, 2).distance(spine(&eb, k)) < 1e-5);
        }
    }

    #[test]
    fn numbers_are_short() {
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(1.5), "1.5");
        assert_eq!(num(-2.0), "-2");
        assert_eq!(num(1e-9), "0");
    }
}
