//! Seeded procedural rooms: a living room, a bedroom, or both joined by a door (the scene the app opens on).
//!
//! Frame: Y up, metres; x runs west to east, z north to south. Rooms are axis-aligned rectangles of
//! 4-6 m per side, enclosed by walls 2.6 m high and 0.1 m thick; the floor is one closed slab whose top
//! is y = 0. Door openings are 0.9 m wide and 2.05 m high: one exterior door in the living room (or in
//! the single room) and, in the apartment, one in the wall shared by the two rooms. The door leaves
//! (`door_1`, `door_2`) stand open flat against a wall: the exterior one outside, the inner one in the
//! bedroom.
//! Each room has a window (`window_1`, `window_2`) in an outer wall, sill 0.95 m, head 2.15 m, where
//! nothing taller than 0.9 m stands against the wall under it, preferably with the floor in front
//! free to stand on (`windows`); the windows draw from their own stream, after the furniture.
//!
//! Everything is built from closed, outward-facing boxes and capped cylinders (counter-clockwise front
//! faces, as glTF requires) with real sizes: sofa and armchair seats at ~0.42 m with backrest and
//! armrests, dining and desk chairs at ~0.45 m with a backrest, a stool at 0.50-0.62 m, a bed whose
//! mattress top is ~0.55 m with a headboard, dining table and desk tops at ~0.75 m, a 1.8 m tall, shallow
//! shelf and a ~1.6 m floor lamp.
//!
//! Layout rules (all randomness comes from a ChaCha8 stream seeded by [`RoomSpec::seed`], so the same
//! seed gives the same scene):
//! - the living room holds a sofa, the dining table with four chairs around it, an armchair, a shelf, a
//!   lamp and a stool; the bedroom a bed, a desk with its chair, a shelf and a lamp;
//! - sofas, armchairs, shelves, beds and desks stand with their backs against a wall; the dining table
//!   stands free; lamps go beside a sofa, armchair or bed, or in a corner; the stool at a table end or
//!   against a wall;
//! - furniture keeps 3 cm from walls, 5 cm from other pieces and clear of a 1.3 m x 1.2 m zone in front
//!   of every door, so no two objects intersect;
//! - every seat (the front of sofas and armchairs, any side of a bed but its head, any side of a chair or
//!   stool) and the front of every shelf must be reachable from the exterior door by a disc of radius
//!   0.46 m (half of [`CORRIDOR_WIDTH`] plus a 6 cm margin for the 5 cm grid that checks it): walking
//!   corridors are at least 0.8 m wide between furniture and walls wherever people walk. Only the 0.9 m
//!   door openings themselves are narrower;
//! - colours come from small palettes of interior colours, one per category, never repeated between
//!   the sofa, armchair and chair seats, nor between the table, bed frame and shelves.
//!
//! A candidate position that breaks a rule is redrawn; after 80 candidates for one piece the room is
//! redrawn, after 24 rooms the last one keeps the pieces that fit (never seen in practice, but the
//! generator never fails).

use glam::{Vec2, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{Category, Mesh, Scene, SceneObject, units::FrameFix};

mod assemble;
mod colours;
mod furnish;
mod furniture;
mod plan;
mod primitives;
mod windows;

#[cfg(not(target_arch = "wasm32"))]
pub(crate) use assemble::shell;
use assemble::*;
use colours::*;
use furnish::*;
use furniture::*;
use plan::*;
use primitives::*;
use windows::windows;

/// Wall height, floor to the top of the wall.
pub const WALL_HEIGHT: f32 = 2.6;
pub const WALL_THICKNESS: f32 = 0.1;
pub const DOOR_WIDTH: f32 = 0.9;
pub const DOOR_HEIGHT: f32 = 2.05;
/// Narrowest walking corridor kept between furniture, and between furniture and walls.
pub const CORRIDOR_WIDTH: f32 = 0.8;

/// Which rooms to generate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Layout {
    LivingRoom,
    Bedroom,
    /// A living room and a bedroom joined by a door opening.
    Apartment,
}

impl Layout {
    pub const ALL: [Layout; 3] = [Layout::LivingRoom, Layout::Bedroom, Layout::Apartment];

    pub fn name(self) -> &'static str {
        match self {
            Layout::LivingRoom => "living_room",
            Layout::Bedroom => "bedroom",
            Layout::Apartment => "apartment",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RoomSpec {
    pub layout: Layout,
    pub seed: u64,
}

/// The scene the app opens on: the apartment of seed 0.
pub fn default_scene() -> Scene {
    generate(&RoomSpec { layout: Layout::Apartment, seed: 0 })
}

/// Generate the rooms of `spec`; the same spec always gives the same scene.
pub fn generate(spec: &RoomSpec) -> Scene {
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let style = Style::draw(&mut rng);
    let (mut plan, pieces) = (0..RESTARTS)
        .find_map(|_| {
            let plan = Plan::draw(spec.layout, &mut rng);
            furnish(&plan, &style, &mut rng, true).map(|pieces| (plan, pieces))
        })
        .unwrap_or_else(|| {
            let plan = Plan::draw(spec.layout, &mut rng);
            let pieces = furnish(&plan, &style, &mut rng, false).unwrap_or_default();
            (plan, pieces)
        });
    // The windows draw from their own stream: a seed's furniture is the same with them or without.
    let windows = windows(&mut plan, &pieces, &mut ChaCha8Rng::seed_from_u64(spec.seed ^ WINDOW_STREAM));
    build(spec, &plan, &style, pieces, windows)
}

/// Mixed into the seed for the windows' stream.
const WINDOW_STREAM: u64 = 0x7769_6e64_6f77;

const RESTARTS: usize = 24;
const CANDIDATES: usize = 80;
/// Furniture stands this far from walls ...
const WALL_GAP: f32 = 0.03;
/// ... and at least this far from other pieces.
const ITEM_GAP: f32 = 0.05;
/// Radius of the disc that must reach every seat: half the corridor plus the margin that lets an
/// independent check on another 5 cm grid (cells up to 3.5 cm off, paths up to 6 cm off) see 0.8 m.
const CLEARANCE: f32 = CORRIDOR_WIDTH / 2.0 + 0.06;
/// Clearance from door leaves, which stand flat against a wall beside the opening.
const LEAF_CLEARANCE: f32 = 0.3;
/// Cell of the reachability grid.
const CELL: f32 = 0.05;
/// Door centres keep this far from room corners.
const DOOR_EDGE: f32 = 0.75;
const LEAF_WIDTH: f32 = 0.88;
const LEAF_THICKNESS: f32 = 0.04;

pub(crate) type Rgba = [f32; 4];
