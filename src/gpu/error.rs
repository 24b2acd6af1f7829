//! What can go wrong on the GPU path.
//!
//! Every variant carries text rather than wgpu's own error values: those are not `Send` on the web,
//! and the messages are all a caller (or the log) needs. [`crate::gpu::Compute`] turns every error
//! into a CPU fallback, so these only reach code that calls the kernels directly.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum GpuError {
    #[error(
        "no GPU adapter found ({0}); on Linux install `mesa-vulkan-drivers` for a software Vulkan \
         adapter (lavapipe) and run with WGPU_BACKEND=vulkan"
    )]
    NoAdapter(String),

    #[error("the GPU adapter refused to open a device: {0}")]
    RequestDevice(String),

    #[error("this GPU cannot run compute shaders (WebGL2 has none); use the CPU twins")]
    NoCompute,

    #[error("GPU validation error in `{kernel}`: {message}")]
    Validation { kernel: &'static str, message: String },

    #[error("GPU out of memory in `{kernel}`: {message}")]
    OutOfMemory { kernel: &'static str, message: String },

    #[error("GPU internal error in `{kernel}`: {message}")]
    Internal { kernel: &'static str, message: String },

    #[error("waiting for the GPU failed in `{kernel}`: {message}")]
    Poll { kernel: &'static str, message: String },

    #[error("reading back the `{kernel}` results failed (device lost?): {message}")]
    Map { kernel: &'static str, message: String },

    #[error("{what} needs {bytes} bytes in one buffer, over this device's limit of {limit} bytes")]
    TooLarge { what: &'static str, bytes: u64, limit: u64 },

    #[error("invalid kernel input: {0}")]
    InvalidInput(String),
}

impl GpuError {
    /// True when the device itself misbehaved (lost, out of memory, failed validation), as opposed
    /// to one input being too big or malformed: only then is the GPU worth abandoning.
    pub fn is_device_fault(&self) -> bool {
        !matches!(self, GpuError::TooLarge { .. } | GpuError::InvalidInput(_))
    }
}
