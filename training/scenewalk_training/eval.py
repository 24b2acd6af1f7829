"""Validation metrics per network (written to runs/<net>/eval.json; export copies them into the card).

- every network: validation reconstruction and KL with z = the posterior mean (the task's `validate`).
- motion: for `windows` val windows, 10 samples z ~ N(0, I) each, decoded and put through forward
  kinematics; against the real val windows:
  foot skating: horizontal travel (cm per 30 fps frame) of the 4 foot points (ankles, balls) while they
    are within 5 cm of their rest height in two consecutive frames (the Rust `motion::feet` measure);
  jitter: mean norm of the third difference of joint positions, in m/s^3;
  APD: per window, mean over sample pairs and frames of the L2 distance between the 25 x 3 joint
    position vectors (metres), averaged over windows;
  end error: mean joint distance between sample frame 60 and the end anchor (chaining accuracy).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from . import data as D
from .skeleton import FEET, ForwardKinematics
from .train import TASKS, Config, load, rng_for


def rest_heights(skel) -> np.ndarray:
    pos = []
    for j, off in enumerate(skel.offsets):
        p = skel.parents[j]
        pos.append(off if p < 0 else pos[p] + off)
    pos = np.asarray(pos)
    return pos[[skel.net_joints[k] for k in FEET], 1]


def foot_skating_cm(joints: np.ndarray, planted: np.ndarray, near: float = 0.05) -> tuple[float, int]:
    """joints [N, T, 25, 3] -> (mean cm/frame, count) over foot points near the floor in two consecutive frames."""
    f = joints[:, :, list(FEET)]  # [N, T, 4, 3]
    h = f[..., 1] - planted
    low = (h[:, :-1] < near) & (h[:, 1:] < near)
    step = np.linalg.norm(np.diff(f[..., [0, 2]], axis=1), axis=-1)
    n = int(low.sum())
    return (float(100.0 * step[low].sum() / n) if n else 0.0), n


def jitter(joints: np.ndarray, fps: float = 30.0) -> float:
    """Mean |third difference| of joint positions, m/s^3."""
    return float(np.linalg.norm(np.diff(joints, n=3, axis=1), axis=-1).mean() * fps**3)


def apd(samples: np.ndarray) -> float:
    """samples [K, T, 25, 3] -> mean pairwise per-frame L2 over the flattened joints (metres)."""
    k = samples.shape[0]
    x = samples.reshape(k, samples.shape[1], -1)
    d = [np.linalg.norm(x[i] - x[j], axis=-1).mean() for i in range(k) for j in range(i + 1, k)]
    return float(np.mean(d))


# The residual CVAEs' sample figures (`data.path_sample_figures`, `data.synth_sample_figures`): the
# figure without the network first, then what every such net reports, and what they measure.
SAMPLE_FIGURES = {
    "path": (("planned_m",), "val walking windows: mean floor distance (m, over frames 1..60) of the planned straight line, "
             "the decode at the fitted prior's mean and the nearest of 10 prior samples from the walked root; spread_m between samples (the "
             "paths' diversity), real_to_samples_m from the walked root to the samples (equal to spread_m for a calibrated sampler)"),
    "synth": (("base_m",), "val walking windows against the same root paths walked on the database without their clip: mean "
              "distance (m, over frames 1..60 and the 14 upper-body joints, each upper body on the base's root and legs) of the "
              "base, the decode at the fitted prior's mean and the nearest of 10 prior samples from the real upper body; spread_m between samples "
              "(their diversity), real_to_samples_m from the real one to the samples"),
}


def evaluate(net: str, runs: str | Path, data: str | Path, windows: int = 32, seed: int = 0, samples: int = 10, out: str | Path | None = None) -> dict:
    run = Path(runs) / net
    m, ckpt = load(run, "best")
    cfg = Config(**ckpt["config"])
    torch.set_num_threads(cfg.threads)
    ds = D.Dataset(data)
    task = TASKS[net](ds, cfg, ckpt["stats"])
    res = {"net": net, "checkpoint_epoch": ckpt["epoch"],
           "val": {k: float(v) for k, v in task.validate(m, cfg.beta).items()},
           "note": "val reconstruction / KL with z = posterior mean"}
    if net == "motion":
        res["motion"] = motion_metrics(m, ds, windows, seed, samples)
    elif net == "place":
        res["place"] = place_metrics(m, task, seed, samples)
    elif net == "mapper":
        res["mapper"] = mapper_metrics(m, task, seed, samples)
    elif net == "pose":
        res["pose"] = pose_metrics(m, task, seed)
    elif net in SAMPLE_FIGURES:
        keys, note = SAMPLE_FIGURES[net]
        res[net] = {**{k: res["val"][k] for k in (*keys, "mean_m", "best_of_m", "spread_m", "real_to_samples_m", "pieces")}, "note": note}
    path = Path(out) if out else run / "eval.json"
    path.write_text(json.dumps(res, indent=1))
    return res


@torch.no_grad()
def motion_metrics(m, ds: D.Dataset, windows: int, seed: int, samples: int) -> dict:
    fk = ForwardKinematics(ds.skeleton)
    planted = rest_heights(ds.skeleton)
    starts = ds.window_starts("val", 30)
    rng = rng_for(seed, 424_242)
    starts = np.sort(rng.choice(starts, size=min(windows, len(starts)), replace=False))
    w = ds.windows(starts)
    frames = w["frames"]
    path = D.straight_path(frames)
    B = len(frames)
    real = fk(frames[:, 1:, :150].reshape(B, 60, 25, 6), frames[:, 1:, 150:153]).numpy()
    g = torch.Generator().manual_seed(seed)
    gen, apds, ends = [], [], []
    fn = m.norm(frames)
    for b in range(B):
        z = torch.randn(samples, m.latent, generator=g)

        def rep(t: torch.Tensor, b: int = b) -> torch.Tensor:
            return t[b : b + 1].expand(samples, *t.shape[1:])

        pred = m.decode(z, rep(fn[:, 0]), rep(fn[:, -1]), rep(path)) * m.std + m.mean
        j = fk(pred[..., :150].reshape(samples, 60, 25, 6), pred[..., 150:153]).numpy()
        gen.append(j)
        apds.append(apd(j))
        ends.append(float(np.linalg.norm(j[:, -1] - real[b, -1][None], axis=-1).mean()))
    gen_all = np.concatenate(gen)
    sk_gen, n_gen = foot_skating_cm(gen_all, planted)
    sk_real, n_real = foot_skating_cm(real, planted)
    mean_gen = np.stack([g_.mean(0) for g_ in gen])
    return {
        "windows": int(B), "samples_per_window": samples,
        "foot_skating_cm_per_frame": {"samples": sk_gen, "real": sk_real, "foot_point_frames": {"samples": n_gen, "real": n_real}},
        "jitter_m_per_s3": {"samples": jitter(gen_all), "real": jitter(real)},
        "apd_m": float(np.mean(apds)),
        "end_anchor_error_m": float(np.mean(ends)),
        "mean_sample_joint_error_m": float(np.linalg.norm(mean_gen - real, axis=-1).mean()),
    }


@torch.no_grad()
def place_metrics(m, task, seed: int, samples: int) -> dict:
    """Prior samples against the true offsets of the val candidates: the error of the best of k samples
    and of the z = 0 decode, beside the same for k offsets drawn uniformly from the candidate's range."""
    pose, pts, t = task.v
    g = torch.Generator().manual_seed(seed)
    cond = m.condition(pose, pts)
    errs = []
    for _ in range(samples):
        pred = m.decode(torch.randn(len(pose), m.latent, generator=g), cond) * m.scale
        errs.append((pred[:, :2] - t[:, :2]).norm(dim=-1))
    errs = torch.stack(errs)
    uni = torch.stack([((torch.rand(len(pose), 2, generator=g) * 2 - 1) * D.CELL - t[:, :2]).norm(dim=-1) for _ in range(samples)])
    zero = m.decode(torch.zeros(len(pose), m.latent), cond) * m.scale
    return {"val_placements": len(pose), "k": samples,
            "best_of_k_m": float(errs.min(0).values.mean()), "uniform_best_of_k_m": float(uni.min(0).values.mean()),
            "mean_sample_m": float(errs.mean()), "uniform_mean_m": float(uni.mean()),
            "z0_m": float((zero[:, :2] - t[:, :2]).norm(dim=-1).mean()), "no_offset_m": float(t[:, :2].norm(dim=-1).mean()),
            "z0_heading_deg": float((zero[:, 2] - t[:, 2]).abs().mean() * 180 / np.pi), "no_offset_heading_deg": float(t[:, 2].abs().mean() * 180 / np.pi)}


@torch.no_grad()
def mapper_metrics(m, task, seed: int, samples: int) -> dict:
    """The neural map's per-cell distribution averaged over k prior samples (what A* sees over maps):
    negative log-likelihood of the true bin against the uniform log K, and the circular-mean error."""
    bps, d = task.v
    g = torch.Generator().manual_seed(seed)
    ctx = m.bps(bps)
    probs = torch.stack([torch.softmax(m.decode(torch.randn(len(d), m.latent, generator=g), ctx), -1) for _ in range(samples)]).mean(0)
    true_bin = torch.clamp((d * m.bins).long(), 0, m.bins - 1)
    nll = -torch.log(probs.gather(1, true_bin[:, None]).squeeze(1) + 1e-9).mean()
    err = (torch.remainder(m.expectation01(probs) - d + 0.5, 1.0) - 0.5).abs().mean() * 360
    top = (probs.argmax(-1) == true_bin).float().mean()
    near = (torch.remainder(probs.argmax(-1) - true_bin + m.bins // 2, m.bins) - m.bins // 2).abs().le(1).float().mean()
    return {"val_pieces": len(d), "k": samples, "true_bin_nll": float(nll), "uniform_nll": float(np.log(m.bins)),
            "expectation_abs_err_deg": float(err), "chance_abs_err_deg": 90.0, "top1_bin": float(top), "top1_within_one_bin": float(near)}


# The pose-alone parts of the per-step judges (src/eval/judge.rs), for the pose CVAE's samples against
# the real poses of the action: what a person sees of the pose before it is placed in a scene.
POSE_JUDGES = {"lie": "torso (hips to neck) within 30 deg of horizontal (judge::LIE_TILT) and the hips at most 0.15 m above "
                      "the lowest foot joint (legs along the body, not hanging off it)",
               "sit": "torso within 30 deg of vertical and the hips 0.45-0.85 m above the lowest foot joint (a seat's height)"}
HIPS, NECK = 0, 14


def judged(action: str, j: torch.Tensor) -> float:
    """Share of the poses (joints [N, 25, 3], Y up) that POSE_JUDGES[action] calls right."""
    d = j[:, NECK] - j[:, HIPS]
    from_horizontal = torch.rad2deg(torch.asin(d[:, 1].abs() / d.norm(dim=-1).clamp(min=1e-6)))
    above = j[:, HIPS, 1] - j[:, list(FEET), 1].min(1).values
    if action == "lie":
        ok = (from_horizontal < 30) & (above <= 0.15)
    else:
        ok = (from_horizontal > 60) & (above >= 0.45) & (above <= 0.85)
    return float(ok.float().mean())


def spread(j: torch.Tensor) -> float:
    """Mean distance (m, per joint) between two poses of a set (joints [N, 25, 3]): its diversity."""
    n = len(j)
    d = (j[:, None] - j[None]).norm(dim=-1).mean(-1)
    return float(d.sum() / max(n * (n - 1), 1))


@torch.no_grad()
def pose_metrics(m, task, seed: int) -> dict:
    """Per-action val reconstruction (z = posterior mean) in normalised units."""
    xn = (task.vx - m.mean) / m.std
    a = m.onehot(task.vy)
    mu, _ = m.encode(xn, a)
    err = (m.decode(mu, a) - xn).pow(2).mean(1)
    names = task.actions
    fk = ForwardKinematics(task.skeleton)
    rec = m.decode(mu, a) * m.std + m.mean

    def joints(x):
        root = torch.stack([torch.zeros(len(x)), x[:, 150], torch.zeros(len(x))], -1)
        return fk(x[:, :150].reshape(-1, 25, 6), root)

    jerr = (joints(rec) - joints(task.vx)).norm(dim=-1).mean(1)
    # Prior samples (what inference draws): per action, 256 samples z ~ N(0, I); their mean root height
    # beside the real one, and the mean squared distance (normalised units, per dimension) from each
    # sample to its nearest real training pose of that action.
    g = torch.Generator().manual_seed(seed)
    prior = {}
    for k in range(len(names)):
        real = torch.from_numpy(task.x[task.y == k][::7][:2000])
        if len(real) == 0:
            continue
        s = m.decode(torch.randn(256, m.latent, generator=g), m.onehot(torch.full((256,), k))) * m.std + m.mean
        nn = torch.cdist((s - m.mean) / m.std, (real - m.mean) / m.std).min(1).values.pow(2).mean() / s.shape[1]
        prior[names[k]] = {"root_height": float(s[:, 150].mean()), "real_root_height": float(real[:, 150].mean()), "nn_dist": float(nn),
                           "spread_m": spread(joints(s[:64])), "real_spread_m": spread(joints(real[torch.randperm(len(real), generator=g)[:64]]))}
        if names[k] in POSE_JUDGES:
            val = task.vx[task.vy == k]
            prior[names[k]]["judged_right"] = {"samples": judged(names[k], joints(s)),
                                               "val": judged(names[k], joints(val)), "train": judged(names[k], joints(real))}
    return {"prior_samples": prior, "judges": POSE_JUDGES,
            "val_rec_per_action": {names[k]: float(err[task.vy == k].mean()) for k in range(len(names)) if (task.vy == k).any()},
            "val_joint_error_m": float(jerr.mean()),
            "val_joint_error_m_per_action": {names[k]: float(jerr[task.vy == k].mean()) for k in range(len(names)) if (task.vy == k).any()},
            "val_frames_per_action": {names[k]: int((task.vy == k).sum()) for k in range(len(names)) if (task.vy == k).any()}}
