//! The user's corrections of the analysis: per object a category and/or the affordances it has, kept
//! in a JSON sidecar beside the scene (`room.glb.labels.json`) and applied after every analysis, by
//! the app and by the CLI (`--labels FILE`).
//!
//! ```json
//! { "objects": { "node_7": { "category": "bed", "affordances": ["lie", "sit", "obstacle"] } } }
//! ```
//! A corrected affordance reshapes the surfaces the pipeline uses: saying an object affords lying
//! turns its largest raised surface into a lying surface, and taking lying away turns its lying
//! surfaces into plain ones (sitting likewise, with seats).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::affordance::{Affordance, ObjectInfo, SurfaceKind};
use super::{Category, SceneAnalysis, SceneError};

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Labels {
    pub objects: BTreeMap<String, Label>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Label {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub category: Option<Category>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub affordances: Option<Vec<Affordance>>,
}

/// Where the sidecar of a scene file lives.
pub fn sidecar(scene_file: &Path) -> PathBuf {
    let mut name = scene_file.file_name().unwrap_or_default().to_os_string();
    name.push(".labels.json");
    scene_file.with_file_name(name)
}

impl Labels {
    pub fn from_json(text: &str, file: &str) -> Result<Labels, SceneError> {
        serde_json::from_str(text)
            .map_err(|e| SceneError::Parse { file: file.to_string(), reason: format!("labels: {e}") })
    }

    pub fn load(path: &Path) -> Result<Labels, SceneError> {
        let file = path.display().to_string();
        let text =
            std::fs::read_to_string(path).map_err(|e| SceneError::Io { file: file.clone(), reason: e.to_string() })?;
        Labels::from_json(&text, &file)
    }

    /// Writes the sidecar whole or not at all ([`crate::atomic`]).
    pub fn save(&self, path: &Path) -> Result<(), SceneError> {
        let io = |e: std::io::Error| SceneError::Io { file: path.display().to_string(), reason: e.to_string() };
        let text = serde_json::to_string_pretty(self).expect("labels serialise");
        crate::atomic::write(path, text).map_err(io)
    }

    /// Applies the corrections to `analysis`; a label naming no object gives a warning (kept in the
    /// analysis' warnings too).
    pub fn apply(&self, analysis: &mut SceneAnalysis) -> Vec<String> {
        let mut warnings = Vec::new();
        for (name, label) in &self.objects {
            match analysis.objects.iter_mut().find(|o| &o.name == name) {
                Some(o) => label.apply(o),
                None => warnings.push(format!("labels: the scene has no object '{name}'")),
            }
        }
        analysis.warnings.extend(warnings.iter().cloned());
        warnings
    }
}

impl Label {
    fn apply(&self, o: &mut ObjectInfo) {
        if let Some(c) = self.category {
            o.category = c;
            o.category_source = "user";
        }
        let Some(wanted) = &self.affordances else { return };
        for (affordance, kind) in [(Affordance::Lie, SurfaceKind::Lying), (Affordance::Sit, SurfaceKind::Seat)] {
            let has = o
                .surfaces
                .iter()
                .any(|s| s.kind == kind || (kind == SurfaceKind::Seat && s.kind == SurfaceKind::Lying));
            if wanted.contains(&affordance) && !has {
                let raised = o
                    .surfaces
                    .iter_mut()
                    .filter(|s| s.height_above_floor > 0.15)
                    .max_by(|a, b| a.area.total_cmp(&b.area));
                if let Some(s) = raised {
                    s.kind = kind;
                    s.why = format!("set by the user: the object affords {}", affordance.label());
                }
            }
            if !wanted.contains(&affordance) {
                for s in o.surfaces.iter_mut().filter(|s| s.kind == kind) {
                    s.kind = SurfaceKind::Other;
                    s.why = format!("set by the user: the object does not afford {}", affordance.label());
                }
            }
        }
        o.affordances = wanted.clone();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{self, procedural};
    use std::sync::Arc;

    #[test]
    fn a_correction_changes_category_affordances_and_surfaces() {
        let mut a =
            scene::analyse(Arc::new(procedural::default_scene()), Default::default(), |_| {}, || false).unwrap();
        let table = a.objects.iter().find(|o| o.category == Category::Table).unwrap().name.clone();
        let bed = a.objects.iter().find(|o| o.category == Category::Bed).unwrap().name.clone();
        let text = format!(
            r#"{{"objects": {{"{table}": {{"category": "bed", "affordances": ["lie", "obstacle"]}},
                "{bed}": {{"affordances": ["obstacle"]}}, "ghost": {{"category": "chair"}}}}}}"#
        );
        let labels = Labels::from_json(&text, "x.labels.json").unwrap();
        let warnings = labels.apply(&mut a);
        assert_eq!(warnings, vec!["labels: the scene has no object 'ghost'".to_string()]);
        let t = a.objects.iter().find(|o| o.name == table).unwrap();
        assert_eq!((t.category, t.category_source), (Category::Bed, "user"));
        assert!(t.surfaces.iter().any(|s| s.kind == SurfaceKind::Lying), "{:?}", t.surfaces);
        let b = a.objects.iter().find(|o| o.name == bed).unwrap();
        assert_eq!(b.affordances, vec![Affordance::Obstacle]);
        assert!(b.surfaces.iter().all(|s| s.kind != SurfaceKind::Lying));
    }

    #[test]
    fn bad_sidecars_say_why() {
        let e = Labels::from_json(r#"{"objects": {"a": {"category": "spaceship"}}}"#, "r.labels.json").unwrap_err();
        assert!(e.to_string().contains("r.labels.json") && e.to_string().contains("spaceship"), "{e}");
        assert!(Labels::from_json(r#"{"object": {}}"#, "r").is_err());
        assert_eq!(sidecar(Path::new("/a/room.glb")), Path::new("/a/room.glb.labels.json"));
    }

    #[test]
    fn saving_round_trips() {
        let dir = std::env::temp_dir().join(format!("sw-labels-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("room.glb.labels.json");
        let mut labels = Labels::default();
        labels.objects.insert("node_3".into(), Label { category: Some(Category::Sofa), affordances: None });
        labels.save(&path).unwrap();
        assert_eq!(Labels::load(&path).unwrap(), labels);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
