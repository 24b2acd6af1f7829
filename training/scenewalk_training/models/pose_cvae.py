"""Action-conditioned pose generator (supplement 1.1 / 1.2): a CVAE over the 151-d heading-free pose
feature, conditioned on the action one-hot. Encoder: FC (pose + action -> 256) and the two-layer MLP,
then mu and log sigma^2 of a 32-d Gaussian; decoder: FC (z + action -> 256), the two-layer MLP, FC to
the pose. Loss: reconstruction (MSE on the normalised feature) + beta * KL."""

from __future__ import annotations

import torch
from torch import nn

from ..data import POSE_DIM
from .common import HIDDEN, LATENT, GaussianHead, kl_divergence, mlp2, reparameterise


class PoseCVAE(nn.Module):
    def __init__(self, n_actions: int = 12, x_dim: int = POSE_DIM, hidden: int = HIDDEN, latent: int = LATENT):
        super().__init__()
        self.n_actions, self.x_dim, self.latent = n_actions, x_dim, latent
        self.enc_in = nn.Sequential(nn.Linear(x_dim + n_actions, hidden), nn.ReLU())
        self.enc = mlp2(hidden)
        self.head = GaussianHead(hidden, latent)
        self.dec_in = nn.Sequential(nn.Linear(latent + n_actions, hidden), nn.ReLU())
        self.dec = mlp2(hidden)
        self.out = nn.Linear(hidden, x_dim)
        self.register_buffer("mean", torch.zeros(x_dim))
        self.register_buffer("std", torch.ones(x_dim))

    def onehot(self, action: torch.Tensor) -> torch.Tensor:
        return nn.functional.one_hot(action, self.n_actions).float()

    def encode(self, xn: torch.Tensor, a1h: torch.Tensor):
        return self.head(self.enc(self.enc_in(torch.cat([xn, a1h], -1))))

    def decode(self, z: torch.Tensor, a1h: torch.Tensor) -> torch.Tensor:
        """Normalised pose feature."""
        return self.out(self.dec(self.dec_in(torch.cat([z, a1h], -1))))

    def loss(self, x: torch.Tensor, action: torch.Tensor, beta: float, sample: bool = True) -> dict:
        xn = (x - self.mean) / self.std
        a = self.onehot(action)
        mu, logvar = self.encode(xn, a)
        z = reparameterise(mu, logvar) if sample else mu
        rec = (self.decode(z, a) - xn).pow(2).mean()
        kl = kl_divergence(mu, logvar)
        return {"loss": rec + beta * kl, "rec": rec, "kl": kl}


class PoseDecoderExport(nn.Module):
    """ONNX: z [B, 32], action one-hot [B, 12] -> rot6d [B, 25, 6], root_height [B, 1] (metres above the floor)."""

    def __init__(self, m: PoseCVAE):
        super().__init__()
        self.m = m

    def forward(self, z: torch.Tensor, action: torch.Tensor):
        x = self.m.decode(z, action) * self.m.std + self.m.mean
        return x[:, :150].reshape(-1, 25, 6), x[:, 150:151]
