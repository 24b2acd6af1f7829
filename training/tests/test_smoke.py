"""Smoke step (CI): every network trains one epoch on a tiny synthetic dataset and exports; the ONNX
graph must run in onnxruntime within 1e-4 of PyTorch (export checks it), and the compressed file
(int8 / float16 weights) replay its golden outputs within the tolerance its golden file states."""

import json

import numpy as np
import pytest

from scenewalk_training import export as X
from scenewalk_training import train as T

TINY = {
    "pose": {"epoch_size": 64, "batch": 32},
    "place": {"batch": 16},
    "mapper": {"batch": 8},
    # The motion network at its real depth costs ~10 s a step on a CI core; the smoke step checks the
    # code path with 1 + 1 layers of 64-d.
    "motion": {"epoch_size": 4, "batch": 2, "layers": 1, "d": 64, "ff": 128, "val_windows": 2, "stride": 30},
    "path": {"batch": 8, "min_chord": 0.0},
    "synth": {"batch": 8, "hidden": 32},
}


@pytest.mark.smoke
@pytest.mark.parametrize("net", T.NETS)
def test_train_one_epoch_and_export(net, tiny_dataset, tmp_path):
    import onnxruntime as ort

    row = T.train(net, tiny_dataset, tmp_path / "runs", 1, seed=0, overrides=TINY[net], log=lambda *_: None)
    assert np.isfinite(row["train_loss"]) and np.isfinite(row["val_loss"])
    assert (tmp_path / "runs" / net / "last.pt").is_file() and (tmp_path / "runs" / net / "log.csv").is_file()
    card = X.export(net, tmp_path / "runs", tmp_path / "models", tiny_dataset)
    name = X.NAMES[net]
    assert card["golden"]["onnxruntime_max_abs_err"] <= 1e-4
    saved = json.loads((tmp_path / "models" / f"{name}.json").read_text())
    assert saved["inputs"] == card["inputs"] and saved["licence"]
    golden = json.loads((tmp_path / "models" / f"{name}.golden.json").read_text())
    weights = saved["weights"]
    assert weights["bytes"] < weights["float32_bytes"] and weights["tolerance"] == golden["tolerance"]
    assert weights["max_abs_err_vs_pytorch"] <= golden["tolerance"] <= 0.1
    sess = ort.InferenceSession(str(tmp_path / "models" / f"{name}.onnx"), providers=["CPUExecutionProvider"])
    feeds = {i["name"]: np.asarray(i["data"], np.float32).reshape(i["shape"]) for i in golden["inputs"]}
    assert [i.name for i in sess.get_inputs()] == [i["name"] for i in card["inputs"]]
    for got, want in zip(sess.run(None, feeds), golden["outputs"]):
        assert list(got.shape) == want["shape"]
        assert np.abs(got - np.asarray(want["data"], np.float32).reshape(want["shape"])).max() <= golden["tolerance"]
