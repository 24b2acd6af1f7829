#!/usr/bin/env bash
# Installs what scenewalk needs to build, test and run, on Debian 12 (run as root, or with sudo).
# Idempotent: what is already there is skipped, so a second run takes about a second.
#
#   scripts/install-deps.sh             everything: apt packages, the wasm32 target, wasm-bindgen-cli at the
#                                       version of Cargo.lock, npm packages of web/, Python deps of training/
#   scripts/install-deps.sh --runtime   only the apt packages the native app needs to run (scripts/run-app.sh)
#
# Needs Rust (cargo, rustup) already installed; reaches only Debian's apt mirrors and the crates.io, npm and
# PyPI registries. Environment: SCENEWALK_VENV (Python venv for training/, default <repo>/.venv).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
mode=all
case "${1:-}" in
  "") ;;
  --runtime) mode=runtime ;;
  -h | --help) sed -n '2,11p' "$0"; exit 0 ;;
  *) echo "install-deps.sh: unknown argument $1" >&2; exit 2 ;;
esac

log() { printf 'install-deps: %s\n' "$*" >&2; }
die() { log "error: $*"; exit 1; }

export PATH="$HOME/.cargo/bin:$PATH"

# --- Debian packages -------------------------------------------------------------------------------
# What the native app loads at run time (winit/wgpu dlopen these): Vulkan (lavapipe on machines without
# a GPU), EGL/GLES, X11 and Wayland client libraries, a font.
runtime_pkgs=(
  mesa-vulkan-drivers libvulkan1 libegl1 libegl-mesa0 libgl1-mesa-dri libgles2
  libxkbcommon-x11-0 libxkbcommon0 libwayland-client0 libwayland-egl1 libx11-xcb1 libxcursor1 libxrandr2
  libxi6 fonts-dejavu-core ca-certificates
)
# Building and testing: a C toolchain for cargo (linker, build scripts), a virtual X server and
# screenshot tools for window tests, Chromium for the browser test, Node for the web tools.
build_pkgs=(
  build-essential pkg-config git xvfb xauth imagemagick xdotool chromium
)

apt_install() {
  local missing=() p
  for p in "$@"; do
    if [ "$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)" != installed ]; then
      missing+=("$p")
    fi
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  command -v apt-get >/dev/null || die "apt-get not found: install by hand: ${missing[*]}"
  local sudo=()
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || die "not root and no sudo: install by hand: ${missing[*]}"
    sudo=(sudo)
  fi
  log "apt-get install ${missing[*]}"
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

if [ "$mode" = runtime ]; then
  apt_install "${runtime_pkgs[@]}"
  exit 0
fi

pkgs=("${runtime_pkgs[@]}" "${build_pkgs[@]}")
# Node >= 18 (playwright-core and node --test): Debian's nodejs unless a node is already installed.
node_major="$(node -p 'process.versions.node.split(".")[0]' 2>/dev/null || echo 0)"
if [ "$node_major" -lt 18 ]; then pkgs+=(nodejs); fi
if ! command -v npm >/dev/null; then pkgs+=(npm); fi
# Python for training/ (venv + pip), only once the package exists.
if [ -f "$root/training/pyproject.toml" ] && ! python3 -c 'import venv, ensurepip' 2>/dev/null; then
  pkgs+=(python3 python3-venv python3-pip)
fi
apt_install "${pkgs[@]}"

# --- Rust: the wasm32 target and wasm-bindgen-cli ---------------------------------------------------
command -v cargo >/dev/null || die "cargo not found: install Rust (https://rustup.rs) first"
if command -v rustup >/dev/null; then
  if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
    log "rustup target add wasm32-unknown-unknown"
    rustup target add wasm32-unknown-unknown
  fi
elif [ ! -d "$(rustc --print sysroot)/lib/rustlib/wasm32-unknown-unknown" ]; then
  die "no rustup and no wasm32-unknown-unknown target in $(rustc --print sysroot)"
fi

# wasm-bindgen-cli must be exactly the wasm-bindgen crate's version in Cargo.lock. Without --locked:
# its own lockfile wants crate versions the registry mirror may lack.
wb_want="$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' "$root/Cargo.lock")"
[ -n "$wb_want" ] || die "no wasm-bindgen package in $root/Cargo.lock"
wb_have="$(wasm-bindgen --version 2>/dev/null | awk '{ print $2 }' || true)"
if [ "$wb_have" != "$wb_want" ]; then
  log "cargo install wasm-bindgen-cli --version $wb_want (have: ${wb_have:-none}; takes 4-7 min on 2 cores)"
  # A lighter release profile: the tool runs for seconds per build, its compile took 7 minutes.
  CARGO_PROFILE_RELEASE_LTO=false CARGO_PROFILE_RELEASE_CODEGEN_UNITS=16 CARGO_PROFILE_RELEASE_OPT_LEVEL=1 \
    cargo install wasm-bindgen-cli --version "$wb_want" --force
fi

# --- npm packages of web/ ---------------------------------------------------------------------------
# `npm ci` when node_modules is missing or was installed from another package-lock.json.
lock="$root/web/package-lock.json"
stamp="$root/web/node_modules/.scenewalk-lock.sha256"
lock_sum="$(sha256sum "$lock" | awk '{ print $1 }')"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$lock_sum" ]; then
  log "npm ci (web/)"
  (cd "$root/web" && npm ci --no-audit --no-fund --loglevel=error)
  echo "$lock_sum" >"$stamp"
fi

# --- Python deps of training/ -----------------------------------------------------------------------
# PYTHON DEPS GO HERE. Once training/pyproject.toml exists: a venv (Debian's system Python refuses
# `pip install`, PEP 668) with `pip install -e training[test]`, redone when pyproject.toml changes.
if [ -f "$root/training/pyproject.toml" ]; then
  venv="${SCENEWALK_VENV:-$root/.venv}"
  [ -x "$venv/bin/python" ] || { log "python3 -m venv $venv"; python3 -m venv "$venv"; }
  py_stamp="$venv/.scenewalk-training.sha256"
  py_sum="$(sha256sum "$root/training/pyproject.toml" | awk '{ print $1 }')"
  if [ ! -f "$py_stamp" ] || [ "$(cat "$py_stamp")" != "$py_sum" ]; then
    log "pip install -e training[test] (into $venv)"
    "$venv/bin/python" -m pip install --quiet --upgrade pip
    "$venv/bin/python" -m pip install --quiet -e "$root/training[test]"
    echo "$py_sum" >"$py_stamp"
  fi
fi

log "ok"
