#!/usr/bin/env bash
# Installs what shoal needs on a Debian machine (as root) and builds the Python package.
# Idempotent: packages already there are not fetched again, and the build is incremental.
#
#   .ci/setup.sh            Debian build tools, Python packages, `pip install .` of shoal
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

PYTHON=${PYTHON:-python3}
apt_packages=(cmake g++ ninja-build libglm-dev)
missing=()
for p in "${apt_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${missing[*]}"
  apt-get update -q
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# Python side: the build backend and test tools, then shoal itself (no build isolation, so a
# rebuild reuses build/ and needs no download).
if ! "$PYTHON" -c "import numpy, pytest, hypothesis, matplotlib, scikit_build_core, pybind11" 2>/dev/null; then
  echo "setup: installing Python packages"
  "$PYTHON" -m pip install -q --root-user-action=ignore "numpy>=1.21" "pytest>=7" "hypothesis>=6" "matplotlib>=3.5" \
    "scikit-build-core>=0.8" "pybind11>=2.12"
fi
echo "setup: building shoal"
"$PYTHON" -m pip install -q --root-user-action=ignore --no-build-isolation --no-deps .
"$PYTHON" -c "import shoal; print('setup: shoal', shoal.__version__, 'ready in', shoal.__file__)"
