"""Smaller weight files: each exported decoder's large MatMul / Gemm weights stored as int8 (symmetric,
one scale per output unit) or float16, turned back into float32 inside the graph (Cast, then Mul by
the scales), which the runtimes fold into constants at load: the files shrink 4x (int8) or 2x
(float16), the arithmetic stays float32.

    python -m scenewalk_training compress --models ../models

Rewrites <name>.onnx in place and states the cost in its card (`weights`) and golden file: the golden
outputs stay PyTorch's float32 ones, and `tolerance` becomes what the compressed file must replay them
within (twice its measured error, rounded up to one significant digit, at least the export's 1e-4). A file
whose card already has `weights` is left alone (the float32 weights are gone). `export` calls this.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from pathlib import Path

import numpy as np

# Per network (by file name, a `_b<batch>` variant as its base): the pose decoder's int8 error (0.018 on
# a rot6d entry, about 1 degree) is the largest of the four, and it is the smallest file, so it keeps
# float16 (5e-4); the others lose under 0.004 to int8.
SCHEME = {"pose": "float16", "place_refiner": "int8", "mapper_context": "int8", "mapper": "int8", "motion": "int8",
          "path_refiner": "float16", "synthesizer": "float16"}
MIN_WEIGHTS = 1024
FOLD_ELEMENTS = 1 << 20
EXPORT_TOLERANCE = 1e-4


def base_name(name: str) -> str:
    """`pose_b1` -> `pose`: a fixed-batch variant is compressed as its base."""
    return re.sub(r"_b\d+$", "", name)


def _compressible(nodes) -> bool:
    """Whether a weight is used only as the B of MatMul nodes and of plain Gemm nodes (no transA,
    alpha = beta = 1), all in one orientation."""
    trans = set()
    for node, k in nodes:
        if k != 1 or node.op_type not in ("Gemm", "MatMul"):
            return False
        attrs = {a.name: a for a in node.attribute}
        if node.op_type == "Gemm" and (attrs.get("transA") and attrs["transA"].i
                                       or any(n in attrs and attrs[n].f != 1.0 for n in ("alpha", "beta"))):
            return False
        trans.add(bool(attrs["transB"].i) if "transB" in attrs else False)
    return len(trans) == 1


def compress_graph(proto, scheme: str):
    """`proto` with its large weights stored as `scheme` ("int8" or "float16"); returns (proto, count).

    A Gemm whose weight is compressed becomes MatMul (+ Add of its bias) on the weight stored as
    [in, out], decoded in blocks that the runtime folds into constants at load (a weight decoded at run
    time made the Neural Mapper 18x slower on tract, the runtime then)."""
    from onnx import TensorProto, helper, numpy_helper

    g = proto.graph
    inits = {i.name: i for i in g.initializer}
    users: dict[str, list] = {}
    for node in g.node:
        for k, x in enumerate(node.input):
            if x in inits:
                users.setdefault(x, []).append((node, k))
    stored, decode, done, gemms = [], [], set(), set()
    for name, nodes in users.items():
        w = numpy_helper.to_array(inits[name])
        if w.ndim != 2 or w.size < MIN_WEIGHTS or w.dtype != np.float32 or not _compressible(nodes):
            continue
        if any(a.name == "transB" and a.i for a in nodes[0][0].attribute):
            w = w.T  # [out, in] -> [in, out]
        gemms.update(id(node) for node, _ in nodes if node.op_type == "Gemm")
        # tract (the runtime these files were made for) folded a decoding into a constant only where the
        # float32 result stayed within 4 MiB: a larger weight is decoded in column blocks, then
        # concatenated. The built-in interpreter folds any size; the blocks cost it one Concat at load.
        cols = max(1, FOLD_ELEMENTS // w.shape[0])
        blocks = [(f"{name}_{k}" if w.shape[1] > cols else name, w[:, c:c + cols])
                  for k, c in enumerate(range(0, w.shape[1], cols))]
        for block, part in blocks:
            part = np.ascontiguousarray(part)
            if scheme == "float16":
                stored.append(numpy_helper.from_array(part.astype(np.float16), f"{block}_f16"))
                decode.append(helper.make_node("Cast", [f"{block}_f16"], [block], to=TensorProto.FLOAT))
            else:
                amax = np.abs(part).max(axis=0, keepdims=True)
                scale = np.where(amax > 0, amax / 127.0, 1.0).astype(np.float32)
                q = np.clip(np.round(part / scale), -127, 127).astype(np.int8)
                stored += [numpy_helper.from_array(q, f"{block}_i8"), numpy_helper.from_array(scale, f"{block}_scale")]
                decode += [helper.make_node("Cast", [f"{block}_i8"], [f"{block}_i8f"], to=TensorProto.FLOAT),
                           helper.make_node("Mul", [f"{block}_i8f", f"{block}_scale"], [block])]
        if len(blocks) > 1:
            decode.append(helper.make_node("Concat", [b for b, _ in blocks], [name], axis=1))
        done.add(name)
    nodes = list(decode)
    for node in g.node:
        if id(node) not in gemms:
            nodes.append(node)
            continue
        a, b, *c = node.input
        product = f"{node.output[0]}_matmul" if c else node.output[0]
        nodes.append(helper.make_node("MatMul", [a, b], [product], name=f"{node.name}_matmul"))
        if c:
            nodes.append(helper.make_node("Add", [product, c[0]], [node.output[0]], name=f"{node.name}_bias"))
    kept = [i for i in g.initializer if i.name not in done]
    del g.initializer[:]
    g.initializer.extend(kept + stored)
    del g.node[:]
    g.node.extend(nodes)
    return proto, len(done)


def _replay_error(onnx_bytes: bytes, golden: dict) -> float:
    import onnxruntime as ort

    sess = ort.InferenceSession(onnx_bytes, providers=["CPUExecutionProvider"])
    feeds = {i["name"]: np.asarray(i["data"], np.float32).reshape(i["shape"]) for i in golden["inputs"]}
    got = sess.run(None, feeds)
    return max(float(np.abs(g - np.asarray(o["data"], np.float32).reshape(o["shape"])).max())
               for g, o in zip(got, golden["outputs"]))


def tolerance_for(err: float) -> float:
    """Twice `err` rounded up to one significant digit (3.7e-3 -> 4e-3), at least the export's 1e-4."""
    if not err > 0:
        return EXPORT_TOLERANCE
    e = math.floor(math.log10(2.0 * err))
    return max(EXPORT_TOLERANCE, float(f"{math.ceil(2.0 * err / 10.0 ** e)}e{e}"))


def compress(models: str | Path, name: str) -> dict | None:
    """Compresses models/<name>.onnx in place; returns the card's `weights` entry (None: already done)."""
    import onnx

    models = Path(models)
    card_path, golden_path = models / f"{name}.json", models / f"{name}.golden.json"
    card = json.loads(card_path.read_text())
    if "weights" in card:
        return None
    scheme = SCHEME[base_name(name)]
    onnx_path = models / card["file"]
    before = onnx_path.stat().st_size
    proto, count = compress_graph(onnx.load(str(onnx_path)), scheme)
    onnx.checker.check_model(proto)
    from .export import _check_ops

    _check_ops(proto)
    blob = proto.SerializeToString()
    golden = json.loads(golden_path.read_text())
    err = _replay_error(blob, golden)
    tol = tolerance_for(err)
    onnx_path.write_bytes(blob)
    golden["tolerance"] = tol
    golden["note"] = (golden.get("note", "") + f"; the ONNX file's weights are {scheme} (see its card's `weights`): it replays "
                      f"these float32 PyTorch outputs within `tolerance`").lstrip("; ")
    golden_path.write_text(json.dumps(golden, separators=(",", ":")))
    weights = {"storage": {"int8": "int8, symmetric, one float32 scale per output unit (Cast, Mul in the graph)",
                           "float16": "float16 (Cast in the graph)"}[scheme],
               "tensors": count, "float32_bytes": before, "bytes": len(blob),
               "max_abs_err_vs_pytorch": err, "tolerance": tol, "written_by": "python -m scenewalk_training compress"}
    card.update({"size_bytes": len(blob), "sha256": hashlib.sha256(blob).hexdigest(), "weights": weights})
    card.pop("size_note", None)  # why the float32 file was over the clone-size budget
    card["format"]["ops"] = sorted({n.op_type for n in proto.graph.node})
    card["golden"]["tolerance"] = tol
    card_path.write_text(json.dumps(card, indent=1))
    print(f"[compress] {onnx_path.name}: {scheme}, {count} weights, {before / 1e6:.2f} -> {len(blob) / 1e6:.2f} MB, "
          f"max err {err:.2e} (tolerance {tol:.0e})", flush=True)
    return weights


def compress_all(models: str | Path) -> None:
    for card in sorted(Path(models).glob("*.json")):
        stem = card.name[: -len(".json")]
        if stem.endswith(".golden") or not (card.parent / f"{stem}.golden.json").is_file():
            continue
        if base_name(stem) in SCHEME:
            compress(card.parent, stem)
