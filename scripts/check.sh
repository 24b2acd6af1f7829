#!/usr/bin/env bash
# The checks that keep the code as it is, run first by scripts/test.sh (and so by CI); any finding fails:
#
#   1. cargo fmt --check                                   rustfmt.toml's style
#   2. cargo clippy --all-targets -- -D warnings           the lint set of Cargo.toml's [lints], natively
#   3. cargo clippy --lib --target wasm32-unknown-unknown  the browser build type-checks and lints clean
#   4. ruff check training                                 training/pyproject.toml's [tool.ruff] set
#
# The wasm check shares web/build.sh's target dir and RUSTFLAGS, so neither invalidates the other's
# cache. Environment: CI=true adds --locked; SCENEWALK_VENV as in install-deps.sh.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
export PATH="$HOME/.cargo/bin:$PATH"

locked=()
if [ "${CI:-false}" = true ] || [ "${CI:-}" = 1 ]; then locked=(--locked); fi

step() { printf 'scripts/check.sh: %s\n' "$*" >&2; }

step "cargo fmt --check"
cargo fmt --check

step "cargo clippy --all-targets -- -D warnings"
cargo clippy --all-targets "${locked[@]}" -- -D warnings

step "cargo clippy --lib --target wasm32-unknown-unknown -- -D warnings"
env -u CARGO_ENCODED_RUSTFLAGS RUSTFLAGS="-C target-feature=+simd128" \
  CARGO_TARGET_DIR="${SCENEWALK_WASM_TARGET_DIR:-$root/target/wasm}" \
  cargo clippy --lib --target wasm32-unknown-unknown "${locked[@]}" -- -D warnings

venv="${SCENEWALK_VENV:-$root/.venv}"
step "ruff check training"
"$venv/bin/ruff" check training

step "ok"
