"""Building blocks shared by the four networks."""

from __future__ import annotations

import math

import torch
from torch import nn

from ..contract import LATENT

HIDDEN = 256


def mlp2(dim: int = HIDDEN, dropout: float = 0.0) -> nn.Sequential:
    """The supplement's two-layer MLP over 256-d features."""
    layers: list[nn.Module] = [nn.Linear(dim, dim), nn.ReLU()]
    if dropout > 0:
        layers.append(nn.Dropout(dropout))
    layers += [nn.Linear(dim, dim), nn.ReLU()]
    return nn.Sequential(*layers)


class GaussianHead(nn.Module):
    """256-d feature -> mu, log sigma^2 of a 32-d Gaussian."""

    def __init__(self, dim: int = HIDDEN, latent: int = LATENT):
        super().__init__()
        self.mu = nn.Linear(dim, latent)
        self.logvar = nn.Linear(dim, latent)

    def forward(self, h: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.mu(h), self.logvar(h).clamp(-12.0, 8.0)


class FittedPrior(nn.Module):
    """The latent prior the decoder is sampled with: N(mean, L L^T) fitted to the training split's
    aggregate posterior (ex-post density estimation, Ghosh et al. 2020), applied to N(0, I) draws.

    Why: with per-dimension free bits, the residual CVAEs spread one 2-3 dimensional code over all 32
    dimensions (each keeps its free nats), so the aggregate posterior has a few eigenvalues of 2-7
    and N(0, I) samples reach a fraction of the diversity the decoder learned (the Motion
    Synthesizer's samples were 0.6 cm apart where the real upper body is 3 cm from them). Identity
    until `fit`."""

    def __init__(self, latent: int = LATENT):
        super().__init__()
        self.register_buffer("mean", torch.zeros(latent))
        self.register_buffer("chol", torch.eye(latent))

    def forward(self, eps: torch.Tensor) -> torch.Tensor:
        return self.mean + eps @ self.chol.T

    @torch.no_grad()
    def fit(self, mu: torch.Tensor, logvar: torch.Tensor):
        """Mean and covariance of the mixture of the posteriors N(mu_i, sigma_i^2)."""
        cov = torch.cov(mu.T.double()) + torch.diag(logvar.double().exp().mean(0))
        self.mean.copy_(mu.mean(0))
        self.chol.copy_(torch.linalg.cholesky(cov).float())


def reparameterise(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    return mu + torch.randn_like(mu) * torch.exp(0.5 * logvar)


def kl_divergence(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """KL(N(mu, sigma) || N(0, I)) summed over the latent dimensions, averaged over the batch."""
    return (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp())).sum(-1).mean()


def free_bits_kl(mu: torch.Tensor, logvar: torch.Tensor, free_bits: float) -> torch.Tensor:
    """The KL term with free bits (Kingma et al. 2016): no pressure below `free_bits` nats per latent
    dimension (batch mean), so the latent keeps carrying what the condition does not say."""
    per_dim = (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp())).mean(0)
    return torch.clamp(per_dim, min=free_bits).sum()


def sinusoidal(n: int, dim: int) -> torch.Tensor:
    """The Transformer's sinusoidal positional encoding, [n, dim]."""
    pos = torch.arange(n, dtype=torch.float32)[:, None]
    div = torch.exp(torch.arange(0, dim, 2, dtype=torch.float32) * (-math.log(10000.0) / dim))
    pe = torch.zeros(n, dim)
    pe[:, 0::2] = torch.sin(pos * div)
    pe[:, 1::2] = torch.cos(pos * div)
    return pe
