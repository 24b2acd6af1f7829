"""CLI: `python -m scenewalk_training {train,export,compress,eval} ...` (see README.md)."""

from __future__ import annotations

import argparse
import json
import sys
import time

from . import train as T


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m scenewalk_training")
    sub = p.add_subparsers(dest="cmd", required=True)

    t = sub.add_parser("train", help="train one network or all of them")
    t.add_argument("net", choices=[*T.NETS, "all"])
    t.add_argument("--data", default="../dataset")
    t.add_argument("--runs", default="../runs")
    t.add_argument("--epochs", type=int, default=None, help="total epochs (default per network)")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--resume", action="store_true", help="continue from runs/<net>/last.pt")
    t.add_argument("--max-minutes", type=float, default=None, help="stop after this many minutes (checkpoint kept)")
    t.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="config overrides, e.g. batch=32 beta=1e-3")

    e = sub.add_parser("export", help="ONNX + model card + golden vectors")
    e.add_argument("net", choices=[*T.NETS, "all"])
    e.add_argument("--runs", default="../runs")
    e.add_argument("--out", default="../models")
    e.add_argument("--data", default="../dataset")
    e.add_argument("--which", default="best", choices=["best", "last"])
    e.add_argument("--batch", type=int, default=None, help="fixed batch of the export (default per network); "
                   "another batch is written as <name>_b<batch>")

    c = sub.add_parser("compress", help="int8 / float16 weights in the exported models (export does it too)")
    c.add_argument("--models", default="../models")

    v = sub.add_parser("eval", help="validation metrics of trained networks")
    v.add_argument("net", choices=[*T.NETS, "all"])
    v.add_argument("--runs", default="../runs")
    v.add_argument("--data", default="../dataset")
    v.add_argument("--out", default=None, help="write the metrics JSON here (default runs/<net>/eval.json)")
    v.add_argument("--windows", type=int, default=32, help="val windows for the motion metrics")
    v.add_argument("--seed", type=int, default=0)

    a = p.parse_args(argv)
    if a.cmd == "compress":
        from . import compress as C

        C.compress_all(a.models)
        return 0
    nets = list(T.NETS) if a.net == "all" else [a.net]
    if a.cmd == "train":
        epochs_default = {"pose": 30, "place": 30, "mapper": 40, "motion": 1000, "path": 60, "synth": 40}
        for net in nets:
            t0 = time.time()
            T.train(net, a.data, a.runs, a.epochs or epochs_default[net], a.seed, a.resume, a.max_minutes, T.parse_overrides(a.set))
            print(f"[{net}] {time.time() - t0:.0f} s wall", flush=True)
    elif a.cmd == "export":
        from . import export as X

        for net in nets:
            X.export(net, a.runs, a.out, a.data, a.which, a.batch)
    else:
        from . import eval as V

        for net in nets:
            res = V.evaluate(net, a.runs, a.data, windows=a.windows, seed=a.seed, out=a.out)
            print(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
