"""Per action, what the exported Place Refiner (`models/place_refiner.onnx`, onnxruntime, z = 0) does on
the val placements against leaving the candidate as it is: translation (m) and heading (deg) errors.

    python -m scenewalk_training.place_audit --models ../models --data ../dataset

A translation learnt from the scene should help where the scene says where to be (a seat) and not
where it does not (a stand in the open); the same gain everywhere points to a cue in the inputs."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from . import data as D
from .skeleton import wrap_angle


def audit(models: Path, data: Path, seed: int = 7) -> dict:
    import onnxruntime as ort

    ds = D.Dataset(data)
    va = ds.placements("val")
    card = json.loads((models / "place_refiner.json").read_text())
    sess = ort.InferenceSession(str(models / card["file"]), providers=["CPUExecutionProvider"])
    B, n = card["inputs"][0]["shape"][0], card["context_points"]
    rng = np.random.default_rng(seed)
    cand, target = D.draw_candidates(va["root"], rng)
    pts = D.candidate_context(va["points"], va["root"], cand, n, rng).astype(np.float32)
    N = len(cand)
    pred = []
    for i in range(0, N, B):
        k = np.arange(i, i + B) % N
        feeds = {"z": np.zeros((B, 32), np.float32), "rot6d": va["pose"][k, :150].reshape(B, 25, 6).astype(np.float32),
                 "root_height": va["pose"][k, 150:151].astype(np.float32), "points": pts[k]}
        pred.append(sess.run(None, feeds)[0])
    pred = np.concatenate(pred)[:N]
    out = {}
    for a in np.unique(va["action"]):
        m = va["action"] == a
        out[ds.skeleton.actions[a]] = {
            "placements": int(m.sum()),
            "translation_m": float(np.hypot(*(pred[m, :2] - target[m, :2]).T).mean()),
            "no_offset_translation_m": float(np.hypot(*target[m, :2].T).mean()),
            "heading_deg": float(np.degrees(np.abs(wrap_angle(pred[m, 2] - target[m, 2]))).mean()),
            "no_offset_heading_deg": float(np.degrees(np.abs(target[m, 2])).mean()),
        }
    return out


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--models", default="../models")
    p.add_argument("--data", default="../dataset")
    a = p.parse_args()
    print(json.dumps(audit(Path(a.models), Path(a.data)), indent=1))
