//! A take on the user's own rig: GLB with the rig's joints (names, hierarchy, count), its mesh and
//! materials and one animation per program step; BVH on the same joints.

use std::ops::Range;

use super::Character;
use crate::motion::clip::{Action, Clip};
use crate::motion::{GlbExportError, SkinMaterial};
use crate::scene::Scene;

/// `clip` (poses on the character's fitted body) as poses on its rig's world-aligned skeleton.
pub fn on_rig(character: &Character, clip: &Clip) -> Clip {
    Clip { poses: clip.poses.iter().map(|p| character.rig_pose(p)).collect(), ..clip.clone() }
}

/// The rig, its mesh and materials, playing `clips` (poses on the fitted body), one animation each,
/// in `scene` with its `moved` objects moving.
pub fn to_glb(
    character: &Character,
    clips: &[Clip],
    scene: Option<&Scene>,
    moved: &[crate::motion::MovedObject],
) -> Result<Vec<u8>, GlbExportError> {
    let materials: Vec<SkinMaterial> = character
        .rig
        .materials
        .iter()
        .map(|m| SkinMaterial { name: m.name.clone(), color: m.color, indices: m.indices.clone() })
        .collect();
    let on_rig: Vec<Clip> = clips.iter().map(|c| on_rig(character, c)).collect();
    crate::motion::clips_to_glb(&on_rig, &character.rig_body(), &materials, scene, moved)
}

/// `clip` as BVH on the rig's joints.
pub fn to_bvh(character: &Character, clip: &Clip) -> String {
    crate::motion::write_bvh(&crate::motion::to_source(&on_rig(character, clip), &character.rig_skeleton()))
}

/// Splits a program's motion into one span per step: a step's span runs from where the walk to it
/// begins (the first walking frame after the previous step's hold began) to where the next one's
/// begins; the last runs to the end. `holds` are (step name, first frame of its hold); a step without
/// a hold (not reached) gets no span.
pub fn step_spans(holds: &[(String, Option<usize>)], labels: &[Action], frames: usize) -> Vec<(String, Range<usize>)> {
    let reached: Vec<(&String, usize)> = holds.iter().filter_map(|(n, f)| Some((n, (*f)?.min(frames)))).collect();
    let mut starts = vec![0];
    for w in reached.windows(2) {
        let (hold, next) = (w[0].1, w[1].1);
        let walk =
            (hold..next).find(|&t| labels.get(t) == Some(&Action::Walk)).unwrap_or(hold.max(next.saturating_sub(1)));
        starts.push(walk);
    }
    starts.push(frames);
    reached
        .iter()
        .enumerate()
        .filter(|(k, _)| starts[k + 1] > starts[*k])
        .map(|(k, (name, _))| ((*name).clone(), starts[k]..starts[k + 1]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_split_where_the_next_walk_begins() {
        use Action::{Sit, Stand, Walk};
        let labels = [Walk, Walk, Sit, Sit, Stand, Walk, Walk, Stand, Stand, Stand];
        let holds = vec![("sit".to_string(), Some(2)), ("lost".to_string(), None), ("stand".to_string(), Some(7))];
        let spans = step_spans(&holds, &labels, labels.len());
        assert_eq!(spans, vec![("sit".to_string(), 0..5), ("stand".to_string(), 5..10)]);
    }
}
