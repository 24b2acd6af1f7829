"""The numbers training and inference agree on: read from contract.json, which the Rust side's
`src/contract.rs` writes and a Rust test holds equal to its constants. Import them from here, never
retype them."""

from __future__ import annotations

import json
from pathlib import Path

_C = json.loads((Path(__file__).with_name("contract.json")).read_text())

LATENT: int = _C["latent"]
PIECE_FRAMES: int = _C["piece_frames"]
BPS_SEED: int = _C["bps_seed"]
BPS_COUNT: int = _C["bps_count"]
CONTEXT_POINTS: int = _C["context_points"]
CONTEXT_RADIUS: float = _C["context_radius"]
POSE_DIM: int = _C["pose_dim"]
MOTION_FRAME_DIM: int = _C["motion_frame_dim"]
CANDIDATE_CELL: float = _C["candidate_cell"]
HEADINGS: int = _C["headings"]
MAPPER_BINS: int = _C["mapper_bins"]
