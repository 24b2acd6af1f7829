//! One character's action program as the panel edits it: a list of steps and its text form
//! (`sit@sofa_1; lie@bed; stand@(1.20,0.40)`), kept in sync both ways. Editing the list rewrites
//! the text; typing re-parses it, and text that does not parse keeps the last good list and says why.

use crate::scene::SceneAnalysis;
use crate::scene::affordance::Affordance;
use crate::synth::steps::{self, ProgramError, Step, StepAction, StepSpec, TargetSpec};

#[derive(Clone, Debug, Default, PartialEq)]
pub struct ProgramEditor {
    steps: Vec<StepSpec>,
    /// The text field's content; after typing into it call [`ProgramEditor::text_edited`].
    pub text: String,
    parse_error: Option<String>,
}

impl ProgramEditor {
    pub fn steps(&self) -> &[StepSpec] {
        &self.steps
    }

    /// Why the text does not parse (naming the step), while it does not.
    pub fn parse_error(&self) -> Option<&str> {
        self.parse_error.as_deref()
    }

    pub fn push(&mut self, spec: StepSpec) {
        self.steps.push(spec);
        self.sync_text();
    }

    pub fn move_up(&mut self, i: usize) {
        if i > 0 && i < self.steps.len() {
            self.steps.swap(i - 1, i);
            self.sync_text();
        }
    }

    pub fn move_down(&mut self, i: usize) {
        if i + 1 < self.steps.len() {
            self.steps.swap(i, i + 1);
            self.sync_text();
        }
    }

    pub fn remove(&mut self, i: usize) {
        if i < self.steps.len() {
            self.steps.remove(i);
            self.sync_text();
        }
    }

    pub fn set_action(&mut self, i: usize, action: StepAction) {
        if let Some(s) = self.steps.get_mut(i) {
            s.action = action;
            self.sync_text();
        }
    }

    pub fn clear(&mut self) {
        self.steps.clear();
        self.sync_text();
    }

    /// Re-parses [`ProgramEditor::text`]. Blank text is an empty program, not an error.
    pub fn text_edited(&mut self) {
        if self.text.trim().trim_matches(';').trim().is_empty() {
            self.steps.clear();
            self.parse_error = None;
            return;
        }
        match steps::parse(&self.text) {
            Ok(specs) => {
                self.steps = specs;
                self.parse_error = None;
            }
            Err(e) => self.parse_error = Some(e.to_string()),
        }
    }

    fn sync_text(&mut self) {
        self.text = self.steps.iter().map(ToString::to_string).collect::<Vec<_>>().join("; ");
        self.parse_error = None;
    }

    /// Every step resolved against the scene, or every step's error (each names its step).
    pub fn resolve(&self, analysis: &SceneAnalysis) -> Result<Vec<Step>, Vec<ProgramError>> {
        let (mut ok, mut errors) = (Vec::new(), Vec::new());
        for (i, spec) in self.steps.iter().enumerate() {
            match steps::resolve_one(i + 1, spec, analysis) {
                Ok(s) => ok.push(s),
                Err(e) => errors.push(e),
            }
        }
        if errors.is_empty() { Ok(ok) } else { Err(errors) }
    }

    /// Everything that keeps this program from running, as the panel shows it in red: the parse
    /// error, else the resolve errors, one per bad step.
    pub fn problems(&self, analysis: Option<&SceneAnalysis>) -> Vec<String> {
        if let Some(e) = &self.parse_error {
            return vec![e.clone()];
        }
        match analysis.map(|a| self.resolve(a)) {
            Some(Err(errors)) => errors.iter().map(ToString::to_string).collect(),
            _ => Vec::new(),
        }
    }
}

/// The actions a step at `target` can take: what the object affords (sit needs a seat, ...) plus
/// standing, squatting and walking beside it; standing, squatting and walking at a floor point;
/// everything anywhere.
pub fn actions_for(target: &TargetSpec, analysis: Option<&SceneAnalysis>) -> Vec<StepAction> {
    match target {
        TargetSpec::Object(name) => {
            let affords = analysis
                .and_then(|a| a.objects.iter().find(|o| o.name.eq_ignore_ascii_case(name)))
                .map(|o| o.affordances.clone())
                .unwrap_or_default();
            StepAction::ALL
                .into_iter()
                .filter(|a| a.needs() == Affordance::StandOn || affords.contains(&a.needs()))
                .collect()
        }
        TargetSpec::Point(..) => vec![StepAction::Stand, StepAction::Squat, StepAction::WalkTo],
        // Words may name several objects: any action, the resolve says what they afford.
        TargetSpec::Anywhere | TargetSpec::Described(_) => StepAction::ALL.to_vec(),
    }
}

/// A floor point as the text form writes it (two decimals), so the list and the text agree.
pub fn floor_target(x: f32, z: f32) -> TargetSpec {
    let r = |v: f32| (v * 100.0).round() / 100.0;
    TargetSpec::Point(r(x), r(z))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Types `text` into the field, as the panel does.
    fn typed(e: &mut ProgramEditor, text: &str) {
        e.text = text.to_string();
        e.text_edited();
    }

    fn spec(action: StepAction, target: TargetSpec) -> StepSpec {
        StepSpec { action, target }
    }

    #[test]
    fn list_edits_rewrite_the_text() {
        let mut e = ProgramEditor::default();
        e.push(spec(StepAction::Sit, TargetSpec::Object("sofa_1".into())));
        e.push(spec(StepAction::Lie, TargetSpec::Object("bed".into())));
        e.push(spec(StepAction::Stand, floor_target(1.204, 0.4)));
        assert_eq!(e.text, "sit@sofa_1; lie@bed; stand@(1.20,0.40)");
        e.move_up(2);
        assert_eq!(e.text, "sit@sofa_1; stand@(1.20,0.40); lie@bed");
        e.move_down(0);
        assert_eq!(e.text, "stand@(1.20,0.40); sit@sofa_1; lie@bed");
        // Out of range moves do nothing.
        e.move_up(0);
        e.move_down(2);
        e.remove(7);
        assert_eq!(e.steps().len(), 3);
        e.set_action(0, StepAction::WalkTo);
        assert_eq!(e.steps()[0].action, StepAction::WalkTo);
        e.remove(1);
        assert_eq!(e.text, "walk@(1.20,0.40); lie@bed");
        e.clear();
        assert!(e.steps().is_empty() && e.text.is_empty());
    }

    #[test]
    fn typing_reparses_and_bad_text_keeps_the_list_and_names_the_step() {
        let mut e = ProgramEditor::default();
        typed(&mut e, "sit@sofa_1; lie @ bed");
        assert_eq!(e.steps().len(), 2);
        assert!(e.parse_error().is_none());
        typed(&mut e, "sit@sofa_1; fly@bed");
        assert_eq!(e.steps().len(), 2, "the last good list stays");
        let err = e.parse_error().expect("an error");
        assert!(err.contains("step 2") && err.contains("fly"), "{err}");
        assert_eq!(e.problems(None), vec![err.to_string()]);
        typed(&mut e, "stand@(1,");
        assert!(e.parse_error().is_some_and(|m| m.contains("step 1")));
        // Fixing the text clears the error; blank text is an empty program, not an error.
        typed(&mut e, "walk@(0.5,-1)");
        assert!(e.parse_error().is_none());
        assert_eq!(e.steps()[0].target, TargetSpec::Point(0.5, -1.0));
        typed(&mut e, "  ; ");
        assert!(e.steps().is_empty() && e.parse_error().is_none());
        // A list edit after a bad text replaces it with the list's text.
        typed(&mut e, "sit@sofa; ???");
        e.push(spec(StepAction::Reach, TargetSpec::Anywhere));
        assert_eq!(e.text, "reach");
        assert!(e.parse_error().is_none());
    }

    #[test]
    fn round_trip_of_every_action_and_target() {
        let mut e = ProgramEditor::default();
        for a in StepAction::ALL {
            e.push(spec(a, TargetSpec::Object("table_2".into())));
            e.push(spec(a, floor_target(-3.0, 2.5)));
            e.push(spec(a, TargetSpec::Anywhere));
        }
        let list = e.steps().to_vec();
        let mut again = ProgramEditor::default();
        typed(&mut again, &e.text);
        assert_eq!(again.steps(), &list[..]);
    }

    #[test]
    fn floor_points_offer_floor_actions_and_anywhere_offers_all() {
        assert_eq!(
            actions_for(&TargetSpec::Point(0.0, 0.0), None),
            vec![StepAction::Stand, StepAction::Squat, StepAction::WalkTo]
        );
        assert_eq!(actions_for(&TargetSpec::Anywhere, None).len(), StepAction::ALL.len());
        // An unknown object (or no analysis yet) affords nothing but the floor beside it.
        let beside = actions_for(&TargetSpec::Object("ghost".into()), None);
        assert!(beside.iter().all(|a| a.needs() == Affordance::StandOn) && beside.len() == 3);
    }

    #[test]
    fn resolve_errors_name_each_bad_step_against_a_real_scene() {
        let scene = std::sync::Arc::new(crate::scene::procedural::default_scene());
        let analysis = crate::scene::analyse(scene, Default::default(), |_| {}, || false).expect("analysis");
        let seat = analysis.objects.iter().find(|o| o.affordances.contains(&Affordance::Sit)).expect("a seat");
        let hard = analysis
            .objects
            .iter()
            .find(|o| !o.affordances.contains(&Affordance::Sit) && !o.affordances.contains(&Affordance::Lie))
            .expect("an object to neither sit nor lie on");
        let offered = actions_for(&TargetSpec::Object(seat.name.clone()), Some(&analysis));
        assert!(offered.contains(&StepAction::Sit) && offered.contains(&StepAction::WalkTo), "{offered:?}");
        assert!(!actions_for(&TargetSpec::Object(hard.name.clone()), Some(&analysis)).contains(&StepAction::Sit));

        let mut e = ProgramEditor::default();
        typed(&mut e, &format!("sit@{}; sit@{}; walk@no_such_thing", seat.name, hard.name));
        assert!(e.parse_error().is_none());
        let problems = e.problems(Some(&analysis));
        assert_eq!(problems.len(), 2, "{problems:?}");
        assert!(problems[0].starts_with("step 2") && problems[0].contains(&hard.name), "{}", problems[0]);
        assert!(problems[1].starts_with("step 3") && problems[1].contains("no_such_thing"), "{}", problems[1]);
        e.remove(2);
        e.remove(1);
        assert!(e.problems(Some(&analysis)).is_empty());
        assert_eq!(e.resolve(&analysis).map(|s| s.len()), Ok(1));
    }
}
