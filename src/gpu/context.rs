//! One wgpu device and queue for the compute kernels, opened headless or borrowed from the app.
//!
//! The same context runs natively (a real GPU, or lavapipe in CI) and on the web (WebGPU). Compute
//! pipelines are compiled lazily, once per context, and shared by its clones.

use std::sync::{Arc, OnceLock};

use super::error::GpuError;
use super::kernels::{Kernel, KernelPipeline};

/// Default cap on the bytes of one storage binding or readback, whatever the device allows: a
/// batch bigger than this is split into chunks so a 400 MB BPS batch never needs 800 MB of buffers.
pub const DEFAULT_MAX_CHUNK_BYTES: u64 = 128 << 20;

/// A device, its queue and what the kernels need to know about them.
#[derive(Clone)]
pub struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub adapter_info: wgpu::AdapterInfo,
    downlevel_flags: wgpu::DownlevelFlags,
    max_chunk_bytes: u64,
    pipelines: Arc<[OnceLock<KernelPipeline>; Kernel::COUNT]>,
}

impl GpuContext {
    /// Opens a device with no surface: the backends come from `WGPU_BACKEND` (all otherwise), and a
    /// fallback (software) adapter is accepted when nothing else is found.
    pub async fn headless() -> Result<GpuContext, GpuError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let preferred = wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::from_env().unwrap_or(wgpu::PowerPreference::HighPerformance),
            ..Default::default()
        };
        let adapter = match instance.request_adapter(&preferred).await {
            Ok(adapter) => adapter,
            Err(first) => {
                let fallback = wgpu::RequestAdapterOptions { force_fallback_adapter: true, ..preferred };
                instance
                    .request_adapter(&fallback)
                    .await
                    .map_err(|second| GpuError::NoAdapter(format!("{first}; fallback adapter: {second}")))?
            }
        };
        let downlevel_flags = adapter.get_downlevel_capabilities().flags;
        if !downlevel_flags.contains(wgpu::DownlevelFlags::COMPUTE_SHADERS) {
            return Err(GpuError::NoCompute);
        }
        // A headless context exists only for compute, so take every limit the adapter offers:
        // bigger storage bindings mean fewer chunks (WebGPU's defaults stop at 128 MiB).
        let descriptor = wgpu::DeviceDescriptor {
            label: Some("scenewalk compute"),
            required_limits: adapter.limits(),
            ..Default::default()
        };
        let (device, queue) =
            adapter.request_device(&descriptor).await.map_err(|e| GpuError::RequestDevice(e.to_string()))?;
        Ok(GpuContext::from_parts(device, queue, adapter.get_info(), downlevel_flags))
    }

    /// [`GpuContext::headless`], blocking on the current thread.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn headless_blocking() -> Result<GpuContext, GpuError> {
        pollster::block_on(GpuContext::headless())
    }

    /// Wraps a device opened elsewhere (eframe's), so the app and the kernels share one GPU.
    /// `downlevel_flags` come from `Adapter::get_downlevel_capabilities()`.
    pub fn from_parts(
        device: wgpu::Device,
        queue: wgpu::Queue,
        adapter_info: wgpu::AdapterInfo,
        downlevel_flags: wgpu::DownlevelFlags,
    ) -> GpuContext {
        GpuContext {
            device,
            queue,
            adapter_info,
            downlevel_flags,
            max_chunk_bytes: DEFAULT_MAX_CHUNK_BYTES,
            pipelines: Arc::new(Default::default()),
        }
    }

    /// Caps the bytes of any one storage binding or readback (default
    /// [`DEFAULT_MAX_CHUNK_BYTES`], at least 256 so a chunk holds a few items); smaller caps trade
    /// dispatches for memory. The clone shares the device and the compiled pipelines.
    pub fn with_max_chunk_bytes(mut self, bytes: u64) -> GpuContext {
        self.max_chunk_bytes = bytes.max(256);
        self
    }

    /// False on WebGL2, whose devices have no compute shaders.
    pub fn supports_compute(&self) -> bool {
        self.downlevel_flags.contains(wgpu::DownlevelFlags::COMPUTE_SHADERS)
    }

    /// `"llvmpipe (LLVM 15.0.7, 256 bits) / Vulkan"`.
    pub fn describe(&self) -> String {
        let backend = match self.adapter_info.backend {
            wgpu::Backend::Vulkan => "Vulkan",
            wgpu::Backend::Metal => "Metal",
            wgpu::Backend::Dx12 => "DirectX 12",
            wgpu::Backend::Gl => "OpenGL",
            wgpu::Backend::BrowserWebGpu => "WebGPU",
            wgpu::Backend::Noop => "no-op",
        };
        format!("{} / {backend}", self.adapter_info.name)
    }

    /// Most bytes one storage binding may hold here: the device's limits and the chunk cap.
    pub(crate) fn max_binding_bytes(&self) -> u64 {
        let limits = self.device.limits();
        self.max_chunk_bytes.min(limits.max_storage_buffer_binding_size).min(limits.max_buffer_size)
    }

    /// Workgroups allowed along one dispatch dimension (65535 on every WebGPU device).
    pub(crate) fn max_workgroups_per_dimension(&self) -> u32 {
        self.device.limits().max_compute_workgroups_per_dimension
    }

    /// The kernel's pipeline, compiled on first use. Call inside an error scope: a shader that
    /// fails to compile reports there.
    pub(crate) fn pipeline(&self, kernel: Kernel) -> &KernelPipeline {
        self.pipelines[kernel as usize].get_or_init(|| KernelPipeline::new(&self.device, kernel))
    }
}

impl std::fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuContext").field("adapter", &self.describe()).finish_non_exhaustive()
    }
}
