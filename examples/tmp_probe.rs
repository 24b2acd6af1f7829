use scenewalk::{
    body::BodyModel,
    character::Character,
    gpu::{Compute, GpuContext},
    nn::Backend,
    render::{BodyRef, CharacterDraw, FrameParams, OrbitCamera, SceneRenderer, characters::PALETTE, offscreen},
    scene,
    synth::{
        networks::Networks,
        program, steps,
        take::{self, CharacterProgram, TakeInputs},
    },
};
use std::sync::Arc;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let file = &args[1];
    let text = args.get(2).cloned().unwrap_or("sit; lie; stand".into());
    let c = Arc::new(Character::from_glb("c", &std::fs::read(file).unwrap()).unwrap());
    println!(
        "height {:.2} joints {} verts {} notes {:?}",
        c.height(),
        c.rig.joints.len(),
        c.body.vertex_count(),
        c.map.notes
    );
    let scene = Arc::new(scene::procedural::default_scene());
    let analysis = scene::analyse(scene.clone(), Default::default(), |_| {}, || false).unwrap();
    let networks = Networks::load(Backend::Tract).unwrap();
    let compute = Compute::cpu_only();
    let grid = &analysis.walkable;
    let centre = (grid.cell_center(0, 0) + grid.cell_center(grid.width - 1, grid.depth - 1)) * 0.5;
    let spot = grid.start_spots(centre, &[None])[0];
    let st = steps::resolve(&steps::parse(&text).unwrap(), &analysis).unwrap();
    let cp = CharacterProgram {
        steps: st,
        start: program::standing_start(&c.body, &analysis, spot, 0.0).unwrap(),
        keep: None,
        style: None,
        body: Some(c.clone()),
    };
    let chars = [cp];
    let inp = TakeInputs {
        scene: &scene,
        analysis: &analysis,
        model: BodyModel::canonical(),
        networks: &networks,
        compute: &compute,
        characters: &chars,
        seed: args.get(4).map_or(0, |s| s.parse().unwrap()),
        avoid: &[],
        metrics: false,
        base: Default::default(),
    };
    let t = pollster::block_on(take::run(&inp, &|_| {}, &|| false)).unwrap();
    let r = &t.characters[0].0.as_ref().unwrap().result;
    let ctx = GpuContext::headless_blocking().unwrap();
    let mut renderer = SceneRenderer::new(&ctx.device, 1);
    renderer.set_scene(&ctx.device, &ctx.queue, &scene, 0.0);
    renderer.set_bodies(&ctx.device, &ctx.queue, &[BodyRef(c.clone())]);
    let frames: Vec<usize> = r.steps.iter().filter_map(|s| s.frame).map(|f| f + 10).collect();
    for (k, f) in frames.iter().enumerate() {
        let pose = r.refined[(*f).min(r.refined.len() - 1)].clone();
        let mut camera = OrbitCamera::framing(scene.bounds());
        camera.target = pose.root;
        camera.distance = 3.2;
        camera.pitch = 1.0;
        camera.yaw = args.get(3).map_or(0.6, |y| y.parse().unwrap());
        let mut d = CharacterDraw::new(pose, PALETTE[0]);
        d.body = Some(BodyRef(c.clone()));
        let params = FrameParams { camera, selected: None, hovered: None, show_grid: false };
        let px = pollster::block_on(offscreen::render_frame_to_rgba(
            &ctx.device,
            &ctx.queue,
            &renderer,
            &params,
            &[d],
            [400, 400],
        ))
        .unwrap();
        image::save_buffer(format!("/tmp/probe_{k}.png"), &px, 400, 400, image::ColorType::Rgba8).unwrap();
    }
    println!("steps {:?}", r.steps.iter().map(|s| (s.step.clone(), s.frame)).collect::<Vec<_>>());
}
