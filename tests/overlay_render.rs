//! The overlay pass, headless (lavapipe in CI): a disc on open floor shows in its colour where it
//! projects, one behind a box is hidden by it (depth-tested), a line shows along its projection, a
//! translucent quad tints the floor without covering it, and an empty overlay changes nothing.

use glam::{Vec2, Vec3};
use scenewalk::{
    gpu::GpuContext,
    render::{FrameParams, OrbitCamera, Overlay, SceneRenderer, offscreen},
    scene::{Mesh, Scene, SceneObject, units::FrameFix},
};

const SIZE: [u32; 2] = [320, 240];
const RED: [f32; 4] = [1.0, 0.0, 0.0, 1.0];
const BLUE: [f32; 4] = [0.0, 0.0, 1.0, 1.0];
const GREEN: [f32; 4] = [0.0, 1.0, 0.0, 1.0];

fn quad(corners: [Vec3; 4], normal: Vec3, color: [f32; 4]) -> Mesh {
    Mesh { positions: corners.to_vec(), normals: vec![normal; 4], indices: vec![0, 1, 2, 0, 2, 3], color }
}

/// A 3 m floor and a closed 1 m box standing on it at the origin.
fn scene() -> Scene {
    let h = 3.0;
    let grey = [0.6, 0.6, 0.6, 1.0];
    let floor = quad(
        [Vec3::new(-h, 0.0, -h), Vec3::new(-h, 0.0, h), Vec3::new(h, 0.0, h), Vec3::new(h, 0.0, -h)],
        Vec3::Y,
        grey,
    );
    let tan = [0.7, 0.55, 0.35, 1.0];
    let (a, b) = (Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 1.0, 0.5));
    let c = |x: bool, y: bool, z: bool| {
        Vec3::new(if x { b.x } else { a.x }, if y { b.y } else { a.y }, if z { b.z } else { a.z })
    };
    let faces = vec![
        quad([c(false, true, false), c(false, true, true), c(true, true, true), c(true, true, false)], Vec3::Y, tan),
        quad([c(false, false, true), c(true, false, true), c(true, true, true), c(false, true, true)], Vec3::Z, tan),
        quad(
            [c(true, false, false), c(false, false, false), c(false, true, false), c(true, true, false)],
            -Vec3::Z,
            tan,
        ),
        quad([c(true, false, true), c(true, false, false), c(true, true, false), c(true, true, true)], Vec3::X, tan),
        quad(
            [c(false, false, false), c(false, false, true), c(false, true, true), c(false, true, false)],
            -Vec3::X,
            tan,
        ),
    ];
    let objects = vec![
        SceneObject { name: "floor".into(), name_category: None, meshes: vec![floor] },
        SceneObject { name: "box".into(), name_category: None, meshes: faces },
    ];
    Scene { name: "box on a floor".into(), objects, frame: FrameFix::identity() }
}

fn camera() -> OrbitCamera {
    OrbitCamera { target: Vec3::new(0.0, 0.5, 0.0), yaw: 0.0, pitch: 0.5, distance: 5.0, fov_y: 45f32.to_radians() }
}

fn screen(p: Vec3) -> (u32, u32) {
    let clip = camera().view_proj(SIZE[0] as f32 / SIZE[1] as f32) * p.extend(1.0);
    let x = (clip.x / clip.w * 0.5 + 0.5) * SIZE[0] as f32;
    let y = (0.5 - clip.y / clip.w * 0.5) * SIZE[1] as f32;
    (x as u32, y as u32)
}

struct Image(Vec<u8>);

impl Image {
    fn px(&self, (x, y): (u32, u32)) -> [i16; 3] {
        let i = ((y * SIZE[0] + x) * 4) as usize;
        [self.0[i], self.0[i + 1], self.0[i + 2]].map(i16::from)
    }

    /// Writes `<OVERLAY_RENDER_OUT>/<name>.png` when that variable is set, to look at.
    fn save(&self, name: &str) {
        if let Some(dir) = std::env::var_os("OVERLAY_RENDER_OUT") {
            let path = std::path::Path::new(&dir).join(format!("{name}.png"));
            image::save_buffer(&path, &self.0, SIZE[0], SIZE[1], image::ColorType::Rgba8).expect("write png");
        }
    }
}

fn render(ctx: &GpuContext, renderer: &mut SceneRenderer, overlay: &Overlay) -> Image {
    renderer.set_overlay(&ctx.device, &ctx.queue, overlay);
    let params = FrameParams { camera: camera(), selected: None, hovered: None, show_grid: false };
    let job = offscreen::render_frame_to_rgba(&ctx.device, &ctx.queue, renderer, &params, &[], SIZE);
    Image(pollster::block_on(job).expect("render"))
}

#[test]
fn overlays_show_where_they_project_and_the_scene_hides_them() {
    let ctx = GpuContext::headless_blocking().expect("no GPU adapter: install mesa-vulkan-drivers");
    let mut renderer = SceneRenderer::new(&ctx.device, 1);
    renderer.set_scene(&ctx.device, &ctx.queue, &scene(), 0.0);
    let plain = render(&ctx, &mut renderer, &Overlay::default());

    let open = Vec3::new(1.5, 0.01, 1.0);
    let hidden = Vec3::new(0.0, 0.01, -0.9);
    let (l0, l1) = (Vec3::new(-2.2, 0.01, 1.6), Vec3::new(-1.0, 0.01, 1.6));
    let tint = (Vec2::new(1.2, -1.6), Vec2::new(2.0, -0.9));
    let mut overlay = Overlay::default();
    overlay.disc(open, 0.2, RED);
    overlay.disc(hidden, 0.15, BLUE);
    overlay.line(l0, l1, GREEN);
    overlay.quad_xz(tint.0, tint.1, 0.01, [1.0, 0.0, 0.0, 0.5]);
    let image = render(&ctx, &mut renderer, &overlay);
    image.save("overlay");

    let [r, g, b] = image.px(screen(open));
    assert!(r > 200 && g < 40 && b < 40, "the open disc is red: {:?}", [r, g, b]);
    let under = screen(hidden);
    assert_eq!(image.px(under), plain.px(under), "the box hides the disc behind it");
    assert!(plain.px(under)[0] > plain.px(under)[2] + 20, "and that pixel is the tan box");

    // A one-pixel line: look for green within two pixels of its projected midpoint.
    let (mx, my) = screen((l0 + l1) * 0.5);
    let green = (my - 2..=my + 2).any(|y| {
        let [r, g, b] = image.px((mx, y));
        g > 200 && r < 60 && b < 60
    });
    assert!(green, "the line shows at its projection");

    let centre = screen(Vec3::new((tint.0.x + tint.1.x) * 0.5, 0.0, (tint.0.y + tint.1.y) * 0.5));
    let ([r0, g0, _], [r1, g1, _]) = (plain.px(centre), image.px(centre));
    assert!(r1 > r0 + 20 && g1 + 20 < g0 && g1 > 20, "the translucent quad tints the floor: {r0},{g0} -> {r1},{g1}");

    // Clearing the overlay gives the plain picture back.
    let cleared = render(&ctx, &mut renderer, &Overlay::default());
    assert!(cleared.0 == plain.0, "an empty overlay draws nothing");
}
