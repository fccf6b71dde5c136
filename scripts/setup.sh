#!/usr/bin/env bash
# Installs what a fresh Debian 12 machine lacks to build mctspo: MuJoCo 2.2.2, libclang
# (for bindgen) and Box2D 2.4.1; for the frames (docs/design.md §1, render/), EGL with
# Mesa's software rasterizer (libEGL and the GL dispatch MuJoCo's renderer loads) and
# ffmpeg (`mctspo video --out X.mp4`); and Python's venv and pip (for the Python
# package) when python3 cannot make a virtualenv. Safe to run again; it installs only
# what is missing.
set -euo pipefail
pkgs=(libmujoco-dev libclang-dev libbox2d-dev libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri ffmpeg)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
# Debian's python3 makes virtualenvs only with python3-venv (a python3 of another
# origin, pyenv's say, brings its own).
if ! python3 -c 'import ensurepip, venv' 2>/dev/null; then
  missing+=(python3-venv python3-pip)
fi
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -eq 0 ]; then sudo=(); else sudo=(sudo); fi
  echo "setup: installing ${missing[*]}" >&2
  "${sudo[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
command -v cargo >/dev/null || { echo "setup: cargo not found; install Rust (rustup) first" >&2; exit 1; }
