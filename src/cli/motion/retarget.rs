//! `scenewalk motion retarget FILE --out OUT.glb|OUT.bvh|OUT.json`: any supported motion file onto the
//! canonical body, labelled, exported.

use std::{
    collections::BTreeMap,
    fmt::Write as _,
    path::{Path, PathBuf},
};

use anyhow::{Context as _, bail};
use clap::{Args, ValueEnum};

use super::MotionInput;
use crate::body::{BodyModel, Skeleton};
use crate::dataset::sources::{BANDAI_LICENCE, DEEPMIMIC_LICENCE, HDM05_LICENCE};
use crate::motion::clip::{Clip, ClipMeta, FPS};
use crate::motion::label::{self, Content};
use crate::motion::retarget::retarget;
use crate::motion::{SourceFormat, clip_to_glb, to_source, write_bvh};

#[derive(Args)]
pub struct RetargetArgs {
    #[command(flatten)]
    input: MotionInput,
    /// Where to write: .glb (animated skinned body), .bvh (canonical skeleton, centimetres) or .json
    /// (per-frame labels, contacts and the retarget report).
    #[arg(long)]
    out: PathBuf,
    /// Put the body in the default generated room (.glb only).
    #[arg(long)]
    scene_default: bool,
    /// What the clip contains, which bounds its labels; default: from the file name (raise-up-*-hand:
    /// reach, squat, lieDown: lie-down, getup: get-up), else walk.
    #[arg(long, value_enum)]
    content: Option<ContentArg>,
}

#[derive(Clone, Copy, ValueEnum)]
enum ContentArg {
    Walk,
    Reach,
    Squat,
    LieDown,
    GetUp,
}

impl From<ContentArg> for Content {
    fn from(c: ContentArg) -> Content {
        match c {
            ContentArg::Walk => Content::Walk,
            ContentArg::Reach => Content::Reach,
            ContentArg::Squat => Content::Squat,
            ContentArg::LieDown => Content::LieDown,
            ContentArg::GetUp => Content::GetUp,
        }
    }
}

#[derive(Clone, Copy, PartialEq)]
enum OutKind {
    Glb,
    Bvh,
    Json,
}

pub fn run(args: &RetargetArgs, out: &mut String) -> anyhow::Result<()> {
    // Bad output options fail before the (slow) import.
    let ext = args.out.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let kind = match ext.as_str() {
        "glb" => OutKind::Glb,
        "bvh" => OutKind::Bvh,
        "json" => OutKind::Json,
        _ => bail!("--out {}: expected a .glb, .bvh or .json file", args.out.display()),
    };
    if args.scene_default && kind != OutKind::Glb {
        bail!("--scene-default only applies to .glb output");
    }

    let source = args.input.load()?;
    let skel = Skeleton::canonical();
    let retargeted = retarget(&source, skel)?;
    let path = &args.input.file;
    let content = args.content.map_or_else(|| content_from_name(&source.name), Content::from);
    let labels = label::label(skel, &retargeted.poses, content);
    let (dataset, licence) = provenance(path, source.format);
    let clip = Clip {
        name: source.name.clone(),
        meta: ClipMeta {
            dataset: dataset.into(),
            files: vec![path.display().to_string()],
            performer: String::new(),
            style: None,
            content: source.name.clone(),
            licence: licence.into(),
            derived: None,
        },
        poses: retargeted.poses,
        labels,
        contacts: retargeted.contacts,
    };

    let bytes = match kind {
        OutKind::Glb => {
            let scene = args.scene_default.then(crate::scene::procedural::default_scene);
            clip_to_glb(&clip, BodyModel::canonical(), scene.as_ref())?
        }
        OutKind::Bvh => write_bvh(&to_source(&clip, skel)).into_bytes(),
        OutKind::Json => {
            let labels: Vec<&str> = clip.labels.iter().map(|a| a.name()).collect();
            let json = serde_json::json!({
                "clip": clip.name,
                "meta": clip.meta,
                "fps": FPS,
                "frames": clip.frame_count(),
                "content": format!("{content:?}"),
                "labels": labels,
                "contacts": clip.contacts,
                "report": retargeted.report,
            });
            let mut bytes = serde_json::to_vec(&json)?;
            bytes.push(b'\n');
            bytes
        }
    };
    crate::atomic::write(&args.out, &bytes).with_context(|| format!("writing {}", args.out.display()))?;

    let r = &retargeted.report;
    writeln!(
        out,
        "{}: {} skeleton, {} frames at {FPS} fps ({:.2} s)",
        clip.name,
        r.family,
        r.frames,
        clip.duration_s()
    )?;
    writeln!(out, "  scale {:.3}, floor shift {:+.3} m", r.scale, r.floor_shift)?;
    writeln!(
        out,
        "  foot skating (cm/frame): source {:.2}, solved {:.2}, final {:.2}",
        r.skate_source, r.skate_solved, r.skate_final
    )?;
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for a in &clip.labels {
        *counts.entry(a.name()).or_default() += 1;
    }
    let counts: Vec<String> = counts.iter().map(|(a, n)| format!("{a} {n}")).collect();
    writeln!(out, "  labels ({content:?}): {}", counts.join(", "))?;
    writeln!(out, "wrote {} ({} bytes)", args.out.display(), bytes.len())?;
    Ok(())
}

/// The content a file name suggests (the datasets' own naming), else locomotion.
fn content_from_name(name: &str) -> Content {
    let name = name.to_ascii_lowercase();
    if name.contains("raise-up") || name.contains("reach") {
        Content::Reach
    } else if name.contains("squat") {
        Content::Squat
    } else if name.contains("liedown") || name.contains("lie-down") {
        Content::LieDown
    } else if name.contains("getup") || name.contains("get-up") {
        Content::GetUp
    } else {
        Content::Walk
    }
}

/// Dataset and licence of a file under one of the datasets we know, by its path.
fn provenance(path: &Path, format: SourceFormat) -> (&'static str, &'static str) {
    let path = path.to_string_lossy().to_ascii_lowercase();
    if path.contains("bandai-namco") {
        ("bandai-namco", BANDAI_LICENCE)
    } else if path.contains("hdm05") || path.contains("hdm_") {
        ("hdm05", HDM05_LICENCE)
    } else if format == SourceFormat::DeepMimic {
        ("deepmimic", DEEPMIMIC_LICENCE)
    } else {
        ("", "unknown: that of the source file")
    }
}
