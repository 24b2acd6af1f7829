#!/usr/bin/env python3
"""The README's room table from scripts/bench-rooms.sh's JSON: one column per room, one block per base.

    scripts/bench-table.py [target/bench]      reads <dir>/<base>/<room>.json for base matching, network
"""

import json
import sys
from pathlib import Path

ROOMS = [
    ("default", "default"),
    ("quaternius_living", "living"),
    ("quaternius_bedroom", "bedroom"),
    ("quaternius_studio", "studio"),
    ("quaternius_living_stripped", "living, names stripped"),
    ("quaternius_bedroom_stripped", "bedroom, names stripped"),
    ("quaternius_studio_stripped", "studio, names stripped"),
    ("quaternius_living_scanned", "living, scanned"),
    ("quaternius_bedroom_scanned", "bedroom, scanned"),
    ("quaternius_studio_scanned", "studio, scanned"),
]


def rate(steps, kind):
    s = steps.get(kind, {"of": 0, "right": 0})
    return f"{100 * s['right'] / s['of']:.0f}%" if s["of"] else "-"


def rows(m):
    fr, fw = m["figures_raw"], m["figures_refined"]
    return [
        ("sits right", rate(m["steps_refined"], "sit")),
        ("lies right", rate(m["steps_refined"], "lie")),
        ("stands right", rate(m["steps_refined"], "stand")),
        ("squats, reaches, walks right", rate(m["steps_refined"], "other")),
        ("cadence (steps/s) w/o / w/ opt", f"{fr['cadence']:.2f} / {fw['cadence']:.2f}"),
        ("alternation", f"{fw['alternation']:.2f}"),
        ("median foot slide (cm/frame) w/o / w/ opt", f"{fr['median_slide_cm']:.2f} / {fw['median_slide_cm']:.2f}"),
        ("largest joint jump (m)", f"{fw['max_joint_jump']:.2f}"),
        ("largest root speed jump (m/s)", f"{fw['max_root_speed_jump']:.2f}"),
        ("bind-pose frames", f"{fw['bind_pose_frames']}"),
        (
            "non-collision w/o / w/ opt",
            f"{m['motion_raw']['non_collision']:.3f} / {m['motion_refined']['non_collision']:.3f}",
        ),
        ("contact w/o / w/ opt", f"{m['motion_raw']['contact']:.3f} / {m['motion_refined']['contact']:.3f}"),
        ("seconds per program (debug build)", f"{m['seconds_per_take']:.2f}"),
    ]


def main():
    root = Path(sys.argv[1] if len(sys.argv) > 1 else "target/bench")
    real = None
    for base in ["matching", "network"]:
        present = [(f, label) for f, label in ROOMS if (root / base / f"{f}.json").exists()]
        if not present:
            continue
        data = {f: json.loads((root / base / f"{f}.json").read_text()) for f, _ in present}
        real = real or next((d.get("real_val_walks") for d in data.values() if d.get("real_val_walks")), None)
        print(f"\n**{base} base**\n")
        print("| | " + " | ".join(label for _, label in present) + " |")
        print("|---|" + "---:|" * len(present))
        table = [rows(data[f]["metrics"]) for f, _ in present]
        for i, (name, _) in enumerate(table[0]):
            print(f"| {name} | " + " | ".join(t[i][1] for t in table) + " |")
    if real:
        print(
            f"\nReal val walks: cadence {real['cadence']:.2f} steps/s, alternation {real['alternation']:.2f}, "
            f"median slide {real['median_slide_cm']:.2f} cm/frame, largest joint jump {real['max_joint_jump']:.2f} m, "
            f"largest root speed jump {real['max_root_speed_jump']:.2f} m/s."
        )


if __name__ == "__main__":
    main()
