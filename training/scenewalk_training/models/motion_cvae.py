"""Path Refiner + Motion Synthesizer: one transformer CVAE trained end to end, ACTOR-style (Petrovich et
al. 2021; supplement 1.1 / 1.2).

- Every input goes through two FC layers to 256-d: frames (153-d canonical frame feature), the start
  and end anchors (153-d each), the path (x, z, sin o, cos o per frame).
- Encoder: 8 transformer layers over [mu token, sigma token, start, end, frame_1..frame_60]; frame tokens
  carry the positional encoding = sinusoidal time code + the path's embedded translation AND
  orientation. mu and log sigma^2 (32-d) are read at the two distribution tokens.
- Decoder: 8 transformer decoder layers; queries = the same positional encoding (time + path) per
  frame, memory = [z, start, end] tokens. Output per frame: the 153-d feature, as a residual over the
  linear blend from the start to the end anchor (the blend is the straight planned path for the root).
  The root's trajectory and heading out of it are the refined path, the rest is the motion.
- Post-norm layers as in Vaswani et al. / ACTOR would be the default; we use pre-norm (LayerNorm before
  each sub-layer) because it trains without warm-up tricks at 8 + 8 layers. ReLU feed-forward (1024),
  4 heads, dropout 0.1. Attention is written out (MatMul / Softmax / Reshape / Transpose) so the ONNX
  graph has fixed shapes and standard ops only.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from ..data import MOTION_FRAME_DIM, WINDOW
from .common import HIDDEN, LATENT, GaussianHead, reparameterise, sinusoidal

FRAMES = WINDOW - 1  # M = 60
PATH_DIM = 4


def fc2(i: int, d: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(i, d), nn.ReLU(), nn.Linear(d, d))


class Attention(nn.Module):
    def __init__(self, d: int, heads: int, dropout: float):
        super().__init__()
        self.h, self.dh = heads, d // heads
        self.q, self.k, self.v, self.o = (nn.Linear(d, d) for _ in range(4))
        self.drop = nn.Dropout(dropout)

    def forward(self, x: torch.Tensor, mem: torch.Tensor) -> torch.Tensor:
        B, T, D = x.shape
        S = mem.shape[1]
        q = self.q(x).reshape(B, T, self.h, self.dh).transpose(1, 2)
        k = self.k(mem).reshape(B, S, self.h, self.dh).transpose(1, 2)
        v = self.v(mem).reshape(B, S, self.h, self.dh).transpose(1, 2)
        a = torch.softmax((q @ k.transpose(2, 3)) * (1.0 / math.sqrt(self.dh)), dim=-1)
        y = (self.drop(a) @ v).transpose(1, 2).reshape(B, T, D)
        return self.o(y)


class FeedForward(nn.Module):
    def __init__(self, d: int, ff: int, dropout: float):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(d, ff), nn.ReLU(), nn.Dropout(dropout), nn.Linear(ff, d))

    def forward(self, x):
        return self.net(x)


class EncoderLayer(nn.Module):
    def __init__(self, d, heads, ff, dropout):
        super().__init__()
        self.n1, self.n2 = nn.LayerNorm(d), nn.LayerNorm(d)
        self.att, self.ff = Attention(d, heads, dropout), FeedForward(d, ff, dropout)
        self.drop = nn.Dropout(dropout)

    def forward(self, x):
        h = self.n1(x)
        x = x + self.drop(self.att(h, h))
        return x + self.drop(self.ff(self.n2(x)))


class DecoderLayer(nn.Module):
    def __init__(self, d, heads, ff, dropout):
        super().__init__()
        self.n1, self.n2, self.n3 = nn.LayerNorm(d), nn.LayerNorm(d), nn.LayerNorm(d)
        self.self_att, self.cross = Attention(d, heads, dropout), Attention(d, heads, dropout)
        self.ff = FeedForward(d, ff, dropout)
        self.drop = nn.Dropout(dropout)

    def forward(self, x, mem):
        h = self.n1(x)
        x = x + self.drop(self.self_att(h, h))
        x = x + self.drop(self.cross(self.n2(x), mem))
        return x + self.drop(self.ff(self.n3(x)))


class MotionCVAE(nn.Module):
    def __init__(self, d: int = HIDDEN, layers: int = 8, heads: int = 4, ff: int = 1024, latent: int = LATENT, dropout: float = 0.1,
                 frame_dim: int = MOTION_FRAME_DIM, frames: int = FRAMES):
        super().__init__()
        self.d, self.latent, self.frames, self.frame_dim = d, latent, frames, frame_dim
        self.config = dict(d=d, layers=layers, heads=heads, ff=ff, latent=latent, dropout=dropout, frame_dim=frame_dim, frames=frames)
        self.frame_in = fc2(frame_dim, d)
        self.start_in = fc2(frame_dim, d)
        self.end_in = fc2(frame_dim, d)
        self.path_in = fc2(PATH_DIM, d)
        self.z_in = nn.Linear(latent, d)
        self.dist_tokens = nn.Parameter(torch.randn(2, d) * 0.02)
        self.role = nn.Parameter(torch.randn(3, d) * 0.02)  # start, end, z token types
        self.register_buffer("pe", sinusoidal(frames + 1, d)[1:])  # time code of frames 1..60
        self.encoder = nn.ModuleList(EncoderLayer(d, heads, ff, dropout) for _ in range(layers))
        self.enc_norm = nn.LayerNorm(d)
        self.head = GaussianHead(d, latent)
        self.decoder = nn.ModuleList(DecoderLayer(d, heads, ff, dropout) for _ in range(layers))
        self.dec_norm = nn.LayerNorm(d)
        self.out = nn.Linear(d, frame_dim)
        nn.init.zeros_(self.out.weight)
        nn.init.zeros_(self.out.bias)
        self.register_buffer("mean", torch.zeros(frame_dim))
        self.register_buffer("std", torch.ones(frame_dim))
        self.register_buffer("blend", torch.linspace(0, 1, frames + 1)[1:].reshape(1, frames, 1))

    def norm(self, x):
        return (x - self.mean) / self.std

    def positional(self, path: torch.Tensor) -> torch.Tensor:
        """Time code + embedded path translation and orientation: [B, 60, d]."""
        return self.pe.unsqueeze(0) + self.path_in(path)

    def anchors(self, start_n, end_n):
        return self.start_in(start_n) + self.role[0], self.end_in(end_n) + self.role[1]

    def encode(self, frames_n, start_n, end_n, path):
        B = frames_n.shape[0]
        s, e = self.anchors(start_n, end_n)
        x = self.frame_in(frames_n) + self.positional(path)
        tokens = torch.cat([self.dist_tokens.unsqueeze(0).expand(B, 2, self.d), s.unsqueeze(1), e.unsqueeze(1), x], 1)
        for layer in self.encoder:
            tokens = layer(tokens)
        tokens = self.enc_norm(tokens)
        mu, _ = self.head(tokens[:, 0])
        _, logvar = self.head(tokens[:, 1])
        return mu, logvar

    def decode(self, z, start_n, end_n, path):
        """Normalised frames 1..60 [B, 60, 153]."""
        s, e = self.anchors(start_n, end_n)
        mem = torch.stack([s, e, self.z_in(z) + self.role[2]], 1)
        x = self.positional(path)
        for layer in self.decoder:
            x = layer(x, mem)
        base = start_n.unsqueeze(1) + (end_n - start_n).unsqueeze(1) * self.blend
        return base + self.out(self.dec_norm(x))

    def forward(self, frames, path, sample: bool = True):
        """frames [B, 61, 153] raw canonical features -> dict(pred_n, target_n, mu, logvar, pred raw)."""
        fn = self.norm(frames)
        start_n, end_n, target_n = fn[:, 0], fn[:, -1], fn[:, 1:]
        mu, logvar = self.encode(target_n, start_n, end_n, path)
        z = reparameterise(mu, logvar) if sample else mu
        pred_n = self.decode(z, start_n, end_n, path)
        return {"pred_n": pred_n, "target_n": target_n, "mu": mu, "logvar": logvar, "pred": pred_n * self.std + self.mean}


class MotionDecoderExport(nn.Module):
    """ONNX: z [1, 32], start [1, 153], end [1, 153] (canonical frame features of the anchors), path
    [1, 60, 4] -> frames [1, 60, 153] (raw canonical features of frames 1..60)."""

    def __init__(self, m: MotionCVAE):
        super().__init__()
        self.m = m

    def forward(self, z, start, end, path):
        return self.m.decode(z, self.m.norm(start), self.m.norm(end), path) * self.m.std + self.m.mean
