#!/usr/bin/env bash
# The ablation of issue 15, like the paper's Tables 1-3: each row through scripts/bench-rooms.sh on the
# default apartment, the three furnished rooms and the same rooms with their names stripped (20
# programs x 3 seeds each; release build), pooled by scripts/ablation_table.py into one markdown table
# on stdout. JSON per row and scene in target/ablation/<row>/.
#   scripts/ablation.sh [--takes 3] [--data ../shared/data]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --takes | --data) args+=("$1" "$2"); shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
# row name, --base, --anchors
rows=(
  "network network sampling-refiner"
  "matching matching sampling-refiner"
  "refined refined sampling-refiner"
  "synthesized synthesized sampling-refiner"
  "full full sampling-refiner"
  "full-S full sampling"
  "full-baseline full baseline"
)
for row in "${rows[@]}"; do
  read -r name base anchors <<<"$row"
  echo "# $name (--base $base --anchors $anchors)" >&2
  scripts/bench-rooms.sh --release --no-scans --base "$base" --anchors "$anchors" --out "target/ablation/$name" \
    "${args[@]}" >"target/ablation-$name.log" 2>&1 || { echo "row $name failed: target/ablation-$name.log" >&2; exit 1; }
done
python3 scripts/ablation_table.py target/ablation network matching refined synthesized full full-S full-baseline
