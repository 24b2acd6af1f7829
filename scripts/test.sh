#!/usr/bin/env bash
# THE test command: installs what is missing, then runs every test of the project.
#
#   1. scripts/install-deps.sh     apt packages, wasm32 target, wasm-bindgen-cli, npm ci, Python deps
#   2. scripts/check.sh            fmt --check, clippy -D warnings, ruff on training/
#   3. cargo test                  all Rust tests (dev profile, target/), on lavapipe: WGPU_BACKEND=vulkan
#   4. web/build.sh                the wasm site (release, its own target dir target/wasm)
#   5. node --test web/tests/      headless Chromium: WebGL2 app run + WebGPU kernel self-test
#   6. pytest training/            when training/ exists
#
# Nothing is built twice: no native release build here, and the wasm build's own target dir keeps its
# RUSTFLAGS from invalidating the native cache. A step that fails does not stop the steps that do not
# depend on it; the exit status is non-zero if any step failed. The last line is the summary.
#
# Environment: CI=true (set by CI systems): cargo --locked, no colours. SCENEWALK_SKIP="web pytest"
# (space-separated step names: check cargo web browser pytest) skips steps and says so in the summary.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
export PATH="$HOME/.cargo/bin:$PATH"

ci="${CI:-false}"
cargo_flags=()
if [ "$ci" = true ] || [ "$ci" = 1 ]; then
  ci=true
  cargo_flags+=(--locked)
  export CARGO_TERM_COLOR=never NO_COLOR=1 CARGO_INCREMENTAL=0
fi
export RUST_BACKTRACE="${RUST_BACKTRACE:-1}"

# Headless GPU: lavapipe through Vulkan, a private runtime dir (silences Mesa's XDG_RUNTIME_DIR warnings).
export WGPU_BACKEND="${WGPU_BACKEND:-vulkan}"
if [ -z "${XDG_RUNTIME_DIR:-}" ] || [ ! -w "${XDG_RUNTIME_DIR}" ]; then
  XDG_RUNTIME_DIR="/tmp/scenewalk-xdg-$(id -u)"
  export XDG_RUNTIME_DIR
fi
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"

t_start=$SECONDS
results=()
failed=0
xvfb_pid=""
# shellcheck disable=SC2317  # called by the EXIT trap
cleanup() {
  if [ -n "$xvfb_pid" ]; then kill "$xvfb_pid" 2>/dev/null || true; fi
}
trap cleanup EXIT

banner() { printf '\n==== scripts/test.sh: %s ====\n' "$*" >&2; }
skipped() { [[ " ${SCENEWALK_SKIP:-} " == *" $1 "* ]]; }

# run_step NAME CMD...: runs CMD, records "NAME ok|FAIL (N s)".
run_step() {
  local name="$1" t0=$SECONDS rc=0
  shift
  if skipped "$name"; then
    results+=("$name skipped (SCENEWALK_SKIP)")
    return 0
  fi
  banner "$name: $*"
  "$@" || rc=$?
  if [ "$rc" -eq 0 ]; then
    results+=("$name ok ($((SECONDS - t0)) s)")
  else
    results+=("$name FAIL (exit $rc, $((SECONDS - t0)) s)")
    failed=1
  fi
  return "$rc"
}

summary() {
  local verdict=PASS joined
  joined="$(printf '%s; ' "${results[@]}")"
  [ "$failed" -eq 0 ] || verdict=FAIL
  printf '\n' >&2
  printf 'scripts/test.sh: %s in %d s: %s\n' "$verdict" "$((SECONDS - t_start))" "${joined%; }"
}

banner "install-deps"
if ! scripts/install-deps.sh; then
  results+=("install-deps FAIL")
  failed=1
  summary
  exit 1
fi
results+=("install-deps ok ($((SECONDS - t_start)) s)")

# A virtual X display for tests that open a window, unless one is there already.
if [ -z "${DISPLAY:-}" ] && [ -z "${WAYLAND_DISPLAY:-}" ] && command -v Xvfb >/dev/null; then
  n=99
  while [ -e "/tmp/.X11-unix/X$n" ] || [ -e "/tmp/.X$n-lock" ]; do n=$((n + 1)); done
  Xvfb ":$n" -screen 0 1280x800x24 -nolisten tcp >/dev/null 2>&1 &
  xvfb_pid=$!
  export DISPLAY=":$n"
fi

run_step check scripts/check.sh || true
run_step cargo cargo test --no-fail-fast "${cargo_flags[@]}" || true

web_ok=0
run_step web web/build.sh && web_ok=1
if [ "$web_ok" -eq 1 ]; then
  run_step browser node --test web/tests/*.test.mjs || true
elif ! skipped browser; then
  results+=("browser not run (web build failed or skipped)")
  skipped web || failed=1
fi

if [ -d training ] && [ -f training/pyproject.toml ]; then
  py="${SCENEWALK_VENV:-$root/.venv}/bin/python"
  [ -x "$py" ] || py=python3
  run_step pytest "$py" -m pytest -q training || true
else
  results+=("pytest not run (no training/pyproject.toml yet)")
fi

summary
exit "$failed"
