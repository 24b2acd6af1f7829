//! The compute kernels. Each is one WGSL file in `shaders/` (sharing `shaders/common/` by import), a GPU dispatch and a CPU twin that
//! takes the same inputs and gives the same outputs (within the tolerances in `tests/gpu_kernels.rs`).

pub mod bps;
pub mod pose_scoring;
pub mod sdf_sample;
pub mod skinning;

/// Kernels by name, for the pipeline cache and error messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kernel {
    SdfSample,
    Bps,
    PoseScoring,
    Skinning,
}

impl Kernel {
    pub(crate) const COUNT: usize = 4;

    pub(crate) fn name(self) -> &'static str {
        match self {
            Kernel::SdfSample => "sdf_sample",
            Kernel::Bps => "bps",
            Kernel::PoseScoring => "pose_scoring",
            Kernel::Skinning => "skinning",
        }
    }

    fn source(self) -> &'static str {
        match self {
            Kernel::SdfSample => sdf_sample::SHADER,
            Kernel::Bps => bps::SHADER,
            Kernel::PoseScoring => pose_scoring::SHADER,
            Kernel::Skinning => skinning::SHADER,
        }
    }
}

/// A compiled kernel and the bind group layout its shader implies.
pub(crate) struct KernelPipeline {
    pub(crate) pipeline: wgpu::ComputePipeline,
    pub(crate) layout: wgpu::BindGroupLayout,
}

impl KernelPipeline {
    pub(crate) fn new(device: &wgpu::Device, kernel: Kernel) -> KernelPipeline {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(kernel.name()),
            source: wgpu::ShaderSource::Wgsl(super::shader::resolve(kernel.source()).into()),
        });
        // Layout derived from the shader: the WGSL bindings are the single source of truth.
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(kernel.name()),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        let layout = pipeline.get_bind_group_layout(0);
        KernelPipeline { pipeline, layout }
    }
}
