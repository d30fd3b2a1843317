#!/usr/bin/env bash
# One-time set-up on Debian/Ubuntu: system packages, then a virtual environment with svlight.
# Idempotent: re-running it only installs what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

need_apt=()
command -v python3 >/dev/null || need_apt+=(python3 python3-venv python3-pip)
python3 -c "import venv, ensurepip" 2>/dev/null || need_apt+=(python3-venv)
# Mitsuba's LLVM backend needs libLLVM >= 16 (Debian 12 ships 14/15, which abort with "Cannot select ... fmaximum").
ldconfig -p 2>/dev/null | grep -qE "libLLVM(-|\.so\.)(1[6-9]|2[0-9])" || need_apt+=(libllvm19)
# Headless Chromium renders the QA report in the tests.
command -v chromium >/dev/null || need_apt+=(chromium)

if [ ${#need_apt[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then SUDO=""; elif command -v sudo >/dev/null; then SUDO="sudo"; else SUDO="none"; fi
  if [ "$SUDO" = none ]; then
    echo "svlight setup: cannot install ${need_apt[*]} (not root, no sudo)." >&2
    echo "  Without libllvm19 svlight falls back to Mitsuba's slower scalar_rgb variant (with a warning)." >&2
  else
    $SUDO apt-get update -qq || true
    for pkg in "${need_apt[@]}"; do
      DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "$pkg" >/dev/null \
        || echo "svlight setup: could not install $pkg; continuing (see README: Troubleshooting)" >&2
    done
  fi
fi

# Reuse packages already on the machine (mitsuba, torch, ...), install the rest into .venv.
if [ ! -x .venv/bin/python ]; then
  python3 -m venv --system-site-packages .venv
fi
# torch is pinned to the CPU build that 'pip install torch==2.13.0' takes; an unpinned torch pulls CUDA.
.venv/bin/python -m pip install -q --disable-pip-version-check -e ".[train,test]"
