"""A tiny synthetic dataset folder with the real layout (for tests and CI smoke runs; seconds to write)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import torch

from .skeleton import ForwardKinematics, Skeleton, matrix_to_rot6d, rot_y

ACTIONS = ["walk", "stand", "squat", "reach", "lie", "sit", "stand_to_sit", "sit_to_stand", "stand_to_lie", "lie_to_stand", "walk_to_stand", "stand_to_walk"]
JOINTS = ["Hips", "LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RHipJoint", "RightUpLeg", "RightLeg", "RightFoot",
          "RightToeBase", "LowerBack", "Spine", "Spine1", "Neck", "Neck1", "Head", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand",
          "LeftFingerBase", "LeftHandFinger1", "LThumb", "RightShoulder", "RightArm", "RightForeArm", "RightHand", "RightFingerBase",
          "RightHandFinger1", "RThumb"]
PARENTS = [None, 0, 1, 2, 3, 4, 0, 6, 7, 8, 9, 0, 11, 12, 13, 14, 15, 13, 17, 18, 19, 20, 21, 20, 13, 24, 25, 26, 27, 28, 27]
NET_JOINTS = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 24, 25, 26, 27]
OFFSETS = [[0.0, 0.8727, 0.0132], [0.0, 0.0, 0.0], [0.1014, -0.0081, -0.0083], [0.0411, -0.3909, 0.0324], [0.0381, -0.4056, -0.0147],
           [0.014, -0.0446, 0.1308], [0.0, 0.0, 0.0], [-0.1014, -0.0081, -0.0083], [-0.0411, -0.3909, 0.0324], [-0.0381, -0.4056, -0.0147],
           [-0.014, -0.0446, 0.1308], [0.0, 0.0798, -0.0387], [0.0, 0.1413, 0.0171], [0.0, 0.1439, -0.0103], [0.0, 0.175, 0.0238],
           [0.0, 0.0504, 0.0196], [0.0, 0.0504, 0.0196], [0.0227, 0.1038, 0.0403], [0.1473, -0.0227, -0.0023], [0.1613, -0.1806, 0.0008],
           [0.122, -0.1242, 0.1632], [0.0107, -0.0157, 0.0261], [0.0171, -0.0249, 0.0683], [0.0011, -0.0075, 0.0439], [-0.0227, 0.1038, 0.0403],
           [-0.1473, -0.0227, -0.0023], [-0.1613, -0.1806, 0.0008], [-0.122, -0.1242, 0.1632], [-0.0107, -0.0157, 0.0261],
           [-0.0171, -0.0249, 0.0683], [-0.0011, -0.0075, 0.0439]]


def _rot_x(a: torch.Tensor) -> torch.Tensor:
    c, s = torch.cos(a), torch.sin(a)
    z, o = torch.zeros_like(a), torch.ones_like(a)
    return torch.stack([torch.stack([o, z, z], -1), torch.stack([z, c, -s], -1), torch.stack([z, s, c], -1)], -2)


def write(root: str | Path, clips: int = 8, frames: int = 90, rooms: int = 4, placements_per_room: int = 12,
          pieces_per_room: int = 6, points: int = 256, seed: int = 0) -> Path:
    root = Path(root)
    (root / "interaction").mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    skel = {"actions": ACTIONS, "fps": 30.0, "frame": "Y up, metres, the body faces +Z at heading 0", "joints": JOINTS,
            "net_joint_names": [JOINTS[j] for j in NET_JOINTS], "net_joints": NET_JOINTS, "offsets": OFFSETS, "parents": PARENTS,
            "rotation": "6D: the first two columns of the local rotation matrix, column-major"}
    (root / "skeleton.json").write_text(json.dumps(skel))
    fk = ForwardKinematics(Skeleton.load(root / "skeleton.json"))

    def poses_for(n: int, phase: float, heading: np.ndarray) -> torch.Tensor:
        t = torch.arange(n, dtype=torch.float32)[:, None]
        amp = torch.from_numpy(rng.uniform(0.05, 0.4, size=(1, 25)).astype(np.float32))
        ang = amp * torch.sin(0.2 * t + phase + torch.arange(25)[None, :])
        m = _rot_x(ang)  # [n, 25, 3, 3]
        m[:, 0] = rot_y(torch.from_numpy(heading.astype(np.float32))) @ m[:, 0]
        return matrix_to_rot6d(m)

    P, R, L, C, K, S = [], [], [], [], [], []
    meta = []
    split_of = ["train"] * max(1, clips - 2) + ["val", "test"]
    for c in range(clips):
        h0 = rng.uniform(-math.pi, math.pi)
        heading = h0 + 0.01 * np.arange(frames)
        pose = poses_for(frames, rng.uniform(0, 6), heading)
        speed = rng.uniform(0.0, 0.04)
        x = np.cumsum(speed * np.sin(heading)) + rng.uniform(-2, 2)
        z = np.cumsum(speed * np.cos(heading)) + rng.uniform(-2, 2)
        y = 0.9 + 0.02 * np.sin(0.3 * np.arange(frames))
        P.append(pose.numpy())
        R.append(np.stack([x, y, z, np.remainder(heading + math.pi, 2 * math.pi) - math.pi], 1))
        # The val clip walks, so every network has val samples (the Path Refiner's are walking windows).
        L.append(np.full(frames, 0 if split_of[c % len(split_of)] == "val" else c % len(ACTIONS)))
        C.append(rng.integers(0, 2, size=(frames, 2)))
        K.append(np.full(frames, c))
        S.append(np.full(frames, ["train", "val", "test"].index(split_of[c % len(split_of)])))
        meta.append({"index": c, "name": f"synthetic_{c}", "split": split_of[c % len(split_of)], "start": c * frames, "frames": frames,
                     "meta": {"dataset": "synthetic", "licence": "none (generated)", "derived": None}})
    P = np.concatenate(P).astype(np.float32)
    R = np.concatenate(R).astype(np.float32)
    J = fk(torch.from_numpy(P), torch.from_numpy(R[:, :3])).numpy()
    for name, arr in [("poses", P), ("root", R), ("joints", J.astype(np.float32)), ("labels", np.concatenate(L).astype(np.uint8)),
                      ("contacts", np.concatenate(C).astype(np.uint8)), ("clip", np.concatenate(K).astype(np.int32)),
                      ("split", np.concatenate(S).astype(np.uint8))]:
        np.save(root / f"{name}.npy", arr)
    (root / "clips.json").write_text(json.dumps(meta))
    _write_pairs(root / "pairs", P, R, np.concatenate(S), clips, frames)

    room_split = ["train", "train", "val", "test"]
    rooms_json, pl, pposes, proot, ppts, traj, pieces, bps = [], [], [], [], [], [], [], []
    tpose, troot = [], []
    for r in range(rooms):
        rooms_json.append({"index": r, "layout": "synthetic", "seed": r, "split": room_split[r % 4]})
        for k in range(placements_per_room):
            h = rng.uniform(-math.pi, math.pi)
            rootp = np.array([rng.uniform(0, 4), rng.uniform(0.4, 1.0), rng.uniform(0, 4)])
            pl.append({"room": r, "action": ["sit", "stand", "lie", "reach"][k % 4], "object": "box", "clip": "synthetic_0", "frame": 0,
                       "root": rootp.tolist(), "heading": h})
            pposes.append(poses_for(1, rng.uniform(0, 6), np.array([h])).numpy()[0])
            proot.append([*rootp, h])
            ppts.append(rng.uniform([-1.8, 0, -1.8], [1.8, 2, 1.8], size=(points, 3)))
        for _ in range(pieces_per_room):
            traj.append({"room": r, "clip": "synthetic_0", "start": 0, "frames": 60})
            tpose.append(poses_for(60, 0.0, np.zeros(60)).numpy())
            troot.append(np.zeros((60, 4)))
            pieces.append({"trajectory": len(traj) - 1, "start": (len(traj) - 1) * 60, "start_root": [0, 0.9, 0], "end_root": [1, 0.9, 0],
                           "direction01": float(rng.uniform(0, 1)), "centre": [0.5, 1.0, 0.0]})
            bps.append(rng.uniform(0, 1, size=10_000))
    (root / "interaction" / "rooms.json").write_text(json.dumps(rooms_json))
    (root / "interaction" / "placements.json").write_text(json.dumps(pl))
    (root / "interaction" / "trajectories.json").write_text(json.dumps(traj))
    (root / "interaction" / "pieces.json").write_text(json.dumps(pieces))
    np.save(root / "interaction" / "place_poses.npy", np.asarray(pposes, np.float32))
    np.save(root / "interaction" / "place_root.npy", np.asarray(proot, np.float32))
    np.save(root / "interaction" / "place_points.npy", np.asarray(ppts, np.float32))
    np.save(root / "interaction" / "traj_poses.npy", np.concatenate(tpose).astype(np.float32))
    np.save(root / "interaction" / "traj_root.npy", np.concatenate(troot).astype(np.float32))
    np.save(root / "interaction" / "piece_bps.npy", np.asarray(bps, np.float32))
    return root


def _write_pairs(folder: Path, poses: np.ndarray, root: np.ndarray, split: np.ndarray, clips: int, frames: int, window: int = 61):
    """The Motion Synthesizer's pairs as `scenewalk dataset build` writes them: for windows of the train
    and val clips, a stand-in "matched base" (the next clip's poses over the window's own root path;
    frame 0 the real one)."""
    folder.mkdir(parents=True, exist_ok=True)
    bp, br, st, sp = [], [], [], []
    for c in range(clips):
        a = c * frames
        if split[a] > 1:
            continue
        other = ((c + 1) % clips) * frames
        for t in range(0, frames - window + 1, 10):
            p = poses[other + t : other + t + window].copy()
            p[0] = poses[a + t]
            bp.append(p)
            br.append(root[a + t : a + t + window])
            st.append(a + t)
            sp.append(split[a])
    np.save(folder / "base_poses.npy", np.asarray(bp, np.float32))
    np.save(folder / "base_root.npy", np.asarray(br, np.float32))
    np.save(folder / "starts.npy", np.asarray(st, np.int32))
    np.save(folder / "split.npy", np.asarray(sp, np.uint8))
