//! wgpu renderer for scenes: a shadow pass from one directional light, a lit pass, a floor grid, and
//! skinned characters ([`characters`]) lit and shadowed like the room, and overlays ([`overlay`]: lines,
//! discs and floor quads over the scene).
//!
//! It draws into its own offscreen target ([`ViewportTarget`]) so the same code serves the egui
//! viewport (blitted by [`viewport`], the one file that touches egui_wgpu) and headless golden-image
//! tests ([`offscreen`]).

pub mod camera;
pub mod characters;
pub mod offscreen;
pub mod overlay;
mod passes;
pub mod viewport;

use bytemuck::{Pod, Zeroable};
use glam::{
    Mat4, Vec3,
    camera::rh::{proj::directx::orthographic, view::look_at_mat4},
};

use crate::scene::{Aabb, Scene};
pub use camera::OrbitCamera;
use characters::CharacterRenderer;
pub use characters::{BodyRef, CharacterDraw, MAX_CHARACTERS};
pub use overlay::Overlay;
use overlay::OverlayRenderer;

/// Colour format of the offscreen target: holds sRGB-encoded bytes (the lit shader encodes).
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const SHADOW_SIZE: u32 = 2048;
/// Object id meaning "none" in the selection uniforms.
pub const NO_OBJECT: u32 = u32::MAX;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Vertex {
    position: [f32; 3],
    normal: [f32; 3],
    color: [f32; 4],
    object: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct FrameUniform {
    view_proj: [[f32; 4]; 4],
    light_view_proj: [[f32; 4]; 4],
    light_dir: [f32; 4],
    camera_pos: [f32; 4],
    selected: u32,
    hovered: u32,
    shadow_texel: f32,
    _pad: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GridUniform {
    view_proj: [[f32; 4]; 4],
    center: [f32; 4],
}

/// What one frame shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameParams {
    pub camera: OrbitCamera,
    pub selected: Option<usize>,
    pub hovered: Option<usize>,
    pub show_grid: bool,
}

struct SceneBuffers {
    vertices: wgpu::Buffer,
    /// The vertices as uploaded, each object's range of them, and the offset each is drawn at now
    /// ([`SceneRenderer::set_object_offsets`]).
    placed: Vec<Vertex>,
    ranges: Vec<std::ops::Range<usize>>,
    offsets: Vec<Vec3>,
    indices: wgpu::Buffer,
    index_count: u32,
    bounds: Aabb,
    floor: f32,
}

/// A colour + depth target the renderer draws into.
pub struct ViewportTarget {
    pub size: [u32; 2],
    pub color: wgpu::Texture,
    pub color_view: wgpu::TextureView,
    msaa_view: Option<wgpu::TextureView>,
    depth_view: wgpu::TextureView,
}

impl ViewportTarget {
    pub fn new(device: &wgpu::Device, size: [u32; 2], msaa: u32) -> ViewportTarget {
        let size = [size[0].max(1), size[1].max(1)];
        let extent = wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 };
        let tex = |label, format, samples, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: extent,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let color = tex(
            "viewport colour",
            COLOR_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        let msaa_view = (msaa > 1).then(|| {
            tex("viewport msaa", COLOR_FORMAT, msaa, wgpu::TextureUsages::RENDER_ATTACHMENT)
                .create_view(&Default::default())
        });
        let depth = tex("viewport depth", DEPTH_FORMAT, msaa.max(1), wgpu::TextureUsages::RENDER_ATTACHMENT);
        ViewportTarget {
            size,
            color_view: color.create_view(&Default::default()),
            color,
            msaa_view,
            depth_view: depth.create_view(&Default::default()),
        }
    }
}

pub struct SceneRenderer {
    msaa: u32,
    lit: wgpu::RenderPipeline,
    shadow: wgpu::RenderPipeline,
    grid: wgpu::RenderPipeline,
    frame_buffer: wgpu::Buffer,
    light_buffer: wgpu::Buffer,
    grid_buffer: wgpu::Buffer,
    frame_group: wgpu::BindGroup,
    light_group: wgpu::BindGroup,
    grid_group: wgpu::BindGroup,
    shadow_view: wgpu::TextureView,
    scene: Option<SceneBuffers>,
    characters: CharacterRenderer,
    overlay: OverlayRenderer,
}

impl SceneRenderer {
    /// `msaa` samples for the offscreen target (1 for golden images).
    pub fn new(device: &wgpu::Device, msaa: u32) -> SceneRenderer {
        let b = passes::Bindings::new(device);
        let shadow_module = passes::shader(device, "shadow.wgsl", include_str!("../../shaders/shadow.wgsl"));
        let characters = CharacterRenderer::new(device, &b.frame_layout, &b.light_layout, &shadow_module, msaa);
        let overlay = OverlayRenderer::new(device, &b.frame_layout, msaa);
        SceneRenderer {
            msaa: msaa.max(1),
            lit: passes::lit(device, &b.frame_layout, msaa),
            shadow: passes::shadow(device, &b.light_layout, &shadow_module),
            grid: passes::grid(device, &b.grid_layout, msaa),
            frame_buffer: b.frame_buffer,
            light_buffer: b.light_buffer,
            grid_buffer: b.grid_buffer,
            frame_group: b.frame_group,
            light_group: b.light_group,
            grid_group: b.grid_group,
            shadow_view: b.shadow_view,
            scene: None,
            characters,
            overlay,
        }
    }

    pub fn msaa(&self) -> u32 {
        self.msaa
    }

    /// Skin the characters with the GPU compute kernel from now on. `ctx` must wrap the device this
    /// renderer was made on; without compute (WebGL2) or when the upload fails the CPU keeps skinning.
    pub async fn enable_gpu_skinning(&self, ctx: &crate::gpu::GpuContext) -> Result<(), crate::gpu::GpuError> {
        self.characters.enable_gpu_skinning(ctx).await
    }

    /// `"GPU compute"` or `"CPU"`: where the characters are skinned.
    pub fn skinning_backend(&self) -> &'static str {
        self.characters.skinning_backend()
    }

    /// Upload a scene's meshes (replacing the previous one); object ids are indices into `scene.objects`.
    pub fn set_scene(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene, floor: f32) {
        let mut vertices = Vec::new();
        let mut indices = Vec::new();
        let mut ranges = Vec::new();
        for (id, object) in scene.objects.iter().enumerate() {
            let first = vertices.len();
            for mesh in &object.meshes {
                let base = vertices.len() as u32;
                vertices.extend(mesh.positions.iter().zip(&mesh.normals).map(|(p, n)| Vertex {
                    position: p.to_array(),
                    normal: n.to_array(),
                    color: mesh.color,
                    object: id as u32,
                }));
                indices.extend(mesh.indices.iter().map(|i| base + i));
            }
            ranges.push(first..vertices.len());
        }
        let buffer = |label, contents: &[u8], usage| crate::gpu::filled_buffer(device, queue, label, contents, usage);
        self.scene = Some(SceneBuffers {
            vertices: buffer(
                "scene vertices",
                bytemuck::cast_slice(&vertices),
                wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            ),
            offsets: vec![Vec3::ZERO; ranges.len()],
            placed: vertices,
            ranges,
            indices: buffer("scene indices", bytemuck::cast_slice(&indices), wgpu::BufferUsages::INDEX),
            index_count: indices.len() as u32,
            bounds: scene.bounds(),
            floor,
        });
    }

    /// Draws each object of `moved` (index, offset) moved by its offset, every other one where the
    /// scene has it: the chairs a take pulls out. Only the objects whose offset changed are uploaded.
    pub fn set_object_offsets(&mut self, queue: &wgpu::Queue, moved: &[(usize, Vec3)]) {
        let Some(s) = &mut self.scene else { return };
        for object in 0..s.ranges.len() {
            let by = moved.iter().find(|(o, _)| *o == object).map_or(Vec3::ZERO, |(_, v)| *v);
            if by == s.offsets[object] {
                continue;
            }
            s.offsets[object] = by;
            let range = s.ranges[object].clone();
            let shifted: Vec<Vertex> = s.placed[range.clone()]
                .iter()
                .map(|v| Vertex { position: (Vec3::from(v.position) + by).to_array(), ..*v })
                .collect();
            let at = (range.start * size_of::<Vertex>()) as u64;
            queue.write_buffer(&s.vertices, at, bytemuck::cast_slice(&shifted));
        }
    }

    /// The users' characters ([`BodyRef`]) that following frames may draw.
    pub fn set_bodies(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bodies: &[BodyRef]) {
        self.characters.set_bodies(device, queue, bodies);
    }

    /// What every following frame draws over the scene (replacing the previous overlay; an empty one
    /// clears it).
    pub fn set_overlay(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, overlay: &Overlay) {
        self.overlay.set(device, queue, overlay);
    }

    /// Light looking down at the scene from the upper left, fitted to the scene box.
    fn light_view_proj(bounds: Aabb) -> (Mat4, Vec3) {
        let dir = Vec3::new(-0.45, 1.0, 0.35).normalize();
        let c = bounds.center();
        let r = (bounds.size().length() * 0.5).max(1.0);
        let view = look_at_mat4(c + dir * r * 2.0, c, Vec3::Y);
        (orthographic(-r, r, -r, r, 0.1, r * 4.0) * view, dir)
    }

    /// Encode the shadow and lit passes for one frame into `encoder`, with `characters` (at most
    /// [`MAX_CHARACTERS`]) standing in the scene. Nothing but the background without a scene.
    pub fn render(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        target: &ViewportTarget,
        params: &FrameParams,
        characters: &[CharacterDraw],
    ) {
        let aspect = target.size[0] as f32 / target.size[1] as f32;
        let view_proj = params.camera.view_proj(aspect);
        let (light_vp, light_dir) =
            self.scene.as_ref().map_or((Mat4::IDENTITY, Vec3::Y), |s| Self::light_view_proj(s.bounds));
        let id = |o: Option<usize>| o.map_or(NO_OBJECT, |i| i as u32);
        let frame = FrameUniform {
            view_proj: view_proj.to_cols_array_2d(),
            light_view_proj: light_vp.to_cols_array_2d(),
            light_dir: light_dir.extend(0.0).to_array(),
            camera_pos: params.camera.eye().extend(1.0).to_array(),
            selected: id(params.selected),
            hovered: id(params.hovered),
            shadow_texel: 1.0 / SHADOW_SIZE as f32,
            _pad: 0,
        };
        queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&frame));
        queue.write_buffer(&self.light_buffer, 0, bytemuck::bytes_of(&light_vp.to_cols_array_2d()));
        let drawn = match &self.scene {
            Some(s) => self.characters.prepare(queue, characters, s.floor),
            None => Default::default(),
        };

        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow pass"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.shadow_view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if let Some(s) = &self.scene {
                pass.set_pipeline(&self.shadow);
                pass.set_bind_group(0, &self.light_group, &[]);
                pass.set_vertex_buffer(0, s.vertices.slice(..));
                pass.set_index_buffer(s.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..s.index_count, 0, 0..1);
            }
            self.characters.draw_shadows(&mut pass, &self.light_group, drawn);
        }

        let (view, resolve) = match &target.msaa_view {
            Some(m) => (m, Some(&target.color_view)),
            None => (&target.color_view, None),
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("lit pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: resolve,
                // Background: a light warm grey, in sRGB-encoded bytes like the rest of the target.
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color { r: 0.80, g: 0.82, b: 0.85, a: 1.0 }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &target.depth_view,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let Some(s) = &self.scene else { return };
        pass.set_pipeline(&self.lit);
        pass.set_bind_group(0, &self.frame_group, &[]);
        pass.set_vertex_buffer(0, s.vertices.slice(..));
        pass.set_index_buffer(s.indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..s.index_count, 0, 0..1);
        self.characters.draw_lit(&mut pass, &self.frame_group, &self.lit, drawn);
        if params.show_grid {
            let c = s.bounds.center();
            let half = (s.bounds.size().x.max(s.bounds.size().z) * 0.5 + 2.0).max(5.0);
            let grid = GridUniform { view_proj: view_proj.to_cols_array_2d(), center: [c.x, s.floor, c.z, half] };
            queue.write_buffer(&self.grid_buffer, 0, bytemuck::bytes_of(&grid));
            pass.set_pipeline(&self.grid);
            pass.set_bind_group(0, &self.grid_group, &[]);
            pass.draw(0..6, 0..1);
        }
        self.overlay.draw(&mut pass, &self.frame_group);
    }
}
