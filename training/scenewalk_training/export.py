"""ONNX export of the decoders, with a model card and golden vectors beside each.

    python -m scenewalk_training export {all|pose|place|mapper|motion} --runs ../runs --out ../models

Writes <out>/<name>.onnx, <name>.json (model card) and <name>.golden.json (inputs and the PyTorch
outputs, for the Rust tests to replay within 1e-4). Shapes are fixed (the app's runtimes are given fixed shapes): the legacy
TorchScript exporter (dynamo=False), opset 17. The exported graph is checked in onnxruntime against
PyTorch before anything is written.
"""

from __future__ import annotations

import csv
import hashlib
import json
from pathlib import Path

import numpy as np
import torch

from . import data as D
from .models import (
    MapperContextExport,
    MapperDecoderExport,
    MotionDecoderExport,
    MotionSynthesizerExport,
    PathRefinerExport,
    PlaceRefinerExport,
    PoseDecoderExport,
)
from .train import git_commit, load

OPSET = 17
TOLERANCE = 1e-4
NAMES = {"pose": "pose", "place": "place_refiner", "mapper": "mapper", "motion": "motion", "path": "path_refiner", "synth": "synthesizer",
         "mapper_context": "mapper_context"}
BATCH = {"pose": 16, "place": 16, "mapper": 16, "motion": 1, "path": 16, "synth": 4, "mapper_context": 16}
# A network exported as several graphs (its main one last): the Mapper's scene encoder depends on the
# scene alone, so the app runs it once per scene and only the decoder per sampled map.
PARTS = {"mapper": ("mapper_context", "mapper")}
# Ops the Rust runtimes (the built-in interpreter, src/nn/builtin/op.rs, and ONNX Runtime) run; anything
# else fails the export.
ALLOWED_OPS = {"MatMul", "Gemm", "Add", "Sub", "Mul", "Div", "Relu", "LayerNormalization", "Softmax", "Transpose", "Reshape",
               "Concat", "Gather", "Sin", "Cos", "Slice", "Unsqueeze", "Squeeze", "ReduceMax", "Constant", "Identity", "Sqrt", "Flatten", "Cast"}

DATA_SOURCES = [
    {"name": "Bandai-Namco-Research-Motiondataset (dataset-1, dataset-2)", "licence": "CC BY-NC 4.0",
     "notice": "Bandai Namco Research Inc., Bandai-Namco-Research-Motiondataset", "use": "walks, stand, reach, transitions (retargeted)"},
    {"name": "HDM05 motion capture database", "licence": "CC BY-SA 3.0",
     "citation": "Mueller et al., Documentation Mocap Database HDM05, TR CG-2007-2, 2007; The data used in this project was obtained from HDM05.",
     "use": "squat, lie, stand, stand_to_lie (retargeted) and the derived sit / lie / get-up clips"},
    {"name": "DeepMimic motions (pybullet 3.2.7, pybullet_data/data/motions)", "licence": "zlib", "use": "a few walk / get-up clips (retargeted)"},
    {"name": "MakeHuman base mesh and cmu_mb skeleton", "licence": "CC0", "use": "the canonical skeleton (offsets, hierarchy) all clips are retargeted to"},
]
WEIGHTS_LICENCE = ("The trained weights are derived from the data above and carry its terms: CC BY-NC 4.0 (Bandai-Namco: "
                   "non-commercial use, attribution) and CC BY-SA 3.0 (HDM05: attribution, share alike), with the HDM05 citation. "
                   "The code is MIT OR Apache-2.0.")


def _versions() -> dict:
    import onnx
    import onnxruntime

    return {"torch": torch.__version__, "onnx": onnx.__version__, "onnxruntime": onnxruntime.__version__, "opset": OPSET}


def _round(a: np.ndarray, decimals: int | None) -> list:
    a = np.asarray(a, dtype=np.float32)
    if decimals is not None:
        a = np.round(a.astype(np.float64), decimals)
        return [float(v) for v in a.ravel()]
    return [float(f"{v:.8g}") for v in a.ravel()]


def _prior_card(m) -> dict:
    """What the card says of a residual CVAE's fitted sampling prior (`models.common.FittedPrior`)."""
    cov = m.prior.chol.double() @ m.prior.chol.double().T
    return {"kind": "N(mean, L L^T) fitted to the aggregate posterior of the training split (ex-post density estimation); z = mean + L eps, eps ~ N(0, I)",
            "mean_norm": float(m.prior.mean.norm()),
            "covariance_eigenvalues": [round(float(v), 4) for v in torch.linalg.eigvalsh(cov).flip(0)]}


def _log_summary(run: Path) -> dict:
    path = run / "log.csv"
    if not path.is_file():
        return {}
    rows = list(csv.DictReader(path.open()))
    if not rows:
        return {}
    keep = [k for k in rows[-1] if k.startswith(("train_", "val_"))]
    curve_keys = ["epoch", "train_loss", "train_rec", "train_kl", "val_loss", "val_rec", "val_kl"]
    step = max(1, len(rows) // 20)
    curve = [{k: float(r[k]) for k in curve_keys if k in r} for r in rows[::step]]
    if rows[-1] not in rows[::step]:
        curve.append({k: float(rows[-1][k]) for k in curve_keys if k in rows[-1]})
    return {
        "epochs": int(rows[-1]["epoch"]),
        "train_seconds": round(sum(float(r["seconds"]) for r in rows), 1),
        "final": {k: float(rows[-1][k]) for k in keep},
        "best_val_loss": min(float(r["val_loss"]) for r in rows),
        "curve": curve,
    }


def _io(name, shape, desc):
    return {"name": name, "shape": list(shape), "dtype": "float32", "description": desc}


def _spec(net: str, m, ckpt: dict, data: Path | None, B: int):
    """(wrapper, input names, example inputs, output names, card fields, golden rounding per input) at batch B."""
    g = torch.Generator().manual_seed(1234)
    ds = D.Dataset(data) if data is not None and (Path(data) / "skeleton.json").is_file() else None
    if net == "pose":
        w = PoseDecoderExport(m)
        actions = ds.skeleton.actions if ds else [f"action{k}" for k in range(m.n_actions)]
        onehot = torch.nn.functional.one_hot(torch.arange(B) % m.n_actions, m.n_actions).float()
        inputs = {"z": torch.randn(B, m.latent, generator=g), "action": onehot}
        ins = [_io("z", (B, m.latent), "latent code; N(0, I) samples at inference"),
               _io("action", (B, m.n_actions), "one-hot action, index order = actions")]
        outs = [_io("rot6d", (B, 25, 6), "local 6D rotations of the 25 network joints; joint 0 (Hips) heading-free (body faces +Z); apply Gram-Schmidt"),
                _io("root_height", (B, 1), "Hips height above the floor, metres")]
        extra = {"actions": actions, "normalisation": {"pose_feature": ckpt["stats"]["pose"],
                 "note": "applied inside the graph: the output is the de-normalised feature"}}
        decimals = {"z": None, "action": None}
    elif net == "place":
        w = PlaceRefinerExport(m)
        if ds is not None:
            va = ds.placements("val")
            k = np.arange(B) % len(va["pose"])
            grng = np.random.default_rng(7)
            cand, _ = D.draw_candidates(va["root"][k], grng)
            n_pts = int(ckpt["config"]["extra"].get("points", 512))
            pts = D.candidate_context(va["points"][k], va["root"][k], cand, n_pts, grng)
            pose = torch.from_numpy(va["pose"][k])
            points = torch.from_numpy(pts)
        else:
            pose = torch.cat([torch.randn(B, 150, generator=g) * 0.3, torch.rand(B, 1, generator=g)], 1)
            points = torch.rand(B, 2048, 3, generator=g) * torch.tensor([3.0, 2.0, 3.0]) - torch.tensor([1.5, 0.0, 1.5])
        n_pts = int(ckpt["config"]["extra"].get("points", 512))
        if points.shape[1] != n_pts:
            points = points[:, torch.arange(n_pts) % points.shape[1]]
        points = torch.round(points * 1000) / 1000
        pose = torch.round(pose.double() * 1e5).float() / 1e5
        inputs = {"z": torch.randn(B, m.latent, generator=g), "rot6d": pose[:, :150].reshape(B, 25, 6).contiguous(), "root_height": pose[:, 150:151].contiguous(), "points": points.contiguous()}
        ins = [_io("z", (B, m.latent), "latent code; N(0, I), or zeros for the mean offset"),
               _io("rot6d", (B, 25, 6), "the placed pose, facing-free: joint 0 (Hips) turned about Y so its left-right axis is +X (the body faces +Z; Pose::facing)"),
               _io("root_height", (B, 1), "the placed pose's Hips height above the floor, metres"),
               _io("points", (B, n_pts, 3), f"{n_pts} scene surface points (uniform over the surface area) within 1.5 m (horizontally) of the candidate, relative to (candidate x, floor, candidate z), turned by -candidate facing about Y (candidate frame), metres; repeat points when fewer, zeros when none")]
        outs = [_io("offsets", (B, 3), "dx, dz (metres, candidate frame) and dfacing (radians): true placement = candidate + R_y(candidate facing) (dx, 0, dz), facing = candidate facing + dfacing (the same turn of the heading)")]
        extra = {"context_points": n_pts, "candidates": {"cell_m": D.CELL, "cell_centres": "((i + 0.5) * 0.2, (j + 0.5) * 0.2) in world x, z", "headings": D.HEADINGS,
                                "heading_grid": "k * pi / 4, of the facing (Pose::facing)", "training": "one of the 4 cell centres around the true root (the 2 x 2 block enclosing it) and one of the 2 grid facings bracketing its facing; offsets within +-0.2 m per axis and +-pi/4"},
                 "normalisation": {"pose_feature": ckpt["stats"]["pose"], "offset_scale": list(map(float, m.scale)), "note": "applied inside the graph"}}
        decimals = {"z": None, "rot6d": 5, "root_height": 5, "points": 3}
    elif net in ("mapper", "mapper_context"):
        if ds is not None:
            va = ds.pieces("val")
            bps = torch.from_numpy(va["bps"][np.arange(B) % len(va["bps"])])
        else:
            bps = torch.rand(B, 10_000, generator=g)
        bps = torch.round(bps * 1000) / 1000
        bps_io = _io("bps", (B, 10_000), "BPS feature of the 2 m cube centred at (cell x, floor + 1, cell z): the engine's bps kernel, "
                     "BasisPoints::new(BPS_SEED, 10000), world axes, |sdf| / (sqrt 3) at each basis point")
        hidden = m.out.in_features
        context_desc = "the cell's scene context: mapper_context.onnx of its BPS feature (computed once per scene)"
        if net == "mapper_context":
            w = MapperContextExport(m)
            inputs, ins = {"bps": bps.contiguous()}, [bps_io]
            outs = [_io("context", (B, hidden), context_desc)]
            extra = {"use": "synth::mapper: once per scene for every map cell, kept with the scene analysis; mapper.onnx samples each map from it"}
            decimals = {"bps": 3}
        else:
            w = MapperDecoderExport(m)
            with torch.no_grad():
                context = m.bps(bps)
            inputs = {"z": torch.randn(B, m.latent, generator=g), "context": context.contiguous()}
            ins = [_io("z", (B, m.latent), "latent code; one z per sampled neural map (shared by all cells of a map)"), _io("context", (B, hidden), context_desc)]
            centres = D.direction_bins(m.bins)
            outs = [_io("probs", (B, m.bins), "probability of each moving-direction bin")]
            extra = {"bins": {"count": m.bins, "centres_direction01": [float(c) for c in centres],
                              "angle": "direction01 = (atan2(dx, dz) + pi) / (2 pi); bin k covers [k / K, (k + 1) / K)",
                              "expectation": "circular mean: atan2(sum p_k sin a_k, sum p_k cos a_k), a_k = 2 pi c_k - pi"}}
            decimals = {"z": None, "context": None}
    elif net == "path":
        w = PathRefinerExport(m)
        if ds is not None:
            vpath, _ = D.walking_paths(ds, "val", 10, float(ckpt["config"]["extra"].get("min_chord", 0.6)))
            path = vpath[torch.arange(B) % len(vpath)]
        else:
            path = torch.cat([torch.randn(B, 60, 2, generator=g), torch.rand(B, 60, 2, generator=g) * 2 - 1], -1)
        path = torch.round(path.double() * 1e5).float() / 1e5
        inputs = {"z": torch.randn(B, m.latent, generator=g), "path": path.contiguous()}
        ins = [_io("z", (B, m.latent), "latent code; N(0, I) samples at inference (one path per sample), mapped in the graph through the prior fitted to the training posteriors (card: prior)"),
               _io("path", (B, m.frames, 4), "planned path at frames 1..60 in the piece's canonical frame (start root at the origin, start heading 0): (x, z, sin o, cos o), o the tangent's direction atan2(dx, dz); in training the straight line start -> end of a real walking window at equal steps")]
        outs = [_io("refined", (B, m.frames, 2), "root (x, z) at frames 1..60 in the same frame: the planned (x, z) plus a residual in a sine basis (zero at frames 0 and 60, so consecutive pieces meet where the planned path does)")]
        extra = {"architecture": m.config, "frames": m.frames, "fps": 30,
                 "residual": "r(t) = 0.1 m * sum_k c_k sin(k pi t / 60), k = 1..basis, per floor axis",
                 "use": "the motion-matching walker walks the refined path (synth::refine_path)", "prior": _prior_card(m)}
        decimals = {"z": None, "path": None}
    elif net == "synth":
        w = MotionSynthesizerExport(m)
        if ds is not None:
            vbase, _ = D.synth_pairs(ds, "val")
            base = vbase[torch.arange(B) * 97 % len(vbase)]
        else:
            base = torch.randn(B, m.frames, D.MOTION_FRAME_DIM, generator=g) * 0.3
        base = torch.round(base.double() * 1e5).float() / 1e5
        inputs = {"z": torch.randn(B, m.latent, generator=g), "base": base.contiguous()}
        ins = [_io("z", (B, m.latent), "latent code; N(0, I) samples at inference (one style per sample), mapped in the graph through the prior fitted to the training posteriors (card: prior)"),
               _io("base", (B, m.frames, D.MOTION_FRAME_DIM), "frames 1..60 of the motion-matching walk in the chunk's canonical frame (the frame before them: root at the origin, heading 0): 25 x 6 6D rotations (the root's turned by -heading) then root (x, y, z)")]
        outs = [_io("residual", (B, m.frames, len(m.upper)), "6D residual of the upper-body joints (network joints 11..24: LowerBack .. RightHand, 6 values each) at frames 1..60, added to the base's; a sine basis, zero at frames 0 and 60")]
        extra = {"architecture": m.config, "frames": m.frames, "fps": 30, "upper_joints": list(range(11, 25)),
                 "normalisation": {"frame_feature": {"mean": [float(v) for v in m.mean], "std": [float(v) for v in m.std]},
                                   "residual_std": [float(v) for v in m.res_std], "note": "applied inside the graph: inputs and outputs are raw"},
                 "use": "synth::synthesizer::stylise: each 60-frame chunk of a matched walk, weighted by the share of walking frames around each frame",
                 "prior": _prior_card(m)}
        decimals = {"z": None, "base": None}
    else:
        w = MotionDecoderExport(m)
        if ds is not None:
            starts = ds.window_starts("val", 30)
            win = ds.windows(starts[len(starts) // 3 : len(starts) // 3 + B])
            frames = win["frames"]
        else:
            frames = torch.randn(B, D.WINDOW, D.MOTION_FRAME_DIM, generator=g) * 0.3
        frames = torch.round(frames.double() * 1e5).float() / 1e5
        path = torch.round(D.straight_path(frames).double() * 1e5).float() / 1e5
        inputs = {"z": torch.randn(B, m.latent, generator=g), "start": frames[:, 0].contiguous(), "end": frames[:, -1].contiguous(), "path": path.contiguous()}
        F = m.frames
        ins = [_io("z", (B, m.latent), "latent code; N(0, I) samples at inference (diversity)"),
               _io("start", (B, D.MOTION_FRAME_DIM), "start anchor in the piece's canonical frame: 25 x 6 6D rotations (root rotation turned by -start heading) then root (0, height, 0)"),
               _io("end", (B, D.MOTION_FRAME_DIM), "end anchor in the same frame: 6D rotations then root (x, y, z) relative to the start root, turned by -start heading"),
               _io("path", (B, F, 4), "planned path at frames 1..60 in the canonical frame: (x, z, sin o, cos o), o = orientation atan2(dx, dz) of the path tangent; in training the straight line start -> end, orientation = its direction, or the linear start -> end heading blend where the root moves under 0.2 m")]
        outs = [_io("frames", (B, F, D.MOTION_FRAME_DIM), "frames 1..60 in the canonical frame: 25 x 6 6D rotations then root (x, y, z); frame 60 is meant to meet the end anchor")]
        extra = {"normalisation": {"frame_feature": ckpt["stats"]["frame"], "note": "applied inside the graph: inputs and outputs are raw features"},
                 "architecture": m.config, "frames": F, "fps": 30}
        decimals = {"z": None, "start": None, "end": None, "path": None}
    return w, inputs, ins, outs, extra, decimals


def _check_ops(model_proto) -> list[str]:
    ops = sorted({n.op_type for n in model_proto.graph.node})
    bad = [o for o in ops if o not in ALLOWED_OPS]
    if bad:
        raise RuntimeError(f"the exported graph uses ops outside the runtime set: {bad}")
    return ops


def export(net: str, runs: str | Path, out: str | Path, data: str | Path | None = None, which: str = "best",
           batch: int | None = None, compress: bool = True) -> dict:
    """Exports `net` (each of its PARTS) at its default batch (BATCH) as `<name>`, or at `batch` as
    `<name>_b<batch>`, its weights then compressed (compress.py) unless `compress` is off. Returns the
    main graph's card."""
    cards = [_export_part(net, part, runs, out, data, which, batch, compress) for part in PARTS.get(net, (net,))]
    return cards[-1]


def _export_part(net: str, part: str, runs: str | Path, out: str | Path, data: str | Path | None, which: str,
                 batch: int | None, compress: bool) -> dict:
    import onnx
    import onnxruntime as ort

    run = Path(runs) / net
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    m, ckpt = load(run, which)
    B = batch or BATCH[part]
    w, inputs, ins, outs, extra, decimals = _spec(part, m, ckpt, Path(data) if data else None, B)
    w.eval()
    name = NAMES[part] if B == BATCH[part] else f"{NAMES[part]}_b{B}"
    onnx_path = out / f"{name}.onnx"
    args = tuple(inputs[i["name"]] for i in ins)
    with torch.no_grad():
        ref = w(*args)
    ref = ref if isinstance(ref, tuple) else (ref,)
    torch.onnx.export(w, args, str(onnx_path), input_names=[i["name"] for i in ins], output_names=[o["name"] for o in outs],
                      opset_version=OPSET, dynamo=False, do_constant_folding=True)
    proto = onnx.load(str(onnx_path))
    onnx.checker.check_model(proto)
    ops = _check_ops(proto)
    sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    got = sess.run(None, {k: v.numpy() for k, v in inputs.items()})
    err = max(float(np.abs(g - r.numpy()).max()) for g, r in zip(got, ref))
    if not err <= TOLERANCE:
        raise RuntimeError(f"{name}: onnxruntime differs from PyTorch by {err} (> {TOLERANCE})")
    for o, r in zip(outs, ref):
        assert list(r.shape) == o["shape"], (o, r.shape)

    golden = {"model": f"{name}.onnx", "tolerance": TOLERANCE,
              "note": "inputs as the model sees them (already rounded where listed); outputs = PyTorch on these inputs",
              "inputs": [{"name": i["name"], "shape": i["shape"], "data": _round(inputs[i["name"]].numpy(), decimals[i["name"]])} for i in ins],
              "outputs": [{"name": o["name"], "shape": o["shape"], "data": _round(r.numpy(), None)} for o, r in zip(outs, ref)]}
    (out / f"{name}.golden.json").write_text(json.dumps(golden, separators=(",", ":")))

    blob = onnx_path.read_bytes()
    git_train = dict(ckpt.get("git") or {**git_commit(), "note": "checkpoint has no commit record; HEAD at export"})
    if git_train.get("training_dirty"):
        git_train.setdefault("note", "training/ had uncommitted changes when this model was trained: the code that trained it is the "
                                     "first commit after this one that adds or changes training/")
    training = {"config": ckpt["config"], "seed": ckpt.get("seed"), "epochs_in_checkpoint": ckpt["epoch"], "checkpoint": which,
                "checkpoint_row": ckpt.get("row"), **_log_summary(run)}
    card = {
        "name": name,
        "network": {"pose": "action-conditioned pose CVAE decoder", "place": "Place Refiner CVAE decoder (PointNet folded in)",
                    "mapper": "Neural Mapper CVAE decoder", "mapper_context": "Neural Mapper scene encoder (BPS -> context)",
                    "motion": "Path Refiner + Motion Synthesizer transformer CVAE decoder",
                    "path": "Path Refiner CVAE decoder over the motion-matching base",
                    "synth": "Motion Synthesizer CVAE decoder over the motion-matching base (upper-body residual)"}[part],
        "paper": "Wang et al., Towards Diverse and Natural Scene-aware 3D Human Motion Synthesis, CVPR 2022 (supplement 1.1, 1.2)",
        "file": onnx_path.name, "size_bytes": len(blob), "sha256": hashlib.sha256(blob).hexdigest(),
        "format": {"opset": OPSET, "exporter": "torch.onnx.export(dynamo=False)", "fixed_batch": B, "ops": ops},
        "inputs": ins, "outputs": outs,
        "skeleton": {"net_joints": "skeleton.json net_joint_names (25 joints, Hips first); the other 6 joints keep the identity rotation",
                     "rot6d": "first two columns of the local rotation matrix, column-major [c0x, c0y, c0z, c1x, c1y, c1z]",
                     "frame": "Y up, metres, body faces +Z at heading 0, heading = atan2(x, z) of the Hips' +Z axis, 30 fps"},
        **extra,
        "training": training,
        "validation": _eval_summary(run),
        "data": {"dataset": "scenewalk dataset (cargo run --release -- dataset build): clips retargeted to the canonical skeleton; "
                            "the scene-interaction samples (placements, walking trajectories, BPS pieces) are generated from them in "
                            f"{_rooms(data)} procedural rooms",
                 "split": "train split only (clips by performer / take, rooms every tenth for validation); validation figures on the val split",
                 "derived": "sit, lie and get-up clips are derived from HDM05 squats / lie-downs by the dataset builder; placements and trajectories are "
                            "derived from the clips by placing / fitting them in procedural rooms",
                 "sources": DATA_SOURCES},
        "licence": WEIGHTS_LICENCE,
        "commit": git_train.get("commit"), "git": git_train,
        "exported_with": _versions(),
        "golden": {"file": f"{name}.golden.json", "onnxruntime_max_abs_err": err, "tolerance": TOLERANCE},
    }
    (out / f"{name}.json").write_text(json.dumps(card, indent=1))
    print(f"[export] {onnx_path} {len(blob) / 1e6:.2f} MB, ops {ops}, onnxruntime max err {err:.2e}", flush=True)
    if compress:
        from .compress import compress as shrink

        shrink(out, name)
        card = json.loads((out / f"{name}.json").read_text())
    return card


def _rooms(data: str | Path | None) -> str:
    """How many procedural rooms the dataset's scene-interaction samples come from."""
    path = Path(data) / "interaction" / "rooms.json" if data else None
    return str(len(json.loads(path.read_text()))) if path is not None and path.is_file() else "the dataset's"


def _eval_summary(run: Path) -> dict:
    p = run / "eval.json"
    return json.loads(p.read_text()) if p.is_file() else {}
