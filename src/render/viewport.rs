//! The 3D viewport inside egui: an egui_wgpu paint callback renders the scene offscreen in
//! `prepare` and blits it into egui's render pass in `paint`.

use std::sync::Arc;

use egui_wgpu::wgpu;

use super::{BodyRef, CharacterDraw, FrameParams, Overlay, SceneRenderer, ViewportTarget};

/// Lives in egui_wgpu's callback resources for the whole session.
pub struct ViewportResources {
    pub renderer: SceneRenderer,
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
        }
    }

    fn ensure_target(&mut self, device: &wgpu::Device, size: [u32; 2]) {
        if self.target.as_ref().is_some_and(|t| t.size == size) {
            return;
        }
        let target = ViewportTarget::new(device, size, self.renderer.msaa());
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
            }
            let mut bodies: Vec<BodyRef> = Vec::new();
            for b in self.characters.iter().filter_map(|c| c.body.as_ref()) {
                if !bodies.contains(b) {
                    bodies.push(b.clone());
                }
            }
            if bodies != r.bodies {
                r.renderer.set_bodies(device, queue, &bodies);
                r.bodies = bodies;
            }
            if let Some(target) = &r.target {
                r.renderer.render(queue, encoder, target, &self.params, &self.characters);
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
