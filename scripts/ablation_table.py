#!/usr/bin/env python3
"""Pools `scenewalk eval --json` files per ablation row into one markdown table (scripts/ablation.sh).

    python3 scripts/ablation_table.py DIR ROW [ROW ...]

DIR/<row>/*.json are one row's scenes. Rates (steps right, non-collision, contact) are pooled over the
steps or frames of every scene; per-take figures (piece APD, seconds, walking figures) are weighted by
each scene's takes; entropy and cluster distance are averaged over the scenes (each scene clusters its
own anchors, as the paper's Table 2 does per dataset); the turn medians are over every sit, lie,
stand and squat of every scene. The real val walks' figures (the same in every file) are the last row.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def pooled(files: list[dict]) -> dict:
    ms = [f["metrics"] for f in files]
    takes = [m["takes"] for m in ms]
    total = sum(takes) or 1

    def per_take(get):
        vals = [(get(m), t) for m, t in zip(ms, takes) if get(m) is not None]
        return sum(v * t for v, t in vals) / max(sum(t for _, t in vals), 1) if vals else None

    def rate(kind, which="steps_refined"):
        right = sum(m[which][kind]["right"] for m in ms)
        of = sum(m[which][kind]["of"] for m in ms)
        return right, of

    def frames(key, field):
        n = sum(m[key]["frames"] for m in ms)
        return sum(m[key][field] * m[key]["frames"] for m in ms) / max(n, 1)

    def mean(key):
        return sum(m[key] for m in ms) / len(ms)

    def median(key):
        v = sorted(x for m in ms for x in m.get(key, []))
        return v[len(v) // 2] if v else None

    return {
        "scenes": len(ms), "takes": total,
        "sit": rate("sit"), "lie": rate("lie"), "stand": rate("stand"), "other": rate("other"),
        "cadence": per_take(lambda m: m["figures_refined"]["cadence"]),
        "slide": per_take(lambda m: m["figures_refined"].get("median_slide_cm")),
        "through": through(ms),
        "nc_raw": frames("motion_raw", "non_collision"), "nc_opt": frames("motion_refined", "non_collision"),
        "ct_raw": frames("motion_raw", "contact"), "ct_opt": frames("motion_refined", "contact"),
        "piece_apd": per_take(lambda m: m.get("piece_apd")),
        "piece_apd_styles": per_take(lambda m: m.get("piece_apd_styles")),
        "anchor_entropy": mean("anchor_entropy"), "anchor_cluster": mean("anchor_cluster_distance"),
        "position_entropy": mean("position_entropy"), "position_cluster": mean("position_cluster_distance"),
        "seconds": per_take(lambda m: m["seconds_per_take"]),
        "sit_turn": median("turned_sit_deg"), "lie_turn": median("turned_lie_deg"),
        "stand_turn": median("turned_at_object_deg"),
    }


def through(ms: list[dict]) -> float | None:
    """Share (%) of the refined frames with a limb or the head through furniture; None before it was measured."""
    figs = [m["figures_refined"] for m in ms]
    if any(f.get("through_frames") is None for f in figs):
        return None
    return 100.0 * sum(f["through_frames"] for f in figs) / max(sum(f["frames"] for f in figs), 1)


def fmt(v, spec):
    return "-" if v is None else format(v, spec)


def main(argv: list[str]) -> int:
    root, rows = Path(argv[1]), argv[2:]
    print("| row | takes | sits right | lies right | stands right | squats, reaches, walks right | cadence (steps/s) | median slide (cm/frame) "
          "| frames through furniture (%) | non-collision w/o / w/ opt | contact w/o / w/ opt | per-piece APD (m) | per-piece APD, a style per sample (m) "
          "| anchor entropy / cluster "
          "| position entropy / cluster | sit / lie / at-object turned, median (deg) | s per take |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    real = None
    for row in rows:
        files = [json.loads(p.read_text()) for p in sorted((root / row).glob("*.json"))]
        if not files:
            print(f"| {row} | (no results) |")
            continue
        real = real or files[0].get("real_val_walks")
        r = pooled(files)

        def frac(k: str, r: dict = r) -> str:
            return f"{r[k][0]} / {r[k][1]}"

        print(f"| {row} | {r['takes']} | {frac('sit')} | {frac('lie')} | {frac('stand')} | {frac('other')} "
              f"| {fmt(r['cadence'], '.2f')} "
              f"| {fmt(r['slide'], '.2f')} | {fmt(r['through'], '.2f')} | {r['nc_raw']:.4f} / {r['nc_opt']:.4f} | {r['ct_raw']:.4f} / {r['ct_opt']:.4f} "
              f"| {fmt(r['piece_apd'], '.3f')} | {fmt(r['piece_apd_styles'], '.3f')} | {r['anchor_entropy']:.3f} / {r['anchor_cluster']:.3f} "
              f"| {r['position_entropy']:.3f} / {r['position_cluster']:.3f} "
              f"| {fmt(r['sit_turn'], '.1f')} / {fmt(r['lie_turn'], '.1f')} / {fmt(r['stand_turn'], '.1f')} "
              f"| {fmt(r['seconds'], '.2f')} |")
    if real:
        print(f"| real val walks | - | - | - | - | - | {fmt(real.get('cadence'), '.2f')} "
              f"| {fmt(real.get('median_slide_cm'), '.2f')} | - | - | - | - | - | - | - | - | - |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
