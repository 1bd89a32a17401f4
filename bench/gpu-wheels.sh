#!/usr/bin/env bash
# Download (and where needed build) the wheels that bench/gpu.sh installs OFFLINE on a GPU
# machine that reaches no package registry: CPython 3.12, manylinux x86_64.
#
#   bench/gpu-wheels.sh [--dest DIR] [--python PY3.12] [--no-vkfft] [--selftest [DIR]]
#   bench/gpu-wheels.sh --print-requirements     (the list below, then exit: nothing fetched)
#
# Run it on a machine that reaches PyPI. It writes DIR (default bench/wheels/, ignored by git):
#   *.whl             clrough's runtime needs for the GPU check, pytest, its build-system's (setuptools)
#                     (so that `pip install --no-build-isolation -e .` works offline), pip,
#                     and pyvkfft when it can be had (below)
#   requirements.txt  the names bench/gpu.sh installs (one a line)
#   PYVKFFT           "included <wheel>" or "left out: <why>"; bench/gpu.sh reads it
#   MANIFEST.txt      the date, each wheel and its size, the total
# Left out on purpose: numpy (the GPU machine's python3 has it), pocl-binary-distribution (a
# CPU OpenCL driver: not needed on a GPU machine) and the dependencies that the GPU check does
# not import (distributed: sweeps; matplotlib: figures). The folder must stay under 60 MiB
# (it travels with the repository, 64 MiB at most in all): the script fails if it does not.
#
# pyvkfft: PyPI has an sdist only (checked 2025.1.1). If no cp312 manylinux wheel is found,
# the script builds one with a Python 3.12 found here (--python, python3.12 on PATH, uv, or
# pyenv's versions), with the OpenCL backend only (VKFFT_BACKEND=opencl), against the OpenCL
# headers and loader (Debian: ocl-icd-opencl-dev), then `auditwheel repair` copies the OpenCL
# ICD loader into the wheel, so it needs no libOpenCL.so.1 on the GPU machine. If that is not
# possible the script SAYS pyvkfft is left out (and bench/gpu.sh then runs with the scipy FFT).
#
# --selftest DIR also downloads numpy and pocl-binary-distribution for CPython 3.12 into DIR
# (default bench/wheels-selftest/, ignored by git, NOT carried): what bench/gpu.sh --pocl
# needs to run the same offline install against PoCL's CPU device on a machine without a GPU.
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
DEST="$ROOT/bench/wheels"
PY312=""
VKFFT=true
SELFTEST=""
PRINT_ONLY=false
MAX_MIB=60
PYVKFFT_VERSION="2025.1.1"

usage() { awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "$0"; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --dest) DEST="$(realpath -m "$2")"; shift 2 ;;
    --python) PY312="$2"; shift 2 ;;
    --no-vkfft) VKFFT=false; shift ;;
    --selftest)
      if [[ $# -gt 1 && "$2" != --* ]]; then SELFTEST="$(realpath -m "$2")"; shift 2
      else SELFTEST="$ROOT/bench/wheels-selftest"; shift; fi ;;
    --print-requirements) PRINT_ONLY=true; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "gpu-wheels.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done

say() { printf '== %s\n' "$*"; }
HOSTPY="$(command -v python3)"
# The target: CPython 3.12 on manylinux x86_64. pip matches each manylinux_2_N tag exactly,
# so name the common ones.
TARGET=(--only-binary=:all: --python-version 3.12 --implementation cp --abi cp312 --abi abi3
        --abi none --platform manylinux2014_x86_64 --platform manylinux_2_17_x86_64
        --platform manylinux_2_24_x86_64 --platform manylinux_2_27_x86_64
        --platform manylinux_2_28_x86_64 --platform manylinux_2_31_x86_64
        --platform manylinux_2_34_x86_64 --platform manylinux_2_35_x86_64
        --platform manylinux1_x86_64)

WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT

# 1. The requirement list: clrough's dependencies from pyproject.toml, less those left out
#    above, plus pytest and the build backend.
"$HOSTPY" - "$ROOT/pyproject.toml" "$WORK/requirements.txt" <<'EOF'
import re, sys, tomllib
project = tomllib.load(open(sys.argv[1], "rb"))
LEFT_OUT = {"numpy": "present on the GPU machine",
            "pocl-binary-distribution": "a CPU OpenCL driver, not needed on a GPU machine",
            "distributed": "sweeps only, not imported by the GPU check",
            "matplotlib": "figures only, not imported by the GPU check"}
keep = []
for req in project["project"]["dependencies"]:
    name = re.match(r"[A-Za-z0-9_.-]+", req)[0].lower()
    if name in LEFT_OUT:
        print(f"   left out: {req} ({LEFT_OUT[name]})", file=sys.stderr)
    else:
        keep.append(req.split(";")[0].strip())
build = project["build-system"]["requires"]
keep += ["pytest>=7"] + build
open(sys.argv[2], "w").write("\n".join(keep) + "\n")
print("   requirements: " + ", ".join(keep), file=sys.stderr)
EOF
if $PRINT_ONLY; then cat "$WORK/requirements.txt"; exit 0; fi
rm -rf "$DEST"
mkdir -p "$DEST"
cp "$WORK/requirements.txt" "$DEST/requirements.txt"

# 2. Their wheels, with every dependency they pull in (numpy deleted after: it is there).
say "downloading wheels for CPython 3.12 manylinux x86_64 into $DEST"
"$HOSTPY" -m pip download -q --disable-pip-version-check "${TARGET[@]}" -d "$DEST" \
  -r "$DEST/requirements.txt"
rm -f "$DEST"/numpy-*.whl
# pip itself: bench/gpu.sh makes its venv --without-pip (a base Python without ensurepip, as
# Debian's and Ubuntu's are without python3-venv, cannot make one with pip) and runs pip from
# this wheel to install pip into it.
"$HOSTPY" -m pip download -q --disable-pip-version-check --no-deps "${TARGET[@]}" -d "$DEST" pip

# 3. pyvkfft: a wheel from PyPI if one exists for cp312, else build one, else say so.
pyvkfft_note() { echo "$1" > "$DEST/PYVKFFT"; say "pyvkfft: $1"; }

find_py312() {
  local c
  for c in "$PY312" "$(command -v python3.12 || true)" \
           "$(command -v uv >/dev/null && uv python find 3.12 2>/dev/null || true)" \
           /root/.pyenv/versions/3.12*/bin/python3.12 "$HOME"/.pyenv/versions/3.12*/bin/python3.12; do
    [[ -n "$c" && -x "$c" ]] || continue
    if "$c" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 12))' 2>/dev/null; then
      echo "$c"; return 0
    fi
  done
  return 1
}

build_pyvkfft() {
  local py="$1" venv="$WORK/build-venv"
  # headers and loader to compile and link the OpenCL backend against
  if ! printf '#include <CL/cl.h>\n' | cc -fsyntax-only -x c - 2>/dev/null; then
    pyvkfft_note "left out: no OpenCL headers to build it (Debian: apt-get install ocl-icd-opencl-dev)"
    return 1
  fi
  say "building pyvkfft $PYVKFFT_VERSION with $py ($("$py" --version)), OpenCL backend only"
  "$py" -m venv "$venv"
  "$venv/bin/pip" install -q --disable-pip-version-check auditwheel patchelf
  mkdir -p "$WORK/raw" "$WORK/fixed"
  if ! VKFFT_BACKEND=opencl "$venv/bin/pip" wheel -q --disable-pip-version-check --no-deps \
      -w "$WORK/raw" "pyvkfft==$PYVKFFT_VERSION" >"$WORK/build.log" 2>&1; then
    tail -20 "$WORK/build.log"
    pyvkfft_note "left out: building it from the sdist failed (log above)"
    return 1
  fi
  # Copy libOpenCL.so.1 (the ICD loader) into the wheel: the GPU machine need not have one.
  if ! PATH="$venv/bin:$PATH" "$venv/bin/auditwheel" repair -w "$WORK/fixed" "$WORK"/raw/pyvkfft-*.whl \
      >"$WORK/repair.log" 2>&1; then
    tail -20 "$WORK/repair.log"
    pyvkfft_note "left out: auditwheel could not make a manylinux wheel of it (log above)"
    return 1
  fi
  grep -E "^(INFO:auditwheel.*)?(Fixed-up|Wheel is eligible)" "$WORK/repair.log" | sed 's/^/   /' || true
  cp "$WORK"/fixed/pyvkfft-*.whl "$DEST/"
  pyvkfft_note "included $(basename "$WORK"/fixed/pyvkfft-*.whl) (built here from the sdist, OpenCL backend, ICD loader bundled)"
}

if ! $VKFFT; then
  pyvkfft_note "left out: --no-vkfft"
elif "$HOSTPY" -m pip download -q --disable-pip-version-check --no-deps "${TARGET[@]}" \
    -d "$WORK/pv" "pyvkfft==$PYVKFFT_VERSION" >/dev/null 2>&1; then
  cp "$WORK"/pv/pyvkfft-*.whl "$DEST/"
  pyvkfft_note "included $(basename "$WORK"/pv/pyvkfft-*.whl) (a binary wheel from PyPI)"
else
  say "pyvkfft: PyPI has no CPython 3.12 manylinux wheel of $PYVKFFT_VERSION (sdist only)"
  if py="$(find_py312)"; then
    build_pyvkfft "$py" || true
  else
    pyvkfft_note "left out: PyPI has only its sdist and no Python 3.12 is here to build a wheel (--python)"
  fi
fi
if [[ "$(cat "$DEST/PYVKFFT")" == included* ]]; then
  echo "pyvkfft" >> "$DEST/requirements.txt"
fi

# 4. What is there, and the size check.
total=$(du -cb "$DEST"/*.whl | tail -1 | cut -f1)
{
  echo "# bench/gpu-wheels.sh, $(date -u +%Y-%m-%dT%H:%M:%SZ): wheels for CPython 3.12 manylinux x86_64"
  echo "# pyvkfft: $(cat "$DEST/PYVKFFT")"
  (cd "$DEST" && for w in *.whl; do printf '%10d  %s\n' "$(stat -c %s "$w")" "$w"; done)
  awk -v t="$total" 'BEGIN { printf "%10d  total bytes (%.1f MiB)\n", t, t / 1048576 }'
} > "$DEST/MANIFEST.txt"
sed 's/^/   /' "$DEST/MANIFEST.txt"
mib=$(( (total + 1048575) / 1048576 ))
if (( mib > MAX_MIB )); then
  echo "gpu-wheels.sh: FAILED: $DEST holds ${mib} MiB of wheels, over the ${MAX_MIB} MiB that can travel" >&2
  exit 1
fi
say "wheel folder ready: $DEST ($(du -sh "$DEST" | cut -f1)); carry it to the GPU machine with the repository"

# 5. Optional: numpy and PoCL for the CPU self-test of the same offline install.
if [[ -n "$SELFTEST" ]]; then
  rm -rf "$SELFTEST"; mkdir -p "$SELFTEST"
  say "self-test wheels (numpy, pocl-binary-distribution) into $SELFTEST (not for the GPU machine)"
  "$HOSTPY" -m pip download -q --disable-pip-version-check --no-deps "${TARGET[@]}" \
    -d "$SELFTEST" numpy pocl-binary-distribution
  (cd "$SELFTEST" && du -h -- *.whl | sed 's/^/   /')
fi
