//! What every stage of one program reads: the analysed scene, the body, the networks and the
//! compute kernels, with the scene SDF uploaded once and the Place Refiner's scene points drawn once.

use glam::Vec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::anchor::AnchorMethod;
use super::networks::Networks;
use crate::body::BodyModel;
use crate::gpu::{Compute, PreparedSdf};
use crate::scene::{Scene, SceneAnalysis, WalkableGrid};

/// Surface points per square metre of scene the Place Refiner's context is drawn from.
const CLOUD_DENSITY: f32 = 400.0;

pub struct Context<'a> {
    pub analysis: &'a SceneAnalysis,
    pub model: &'a BodyModel,
    pub networks: &'a Networks,
    pub compute: &'a Compute,
    /// The SDF, on the GPU when there is one, for every stage that samples it.
    pub sdf: PreparedSdf<'a>,
    /// Scene surface points, seeded by the scene alone so every program sees the same cloud (drawn
    /// once per analysed scene and kept with it).
    pub cloud: std::sync::Arc<[Vec3]>,
    /// The anchor-placing parts that run (all of them unless an ablation says otherwise).
    pub anchors: AnchorMethod,
    /// The walkable floor the character can walk to ([`super::path::reachable_from`] its start), set
    /// by a run; [`Context::reach`].
    pub reach: Option<WalkableGrid>,
}

impl<'a> Context<'a> {
    pub async fn prepare(
        scene: &Scene,
        analysis: &'a SceneAnalysis,
        model: &'a BodyModel,
        networks: &'a Networks,
        compute: &'a Compute,
    ) -> Context<'a> {
        let sdf = compute.prepare_sdf(&analysis.sdf).await;
        let cloud = analysis
            .surface_cloud
            .get_or_init(|| {
                crate::scene::points::surface_points(scene, CLOUD_DENSITY, &mut ChaCha8Rng::seed_from_u64(0)).into()
            })
            .clone();
        Context { analysis, model, networks, compute, sdf, cloud, anchors: AnchorMethod::default(), reach: None }
    }

    /// `ctx` for `analysis` of `scene` instead (the scene after a chair was pulled out), anchors
    /// placed on `reach`.
    pub async fn moved(
        ctx: &Context<'a>,
        scene: &Scene,
        analysis: &'a SceneAnalysis,
        reach: WalkableGrid,
    ) -> Context<'a> {
        let mut moved = Context::prepare(scene, analysis, ctx.model, ctx.networks, ctx.compute).await;
        moved.anchors = ctx.anchors;
        moved.reach = Some(reach);
        moved
    }

    /// The floor anchors are placed on: what the character can walk to, the whole walkable floor
    /// where no start is known.
    pub fn reach(&self) -> &WalkableGrid {
        self.reach.as_ref().unwrap_or(&self.analysis.walkable)
    }
}
