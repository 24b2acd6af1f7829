//! Skinned characters in the scene: the canonical body (or a user's character, [`BodyRef`]) posed per
//! character, lit like the room, casting shadows, with a flat disc under each foot in contact.
//!
//! Skinning runs on the GPU ([`GpuSkinning`], its output bound straight as the vertex buffer) once
//! [`super::SceneRenderer::enable_gpu_skinning`] succeeded on a compute-capable device; otherwise, and
//! for good after a GPU failure, on the CPU ([`crate::body::skin_characters`]) with the vertices uploaded. WebGL2 has
//! no compute, so the browser always takes the CPU path. A user's character is skinned on the CPU
//! into its own buffer ([`CharacterRenderer::set_bodies`]) and keeps its materials' colours.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt;

use super::{DEPTH_FORMAT, NO_OBJECT, Vertex};
use crate::body::SkinnedVertex;
use crate::body::{BodyModel, Joint, Pose};
use crate::character::Character;
use crate::gpu::kernels::skinning::{self, GpuSkinning};
use crate::gpu::{GpuContext, GpuError};

/// Most characters one frame draws; more are ignored (with a log line).
pub const MAX_CHARACTERS: usize = 8;

/// Distinct body colours (linear RGB) for characters drawn side by side.
/// Cool colours first: the rooms are mostly warm wood and beige.
pub const PALETTE: [[f32; 3]; 6] = [
    [0.20, 0.36, 0.62],
    [0.55, 0.20, 0.22],
    [0.24, 0.50, 0.30],
    [0.42, 0.28, 0.55],
    [0.55, 0.48, 0.18],
    [0.62, 0.42, 0.30],
];

/// Colour of the foot-contact discs (linear RGB).
pub const CONTACT_COLOR: [f32; 3] = [0.15, 0.75, 0.35];
const DISC_RADIUS: f32 = 0.1;
const DISC_SEGMENTS: usize = 20;
/// Above the floor, so the disc wins the depth test against it and the grid.
const DISC_LIFT: f32 = 0.004;
/// Object id of the discs: never a scene object, so never selected or hovered.
const DISC_OBJECT: u32 = NO_OBJECT - 1;

/// A user's character to draw, equal by identity (the same loaded file).
#[derive(Clone, Debug)]
pub struct BodyRef(pub Arc<Character>);

impl PartialEq for BodyRef {
    fn eq(&self, other: &BodyRef) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

/// One character in one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct CharacterDraw {
    /// On the body's skeleton: the canonical one, or `body`'s fitted one.
    pub pose: Pose,
    /// A user's character ([`super::SceneRenderer::set_bodies`] must have it); `None`: the mannequin.
    pub body: Option<BodyRef>,
    /// Linear RGB.
    pub color: [f32; 3],
    /// Tints and rims the body (selection, hover); `None` draws it plain.
    pub highlight: Option<[f32; 3]>,
    /// Left, right foot in contact with the floor: a disc is drawn under each.
    pub contacts: [bool; 2],
}

impl CharacterDraw {
    pub fn new(pose: Pose, color: [f32; 3]) -> CharacterDraw {
        CharacterDraw { pose, color, highlight: None, contacts: [false; 2], body: None }
    }
}

/// Per-character instance data of `character.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Instance {
    color: [f32; 4],
    highlight: [f32; 4],
}

const INSTANCE_BYTES: u64 = size_of::<Instance>() as u64;
const DISC_VERTICES: usize = DISC_SEGMENTS * 3;

enum Skinner {
    Cpu,
    /// Boxed: the CPU variant is empty.
    Gpu(Box<GpuSkinner>),
}

struct GpuSkinner {
    ctx: GpuContext,
    skinning: GpuSkinning,
}

/// What the last frame skinned, so an unchanged frame (a paused clip) costs nothing.
struct State {
    skinner: Skinner,
    last: Vec<Mat4>,
    /// Per drawn character: `None` the canonical body's `k`-th skinned copy, `Some(b)` slot `c` of
    /// user body `b`'s buffer.
    drawn: Vec<(Option<usize>, u32)>,
}

/// A user's character on the GPU: its indices, per-vertex colours, and skinned copies (one slot per
/// character that may wear it).
struct UserBody {
    body: BodyRef,
    indices: wgpu::Buffer,
    index_count: u32,
    colors: wgpu::Buffer,
    vertices: wgpu::Buffer,
}

impl UserBody {
    fn vertex_bytes(&self) -> u64 {
        (self.body.0.body.vertex_count() * size_of::<SkinnedVertex>()) as u64
    }
}

/// Draws up to [`MAX_CHARACTERS`] skinned bodies into the renderer's shadow and lit passes.
pub(super) struct CharacterRenderer {
    model: &'static BodyModel,
    lit: wgpu::RenderPipeline,
    shadow: wgpu::RenderPipeline,
    indices: wgpu::Buffer,
    index_count: u32,
    /// The CPU path's skinned vertices, character-major like the GPU output.
    cpu_vertices: wgpu::Buffer,
    instances: wgpu::Buffer,
    discs: wgpu::Buffer,
    /// The canonical body's per-vertex colour: white (its colour is the instance's).
    white: wgpu::Buffer,
    users: Vec<UserBody>,
    state: Mutex<State>,
    /// Too many characters is said once, not every frame.
    warned_crowd: AtomicBool,
}

/// How many characters and discs a frame's [`CharacterRenderer::prepare`] set up.
#[derive(Clone, Copy, Default)]
pub(super) struct Prepared {
    characters: u32,
    disc_vertices: u32,
}

impl CharacterRenderer {
    pub(super) fn new(
        device: &wgpu::Device,
        frame_layout: &wgpu::BindGroupLayout,
        light_layout: &wgpu::BindGroupLayout,
        shadow_module: &wgpu::ShaderModule,
        msaa: u32,
    ) -> CharacterRenderer {
        let model = BodyModel::canonical();
        let source = crate::gpu::shader::resolve(include_str!("../../shaders/character.wgsl"));
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("character.wgsl"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let layout = |group: &wgpu::BindGroupLayout| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: None,
                bind_group_layouts: &[Some(group)],
                immediate_size: 0,
            })
        };
        let instance_attrs = wgpu::vertex_attr_array![2 => Float32x4, 3 => Float32x4];
        let instance_layout = wgpu::VertexBufferLayout {
            array_stride: INSTANCE_BYTES,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &instance_attrs,
        };
        let depth = |bias| wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::LessEqual),
            stencil: Default::default(),
            bias,
        };
        let lit = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("character lit"),
            layout: Some(&layout(frame_layout)),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(skinning::vertex_layout()), Some(instance_layout), Some(tint_layout())],
            },
            // The body is closed and wound counter-clockwise outwards (tests/character_render.rs).
            primitive: wgpu::PrimitiveState { cull_mode: Some(wgpu::Face::Back), ..Default::default() },
            depth_stencil: Some(depth(Default::default())),
            multisample: wgpu::MultisampleState { count: msaa.max(1), ..Default::default() },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(super::COLOR_FORMAT.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let shadow = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("character shadow"),
            layout: Some(&layout(light_layout)),
            vertex: wgpu::VertexState {
                module: shadow_module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(skinning::vertex_layout())],
            },
            primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
            depth_stencil: Some(depth(wgpu::DepthBiasState { constant: 2, slope_scale: 2.0, clamp: 0.0 })),
            multisample: Default::default(),
            fragment: None,
            multiview_mask: None,
            cache: None,
        });
        let empty = |label, size: u64, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: usage | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let vertex_bytes = (model.vertex_count() * size_of::<SkinnedVertex>()) as u64;
        CharacterRenderer {
            model,
            lit,
            shadow,
            indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("body indices"),
                contents: bytemuck::cast_slice(&model.indices),
                usage: wgpu::BufferUsages::INDEX,
            }),
            index_count: model.indices.len() as u32,
            cpu_vertices: empty(
                "skinned bodies (CPU)",
                (vertex_bytes * MAX_CHARACTERS as u64).max(16),
                wgpu::BufferUsages::VERTEX,
            ),
            instances: empty("character instances", INSTANCE_BYTES * MAX_CHARACTERS as u64, wgpu::BufferUsages::VERTEX),
            discs: empty(
                "contact discs",
                (size_of::<Vertex>() * DISC_VERTICES * 2 * MAX_CHARACTERS) as u64,
                wgpu::BufferUsages::VERTEX,
            ),
            white: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("body colours"),
                contents: bytemuck::cast_slice(&vec![[1.0f32; 3]; model.vertex_count()]),
                usage: wgpu::BufferUsages::VERTEX,
            }),
            users: Vec::new(),
            state: Mutex::new(State { skinner: Skinner::Cpu, last: Vec::new(), drawn: Vec::new() }),
            warned_crowd: AtomicBool::new(false),
        }
    }

    /// The users' characters later frames may draw (replacing the previous set).
    pub(super) fn set_bodies(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bodies: &[BodyRef]) {
        let buffer = |label, contents: &[u8], usage| crate::gpu::filled_buffer(device, queue, label, contents, usage);
        self.users = bodies
            .iter()
            .map(|b| {
                let body = &b.0.body;
                UserBody {
                    body: b.clone(),
                    indices: buffer(
                        "user body indices",
                        bytemuck::cast_slice(&body.indices),
                        wgpu::BufferUsages::INDEX,
                    ),
                    index_count: body.indices.len() as u32,
                    colors: buffer("user body colours", bytemuck::cast_slice(&b.0.colors), wgpu::BufferUsages::VERTEX),
                    vertices: device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("user body skinned"),
                        size: ((body.vertex_count() * size_of::<SkinnedVertex>()) as u64 * MAX_CHARACTERS as u64)
                            .max(16),
                        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    }),
                }
            })
            .collect();
        self.state.lock().unwrap_or_else(PoisonError::into_inner).last.clear();
    }

    /// Skins on the GPU from now on. `ctx` must wrap the device this renderer was made on; a device
    /// without compute shaders (WebGL2) or a failed upload keeps the CPU path and says why.
    pub(super) async fn enable_gpu_skinning(&self, ctx: &GpuContext) -> Result<(), GpuError> {
        if !ctx.supports_compute() {
            return Err(GpuError::NoCompute);
        }
        let skinning = GpuSkinning::new(ctx, self.model, MAX_CHARACTERS as u32).await?;
        let mut state = self.state.lock().unwrap_or_else(PoisonError::into_inner);
        state.skinner = Skinner::Gpu(Box::new(GpuSkinner { ctx: ctx.clone(), skinning }));
        state.last.clear();
        Ok(())
    }

    /// `"GPU compute"` or `"CPU"`: where the bodies are skinned now.
    pub(super) fn skinning_backend(&self) -> &'static str {
        match self.state.lock().unwrap_or_else(PoisonError::into_inner).skinner {
            Skinner::Cpu => "CPU",
            Skinner::Gpu(_) => "GPU compute",
        }
    }

    /// Skins `characters` (the first [`MAX_CHARACTERS`]) and uploads their instance data and contact
    /// discs (`floor`: the floor height the discs lie on). Call before encoding the passes.
    pub(super) fn prepare(&self, queue: &wgpu::Queue, characters: &[CharacterDraw], floor: f32) -> Prepared {
        if characters.len() > MAX_CHARACTERS && !self.warned_crowd.swap(true, Ordering::Relaxed) {
            log::warn!("{} characters to draw; only the first {MAX_CHARACTERS} are drawn", characters.len());
        }
        let characters = &characters[..characters.len().min(MAX_CHARACTERS)];
        if characters.is_empty() {
            return Prepared::default();
        }
        // Which buffer each character is drawn from: the canonical copies, or its user body's slot.
        let user_of = |c: &CharacterDraw| c.body.as_ref().and_then(|b| self.users.iter().position(|u| u.body == *b));
        let mut drawn = Vec::with_capacity(characters.len());
        let mut canonical = 0u32;
        for (c, draw) in characters.iter().enumerate() {
            match user_of(draw) {
                Some(u) => drawn.push((Some(u), c as u32)),
                None => {
                    drawn.push((None, canonical));
                    canonical += 1;
                }
            }
        }
        let skel = &self.model.skeleton;
        let per: Vec<Vec<Mat4>> = characters
            .iter()
            .zip(&drawn)
            .map(|(c, (user, _))| match user {
                Some(u) => self.users[*u].body.0.body.skeleton.skin_matrices(&c.pose),
                None => skel.skin_matrices(&c.pose),
            })
            .collect();
        let skins: Vec<Mat4> = per.concat();
        let mut state = self.state.lock().unwrap_or_else(PoisonError::into_inner);
        if state.last != skins || state.drawn != drawn {
            let canonical: Vec<Mat4> =
                per.iter().zip(&drawn).filter(|(_, (user, _))| user.is_none()).flat_map(|(m, _)| m.clone()).collect();
            if !canonical.is_empty() && !self.skin_on_gpu(&mut state, &canonical) {
                let vertices = crate::body::skin_characters(self.model, &canonical);
                queue.write_buffer(&self.cpu_vertices, 0, bytemuck::cast_slice(&vertices));
            }
            for (m, (user, slot)) in per.iter().zip(&drawn) {
                let Some(u) = user.map(|u| &self.users[u]) else { continue };
                let vertices = crate::body::skin_characters(&u.body.0.body, m);
                queue.write_buffer(&u.vertices, u64::from(*slot) * u.vertex_bytes(), bytemuck::cast_slice(&vertices));
            }
            state.last = skins;
            state.drawn = drawn;
        }
        drop(state);

        let instances: Vec<Instance> = characters
            .iter()
            .map(|c| Instance {
                color: [c.color[0], c.color[1], c.color[2], 1.0],
                highlight: c.highlight.map_or([0.0; 4], |h| [h[0], h[1], h[2], 1.0]),
            })
            .collect();
        queue.write_buffer(&self.instances, 0, bytemuck::cast_slice(&instances));
        let discs: Vec<Vertex> = characters.iter().flat_map(|c| contact_discs(skel, c, floor)).collect();
        if !discs.is_empty() {
            queue.write_buffer(&self.discs, 0, bytemuck::cast_slice(&discs));
        }
        Prepared { characters: characters.len() as u32, disc_vertices: discs.len() as u32 }
    }

    /// Skins on the GPU if that path is on; false when the CPU must do it. A GPU failure turns the
    /// GPU path off for good (a broken device stays broken) and warns once.
    fn skin_on_gpu(&self, state: &mut State, skins: &[Mat4]) -> bool {
        let Skinner::Gpu(gpu) = &state.skinner else { return false };
        let GpuSkinner { ctx, skinning } = gpu.as_ref();
        // Natively the error scopes resolve at once; the web never enables this path.
        #[cfg(not(target_arch = "wasm32"))]
        let result = crate::gpu::block_on(skinning.skin(ctx, skins)).map(|_| ());
        #[cfg(target_arch = "wasm32")]
        let result: Result<(), GpuError> = {
            let _ = (ctx, skinning, skins);
            Err(GpuError::NoCompute)
        };
        match result {
            Ok(()) => true,
            Err(e) => {
                log::warn!("GPU skinning failed ({e}); skinning on the CPU from now on");
                state.skinner = Skinner::Cpu;
                false
            }
        }
    }

    /// Character `c`'s skinned vertices, its per-vertex colours, its indices and their count.
    fn body<'s>(
        &'s self,
        state: &'s State,
        c: u32,
    ) -> (wgpu::BufferSlice<'s>, wgpu::BufferSlice<'s>, wgpu::BufferSlice<'s>, u32) {
        match state.drawn.get(c as usize) {
            Some(&(Some(u), slot)) => {
                let u = &self.users[u];
                let bytes = u.vertex_bytes();
                let at = u64::from(slot) * bytes;
                (u.vertices.slice(at..at + bytes), u.colors.slice(..), u.indices.slice(..), u.index_count)
            }
            Some(&(None, k)) => {
                (self.canonical(state, k), self.white.slice(..), self.indices.slice(..), self.index_count)
            }
            None => (self.canonical(state, c), self.white.slice(..), self.indices.slice(..), self.index_count),
        }
    }

    /// The vertex buffer holding the `k`-th skinned copy of the canonical body.
    fn canonical<'s>(&'s self, state: &'s State, c: u32) -> wgpu::BufferSlice<'s> {
        let bytes = (self.model.vertex_count() * size_of::<SkinnedVertex>()) as u64;
        match &state.skinner {
            Skinner::Gpu(gpu) => {
                let start = gpu.skinning.character_offset(c);
                gpu.skinning.output().slice(start..start + bytes)
            }
            Skinner::Cpu => self.cpu_vertices.slice(u64::from(c) * bytes..u64::from(c + 1) * bytes),
        }
    }

    /// Depth of the bodies into the shadow map (the light's bind group is set by the caller).
    pub(super) fn draw_shadows(&self, pass: &mut wgpu::RenderPass<'_>, light_group: &wgpu::BindGroup, p: Prepared) {
        if p.characters == 0 {
            return;
        }
        let state = self.state.lock().unwrap_or_else(PoisonError::into_inner);
        pass.set_pipeline(&self.shadow);
        pass.set_bind_group(0, light_group, &[]);
        for c in 0..p.characters {
            let (vertices, _, indices, count) = self.body(&state, c);
            pass.set_vertex_buffer(0, vertices);
            pass.set_index_buffer(indices, wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..count, 0, 0..1);
        }
    }

    /// The lit bodies; `scene_lit` (the scene's pipeline) draws the contact discs.
    pub(super) fn draw_lit(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        frame_group: &wgpu::BindGroup,
        scene_lit: &wgpu::RenderPipeline,
        p: Prepared,
    ) {
        if p.characters == 0 {
            return;
        }
        let state = self.state.lock().unwrap_or_else(PoisonError::into_inner);
        pass.set_pipeline(&self.lit);
        pass.set_bind_group(0, frame_group, &[]);
        for c in 0..p.characters {
            let (vertices, colors, indices, count) = self.body(&state, c);
            pass.set_vertex_buffer(0, vertices);
            // One instance per draw, picked by the buffer offset: WebGL2 has no base instance.
            let at = u64::from(c) * INSTANCE_BYTES;
            pass.set_vertex_buffer(1, self.instances.slice(at..at + INSTANCE_BYTES));
            pass.set_vertex_buffer(2, colors);
            pass.set_index_buffer(indices, wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..count, 0, 0..1);
        }
        if p.disc_vertices > 0 {
            pass.set_pipeline(scene_lit);
            pass.set_bind_group(0, frame_group, &[]);
            pass.set_vertex_buffer(0, self.discs.slice(..u64::from(p.disc_vertices) * size_of::<Vertex>() as u64));
            pass.draw(0..p.disc_vertices, 0..1);
        }
    }
}

/// Where a foot's contact disc goes: under the middle of the foot (ankle to toe), on the floor.
/// Per-vertex colour (linear RGB, location 4): the body's materials, white for the mannequin.
fn tint_layout() -> wgpu::VertexBufferLayout<'static> {
    const ATTRS: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![4 => Float32x3];
    wgpu::VertexBufferLayout { array_stride: 12, step_mode: wgpu::VertexStepMode::Vertex, attributes: &ATTRS }
}

pub fn foot_centres(skel: &crate::body::Skeleton, pose: &Pose) -> [Vec3; 2] {
    let joints = skel.joint_positions(pose);
    let at = |j: Joint| joints.get(j.index()).copied().unwrap_or(pose.root);
    [(at(Joint::LeftFoot) + at(Joint::LeftToeBase)) * 0.5, (at(Joint::RightFoot) + at(Joint::RightToeBase)) * 0.5]
}

/// Triangles of a flat disc under each foot of `c` in contact, wound counter-clockwise seen from above.
fn contact_discs(skel: &crate::body::Skeleton, c: &CharacterDraw, floor: f32) -> Vec<Vertex> {
    if !c.contacts.iter().any(|&x| x) {
        return Vec::new();
    }
    let feet = foot_centres(skel, &c.pose);
    let color = [CONTACT_COLOR[0], CONTACT_COLOR[1], CONTACT_COLOR[2], 1.0];
    let vertex = |p: Vec3| Vertex { position: p.to_array(), normal: [0.0, 1.0, 0.0], color, object: DISC_OBJECT };
    let mut out = Vec::new();
    for (foot, _) in feet.iter().zip(c.contacts).filter(|(_, on)| *on) {
        let centre = Vec3::new(foot.x, floor + DISC_LIFT, foot.z);
        // (cos, -sin) in (x, z) turns counter-clockwise seen from +Y.
        let rim = |k: usize| {
            let a = k as f32 / DISC_SEGMENTS as f32 * std::f32::consts::TAU;
            centre + Vec3::new(a.cos(), 0.0, -a.sin()) * DISC_RADIUS
        };
        for k in 0..DISC_SEGMENTS {
            out.extend([vertex(centre), vertex(rim(k)), vertex(rim(k + 1))]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn discs_lie_flat_under_the_feet_in_contact_and_face_up() {
        let skel = crate::body::Skeleton::canonical();
        let mut c = CharacterDraw::new(Pose::rest(skel), PALETTE[0]);
        assert!(contact_discs(skel, &c, 0.0).is_empty());
        c.contacts = [true, false];
        let discs = contact_discs(skel, &c, 0.25);
        assert_eq!(discs.len(), DISC_VERTICES);
        let left = foot_centres(skel, &c.pose)[0];
        assert!(left.x > 0.1, "the left foot is on +X: {left}");
        for t in discs.chunks_exact(3) {
            let p: Vec<Vec3> = t.iter().map(|v| Vec3::from(v.position)).collect();
            assert!(p.iter().all(|q| (q.y - 0.25 - DISC_LIFT).abs() < 1e-6));
            assert!(
                p.iter()
                    .all(|q| (Vec3::new(q.x, 0.0, q.z) - Vec3::new(left.x, 0.0, left.z)).length() < DISC_RADIUS + 1e-3)
            );
            assert!((p[1] - p[0]).cross(p[2] - p[0]).y > 0.0, "counter-clockwise from above");
        }
        c.contacts = [true, true];
        assert_eq!(contact_discs(skel, &c, 0.0).len(), 2 * DISC_VERTICES);
    }
}
