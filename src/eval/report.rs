//! Metrics of generated motion and anchors on the full body mesh (as the paper evaluates on SMPL-X
//! vertices), and the table the CLI prints.

use serde::Serialize;

use super::judge::{self, Expect, MotionFigures, StepJudgement};
use super::metrics;
use crate::body::{BodyModel, NET_JOINTS, Pose, rot6d, skin_cpu};
use crate::motion::feet;
use crate::scene::SceneAnalysis;
use crate::scene::moved::Timeline;

#[derive(Clone, Debug, Default, Serialize)]
pub struct BodyMetrics {
    pub non_collision: f32,
    pub contact: f32,
    pub frames: usize,
}

/// Non-collision and contact averaged over `poses` (every `stride`-th), from the SDF at all vertices.
pub fn body_metrics(model: &BodyModel, analysis: &SceneAnalysis, poses: &[Pose], stride: usize) -> BodyMetrics {
    body_metrics_in(model, &[(Timeline::still(analysis), poses)], stride)
}

/// [`body_metrics`] over motions one after the other (every `stride`-th frame of them all), each
/// frame in the scene as it stands then.
pub fn body_metrics_in(model: &BodyModel, motions: &[(Timeline<'_>, &[Pose])], stride: usize) -> BodyMetrics {
    let all = motions.iter().flat_map(|(scenes, poses)| poses.iter().enumerate().map(move |(t, p)| (scenes.at(t), p)));
    body_metrics_of(model, &all.step_by(stride.max(1)).collect::<Vec<_>>())
}

/// [`body_metrics`] of the anchors of `takes`, each in the scene as it stands at the frame it is
/// held (a sit on a chair pulled out, with the chair where it was pulled to).
pub fn anchor_metrics<'a>(model: &BodyModel, first: &'a SceneAnalysis, takes: &[&Measured<'a>]) -> BodyMetrics {
    let chosen: Vec<(&SceneAnalysis, &Pose)> =
        takes.iter().flat_map(|m| m.anchors.iter().map(|(p, frame)| (m.scenes(first).at(*frame), p))).collect();
    body_metrics_of(model, &chosen)
}

/// Non-collision and contact of each pose in its scene.
fn body_metrics_of(model: &BodyModel, chosen: &[(&SceneAnalysis, &Pose)]) -> BodyMetrics {
    if chosen.is_empty() {
        return BodyMetrics::default();
    }
    let per: Vec<(f32, f32)> = crate::par::map(chosen, |(analysis, p)| {
        let (verts, _) = skin_cpu(model, &model.skeleton.skin_matrices(p));
        let sdf: Vec<f32> = verts.iter().map(|v| analysis.sdf.sample(*v)).collect();
        (metrics::non_collision(&sdf), metrics::contact(&sdf))
    });
    let n = per.len() as f32;
    BodyMetrics {
        non_collision: per.iter().map(|x| x.0).sum::<f32>() / n,
        contact: per.iter().map(|x| x.1).sum::<f32>() / n,
        frames: per.len(),
    }
}

/// Foot skating (cm per frame at 30 fps, feet within 5 cm of the floor) of a motion in a scene.
pub fn foot_skating(model: &BodyModel, analysis: &SceneAnalysis, poses: &[Pose]) -> f32 {
    feet::on_floor(&model.skeleton, poses, analysis.floor.height).skating_cm_per_frame().0
}

/// The vector anchor diversity clusters, the paper's (theta, t, phi): the 25 network joints' 6D
/// rotations with the heading removed, then [`position_vector`].
pub fn anchor_vector(pose: &Pose) -> Vec<f32> {
    let p = pose.with_heading(0.0);
    let mut v: Vec<f32> = NET_JOINTS.iter().flat_map(|&j| rot6d::from_quat(p.rotations[j])).collect();
    v.extend(position_vector(pose));
    v
}

/// The placing alone, the paper's (t, phi): the root's position (m) and the heading's sine and cosine.
pub fn position_vector(pose: &Pose) -> Vec<f32> {
    let h = pose.heading();
    vec![pose.root.x, pose.root.y, pose.root.z, h.sin(), h.cos()]
}

/// Joint positions of the network joints per frame (APD's input).
pub fn joint_tracks(model: &BodyModel, poses: &[Pose]) -> Vec<Vec<glam::Vec3>> {
    poses
        .iter()
        .map(|p| {
            let j = model.skeleton.joint_positions(p);
            NET_JOINTS.iter().map(|&k| j[k]).collect()
        })
        .collect()
}

/// One character's take as the figures read it (the pipeline's results lend themselves as this); a
/// character whose program failed has no motion and reached none of its steps.
pub struct Measured<'a> {
    /// Each anchor's pose as taken and the frame it is held at.
    pub anchors: Vec<(Pose, usize)>,
    pub raw: &'a [Pose],
    pub refined: &'a [Pose],
    pub steps: usize,
    pub reached: usize,
    /// (stage, seconds).
    pub timings: &'a [(&'static str, f64)],
    /// Per step what it asks, the objects it named and the frame its pose is reached at (`None`:
    /// not reached, which a person sees as wrong).
    pub judged: Vec<JudgeAt>,
    /// The scene from each frame on where an object moved in the take (a chair pulled out), in order.
    pub moved: Vec<(usize, &'a SceneAnalysis)>,
}

impl<'a> Measured<'a> {
    /// The scene at each frame: `first`, then as [`Measured::moved`] says.
    pub fn scenes(&self, first: &'a SceneAnalysis) -> Timeline<'a> {
        Timeline::new(first, self.moved.clone())
    }
}

/// Where and how to judge one step of a take.
#[derive(Clone, Debug)]
pub struct JudgeAt {
    pub expect: Expect,
    pub targets: Vec<usize>,
    pub frame: Option<usize>,
}

/// Each step of `m` judged on `poses` (its raw or refined motion); `None` for a step not reached.
pub fn judge_steps(
    model: &BodyModel,
    analysis: &SceneAnalysis,
    m: &Measured<'_>,
    poses: &[Pose],
) -> Vec<Option<StepJudgement>> {
    m.judged
        .iter()
        .map(|j| {
            let frame = j.frame?;
            let pose = poses.get(frame)?;
            Some(judge::judge_step(model, m.scenes(analysis).at(frame), j.expect, &j.targets, pose))
        })
        .collect()
}

/// Right steps of one kind over all of that kind.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Rate {
    pub right: usize,
    pub of: usize,
}

impl Rate {
    pub fn fraction(&self) -> f32 {
        if self.of == 0 { f32::NAN } else { self.right as f32 / self.of as f32 }
    }

    fn cell(&self) -> String {
        if self.of == 0 {
            "-".into()
        } else {
            format!("{:.1}% ({} of {})", 100.0 * self.fraction(), self.right, self.of)
        }
    }
}

/// Per kind of step, how many a person would call right.
#[derive(Clone, Debug, Default, Serialize)]
pub struct StepRates {
    pub sit: Rate,
    pub lie: Rate,
    pub stand: Rate,
    pub other: Rate,
}

impl StepRates {
    pub fn of(judged: impl IntoIterator<Item = (Expect, bool)>) -> StepRates {
        let mut r = StepRates::default();
        for (e, right) in judged {
            let rate = match e {
                Expect::Sit => &mut r.sit,
                Expect::Lie => &mut r.lie,
                Expect::Stand => &mut r.stand,
                Expect::Walk | Expect::Squat | Expect::Reach => &mut r.other,
            };
            rate.of += 1;
            rate.right += usize::from(right);
        }
        r
    }
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct ProgramMetrics {
    pub takes: usize,
    pub steps_reached: f32,
    pub anchors: BodyMetrics,
    pub motion_raw: BodyMetrics,
    pub motion_refined: BodyMetrics,
    pub skating_raw: f32,
    pub skating_refined: f32,
    pub apd: f32,
    /// The motion base's APD over samples of one piece's inputs (`synth::motion::piece_apd` for the
    /// network base, `synth::matching_apd::piece_apd` for the matching ones), averaged over the
    /// takes; set by `eval`, which has the networks.
    pub piece_apd: Option<f32>,
    /// The same with a walking style drawn per sample where the program asks for any style (what
    /// another seed draws): the whole generator's diversity, not only the networks'.
    pub piece_apd_styles: Option<f32>,
    pub anchor_entropy: f32,
    pub anchor_cluster_distance: f32,
    /// The same over the placings alone ([`position_vector`]: Table 2's "Position").
    pub position_entropy: f32,
    pub position_cluster_distance: f32,
    /// Mean seconds per stage over the takes.
    pub timings: Vec<(String, f64)>,
    pub seconds_per_take: f64,
    /// The steps as a person sees them, on the played (refined) motion and on the raw one.
    pub steps_refined: StepRates,
    pub steps_raw: StepRates,
    /// The walking figures of the motions, pooled (`judge::pooled`).
    pub figures_raw: MotionFigures,
    pub figures_refined: MotionFigures,
    /// What each step used (object name, or "-"), over every take: `(object, count)`.
    pub objects_used: Vec<(String, usize)>,
    /// Per sit on a backed seat, per lie and per stand, squat or reach at an object, on the played motion, how
    /// far the body was turned from the seat's front, the surface's length or the way to the object,
    /// degrees ([`StepJudgement::turned_deg`]).
    pub turned_sit_deg: Vec<f32>,
    pub turned_lie_deg: Vec<f32>,
    pub turned_at_object_deg: Vec<f32>,
}

impl ProgramMetrics {
    /// The figures over `groups`, each the takes (seeds) of one program: non-collision, contact and
    /// anchor diversity pooled over every take, skating and timings averaged per take, APD per program
    /// (over its takes) averaged over the programs.
    pub fn of_takes(
        model: &BodyModel,
        analysis: &SceneAnalysis,
        groups: &[Vec<Measured<'_>>],
        seconds_per_take: f64,
    ) -> ProgramMetrics {
        let takes: Vec<&Measured<'_>> = groups.iter().flat_map(|g| g.iter()).collect();
        let n = takes.len().max(1) as f32;
        let all = |f: &dyn Fn(&Measured<'_>) -> Vec<Pose>| takes.iter().flat_map(|r| f(r)).collect::<Vec<_>>();
        let anchors = all(&|r| r.anchors.iter().map(|(p, _)| p.clone()).collect());
        let vectors: Vec<Vec<f32>> = anchors.iter().map(anchor_vector).collect();
        let diversity = metrics::diversity(&vectors, 20, 0);
        let placings: Vec<Vec<f32>> = anchors.iter().map(position_vector).collect();
        let placing = metrics::diversity(&placings, 20, 0);
        let steps: usize = takes.iter().map(|r| r.steps).sum();
        let reached: usize = takes.iter().map(|r| r.reached).sum();
        let apd = groups
            .iter()
            .map(|g| {
                let moved = g.iter().filter(|r| !r.refined.is_empty());
                metrics::apd(&moved.map(|r| joint_tracks(model, r.refined)).collect::<Vec<_>>())
            })
            .sum::<f32>()
            / groups.len().max(1) as f32;
        let mut timings: Vec<(String, f64)> = Vec::new();
        for (stage, v) in takes.iter().flat_map(|r| r.timings.iter()) {
            match timings.iter_mut().find(|(s, _)| s == stage) {
                Some((_, t)) => *t += v / n as f64,
                None => timings.push((stage.to_string(), v / n as f64)),
            }
        }
        let judge_all = |refined: bool| {
            let per: Vec<Vec<(Expect, Option<StepJudgement>)>> = crate::par::map(&takes, |m| {
                m.judged
                    .iter()
                    .map(|j| j.expect)
                    .zip(judge_steps(model, analysis, m, if refined { m.refined } else { m.raw }))
                    .collect()
            });
            per.into_iter().flatten().collect::<Vec<_>>()
        };
        let refined_judged = judge_all(true);
        let raw_judged = judge_all(false);
        let rates = |j: &[(Expect, Option<StepJudgement>)]| {
            StepRates::of(j.iter().map(|(e, s)| (*e, s.as_ref().is_some_and(|s| s.right))))
        };
        let mut objects_used: Vec<(String, usize)> = Vec::new();
        for (e, s) in &refined_judged {
            let name = format!(
                "{}: {}",
                format!("{e:?}").to_lowercase(),
                s.as_ref().and_then(|s| s.object.clone()).unwrap_or("-".into())
            );
            match objects_used.iter_mut().find(|(n, _)| *n == name) {
                Some((_, c)) => *c += 1,
                None => objects_used.push((name, 1)),
            }
        }
        objects_used.sort();
        let turned = |es: &[Expect]| -> Vec<f32> {
            let of = refined_judged.iter().filter(|(x, _)| es.contains(x));
            of.filter_map(|(_, s)| s.as_ref()?.turned_deg).collect()
        };
        let motions = |refined: bool| -> Vec<(Timeline<'_>, &[Pose])> {
            takes.iter().map(|m| (m.scenes(analysis), if refined { m.refined } else { m.raw })).collect()
        };
        let figures = |refined: bool| {
            let per = crate::par::map(&takes, |m| {
                judge::motion_figures_in(&m.scenes(analysis), &model.skeleton, if refined { m.refined } else { m.raw })
            });
            judge::pooled(&per)
        };
        ProgramMetrics {
            steps_refined: rates(&refined_judged),
            steps_raw: rates(&raw_judged),
            figures_raw: figures(false),
            figures_refined: figures(true),
            objects_used,
            turned_sit_deg: turned(&[Expect::Sit]),
            turned_lie_deg: turned(&[Expect::Lie]),
            turned_at_object_deg: turned(&[Expect::Stand, Expect::Squat, Expect::Reach]),
            takes: takes.len(),
            steps_reached: reached as f32 / steps.max(1) as f32,
            anchors: anchor_metrics(model, analysis, &takes),
            motion_raw: body_metrics_in(model, &motions(false), 5),
            motion_refined: body_metrics_in(model, &motions(true), 5),
            skating_raw: takes.iter().map(|r| foot_skating(model, analysis, r.raw)).sum::<f32>() / n,
            skating_refined: takes.iter().map(|r| foot_skating(model, analysis, r.refined)).sum::<f32>() / n,
            apd,
            piece_apd: None,
            piece_apd_styles: None,
            anchor_entropy: diversity.entropy,
            anchor_cluster_distance: diversity.mean_distance,
            position_entropy: placing.entropy,
            position_cluster_distance: placing.mean_distance,
            timings,
            seconds_per_take,
        }
    }

    pub fn table(&self) -> String {
        let mut t = String::from("| metric | value |\n|---|---:|\n");
        let mut row = |k: &str, v: String| t.push_str(&format!("| {k} | {v} |\n"));
        row("takes", self.takes.to_string());
        row("steps reached", format!("{:.1}%", self.steps_reached * 100.0));
        row("anchor non-collision", format!("{:.4}", self.anchors.non_collision));
        row("anchor contact", format!("{:.4}", self.anchors.contact));
        row("motion non-collision w/o opt", format!("{:.4}", self.motion_raw.non_collision));
        row("motion non-collision w/ opt", format!("{:.4}", self.motion_refined.non_collision));
        row("motion contact w/o opt", format!("{:.4}", self.motion_raw.contact));
        row("motion contact w/ opt", format!("{:.4}", self.motion_refined.contact));
        row("foot skating w/o opt (cm/frame)", format!("{:.3}", self.skating_raw));
        row("foot skating w/ opt (cm/frame)", format!("{:.3}", self.skating_refined));
        row("APD (m)", format!("{:.3}", self.apd));
        if let Some(p) = self.piece_apd {
            row("per-piece APD (m)", format!("{p:.3}"));
        }
        if let Some(p) = self.piece_apd_styles {
            row("per-piece APD, a style per sample (m)", format!("{p:.3}"));
        }
        row("anchor entropy (max ln 20 = 3.00)", format!("{:.3}", self.anchor_entropy));
        row("anchor cluster distance", format!("{:.3}", self.anchor_cluster_distance));
        row("position entropy", format!("{:.3}", self.position_entropy));
        row("position cluster distance", format!("{:.3}", self.position_cluster_distance));
        for (s, v) in &self.timings {
            row(&format!("time: {s} (s)"), format!("{v:.3}"));
        }
        row("time per take (s)", format!("{:.2}", self.seconds_per_take));
        for (name, raw, refined) in [
            ("sits right", self.steps_raw.sit, self.steps_refined.sit),
            ("lies right", self.steps_raw.lie, self.steps_refined.lie),
            ("stands right", self.steps_raw.stand, self.steps_refined.stand),
            ("squats, reaches, walks right", self.steps_raw.other, self.steps_refined.other),
        ] {
            row(&format!("{name} w/o opt"), raw.cell());
            row(&format!("{name} w/ opt"), refined.cell());
        }
        for (name, from, v) in [
            ("sits", "the seat's front", &self.turned_sit_deg),
            ("lies", "the bed's length", &self.turned_lie_deg),
            ("stands, squats and reaches", "the way to the object", &self.turned_at_object_deg),
        ] {
            row(&format!("{name} turned from {from} (deg, median / 90 %)"), turn_cell(v));
        }
        t.push_str(&figures_table(&[("w/o opt", &self.figures_raw), ("w/ opt", &self.figures_refined)]));
        t
    }
}

/// The median and 90th percentile of `v` (degrees), and how many.
fn turn_cell(v: &[f32]) -> String {
    if v.is_empty() {
        return "-".into();
    }
    let mut v = v.to_vec();
    v.sort_by(f32::total_cmp);
    let at = |q: f32| v[((v.len() - 1) as f32 * q).round() as usize];
    format!("{:.1} / {:.1} ({})", at(0.5), at(0.9), v.len())
}

/// The walking figures side by side (generated without and with optimisation, real clips, ...).
pub fn figures_table(columns: &[(&str, &MotionFigures)]) -> String {
    let heads: Vec<&str> = columns.iter().map(|(h, _)| *h).collect();
    let mut t = format!("\n| motion | {} |\n|---|{}\n", heads.join(" | "), "---:|".repeat(columns.len()));
    type Cell<'a> = &'a dyn Fn(&MotionFigures) -> String;
    let rows: [(&str, Cell<'_>); 8] = [
        ("cadence while walking (steps/s)", &|f| format!("{:.2}", f.cadence)),
        ("left/right alternation", &|f| format!("{:.2}", f.alternation)),
        ("median near-floor foot slide (cm/frame)", &|f| format!("{:.2}", f.median_slide_cm)),
        ("largest joint jump per frame (m)", &|f| format!("{:.3}", f.max_joint_jump)),
        ("largest root speed jump (m/s)", &|f| format!("{:.3}", f.max_root_speed_jump)),
        ("frames in the bind pose", &|f| f.bind_pose_frames.to_string()),
        ("frames with a limb or the head through furniture (%)", &|f| match f.through_frames {
            Some(n) => format!("{:.2}", 100.0 * n as f32 / f.frames.max(1) as f32),
            None => "-".to_string(),
        }),
        ("walking seconds", &|f| format!("{:.1}", f.walking_s)),
    ];
    for (name, cell) in rows {
        let cells: Vec<String> = columns.iter().map(|(_, f)| cell(f)).collect();
        t.push_str(&format!("| {name} | {} |\n", cells.join(" | ")));
    }
    t
}
