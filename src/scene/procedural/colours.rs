//! Colours: the interior palettes and the style of one room.

use super::*;

/// Base colours (linear RGBA) drawn once per scene from small palettes of pleasant interior colours.
pub(super) struct Style {
    pub(super) floor: Rgba,
    pub(super) wall: Rgba,
    pub(super) door: Rgba,
    pub(super) sofa: Rgba,
    pub(super) armchair: Rgba,
    pub(super) legs: Rgba,
    /// Dining table and chair frames.
    pub(super) wood: Rgba,
    pub(super) chair_seat: Rgba,
    /// Shelves and desk.
    pub(super) furniture: Rgba,
    pub(super) bed_frame: Rgba,
    pub(super) bedding: Rgba,
    pub(super) pillow: Rgba,
    pub(super) shade: Rgba,
    pub(super) metal: Rgba,
    pub(super) stool: Rgba,
}

pub(super) const FLOORS: &[u32] = &[0xB08B62, 0x8A6446, 0xC9B392, 0x9C8570];
pub(super) const WALLS: &[u32] = &[0xEDE8DF, 0xDCE3D5, 0xD9DEE4, 0xEFE2D3];
pub(super) const FABRICS: &[u32] = &[0x2F6F73, 0xC9962E, 0xB5603F, 0x34466E, 0x7C8A5A, 0x8E8C8A, 0x9B4F5E];
pub(super) const WOODS: &[u32] = &[0xA0714A, 0x7A5234, 0xC49A6C, 0x5C3E2A];
pub(super) const PAINTS: &[u32] = &[0xF2F0EB, 0x2B2B2B, 0x6E8B74, 0xD8C8A8];
pub(super) const BEDDING: &[u32] = &[0xF4F1EA, 0xDDE6EE, 0xEAD9D0];
pub(super) const SHADES: &[u32] = &[0xF3E7C9, 0xF0EDE6, 0xE8D5B5];
pub(super) const METALS: &[u32] = &[0x2A2A2C, 0xB08D57, 0x9A9DA1];
pub(super) const ACCENTS: &[u32] = &[0xC0392B, 0x2E86AB, 0xE0B04A, 0x3D3D3D];

impl Style {
    pub(super) fn draw(rng: &mut ChaCha8Rng) -> Style {
        let floor = pick(rng, FLOORS);
        let wall = pick(rng, WALLS);
        let sofa = pick(rng, FABRICS);
        let armchair = pick_except(rng, FABRICS, &[sofa]);
        let wood = pick(rng, WOODS);
        let chair_seat = pick_except(rng, FABRICS, &[sofa, armchair]);
        let furniture = if rng.random_bool(0.5) { pick(rng, PAINTS) } else { pick_except(rng, WOODS, &[wood]) };
        let bed_frame = pick_except(rng, WOODS, &[wood, furniture]);
        let bedding = pick(rng, BEDDING);
        let shade = pick(rng, SHADES);
        let metal = pick(rng, METALS);
        let stool = pick(rng, ACCENTS);
        Style {
            floor: linear(floor),
            wall: linear(wall),
            door: linear(0xF5F3EE),
            sofa: linear(sofa),
            armchair: linear(armchair),
            legs: linear(0x3A2E26),
            wood: linear(wood),
            chair_seat: linear(chair_seat),
            furniture: linear(furniture),
            bed_frame: linear(bed_frame),
            bedding: linear(bedding),
            pillow: mix(linear(bedding), [1.0; 4], 0.5),
            shade: linear(shade),
            metal: linear(metal),
            stool: linear(stool),
        }
    }
}

pub(super) fn pick(rng: &mut ChaCha8Rng, palette: &[u32]) -> u32 {
    palette[rng.random_range(0..palette.len())]
}

/// A colour of `palette` other than those in `avoid` (which must leave one).
pub(super) fn pick_except(rng: &mut ChaCha8Rng, palette: &[u32], avoid: &[u32]) -> u32 {
    let left: Vec<u32> = palette.iter().copied().filter(|c| !avoid.contains(c)).collect();
    if left.is_empty() { pick(rng, palette) } else { pick(rng, &left) }
}

/// sRGB `0xRRGGBB` to linear RGBA.
pub(super) fn linear(hex: u32) -> Rgba {
    let channel = |shift: u32| {
        let c = ((hex >> shift) & 0xFF) as f32 / 255.0;
        if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
    };
    [channel(16), channel(8), channel(0), 1.0]
}

pub(super) fn mix(a: Rgba, b: Rgba, t: f32) -> Rgba {
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * t)
}
