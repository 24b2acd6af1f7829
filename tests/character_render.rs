//! Skinned characters in the renderer, headless (lavapipe in CI): two bodies with different poses on a
//! floor, checked by their pixels (silhouette place, size and proportions, shadows, contact discs,
//! highlight), GPU skinning against CPU skinning, and the mesh winding the pipeline's culling assumes.

use glam::{Quat, Vec3};
use scenewalk::{
    body::{BodyModel, Joint, Pose, Skeleton},
    gpu::GpuContext,
    render::{CharacterDraw, FrameParams, MAX_CHARACTERS, OrbitCamera, SceneRenderer, characters::PALETTE, offscreen},
    scene::{Mesh, Scene, SceneObject, units::FrameFix},
};

const SIZE: [u32; 2] = [320, 240];
const LEFT_X: f32 = -0.7;
const RIGHT_X: f32 = 0.7;

fn floor_scene() -> Scene {
    let h = 3.0;
    let mesh = Mesh {
        positions: vec![Vec3::new(-h, 0.0, -h), Vec3::new(h, 0.0, -h), Vec3::new(h, 0.0, h), Vec3::new(-h, 0.0, h)],
        normals: vec![Vec3::Y; 4],
        indices: vec![0, 2, 1, 0, 3, 2],
        color: [0.6, 0.6, 0.6, 1.0],
    };
    let floor = SceneObject { name: "floor".into(), name_category: None, meshes: vec![mesh] };
    Scene { name: "floor".into(), objects: vec![floor], frame: FrameFix::identity() }
}

fn camera() -> OrbitCamera {
    OrbitCamera { target: Vec3::new(0.0, 0.85, 0.0), yaw: 0.0, pitch: 0.3, distance: 4.2, fov_y: 45f32.to_radians() }
}

fn params() -> FrameParams {
    FrameParams { camera: camera(), selected: None, hovered: None, show_grid: false }
}

fn at(mut pose: Pose, x: f32) -> Pose {
    pose.root += Vec3::new(x, 0.0, 0.0);
    pose
}

fn rest() -> Pose {
    Pose::rest(Skeleton::canonical())
}

/// Both arms raised above the shoulders, the head turned: a pose unlike the rest pose.
fn arms_up() -> Pose {
    let mut p = rest();
    p.rotations[Joint::LeftArm.index()] = Quat::from_rotation_z(2.4);
    p.rotations[Joint::RightArm.index()] = Quat::from_rotation_z(-2.4);
    p.rotations[Joint::Head.index()] = Quat::from_rotation_y(0.6);
    p
}

fn two(left: Pose, right: Pose) -> Vec<CharacterDraw> {
    vec![CharacterDraw::new(at(left, LEFT_X), PALETTE[0]), CharacterDraw::new(at(right, RIGHT_X), PALETTE[1])]
}

struct Image(Vec<u8>);

impl Image {
    /// Writes the image as `<CHARACTER_RENDER_OUT>/<name>.png` when that variable is set, to look at.
    fn save(&self, name: &str) {
        if let Some(dir) = std::env::var_os("CHARACTER_RENDER_OUT") {
            let path = std::path::Path::new(&dir).join(format!("{name}.png"));
            image::save_buffer(&path, &self.0, SIZE[0], SIZE[1], image::ColorType::Rgba8).expect("write png");
        }
    }

    fn px(&self, x: u32, y: u32) -> [u8; 3] {
        let i = ((y * SIZE[0] + x) * 4) as usize;
        [self.0[i], self.0[i + 1], self.0[i + 2]]
    }

    /// Pixels of a body: the floor and the background are grey, the palette colours are not.
    fn body_mask(&self) -> Vec<bool> {
        self.0.chunks(4).map(|p| p[..3].iter().max().unwrap() - p[..3].iter().min().unwrap() > 25).collect()
    }
}

fn render(renderer: &SceneRenderer, ctx: &GpuContext, characters: &[CharacterDraw]) -> Image {
    let params = params();
    let job = offscreen::render_frame_to_rgba(&ctx.device, &ctx.queue, renderer, &params, characters, SIZE);
    Image(pollster::block_on(job).expect("render"))
}

fn setup(ctx: &GpuContext) -> SceneRenderer {
    let mut renderer = SceneRenderer::new(&ctx.device, 1);
    renderer.set_scene(&ctx.device, &ctx.queue, &floor_scene(), 0.0);
    renderer
}

/// (min x, min y, max x, max y, count) of the mask's pixels with `lo <= x < hi`.
fn bbox(mask: &[bool], lo: u32, hi: u32) -> (u32, u32, u32, u32, usize) {
    let mut b = (u32::MAX, u32::MAX, 0, 0, 0);
    for y in 0..SIZE[1] {
        for x in lo..hi {
            if mask[(y * SIZE[0] + x) as usize] {
                b = (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y), b.4 + 1);
            }
        }
    }
    b
}

/// Pixel row of a world point.
fn screen_y(p: Vec3) -> f32 {
    let clip = camera().view_proj(SIZE[0] as f32 / SIZE[1] as f32) * p.extend(1.0);
    (0.5 - clip.y / clip.w * 0.5) * SIZE[1] as f32
}

fn screen_x(p: Vec3) -> f32 {
    let clip = camera().view_proj(SIZE[0] as f32 / SIZE[1] as f32) * p.extend(1.0);
    (clip.x / clip.w * 0.5 + 0.5) * SIZE[0] as f32
}

#[test]
fn two_posed_characters_stand_where_expected_and_cast_shadows() {
    let ctx = GpuContext::headless_blocking().expect("no GPU adapter: install mesa-vulkan-drivers");
    let renderer = setup(&ctx);
    let background = render(&renderer, &ctx, &[]);
    let image = render(&renderer, &ctx, &two(rest(), arms_up()));
    image.save("two_poses");
    let mask = image.body_mask();
    assert!(!background.body_mask().iter().any(|&m| m), "the empty floor has no colour");
    let mid = SIZE[0] / 2;
    let total = (SIZE[0] * SIZE[1]) as usize;

    // The rest-pose body, left: where its feet and head project, about 1.67 m tall, taller than wide.
    let (x0, y0, x1, y1, n) = bbox(&mask, 0, mid);
    assert!(n > total / 100 && n < total / 5, "left silhouette covers {n} of {total} pixels");
    let (feet, head) = (screen_y(Vec3::new(LEFT_X, 0.0, 0.0)), screen_y(Vec3::new(LEFT_X, 1.666, 0.0)));
    assert!((y1 as f32 - feet).abs() < 6.0, "feet at row {y1}, the floor under them at {feet:.0}");
    assert!((y0 as f32 - head).abs() < 6.0, "head top at row {y0}, 1.67 m projects to {head:.0}");
    let centre = screen_x(Vec3::new(LEFT_X, 0.9, 0.0));
    assert!(((x0 + x1) as f32 * 0.5 - centre).abs() < 6.0, "left body centred at {x0}..{x1}, expected {centre:.0}");
    assert!((y1 - y0) as f32 > 1.3 * (x1 - x0) as f32, "upright: {}x{} pixels", x1 - x0, y1 - y0);
    // Lit in its own colour: blue over red for PALETTE[0].
    let blue =
        (x0..=x1).flat_map(|x| (y0..=y1).map(move |y| (x, y))).filter(|&(x, y)| mask[(y * SIZE[0] + x) as usize]);
    let (r, b) = blue.fold((0u64, 0u64), |(r, b), (x, y)| {
        let p = image.px(x, y);
        (r + u64::from(p[0]), b + u64::from(p[2]))
    });
    assert!(b > r, "the left body is blue-ish (sum r {r}, b {b})");

    // Arms up, right: the hands reach above the head, so its silhouette starts higher.
    let (_, ry0, _, ry1, rn) = bbox(&mask, mid, SIZE[0]);
    assert!(rn > total / 100 && rn < total / 5, "right silhouette covers {rn} pixels");
    assert!(ry0 + 8 < y0, "raised hands top at row {ry0}, the rest pose's head at {y0}");
    assert!((ry1 as f32 - screen_y(Vec3::new(RIGHT_X, 0.0, 0.0))).abs() < 6.0, "right feet on the floor");

    // Shadows: grey floor pixels darker than without the bodies.
    let darker = (0..total)
        .filter(|&i| !mask[i])
        .filter(|&i| {
            let (a, b) = (&image.0[i * 4..i * 4 + 3], &background.0[i * 4..i * 4 + 3]);
            a.iter().zip(b).all(|(x, y)| i16::from(*x) + 15 < i16::from(*y))
        })
        .count();
    assert!(darker > 300, "only {darker} floor pixels are in the bodies' shadows");

    // Different poses give different pictures: swap them and the left silhouette changes.
    let swapped = render(&renderer, &ctx, &two(arms_up(), rest())).body_mask();
    let changed = (0..total).filter(|&i| (i as u32 % SIZE[0]) < mid && swapped[i] != mask[i]).count();
    assert!(changed > 300, "swapping the poses changed only {changed} pixels");
}

#[test]
fn contact_discs_and_highlight_show() {
    let ctx = GpuContext::headless_blocking().expect("no GPU adapter: install mesa-vulkan-drivers");
    let renderer = setup(&ctx);
    let plain = render(&renderer, &ctx, &two(rest(), rest()));
    let mut marked = two(rest(), rest());
    marked[0].contacts = [true, true];
    marked[1].highlight = Some([1.0, 0.55, 0.1]);
    let image = render(&renderer, &ctx, &marked);
    image.save("contacts_highlight");
    let green = |p: [u8; 3]| {
        let [r, g, b] = p.map(i16::from);
        g > r + 40 && g > b + 30
    };
    let (mid, feet) = (SIZE[0] / 2, screen_y(Vec3::new(LEFT_X, 0.0, 0.0)));
    let discs: Vec<(u32, u32)> = (0..SIZE[1])
        .flat_map(|y| (0..SIZE[0]).map(move |x| (x, y)))
        .filter(|&(x, y)| green(image.px(x, y)) && !green(plain.px(x, y)))
        .collect();
    assert!(discs.len() > 20, "only {} disc pixels", discs.len());
    assert!(discs.iter().all(|&(x, y)| x < mid && (y as f32 - feet).abs() < 12.0), "discs lie under the left feet");
    let body = plain.body_mask();
    let right: Vec<usize> = (0..body.len()).filter(|&i| body[i] && (i as u32 % SIZE[0]) >= mid).collect();
    let tinted = right.iter().filter(|&&i| i16::from(image.0[i * 4]) > i16::from(plain.0[i * 4]) + 20).count();
    assert!(tinted * 2 > right.len(), "the highlight tinted {tinted} of {} pixels", right.len());
    // More characters than the renderer holds: the extra ones are skipped, nothing fails.
    let crowd: Vec<CharacterDraw> =
        (0..MAX_CHARACTERS + 2).map(|i| CharacterDraw::new(at(rest(), i as f32 * 0.3 - 1.5), PALETTE[i % 6])).collect();
    render(&renderer, &ctx, &crowd);
}

#[test]
fn gpu_skinning_renders_like_cpu_skinning() {
    let ctx = GpuContext::headless_blocking().expect("no GPU adapter: install mesa-vulkan-drivers");
    let cpu = setup(&ctx);
    let gpu = setup(&ctx);
    pollster::block_on(gpu.enable_gpu_skinning(&ctx)).expect("GPU skinning on a compute device");
    assert_eq!((cpu.skinning_backend(), gpu.skinning_backend()), ("CPU", "GPU compute"));
    for characters in [two(rest(), arms_up()), two(arms_up(), rest())] {
        let (a, b) = (render(&cpu, &ctx, &characters), render(&gpu, &ctx, &characters));
        let differ =
            a.0.chunks(4).zip(b.0.chunks(4)).filter(|(p, q)| p.iter().zip(*q).any(|(x, y)| x.abs_diff(*y) > 8)).count();
        // Same sums in the same order; only fused multiply-adds may move an edge pixel.
        assert!(differ * 1000 < (SIZE[0] * SIZE[1]) as usize, "{differ} pixels differ between GPU and CPU skinning");
        assert!(a.body_mask().iter().filter(|&&m| m).count() > 1000, "bodies drawn");
    }
}

#[test]
fn body_mesh_is_wound_counter_clockwise_outwards() {
    // The character pipeline culls back faces: a reversed winding would draw the body inside out.
    let m = BodyModel::canonical();
    let outward = m
        .indices
        .chunks_exact(3)
        .filter(|t| {
            let p = |k: usize| Vec3::from(m.positions[t[k] as usize]);
            let n: Vec3 = (0..3).map(|k| Vec3::from(m.normals[t[k] as usize])).sum();
            (p(1) - p(0)).cross(p(2) - p(0)).dot(n) > 0.0
        })
        .count();
    let all = m.triangle_count();
    assert!(outward * 1000 >= all * 999, "{outward} of {all} triangles face along their normals");
}

/// A user's character is drawn with its own mesh and its materials' colours, beside a mannequin in the
/// palette colour: the canonical body's GLB (its one skin-coloured material) loaded as a character is
/// warm where the mannequin beside it is blue.
#[test]
fn a_users_character_wears_its_own_materials() {
    use scenewalk::character::Character;
    use scenewalk::render::BodyRef;
    let ctx = GpuContext::headless_blocking().expect("no GPU adapter: install mesa-vulkan-drivers");
    let mut renderer = setup(&ctx);
    // The canonical body's own file, as a user would hand in any rigged GLB.
    let glb = include_bytes!("../assets/body/body.glb");
    let user = BodyRef(std::sync::Arc::new(Character::from_glb("user", glb).unwrap()));
    renderer.set_bodies(&ctx.device, &ctx.queue, std::slice::from_ref(&user));
    let mut characters = two(rest(), Pose { root: user.0.body.skeleton.offsets[0], ..rest() });
    characters[1].body = Some(user);
    let img = render(&renderer, &ctx, &characters);
    img.save("user_character");
    let mask = img.body_mask();
    let mean = |lo: u32, hi: u32| {
        let (mut sum, mut n) = ([0f32; 3], 0f32);
        for y in 0..SIZE[1] {
            for x in lo..hi {
                if mask[(y * SIZE[0] + x) as usize] {
                    let p = img.px(x, y);
                    (0..3).for_each(|k| sum[k] += f32::from(p[k]));
                    n += 1.0;
                }
            }
        }
        assert!(n > 200.0, "a body between columns {lo} and {hi}");
        sum.map(|s| s / n)
    };
    let half = SIZE[0] / 2;
    let (mannequin, user) = (mean(0, half), mean(half, SIZE[0]));
    assert!(mannequin[2] > mannequin[0] + 20.0, "the mannequin is in its palette blue: {mannequin:?}");
    assert!(user[0] > user[2] + 10.0, "the user's character is in its warm skin material: {user:?}");
}
