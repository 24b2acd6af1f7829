//! scenewalk: scene-aware human motion synthesis (Wang et al., CVPR 2022) in a wgpu/egui engine.
//!
//! The core (`scene`, `gpu`, `par`) knows nothing of egui or winit; `render` draws with wgpu (only its
//! `viewport` module hands frames to egui_wgpu as a paint callback); `app` is the egui application.

pub mod atomic;
pub mod body;
pub mod character;
pub mod contract;
pub mod dataset;
pub mod eval;
pub mod gltf_check;
pub mod gpu;
pub mod guard;
pub mod motion;
pub mod nn;
pub mod par;
pub mod scene;
pub mod synth;

pub mod app;
pub mod render;

#[cfg(not(target_arch = "wasm32"))]
pub mod cli;

#[cfg(target_arch = "wasm32")]
pub mod download;
#[cfg(target_arch = "wasm32")]
pub mod fetch;
#[cfg(target_arch = "wasm32")]
mod web;
