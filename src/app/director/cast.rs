//! The characters that get programs: each has a name, a body colour, a start spot and a program.
//! Spots the user did not pick are spread over open floor so no two start on top of each other.

use std::sync::Arc;

use glam::Vec3;

use super::editor::ProgramEditor;
use crate::body::BodyModel;
use crate::character::Character;
use crate::render::characters::PALETTE;
use crate::scene::SceneAnalysis;

/// As many characters as the palette has distinct colours.
pub const MAX_CAST: usize = PALETTE.len();
// Several characters at once is the point of the crowd planner: at least three.
const _: () = assert!(MAX_CAST >= 3);

#[derive(Clone, Debug)]
pub struct CastMember {
    pub name: String,
    /// Linear RGB, the body's colour and its routes' and anchors' in the overlays.
    pub color: [f32; 3],
    /// A floor point the user picked; `None`: a default spot.
    pub start: Option<Vec3>,
    pub program: ProgramEditor,
    /// Walking style (a style of the matching database); `None`: any.
    pub style: Option<String>,
    /// The user's character this one wears; `None`: the mannequin in `color`.
    pub body: Option<Arc<Character>>,
}

impl CastMember {
    /// The body it plans and is drawn with.
    pub fn model(&self) -> &BodyModel {
        self.body.as_deref().map_or(BodyModel::canonical(), |c| &c.body)
    }
}

#[derive(Clone, Debug)]
pub struct Cast {
    pub members: Vec<CastMember>,
    pub selected: usize,
    /// Names keep counting up after removals, so a name never comes back for someone else.
    named: usize,
}

impl Default for Cast {
    fn default() -> Self {
        let mut cast = Cast { members: Vec::new(), selected: 0, named: 0 };
        cast.add();
        cast
    }
}

impl Cast {
    /// Adds a character (selected) in the first colour no one wears; `None` when the cast is full.
    pub fn add(&mut self) -> Option<usize> {
        if self.members.len() >= MAX_CAST {
            return None;
        }
        let color =
            PALETTE.iter().find(|c| !self.members.iter().any(|m| m.color == **c)).copied().unwrap_or(PALETTE[0]);
        self.named += 1;
        self.members.push(CastMember {
            name: format!("Character {}", self.named),
            color,
            start: None,
            program: ProgramEditor::default(),
            style: None,
            body: None,
        });
        self.selected = self.members.len() - 1;
        Some(self.selected)
    }

    /// Removes character `i`; the last one stays (there is always someone to program).
    pub fn remove(&mut self, i: usize) {
        if self.members.len() > 1 && i < self.members.len() {
            self.members.remove(i);
            self.selected = self.selected.min(self.members.len() - 1);
        }
    }

    pub fn selected(&self) -> &CastMember {
        &self.members[self.selected.min(self.members.len() - 1)]
    }

    pub fn selected_mut(&mut self) -> &mut CastMember {
        let i = self.selected.min(self.members.len() - 1);
        &mut self.members[i]
    }

    /// A new scene: picked spots belong to the old one.
    pub fn forget_spots(&mut self) {
        for m in &mut self.members {
            m.start = None;
        }
    }

    /// Every member's start spot on the floor: the picked one, else an open spot near `centre`
    /// ([`WalkableGrid::start_spots`](crate::scene::WalkableGrid::start_spots)).
    pub fn start_spots(&self, analysis: &SceneAnalysis, centre: Vec3) -> Vec<Vec3> {
        let picked: Vec<Option<Vec3>> = self.members.iter().map(|m| m.start).collect();
        analysis.walkable.start_spots(centre, &picked)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::walkable::SPOT_SPACING;

    #[test]
    fn add_and_remove_keep_colours_distinct_and_someone_selected() {
        let mut cast = Cast::default();
        assert_eq!(cast.members.len(), 1);
        cast.remove(0);
        assert_eq!(cast.members.len(), 1, "the last character stays");
        while cast.add().is_some() {}
        assert_eq!(cast.members.len(), MAX_CAST);
        for (i, a) in cast.members.iter().enumerate() {
            assert!(cast.members[i + 1..].iter().all(|b| b.color != a.color && b.name != a.name));
        }
        cast.selected = MAX_CAST - 1;
        cast.remove(MAX_CAST - 1);
        assert_eq!(cast.selected, MAX_CAST - 2);
        // Two colours free: the newcomer takes the first of them.
        cast.remove(0);
        cast.add();
        assert_eq!(cast.selected().color, PALETTE[0]);
        assert!(!cast.members.iter().any(|m| m.color == PALETTE[MAX_CAST - 1]));
        assert_eq!(cast.selected().name, format!("Character {}", MAX_CAST + 1));
    }

    #[test]
    fn default_spots_are_walkable_and_apart() {
        let scene = Arc::new(crate::scene::procedural::default_scene());
        let analysis = crate::scene::analyse(scene.clone(), Default::default(), |_| {}, || false).expect("analysis");
        let mut cast = Cast::default();
        cast.add();
        cast.add();
        let picked = analysis.walkable.open_spot_near(scene.bounds().center(), 0.5).expect("a spot");
        cast.members[1].start = Some(picked);
        let spots = cast.start_spots(&analysis, scene.bounds().center());
        assert_eq!(spots.len(), 3);
        assert_eq!(spots[1], picked);
        for (i, a) in spots.iter().enumerate() {
            assert!(analysis.walkable.is_walkable(*a), "{a}");
            for b in &spots[i + 1..] {
                assert!(a.distance(*b) >= SPOT_SPACING - 1e-4, "{a} {b}");
            }
        }
        cast.forget_spots();
        assert!(cast.members.iter().all(|m| m.start.is_none()));
    }
}
