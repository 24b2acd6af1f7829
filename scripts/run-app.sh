#!/usr/bin/env bash
# Runs the native app (the README's run command): installs the run-time libraries if they are missing
# (Vulkan/EGL/X11/Wayland client libraries, lavapipe for machines without a GPU), then
#   cargo run --release -- ARGS...
# With no ARGS it opens the GUI; ARGS are the CLI's (e.g. `generate --scene room.glb ...`).
# No display (neither DISPLAY nor WAYLAND_DISPLAY) and GUI mode: runs under a virtual X server (xvfb-run)
# when SCENEWALK_XVFB=1, otherwise says how to get one.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
export PATH="$HOME/.cargo/bin:$PATH"

scripts/install-deps.sh --runtime
command -v cargo >/dev/null || { echo "run-app.sh: cargo not found: install Rust (https://rustup.rs)" >&2; exit 1; }

if [ -z "${XDG_RUNTIME_DIR:-}" ] || [ ! -w "${XDG_RUNTIME_DIR}" ]; then
  XDG_RUNTIME_DIR="/tmp/scenewalk-xdg-$(id -u)"
  export XDG_RUNTIME_DIR
  mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
fi

if [ $# -eq 0 ] && [ -z "${DISPLAY:-}" ] && [ -z "${WAYLAND_DISPLAY:-}" ]; then
  if [ "${SCENEWALK_XVFB:-0}" = 1 ] && command -v xvfb-run >/dev/null; then
    exec xvfb-run -a -s "-screen 0 1280x800x24" cargo run --release
  fi
  echo "run-app.sh: no display (DISPLAY / WAYLAND_DISPLAY unset): the GUI needs one." >&2
  echo "  SCENEWALK_XVFB=1 scripts/run-app.sh runs it on a virtual X server (apt-get install xvfb xauth)." >&2
  exit 1
fi
exec cargo run --release -- "$@"
