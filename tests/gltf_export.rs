//! GLB export: the Khronos glTF validator (run through `web/tools/validate-gltf.mjs`) reports zero
//! errors for generated rooms and for awkward hand-made meshes, the file says what it should (generator,
//! categories, one material per colour, 4-byte aligned chunks), and it re-imports to the same triangles.
//!
//! Needs node and `web/node_modules/gltf-validator`: without them the validator tests fail and say to
//! run `scripts/install-deps.sh`.

mod common;

use std::collections::BTreeSet;

use glam::Vec3;
use scenewalk::scene::export::to_glb;
use scenewalk::scene::import::from_bytes;
use scenewalk::scene::procedural::{Layout, RoomSpec, default_scene, generate};
use scenewalk::scene::units::{FrameFix, UpAxis};
use scenewalk::scene::{Category, Mesh, Scene, SceneError, SceneObject};

fn scenes() -> Vec<Scene> {
    let mut scenes = vec![default_scene()];
    for (layout, seed) in [
        (Layout::LivingRoom, 1),
        (Layout::LivingRoom, 2),
        (Layout::Bedroom, 3),
        (Layout::Bedroom, 4),
        (Layout::Apartment, 5),
    ] {
        scenes.push(generate(&RoomSpec { layout, seed }));
    }
    scenes
}

#[test]
fn generated_rooms_pass_the_khronos_validator() {
    let dir = common::TempDir::new("gltf-export");
    for scene in scenes() {
        let file = dir.0.join(format!("{}.glb", scene.name));
        std::fs::write(&file, to_glb(&scene).expect("export")).expect("write the GLB");
        let report = common::validate_gltf(&file);
        assert_eq!(report["numWarnings"], 0, "{}: validator warnings:\n{report:#}", scene.name);
        assert_eq!(report["mimeType"], "model/gltf-binary");
        assert_eq!(report["info"]["generator"], "scenewalk");
        assert_eq!(report["info"]["totalTriangleCount"], scene.triangle_count(), "{}", scene.name);
    }
}

/// Meshes a generator would not make: no normals, normals of the wrong length, an empty mesh, an object
/// without meshes, colours outside [0, 1] and translucent, u32-range indices over few vertices.
fn awkward_scene() -> Scene {
    let quad = |y: f32| Mesh {
        positions: vec![Vec3::new(0.0, y, 0.0), Vec3::new(0.0, y, 1.0), Vec3::new(1.0, y, 1.0), Vec3::new(1.0, y, 0.0)],
        normals: Vec::new(),
        indices: vec![0, 1, 2, 0, 2, 3],
        color: [1.5, -0.2, 0.5, 0.5],
    };
    let mut long_normals = quad(1.0);
    long_normals.normals = vec![Vec3::new(0.0, 3.0, 0.0); 4];
    long_normals.color = [0.2, 0.4, 0.6, 1.0];
    Scene {
        name: "awkward".into(),
        objects: vec![
            SceneObject {
                name: "floor".into(),
                name_category: Some(Category::Floor),
                meshes: vec![quad(0.0), long_normals],
            },
            SceneObject { name: "nothing".into(), name_category: None, meshes: vec![] },
            SceneObject { name: "empty".into(), name_category: Some(Category::Other), meshes: vec![Mesh::default()] },
        ],
        frame: FrameFix::identity(),
    }
}

#[test]
fn awkward_meshes_pass_the_khronos_validator() {
    let dir = common::TempDir::new("gltf-export-awkward");
    let file = dir.0.join("awkward.glb");
    std::fs::write(&file, to_glb(&awkward_scene()).expect("export")).expect("write the GLB");
    common::validate_gltf(&file);
}

#[test]
fn broken_meshes_are_refused_with_a_reason() {
    let mut scene = awkward_scene();
    scene.objects[0].meshes[0].indices.push(9);
    scene.objects[0].meshes[0].indices.extend([0, 1]);
    match to_glb(&scene) {
        Err(SceneError::Export { reason }) => {
            assert!(reason.contains("floor") && reason.contains("out of range"), "{reason}");
        }
        other => panic!("expected an export error, got {:?}", other.map(|b| b.len())),
    }
    let mut scene = awkward_scene();
    scene.objects[0].meshes[0].positions[0].x = f32::NAN;
    assert!(matches!(to_glb(&scene), Err(SceneError::Export { .. })));
}

/// The JSON and BIN chunks of a GLB, checking the container on the way.
fn chunks(glb: &[u8]) -> (serde_json::Value, &[u8]) {
    let word = |at: usize| u32::from_le_bytes(glb[at..at + 4].try_into().unwrap()) as usize;
    assert_eq!(&glb[0..4], b"glTF");
    assert_eq!(word(4), 2, "GLB version");
    assert_eq!(word(8), glb.len(), "GLB length");
    let json_len = word(12);
    assert_eq!(&glb[16..20], b"JSON");
    assert_eq!(json_len % 4, 0, "JSON chunk padded to 4 bytes");
    let json = serde_json::from_slice(&glb[20..20 + json_len]).expect("JSON chunk");
    let at = 20 + json_len;
    let bin_len = word(at);
    assert_eq!(&glb[at + 4..at + 8], b"BIN\0");
    assert_eq!(bin_len % 4, 0, "BIN chunk padded to 4 bytes");
    assert_eq!(at + 8 + bin_len, glb.len());
    (json, &glb[at + 8..])
}

#[test]
fn glb_carries_names_categories_and_one_material_per_colour() {
    let scene = default_scene();
    let glb = to_glb(&scene).expect("export");
    let (json, bin) = chunks(&glb);
    assert_eq!(json["asset"]["version"], "2.0");
    assert_eq!(json["asset"]["generator"], "scenewalk");
    assert_eq!(json["buffers"].as_array().map(Vec::len), Some(1));
    assert!(json["buffers"][0]["uri"].is_null(), "the buffer lives in the BIN chunk");
    assert!(json["buffers"][0]["byteLength"].as_u64().unwrap() as usize <= bin.len());

    let nodes = json["nodes"].as_array().expect("nodes");
    assert_eq!(nodes.len(), scene.objects.len());
    for (node, object) in nodes.iter().zip(&scene.objects) {
        assert_eq!(node["name"], object.name.as_str());
        let category = serde_json::to_value(object.name_category.expect("category")).unwrap();
        assert_eq!(node["extras"]["category"], category, "{}", object.name);
        assert!(
            node.get("matrix").is_none() && node.get("translation").is_none(),
            "world-space geometry needs no transform"
        );
    }
    assert_eq!(
        nodes.iter().find(|n| n["name"] == "sofa_1").map(|n| n["extras"]["category"].clone()),
        Some("sofa".into())
    );

    let colours: BTreeSet<[u32; 4]> =
        scene.objects.iter().flat_map(|o| &o.meshes).map(|m| m.color.map(f32::to_bits)).collect();
    let materials = json["materials"].as_array().expect("materials");
    assert_eq!(materials.len(), colours.len(), "one material per distinct colour");
    for m in materials {
        let pbr = &m["pbrMetallicRoughness"];
        assert_eq!(pbr["metallicFactor"], 0.0);
        assert!((pbr["roughnessFactor"].as_f64().unwrap() - 0.8).abs() < 1e-6);
        assert_eq!(pbr["baseColorFactor"].as_array().map(Vec::len), Some(4));
    }
    let primitives: usize =
        json["meshes"].as_array().unwrap().iter().map(|m| m["primitives"].as_array().unwrap().len()).sum();
    assert_eq!(primitives, scene.objects.iter().map(|o| o.meshes.len()).sum::<usize>(), "one primitive per mesh");
}

#[test]
fn export_reimports_to_the_same_triangles() {
    for scene in [default_scene(), generate(&RoomSpec { layout: Layout::Bedroom, seed: 9 })] {
        let glb = to_glb(&scene).expect("export");
        let back = from_bytes(&glb, &scene.name, Some(FrameFix::identity())).expect("re-import");
        assert_eq!(back.objects.len(), scene.objects.len(), "{}", scene.name);
        for (a, b) in scene.objects.iter().zip(&back.objects) {
            assert_eq!(a.name, b.name);
            assert_eq!(a.name_category, b.name_category, "{}", a.name);
            assert_eq!(a.meshes.len(), b.meshes.len(), "{}", a.name);
            for (ma, mb) in a.meshes.iter().zip(&b.meshes) {
                assert_eq!(ma.positions, mb.positions, "{}: positions", a.name);
                assert_eq!(ma.indices, mb.indices, "{}: indices", a.name);
                assert_eq!(ma.color, mb.color, "{}: colour", a.name);
                for (na, nb) in ma.normals.iter().zip(&mb.normals) {
                    assert!(na.distance(*nb) < 1e-6, "{}: normal {na} came back as {nb}", a.name);
                }
            }
        }
    }
}

#[test]
fn reimport_with_a_detected_frame_keeps_y_up_metres() {
    for scene in [default_scene(), generate(&RoomSpec { layout: Layout::Bedroom, seed: 9 })] {
        let glb = to_glb(&scene).expect("export");
        let detected = from_bytes(&glb, &scene.name, None).expect("re-import");
        assert_eq!(detected.frame.up, UpAxis::Y, "{}: {}", scene.name, detected.frame.reason);
        assert!((detected.frame.scale - 1.0).abs() < 1e-6, "{}: {}", scene.name, detected.frame.reason);
        assert_eq!(detected.triangle_count(), scene.triangle_count());
    }
}
