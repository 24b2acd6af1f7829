//! Import and analysis of real files: every CC0 Quaternius furniture GLB imports with the scale fix,
//! seats are found on chairs and couches and lying surfaces on beds; malformed glTF gives errors;
//! instanced meshes, several primitives per mesh and texture-only materials load.

use std::{path::PathBuf, sync::Arc};

use scenewalk::scene::{
    self, AnalysisOptions, SceneError,
    affordance::{Affordance, SurfaceKind},
    import,
};

fn furniture_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/furniture/quaternius-house-interior")
}

fn furniture(name: &str) -> PathBuf {
    let p = furniture_dir().join(name);
    assert!(p.exists(), "{} is missing: the shared data folder must sit beside the repository", p.display());
    p
}

fn analyse(path: &std::path::Path) -> (scene::Scene, scene::SceneAnalysis) {
    let s = import::from_path(path, None).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let s = Arc::new(s);
    // Coarser voxels keep a test over 100+ files quick; surfaces do not depend on the SDF.
    let opts = AnalysisOptions { voxel: 0.1, ..Default::default() };
    let a = scene::analyse(s.clone(), opts, |_| {}, || false).expect("analysis");
    (Arc::try_unwrap(s).unwrap_or_else(|s| (*s).clone()), a)
}

#[test]
fn every_furniture_file_imports_at_real_scale() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(furniture_dir())
        .expect("furniture folder")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "glb"))
        .collect();
    files.sort();
    assert!(files.len() >= 100, "expected the 123 Quaternius GLBs, found {}", files.len());
    for f in &files {
        let s = import::from_path(f, None).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert!(s.triangle_count() > 0, "{}", f.display());
        let name = f.file_stem().unwrap().to_string_lossy().to_string();
        let h = s.bounds().size().y;
        // The pack is ~2x real scale: the fix must bring furniture into human ranges.
        if name.starts_with("Door_") {
            assert!((1.8..2.4).contains(&h), "{name}: door {h:.2} m high after '{}'", s.frame.reason);
        }
        if name.starts_with("Chair_") || name.starts_with("Couch_") {
            assert!((0.6..1.3).contains(&h), "{name}: {h:.2} m high after '{}'", s.frame.reason);
        }
    }
}

#[test]
fn chairs_and_couches_afford_sitting() {
    for name in [
        "Chair_1",
        "Chair_2",
        "Chair_3",
        "Chair_4",
        "Stool",
        "Couch_Small1",
        "Couch_Medium1",
        "Couch_Large1",
        "Couch_L",
    ] {
        let (_, a) = analyse(&furniture(&format!("{name}.glb")));
        let o = &a.objects[0];
        assert!(o.affordances.contains(&Affordance::Sit), "{name}: no seat among {:?}", o.surfaces);
        let seat = o
            .surfaces
            .iter()
            .filter(|s| matches!(s.kind, SurfaceKind::Seat | SurfaceKind::Lying))
            .map(|s| s.height_above_floor)
            .fold(0.0, f32::max);
        assert!((0.3..0.75).contains(&seat), "{name}: seat at {seat:.2} m");
    }
}

#[test]
fn beds_afford_lying() {
    for name in ["Bed_Single", "Bed_King", "Bed_Bunk"] {
        let (_, a) = analyse(&furniture(&format!("{name}.glb")));
        let o = &a.objects[0];
        assert!(o.affordances.contains(&Affordance::Lie), "{name}: no lying surface among {:?}", o.surfaces);
    }
}

fn expect_err(bytes: &[u8], what: &str) -> SceneError {
    match import::from_bytes(bytes, what, None) {
        Ok(s) => panic!("{what}: imported {} triangles instead of failing", s.triangle_count()),
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.contains(what), "{what}: message must name the file: {msg}");
            e
        }
    }
}

fn glb_parts(bytes: &[u8]) -> (serde_json::Value, Vec<u8>) {
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let json: serde_json::Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let bin_start = 20 + json_len + 8;
    (json, bytes[bin_start..].to_vec())
}

fn glb(json: &serde_json::Value, bin: &[u8]) -> Vec<u8> {
    let mut j = serde_json::to_vec(json).unwrap();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    out.extend_from_slice(&(b.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&b);
    out
}

#[test]
fn malformed_files_give_errors_not_panics() {
    let good = std::fs::read(furniture("Chair_1.glb")).unwrap();
    assert!(import::from_bytes(&good, "chair.glb", None).is_ok());

    for cut in [10, 100, good.len() / 2, good.len() - 7] {
        expect_err(&good[..cut], "truncated.glb");
    }
    expect_err(b"not a gltf at all", "garbage.glb");
    expect_err(b"{\"asset\":{\"version\":\"2.0\"},\"scenes\":[{\"nodes\":[]}],\"scene\":0}", "empty.gltf");

    let (json, bin) = glb_parts(&good);
    // Indices pointing past the vertices.
    let mut bad = bin.clone();
    let idx_acc = json["meshes"][0]["primitives"][0]["indices"].as_u64().unwrap() as usize;
    let view = &json["bufferViews"][json["accessors"][idx_acc]["bufferView"].as_u64().unwrap() as usize];
    let off = view["byteOffset"].as_u64().unwrap_or(0) as usize
        + json["accessors"][idx_acc]["byteOffset"].as_u64().unwrap_or(0) as usize;
    let ct = json["accessors"][idx_acc]["componentType"].as_u64().unwrap();
    let size = if ct == 5125 { 4 } else { 2 };
    bad[off..off + size].fill(0xff);
    let e = expect_err(&glb(&json, &bad), "bad_indices.glb");
    assert!(e.to_string().contains("out of range"), "{e}");

    // NaN vertex positions.
    let mut bad = bin.clone();
    let pos_acc = json["meshes"][0]["primitives"][0]["attributes"]["POSITION"].as_u64().unwrap() as usize;
    let view = &json["bufferViews"][json["accessors"][pos_acc]["bufferView"].as_u64().unwrap() as usize];
    let off = view["byteOffset"].as_u64().unwrap_or(0) as usize
        + json["accessors"][pos_acc]["byteOffset"].as_u64().unwrap_or(0) as usize;
    bad[off..off + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let e = expect_err(&glb(&json, &bad), "nan.glb");
    assert!(e.to_string().contains("NaN"), "{e}");

    // No meshes: drop the mesh from every node.
    let mut no_mesh = json.clone();
    for n in no_mesh["nodes"].as_array_mut().unwrap() {
        n.as_object_mut().unwrap().remove("mesh");
    }
    let e = expect_err(&glb(&no_mesh, &bin), "no_meshes.glb");
    assert!(matches!(e, SceneError::NoMeshes { .. }), "{e}");
}

#[test]
fn units_can_be_overridden() {
    use scene::units::{FrameFix, UpAxis};
    let s = import::from_path(&furniture("Chair_1.glb"), Some(FrameFix::user(UpAxis::Y, 1.0))).unwrap();
    let auto = import::from_path(&furniture("Chair_1.glb"), None).unwrap();
    let ratio = s.bounds().size().y / auto.bounds().size().y;
    assert!((ratio - 1.0 / auto.frame.scale).abs() < 1e-3, "override ignored: {ratio}");
}

#[test]
fn instanced_meshes_several_primitives_and_texture_only_materials_load() {
    // One mesh of two primitives (a quad each), drawn by two nodes; the second primitive's material
    // has only a base colour texture (an embedded 4x4 PNG, sRGB (0, 128, 255)).
    let quad: Vec<f32> = vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 1.0];
    let indices: Vec<u16> = vec![0, 2, 1, 0, 3, 2];
    let mut png = Vec::new();
    image::RgbImage::from_pixel(4, 4, image::Rgb([0, 128, 255]))
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    let mut bin: Vec<u8> = quad.iter().flat_map(|f| f.to_le_bytes()).collect();
    bin.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    let png_at = bin.len();
    bin.extend(&png);
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [
            {"name": "left", "mesh": 0},
            {"name": "right", "mesh": 0, "translation": [3.0, 0.0, 0.0]}
        ],
        "meshes": [{"primitives": [
            {"attributes": {"POSITION": 0}, "indices": 1, "material": 0},
            {"attributes": {"POSITION": 0}, "indices": 1, "material": 1}
        ]}],
        "materials": [
            {"pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.0, 0.0, 1.0]}},
            {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}
        ],
        "textures": [{"source": 0}],
        "images": [{"bufferView": 2, "mimeType": "image/png"}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 0.0, 1.0]},
            {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 12},
            {"buffer": 0, "byteOffset": png_at, "byteLength": png.len()}
        ],
        "buffers": [{"byteLength": bin.len()}]
    });
    let s = import::from_bytes(&glb(&json, &bin), "instanced.glb", Some(scene::units::FrameFix::identity()))
        .expect("imports");
    assert_eq!(s.objects.len(), 2, "a node each");
    for (o, dx) in s.objects.iter().zip([0.0, 3.0]) {
        assert_eq!(o.meshes.len(), 2, "{}: a mesh per primitive", o.name);
        assert!((o.bounds().min.x - dx).abs() < 1e-6, "{} placed by its own node", o.name);
        assert_eq!(o.meshes[0].color, [1.0, 0.0, 0.0, 1.0]);
        // sRGB 128 is linear 0.216; the factor (white by default) times the texture's mean.
        let c = o.meshes[1].color;
        assert!(c[0].abs() < 1e-3 && (c[1] - 0.216).abs() < 0.01 && (c[2] - 1.0).abs() < 1e-3, "{c:?}");
    }
}
