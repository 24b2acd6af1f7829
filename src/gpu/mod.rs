//! GPU compute, dispatch only: one device context and four kernels. Each kernel's query types and
//! its CPU twin live beside their data (`scene::sdf_sample`, `scene::bps`, `body::pose_scoring`,
//! `body::skin_characters`) and give the same results (within stated tolerances) from the same inputs.
//!
//! - [`kernels::sdf_sample`]: SDF value and gradient at a batch of points.
//! - [`kernels::bps`]: basis point set scene features around query centres.
//! - [`kernels::pose_scoring`]: penetration and contact of body point sets under many placements.
//! - [`kernels::skinning`]: the body mesh skinned for many characters, into a vertex buffer.
//!
//! Most code goes through [`Compute`], which falls back to the twins whenever there is no usable
//! GPU (WebGL2, no adapter, a lost device). The WGSL lives in `shaders/`, embedded at build time.
//! [`selftest`] runs the parity checks without a test harness (the browser build uses it).

pub mod compute;
pub mod context;
mod dispatch;
pub mod error;
pub mod kernels;
pub mod selftest;
pub mod shader;

pub use compute::{Compute, PreparedBasis, PreparedSdf};
pub use context::{DEFAULT_MAX_CHUNK_BYTES, GpuContext};
pub(crate) use dispatch::filled_buffer;
pub use error::GpuError;
pub use kernels::sdf_sample::GpuSdf;

/// Runs a kernel future to completion on this thread (native only; on the web, `.await` it).
#[cfg(not(target_arch = "wasm32"))]
pub use pollster::block_on;
