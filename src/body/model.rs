//! The canonical body: skeleton, skinned rest mesh and body points, embedded at build time.

use std::sync::OnceLock;

use super::error::BodyError;
use super::points::BodyPoints;
use super::skeleton::Skeleton;

const BODY_GLB: &[u8] = include_bytes!("../../assets/body/body.glb");
const BODY_POINTS: &str = include_str!("../../assets/body/body_points.json");

/// A skinned body mesh at rest (metres, Y up, facing +Z, feet on y = 0) and its skeleton.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyModel {
    pub skeleton: Skeleton,
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    /// Four joint indices per vertex; unused slots have weight 0.
    pub joints: Vec<[u32; 4]>,
    /// Four weights per vertex, summing to 1.
    pub weights: Vec<[f32; 4]>,
    /// Triangle list.
    pub indices: Vec<u32>,
    pub points: BodyPoints,
}

impl BodyModel {
    /// The canonical body (`assets/body/`, made by `tools/convert_body.py`), parsed once.
    pub fn canonical() -> &'static BodyModel {
        static MODEL: OnceLock<BodyModel> = OnceLock::new();
        MODEL.get_or_init(|| {
            // The assets are part of the build; tests/body.rs checks they load.
            BodyModel::from_glb(BODY_GLB, BODY_POINTS)
                .unwrap_or_else(|e| panic!("the embedded assets/body is broken ({e}); rerun tools/convert_body.py"))
        })
    }

    /// Reads a skinned body GLB (the canonical 31 joints, world-aligned rest frames) and its body points.
    pub fn from_glb(bytes: &[u8], points_json: &str) -> Result<BodyModel, BodyError> {
        let (skeleton, mesh) = super::load::read_glb(bytes)?;
        let points = BodyPoints::from_json(points_json, mesh.positions.len())?;
        Ok(BodyModel {
            skeleton,
            positions: mesh.positions,
            normals: mesh.normals,
            joints: mesh.joints,
            weights: mesh.weights,
            indices: mesh.indices,
            points,
        })
    }

    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }
}
