//! The 3D viewport inside egui: an egui_wgpu paint callback renders the scene offscreen in
//! `prepare` and blits it into egui's render pass in `paint`. A frame that shows what the last one
//! showed (the same camera, characters, overlay, scene and size: egui redraws for its own widgets,
//! progress and polling) blits the last image again instead of rendering it.

use std::sync::Arc;

use egui_wgpu::wgpu;

use super::{BodyRef, CharacterDraw, FrameParams, Overlay, SceneRenderer, ViewportTarget};

/// Lives in egui_wgpu's callback resources for the whole session.
pub struct ViewportResources {
    renderer: SceneRenderer,
    target: Option<ViewportTarget>,
    blit: wgpu::RenderPipeline,
    blit_layout: wgpu::BindGroupLayout,
    blit_group: Option<wgpu::BindGroup>,
    sampler: wgpu::Sampler,
    decode: wgpu::Buffer,
    /// The overlay last uploaded: an unchanged one (the same `Arc`) is not uploaded again.
    overlay: Option<Arc<Overlay>>,
    /// The users' characters the renderer holds: uploaded again only when the drawn set changes.
    bodies: Vec<BodyRef>,
    /// The objects drawn moved ([`ViewportCallback::moved`]).
    moved: Vec<(usize, glam::Vec3)>,
    /// What the target holds: `None` once anything it was rendered from has changed.
    drawn: Option<(FrameParams, Vec<CharacterDraw>)>,
}

impl ViewportResources {
    pub fn new(device: &wgpu::Device, target_format: wgpu::TextureFormat, msaa: u32) -> ViewportResources {
        use wgpu::util::DeviceExt;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("blit.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../shaders/blit.wgsl").into()),
        });
        let blit_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("blit layout"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("blit"),
            bind_group_layouts: &[Some(&blit_layout)],
            immediate_size: 0,
        });
        let blit = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("blit"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(target_format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let decode = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("blit decode flag"),
            contents: bytemuck::cast_slice(&[u32::from(target_format.is_srgb()), 0, 0, 0]),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        ViewportResources {
            renderer: SceneRenderer::new(device, msaa),
            target: None,
            blit,
            blit_layout,
            blit_group: None,
            sampler: device.create_sampler(&wgpu::SamplerDescriptor::default()),
            decode,
            overlay: None,
            bodies: Vec::new(),
            moved: Vec::new(),
            drawn: None,
        }
    }

    pub fn renderer(&self) -> &SceneRenderer {
        &self.renderer
    }

    /// Uploads the scene ([`SceneRenderer::set_scene`]); the next frame renders it.
    pub fn set_scene(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, scene: &crate::scene::Scene, floor: f32) {
        self.renderer.set_scene(device, queue, scene, floor);
        self.moved.clear();
        self.drawn = None;
    }

    fn ensure_target(&mut self, device: &wgpu::Device, size: [u32; 2]) {
        if self.target.as_ref().is_some_and(|t| t.size == size) {
            return;
        }
        let target = ViewportTarget::new(device, size, self.renderer.msaa());
        self.drawn = None;
        self.blit_group = Some(device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("blit group"),
            layout: &self.blit_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&target.color_view) },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&self.sampler) },
                wgpu::BindGroupEntry { binding: 2, resource: self.decode.as_entire_binding() },
            ],
        }));
        self.target = Some(target);
    }
}

/// One frame's viewport draw, handed to egui as a paint callback.
pub struct ViewportCallback {
    pub params: FrameParams,
    pub characters: Vec<CharacterDraw>,
    pub overlay: Arc<Overlay>,
    /// Objects drawn moved (index, offset): the chairs the take has pulled out by this frame.
    pub moved: Vec<(usize, glam::Vec3)>,
    /// Viewport size in physical pixels.
    pub size: [u32; 2],
}

impl egui_wgpu::CallbackTrait for ViewportCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(r) = resources.get_mut::<ViewportResources>() {
            r.ensure_target(device, self.size);
            if !r.overlay.as_ref().is_some_and(|o| Arc::ptr_eq(o, &self.overlay)) {
                r.renderer.set_overlay(device, queue, &self.overlay);
                r.overlay = Some(self.overlay.clone());
                r.drawn = None;
            }
            let mut bodies: Vec<BodyRef> = Vec::new();
            for b in self.characters.iter().filter_map(|c| c.body.as_ref()) {
                if !bodies.contains(b) {
                    bodies.push(b.clone());
                }
            }
            if self.moved != r.moved {
                r.renderer.set_object_offsets(queue, &self.moved);
                r.moved = self.moved.clone();
                r.drawn = None;
            }
            if bodies != r.bodies {
                r.renderer.set_bodies(device, queue, &bodies);
                r.bodies = bodies;
                r.drawn = None;
            }
            let same = r.drawn.as_ref().is_some_and(|(p, c)| *p == self.params && *c == self.characters);
            if let Some(target) = r.target.as_ref().filter(|_| !same) {
                r.renderer.render(queue, encoder, target, &self.params, &self.characters);
                r.drawn = Some((self.params, self.characters.clone()));
            }
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(ViewportResources { blit, blit_group: Some(group), .. }) = resources.get::<ViewportResources>() {
            pass.set_pipeline(blit);
            pass.set_bind_group(0, group, &[]);
            pass.draw(0..3, 0..1);
        }
    }
}
