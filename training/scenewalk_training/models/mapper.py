"""Neural Mapper (supplement 1.2): a CVAE over the moving direction in a local context. The context is
the 10^4-d BPS feature of the 2 m cube (the engine's bps kernel), encoded by two more FC layers to 256-d;
the direction enters the encoder as (sin, cos). The decoder predicts a distribution over K = 16
direction bins; the reconstruction term is the squared residual between the target direction01 in
[0, 1] and the expectation of that distribution (circular mean mapped to [0, 1], residual wrapped to
[-0.5, 0.5]). An auxiliary cross-entropy to a von Mises-smoothed target bin (weight `ce`) keeps the
per-bin distribution meaningful for A*; set ce = 0 for the supplement's loss alone."""

from __future__ import annotations

import math

import torch
from torch import nn

from ..contract import BPS_COUNT
from ..data import MAPPER_BINS, direction_bins, soft_direction_target
from .common import HIDDEN, LATENT, GaussianHead, kl_divergence, mlp2, reparameterise

BPS_DIM = BPS_COUNT


class Mapper(nn.Module):
    def __init__(self, bps_dim: int = BPS_DIM, bins: int = MAPPER_BINS, hidden: int = HIDDEN, latent: int = LATENT, dropout: float = 0.2):
        super().__init__()
        self.bins, self.latent = bins, latent
        self.bps = nn.Sequential(nn.Dropout(dropout), nn.Linear(bps_dim, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU())
        self.dir_in = nn.Sequential(nn.Linear(2, hidden), nn.ReLU())
        self.enc_in = nn.Sequential(nn.Linear(2 * hidden, hidden), nn.ReLU())
        self.enc = mlp2(hidden, dropout)
        self.head = GaussianHead(hidden, latent)
        self.dec_in = nn.Sequential(nn.Linear(latent + hidden, hidden), nn.ReLU())
        self.dec = mlp2(hidden, dropout)
        self.out = nn.Linear(hidden, bins)
        angles = 2 * math.pi * torch.as_tensor(direction_bins(bins), dtype=torch.float32) - math.pi
        self.register_buffer("bin_sin", torch.sin(angles))
        self.register_buffer("bin_cos", torch.cos(angles))

    def decode(self, z: torch.Tensor, ctx: torch.Tensor) -> torch.Tensor:
        """Logits over the bins."""
        return self.out(self.dec(self.dec_in(torch.cat([z, ctx], -1))))

    def expectation01(self, probs: torch.Tensor) -> torch.Tensor:
        s = probs @ self.bin_sin
        c = probs @ self.bin_cos
        return (torch.atan2(s, c) + math.pi) / (2 * math.pi)

    def loss(self, bps, d01, beta: float, ce: float = 0.1, sample: bool = True) -> dict:
        ctx = self.bps(bps)
        ang = 2 * math.pi * d01 - math.pi
        mu, logvar = self.head(self.enc(self.enc_in(torch.cat([ctx, self.dir_in(torch.stack([torch.sin(ang), torch.cos(ang)], -1))], -1))))
        z = reparameterise(mu, logvar) if sample else mu
        logits = self.decode(z, ctx)
        probs = torch.softmax(logits, -1)
        resid = torch.remainder(self.expectation01(probs) - d01 + 0.5, 1.0) - 0.5
        rec = resid.pow(2).mean()
        xent = -(soft_direction_target(d01, self.bins) * torch.log_softmax(logits, -1)).sum(-1).mean()
        kl = kl_divergence(mu, logvar)
        return {"loss": rec + ce * xent + beta * kl, "rec": rec, "kl": kl, "ce": xent, "abs_deg": resid.abs().mean() * 360.0}


class MapperContextExport(nn.Module):
    """ONNX: bps [B, 10000] -> context [B, 256], a cell's scene encoding: it depends on the scene alone, so
    the app computes it once per scene (before Go) and samples every map from it with the decoder."""

    def __init__(self, m: Mapper):
        super().__init__()
        self.m = m

    def forward(self, bps):
        return self.m.bps(bps)


class MapperDecoderExport(nn.Module):
    """ONNX: z [B, 32], context [B, 256] (MapperContextExport) -> probs [B, 16] over the direction bins."""

    def __init__(self, m: Mapper):
        super().__init__()
        self.m = m

    def forward(self, z, context):
        return torch.softmax(self.m.decode(z, context), -1)
