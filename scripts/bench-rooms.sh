#!/usr/bin/env bash
# The pipeline's figures on the default apartment and on the rooms furnished from
# ../shared/data/furniture (assets/rooms/*.json): each room's 20 programs (assets/rooms/*.programs)
# x 3 seeds, through `scenewalk eval`, and on the same rooms with every object named node_N
# (`scene compose --strip-names`) or remeshed as one fused surface, as a scan (`--scan 0.035`), with
# 20 programs of bare actions (assets/rooms/bare.programs).
# Tables on stdout, JSON in target/bench/<base>/ (or --out DIR).
#   scripts/bench-rooms.sh [--data ../shared/data] [--takes 3] [--gpu] [--base full|refined|synthesized|matching|network]
#                          [--anchors sampling-refiner|sampling|baseline] [--out DIR] [--release] [--no-scans]
#                          [--plans 'assets/rooms/heldout_*.json']  (other plans instead of the default scene and
#                                                                   the Quaternius rooms)
#                          [--turn DEG]  (also each room turned DEG degrees to the world's axes, `scene compose
#                                         --turn`, with its own programs)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
data=../shared/data takes=3 base=full anchors=sampling-refiner out="" profile=debug scans=1 extra=() plans="" turn=""
while [ $# -gt 0 ]; do
  case "$1" in
    --data) data="$2"; shift 2 ;;
    --takes) takes="$2"; shift 2 ;;
    --gpu) extra+=(--gpu); shift ;;
    --base) base="$2"; shift 2 ;;
    --anchors) anchors="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --release) profile=release; shift ;;
    --no-scans) scans=0; shift ;;
    --plans) plans="$2"; shift 2 ;;
    --turn) turn="$2"; shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
if [ "$profile" = release ]; then cargo build --quiet --release; else cargo build --quiet; fi
bin=target/$profile/scenewalk
out="${out:-target/bench/$base}"
mkdir -p target/rooms "$out"
run() { # NAME PROGRAMS [SCENE]
  local name="$1" programs="$2" scene=()
  [ $# -gt 2 ] && scene=(--scene "$3")
  echo "## $name"
  "$bin" eval "${scene[@]}" --programs "$programs" --takes "$takes" --base "$base" --anchors "$anchors" \
    --json "$out/$name.json" "${extra[@]}"
}
[ -n "$plans" ] || run default assets/rooms/default.programs
plans="${plans:-assets/rooms/quaternius_*.json}"
for plan in $plans; do
  name="$(basename "$plan" .json)"
  "$bin" scene compose "$plan" --data "$data" --out "target/rooms/$name.glb"
  run "$name" "assets/rooms/$name.programs" "target/rooms/$name.glb"
done
for plan in $plans; do
  name="$(basename "$plan" .json)_stripped"
  "$bin" scene compose "$plan" --data "$data" --strip-names --out "target/rooms/$name.glb"
  run "$name" assets/rooms/bare.programs "target/rooms/$name.glb"
done
if [ -n "$turn" ]; then
  for plan in $plans; do
    name="$(basename "$plan" .json)"
    "$bin" scene compose "$plan" --data "$data" --turn "$turn" --out "target/rooms/${name}_turned.glb"
    run "${name}_turned" "assets/rooms/$name.programs" "target/rooms/${name}_turned.glb"
  done
fi
[ "$scans" = 1 ] || exit 0
for plan in $plans; do
  name="$(basename "$plan" .json)_scanned"
  "$bin" scene compose "$plan" --data "$data" --scan 0.035 --out "target/rooms/$name.glb"
  run "$name" assets/rooms/bare.programs "target/rooms/$name.glb"
done
