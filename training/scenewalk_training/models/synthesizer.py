"""Motion Synthesizer (supplement 1.2) as a residual CVAE over the motion-matching base: the 60 frames
the walker played along a path in, the upper body a person moves over them out. The legs, the root and
so the steps stay the matched clip's (a residual there would slide the feet the clip keeps planted);
the latent carries what the base cannot know of this walker: how far the arms swing, how the torso and
head carry themselves.

Pairs (`dataset/pairs`, `scenewalk dataset build`): each real walking window's root path walked again
on the database with its own clip left out, in a style drawn per window as the app draws one per take.

The residual of each upper-body 6D value is written in the Path Refiner's sine basis, sum_k c_k
sin(k pi t / 60), k = 1..K: smooth and zero at frames 0 and 60, so consecutive 60-frame chunks of a
walk meet where the base does. Condition: the base's canonical frame features (start root at the
origin, start heading 0) at frames 1..60, normalised, through FCs over patches of frames (60 -> 15
-> 5 steps: a strided 1D convolution) and an FC; encoder: the same stack over the base and the normalised real residual, then
the two-layer MLP and mu / log sigma^2 (32); decoder: FC (z + condition), the two-layer MLP, FC -> 84 K
coefficients (zero-initialised: an untrained model returns the base). The normalised inputs and the
normalised residual are bounded to +-4 (a base feature the walks never vary, the hands', has a std
floor of 0.05 instead of amplifying a derived clip's hands a thousandfold)."""

from __future__ import annotations

import torch
from torch import nn

from ..contract import MOTION_FRAME_DIM, PIECE_FRAMES
from .common import HIDDEN, LATENT, FittedPrior, GaussianHead, free_bits_kl, kl_divergence, mlp2, reparameterise
from .path_refiner import sine_basis

# Network joints 11..24: LowerBack, Spine, Spine1, Neck, Neck1, Head, both shoulders, arms, forearms, hands.
UPPER_JOINTS = tuple(range(11, 25))
UPPER_DIMS = tuple(j * 6 + k for j in UPPER_JOINTS for k in range(6))
UPPER = len(UPPER_DIMS)


def bounded(x: torch.Tensor, limit: float = 4.0) -> torch.Tensor:
    """x clamped to [-limit, limit], written with Relu (an op every runtime here runs): a base unlike
    any in training (a start from a stand, a derived clip's hands) must not drive the residual wild."""
    return torch.relu(x + limit) - torch.relu(x - limit) - limit


class TemporalEncoder(nn.Module):
    """[B, 60, channels] -> [B, hidden]: FCs over non-overlapping patches of 4 frames (60 -> 15 steps),
    then of 3 steps (15 -> 5), then over the 5 (a strided 1D convolution written as Reshape and
    MatMul, ops every runtime here runs)."""

    def __init__(self, channels: int, hidden: int, frames: int = PIECE_FRAMES):
        super().__init__()
        assert frames % 12 == 0, "patches of 4 then 3 frames"
        self.hidden = hidden
        self.p1 = nn.Sequential(nn.Linear(4 * channels, hidden), nn.ReLU())
        self.p2 = nn.Sequential(nn.Linear(3 * hidden, hidden), nn.ReLU())
        self.fc = nn.Sequential(nn.Linear(frames // 12 * hidden, hidden), nn.ReLU())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        B, T, C = x.shape
        h = self.p1(x.reshape(B, T // 4, 4 * C))
        h = self.p2(h.reshape(B, T // 12, 3 * self.hidden))
        return self.fc(h.reshape(B, -1))


class MotionSynthesizer(nn.Module):
    def __init__(self, basis: int = 8, hidden: int = HIDDEN, latent: int = LATENT, frames: int = PIECE_FRAMES,
                 frame_dim: int = MOTION_FRAME_DIM):
        super().__init__()
        self.frames, self.latent, self.k = frames, latent, basis
        self.config = {"basis": basis, "hidden": hidden, "latent": latent, "frames": frames}
        self.cond = TemporalEncoder(frame_dim, hidden, frames)
        self.enc_seq = TemporalEncoder(frame_dim + UPPER, hidden, frames)
        self.enc = nn.Sequential(nn.Linear(2 * hidden, hidden), nn.ReLU(), mlp2(hidden))
        self.head = GaussianHead(hidden, latent)
        self.prior = FittedPrior(latent)
        self.dec_in = nn.Sequential(nn.Linear(latent + hidden, hidden), nn.ReLU())
        self.dec = mlp2(hidden)
        self.out = nn.Linear(hidden, UPPER * basis)
        nn.init.zeros_(self.out.weight)
        nn.init.zeros_(self.out.bias)
        self.register_buffer("basis", sine_basis(basis, frames))
        self.register_buffer("upper", torch.tensor(UPPER_DIMS, dtype=torch.long))
        # Normalisation of the base features and of the residual (set from the training split).
        self.register_buffer("mean", torch.zeros(frame_dim))
        self.register_buffer("std", torch.ones(frame_dim))
        self.register_buffer("res_std", torch.ones(UPPER))

    def set_stats(self, stats: dict):
        self.mean.copy_(torch.as_tensor(stats["mean"]))
        self.std.copy_(torch.as_tensor(stats["std"]))
        self.res_std.copy_(torch.as_tensor(stats["res_std"]))

    def condition(self, base: torch.Tensor) -> torch.Tensor:
        """base [B, 60, 153] raw canonical features of frames 1..60 -> [B, hidden]."""
        return self.cond(bounded((base - self.mean) / self.std))

    def decode_n(self, z: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        """Normalised residual [B, 60, 84]."""
        coef = self.out(self.dec(self.dec_in(torch.cat([z, c], -1)))).reshape(-1, UPPER, self.k)
        return bounded((coef @ self.basis).transpose(1, 2))

    def decode(self, z: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        """Residual [B, 60, 84] in 6D units."""
        return self.decode_n(z, c) * self.res_std

    def target_n(self, base: torch.Tensor, real: torch.Tensor) -> torch.Tensor:
        return (real[..., self.upper] - base[..., self.upper]) / self.res_std

    def forward(self, base: torch.Tensor, real: torch.Tensor, sample: bool = True) -> dict:
        """base, real [B, 60, 153]: frames 1..60 of the matched base and of the real window."""
        c = self.condition(base)
        res = self.target_n(base, real)
        h = self.enc_seq(torch.cat([bounded((base - self.mean) / self.std), res], -1))
        mu, logvar = self.head(self.enc(torch.cat([h, c], -1)))
        z = reparameterise(mu, logvar) if sample else mu
        return {"pred_n": self.decode_n(z, c), "target_n": res, "mu": mu, "logvar": logvar}

    def loss(self, base, real, beta: float, free_bits: float = 0.0, sample: bool = True) -> dict:
        o = self(base, real, sample)
        err = o["pred_n"] - o["target_n"]
        rec = err.pow(2).mean()
        kl = kl_divergence(o["mu"], o["logvar"])
        kl_term = free_bits_kl(o["mu"], o["logvar"], free_bits)
        return {"loss": rec + beta * kl_term, "rec": rec, "kl": kl, "base_rec": o["target_n"].pow(2).mean().detach()}


class MotionSynthesizerExport(nn.Module):
    """ONNX: z [B, 32] (N(0, I), mapped through the fitted prior in the graph), base [B, 60, 153] (canonical frame features of the matched frames 1..60) ->
    residual [B, 60, 84] (6D units, added to the upper-body joints' rotations of the base)."""

    def __init__(self, m: MotionSynthesizer):
        super().__init__()
        self.m = m

    def forward(self, z: torch.Tensor, base: torch.Tensor):
        return self.m.decode(self.m.prior(z), self.m.condition(base))
