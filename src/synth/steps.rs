//! Action programs: steps such as `sit@sofa_1; lie@bed; stand@(1.2,0.4)` (a bare `sit` means anywhere
//! that affords it), or said in words ("sit on the sofa, then lie on the bed": [`super::phrasing`]),
//! parsed, and resolved against a scene's objects and affordances.

use crate::eval::judge::Expect;
use glam::Vec3;
use serde::Serialize;

use crate::motion::clip::Action;
use crate::scene::affordance::{Affordance, ObjectInfo, is_seat};
use crate::scene::{Category, SceneAnalysis};

/// What a step asks the character to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StepAction {
    Sit,
    Lie,
    Stand,
    Squat,
    Reach,
    WalkTo,
}

impl StepAction {
    pub const ALL: [StepAction; 6] =
        [StepAction::Sit, StepAction::Lie, StepAction::Stand, StepAction::Squat, StepAction::Reach, StepAction::WalkTo];

    pub fn name(self) -> &'static str {
        match self {
            StepAction::Sit => "sit",
            StepAction::Lie => "lie",
            StepAction::Stand => "stand",
            StepAction::Squat => "squat",
            StepAction::Reach => "reach",
            StepAction::WalkTo => "walk",
        }
    }

    pub(crate) fn parse(word: &str) -> Option<StepAction> {
        match word.to_ascii_lowercase().as_str() {
            "sit" => Some(StepAction::Sit),
            "lie" | "lay" => Some(StepAction::Lie),
            "stand" => Some(StepAction::Stand),
            "squat" => Some(StepAction::Squat),
            "reach" | "touch" => Some(StepAction::Reach),
            "walk" | "walk-to" | "walkto" | "go" => Some(StepAction::WalkTo),
            _ => None,
        }
    }

    /// The motion label its anchor pose is drawn from.
    pub fn pose_action(self) -> Action {
        match self {
            StepAction::Sit => Action::Sit,
            StepAction::Lie => Action::Lie,
            StepAction::Squat => Action::Squat,
            StepAction::Reach => Action::Reach,
            StepAction::Stand | StepAction::WalkTo => Action::Stand,
        }
    }

    /// What a person watching expects of the body at this step (`eval::judge`).
    pub fn expect(self) -> Expect {
        match self {
            StepAction::Sit => Expect::Sit,
            StepAction::Lie => Expect::Lie,
            StepAction::Stand => Expect::Stand,
            StepAction::WalkTo => Expect::Walk,
            StepAction::Squat => Expect::Squat,
            StepAction::Reach => Expect::Reach,
        }
    }

    /// What an object must afford to be this step's target.
    pub fn needs(self) -> Affordance {
        match self {
            StepAction::Sit => Affordance::Sit,
            StepAction::Lie => Affordance::Lie,
            StepAction::Reach => Affordance::Touch,
            StepAction::Stand | StepAction::Squat | StepAction::WalkTo => Affordance::StandOn,
        }
    }
}

/// Where, as written.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TargetSpec {
    Object(String),
    /// A floor point (x, z).
    Point(f32, f32),
    Anywhere,
    /// Words that say what it is ("kitchen table"): an object named so, or of that category.
    Described(Description),
}

/// A target said in words ([`super::phrasing`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Description {
    /// What it is: `["kitchen", "table"]`.
    pub words: Vec<String>,
    /// What it is near, where said ("the chair by the window"): of what `words` name, the ones
    /// nearest it by walking ([`super::near`]). Empty when not said.
    pub near: Vec<String>,
    /// Said to be at, by or next to it rather than on it ("sit at the desk"): where it does not
    /// afford the step, the step goes to what affords it beside it (the desk's chair).
    pub beside: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StepSpec {
    pub action: StepAction,
    pub target: TargetSpec,
}

impl std::fmt::Display for StepSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.target {
            TargetSpec::Object(o) => write!(f, "{}@{o}", self.action.name()),
            TargetSpec::Point(x, z) => write!(f, "{}@({x:.2},{z:.2})", self.action.name()),
            TargetSpec::Anywhere => write!(f, "{}", self.action.name()),
            TargetSpec::Described(d) => {
                let room = d.words.iter().any(|w| !room_furniture(w).is_empty());
                let by = match (self.action, d.beside) {
                    (StepAction::Sit, true) => "at",
                    (StepAction::Sit | StepAction::Lie, false) if room => "in",
                    (StepAction::Sit | StepAction::Lie, false) => "on",
                    (StepAction::Lie | StepAction::Stand | StepAction::Squat, _) => "by",
                    (StepAction::Reach | StepAction::WalkTo, _) => "to",
                };
                write!(f, "{} {by} the {}", self.action.name(), d.words.join(" "))?;
                match d.near.is_empty() {
                    true => Ok(()),
                    false => write!(f, " near the {}", d.near.join(" ")),
                }
            }
        }
    }
}

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ProgramError {
    #[error("the program is empty: write steps such as `sit@sofa_1; lie@bed; stand@(1.2,0.4)`")]
    Empty,
    #[error(
        "step {step} (`{text}`): unknown action `{word}`; known: sit, lie, stand, squat, reach (touch), walk, as in `sit@sofa_1` or `sit on the sofa`"
    )]
    UnknownAction { step: usize, text: String, word: String },
    #[error(
        "step {step} (`{text}`): `{target}` is not a target: name an object, a floor point `(x,z)`, or leave it out"
    )]
    BadTarget { step: usize, text: String, target: String },
    #[error("step {step} (`{text}`): no object `{name}` in the scene; objects: {known}")]
    UnknownObject { step: usize, text: String, name: String, known: String },
    #[error("step {step} (`{text}`): `{object}` does not afford {action} (it affords: {affords})")]
    DoesNotAfford { step: usize, text: String, object: String, action: &'static str, affords: String },
    #[error(
        "step {step} (`{text}`): nothing beside `{object}` affords {action}: the nearest that does, `{nearest}`, is {metres:.1} m from it"
    )]
    NothingBeside { step: usize, text: String, object: String, action: &'static str, nearest: String, metres: f32 },
    #[error("step {step} (`{text}`): nothing in the scene affords {action}")]
    NothingAffords { step: usize, text: String, action: &'static str },
    #[error("step {step} (`{text}`): the point ({x:.2}, {z:.2}) is not on walkable floor")]
    PointNotWalkable { step: usize, text: String, x: f32, z: f32 },
}

/// The programs of a take, one per character: `P1 | P2 | P3`, each trimmed.
pub fn characters(text: &str) -> Vec<&str> {
    text.split('|').map(str::trim).collect()
}

/// The programs of a programs file (`assets/rooms/*.programs`): one per line, `#` starts a comment,
/// blank lines are skipped.
pub fn program_lines(text: &str) -> Vec<&str> {
    text.lines().map(|l| l.split('#').next().unwrap_or("").trim()).filter(|l| !l.is_empty()).collect()
}

/// A floor point written `(x, z)`.
pub(crate) fn point(t: &str) -> Option<TargetSpec> {
    let inner = t.strip_prefix('(')?.strip_suffix(')')?;
    let nums: Vec<Option<f32>> = inner.split(',').map(|n| n.trim().parse::<f32>().ok()).collect();
    match nums[..] {
        [Some(x), Some(z)] if x.is_finite() && z.is_finite() => Some(TargetSpec::Point(x, z)),
        _ => None,
    }
}

/// Parses a program: `action[@target]` steps or sentences ([`super::phrasing`]), separated by `;`,
/// new lines, commas or "then".
pub fn parse(text: &str) -> Result<Vec<StepSpec>, ProgramError> {
    let mut steps = Vec::new();
    for raw in super::phrasing::clauses(text) {
        let step = steps.len() + 1;
        let raw = raw.as_str();
        let Some((word, t)) = raw.split_once('@') else {
            let (action, target) = super::phrasing::sentence(raw).map_err(|word| ProgramError::UnknownAction {
                step,
                text: raw.into(),
                word,
            })?;
            steps.push(StepSpec { action, target });
            continue;
        };
        let (word, t) = (word.trim(), t.trim());
        let action = StepAction::parse(word).ok_or_else(|| ProgramError::UnknownAction {
            step,
            text: raw.into(),
            word: word.into(),
        })?;
        let target = match t {
            t if t.starts_with('(') => {
                point(t).ok_or_else(|| ProgramError::BadTarget { step, text: raw.into(), target: t.into() })?
            }
            t if !t.is_empty() && t.chars().all(|c| c.is_alphanumeric() || "_-. ".contains(c)) => {
                TargetSpec::Object(t.into())
            }
            t => return Err(ProgramError::BadTarget { step, text: raw.into(), target: t.into() }),
        };
        steps.push(StepSpec { action, target });
    }
    if steps.is_empty() {
        return Err(ProgramError::Empty);
    }
    Ok(steps)
}

/// A step resolved to the scene: the objects it may use (one for a named object, all that afford it
/// for "anywhere") or a floor point.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Step {
    pub spec: StepSpec,
    /// Indices into `SceneAnalysis::objects`.
    pub objects: Vec<usize>,
    pub point: Option<Vec3>,
}

fn affords(o: &ObjectInfo) -> String {
    let a: Vec<&str> = o.affordances.iter().map(|a| a.label()).collect();
    if a.is_empty() { "nothing".into() } else { a.join(", ") }
}

/// An object by its exact name, else the only one whose name starts with it (`bed` finds `bed_1`).
fn find_object(analysis: &SceneAnalysis, name: &str) -> Option<usize> {
    let objects = &analysis.objects;
    objects.iter().position(|o| o.name.eq_ignore_ascii_case(name)).or_else(|| {
        let lower = name.to_ascii_lowercase();
        let matches: Vec<usize> =
            (0..objects.len()).filter(|&i| objects[i].name.to_ascii_lowercase().starts_with(&lower)).collect();
        matches.first().copied()
    })
}

/// Resolves every step or returns the first step's error (which names the step).
pub fn resolve(specs: &[StepSpec], analysis: &SceneAnalysis) -> Result<Vec<Step>, ProgramError> {
    specs.iter().enumerate().map(|(i, spec)| resolve_one(i + 1, spec, analysis)).collect()
}

pub fn resolve_one(step: usize, spec: &StepSpec, analysis: &SceneAnalysis) -> Result<Step, ProgramError> {
    let text = spec.to_string();
    let need = spec.action.needs();
    match &spec.target {
        TargetSpec::Object(name) => {
            let i = find_object(analysis, name).ok_or_else(|| ProgramError::UnknownObject {
                step,
                text: text.clone(),
                name: name.clone(),
                known: analysis.objects.iter().map(|o| o.name.as_str()).collect::<Vec<_>>().join(", "),
            })?;
            let o = &analysis.objects[i];
            // Standing, squatting or walking "at" an object means on the floor beside it.
            let floor_step = need == Affordance::StandOn;
            if !floor_step && !o.affordances.contains(&need) {
                return Err(ProgramError::DoesNotAfford {
                    step,
                    text,
                    object: o.name.clone(),
                    action: spec.action.name(),
                    affords: affords(o),
                });
            }
            Ok(Step { spec: spec.clone(), objects: vec![i], point: None })
        }
        TargetSpec::Described(d) => {
            let unknown = |words: &[String]| ProgramError::UnknownObject {
                step,
                text: text.clone(),
                name: words.join(" "),
                known: analysis.objects.iter().map(|o| o.name.as_str()).collect::<Vec<_>>().join(", "),
            };
            let objects = described(analysis, &d.words);
            if objects.is_empty() {
                return Err(unknown(&d.words));
            }
            let landmarks = described(analysis, &d.near);
            if !d.near.is_empty() && landmarks.is_empty() {
                return Err(unknown(&d.near));
            }
            let usable = affording(analysis, need, objects.clone());
            let chosen = if !usable.is_empty() {
                preferred(analysis, spec.action, usable)
            } else if d.beside && need != Affordance::StandOn {
                // "sit at the desk": what affords it beside the desk.
                let all = affording(analysis, need, (0..analysis.objects.len()).collect());
                let candidates = preferred(analysis, spec.action, all);
                if candidates.is_empty() {
                    return Err(ProgramError::NothingAffords { step, text, action: spec.action.name() });
                }
                super::near::beside(analysis, &candidates, &objects).map_err(|(nearest, metres)| {
                    ProgramError::NothingBeside {
                        step,
                        text,
                        object: analysis.objects[objects[0]].name.clone(),
                        action: spec.action.name(),
                        nearest: analysis.objects[nearest].name.clone(),
                        metres,
                    }
                })?
            } else {
                let o = &analysis.objects[objects[0]];
                let (object, affords) = (o.name.clone(), affords(o));
                return Err(ProgramError::DoesNotAfford { step, text, object, action: spec.action.name(), affords });
            };
            let objects = match landmarks.is_empty() {
                true => chosen,
                false => super::near::nearest(analysis, &chosen, &landmarks),
            };
            Ok(Step { spec: spec.clone(), objects, point: None })
        }
        TargetSpec::Point(x, z) => {
            let p = Vec3::new(*x, analysis.floor.height, *z);
            if !analysis.walkable.is_walkable(p) && need == Affordance::StandOn {
                return Err(ProgramError::PointNotWalkable { step, text, x: *x, z: *z });
            }
            Ok(Step { spec: spec.clone(), objects: Vec::new(), point: Some(p) })
        }
        TargetSpec::Anywhere => {
            let objects: Vec<usize> = match need {
                Affordance::StandOn => Vec::new(),
                _ => preferred(analysis, spec.action, affording(analysis, need, (0..analysis.objects.len()).collect())),
            };
            if need != Affordance::StandOn && objects.is_empty() {
                return Err(ProgramError::NothingAffords { step, text, action: spec.action.name() });
            }
            Ok(Step { spec: spec.clone(), objects, point: None })
        }
    }
}

/// The objects `words` describe: the one named by them all (`chair 2` is `chair_2`); else, from the
/// last word back (the head noun: the kitchen *table*), the objects with that word in their names
/// (`toilet_1`, `Window_Large`), or where no name has it, of the category it names (a `couch` is
/// any sofa, named or not); else, where a word names a room, the furniture it is known by
/// ([`room_furniture`]: the bedroom is where the bed is).
fn described(analysis: &SceneAnalysis, words: &[String]) -> Vec<usize> {
    let objects = &analysis.objects;
    let joined = words.join("_");
    if let Some(i) = objects.iter().position(|o| o.name.eq_ignore_ascii_case(&joined)) {
        return vec![i];
    }
    for word in words.iter().rev() {
        let singular = word.strip_suffix('s').filter(|w| w.len() > 2).unwrap_or(word);
        let named: Vec<usize> = (0..objects.len())
            .filter(|&i| crate::scene::name_words(&objects[i].name).iter().any(|t| t == word || t == singular))
            .collect();
        if !named.is_empty() {
            return named;
        }
        if let Some(c) = Category::from_name(word) {
            let of: Vec<usize> = (0..objects.len()).filter(|&i| objects[i].category == c).collect();
            if !of.is_empty() {
                return of;
            }
        }
    }
    words
        .iter()
        .rev()
        .flat_map(|w| room_furniture(w))
        .map(|f| described(analysis, &[f.to_string()]))
        .find(|of| !of.is_empty())
        .unwrap_or_default()
}

/// The furniture a room is known by, most telling first: a scene names its pieces, not its rooms.
fn room_furniture(word: &str) -> &'static [&'static str] {
    match word {
        "bedroom" => &["bed"],
        "living" | "lounge" | "livingroom" => &["sofa"],
        "dining" => &["table"],
        "study" | "office" => &["desk"],
        "kitchen" => &["fridge", "oven", "stove", "sink", "counter"],
        "bathroom" | "washroom" => &["toilet", "bathtub", "bath", "shower"],
        _ => &[],
    }
}

/// Of `objects`, the ones a step needing `need` may use: all of them for a step on the floor beside
/// them (standing, squatting, walking), else those affording it.
fn affording(analysis: &SceneAnalysis, need: Affordance, objects: Vec<usize>) -> Vec<usize> {
    match need {
        Affordance::StandOn => objects,
        _ => objects.into_iter().filter(|&i| analysis.objects[i].affordances.contains(&need)).collect(),
    }
}

/// Of the objects affording a bare step's action, the ones a person would pick: a seat (a surface of
/// seat kind: chairs, sofas, stools) to sit on rather than a bed's edge, a bed to lie on rather than a
/// sofa; all of them when none is of the preferred kind.
fn preferred(analysis: &SceneAnalysis, action: StepAction, affording: Vec<usize>) -> Vec<usize> {
    let best: Vec<usize> = match action {
        StepAction::Sit => affording
            .iter()
            .copied()
            .filter(|&i| analysis.objects[i].surfaces.iter().any(|s| is_seat(&analysis.objects[i], s)))
            .collect(),
        StepAction::Lie => {
            affording.iter().copied().filter(|&i| analysis.objects[i].category == Category::Bed).collect()
        }
        _ => Vec::new(),
    };
    if best.is_empty() { affording } else { best }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn program_files_skip_comments_and_blank_lines() {
        let text = "# header\nsit@sofa_1; lie  # a note\n\n   \nstand@(1,2)\n";
        assert_eq!(program_lines(text), vec!["sit@sofa_1; lie", "stand@(1,2)"]);
    }

    #[test]
    fn parses_objects_points_and_bare_actions() {
        let steps = parse("sit@sofa_1; lie @ bed;stand@(1.2, -0.4)\nreach").unwrap();
        assert_eq!(steps[0], StepSpec { action: StepAction::Sit, target: TargetSpec::Object("sofa_1".into()) });
        assert_eq!(steps[1].target, TargetSpec::Object("bed".into()));
        assert_eq!(steps[2].target, TargetSpec::Point(1.2, -0.4));
        assert_eq!(steps[3], StepSpec { action: StepAction::Reach, target: TargetSpec::Anywhere });
        assert_eq!(steps[2].to_string(), "stand@(1.20,-0.40)");
    }

    #[test]
    fn bad_programs_name_the_step_and_the_problem() {
        assert_eq!(parse(" ; "), Err(ProgramError::Empty));
        let e = parse("sit@sofa; fly@bed").unwrap_err();
        assert!(matches!(&e, ProgramError::UnknownAction { step: 2, word, .. } if word == "fly"), "{e}");
        assert!(e.to_string().contains("step 2"));
        assert!(matches!(parse("stand@(1,)"), Err(ProgramError::BadTarget { step: 1, .. })));
        assert!(matches!(parse("stand@(1,2"), Err(ProgramError::BadTarget { .. })));
        assert!(matches!(parse("sit@{x}"), Err(ProgramError::BadTarget { .. })));
    }

    /// A bare `sit` goes to the seats (chairs, sofa, armchair, stool), never the bed; a bare `lie` to
    /// the bed, not the sofa.
    #[test]
    fn bare_steps_prefer_seats_to_sit_and_beds_to_lie() {
        let scene = std::sync::Arc::new(crate::scene::procedural::default_scene());
        let a = crate::scene::analyse(scene, Default::default(), |_| {}, || false).unwrap();
        let names = |text: &str| -> Vec<String> {
            let step = resolve(&parse(text).unwrap(), &a).unwrap().remove(0);
            step.objects.iter().map(|&i| a.objects[i].name.clone()).collect()
        };
        let sit = names("sit");
        assert!(sit.contains(&"sofa_1".to_string()) && sit.contains(&"chair_1".to_string()), "{sit:?}");
        assert!(!sit.contains(&"bed_1".to_string()), "{sit:?}");
        assert_eq!(names("lie"), vec!["bed_1".to_string()]);
    }

    /// Steps said in words go to the objects their words name, by name or, unnamed, by category.
    #[test]
    fn steps_said_in_words_resolve_to_what_they_name() {
        let scene = crate::scene::procedural::default_scene();
        let a =
            crate::scene::analyse(std::sync::Arc::new(scene.clone()), Default::default(), |_| {}, || false).unwrap();
        let names = |a: &SceneAnalysis, text: &str| -> Vec<Vec<String>> {
            let steps = resolve(&parse(text).unwrap(), a).unwrap();
            steps.iter().map(|s| s.objects.iter().map(|&i| a.objects[i].name.clone()).collect()).collect()
        };
        let said = names(&a, "Sit on that sofa, then lie down on the bed, and then stand by the window.");
        let written: Vec<String> = parse("Sit on that sofa, reach for the lamp, sit in the living room")
            .unwrap()
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(
            written,
            ["sit on the sofa", "reach to the lamp", "sit in the living room"],
            "as the editor writes them back"
        );
        assert_eq!(said[..2], [vec!["sofa_1".to_string()], vec!["bed_1".to_string()]]);
        assert_eq!(said[2], vec!["window_1".to_string(), "window_2".to_string()]);
        assert_eq!(names(&a, "stand by the door")[0], ["door_1", "door_2"]);
        // A chair, not the armchair; "chair 2" is `chair_2`.
        assert_eq!(names(&a, "sit on a chair")[0], ["chair_1", "chair_2", "chair_3", "chair_4", "chair_5"]);
        assert_eq!(names(&a, "touch chair 2")[0], ["chair_2"]);
        let unknown = resolve(&parse("stand by the fireplace").unwrap(), &a).unwrap_err();
        assert!(matches!(&unknown, ProgramError::UnknownObject { name, .. } if name == "fireplace"), "{unknown}");
        let refused = resolve(&parse("sit on the lamp").unwrap(), &a).unwrap_err();
        assert!(matches!(refused, ProgramError::DoesNotAfford { .. }), "{refused}");
        // Unnamed, a couch is the sofa by its shape.
        let mut unnamed = scene;
        for (i, o) in unnamed.objects.iter_mut().enumerate() {
            (o.name, o.name_category) = (format!("node_{i}"), None);
        }
        let b = crate::scene::analyse(std::sync::Arc::new(unnamed), Default::default(), |_| {}, || false).unwrap();
        let sofa = a.objects.iter().position(|o| o.name == "sofa_1").unwrap();
        assert_eq!(names(&b, "sit on the couch")[0], [format!("node_{sofa}")]);
    }

    /// A place said after the target picks, of what the words name, the ones near it by walking; a
    /// room is where its furniture is; "at" a piece that does not afford the step goes to what does
    /// beside it. The default scene: a living room (west) and a bedroom (east, the bed and the desk)
    /// with a window in each one's north wall.
    #[test]
    fn a_place_said_with_the_target_picks_what_is_near_it() {
        let scene = std::sync::Arc::new(crate::scene::procedural::default_scene());
        let a = crate::scene::analyse(scene, Default::default(), |_| {}, || false).unwrap();
        let names = |text: &str| -> Vec<String> {
            let step = resolve(&parse(text).unwrap(), &a).unwrap_or_else(|e| panic!("{text}: {e}")).remove(0);
            step.objects.iter().map(|&i| a.objects[i].name.clone()).collect()
        };
        assert_eq!(names("sit at the desk"), ["chair_5"]);
        assert_eq!(names("sit on the chair in the bedroom"), ["chair_5"]);
        assert_eq!(names("stand by the window in the bedroom"), ["window_2"]);
        assert_eq!(names("reach for the lamp by the sofa"), ["lamp_1"]);
        assert_eq!(names("walk to the bedroom"), ["bed_1"]);
        assert_eq!(names("sit at the table"), ["chair_1", "chair_2", "chair_3", "chair_4", "stool_1"]);
        // The table's two chairs on the window's side (1.3 m from it; the other two 2.8 m), and the
        // desk's chair by the bedroom's window.
        assert_eq!(names("sit on the chair by the window"), ["chair_2", "chair_4", "chair_5"]);
        // Each picked chair is nearer a window than each other chair, seen from above.
        let window_gap = |name: &str| {
            let o = a.objects.iter().find(|o| o.name == name).unwrap();
            a.objects
                .iter()
                .filter(|w| w.category == Category::Window)
                .map(|w| o.box_distance(w.bounds.center()))
                .fold(f32::INFINITY, f32::min)
        };
        assert!(window_gap("chair_4") + 1.0 < window_gap("chair_3"));
        let refused = |text: &str| resolve(&parse(text).unwrap(), &a).unwrap_err();
        let far = refused("sit by the door");
        assert!(matches!(&far, ProgramError::NothingBeside { nearest, .. } if nearest == "sofa_1"), "{far}");
        let unknown = refused("sit on the chair by the fireplace");
        assert!(matches!(&unknown, ProgramError::UnknownObject { name, .. } if name == "fireplace"), "{unknown}");
        // On it, not at it: a table is no seat.
        assert!(matches!(refused("sit on the table"), ProgramError::DoesNotAfford { .. }));
    }
}
