"""Place Refiner (supplement 1.2): a CVAE over the offset (dx, dz, dheading) from a discrete candidate
(0.2 m cell centre, one of 8 headings) to the true placement, conditioned on the placed pose and the
scene context around the candidate encoded by a PointNet (Qi et al. 2017: shared per-point MLP 3-64-128-256,
max pool, FC). Encoder and decoder are the same two-layer MLPs over 256-d features as the pose CVAE.
Offsets are scaled inside the model by 0.2 m (translation) and pi/4 (heading)."""

from __future__ import annotations

import math

import torch
from torch import nn

from ..data import POSE_DIM
from .common import HIDDEN, LATENT, GaussianHead, kl_divergence, mlp2, reparameterise

OFFSET_SCALE = (0.2, 0.2, math.pi / 4)


class PointNet(nn.Module):
    def __init__(self, out: int = HIDDEN):
        super().__init__()
        self.point = nn.Sequential(nn.Linear(3, 64), nn.ReLU(), nn.Linear(64, 128), nn.ReLU(), nn.Linear(128, out), nn.ReLU())
        self.fc = nn.Sequential(nn.Linear(out, out), nn.ReLU())

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        """points [B, N, 3] (metres, candidate frame) -> [B, 256]."""
        return self.fc(self.point(points).amax(dim=1))


class PlaceRefiner(nn.Module):
    def __init__(self, pose_dim: int = POSE_DIM, hidden: int = HIDDEN, latent: int = LATENT):
        super().__init__()
        self.latent = latent
        self.pointnet = PointNet(hidden)
        self.pose_in = nn.Sequential(nn.Linear(pose_dim, hidden), nn.ReLU())
        self.enc_in = nn.Sequential(nn.Linear(3 + 2 * hidden, hidden), nn.ReLU())
        self.enc = mlp2(hidden)
        self.head = GaussianHead(hidden, latent)
        self.dec_in = nn.Sequential(nn.Linear(latent + 2 * hidden, hidden), nn.ReLU())
        self.dec = mlp2(hidden)
        self.out = nn.Linear(hidden, 3)
        self.register_buffer("mean", torch.zeros(pose_dim))
        self.register_buffer("std", torch.ones(pose_dim))
        self.register_buffer("scale", torch.tensor(OFFSET_SCALE, dtype=torch.float32))

    def condition(self, pose: torch.Tensor, points: torch.Tensor) -> torch.Tensor:
        return torch.cat([self.pose_in((pose - self.mean) / self.std), self.pointnet(points)], -1)

    def decode(self, z: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        """Scaled offsets."""
        return self.out(self.dec(self.dec_in(torch.cat([z, cond], -1))))

    def loss(self, pose, points, target, beta: float, sample: bool = True, mean_weight: float = 0.0) -> dict:
        """The CVAE's loss, plus `mean_weight` x the error of the decode at z = 0 (what the app places
        with). Without it the 32-d latent learns the 3 offsets from the encoder's view of the target
        and the decoder never reads the scene: z = 0 decodes to no offset."""
        cond = self.condition(pose, points)
        t = target / self.scale
        mu, logvar = self.head(self.enc(self.enc_in(torch.cat([t, cond], -1))))
        z = reparameterise(mu, logvar) if sample else mu
        rec = (self.decode(z, cond) - t).pow(2).mean()
        kl = kl_divergence(mu, logvar)
        mean = (self.decode(torch.zeros_like(z), cond) - t).pow(2).mean()
        return {"loss": rec + beta * kl + mean_weight * mean, "rec": rec, "kl": kl, "mean_rec": mean}


class PlaceRefinerExport(nn.Module):
    """ONNX: z [B, 32], rot6d [B, 25, 6], root_height [B, 1], points [B, N, 3] (N = 512 as trained) -> offsets [B, 3]
    (dx, dz in metres in the candidate's frame, dheading in radians). PointNet folded in."""

    def __init__(self, m: PlaceRefiner):
        super().__init__()
        self.m = m

    def forward(self, z, rot6d, root_height, points):
        pose = torch.cat([rot6d.reshape(rot6d.shape[0], 150), root_height], -1)
        return self.m.decode(z, self.m.condition(pose, points)) * self.m.scale
