#!/usr/bin/env bash
# Builds the static web site into web/dist:
#   cargo build --profile wasm-release --lib --target wasm32-unknown-unknown   (own target dir: target/wasm)
#   wasm-bindgen --target web --no-typescript --out-dir web/dist
#   (wasm-opt -O2 when binaryen 116 or newer is installed and SCENEWALK_WASM_OPT is not 0)
#   cp web/index.html web/dist/, models/*.onnx + *.json and matching.bin to web/dist/models/ (fetched on first use)
# Then: node web/serve.mjs  ->  http://127.0.0.1:8080/
#
# Environment:
#   SCENEWALK_WASM_TARGET_DIR  cargo target dir of the wasm build (default: <repo>/target/wasm). Its own dir,
#                              so the wasm RUSTFLAGS never invalidate the native build cache in target/.
#   SCENEWALK_WASM_PROFILE     cargo profile (default: wasm-release, Cargo.toml)
#   SCENEWALK_WASM_OPT         0 = skip wasm-opt even when it is installed (default: 1)
#   SCENEWALK_WASM_RUSTFLAGS   extra rustflags appended to the defaults
#
# RUSTFLAGS: `+simd128` (the ONNX interpreter's matrix kernels and the CPU twins are several times faster with it). No
# `--cfg=web_sys_unstable_apis`: wgpu 30 ships its own WebGPU bindings and eframe 0.37 does not need it.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
dist="$here/dist"
target_dir="${SCENEWALK_WASM_TARGET_DIR:-$root/target/wasm}"
profile="${SCENEWALK_WASM_PROFILE:-wasm-release}"
crate="scenewalk"

log() { printf 'web/build.sh: %s\n' "$*" >&2; }
die() { log "error: $*"; exit 1; }

command -v cargo >/dev/null || die "cargo not found (install Rust: https://rustup.rs)"
if command -v rustup >/dev/null && ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
  die "the wasm32-unknown-unknown target is missing: rustup target add wasm32-unknown-unknown (or scripts/install-deps.sh)"
fi

# wasm-bindgen-cli must match the wasm-bindgen crate in Cargo.lock exactly.
want="$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' "$root/Cargo.lock")"
[ -n "$want" ] || die "no wasm-bindgen package in $root/Cargo.lock"
command -v wasm-bindgen >/dev/null || die "wasm-bindgen not found: cargo install wasm-bindgen-cli --version $want (or scripts/install-deps.sh)"
have="$(wasm-bindgen --version | awk '{ print $2 }')"
[ "$have" = "$want" ] || die "wasm-bindgen $have installed but Cargo.lock has $want: cargo install wasm-bindgen-cli --version $want --force"

# -D warnings: the wasm32-only code has no other lint gate (dependencies' lints are capped by cargo).
rustflags="-C target-feature=+simd128 -D warnings${SCENEWALK_WASM_RUSTFLAGS:+ $SCENEWALK_WASM_RUSTFLAGS}"
log "cargo build --profile $profile --lib --target wasm32-unknown-unknown (RUSTFLAGS='$rustflags', target dir $target_dir)"
start=$SECONDS
(
  cd "$root"
  # Only our flags: a RUSTFLAGS from the caller (e.g. for the native build) must not leak in.
  env -u CARGO_ENCODED_RUSTFLAGS RUSTFLAGS="$rustflags" CARGO_TARGET_DIR="$target_dir" \
    cargo build --profile "$profile" --lib --target wasm32-unknown-unknown
)
log "cargo build took $((SECONDS - start)) s"

profile_dir="$profile"
[ "$profile" = dev ] && profile_dir=debug
wasm="$target_dir/wasm32-unknown-unknown/$profile_dir/$crate.wasm"
[ -f "$wasm" ] || die "$wasm was not produced"

rm -rf "$dist"
mkdir -p "$dist"
wasm-bindgen --target web --no-typescript --out-dir "$dist" "$wasm"

bg="$dist/${crate}_bg.wasm"
# binaryen before 116 (Debian bookworm ships 108) renumbers the tables when it writes a module with two,
# so the export wasm-bindgen's JS fills with externrefs names the function table and the page fails to
# start ("WebAssembly.Table.set(): Argument 1 is invalid for table"): such a wasm-opt is skipped.
wasm_opt_min=116
# What the page downloads on a first visit, in MB (printed, not enforced: issue 12's goals).
wasm_budget_mb=15
models_budget_mb=8
if [ "${SCENEWALK_WASM_OPT:-1}" = 0 ]; then
  log "wasm-opt skipped (SCENEWALK_WASM_OPT=0)"
elif ! command -v wasm-opt >/dev/null; then
  log "wasm-opt not installed: the wasm stays unoptimised"
elif v="$(wasm-opt --version | awk '{ print $3 }')"; ! [[ "$v" =~ ^[0-9]+$ ]] || [ "$v" -lt "$wasm_opt_min" ]; then
  log "wasm-opt '$v' is not $wasm_opt_min or newer, whose output wasm-bindgen's tables survive: skipped"
else
  log "wasm-opt -O2 ($(wasm-opt --version))"
  if wasm-opt -O2 --enable-simd --enable-bulk-memory --enable-nontrapping-float-to-int --enable-sign-ext \
      --enable-mutable-globals --enable-reference-types --enable-multivalue "$bg" -o "$bg.opt"; then
    mv "$bg.opt" "$bg"
  else
    rm -f "$bg.opt"
    log "wasm-opt failed: keeping the unoptimised wasm"
  fi
fi

cp "$here/index.html" "$dist/index.html"
if [ -d "$here/assets" ]; then cp -r "$here/assets" "$dist/assets"; fi
# The networks: the app fetches models/<name>.json and the ONNX file it names on first use.
mkdir -p "$dist/models"
for card in "$root"/models/*.json; do
  [ -e "$card" ] || { log "warning: no models in $root/models: the site will say the networks are missing"; break; }
  onnx="${card%.json}.onnx"
  [ -f "$onnx" ] && cp "$card" "$onnx" "$dist/models/"
done
# The motion-matching database (not a network: a file of clips the walker searches).
if [ -f "$root/models/matching.bin" ]; then
  cp "$root/models/matching.bin" "$root/models/matching.json" "$dist/models/"
else
  log "warning: no models/matching.bin: the site will say the matching database is missing"
fi

size=$(stat -c %s "$bg")
gz=$(gzip -c "$bg" | wc -c)
# The page fetches every network at load but the motion transformer, which it fetches when the
# networks base or the samples window first asks for it.
models=$(find "$dist/models" -name '*.onnx' ! -name motion.onnx -exec cat {} + 2>/dev/null | wc -c)
motion=$(cat "$dist"/models/motion.onnx 2>/dev/null | wc -c)
matching=$(cat "$dist"/models/matching.bin 2>/dev/null | wc -c)
awk -v d="$dist" -v n="${crate}_bg.wasm" -v s="$size" -v g="$gz" -v t="$((SECONDS - start))" -v m="$models" \
  -v db="$matching" -v mo="$motion" -v wb="$wasm_budget_mb" -v mb="$models_budget_mb" 'BEGIN {
    printf "web/build.sh: built %s: %s %d bytes (%.1f MB, gzip %.1f MB) in %d s\n", d, n, s, s / 1e6, g / 1e6, t
    printf "web/build.sh: size budget: wasm %.1f of %d MB (%s); networks at page load %.1f of %d MB (%s), the motion transformer %.1f MB on first use; matching database %.1f MB\n",
      s / 1e6, wb, s / 1e6 <= wb ? "within" : "OVER", m / 1e6, mb, m / 1e6 <= mb ? "within" : "OVER", mo / 1e6, db / 1e6
  }'
