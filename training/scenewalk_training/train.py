"""Training: one command per network or all of them, per-epoch logging, checkpoints, resume.

    python -m scenewalk_training train {pose,place,mapper,motion,all} --data ../dataset --runs ../runs \
        --epochs N --seed S [--resume] [--max-minutes M] [--set key=value ...]

Each network writes runs/<net>/: config.json, log.csv (one row per epoch: train and val loss,
reconstruction, KL, seconds), last.pt (resume point: model, optimiser, epoch, stats, config) and best.pt
(lowest validation loss). Every random choice is seeded from (seed, epoch), so a resumed run continues
exactly as an uninterrupted one would.
"""

from __future__ import annotations

import csv
import json
import math
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch

from . import data as D
from .models import Mapper, MotionCVAE, MotionSynthesizer, PathRefiner, PlaceRefiner, PoseCVAE
from .models.common import kl_divergence
from .skeleton import FEET, ForwardKinematics, heading_of_6d

NETS = ("pose", "place", "mapper", "motion", "path", "synth")
RESUMABLE = {"threads", "epoch_size", "lr"}


@dataclass
class Config:
    net: str
    batch: int
    lr: float
    beta: float  # KL weight
    kl_warmup: int = 5  # epochs of linear KL annealing
    epoch_size: int = 0  # samples per epoch (0: the whole training split)
    weight_decay: float = 0.0
    grad_clip: float = 1.0
    threads: int = 2
    extra: dict = field(default_factory=dict)


DEFAULTS = {
    # beta 0.05 for the pose CVAE: prior samples are what inference uses. At 1e-3 the val reconstruction
    # was better (0.51 vs 0.64) but prior samples lay twice as far from the real poses of their action; at
    # 0.01 the latent had holes between its lie poses, and 10-50 % of the lie samples (3 seeds) sat up or hung
    # their legs (eval's `judged_right`); at 0.05 9 %, against 5 % of the real train lies.
    "pose": Config("pose", batch=256, lr=1e-3, beta=5e-2, epoch_size=32768),
    # beta 0.01 for the place refiner: at 1e-3 z carried the offset (KL ~11 nats) and the z = 0 decode was
    # off by 0.105 m on val (no offset: 0.153 m); at 0.01 by 0.04 m after 20 epochs.
    "place": Config("place", batch=64, lr=5e-4, beta=1e-2, extra={"points": 512, "mean_weight": 1.0}),
    # beta 0.02 for the mapper: at 1e-3 z carried the whole direction (KL ~10 nats) and prior samples were at
    # chance on val (true-bin NLL 3.05 vs uniform 2.77); at 0.02 the decoder uses the scene (NLL 2.70).
    "mapper": Config("mapper", batch=32, lr=3e-4, beta=2e-2, weight_decay=1e-2, extra={"ce": 0.1}),
    "motion": Config("motion", batch=16, lr=2e-4, beta=1e-3, kl_warmup=3, epoch_size=512, weight_decay=1e-4,
                     extra={"stride": 5, "val_windows": 64, "w_joint": 10.0, "w_path": 1.0, "w_vel": 100.0, "w_foot": 100.0,
                            "d": 256, "layers": 8, "heads": 4, "ff": 1024}),
    # The Path Refiner over the matching base: free bits keep the latent carrying the path's shape (the
    # straight planned line does not say how a person bows off it).
    "path": Config("path", batch=128, lr=1e-3, beta=1e-2, kl_warmup=5, weight_decay=1e-4,
                   extra={"stride": 3, "basis": 8, "hidden": 256, "free_bits": 0.05, "min_chord": 0.6, "val_samples": 10}),
    # The Motion Synthesizer over the matching base: the upper body's residual over the matched clip.
    # Drawn from N(0, I), samples were 0.6-0.9 cm apart whatever the free bits (0.1 / 0.3 / 0.5) and
    # beta (1e-2 / 1e-3): the code lived in 2 of the 32 dimensions. Through the fitted prior, beta 1e-3
    # gave samples 1.9 cm apart at epoch 6 (1.0 cm at 1e-2) and the nearest of 10 closer to the real
    # upper body (3.10 cm against 3.25).
    "synth": Config("synth", batch=128, lr=1e-3, beta=1e-3, kl_warmup=5, weight_decay=1e-4,
                    extra={"basis": 8, "hidden": 256, "free_bits": 0.3, "val_samples": 10}),
}


def git_commit() -> dict:
    """HEAD of the repository and whether training/ differs from it (the commit that trained a model)."""
    import subprocess

    root = Path(__file__).resolve().parents[2]
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "training"], cwd=root, capture_output=True, text=True, timeout=10).stdout.strip()
        return {"commit": head or None, "training_dirty": bool(dirty)}
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "training_dirty": None}


def rng_for(seed: int, *keys: int) -> np.random.Generator:
    return np.random.default_rng([seed, *keys])


def normalised(m: torch.nn.Module, stats: dict) -> torch.nn.Module:
    """`m` with the normalisation statistics it carries inside its graph (buffers `mean`, `std`) set."""
    st = D.Stats.from_dict(stats)
    m.mean.copy_(torch.from_numpy(st.mean))
    m.std.copy_(torch.from_numpy(st.std))
    return m


def action_weights(labels: np.ndarray, n: int) -> np.ndarray:
    """Sampling weights proportional to count^-0.5 per action (walk dominates the data)."""
    counts = np.bincount(labels, minlength=n).astype(np.float64)
    w = 1.0 / np.sqrt(np.maximum(counts[labels], 1.0))
    return w / w.sum()


# --- the four tasks ----------------------------------------------------------------------------


class PoseTask:
    def __init__(self, ds: D.Dataset, cfg: Config, stats: dict | None):
        self.cfg = cfg
        self.n_actions = len(ds.skeleton.actions)
        self.actions = ds.skeleton.actions
        self.skeleton = ds.skeleton
        self.x, self.y = ds.frames("train")
        vx, vy = ds.frames("val")
        self.vx, self.vy = torch.from_numpy(vx[::5]), torch.from_numpy(vy[::5])
        self.stats = stats or {"pose": D.Stats.of(self.x, floor=1e-2).to_dict()}
        self.w = action_weights(self.y, self.n_actions)

    def build(self):
        return normalised(PoseCVAE(self.n_actions), self.stats["pose"])

    def batches(self, rng):
        n = self.cfg.epoch_size or len(self.x)
        idx = rng.choice(len(self.x), size=n, p=self.w)
        for k in range(0, n, self.cfg.batch):
            b = idx[k : k + self.cfg.batch]
            yield torch.from_numpy(self.x[b]), torch.from_numpy(self.y[b])

    def step(self, m, batch, beta):
        return m.loss(*batch, beta)

    @torch.no_grad()
    def validate(self, m, beta):
        out = [m.loss(self.vx[k : k + 1024], self.vy[k : k + 1024], beta, sample=False) for k in range(0, len(self.vx), 1024)]
        return mean_metrics(out, [min(1024, len(self.vx) - k) for k in range(0, len(self.vx), 1024)])


class PlaceTask:
    def __init__(self, ds: D.Dataset, cfg: Config, stats: dict | None):
        self.cfg = cfg
        self.tr = ds.placements("train")
        self.va = ds.placements("val")
        # Contexts stored from the run-time disc around the true root tell the network where the root
        # is (a dataset built before they were stored 0.3 m wider): such a dataset is refused.
        reach = float(np.hypot(self.tr["points"][..., 0], self.tr["points"][..., 2]).max(initial=0.0))
        if reach < D.C.CONTEXT_RADIUS + 0.1:
            raise ValueError(f"the placements' contexts reach {reach:.2f} m, not past the {D.C.CONTEXT_RADIUS} m the candidates crop: "
                             "the dataset was built before they were stored wider; build it again (scenewalk dataset build)")
        if stats is None:
            # The pose feature normalisation of the pose CVAE (over all training frames) when its run
            # exists beside this one, else over the placed poses.
            stats = {"pose": D.Stats.of(self.tr["pose"], floor=1e-2).to_dict()}
        self.stats = stats
        self.n_points = int(cfg.extra.get("points", 512))
        self.mean_weight = float(cfg.extra.get("mean_weight", 0.0))
        vrng = rng_for(cfg.extra.get("seed", 0), 999_999)
        cand, target = D.draw_candidates(self.va["root"], vrng)
        pts = D.candidate_context(self.va["points"], self.va["root"], cand, self.n_points, vrng)
        self.v = (torch.from_numpy(self.va["pose"]), torch.from_numpy(pts), torch.from_numpy(target))

    def build(self):
        return normalised(PlaceRefiner(), self.stats["pose"])

    def batches(self, rng):
        n = len(self.tr["pose"])
        cand, target = D.draw_candidates(self.tr["root"], rng)
        order = rng.permutation(n)
        for k in range(0, n, self.cfg.batch):
            b = order[k : k + self.cfg.batch]
            pts = D.candidate_context(self.tr["points"][b], self.tr["root"][b], cand[b], self.n_points, rng)
            yield torch.from_numpy(self.tr["pose"][b]), torch.from_numpy(pts), torch.from_numpy(target[b])

    def step(self, m, batch, beta):
        return m.loss(*batch, beta, mean_weight=self.mean_weight)

    @torch.no_grad()
    def validate(self, m, beta):
        p, pts, t = self.v
        out, sizes = [], []
        for k in range(0, len(p), 128):
            out.append(m.loss(p[k : k + 128], pts[k : k + 128], t[k : k + 128], beta, sample=False, mean_weight=self.mean_weight))
            sizes.append(len(p[k : k + 128]))
        res = mean_metrics(out, sizes)
        # Offset error in metres / degrees when decoding the prior mean (z = 0): what inference sees.
        cond = m.condition(p, pts)
        pred = m.decode(torch.zeros(len(p), m.latent), cond) * m.scale
        res["prior_m"] = float((pred[:, :2] - t[:, :2]).norm(dim=-1).mean())
        res["prior_deg"] = float((pred[:, 2] - t[:, 2]).abs().mean() * 180 / math.pi)
        res["baseline_m"] = float(t[:, :2].norm(dim=-1).mean())
        return res


class MapperTask:
    def __init__(self, ds: D.Dataset, cfg: Config, stats: dict | None):
        self.cfg = cfg
        self.tr = ds.pieces("train")
        va = ds.pieces("val")
        self.v = (torch.from_numpy(va["bps"]), torch.from_numpy(va["direction01"]))
        self.stats = stats or {}

    def build(self):
        return Mapper()

    def batches(self, rng):
        n = len(self.tr["bps"])
        order = rng.permutation(n)
        for k in range(0, n, self.cfg.batch):
            b = order[k : k + self.cfg.batch]
            yield torch.from_numpy(self.tr["bps"][b]), torch.from_numpy(self.tr["direction01"][b])

    def step(self, m, batch, beta):
        return m.loss(*batch, beta, ce=self.cfg.extra.get("ce", 0.1))

    @torch.no_grad()
    def validate(self, m, beta):
        bps, d = self.v
        res = {k: float(v) for k, v in m.loss(bps, d, beta, ce=self.cfg.extra.get("ce", 0.1), sample=False).items()}
        # Direction error of the expectation decoded at the prior mean (z = 0).
        probs = torch.softmax(m.decode(torch.zeros(len(d), m.latent), m.bps(bps)), -1)
        res["prior_abs_deg"] = float((torch.remainder(m.expectation01(probs) - d + 0.5, 1.0) - 0.5).abs().mean() * 360)
        return res


class MotionTask:
    def __init__(self, ds: D.Dataset, cfg: Config, stats: dict | None):
        self.cfg = cfg
        self.ds = ds
        ex = cfg.extra
        self.starts = ds.window_starts("train", int(ex.get("stride", 5)))
        mid_labels = ds.arr("labels.npy")[self.starts + D.WINDOW // 2].astype(np.int64)
        self.w = action_weights(mid_labels, len(ds.skeleton.actions))
        vstarts = ds.window_starts("val", 30)
        vrng = rng_for(ex.get("seed", 0), 999_999)
        vstarts = np.sort(vrng.choice(vstarts, size=min(int(ex.get("val_windows", 64)), len(vstarts)), replace=False))
        self.v = ds.windows(vstarts)
        self.v["path"] = D.straight_path(self.v["frames"])
        if stats is None:
            srng = rng_for(ex.get("seed", 0), 555_555)
            sample = self.starts[srng.choice(len(self.starts), size=min(4000, len(self.starts)), replace=False)]
            frames = ds.windows(np.sort(sample))["frames"].numpy()
            stats = {"frame": D.Stats.of(frames, floor=1e-2).to_dict()}
        self.stats = stats
        self.fk = ForwardKinematics(ds.skeleton)

    def build(self):
        ex = self.cfg.extra
        m = MotionCVAE(d=int(ex.get("d", 256)), layers=int(ex.get("layers", 8)), heads=int(ex.get("heads", 4)), ff=int(ex.get("ff", 1024)))
        return normalised(m, self.stats["frame"])

    def batches(self, rng):
        n = self.cfg.epoch_size or len(self.starts)
        idx = rng.choice(len(self.starts), size=n, p=self.w)
        for k in range(0, n, self.cfg.batch):
            w = self.ds.windows(self.starts[idx[k : k + self.cfg.batch]])
            w["path"] = D.straight_path(w["frames"])
            yield w

    def losses(self, m, w, beta, sample=True):
        ex = self.cfg.extra
        o = m(w["frames"], w["path"], sample=sample)
        rec = (o["pred_n"] - o["target_n"]).pow(2).mean()
        kl = kl_divergence(o["mu"], o["logvar"])
        pred, tgt = o["pred"], w["frames"][:, 1:]
        B, T = pred.shape[:2]
        jp = self.fk(pred[..., :150].reshape(B, T, 25, 6), pred[..., 150:153])
        jt = self.fk(tgt[..., :150].reshape(B, T, 25, 6), tgt[..., 150:153])
        joint = (jp - jt).pow(2).sum(-1).mean()
        # Path: root trajectory (x, z) and heading (sin, cos) against the real ones.
        hp, ht = heading_of_6d(pred[..., 0:6]), heading_of_6d(tgt[..., 0:6])
        path = (pred[..., [150, 152]] - tgt[..., [150, 152]]).pow(2).sum(-1).mean() + (
            (torch.sin(hp) - torch.sin(ht)).pow(2) + (torch.cos(hp) - torch.cos(ht)).pow(2)).mean()
        # Velocity of all joints, including the step from the start anchor into frame 1.
        j0 = self.fk(w["frames"][:, :1, :150].reshape(B, 1, 25, 6), w["frames"][:, :1, 150:153])
        vp = torch.diff(torch.cat([j0, jp], 1), dim=1)
        vt = torch.diff(torch.cat([j0, jt], 1), dim=1)
        vel = (vp - vt).pow(2).sum(-1).mean()
        # Foot contact: feet of a side in contact in consecutive real frames should not slide.
        c = w["contacts"][:, 1:]  # [B, 60, 2]
        both = c[:, 1:] * c[:, :-1]  # [B, 59, 2]
        fv = torch.diff(jp[:, :, list(FEET)], dim=1)[..., [0, 2]].pow(2).sum(-1)  # [B, 59, 4]
        side = torch.stack([both[..., 0], both[..., 0], both[..., 1], both[..., 1]], -1)
        foot = (fv * side).sum() / side.sum().clamp(min=1.0)
        loss = rec + ex.get("w_joint", 10.0) * joint + ex.get("w_path", 1.0) * path + ex.get("w_vel", 100.0) * vel + ex.get("w_foot", 100.0) * foot + beta * kl
        return {"loss": loss, "rec": rec, "kl": kl, "joint_m": joint.detach().sqrt(), "path": path, "vel": vel, "foot": foot}

    def step(self, m, batch, beta):
        return self.losses(m, batch, beta)

    @torch.no_grad()
    def validate(self, m, beta):
        out, sizes = [], []
        n = len(self.v["frames"])
        for k in range(0, n, 16):
            part = {key: v[k : k + 16] for key, v in self.v.items()}
            out.append(self.losses(m, part, beta, sample=False))
            sizes.append(len(part["frames"]))
        return mean_metrics(out, sizes)


class PairTask:
    """A residual CVAE trained on (condition, target) pairs held whole in memory: shuffled batches, the
    free-bits loss, and the val loss with the sample figures (`figures`) of what inference sees."""

    def __init__(self, cfg: Config, train: tuple, val: tuple, stats: dict):
        self.cfg, self.tr, self.v, self.stats = cfg, train, val, stats
        self.free_bits = float(cfg.extra.get("free_bits", 0.0))

    def batches(self, rng):
        order = rng.permutation(len(self.tr[0]))
        n = self.cfg.epoch_size or len(order)
        for k in range(0, n, self.cfg.batch):
            b = torch.from_numpy(order[k : k + self.cfg.batch])
            yield tuple(x[b] for x in self.tr)

    def step(self, m, batch, beta):
        return m.loss(*batch, beta, free_bits=self.free_bits)

    def figures(self, m, samples: int, seed: int) -> dict:
        raise NotImplementedError

    @torch.no_grad()
    def fit_prior(self, m, pairs: int = 4096):
        """The sampling prior fitted to the posteriors of `pairs` training pairs spread over the split
        (`models.common.FittedPrior`; 4096 fit the 32-d Gaussian and cost the synthesizer 3 s an epoch)."""
        n = len(self.tr[0])
        pick = torch.linspace(0, n - 1, min(n, pairs)).long()
        o = m(*(x[pick] for x in self.tr), sample=False)
        m.prior.fit(o["mu"], o["logvar"])

    @torch.no_grad()
    def validate(self, m, beta):
        res = {k: float(v) for k, v in m.loss(*self.v, beta, free_bits=self.free_bits, sample=False).items()}
        self.fit_prior(m)
        res.update(self.figures(m, int(self.cfg.extra.get("val_samples", 10)), int(self.cfg.extra.get("seed", 0))))
        return res


class PathTask(PairTask):
    """Walking windows of the real clips: the straight line start -> end (the supplement's planned path
    in training) against the root trajectory walked."""

    def __init__(self, ds: D.Dataset, cfg: Config, stats: dict | None):
        ex = cfg.extra
        chord = float(ex.get("min_chord", 0.6))
        super().__init__(cfg, D.walking_paths(ds, "train", int(ex.get("stride", 3)), chord), D.walking_paths(ds, "val", 10, chord), stats or {})

    def build(self):
        return PathRefiner(basis=int(self.cfg.extra.get("basis", 8)), hidden=int(self.cfg.extra.get("hidden", 256)))

    def figures(self, m, samples, seed):
        return D.path_sample_figures(m, *self.v, samples, seed=seed)


class SynthTask(PairTask):
    """The real walking windows against the same paths walked on the database without their clip."""

    def __init__(self, ds: D.Dataset, cfg: Config, stats: dict | None):
        train = D.synth_pairs(ds, "train")
        if stats is None:
            base, real = train
            # The model built here only names the upper-body values; building it also draws from the
            # torch stream, as it did when the committed model was trained (so a rerun reproduces it).
            upper = MotionSynthesizer().upper
            res = (real[..., upper] - base[..., upper]).reshape(-1, len(upper))
            stats = {**D.Stats.of(base.numpy(), floor=0.05).to_dict(), "res_std": [float(v) for v in res.std(0).clamp(min=1e-3)]}
        super().__init__(cfg, train, D.synth_pairs(ds, "val"), stats)
        self.fk = ForwardKinematics(ds.skeleton)

    def build(self):
        ex = self.cfg.extra
        m = MotionSynthesizer(basis=int(ex.get("basis", 8)), hidden=int(ex.get("hidden", 256)))
        m.set_stats(self.stats)
        return m

    def figures(self, m, samples, seed):
        return D.synth_sample_figures(m, self.fk, *self.v, samples, seed=seed)


TASKS = {"pose": PoseTask, "place": PlaceTask, "mapper": MapperTask, "motion": MotionTask, "path": PathTask, "synth": SynthTask}


def mean_metrics(outs: list[dict], sizes: list[int]) -> dict:
    total = sum(sizes)
    return {k: float(sum(float(o[k]) * s for o, s in zip(outs, sizes)) / total) for k in outs[0]}


# --- the loop ----------------------------------------------------------------------------------


def parse_overrides(items: list[str] | None) -> dict:
    out = {}
    for it in items or []:
        k, v = it.split("=", 1)
        try:
            out[k] = json.loads(v)
        except json.JSONDecodeError:
            out[k] = v
    return out


def make_config(net: str, overrides: dict) -> Config:
    base = DEFAULTS[net]
    cfg = Config(**{**asdict(base), "extra": dict(base.extra)})
    for k, v in overrides.items():
        if hasattr(cfg, k) and k != "extra":
            setattr(cfg, k, type(getattr(cfg, k))(v))
        else:
            cfg.extra[k] = v
    return cfg


def train(net: str, data: str | Path, runs: str | Path, epochs: int, seed: int = 0, resume: bool = False,
          max_minutes: float | None = None, overrides: dict | None = None, log=print) -> dict:
    """Trains one network up to `epochs` epochs in total; returns the last log row."""
    run = Path(runs) / net
    run.mkdir(parents=True, exist_ok=True)
    last = run / "last.pt"
    ckpt = None
    if resume and last.is_file():
        ckpt = torch.load(last, map_location="cpu", weights_only=False)
        cfg = Config(**ckpt["config"])
        # A resumed run keeps its architecture and data; threads, the epoch size and the learning rate
        # may change (recorded in config.json "changes" with the epoch they start at).
        changes = list(cfg.extra.get("changes", []))
        for k, v in (overrides or {}).items():
            if k not in RESUMABLE:
                raise ValueError(f"--resume cannot change {k!r} (only {sorted(RESUMABLE)})")
            setattr(cfg, k, type(getattr(cfg, k))(v))
            changes.append({"from_epoch": ckpt["epoch"] + 1, k: v})
        cfg.extra["changes"] = changes
    else:
        cfg = make_config(net, overrides or {})
    cfg.extra["seed"] = seed
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(seed)
    ds = D.Dataset(data)
    task = TASKS[net](ds, cfg, ckpt["stats"] if ckpt else None)
    model = task.build()
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    start_epoch, best = 1, math.inf
    if ckpt:
        model.load_state_dict(ckpt["model"])
        opt.load_state_dict(ckpt["opt"])
        for group in opt.param_groups:
            group["lr"] = cfg.lr
        start_epoch, best = ckpt["epoch"] + 1, ckpt.get("best", math.inf)
        log(f"[{net}] resumed from {last} at epoch {ckpt['epoch']}")
    else:
        for f in ("log.csv",):
            (run / f).unlink(missing_ok=True)
    git = ckpt.get("git", git_commit()) if ckpt else git_commit()
    (run / "config.json").write_text(json.dumps({"config": asdict(cfg), "seed": seed, "data": str(Path(data).resolve()), "git": git}, indent=1))
    n_params = sum(p.numel() for p in model.parameters())
    log(f"[{net}] {n_params / 1e6:.3f} M parameters, epochs {start_epoch}..{epochs}, batch {cfg.batch}, lr {cfg.lr}, beta {cfg.beta}")
    t_run = time.time()
    row: dict = {}
    for epoch in range(start_epoch, epochs + 1):
        t0 = time.time()
        torch.manual_seed(seed * 100_003 + epoch)
        rng = rng_for(seed, epoch)
        beta = cfg.beta * min(1.0, epoch / max(cfg.kl_warmup, 1))
        model.train()
        outs, sizes = [], []
        for batch in task.batches(rng):
            res = task.step(model, batch, beta)
            opt.zero_grad(set_to_none=True)
            res["loss"].backward()
            if cfg.grad_clip > 0:
                torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.grad_clip)
            opt.step()
            outs.append({k: float(v.detach()) if torch.is_tensor(v) else float(v) for k, v in res.items()})
            sizes.append(1)
        tr = mean_metrics(outs, sizes)
        model.eval()
        va = task.validate(model, cfg.beta)
        secs = time.time() - t0
        row = {"epoch": epoch, "beta": beta, "seconds": round(secs, 2), "steps": len(outs),
               **{f"train_{k}": v for k, v in tr.items()}, **{f"val_{k}": v for k, v in va.items()}}
        append_csv(run / "log.csv", row)
        state = {"net": net, "epoch": epoch, "model": model.state_dict(), "opt": opt.state_dict(), "config": asdict(cfg),
                 "stats": task.stats, "seed": seed, "best": min(best, va["loss"]), "row": row, "git": git,
                 "wall_seconds": (ckpt or {}).get("wall_seconds", 0.0) * (start_epoch > 1) + time.time() - t_run}
        torch.save(state, run / "last.tmp")
        os.replace(run / "last.tmp", last)
        if va["loss"] < best:
            best = va["loss"]
            torch.save(state, run / "best.pt")
        log(f"[{net}] epoch {epoch}: train loss {tr['loss']:.5f} rec {tr['rec']:.5f} kl {tr['kl']:.3f} | "
            f"val loss {va['loss']:.5f} rec {va['rec']:.5f} kl {va['kl']:.3f} | {secs:.1f} s")
        if max_minutes is not None and (time.time() - t_run) / 60 >= max_minutes:
            log(f"[{net}] stopping after {epoch} epochs: --max-minutes {max_minutes} reached")
            break
    return row


def append_csv(path: Path, row: dict):
    new = not path.is_file()
    if not new:
        with path.open() as f:
            header = next(csv.reader(f), None)
        if header != list(row):
            new = True
            # Schema change (e.g. resumed with another version): keep the old file beside.
            os.replace(path, path.with_suffix(".old.csv"))
    with path.open("a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(row))
        if new:
            w.writeheader()
        w.writerow(row)


def load(run: Path, which: str = "best"):
    """(model, checkpoint) of a finished run."""
    path = run / f"{which}.pt"
    if not path.is_file():
        path = run / "last.pt"
    ckpt = torch.load(path, map_location="cpu", weights_only=False)
    cfg = Config(**ckpt["config"])
    net = ckpt["net"]
    if net == "pose":
        m = PoseCVAE()
    elif net == "place":
        m = PlaceRefiner()
    elif net == "mapper":
        m = Mapper()
    elif net == "path":
        m = PathRefiner(basis=int(cfg.extra.get("basis", 8)), hidden=int(cfg.extra.get("hidden", 256)))
    elif net == "synth":
        m = MotionSynthesizer(basis=int(cfg.extra.get("basis", 8)), hidden=int(cfg.extra.get("hidden", 256)))
    else:
        ex = cfg.extra
        m = MotionCVAE(d=int(ex.get("d", 256)), layers=int(ex.get("layers", 8)), heads=int(ex.get("heads", 4)), ff=int(ex.get("ff", 1024)))
    m.load_state_dict(ckpt["model"])
    m.eval()
    return m, ckpt
