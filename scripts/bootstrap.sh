#!/usr/bin/env bash
# Set up everything the product needs on a fresh machine: system libraries for headless MuJoCo
# rendering (Mesa EGL) and video (FFmpeg), then .venv with the pinned Python dependencies.
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON=${PYTHON:-python3.12}
VENV=${VENV:-.venv}

need_apt=()
ldconfig -p | grep -q 'libEGL.so.1' || need_apt+=(libegl1 libegl-mesa0 libgl1 libgles2)
ldconfig -p | grep -q 'libavcodec.so' || need_apt+=(ffmpeg)
if [ ${#need_apt[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "[bootstrap] installing system packages: ${need_apt[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need_apt[@]}" >/dev/null
  else
    echo "[bootstrap] missing system packages (${need_apt[*]}); install them with apt-get as root" >&2
  fi
fi

if [ ! -x "$VENV/bin/python" ]; then
  echo "[bootstrap] creating $VENV with $($PYTHON --version)"
  "$PYTHON" -m venv "$VENV"
  "$VENV/bin/pip" install -q --upgrade "pip==26.3" "setuptools==81.0.0" "wheel==0.48.0"
fi
echo "[bootstrap] installing tactic (editable) with pinned dependencies"
"$VENV/bin/pip" install -q -c constraints.txt -e ".[dev]"
touch "$VENV/.installed"
