#!/usr/bin/env bash
# Create .venv in the checkout and install tisph with PETSc/petsc4py, taichi and the rest.
# Idempotent: a second run with everything in place only checks and returns in seconds.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
VENV="${VENV:-$ROOT/.venv}"
PY="${PYTHON:-python3}"
PETSC_VERSION="3.26.1"
DEB_PKGS="libopenblas-dev libopenmpi-dev openmpi-bin patchelf"

# 1. Debian packages PETSc needs (BLAS/LAPACK, MPI, patchelf)
missing=""
if command -v dpkg-query >/dev/null 2>&1; then
  for p in $DEB_PKGS; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
  done
fi
if [ -n "$missing" ]; then
  if [ "$(id -u)" = "0" ]; then
    echo "[setup] installing Debian packages:$missing"
    DEBIAN_FRONTEND=noninteractive apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $missing >/dev/null
  else
    echo "[setup] missing Debian packages:$missing"
    echo "[setup] run: sudo apt-get install -y$missing   and then this script again"
    exit 1
  fi
fi

# 2. virtual environment
if [ ! -x "$VENV/bin/python" ]; then
  echo "[setup] creating $VENV"
  "$PY" -m venv "$VENV"
fi
VPY="$VENV/bin/python"
# pip's notes about absent local find-links folders are noise here; real errors still stop the script
pipq() { "$VPY" -m pip install -q --disable-pip-version-check "$@" 2>&1 | { grep -v "is ignored: it is neither a file nor a directory" || true; }; }

have() { "$VPY" - "$@" <<'PYEOF' 2>/dev/null
import sys, importlib.metadata as md
for spec in sys.argv[1:]:
    name, _, ver = spec.partition("==")
    try:
        v = md.version(name)
    except md.PackageNotFoundError:
        sys.exit(1)
    if ver and v != ver:
        sys.exit(1)
PYEOF
}

# 3. build prerequisites, then PETSc and petsc4py (PETSc builds from source, ~8 min once; pip's wheel cache after)
if ! have setuptools wheel cython numpy; then
  echo "[setup] installing build prerequisites"
  pipq setuptools wheel cython "numpy>=1.24,<3" patchelf
fi
export PETSC_CONFIGURE_OPTIONS="${PETSC_CONFIGURE_OPTIONS:---with-debugging=0 --with-fc=0 --with-blaslapack-lib=-lopenblas}"
if ! have "petsc==$PETSC_VERSION"; then
  echo "[setup] building PETSc $PETSC_VERSION (first time about 8 minutes; cached afterwards)"
  pipq --no-build-isolation "petsc==$PETSC_VERSION"
fi
if ! have "petsc4py==$PETSC_VERSION" mpi4py; then
  echo "[setup] building petsc4py $PETSC_VERSION and mpi4py"
  pipq --no-build-isolation "petsc4py==$PETSC_VERSION" mpi4py
fi

# 4. tisph itself (editable) with its runtime and test dependencies
if ! have tisph taichi h5py meshio matplotlib pytest pytest-xdist scipy libigl; then
  echo "[setup] installing tisph and its dependencies"
  pipq --no-build-isolation -e ".[test]"
fi
# 5. optional: Okada (1985) DC3D for Level-0 fault sources (needs gfortran; its tests skip without it)
if ! have okada-wrapper && command -v gfortran >/dev/null 2>&1; then
  echo "[setup] installing okada-wrapper (optional)"
  "$VPY" -m pip install -q --disable-pip-version-check "okada-wrapper>=24.6" >/dev/null 2>&1 \
    || echo "[setup] okada-wrapper did not build; Okada sources and their tests are skipped"
fi
echo "[setup] environment ready: $VENV"
