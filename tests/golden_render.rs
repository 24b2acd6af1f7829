//! Golden image of the default scene rendered headless (lavapipe in CI), with the app's startup
//! character: the rest pose on an open walkable spot near the scene's centre.
//!
//! Tolerance: a pixel fails when any channel differs by more than 12/255; the test fails when more
//! than 1% of pixels fail (software rasterisers differ slightly in edge coverage and shadow PCF).
//! `UPDATE_GOLDEN=1` rewrites the reference; a failure writes `-actual` and `-diff` PNGs beside it.

use std::path::PathBuf;
use std::sync::Arc;

use scenewalk::{
    body::{Pose, Skeleton},
    gpu::GpuContext,
    render::{CharacterDraw, FrameParams, OrbitCamera, SceneRenderer, characters::PALETTE, offscreen},
    scene,
};

const SIZE: [u32; 2] = [480, 320];

#[test]
fn default_scene_matches_golden_image() {
    let ctx =
        GpuContext::headless_blocking().expect("no GPU adapter: install mesa-vulkan-drivers (scripts/install-deps.sh)");
    let scene = Arc::new(scene::procedural::default_scene());
    let analysis = scene::analyse(scene.clone(), Default::default(), |_| {}, || false).expect("analysis");
    let mut renderer = SceneRenderer::new(&ctx.device, 1);
    renderer.set_scene(&ctx.device, &ctx.queue, &scene, 0.0);
    // As the app places it (app::SceneWalkApp::character_spot).
    let spot = analysis.walkable.open_spot_near(scene.bounds().center(), 1.0).expect("a walkable spot");
    let mut pose = Pose::rest(Skeleton::canonical());
    pose.root += spot;
    let character = CharacterDraw::new(pose, PALETTE[0]);
    let mut camera = OrbitCamera::framing(scene.bounds());
    camera.yaw = 0.5;
    camera.pitch = 0.9;
    let params = FrameParams { camera, selected: Some(1), hovered: None, show_grid: true };
    let characters = [character];
    let render = offscreen::render_frame_to_rgba(&ctx.device, &ctx.queue, &renderer, &params, &characters, SIZE);
    let pixels = pollster::block_on(render).expect("render");

    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let golden = dir.join("default_scene.png");
    if std::env::var_os("UPDATE_GOLDEN").is_some() || !golden.exists() {
        std::fs::create_dir_all(&dir).unwrap();
        image::save_buffer(&golden, &pixels, SIZE[0], SIZE[1], image::ColorType::Rgba8).unwrap();
        assert!(
            std::env::var_os("UPDATE_GOLDEN").is_some(),
            "golden image was missing: wrote {}, commit it",
            golden.display()
        );
        return;
    }
    let reference = image::open(&golden).expect("golden png").to_rgba8();
    assert_eq!(reference.dimensions(), (SIZE[0], SIZE[1]));
    let mut failed = 0usize;
    let mut diff = vec![0u8; pixels.len()];
    for (i, (a, b)) in pixels.chunks(4).zip(reference.as_raw().chunks(4)).enumerate() {
        let d = a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).max().unwrap_or(0);
        if d > 12 {
            failed += 1;
            diff[i * 4..i * 4 + 4].copy_from_slice(&[255, 0, 0, 255]);
        } else {
            diff[i * 4..i * 4 + 4].copy_from_slice(&[a[0] / 3, a[1] / 3, a[2] / 3, 255]);
        }
    }
    let fraction = failed as f64 / (SIZE[0] * SIZE[1]) as f64;
    if fraction > 0.01 {
        image::save_buffer(dir.join("default_scene-actual.png"), &pixels, SIZE[0], SIZE[1], image::ColorType::Rgba8)
            .unwrap();
        image::save_buffer(dir.join("default_scene-diff.png"), &diff, SIZE[0], SIZE[1], image::ColorType::Rgba8)
            .unwrap();
        panic!(
            "{:.2}% of pixels differ from {} (limit 1%); see -actual/-diff PNGs",
            fraction * 100.0,
            golden.display()
        );
    }
    // Not blank: the room has many colours.
    let distinct: std::collections::HashSet<&[u8]> = pixels.chunks(4).collect();
    assert!(distinct.len() > 200, "only {} colours: blank render?", distinct.len());
}
