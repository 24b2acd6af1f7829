//! The well-formed inputs the mutations start from, built from the project's own writers and assets so
//! the corpus needs nothing from `../shared/data` (the furniture pack is used for composing when present).

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use base64::Engine;
use rand::{Rng, seq::IndexedRandom};
use rand_chacha::ChaCha8Rng;
use scenewalk::{
    body::BodyModel,
    motion::{
        self,
        clip::{Action, Clip, ClipMeta},
        matching::MatchingDb,
    },
    scene::{self, SceneAnalysis},
};
use serde_json::{Value, json};

use super::mutate;

pub struct Seeds {
    scene: Vec<u8>,
    motion: Vec<u8>,
    body: Vec<u8>,
    pub body_points: String,
    bvh: String,
    cards: Vec<String>,
    onnx: Vec<u8>,
    onnx_card: Value,
    plan_text: String,
    pub plan_name: String,
    pub furniture: Option<PathBuf>,
    labels_text: String,
    matching: Vec<u8>,
    /// Behind a lock: label corrections are applied to it and undone.
    pub analysis: Mutex<SceneAnalysis>,
    object_names: Vec<String>,
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn read(rel: &str) -> Vec<u8> {
    std::fs::read(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// A small furnished room: the procedural bedroom of seed 3.
fn seed_scene() -> scene::Scene {
    scene::procedural::generate(&scene::procedural::RoomSpec { layout: scene::procedural::Layout::Bedroom, seed: 3 })
}

impl Seeds {
    pub fn scene_seed() -> Vec<u8> {
        scene::export::to_glb(&seed_scene()).expect("export the seed room")
    }

    pub fn build() -> Seeds {
        let scene = seed_scene();
        let analysis = scene::analyse(Arc::new(scene.clone()), Default::default(), |_| {}, || false).expect("analyse");
        let object_names = scene.objects.iter().map(|o| o.name.clone()).collect::<Vec<_>>();
        let glb = scene::export::to_glb(&scene).expect("export");

        let matching = read("models/matching.bin");
        let skel = &BodyModel::canonical().skeleton;
        let db = MatchingDb::from_bytes(skel, &matching, "matching.bin").expect("the committed database");
        let poses: Vec<_> = (0..40).map(|f| db.pose(f)).collect();
        let clip = Clip {
            name: "fuzz".into(),
            meta: ClipMeta {
                dataset: "fuzz".into(),
                files: vec![],
                performer: "fuzz".into(),
                style: None,
                content: "walk".into(),
                licence: "test".into(),
                derived: None,
            },
            labels: vec![Action::Walk; poses.len()],
            contacts: vec![[true, false]; poses.len()],
            poses,
        };
        let motion = motion::gltf_export::clip_to_glb(&clip, BodyModel::canonical(), None).expect("export a take");
        let bvh = motion::write_bvh(&motion::to_source(&clip, skel));

        let cards = ["pose", "pose_b1", "place_refiner", "place_refiner_b1", "mapper", "motion"]
            .iter()
            .filter_map(|n| std::fs::read_to_string(root().join(format!("models/{n}.json"))).ok())
            .collect::<Vec<_>>();
        assert!(!cards.is_empty(), "no model cards in models/");
        let mut onnx_card: Value =
            serde_json::from_slice(&read("tests/fixtures/nn/tiny_mlp.json")).expect("the fixture card");
        // Without its hash, a damaged ONNX reaches the runtime instead of failing the hash check.
        onnx_card.as_object_mut().expect("an object").remove("sha256");

        let plan_text = String::from_utf8(read("assets/rooms/quaternius_living.json")).expect("utf-8");
        let plan_name = serde_json::from_str::<Value>(&plan_text).expect("json")["name"].as_str().expect("name").into();
        let furniture = root().join("../shared/data/furniture/quaternius-house-interior");
        let labels_text = serde_json::to_string_pretty(&json!({"objects": {
            object_names[0].clone(): {"category": "bed", "affordances": ["lie", "sit"]},
            object_names[object_names.len() / 2].clone(): {"category": "chair"},
            object_names[object_names.len() - 1].clone(): {"affordances": ["touch"]},
        }}))
        .expect("json");

        Seeds {
            scene: glb,
            motion,
            body: read("assets/body/body.glb"),
            body_points: String::from_utf8(read("assets/body/body_points.json")).expect("utf-8"),
            bvh,
            cards,
            onnx: read("tests/fixtures/nn/tiny_mlp.onnx"),
            onnx_card,
            plan_text,
            plan_name,
            furniture: furniture.is_dir().then_some(furniture),
            labels_text,
            matching,
            analysis: Mutex::new(analysis),
            object_names,
        }
    }

    /// Bytes mutated, or (more often) the JSON chunk mutated and the GLB rebuilt around it.
    fn glb(rng: &mut ChaCha8Rng, glb: &[u8]) -> (Vec<u8>, String) {
        match rng.random_range(0..4) {
            0 => mutate::bytes(rng, glb),
            k => {
                let (doc, bin) = mutate::split_glb(glb);
                let (doc, what) = if k == 1 { mutate::json(rng, &doc) } else { mutate::gltf(rng, &doc) };
                (mutate::join_glb(&doc, &bin), what)
            }
        }
    }

    pub fn scene_glb(&self, rng: &mut ChaCha8Rng) -> (Vec<u8>, String) {
        Self::glb(rng, &self.scene)
    }

    /// The seed room as glTF JSON with its buffer in a data URI, then its JSON mutated.
    pub fn scene_gltf(&self, rng: &mut ChaCha8Rng) -> (Vec<u8>, String) {
        let (mut doc, bin) = mutate::split_glb(&self.scene);
        let uri =
            format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(&bin));
        doc["buffers"][0]["uri"] = json!(uri);
        let (doc, what) = if rng.random_bool(0.5) { mutate::gltf(rng, &doc) } else { mutate::json(rng, &doc) };
        (serde_json::to_vec(&doc).expect("json"), what)
    }

    pub fn motion_glb(&self, rng: &mut ChaCha8Rng) -> (Vec<u8>, String) {
        Self::glb(rng, &self.motion)
    }

    pub fn body_glb(&self, rng: &mut ChaCha8Rng) -> (Vec<u8>, String) {
        Self::glb(rng, &self.body)
    }

    pub fn bvh(&self, rng: &mut ChaCha8Rng) -> (String, String) {
        Self::text(rng, &self.bvh)
    }

    /// Text mutations, now and then two of them, now and then raw bytes (not UTF-8).
    fn text(rng: &mut ChaCha8Rng, seed: &str) -> (String, String) {
        if rng.random_bool(0.1) {
            let (b, what) = mutate::bytes(rng, seed.as_bytes());
            return (String::from_utf8_lossy(&b).into_owned(), what);
        }
        let (t, w1) = mutate::text(rng, seed);
        if rng.random_bool(0.3) {
            let (t, w2) = mutate::text(rng, &t);
            return (t, format!("{w1}, {w2}"));
        }
        (t, w1)
    }

    /// Even cases damage the skeleton, odd ones the clip.
    pub fn asf_amc(&self, rng: &mut ChaCha8Rng, i: usize) -> (String, String, String) {
        if i.is_multiple_of(2) {
            let (asf, what) = Self::text(rng, ASF);
            (asf, AMC.to_string(), format!("asf: {what}"))
        } else {
            let (amc, what) = Self::text(rng, AMC);
            (ASF.to_string(), amc, format!("amc: {what}"))
        }
    }

    pub fn deepmimic(&self, rng: &mut ChaCha8Rng) -> (String, String) {
        let frames: Vec<Vec<f64>> = (0..3)
            .map(|f| {
                let mut v = vec![0.0333, 0.0, 0.9, 0.01 * f64::from(f)];
                for len in [4, 4, 4, 4, 1, 4, 4, 1, 4, 1, 4, 4, 1] {
                    v.extend(if len == 4 { vec![1.0, 0.0, 0.0, 0.0] } else { vec![0.1] });
                }
                v
            })
            .collect();
        let doc = json!({"Loop": "wrap", "Frames": frames});
        if rng.random_bool(0.5) {
            let (v, what) = mutate::json(rng, &doc);
            (serde_json::to_string(&v).expect("json"), what)
        } else {
            Self::text(rng, &serde_json::to_string_pretty(&doc).expect("json"))
        }
    }

    /// A program of the scene's objects and actions, then its text mutated.
    pub fn program(&self, rng: &mut ChaCha8Rng) -> (String, String) {
        let actions = ["sit", "lie", "stand", "reach", "squat", "walk", "fly", ""];
        let steps: Vec<String> = (0..rng.random_range(1..6))
            .map(|_| {
                let a = *actions.choose(rng).expect("non-empty");
                match rng.random_range(0..3) {
                    0 => a.to_string(),
                    1 => format!("{a}@{}", self.object_names.choose(rng).expect("objects")),
                    _ => format!("{a} {:.1} {:.1}", rng.random_range(-9.0..9.0), rng.random_range(-9.0..9.0)),
                }
            })
            .collect();
        let text = steps.join("; ");
        let (t, what) = Self::text(rng, &text.replace("; ", "\n"));
        (t.replace('\n', "; "), format!("'{text}' then {what}"))
    }

    pub fn card(&self, rng: &mut ChaCha8Rng) -> (String, String) {
        let card = self.cards.choose(rng).expect("cards");
        Self::json_or_text(rng, card)
    }

    fn json_or_text(rng: &mut ChaCha8Rng, text: &str) -> (String, String) {
        if rng.random_bool(0.6) {
            let doc: Value = serde_json::from_str(text).expect("seed json");
            let (v, what) = mutate::json(rng, &doc);
            (serde_json::to_string_pretty(&v).expect("json"), what)
        } else {
            Self::text(rng, text)
        }
    }

    /// A damaged ONNX with its card, or the intact ONNX with a damaged card.
    pub fn onnx(&self, rng: &mut ChaCha8Rng) -> (Vec<u8>, String, String) {
        if rng.random_bool(0.75) {
            let (b, what) = mutate::bytes(rng, &self.onnx);
            (b, self.onnx_card.to_string(), format!("onnx: {what}"))
        } else {
            let (card, what) = mutate::json(rng, &self.onnx_card);
            (self.onnx.clone(), card.to_string(), format!("card: {what}"))
        }
    }

    pub fn plan(&self, rng: &mut ChaCha8Rng) -> (String, String) {
        Self::json_or_text(rng, &self.plan_text)
    }

    pub fn labels(&self, rng: &mut ChaCha8Rng) -> (String, String) {
        Self::json_or_text(rng, &self.labels_text)
    }

    pub fn matching(&self, rng: &mut ChaCha8Rng) -> (Vec<u8>, String) {
        mutate::bytes(rng, &self.matching)
    }
}

// The ASF reader's own test skeleton and clip (length 0.0254 makes one ASF unit one metre).
const ASF: &str = include_str!("../fixtures/motion/tiny.asf");
const AMC: &str = include_str!("../fixtures/motion/tiny.amc");
