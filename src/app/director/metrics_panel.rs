//! The metrics window (egui_plot): for the selected character, per take the non-collision and contact
//! scores and foot skating without and with the post-optimisation; the viewed take's stage timings
//! and refine loss curve; APD and anchor diversity over the takes so far.

use egui::{Color32, RichText};
use egui_plot::{Bar, BarChart, Legend, Line, Plot, PlotPoints, Points};

use super::ProgramState;
use super::panel::dot;
use crate::app::SceneWalkApp;

const RAW: Color32 = Color32::from_rgb(200, 120, 40);
const REFINED: Color32 = Color32::from_rgb(40, 110, 200);
const PLOT_HEIGHT: f32 = 130.0;

/// A plot of the window: the wheel scrolls the window, not the plot.
fn plot<'a>(id: &str) -> Plot<'a> {
    Plot::new(id).height(PLOT_HEIGHT).allow_scroll(false)
}

pub fn window(app: &mut SceneWalkApp, ctx: &egui::Context) {
    let mut open = app.director.show_metrics;
    egui::Window::new("Metrics").open(&mut open).default_width(420.0).default_height(560.0).show(ctx, |ui| {
        egui::ScrollArea::vertical().show(ui, |ui| contents(&mut app.director, ui));
    });
    app.director.show_metrics = open;
}

/// One series per take: `(take number, value)` for the takes that have metrics.
fn series(p: &ProgramState, f: impl Fn(&super::work::CharacterMetrics) -> f32) -> Vec<[f64; 2]> {
    p.takes
        .finished()
        .enumerate()
        .filter_map(|(k, t)| {
            let m = t.characters.get(p.cast.selected)?.metrics.as_deref()?;
            Some([(k + 1) as f64, f64::from(f(m))])
        })
        .collect()
}

/// A line with markers (one take is one point).
fn pair(plot: &mut egui_plot::PlotUi<'_>, name: &str, pts: Vec<[f64; 2]>, color: Color32, dashed: bool) {
    let mut line = Line::new(name, PlotPoints::from(pts.clone())).color(color);
    if dashed {
        line = line.style(egui_plot::LineStyle::dashed_loose());
    }
    plot.line(line);
    plot.points(Points::new(name, PlotPoints::from(pts)).color(color).radius(3.0));
}

fn contents(p: &mut ProgramState, ui: &mut egui::Ui) {
    let who = p.cast.selected();
    ui.horizontal(|ui| {
        dot(ui, who.color);
        ui.strong(&who.name);
        ui.weak("(select another in the Program panel)");
    });
    let takes = p.takes.finished().count();
    if takes == 0 {
        ui.label("No finished take yet: press Go.");
        return;
    }
    let across = p.takes.across(p.cast.selected);
    ui.label(format!("{takes} take(s); anchors and motion on the full body mesh."));

    ui.strong("Non-collision and contact per take");
    plot("collision contact").include_y(0.0).include_y(1.0).legend(Legend::default()).show(ui, |plot| {
        pair(plot, "non-collision w/o opt", series(p, |m| m.raw.non_collision), RAW, false);
        pair(plot, "non-collision w/ opt", series(p, |m| m.refined.non_collision), REFINED, false);
        pair(plot, "contact w/o opt", series(p, |m| m.raw.contact), RAW, true);
        pair(plot, "contact w/ opt", series(p, |m| m.refined.contact), REFINED, true);
    });

    ui.strong("Foot skating (cm / frame) per take");
    plot("skating").include_y(0.0).legend(Legend::default()).show(ui, |plot| {
        pair(plot, "w/o opt", series(p, |m| m.skating_raw), RAW, false);
        pair(plot, "w/ opt", series(p, |m| m.skating_refined), REFINED, false);
    });

    let viewed = p.takes.viewed().and_then(|t| t.characters.get(p.cast.selected)).and_then(|c| c.done());
    if let Some(t) = viewed {
        let take = p.takes.viewing + 1;
        ui.strong(format!("Stage timings, take {take} (s)"));
        let bars: Vec<Bar> = t
            .result
            .timings
            .iter()
            .enumerate()
            .map(|(k, (stage, s))| Bar::new(k as f64, *s).name(*stage).width(0.6))
            .collect();
        let names: Vec<String> = t.result.timings.iter().map(|(s, _)| s.to_string()).collect();
        plot("timings")
            .include_y(0.0)
            .x_axis_formatter(move |mark, _| {
                let k = mark.value.round();
                if (mark.value - k).abs() < 1e-6 && k >= 0.0 {
                    names.get(k as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .show(ui, |plot| plot.bar_chart(BarChart::new("seconds", bars).color(REFINED)));

        ui.strong(format!("Refine loss, take {take}"));
        let losses: Vec<[f64; 2]> =
            t.result.refine.losses.iter().enumerate().map(|(i, l)| [i as f64, f64::from(*l)]).collect();
        if losses.is_empty() {
            ui.weak("no refinement iterations");
        } else {
            plot("refine loss").show(ui, |plot| {
                plot.line(Line::new("loss", PlotPoints::from(losses)).color(REFINED));
            });
        }
    }
    if let Some(m) = p.takes.viewed().and_then(|t| t.characters.get(p.cast.selected)).and_then(|c| c.metrics.as_deref())
    {
        ui.label(format!(
            "take {}: anchors non-collision {:.3}, contact {:.3} · {} of {} steps reached",
            p.takes.viewing + 1,
            m.anchors.non_collision,
            m.anchors.contact,
            m.reached,
            m.steps
        ));
    }

    if let Some(m) = p.takes.viewed().and_then(|t| t.characters.get(p.cast.selected)).and_then(|c| c.metrics.as_deref())
    {
        ui.strong("As a person sees it");
        for (k, j) in m.judgements.iter().enumerate() {
            let text = match j {
                Some(j) if j.right => {
                    format!("step {}: {:?} on {} — right", k + 1, j.expect, j.object.as_deref().unwrap_or("-"))
                }
                Some(j) => format!(
                    "step {}: {:?} on {} — {}",
                    k + 1,
                    j.expect,
                    j.object.as_deref().unwrap_or("-"),
                    j.why.join("; ")
                ),
                None => format!("step {}: not reached", k + 1),
            };
            let ok = j.as_ref().is_some_and(|j| j.right);
            ui.colored_label(if ok { REFINED } else { RAW }, text);
        }
        let f = &m.figures;
        ui.label(format!(
            "walking {:.1} s: cadence {:.2} steps/s, alternation {:.2}; median foot slide {:.2} cm/frame; largest joint jump {:.2} m; {} bind-pose frames; {} frames with a limb or the head through furniture",
            f.walking_s, f.cadence, f.alternation, f.median_slide_cm, f.max_joint_jump, f.bind_pose_frames,
            f.through_frames.unwrap_or(0)
        ));
    }

    ui.separator();
    ui.strong("Diversity over the takes");
    if across.takes < 2 {
        ui.label(RichText::new("APD needs two takes or more: press \"Another take\".").italics());
    } else {
        ui.label(format!("APD over {} takes: {:.3} m", across.takes, across.apd));
    }
    ui.label(format!(
        "anchor diversity ({} anchors): entropy {:.3} (max ln {} = {:.3}), mean distance to the cluster centre {:.3}",
        across.anchors,
        across.entropy,
        across.max_entropy.exp().round(),
        across.max_entropy,
        across.cluster_distance
    ));
}
