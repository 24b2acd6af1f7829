#!/usr/bin/env bash
# The built-in ONNX interpreter in wasm32 under node: builds this crate (release, +simd128 like web/build.sh), binds it with
# wasm-bindgen --target nodejs, then replays golden vectors and times each model (run.mjs).
#   tools/nn-wasm-bench/run.sh [ms per model, default 2000] [extra model dirs...]
# SIMD=0 builds without +simd128 for comparison.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
target="$root/target/nn-wasm-bench"
flags=""
[ "${SIMD:-1}" = 0 ] || flags="-C target-feature=+simd128"
env -u CARGO_ENCODED_RUSTFLAGS RUSTFLAGS="$flags" CARGO_TARGET_DIR="$target" cargo build --release --target wasm32-unknown-unknown --manifest-path "$here/Cargo.toml"
wasm-bindgen --target nodejs --out-dir "$target/pkg" "$target/wasm32-unknown-unknown/release/nn_wasm_bench.wasm"
node "$here/run.mjs" "$target/pkg" "$root" "${1:-2000}" "${@:2}"
