#!/usr/bin/env bash
# Every network from a clean checkout, in bounded time, with the configs the committed models/ were
# trained with: the dataset (../shared/data -> dataset/), then per network train (capped by
# --max-minutes), eval and export into models/ (ONNX, card with its curve, golden vectors).
#   scripts/train.sh [pose place mapper path synth motion]     (default: all six)
# Environment: SCENEWALK_VENV as in install-deps.sh; SCENEWALK_DATA (default ../shared/data);
# RUNS (default runs/, git-ignored). Wall time on the 2-core machine here: pose 1.5 min, place 26 (38 beside a build),
# mapper 3, path 3, synth 12, motion 9 epochs of 512 windows, 60-100 min (far from converged: training/README.md).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
export PATH="$HOME/.cargo/bin:$PATH"
scripts/install-deps.sh
venv="${SCENEWALK_VENV:-$root/.venv}"
data="${SCENEWALK_DATA:-../shared/data}"
runs="$(realpath -m "${RUNS:-runs}")"
nets=("$@")
[ ${#nets[@]} -gt 0 ] || nets=(pose place mapper path synth motion)

# A dataset from before the Motion Synthesizer's pairs is built again.
[ -f dataset/summary.json ] && [ -f dataset/pairs/starts.npy ] || cargo run --release --quiet -- dataset build --data "$data" --out dataset
cd training
for net in "${nets[@]}"; do
  case "$net" in
    pose) args=(--epochs 30 --set threads=1) ;;
    place) args=(--epochs 30 --set threads=1) ;;
    mapper) args=(--epochs 40 --set threads=1) ;;
    path) args=(--epochs 60) ;;
    synth) args=(--epochs 30) ;;
    # As the committed model ran: 3 epochs at lr 2e-4, then resumed at 6e-4 to epoch 9.
    motion) args=(--epochs 3) ;;
    *) echo "unknown network $net (pose place mapper path synth motion)" >&2; exit 2 ;;
  esac
  echo "== $net: train ${args[*]}" >&2
  nice -n 10 "$venv/bin/python" -m scenewalk_training train "$net" --data ../dataset --runs "$runs" "${args[@]}"
  if [ "$net" = motion ]; then
    nice -n 10 "$venv/bin/python" -m scenewalk_training train motion --data ../dataset --runs "$runs" --resume --epochs 9 --set lr=6e-4
  fi
  "$venv/bin/python" -m scenewalk_training eval "$net" --runs "$runs" --data ../dataset >/dev/null
  "$venv/bin/python" -m scenewalk_training export "$net" --runs "$runs" --out ../models --data ../dataset
  case "$net" in
    pose | place) "$venv/bin/python" -m scenewalk_training export "$net" --batch 1 --runs "$runs" --out ../models --data ../dataset ;;
  esac
done
