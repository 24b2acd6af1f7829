//! Headless rendering: draw a frame into an offscreen target and read it back as RGBA8 pixels.
//! Used by the golden-image test and `scenewalk render`.

use super::{CharacterDraw, FrameParams, SceneRenderer, ViewportTarget};

#[derive(Debug, thiserror::Error)]
pub enum ReadbackError {
    #[error("reading the rendered image back from the GPU failed: {0}")]
    Map(String),
}

/// Render one frame of the scene alone at `size` and return tightly packed RGBA8 rows (sRGB-encoded),
/// top row first.
pub async fn render_to_rgba(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    renderer: &SceneRenderer,
    params: &FrameParams,
    size: [u32; 2],
) -> Result<Vec<u8>, ReadbackError> {
    render_frame_to_rgba(device, queue, renderer, params, &[], size).await
}

/// [`render_to_rgba`] with `characters` in the scene.
pub async fn render_frame_to_rgba(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    renderer: &SceneRenderer,
    params: &FrameParams,
    characters: &[CharacterDraw],
    size: [u32; 2],
) -> Result<Vec<u8>, ReadbackError> {
    let target = ViewportTarget::new(device, size, renderer.msaa());
    let mut encoder = device.create_command_encoder(&Default::default());
    renderer.render(queue, &mut encoder, &target, params, characters);
    // Rows of a texture copy must be 256-byte aligned.
    let row = size[0] * 4;
    let padded = row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: (padded * size[1]) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    encoder.copy_texture_to_buffer(
        target.color.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(size[1]),
            },
        },
        wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
    );
    queue.submit([encoder.finish()]);
    let (tx, rx) = futures_channel::oneshot::channel();
    buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    #[cfg(not(target_arch = "wasm32"))]
    device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| ReadbackError::Map(e.to_string()))?;
    rx.await.map_err(|e| ReadbackError::Map(e.to_string()))?.map_err(|e| ReadbackError::Map(e.to_string()))?;
    let data = buffer.slice(..).get_mapped_range().map_err(|e| ReadbackError::Map(e.to_string()))?;
    let mut out = Vec::with_capacity((row * size[1]) as usize);
    for y in 0..size[1] as usize {
        out.extend_from_slice(&data[y * padded as usize..y * padded as usize + row as usize]);
    }
    Ok(out)
}
