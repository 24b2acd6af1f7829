//! Plumbing shared by the kernels: buffers, error scopes, chunk sizing, one dispatch, readback.
//!
//! wgpu reports most errors asynchronously to error scopes (and panics on anything uncaught), so
//! every stretch of wgpu calls runs inside [`scoped`]. The scope guards never live across an
//! `.await`, which keeps the kernel futures `Send` natively.

use std::future::Future;

use bytemuck::Pod;

use super::context::GpuContext;
use super::error::GpuError;
use super::kernels::Kernel;

/// Threads per workgroup in the per-item kernels (`sdf_sample`, `bps`); matches the WGSL.
pub(crate) const WORKGROUP_SIZE: u32 = 64;

/// Runs `f` (synchronous wgpu calls) inside validation, out-of-memory and internal error scopes;
/// the returned future resolves to the first error they caught.
pub(crate) fn scoped<R>(
    ctx: &GpuContext,
    what: &'static str,
    f: impl FnOnce() -> R,
) -> (R, impl Future<Output = Result<(), GpuError>>) {
    let validation = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let memory = ctx.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let internal = ctx.device.push_error_scope(wgpu::ErrorFilter::Internal);
    let result = f();
    // Scopes pop innermost first.
    let internal = internal.pop();
    let memory = memory.pop();
    let validation = validation.pop();
    let errors = async move {
        let first = [validation.await, memory.await, internal.await].into_iter().flatten().next();
        match first {
            None => Ok(()),
            Some(wgpu::Error::Validation { description, .. }) => {
                Err(GpuError::Validation { kernel: what, message: description })
            }
            Some(wgpu::Error::OutOfMemory { source }) => {
                Err(GpuError::OutOfMemory { kernel: what, message: source.to_string() })
            }
            Some(wgpu::Error::Internal { description, .. }) => {
                Err(GpuError::Internal { kernel: what, message: description })
            }
        }
    };
    (result, errors)
}

/// Fails with [`GpuError::TooLarge`] when `bytes` do not fit one storage binding.
pub(crate) fn check_fits(ctx: &GpuContext, what: &'static str, bytes: u64) -> Result<(), GpuError> {
    let limit = ctx.max_binding_bytes();
    if bytes > limit { Err(GpuError::TooLarge { what, bytes, limit }) } else { Ok(()) }
}

/// How many items of `bytes_per_item` one chunk may hold: one storage binding's worth, no more
/// workgroups than a two-dimensional dispatch allows, and indices that fit the shaders' `u32`.
/// At least one, so chunking always progresses (an item too big for a binding then fails
/// validation, and the caller falls back to the CPU).
pub(crate) fn chunk_items(ctx: &GpuContext, bytes_per_item: u64, items_per_workgroup: u32) -> usize {
    let by_bytes = ctx.max_binding_bytes() / bytes_per_item;
    let max_dim = u64::from(ctx.max_workgroups_per_dimension());
    let by_groups = max_dim * max_dim * u64::from(items_per_workgroup);
    let items = by_bytes.min(by_groups).min(u64::from(u32::MAX)).max(1);
    usize::try_from(items).unwrap_or(usize::MAX)
}

/// A storage buffer holding `contents` (padded: bindings may not be empty).
pub(crate) fn storage_init(ctx: &GpuContext, label: &str, contents: &[u8]) -> wgpu::Buffer {
    init(ctx, label, contents, wgpu::BufferUsages::STORAGE)
}

/// A uniform buffer holding `contents`, rewritable per chunk.
pub(crate) fn uniform_init(ctx: &GpuContext, label: &str, contents: &[u8]) -> wgpu::Buffer {
    init(ctx, label, contents, wgpu::BufferUsages::UNIFORM)
}

fn init(ctx: &GpuContext, label: &str, contents: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
    filled_buffer(&ctx.device, &ctx.queue, label, contents, usage)
}

/// A buffer holding `contents`, created empty and filled through the queue rather than by
/// `create_buffer_init`, which panics instead of reporting when the device is lost, and whose
/// mapping at creation fails in some WebGPU implementations from 140 KB (headless Chromium on
/// SwiftShader).
pub(crate) fn filled_buffer(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    contents: &[u8],
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    let size = (contents.len() as u64).max(16).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT);
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    if contents.len().is_multiple_of(4) {
        queue.write_buffer(&buffer, 0, contents);
    } else {
        let mut padded = contents.to_vec();
        padded.resize(contents.len().next_multiple_of(4), 0);
        queue.write_buffer(&buffer, 0, &padded);
    }
    buffer
}

/// An uninitialised buffer of at least `bytes` (rounded up to a non-empty multiple of 4).
pub(crate) fn buffer(ctx: &GpuContext, label: &str, bytes: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes.max(16).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT),
        usage,
        mapped_at_creation: false,
    })
}

/// A bind group for `kernel` binding `buffers[i]` (whole) at binding `i` of group 0.
pub(crate) fn bind_group(ctx: &GpuContext, kernel: Kernel, buffers: &[&wgpu::Buffer]) -> wgpu::BindGroup {
    let entries: Vec<_> = buffers
        .iter()
        .enumerate()
        .map(|(i, b)| wgpu::BindGroupEntry { binding: i as u32, resource: b.as_entire_binding() })
        .collect();
    ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(kernel.name()),
        layout: &ctx.pipeline(kernel).layout,
        entries: &entries,
    })
}

/// Encodes `groups` workgroups of `kernel`, then a copy of the first `bytes` of `output` into
/// `staging`, and submits. Groups beyond the per-dimension limit spill into `y`; the shaders
/// flatten `(x, y)` back into one index.
pub(crate) fn dispatch(
    ctx: &GpuContext,
    kernel: Kernel,
    bind_group: &wgpu::BindGroup,
    groups: u32,
    output: &wgpu::Buffer,
    staging: &wgpu::Buffer,
    bytes: u64,
) -> wgpu::SubmissionIndex {
    let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(kernel.name()) });
    encode_pass(ctx, &mut encoder, kernel, bind_group, groups);
    encoder.copy_buffer_to_buffer(output, 0, staging, 0, bytes);
    ctx.queue.submit([encoder.finish()])
}

/// Records one compute pass of `groups` workgroups of `kernel` into `encoder`, spilling groups beyond
/// the per-dimension limit into `y` (the shaders flatten `(x, y)` back into one index).
pub(crate) fn encode_pass(
    ctx: &GpuContext,
    encoder: &mut wgpu::CommandEncoder,
    kernel: Kernel,
    bind_group: &wgpu::BindGroup,
    groups: u32,
) {
    let x = groups.clamp(1, ctx.max_workgroups_per_dimension());
    let y = groups.div_ceil(x);
    let mut pass =
        encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(kernel.name()), timestamp_writes: None });
    pass.set_pipeline(&ctx.pipeline(kernel).pipeline);
    pass.set_bind_group(0, bind_group, &[]);
    pass.dispatch_workgroups(x, y, 1);
}

/// Waits for `submission` and copies the first `bytes` of the mappable `staging` buffer out.
pub(crate) async fn read_back<T: Pod>(
    ctx: &GpuContext,
    kernel: Kernel,
    staging: &wgpu::Buffer,
    bytes: u64,
    submission: wgpu::SubmissionIndex,
) -> Result<Vec<T>, GpuError> {
    let what = kernel.name();
    let slice = staging.slice(..bytes);
    let (sender, receiver) = futures_channel::oneshot::channel();
    slice.map_async(wgpu::MapMode::Read, move |result| {
        // The receiver only goes away if the caller's future was dropped; nothing to tell then.
        let _ = sender.send(result);
    });
    // Natively nothing runs the queue unless we poll; in the browser the event loop does.
    #[cfg(not(target_arch = "wasm32"))]
    ctx.device
        .poll(wgpu::PollType::Wait { submission_index: Some(submission), timeout: None })
        .map_err(|e| GpuError::Poll { kernel: what, message: e.to_string() })?;
    #[cfg(target_arch = "wasm32")]
    let _ = (ctx, submission);
    match receiver.await {
        Ok(Ok(())) => {}
        Ok(Err(e)) => return Err(GpuError::Map { kernel: what, message: e.to_string() }),
        Err(_) => return Err(GpuError::Map { kernel: what, message: "map callback never ran".into() }),
    }
    let data = {
        let view = slice.get_mapped_range().map_err(|e| GpuError::Map { kernel: what, message: e.to_string() })?;
        bytemuck::pod_collect_to_vec(&view)
    };
    staging.unmap();
    Ok(data)
}
