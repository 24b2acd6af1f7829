//! scenewalk: scene-aware human motion synthesis (Wang et al., CVPR 2022) in a wgpu/egui engine.
//!
//! The core (`scene`, `gpu`) knows nothing of egui or winit; `render` draws with wgpu alone and
//! `app` is the only module that knows egui.

pub mod gpu;
pub mod par;
pub mod scene;

pub mod app;
pub mod render;

#[cfg(not(target_arch = "wasm32"))]
pub mod cli;

#[cfg(target_arch = "wasm32")]
mod web;
