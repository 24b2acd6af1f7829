//! `skinning`: linear blend skinning of the body mesh for many characters at once.
//!
//! Input: the rest mesh (uploaded once in [`GpuSkinning::new`]) and per character one skin matrix per
//! joint ([`crate::body::Skeleton::skin_matrices`]). Output: per character every vertex's skinned
//! position and normal as a [`SkinnedVertex`], character-major, in a buffer that is both a storage
//! buffer and a VERTEX buffer, so a renderer can draw it without a round trip through the CPU.
//! The twin is [`crate::body::skin_characters`] ([`crate::body::skin_cpu`] character by character).

use bytemuck::{Pod, Zeroable};
use glam::Mat4;

use crate::body::{BodyModel, SkinnedVertex};
use crate::gpu::context::GpuContext;
use crate::gpu::dispatch::{self, WORKGROUP_SIZE};
use crate::gpu::error::GpuError;
use crate::gpu::kernels::Kernel;

pub(crate) const SHADER: &str = include_str!("../../../shaders/skinning.wgsl");

/// How to bind [`GpuSkinning::output`] as a vertex buffer: position at shader location 0, normal at 1.
pub fn vertex_layout() -> wgpu::VertexBufferLayout<'static> {
    const ATTRIBUTES: [wgpu::VertexAttribute; 2] = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
    wgpu::VertexBufferLayout {
        array_stride: SKINNED_BYTES,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &ATTRIBUTES,
    }
}

const SKINNED_BYTES: u64 = size_of::<SkinnedVertex>() as u64;

/// The WGSL `RestVertex`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuRestVertex {
    position: [f32; 4],
    normal: [f32; 4],
    joints: [u32; 4],
    weights: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Params {
    vertex_count: u32,
    joint_count: u32,
    character_count: u32,
    _pad: u32,
}

/// A body mesh on the GPU with room for `capacity` skinned characters. Create once, skin every frame.
pub struct GpuSkinning {
    params: wgpu::Buffer,
    /// Only read through the bind group, but owned for the skinning's lifetime.
    _rest: wgpu::Buffer,
    matrices: wgpu::Buffer,
    output: wgpu::Buffer,
    staging: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    vertex_count: u32,
    joint_count: u32,
    capacity: u32,
}

impl GpuSkinning {
    /// Uploads `model`'s rest mesh and allocates the output for `capacity` characters (at least one).
    pub async fn new(ctx: &GpuContext, model: &BodyModel, capacity: u32) -> Result<GpuSkinning, GpuError> {
        const K: Kernel = Kernel::Skinning;
        let capacity = capacity.max(1);
        let vertex_count = u32::try_from(model.vertex_count())
            .map_err(|_| GpuError::InvalidInput(format!("{} vertices is too many", model.vertex_count())))?;
        let joint_count = model.skeleton.len() as u32;
        if vertex_count == 0 || joint_count == 0 {
            return Err(GpuError::InvalidInput("the body has no vertices or no joints".into()));
        }
        if u64::from(vertex_count) * u64::from(capacity) > u64::from(u32::MAX / 6) {
            return Err(GpuError::InvalidInput(format!("{capacity} characters of {vertex_count} vertices")));
        }
        let rest: Vec<GpuRestVertex> = (0..model.vertex_count())
            .map(|v| {
                let ([px, py, pz], [nx, ny, nz]) = (model.positions[v], model.normals[v]);
                GpuRestVertex {
                    position: [px, py, pz, 1.0],
                    normal: [nx, ny, nz, 0.0],
                    joints: model.joints[v],
                    weights: model.weights[v],
                }
            })
            .collect();
        let rest_bytes: &[u8] = bytemuck::cast_slice(&rest);
        let matrix_bytes = u64::from(capacity) * u64::from(joint_count) * size_of::<Mat4>() as u64;
        let out_bytes = u64::from(capacity) * u64::from(vertex_count) * SKINNED_BYTES;
        dispatch::check_fits(ctx, "the rest body mesh", rest_bytes.len() as u64)?;
        dispatch::check_fits(ctx, "the skin matrices", matrix_bytes)?;
        dispatch::check_fits(ctx, "the skinned meshes", out_bytes)?;
        let (skinning, errors) = dispatch::scoped(ctx, K.name(), || {
            let params = dispatch::uniform_init(ctx, "skinning params", bytemuck::bytes_of(&Params::zeroed()));
            let rest = dispatch::storage_init(ctx, "skinning rest mesh", rest_bytes);
            let matrices = dispatch::buffer(
                ctx,
                "skinning matrices",
                matrix_bytes,
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            );
            let output = dispatch::buffer(
                ctx,
                "skinned meshes",
                out_bytes,
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_SRC,
            );
            let staging = dispatch::buffer(
                ctx,
                "skinning staging",
                out_bytes,
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            );
            let bind_group = dispatch::bind_group(ctx, K, &[&params, &rest, &matrices, &output]);
            GpuSkinning {
                params,
                _rest: rest,
                matrices,
                output,
                staging,
                bind_group,
                vertex_count,
                joint_count,
                capacity,
            }
        });
        errors.await?;
        Ok(skinning)
    }

    /// The skinned meshes: character `c`'s vertices start at byte [`GpuSkinning::character_offset`];
    /// bind with [`vertex_layout`] and draw with the body's indices.
    pub fn output(&self) -> &wgpu::Buffer {
        &self.output
    }

    pub fn character_offset(&self, c: u32) -> u64 {
        u64::from(c) * u64::from(self.vertex_count) * SKINNED_BYTES
    }

    pub fn vertex_count(&self) -> u32 {
        self.vertex_count
    }

    pub fn capacity(&self) -> u32 {
        self.capacity
    }

    /// Skins `skins.len() / joints` characters (joints matrices each, at most `capacity` characters)
    /// into [`GpuSkinning::output`] and submits; later work on this queue sees the result.
    pub async fn skin(&self, ctx: &GpuContext, skins: &[Mat4]) -> Result<wgpu::SubmissionIndex, GpuError> {
        let characters = self.characters(skins)?;
        let (submission, errors) = dispatch::scoped(ctx, Kernel::Skinning.name(), || {
            self.write_inputs(ctx, skins, characters);
            let mut encoder =
                ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("skinning") });
            dispatch::encode_pass(ctx, &mut encoder, Kernel::Skinning, &self.bind_group, self.groups(characters));
            ctx.queue.submit([encoder.finish()])
        });
        errors.await?;
        Ok(submission)
    }

    /// Skins as [`GpuSkinning::skin`] does, then reads the result back (tests and self-checks).
    pub async fn skin_and_read(&self, ctx: &GpuContext, skins: &[Mat4]) -> Result<Vec<SkinnedVertex>, GpuError> {
        const K: Kernel = Kernel::Skinning;
        let characters = self.characters(skins)?;
        if characters == 0 {
            return Ok(Vec::new());
        }
        let bytes = self.character_offset(characters);
        let (submission, errors) = dispatch::scoped(ctx, K.name(), || {
            self.write_inputs(ctx, skins, characters);
            let groups = self.groups(characters);
            dispatch::dispatch(ctx, K, &self.bind_group, groups, &self.output, &self.staging, bytes)
        });
        errors.await?;
        dispatch::read_back::<SkinnedVertex>(ctx, K, &self.staging, bytes, submission).await
    }

    fn characters(&self, skins: &[Mat4]) -> Result<u32, GpuError> {
        let joints = self.joint_count as usize;
        if !skins.len().is_multiple_of(joints) || skins.len() / joints > self.capacity as usize {
            return Err(GpuError::InvalidInput(format!(
                "{} skin matrices is not a whole number of characters of {joints} joints, at most {}",
                skins.len(),
                self.capacity
            )));
        }
        Ok((skins.len() / joints) as u32)
    }

    fn write_inputs(&self, ctx: &GpuContext, skins: &[Mat4], characters: u32) {
        let params = Params {
            vertex_count: self.vertex_count,
            joint_count: self.joint_count,
            character_count: characters,
            _pad: 0,
        };
        ctx.queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        if !skins.is_empty() {
            ctx.queue.write_buffer(&self.matrices, 0, bytemuck::cast_slice(skins));
        }
    }

    fn groups(&self, characters: u32) -> u32 {
        (characters * self.vertex_count).div_ceil(WORKGROUP_SIZE)
    }
}

/// GPU version of [`crate::body::skin_characters`] in one call: upload, skin, read back.
pub async fn gpu(ctx: &GpuContext, model: &BodyModel, skins: &[Mat4]) -> Result<Vec<SkinnedVertex>, GpuError> {
    let joints = model.skeleton.len().max(1);
    let characters = u32::try_from(skins.len() / joints).unwrap_or(u32::MAX);
    GpuSkinning::new(ctx, model, characters).await?.skin_and_read(ctx, skins).await
}
