//! Steps written as a person says them: "sit on that sofa, then lie on the bed, then stand by the
//! window". A program is split into clauses at `;`, new lines, commas and full stops (not inside a
//! point's parentheses) and at the words "then", "and", "next", "finally"; a clause is either
//! `action[@target]` or a sentence: an action verb in any form (`sitting`, `lay`, `crouch`, `touch`,
//! `go`), then what it is done at, the little words dropped ("down on the", "by the", "in front of
//! that"). What is left names the target ([`TargetSpec::Described`]), resolved by the objects' names
//! and, where no name says it, by their categories ([`super::steps::resolve`]). A place word after it
//! says what it is near ("the chair *by the window*", "the bed in the bedroom"), and "at", "by" or
//! "next to" before it that the step may be done beside it ("sit at the desk": on the desk's chair).

use super::steps::{Description, StepAction, TargetSpec};

/// Words that join clauses.
const JOINS: &[&str] = &["then", "and", "finally", "afterwards", "lastly"];

/// Words around a verb and its target that say nothing of either.
const FILLERS: &[&str] = &[
    "a",
    "an",
    "the",
    "that",
    "this",
    "those",
    "these",
    "my",
    "your",
    "his",
    "her",
    "their",
    "its",
    "it",
    "there",
    "please",
    "now",
    "first",
    "down",
    "up",
    "on",
    "onto",
    "upon",
    "in",
    "into",
    "inside",
    "at",
    "by",
    "near",
    "next",
    "to",
    "beside",
    "front",
    "of",
    "out",
    "over",
    "around",
    "round",
    "towards",
    "toward",
    "against",
    "for",
    "while",
    "with",
    "close",
    "closer",
    "right",
    "somewhere",
    "bit",
    "little",
    "moment",
    "again",
    "go",
    "after",
    "let's",
    "lets",
    "have",
    "take",
];

/// Words after a target that say where it is: what follows names what it is near ("the chair by the
/// window", "the lamp on the desk", "the door of the bedroom").
const PLACES: &[&str] = &[
    "by", "near", "nearest", "closest", "next", "beside", "close", "at", "in", "inside", "on", "under", "beneath",
    "below", "behind", "opposite", "facing", "against", "of", "along",
];

/// Words before a target that put the step beside it rather than on it ("sit at the desk", "sit by the
/// window", "sit next to the lamp", "in front of").
const BESIDE: &[&str] = &["at", "by", "near", "next", "beside", "close", "front"];

/// Words that name a part or side of a target, not a thing of the scene ("the edge of the bed", "the
/// sofa on the left"): dropped, the step goes to the whole object.
const PARTS: &[&str] = &[
    "left", "right", "middle", "centre", "center", "corner", "end", "side", "edge", "top", "far", "other", "foot",
    "head", "back",
];

/// Words that name the whole place, not a thing in it ("stand in the middle of the room", "the chair
/// in the room"): said alone, the step is anywhere, and as what it is near they say nothing.
const WHOLE: &[&str] = &["room", "house", "apartment", "flat", "home", "place"];

/// The action a verb in any of its forms names: the program's own action words
/// ([`StepAction::parse`]), their other forms and a few more verbs.
fn verb(word: &str) -> Option<StepAction> {
    if let Some(action) = StepAction::parse(word) {
        return Some(action);
    }
    let action = match word {
        "sits" | "sitting" | "sat" | "seat" | "seated" | "perch" => StepAction::Sit,
        "lies" | "lying" | "lays" | "laying" | "rest" | "sleep" | "nap" | "recline" | "sprawl" | "stretch" => {
            StepAction::Lie
        }
        // One stands to look at a thing (and at a window faces it: `judge::WINDOW_TURN`).
        "stands" | "standing" | "stood" | "wait" | "stay" | "pause" | "stop" | "look" | "looks" | "looking"
        | "watch" | "gaze" => StepAction::Stand,
        "squats" | "squatting" | "crouch" | "crouches" | "crouching" | "kneel" | "kneels" | "bend" => StepAction::Squat,
        "reaches" | "reaching" | "touches" | "touching" | "grab" | "pick" | "press" => StepAction::Reach,
        "walks" | "walking" | "goes" | "going" | "move" | "moves" | "head" | "wander" | "come" | "approach"
        | "return" => StepAction::WalkTo,
        _ => return None,
    };
    Some(action)
}

/// The clauses of a program, trimmed, empty ones left out (see the module).
pub fn clauses(text: &str) -> Vec<String> {
    let mut pieces: Vec<String> = Vec::new();
    let mut current = String::new();
    let mut depth = 0usize;
    let chars: Vec<char> = text.chars().collect();
    for (i, &c) in chars.iter().enumerate() {
        let sentence_end = c == '.' && chars.get(i + 1).is_none_or(|n| n.is_whitespace());
        match c {
            '(' => depth += 1,
            ')' => depth = depth.saturating_sub(1),
            _ => {}
        }
        if c == ';' || c == '\n' || (depth == 0 && (c == ',' || sentence_end)) {
            pieces.push(std::mem::take(&mut current));
        } else {
            current.push(c);
        }
    }
    pieces.push(current);
    let mut out = Vec::new();
    for piece in pieces {
        let mut clause: Vec<&str> = Vec::new();
        for word in piece.split_whitespace() {
            if JOINS.contains(&word.to_ascii_lowercase().as_str()) {
                out.push(clause.join(" "));
                clause.clear();
            } else {
                clause.push(word);
            }
        }
        out.push(clause.join(" "));
    }
    out.retain(|c| !c.is_empty());
    // "go and sit on the sofa": a bare "go" before another clause is part of it.
    let bare_go = |c: &str| matches!(c.to_ascii_lowercase().as_str(), "go" | "come");
    let mut kept: Vec<String> = Vec::new();
    for (i, c) in out.iter().enumerate() {
        if !(bare_go(c) && i + 1 < out.len()) {
            kept.push(c.clone());
        }
    }
    kept
}

/// A sentence clause's action and target; `Err` with the first word when no verb leads it.
pub fn sentence(clause: &str) -> Result<(StepAction, TargetSpec), String> {
    let words: Vec<String> = clause
        .split_whitespace()
        .map(|w| w.trim_matches(|c: char| !(c.is_alphanumeric() || "_-.()".contains(c))).to_ascii_lowercase())
        .filter(|w| !w.is_empty())
        .collect();
    let first = words.first().cloned().unwrap_or_default();
    let mut at = words.iter().position(|w| verb(w).is_some()).ok_or_else(|| first.clone())?;
    // "go sit on the sofa": the going is the walk there.
    if verb(&words[at]) == Some(StepAction::WalkTo)
        && let Some(k) = words[at + 1..].iter().position(|w| verb(w).is_some_and(|a| a != StepAction::WalkTo))
    {
        at += 1 + k;
    }
    // Only little words before the verb ("please sit"); "fly to the bed" names no action.
    if !words[..at].iter().all(|w| FILLERS.contains(&w.as_str())) {
        return Err(first);
    }
    let action = verb(&words[at]).expect("found above");
    let rest = &words[at + 1..];
    if rest.iter().find(|w| !FILLERS.contains(&w.as_str())).is_some_and(|w| w.starts_with('(')) {
        let written = clause.find('(').map_or("", |i| clause[i..].trim());
        return super::steps::point(written).ok_or(first).map(|p| (action, p));
    }
    Ok((action, described(rest)))
}

/// The target of the words after a verb: what it is, what it is near, and whether the step is said
/// to be beside it. Before the first word of what it is, place words are little words (a "by" or
/// "at" there says beside); after it, the first place word starts what it is near. Part words are
/// dropped wherever they are ("on the edge of the bed" is on the bed).
fn described(rest: &[String]) -> TargetSpec {
    let (mut words, mut near, mut beside, mut placed) = (Vec::new(), Vec::new(), false, false);
    for w in rest.iter().map(String::as_str).filter(|w| !PARTS.contains(w)) {
        let little = FILLERS.contains(&w) || PLACES.contains(&w);
        if words.is_empty() {
            match little {
                true => beside |= BESIDE.contains(&w),
                false => words.push(w.to_string()),
            }
        } else if !placed && PLACES.contains(&w) {
            placed = true;
        } else if !little {
            match placed {
                false => words.push(w.to_string()),
                true => near.push(w.to_string()),
            }
        }
    }
    let whole = |w: &[String]| w.iter().all(|w| WHOLE.contains(&w.as_str()));
    if whole(&near) {
        near.clear();
    }
    match whole(&words) {
        true => TargetSpec::Anywhere,
        false => TargetSpec::Described(Description { words, near, beside }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_program_said_in_words_splits_into_its_steps() {
        let c = clauses("Sit on that sofa, then lie on the bed, and then stand by the window.");
        assert_eq!(c, vec!["Sit on that sofa", "lie on the bed", "stand by the window"]);
        assert_eq!(clauses("go and sit down; stand at (1.2, -0.4)"), vec!["sit down", "stand at (1.2, -0.4)"]);
        assert_eq!(clauses("sit@Couch_L.002; lie @ bed"), vec!["sit@Couch_L.002", "lie @ bed"]);
    }

    #[test]
    fn a_sentence_gives_its_action_and_what_it_is_done_at() {
        let said = |w: &[&str], near: &[&str], beside: bool| {
            let words = |w: &[&str]| w.iter().map(|s| s.to_string()).collect();
            TargetSpec::Described(Description { words: words(w), near: words(near), beside })
        };
        let described = |w: &[&str]| said(w, &[], false);
        assert_eq!(sentence("Sit on that sofa"), Ok((StepAction::Sit, described(&["sofa"]))));
        assert_eq!(sentence("lying down on the bed"), Ok((StepAction::Lie, described(&["bed"]))));
        assert_eq!(
            sentence("stand in front of the kitchen table"),
            Ok((StepAction::Stand, said(&["kitchen", "table"], &[], true)))
        );
        assert_eq!(sentence("please crouch"), Ok((StepAction::Squat, TargetSpec::Anywhere)));
        assert_eq!(sentence("go sit next to the fireplace"), Ok((StepAction::Sit, said(&["fireplace"], &[], true))));
        assert_eq!(sentence("touch chair 2"), Ok((StepAction::Reach, described(&["chair", "2"]))));
        assert_eq!(sentence("look out of the window"), Ok((StepAction::Stand, described(&["window"]))));
        assert_eq!(sentence("sit at the desk"), Ok((StepAction::Sit, said(&["desk"], &[], true))));
        // A place word after the target says what it is near; a part word goes to the whole object.
        assert_eq!(
            sentence("sit on the chair next to the big window"),
            Ok((StepAction::Sit, said(&["chair"], &["big", "window"], false)))
        );
        assert_eq!(
            sentence("lie down on the bed in the bedroom for a bit"),
            Ok((StepAction::Lie, said(&["bed"], &["bedroom"], false)))
        );
        assert_eq!(
            sentence("reach for the lamp on the desk"),
            Ok((StepAction::Reach, said(&["lamp"], &["desk"], false)))
        );
        assert_eq!(sentence("sit on the edge of the bed"), Ok((StepAction::Sit, described(&["bed"]))));
        assert_eq!(sentence("sit on the sofa on the left"), Ok((StepAction::Sit, described(&["sofa"]))));
        assert_eq!(sentence("sit on the nearest chair"), Ok((StepAction::Sit, described(&["chair"]))));
        assert_eq!(sentence("have a seat on the sofa"), Ok((StepAction::Sit, described(&["sofa"]))));
        assert_eq!(sentence("stand in the middle of the room"), Ok((StepAction::Stand, TargetSpec::Anywhere)));
        assert_eq!(sentence("sit on the chair in the room"), Ok((StepAction::Sit, described(&["chair"]))));
        assert_eq!(sentence("sit in the living room"), Ok((StepAction::Sit, described(&["living", "room"]))));
        assert_eq!(sentence("take a nap on the bed"), Ok((StepAction::Lie, described(&["bed"]))));
        assert_eq!(sentence("stretch out on the couch"), Ok((StepAction::Lie, described(&["couch"]))));
        assert_eq!(sentence("walk to (1.5, 2)"), Ok((StepAction::WalkTo, TargetSpec::Point(1.5, 2.0))));
        assert_eq!(sentence("fly to the bed"), Err("fly".into()));
        assert_eq!(sentence("the bed"), Err("the".into()));
    }
}
