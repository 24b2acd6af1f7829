"""The canonical skeleton, 6D rotations and forward kinematics in torch.

Mirrors `src/body/skeleton.rs` and `src/body/rot6d.rs`: rest frames are world-aligned (at rest every
local rotation is the identity), `world_j = world_parent * T(offset_j) * R(rot_j)`, the root is
`T(root) * R(rot_0)`. 6D = the first two columns of the local rotation matrix, `[c0x, c0y, c0z, c1x,
c1y, c1z]`, back to a matrix by Gram-Schmidt. The networks see 25 joints (`net_joints`); the other six
(fingers, thumbs) keep the identity rotation.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

# Joint indices inside the 25 network joints (skeleton.json net_joint_names).
NET_LEFT_FOOT, NET_LEFT_TOE, NET_RIGHT_FOOT, NET_RIGHT_TOE = 4, 5, 9, 10
FEET = (NET_LEFT_FOOT, NET_LEFT_TOE, NET_RIGHT_FOOT, NET_RIGHT_TOE)


@dataclass
class Skeleton:
    names: list[str]
    parents: list[int]  # -1 for the root
    offsets: np.ndarray  # [J, 3]
    net_joints: list[int]
    actions: list[str]
    fps: float

    @staticmethod
    def load(path: str | Path) -> Skeleton:
        s = json.loads(Path(path).read_text())
        parents = [-1 if p is None else int(p) for p in s["parents"]]
        return Skeleton(
            names=list(s["joints"]),
            parents=parents,
            offsets=np.asarray(s["offsets"], dtype=np.float32),
            net_joints=[int(j) for j in s["net_joints"]],
            actions=list(s["actions"]),
            fps=float(s.get("fps", 30.0)),
        )

    @property
    def net_parents(self) -> list[int]:
        """Parents expressed in network-joint indices (every net joint's parent is a net joint)."""
        index = {j: k for k, j in enumerate(self.net_joints)}
        out = []
        for j in self.net_joints:
            p = self.parents[j]
            out.append(-1 if p < 0 else index[p])
        return out


def rot6d_to_matrix(r6: torch.Tensor) -> torch.Tensor:
    """[..., 6] -> [..., 3, 3] (columns a, b, a x b) by Gram-Schmidt."""
    a = r6[..., 0:3]
    b = r6[..., 3:6]
    a = a / torch.sqrt((a * a).sum(-1, keepdim=True) + 1e-8)
    b = b - a * (a * b).sum(-1, keepdim=True)
    b = b / torch.sqrt((b * b).sum(-1, keepdim=True) + 1e-8)
    c = torch.cross(a, b, dim=-1)
    return torch.stack([a, b, c], dim=-1)


def matrix_to_rot6d(m: torch.Tensor) -> torch.Tensor:
    return torch.cat([m[..., :, 0], m[..., :, 1]], dim=-1)


def rot_y(angle: torch.Tensor) -> torch.Tensor:
    """[...] -> [..., 3, 3]: rotation about +Y (heading h maps +Z to (sin h, 0, cos h))."""
    c, s = torch.cos(angle), torch.sin(angle)
    z, o = torch.zeros_like(angle), torch.ones_like(angle)
    return torch.stack([torch.stack([c, z, s], -1), torch.stack([z, o, z], -1), torch.stack([-s, z, c], -1)], -2)


def heading_of_6d(r6: torch.Tensor) -> torch.Tensor:
    """Heading atan2(x, z) of the root's +Z axis (third column) from its 6D rotation."""
    m = rot6d_to_matrix(r6)
    return torch.atan2(m[..., 0, 2], m[..., 2, 2])


def facing_of_6d(r6: torch.Tensor) -> torch.Tensor:
    """Yaw atan2(x, z) the body faces, from the root's left-right (+X) axis (first column): `Pose::facing`."""
    x = r6[..., 0:3]
    return torch.atan2(-x[..., 2], x[..., 0])


def rotate_6d_about_y(r6: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
    """Left-multiplies the rotation by R_y(angle): turns a root rotation by `angle` about world Y."""
    ry = rot_y(angle)
    a = (ry @ r6[..., 0:3].unsqueeze(-1)).squeeze(-1)
    b = (ry @ r6[..., 3:6].unsqueeze(-1)).squeeze(-1)
    return torch.cat([a, b], dim=-1)


def rotate_vec_about_y(v: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
    return (rot_y(angle) @ v.unsqueeze(-1)).squeeze(-1)


def wrap_angle(a):
    """To (-pi, pi]; works for numpy and torch."""
    if isinstance(a, torch.Tensor):
        return torch.remainder(a + math.pi, 2 * math.pi) - math.pi
    return np.remainder(a + np.pi, 2 * np.pi) - np.pi


class ForwardKinematics(torch.nn.Module):
    """World positions of the 25 network joints from their 6D rotations and the root position."""

    def __init__(self, skel: Skeleton):
        super().__init__()
        self.parents = skel.net_parents
        offs = skel.offsets[skel.net_joints].copy()
        # Net joints whose parent chain passes through non-net joints: none in this rig (checked).
        for j in skel.net_joints:
            p = skel.parents[j]
            assert p < 0 or p in skel.net_joints, f"joint {skel.names[j]} hangs off a non-network joint"
        self.register_buffer("offsets", torch.from_numpy(offs))

    def forward(self, rot6d: torch.Tensor, root: torch.Tensor) -> torch.Tensor:
        """rot6d [..., 25, 6], root [..., 3] -> positions [..., 25, 3]."""
        local = rot6d_to_matrix(rot6d)
        world_r: list[torch.Tensor] = []
        world_t: list[torch.Tensor] = []
        for k, p in enumerate(self.parents):
            if p < 0:
                world_r.append(local[..., k, :, :])
                world_t.append(root)
            else:
                world_t.append(world_t[p] + (world_r[p] @ self.offsets[k].unsqueeze(-1)).squeeze(-1))
                world_r.append(world_r[p] @ local[..., k, :, :])
        return torch.stack(world_t, dim=-2)
