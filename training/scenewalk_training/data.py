"""Loading the dataset folder (`scenewalk dataset build`), features, windows and candidates.

Conventions (the model cards repeat them):
- Pose feature (pose CVAE, place refiner): 151 values = the 25 x 6 local 6D rotations with the root's
  facing removed (root rotation turned by -facing about Y, so the Hips' left-right axis is +X and the
  body faces +Z; `Pose::facing`), then the root height above the floor. Normalised by mean/std
  computed here over the training split.
- Motion frame feature (motion CVAE): 153 values = the 25 x 6 6D rotations in the window's canonical
  frame (start root at the origin, start heading 0), then the root position (x, y, z) in that frame.
- Place refiner candidates: 0.2 m floor grid (cell centres at (i + 0.5) * 0.2 in world x and z), 8
  facings k * pi / 4. A training pose gets one of the 4 cell centres around it (the 2 x 2 block of
  cells whose centres enclose the root) and one of the 2 facings that bracket its facing; the target
  is the offset (dx, dz in the candidate's frame, dfacing). Context points go into the candidate's
  frame: relative to (candidate x, floor, candidate z), turned by -candidate facing about Y; 512 of
  the 2048 stored points per sample, redrawn every epoch (PointNet cost on 2 CPU cores).
- Mapper: K = 16 direction bins over direction01 = (atan2(dx, dz) + pi) / (2 pi), bin k centred at
  (k + 0.5) / K.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from . import contract as C
from .skeleton import Skeleton, facing_of_6d, heading_of_6d, rotate_6d_about_y, rotate_vec_about_y, wrap_angle

SPLITS = {"train": 0, "val": 1, "test": 2}
WINDOW = C.PIECE_FRAMES + 1  # the start anchor, then M = 60 synthesised frames
POSE_DIM, MOTION_FRAME_DIM = C.POSE_DIM, C.MOTION_FRAME_DIM
CELL, HEADINGS, MAPPER_BINS = C.CANDIDATE_CELL, C.HEADINGS, C.MAPPER_BINS
FLOOR_Y = 0.0  # procedural rooms of the dataset have their floor at y = 0


def _npy(path: Path, mmap: bool = False) -> np.ndarray:
    return np.load(path, mmap_mode="r" if mmap else None)


@dataclass
class Stats:
    mean: np.ndarray
    std: np.ndarray

    @staticmethod
    def of(x: np.ndarray, floor: float = 1e-3) -> Stats:
        x = x.reshape(-1, x.shape[-1]).astype(np.float64)
        return Stats(x.mean(0).astype(np.float32), np.maximum(x.std(0), floor).astype(np.float32))

    def to_dict(self) -> dict:
        return {"mean": [float(v) for v in self.mean], "std": [float(v) for v in self.std]}

    @staticmethod
    def from_dict(d: dict) -> Stats:
        return Stats(np.asarray(d["mean"], np.float32), np.asarray(d["std"], np.float32))


def canonical_pose_features(rot6d: np.ndarray, root: np.ndarray, yaw: str = "heading") -> np.ndarray:
    """rot6d [N, 25, 6], root [N, 4] (x, y, z, heading) -> [N, 151] yaw-free pose feature. `yaw` names the
    yaw turned away: "heading", the stored root heading (the Hips' +Z, as the app's `Pose::with_heading(0)`
    turns a pose for the Place Refiner), or "facing", that of the Hips' left-right axis (`Pose::facing`),
    which stays defined when the body lies on its back, where the Hips' +Z points up and its yaw is noise."""
    r = torch.from_numpy(np.ascontiguousarray(rot6d, dtype=np.float32)).clone()
    if yaw == "facing":
        h = facing_of_6d(r[:, 0])
    else:
        h = torch.from_numpy(np.ascontiguousarray(root[:, 3], dtype=np.float32))
    r[:, 0] = rotate_6d_about_y(r[:, 0], -h)
    height = torch.from_numpy(np.ascontiguousarray(root[:, 1:2], dtype=np.float32)) - FLOOR_Y
    return torch.cat([r.reshape(len(r), -1), height], dim=1).numpy()


class Dataset:
    """The dataset folder; arrays load lazily."""

    def __init__(self, root: str | Path):
        self.root = Path(root)
        if not (self.root / "skeleton.json").is_file():
            raise FileNotFoundError(f"{self.root}/skeleton.json is missing: is this a dataset folder (scenewalk dataset build)?")
        self.skeleton = Skeleton.load(self.root / "skeleton.json")
        self._cache: dict[str, np.ndarray] = {}

    def arr(self, name: str) -> np.ndarray:
        if name not in self._cache:
            self._cache[name] = _npy(self.root / name)
        return self._cache[name]

    def json(self, name: str):
        return json.loads((self.root / name).read_text())

    # --- frames (pose CVAE) --------------------------------------------------------------------
    def frames(self, split: str) -> tuple[np.ndarray, np.ndarray]:
        """Facing-free pose features [N, 151] (the pose CVAE's) and action labels [N] of one split."""
        mask = self.arr("split.npy") == SPLITS[split]
        feats = canonical_pose_features(self.arr("poses.npy")[mask], self.arr("root.npy")[mask], yaw="facing")
        return feats, self.arr("labels.npy")[mask].astype(np.int64)

    # --- motion windows -------------------------------------------------------------------------
    def window_starts(self, split: str, stride: int) -> np.ndarray:
        """First frames of the 61-frame windows inside one clip of `split`, every `stride` frames."""
        clip = self.arr("clip.npy")
        split_ = self.arr("split.npy")
        out = []
        # Clip runs: contiguous frames with one clip index.
        change = np.flatnonzero(np.diff(clip) != 0) + 1
        bounds = np.concatenate([[0], change, [len(clip)]])
        for a, b in zip(bounds[:-1], bounds[1:]):
            if split_[a] != SPLITS[split] or b - a < WINDOW:
                continue
            out.extend(range(a, b - WINDOW + 1, stride))
        return np.asarray(out, dtype=np.int64)

    def windows(self, starts: np.ndarray) -> dict[str, torch.Tensor]:
        """Windows in their canonical frame: frames [B, 61, 153], contacts [B, 61, 2], labels [B, 61]."""
        idx = starts[:, None] + np.arange(WINDOW)[None, :]
        return canonical_windows(self.arr("poses.npy")[idx], self.arr("root.npy")[idx], self.arr("contacts.npy")[idx], self.arr("labels.npy")[idx])

    # --- placements (place refiner) -------------------------------------------------------------
    def placements(self, split: str) -> dict[str, np.ndarray]:
        rooms = {r["index"]: r["split"] for r in self.json("interaction/rooms.json")}
        pl = self.json("interaction/placements.json")
        mask = np.array([rooms[p["room"]] == split for p in pl], dtype=bool)
        poses = self.arr("interaction/place_poses.npy")[mask]
        # The yaw of a placement is the way the body faces (the Hips' left-right axis), not its stored
        # heading (the Hips' +Z): lying, +Z points up and its yaw is noise, and so was a lie's label.
        root = self.arr("interaction/place_root.npy")[mask].astype(np.float32)
        root[:, 3] = facing_of_6d(torch.from_numpy(np.ascontiguousarray(poses[:, 0], dtype=np.float32))).numpy()
        points = self.arr("interaction/place_points.npy")[mask]
        actions = self.skeleton.actions
        return {
            "pose": canonical_pose_features(poses, root, yaw="facing"),
            "root": root,
            "points": points.astype(np.float32),
            "action": np.array([actions.index(p["action"]) for p in np.asarray(pl, dtype=object)[mask]], dtype=np.int64),
        }

    # --- pieces (mapper) ------------------------------------------------------------------------
    def pieces(self, split: str) -> dict[str, np.ndarray]:
        rooms = {r["index"]: r["split"] for r in self.json("interaction/rooms.json")}
        traj = self.json("interaction/trajectories.json")
        pieces = self.json("interaction/pieces.json")
        mask = np.array([rooms[traj[p["trajectory"]]["room"]] == split for p in pieces], dtype=bool)
        bps = self.arr("interaction/piece_bps.npy")[mask].astype(np.float32)
        d = np.array([p["direction01"] for p in pieces], dtype=np.float32)[mask]
        return {"bps": bps, "direction01": d}


def canonical_windows(poses: np.ndarray, root: np.ndarray, contacts: np.ndarray, labels: np.ndarray) -> dict[str, torch.Tensor]:
    """poses [B, T, 25, 6], root [B, T, 4] -> frames [B, T, 153] in the frame of each window's first frame."""
    p = torch.from_numpy(np.ascontiguousarray(poses, dtype=np.float32))
    r = torch.from_numpy(np.ascontiguousarray(root, dtype=np.float32))
    h0 = r[:, 0, 3]  # [B]
    B, T = r.shape[:2]
    turn = (-h0)[:, None].expand(B, T)
    root_rot = rotate_6d_about_y(p[:, :, 0], turn)
    p = torch.cat([root_rot.unsqueeze(2), p[:, :, 1:]], dim=2)
    pos = r[:, :, :3] - torch.stack([r[:, 0, 0], torch.zeros_like(h0), r[:, 0, 2]], -1)[:, None, :]
    pos = rotate_vec_about_y(pos, turn)
    frames = torch.cat([p.reshape(B, T, -1), pos], dim=-1)
    return {
        "frames": frames,
        "contacts": torch.from_numpy(np.ascontiguousarray(contacts, dtype=np.float32)),
        "labels": torch.from_numpy(np.ascontiguousarray(labels, dtype=np.int64)),
    }


def straight_path(frames: torch.Tensor) -> torch.Tensor:
    """The planned path used in training (supplement 1.2): the straight line from the first to the last
    frame's root, per synthesised frame t = 1..60: (x, z, sin o, cos o) in the canonical frame, with
    o the line's direction atan2(dx, dz); where the root moves under 0.2 m the orientation follows the
    heading interpolated linearly (shortest way) from the start to the end anchor instead."""
    B, T, _ = frames.shape
    start, end = frames[:, 0, 150:153], frames[:, -1, 150:153]
    s = torch.linspace(0, 1, T, dtype=frames.dtype)[1:]  # [60]
    xz0 = start[:, [0, 2]]
    xz1 = end[:, [0, 2]]
    xz, line = _line(xz0, xz1, T - 1)
    d = xz1 - xz0
    h0 = heading_of_6d(frames[:, 0, 0:6])
    h1 = heading_of_6d(frames[:, -1, 0:6])
    interp = h0[:, None] + wrap_angle(h1 - h0)[:, None] * s[None, :]
    moving = (d.norm(dim=-1) >= 0.2)[:, None]
    o = torch.where(moving, line[:, None].expand(B, T - 1), interp)
    return torch.stack([xz[..., 0], xz[..., 1], torch.sin(o), torch.cos(o)], dim=-1)


def _line(xz0: torch.Tensor, xz1: torch.Tensor, frames: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Points [B, frames, 2] at t = 1..frames of `frames` equal steps from xz0 to xz1, and the line's
    direction atan2(dx, dz) [B]."""
    s = torch.arange(1, frames + 1, dtype=xz0.dtype) / frames
    d = xz1 - xz0
    return xz0[:, None, :] + d[:, None, :] * s[None, :, None], torch.atan2(d[:, 0], d[:, 1])


def walking_paths(ds: Dataset, split: str, stride: int, min_chord: float) -> tuple[torch.Tensor, torch.Tensor]:
    """The Path Refiner's pairs from the windows of `split` that walk throughout (every frame labelled
    walk) and get at least `min_chord` metres from where they start: the planned path [N, 60, 4]
    (the straight line start -> end, (x, z, sin o, cos o), o its direction; `straight_path`'s
    convention) and the root (x, z) walked [N, 60, 2], both in the window's canonical frame."""
    starts = ds.window_starts(split, stride)
    idx = starts[:, None] + np.arange(WINDOW)[None, :]
    walk = ds.skeleton.actions.index("walk")
    walking = (ds.arr("labels.npy")[idx] == walk).all(1)
    root = torch.from_numpy(np.ascontiguousarray(ds.arr("root.npy")[idx[walking]], dtype=np.float32))  # [N, 61, 4]
    h0 = root[:, 0, 3]
    rel = root[..., :3] - root[:, :1, :3] * torch.tensor([1.0, 0.0, 1.0])
    xz = rotate_vec_about_y(rel, (-h0)[:, None].expand(-1, WINDOW))[..., [0, 2]]  # [N, 61, 2]
    moving = (xz[:, -1] - xz[:, 0]).norm(dim=-1) >= min_chord
    xz = xz[moving]
    line, o = _line(xz[:, 0], xz[:, -1], WINDOW - 1)
    o = o[:, None].expand(-1, WINDOW - 1)
    path = torch.cat([line, torch.sin(o)[..., None], torch.cos(o)[..., None]], -1)
    return path.contiguous(), xz[:, 1:].contiguous()


def synth_pairs(ds: Dataset, split: str) -> tuple[torch.Tensor, torch.Tensor]:
    """The Motion Synthesizer's pairs of `split` (`pairs/` of the dataset folder): frames 1..60 of the
    matched base and of the real window [N, 60, 153] each, both in the real window's canonical frame
    (the base's frame 0 is the real one)."""
    folder = ds.root / "pairs"
    if not (folder / "starts.npy").is_file():
        raise FileNotFoundError(f"{folder} is missing: rebuild the dataset (scenewalk dataset build)")
    sel = np.flatnonzero(_npy(folder / "split.npy") == SPLITS[split])
    starts = _npy(folder / "starts.npy")[sel].astype(np.int64)
    real = ds.windows(starts)["frames"][:, 1:].contiguous()
    root = np.array(_npy(folder / "base_root.npy", mmap=True)[sel])
    root[:, 0] = ds.arr("root.npy")[starts]  # the real frame 0 (equal up to rounding) sets the frame
    poses = _npy(folder / "base_poses.npy", mmap=True)[sel]
    base = canonical_windows(poses, root, np.zeros(root.shape[:2] + (2,)), np.zeros(root.shape[:2]))["frames"][:, 1:]
    return base.contiguous(), real


@torch.no_grad()
def synth_sample_figures(m, fk, base: torch.Tensor, real: torch.Tensor, samples: int, seed: int = 0) -> dict:
    """What inference sees of a Motion Synthesizer, in metres over the upper-body joints' positions
    (forward kinematics of the base's root and lower body with each upper body, so only the upper body
    differs): `base_m` the base from the real window, `mean_m` the decode at the prior's mean, `best_of_m` the
    nearest of `samples` prior samples, `spread_m` between samples (their diversity) and
    `real_to_samples_m` from the real window to the samples (calibrated: equal to the spread)."""
    from .models.synthesizer import UPPER_JOINTS

    g = torch.Generator().manual_seed(seed)
    c = m.condition(base)
    upper, joints = m.upper, list(UPPER_JOINTS)
    B, T, _ = base.shape

    def positions(up: torch.Tensor) -> torch.Tensor:
        f = base.clone()
        f[..., upper] = up
        return fk(f[..., :150].reshape(B, T, 25, 6), f[..., 150:153])[..., joints, :]

    target = positions(real[..., upper])
    outs = torch.stack([positions(base[..., upper] + m.decode(m.prior(torch.randn(B, m.latent, generator=g)), c)) for _ in range(samples)])
    dist = lambda a, b: (a - b).norm(dim=-1).mean((-1, -2))  # noqa: E731  [..., B]
    pairs = [dist(outs[a], outs[b]) for a in range(samples) for b in range(a + 1, samples)]
    mean = positions(base[..., upper] + m.decode(m.prior.mean.expand(B, -1), c))
    return {"base_m": float(dist(positions(base[..., upper]), target).mean()),
            "mean_m": float(dist(mean, target).mean()),
            "best_of_m": float(dist(outs, target[None]).min(0).values.mean()),
            "spread_m": float(torch.stack(pairs).mean()),
            "real_to_samples_m": float(dist(outs, target[None]).mean()),
            "pieces": B}


@torch.no_grad()
def path_sample_figures(m, path: torch.Tensor, target: torch.Tensor, samples: int, seed: int = 0) -> dict:
    """What inference sees of a Path Refiner: `samples` prior samples per planned path. Distances in
    metres, each the mean over frames 1..60 of the per-frame floor distance: `planned_m` the planned
    path from the walked one, `mean_m` the decode at the prior's mean, `best_of_m` the nearest of the samples,
    `spread_m` between samples (mean over pairs: the paths' diversity) and `real_to_samples_m` from the
    walked path to the samples (mean over samples): a calibrated sampler has the walked path look like
    one more sample, the two equal; a spread under it is a sampler too timid, over it one too wild."""
    g = torch.Generator().manual_seed(seed)
    c = m.condition(path)
    outs = torch.stack([path[..., :2] + m.decode(m.prior(torch.randn(len(path), m.latent, generator=g)), c) for _ in range(samples)])
    dist = lambda a, b: (a - b).norm(dim=-1).mean(-1)  # noqa: E731  [..., N]
    pairs = [dist(outs[a], outs[b]) for a in range(samples) for b in range(a + 1, samples)]
    return {"planned_m": float(dist(path[..., :2], target).mean()),
            "mean_m": float(dist(path[..., :2] + m.decode(m.prior.mean.expand(len(path), -1), c), target).mean()),
            "best_of_m": float(dist(outs, target[None]).min(0).values.mean()),
            "spread_m": float(torch.stack(pairs).mean()),
            "real_to_samples_m": float(dist(outs, target[None]).mean()),
            "pieces": len(path)}


# --- place refiner candidates ------------------------------------------------------------------

def draw_candidates(root: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """One candidate per pose: (x, z) of one of the 4 cell centres around the root, and the heading of
    one of the 2 grid headings that bracket the root's heading. Returns cand [N, 3] (x, z, heading) and
    target [N, 3] (dx, dz in the candidate's frame, dheading)."""
    x, z, h = root[:, 0], root[:, 2], root[:, 3]
    # Cell centres at (i + 0.5) * CELL: the lower-left centre of the enclosing 2 x 2 block.
    i0 = np.floor(x / CELL - 0.5)
    j0 = np.floor(z / CELL - 0.5)
    di = rng.integers(0, 2, size=len(x))
    dj = rng.integers(0, 2, size=len(x))
    cx = (i0 + di + 0.5) * CELL
    cz = (j0 + dj + 0.5) * CELL
    step = 2 * np.pi / HEADINGS
    k0 = np.floor(h / step)
    ch = wrap_angle((k0 + rng.integers(0, 2, size=len(x))) * step)
    dxw, dzw = x - cx, z - cz
    c, s = np.cos(-ch), np.sin(-ch)
    # R_y(a) (x, z) = (c x + s z, -s x + c z)
    dx = c * dxw + s * dzw
    dz = -s * dxw + c * dzw
    dh = wrap_angle(h - ch)
    cand = np.stack([cx, cz, ch], 1).astype(np.float32)
    return cand, np.stack([dx, dz, dh], 1).astype(np.float32)


def points_in_candidate_frame(points: np.ndarray, root: np.ndarray, cand: np.ndarray) -> np.ndarray:
    """points [N, P, 3] relative to (root x, floor, root z), world axes -> relative to (cand x, floor,
    cand z), turned by -cand heading about Y."""
    shift = np.stack([root[:, 0] - cand[:, 0], np.zeros(len(root)), root[:, 2] - cand[:, 1]], 1)[:, None, :]
    p = points + shift.astype(np.float32)
    c, s = np.cos(-cand[:, 2])[:, None], np.sin(-cand[:, 2])[:, None]
    out = np.empty_like(p)
    out[..., 0] = c * p[..., 0] + s * p[..., 2]
    out[..., 1] = p[..., 1]
    out[..., 2] = -s * p[..., 0] + c * p[..., 2]
    return out


def candidate_context(points: np.ndarray, root: np.ndarray, cand: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """The Place Refiner's scene context for each candidate, as the app builds it: of a placement's
    stored points (relative to the true root, from a disc wider than the context's), those within
    CONTEXT_RADIUS of the candidate, in its frame; n of them drawn without replacement (with, when
    fewer are near; zeros when none). [N, P, 3] -> [N, n, 3]."""
    p = points_in_candidate_frame(points, root, cand)
    near = p[..., 0] ** 2 + p[..., 2] ** 2 < C.CONTEXT_RADIUS**2
    keys = np.where(near, rng.random(near.shape), np.inf)
    order = np.argsort(keys, axis=1)
    count = near.sum(1)
    idx = np.take_along_axis(order, np.arange(n)[None, :] % np.maximum(count, 1)[:, None], axis=1)
    out = np.take_along_axis(p, idx[..., None], axis=1)
    out[count == 0] = 0.0
    return out


def direction_bins(k: int = MAPPER_BINS) -> np.ndarray:
    """Bin centres in direction01 units and their angles atan2(dx, dz) = 2 pi d - pi."""
    return (np.arange(k) + 0.5) / k


def soft_direction_target(d01: torch.Tensor, k: int = MAPPER_BINS, kappa: float = 8.0) -> torch.Tensor:
    """A von Mises-smoothed one-hot over the K bins (for the auxiliary cross-entropy)."""
    centres = torch.as_tensor(direction_bins(k), dtype=d01.dtype)
    logits = kappa * torch.cos(2 * math.pi * (centres[None, :] - d01[:, None]))
    return torch.softmax(logits, dim=-1)
