"""Path Refiner (supplement 1.2) as a residual CVAE over the planned path, for the motion-matching base:
the planned path of a 60-frame piece in, the root trajectory a person walks along it out. Motion
matching then walks the refined path on real clips, so the body motion stays real and the diversity
comes from the paths.

The refined trajectory is the planned one plus a residual in a sine basis, r(t) = sum_k c_k sin(k pi t / 60)
for k = 1..K per floor axis: smooth, and zero at both ends, so consecutive pieces meet where the
planned path does (the anchors stay where they were placed). Condition: the planned path (x, z, sin o,
cos o) at frames 1..60 in the piece's canonical frame (start root at the origin, start heading 0).
Encoder: FC (residual 120 + condition 256 -> 256), the two-layer MLP, mu / log sigma^2 (32); decoder:
FC (z + condition -> 256), the two-layer MLP, FC -> 2 K coefficients (zero-initialised: an untrained
model returns the planned path). Loss: residual error (m, normalised by RESIDUAL_SCALE) + beta * KL."""

from __future__ import annotations

import math

import torch
from torch import nn

from ..contract import PIECE_FRAMES
from .common import HIDDEN, LATENT, FittedPrior, GaussianHead, free_bits_kl, kl_divergence, mlp2, reparameterise

# Metres one unit of the normalised residual stands for.
RESIDUAL_SCALE = 0.1


def sine_basis(k: int, frames: int = PIECE_FRAMES) -> torch.Tensor:
    """[k, frames]: sin(j pi t / frames) for j = 1..k at t = 1..frames (zero at t = 0 and t = frames)."""
    t = torch.arange(1, frames + 1, dtype=torch.float32) / frames
    j = torch.arange(1, k + 1, dtype=torch.float32)[:, None]
    return torch.sin(math.pi * j * t[None, :])


class PathRefiner(nn.Module):
    def __init__(self, basis: int = 8, hidden: int = HIDDEN, latent: int = LATENT, frames: int = PIECE_FRAMES):
        super().__init__()
        self.frames, self.latent, self.k = frames, latent, basis
        self.config = {"basis": basis, "hidden": hidden, "latent": latent, "frames": frames}
        self.cond = nn.Sequential(nn.Linear(frames * 4, hidden), nn.ReLU(), mlp2(hidden))
        self.enc_in = nn.Sequential(nn.Linear(frames * 2 + hidden, hidden), nn.ReLU())
        self.enc = mlp2(hidden)
        self.head = GaussianHead(hidden, latent)
        self.prior = FittedPrior(latent)
        self.dec_in = nn.Sequential(nn.Linear(latent + hidden, hidden), nn.ReLU())
        self.dec = mlp2(hidden)
        self.out = nn.Linear(hidden, 2 * basis)
        nn.init.zeros_(self.out.weight)
        nn.init.zeros_(self.out.bias)
        self.register_buffer("basis", sine_basis(basis, frames))

    def condition(self, path: torch.Tensor) -> torch.Tensor:
        """path [B, 60, 4] (x, z in metres: halved to about unit range) -> [B, hidden]."""
        scale = torch.tensor([0.5, 0.5, 1.0, 1.0], dtype=path.dtype)
        return self.cond((path * scale).reshape(path.shape[0], -1))

    def decode(self, z: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        """Residual [B, 60, 2] in metres."""
        coef = self.out(self.dec(self.dec_in(torch.cat([z, c], -1)))).reshape(-1, 2, self.k)
        return (coef @ self.basis).transpose(1, 2) * RESIDUAL_SCALE

    def forward(self, path: torch.Tensor, target: torch.Tensor, sample: bool = True) -> dict:
        """path [B, 60, 4] planned, target [B, 60, 2] real root (x, z)."""
        c = self.condition(path)
        res = (target - path[..., :2]) / RESIDUAL_SCALE
        mu, logvar = self.head(self.enc(self.enc_in(torch.cat([res.reshape(res.shape[0], -1), c], -1))))
        z = reparameterise(mu, logvar) if sample else mu
        pred = self.decode(z, c) / RESIDUAL_SCALE
        return {"pred_n": pred, "target_n": res, "mu": mu, "logvar": logvar}

    def loss(self, path: torch.Tensor, target: torch.Tensor, beta: float, free_bits: float = 0.0, sample: bool = True) -> dict:
        o = self(path, target, sample)
        err = o["pred_n"] - o["target_n"]
        rec = err.pow(2).mean()
        kl = kl_divergence(o["mu"], o["logvar"])
        kl_term = free_bits_kl(o["mu"], o["logvar"], free_bits)
        rms_m = err.pow(2).sum(-1).mean().sqrt() * RESIDUAL_SCALE
        return {"loss": rec + beta * kl_term, "rec": rec, "kl": kl, "rms_m": rms_m.detach()}


class PathRefinerExport(nn.Module):
    """ONNX: z [B, 32] (N(0, I), mapped through the fitted prior in the graph), path [B, 60, 4] -> refined
    [B, 60, 2] (root x, z at frames 1..60, canonical frame)."""

    def __init__(self, m: PathRefiner):
        super().__init__()
        self.m = m

    def forward(self, z: torch.Tensor, path: torch.Tensor):
        return path[..., :2] + self.m.decode(self.m.prior(z), self.m.condition(path))
