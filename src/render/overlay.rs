//! Overlays over the lit scene: a coloured line list and coloured triangles (discs, floor quads,
//! ribbons), depth-tested against the scene and the characters but not writing depth, alpha blended.
//! The app builds an [`Overlay`] (anchor candidates, routes, the neural map, painted regions) and
//! hands it to [`super::SceneRenderer::set_overlay`]; every frame draws the last one set.

use bytemuck::{Pod, Zeroable};
use glam::{Vec2, Vec3};

use super::DEPTH_FORMAT;

/// Segments of a full disc or ring.
const SEGMENTS: usize = 24;

#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct OverlayVertex {
    pub position: [f32; 3],
    /// Linear RGB and alpha.
    pub color: [f32; 4],
}

/// One frame's overlay geometry in world space. Colours are linear RGB + alpha.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overlay {
    /// Pairs of vertices, one segment each.
    pub lines: Vec<OverlayVertex>,
    /// Triples of vertices; both sides are drawn.
    pub triangles: Vec<OverlayVertex>,
}

fn v(p: Vec3, color: [f32; 4]) -> OverlayVertex {
    OverlayVertex { position: p.to_array(), color }
}

impl Overlay {
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty() && self.triangles.is_empty()
    }

    pub fn line(&mut self, a: Vec3, b: Vec3, color: [f32; 4]) {
        self.lines.extend([v(a, color), v(b, color)]);
    }

    /// Consecutive points joined by segments.
    pub fn polyline(&mut self, points: &[Vec3], color: [f32; 4]) {
        for w in points.windows(2) {
            self.line(w[0], w[1], color);
        }
    }

    /// A flat horizontal disc.
    pub fn disc(&mut self, centre: Vec3, radius: f32, color: [f32; 4]) {
        for k in 0..SEGMENTS {
            self.triangles.extend([
                v(centre, color),
                v(rim(centre, radius, k), color),
                v(rim(centre, radius, k + 1), color),
            ]);
        }
    }

    /// A horizontal circle outline.
    pub fn ring(&mut self, centre: Vec3, radius: f32, color: [f32; 4]) {
        for k in 0..SEGMENTS {
            self.line(rim(centre, radius, k), rim(centre, radius, k + 1), color);
        }
    }

    /// A horizontal rectangle at height `y` spanning `min..max` in (x, z).
    pub fn quad_xz(&mut self, min: Vec2, max: Vec2, y: f32, color: [f32; 4]) {
        let c = |x: f32, z: f32| v(Vec3::new(x, y, z), color);
        self.triangles.extend([c(min.x, min.y), c(max.x, min.y), c(max.x, max.y)]);
        self.triangles.extend([c(min.x, min.y), c(max.x, max.y), c(min.x, max.y)]);
    }

    /// A flat strip `width` wide along `points` (lines are one pixel wide; a route should read at any
    /// zoom).
    pub fn ribbon(&mut self, points: &[Vec3], width: f32, color: [f32; 4]) {
        for w in points.windows(2) {
            let d = Vec3::new(w[1].x - w[0].x, 0.0, w[1].z - w[0].z);
            if d.length_squared() < 1e-12 {
                continue;
            }
            let side = Vec3::new(-d.z, 0.0, d.x).normalize() * (width * 0.5);
            let (a0, a1, b0, b1) = (w[0] - side, w[0] + side, w[1] - side, w[1] + side);
            self.triangles.extend([v(a0, color), v(b0, color), v(b1, color), v(a0, color), v(b1, color), v(a1, color)]);
        }
    }

    /// An arrow on the horizontal plane from `from` along the floor direction `dir` (x, z).
    pub fn arrow(&mut self, from: Vec3, dir: Vec2, length: f32, color: [f32; 4]) {
        let Some(d) = dir.try_normalize() else { return };
        let d3 = Vec3::new(d.x, 0.0, d.y);
        let tip = from + d3 * length;
        let side = Vec3::new(-d.y, 0.0, d.x) * (length * 0.3);
        self.line(from, tip, color);
        self.line(tip, tip - d3 * (length * 0.4) + side, color);
        self.line(tip, tip - d3 * (length * 0.4) - side, color);
    }
}

fn rim(centre: Vec3, radius: f32, k: usize) -> Vec3 {
    let a = k as f32 / SEGMENTS as f32 * std::f32::consts::TAU;
    centre + Vec3::new(a.cos(), 0.0, -a.sin()) * radius
}

/// A vertex buffer that grows to what the overlay needs.
struct Grown {
    buffer: Option<wgpu::Buffer>,
    count: u32,
}

impl Grown {
    fn upload(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, label: &str, vertices: &[OverlayVertex]) {
        self.count = vertices.len() as u32;
        if vertices.is_empty() {
            return;
        }
        let bytes: &[u8] = bytemuck::cast_slice(vertices);
        if self.buffer.as_ref().is_none_or(|b| b.size() < bytes.len() as u64) {
            // Room to grow: an overlay that changes every frame (a paint stroke) reallocates rarely.
            let size = (bytes.len() as u64).next_power_of_two().max(4096);
            self.buffer = Some(device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }));
        }
        if let Some(b) = &self.buffer {
            queue.write_buffer(b, 0, bytes);
        }
    }

    fn draw(&self, pass: &mut wgpu::RenderPass<'_>, pipeline: &wgpu::RenderPipeline) {
        let Some(b) = &self.buffer else { return };
        if self.count == 0 {
            return;
        }
        pass.set_pipeline(pipeline);
        pass.set_vertex_buffer(0, b.slice(..u64::from(self.count) * size_of::<OverlayVertex>() as u64));
        pass.draw(0..self.count, 0..1);
    }
}

/// The overlay's pipelines and its uploaded geometry.
pub(super) struct OverlayRenderer {
    lines: wgpu::RenderPipeline,
    triangles: wgpu::RenderPipeline,
    line_buffer: Grown,
    triangle_buffer: Grown,
}

impl OverlayRenderer {
    pub(super) fn new(device: &wgpu::Device, frame_layout: &wgpu::BindGroupLayout, msaa: u32) -> OverlayRenderer {
        let source = crate::gpu::shader::resolve(include_str!("../../shaders/overlay.wgsl"));
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("overlay.wgsl"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("overlay"),
            bind_group_layouts: &[Some(frame_layout)],
            immediate_size: 0,
        });
        let attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4];
        let pipeline = |label, topology| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: size_of::<OverlayVertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &attrs,
                    })],
                },
                primitive: wgpu::PrimitiveState { topology, cull_mode: None, ..Default::default() },
                // Tested against the scene so furniture hides what is behind it; translucent layers
                // do not write depth, so they never hide each other.
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(false),
                    depth_compare: Some(wgpu::CompareFunction::LessEqual),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState { count: msaa.max(1), ..Default::default() },
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: super::COLOR_FORMAT,
                        blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        OverlayRenderer {
            lines: pipeline("overlay lines", wgpu::PrimitiveTopology::LineList),
            triangles: pipeline("overlay triangles", wgpu::PrimitiveTopology::TriangleList),
            line_buffer: Grown { buffer: None, count: 0 },
            triangle_buffer: Grown { buffer: None, count: 0 },
        }
    }

    pub(super) fn set(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, overlay: &Overlay) {
        // A ragged list (not whole segments / triangles) draws what is whole.
        let lines = &overlay.lines[..overlay.lines.len() / 2 * 2];
        let triangles = &overlay.triangles[..overlay.triangles.len() / 3 * 3];
        self.line_buffer.upload(device, queue, "overlay lines", lines);
        self.triangle_buffer.upload(device, queue, "overlay triangles", triangles);
    }

    /// Triangles first, lines on top of them (the frame's bind group is group 0).
    pub(super) fn draw(&self, pass: &mut wgpu::RenderPass<'_>, frame_group: &wgpu::BindGroup) {
        pass.set_bind_group(0, frame_group, &[]);
        self.triangle_buffer.draw(pass, &self.triangles);
        self.line_buffer.draw(pass, &self.lines);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_make_whole_primitives_on_the_plane() {
        let mut o = Overlay::default();
        assert!(o.is_empty());
        let c = Vec3::new(1.0, 0.5, -2.0);
        o.disc(c, 0.2, [1.0; 4]);
        assert_eq!(o.triangles.len(), SEGMENTS * 3);
        assert!(o.triangles.iter().all(|t| (t.position[1] - 0.5).abs() < 1e-6));
        assert!(o.triangles.iter().all(|t| (Vec3::from(t.position) - c).length() < 0.2 + 1e-5));
        o.ring(c, 0.3, [1.0; 4]);
        o.arrow(c, Vec2::new(0.0, 2.0), 0.5, [1.0; 4]);
        o.arrow(c, Vec2::ZERO, 0.5, [1.0; 4]);
        assert_eq!(o.lines.len(), SEGMENTS * 2 + 6);
        o.ribbon(&[Vec3::ZERO, Vec3::ZERO, Vec3::X], 0.1, [1.0; 4]);
        o.quad_xz(Vec2::ZERO, Vec2::ONE, 0.0, [1.0; 4]);
        assert_eq!(o.triangles.len(), SEGMENTS * 3 + 6 + 6);
        assert!(o.triangles.iter().chain(&o.lines).all(|t| t.position.iter().all(|x| x.is_finite())));
    }
}
