#!/usr/bin/env bash
# The checks that keep the code as it is, run first by scripts/test.sh (and so by CI); any finding fails:
#
#   1. cargo fmt --check                                   rustfmt.toml's style
#   2. cargo clippy --all-targets -- -D warnings           the lint set of Cargo.toml's [lints], natively
#   3. ruff check training                                 training/pyproject.toml's [tool.ruff] set
#
# The wasm32 code is held warning-free by web/build.sh (its build denies warnings): a wasm32 clippy
# of its own re-checked every dependency for that target and cost a cold CI run about 4 minutes.
# Environment: CI=true adds --locked; SCENEWALK_VENV as in install-deps.sh.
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

venv="${SCENEWALK_VENV:-$root/.venv}"
step "ruff check training"
"$venv/bin/ruff" check training

step "ok"
