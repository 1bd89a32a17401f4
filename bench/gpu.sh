#!/usr/bin/env bash
# clrough's GPU check (issue 12): one command, under 8 minutes, on a GPU machine that reaches no
# package registry. docs/gpu.md says what each step does and what it writes.
#
#   bench/gpu.sh [--device SPEC] [--quick] [--install wheels|registry|none] [--wheels DIR]
#                [--extra-wheels DIR] [--python PY] [--venv DIR] [--pocl] [--out DIR]
#                [--budget SECONDS] [--large-max-memory SIZE] [--only STEP,...] [--discover-only]
#
# Steps:
#   1. discover   find the NVIDIA OpenCL driver (libnvidia-opencl.so.1); if no ICD file in
#                 /etc/OpenCL/vendors names it, write one into a temporary folder and point
#                 OCL_ICD_VENDORS at it; print what was found
#   2. install    a venv (--system-site-packages: numpy is there) with clrough's needs
#      platforms  a clinfo-like list through pyopencl; the device clrough picks for --device
#   3. tests      the exactness tests of tests/test_scan.py, test_tilt.py, test_surface.py and
#                 test_stream.py, each scan test in both kernel shapes
#      throughput bench/throughput.py
#      scan       bench/scan.py (pruned and brute force)
#      large      bench/large.py --L 1389
#      campaign   bench/campaign.py: paper-small, and its estimate of the paper campaign
#      methods-L* clrough simulate --scan pruned and --scan brute on the same draw, d0 and
#                 contacts compared bit for bit
# Each step runs under `timeout`, within a total budget (default 450 s). The bench JSONs go to
# $OUT if set (else bench/results/), with gpu-check.json (what step 1 found, the OpenCL list,
# each step's status, time and log tail) and gpu-check.log (this console output).
# The exit status is 0 only if the device asked for was found and every step passed.
#
# Modes (say which one you run; the record says it too):
#   --install wheels    (default) OFFLINE: pip --no-index from --wheels (default bench/wheels/,
#                       made by bench/gpu-wheels.sh for CPython 3.12 manylinux x86_64)
#   --install registry  pip from PyPI (a machine that reaches it)
#   --install none      use the existing environment --venv DIR as it is (e.g. .venv)
#   --device SPEC       the OpenCL device, a name substring or index as CLROUGH_DEVICE
#                       (default NVIDIA). `--device pthread --quick` is the CPU self-test
#                       against PoCL; with --install wheels it needs --pocl and --extra-wheels
#                       bench/wheels-selftest (bench/gpu-wheels.sh --selftest: numpy, PoCL)
#   --quick             small sizes and short limits (CPU self-test; not the GPU check);
#                       its files go to bench/results/gpu-quick/ (ignored) unless $OUT/--out
# Other options:
#   --python PY         the interpreter the venv is made from (default python3; 3.12 for wheels)
#   --venv DIR          the venv to make (default: in the work folder) or, with --install
#                       none, to use
#   --pocl              also install pocl-binary-distribution (PoCL's CPU device)
#   --extra-wheels DIR  another folder for pip --find-links (repeatable)
#   --out DIR           where the files go (default $OUT, else bench/results/)
#   --budget SECONDS    the whole check's time (default 450; 900 with --quick)
#   --large-max-memory SIZE   bench/large.py's --max-memory (default 32G)
#   --only STEP,...     only these of: install platforms tests throughput scan large campaign
#                       methods
#                       (platforms is always run)
#   --discover-only     step 1 alone, its finding in OUT/gpu-discovery.json (for the tests)
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
cd "$ROOT"

DEVICE="NVIDIA"
QUICK=false
INSTALL="wheels"
WHEELS="$ROOT/bench/wheels"
EXTRA_WHEELS=()
PYTHON="python3"
VENV=""
POCL=false
OUTDIR=""
BUDGET=""
LARGE_MAX_MEMORY="32G"
ONLY=""
DISCOVER_ONLY=false
ALL_STEPS="install platforms tests throughput scan large campaign methods"

usage() { awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "$0"; }
die_usage() { echo "gpu.sh: $*" >&2; echo "see bench/gpu.sh --help" >&2; exit 2; }
need_arg() { [[ $# -ge 2 && -n "$2" ]] || die_usage "$1 needs a value"; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --device) need_arg "$@"; DEVICE="$2"; shift 2 ;;
    --quick) QUICK=true; shift ;;
    --install) need_arg "$@"; INSTALL="$2"; shift 2 ;;
    --wheels) need_arg "$@"; WHEELS="$(realpath -m "$2")"; shift 2 ;;
    --extra-wheels) need_arg "$@"; EXTRA_WHEELS+=("$(realpath -m "$2")"); shift 2 ;;
    --python) need_arg "$@"; PYTHON="$2"; shift 2 ;;
    --venv) need_arg "$@"; VENV="$(realpath -m "$2")"; shift 2 ;;
    --pocl) POCL=true; shift ;;
    --out) need_arg "$@"; OUTDIR="$(realpath -m "$2")"; shift 2 ;;
    --budget) need_arg "$@"; BUDGET="$2"; shift 2 ;;
    --large-max-memory) need_arg "$@"; LARGE_MAX_MEMORY="$2"; shift 2 ;;
    --only) need_arg "$@"; ONLY="${2//,/ }"; shift 2 ;;
    --discover-only) DISCOVER_ONLY=true; shift ;;
    -h|--help) usage; exit 0 ;;
    *) die_usage "unknown argument $1" ;;
  esac
done
case "$INSTALL" in wheels|registry|none) ;; *) die_usage "--install must be wheels, registry or none" ;; esac
[[ "$INSTALL" == none && -z "$VENV" ]] && die_usage "--install none needs --venv DIR (an environment with clrough)"
[[ -z "$BUDGET" ]] && { $QUICK && BUDGET=900 || BUDGET=450; }
[[ "$BUDGET" =~ ^[0-9]+$ ]] || die_usage "--budget must be a whole number of seconds"
for s in $ONLY; do
  [[ " $ALL_STEPS " == *" $s "* ]] || die_usage "--only: unknown step $s (steps: $ALL_STEPS)"
done

START=$(date +%s)
export PYTHONUNBUFFERED=1
DEADLINE=$(( START + BUDGET ))
RESERVE=15      # seconds kept at the end for the record
MIN_STEP=20     # a step with less time than this left is skipped (and counts as not passed)
WORK="$(mktemp -d "${TMPDIR:-/tmp}/clrough-gpu-check.XXXXXX")"
mkdir -p "$WORK/logs"
: > "$WORK/steps.tsv"
: > "$WORK/copied.txt"
if [[ -z "$OUTDIR" ]]; then
  if [[ -n "${OUT:-}" ]]; then OUTDIR="$OUT"
  elif $QUICK; then OUTDIR="$ROOT/bench/results/gpu-quick"   # ignored by git: no quick numbers in bench/results
  else OUTDIR="$ROOT/bench/results"; fi
fi
mkdir -p "$OUTDIR"
[[ -z "$VENV" ]] && VENV="$WORK/venv"

# Everything printed also goes to $OUTDIR/gpu-check.log.
: > "$OUTDIR/gpu-check.log"
exec 3>&1 4>&2
exec > >(tee -a "$OUTDIR/gpu-check.log") 2>&1
TEE_PID=$!

# Stopped early (an error here, Ctrl-C, a TERM from an outer time limit): still record what ran.
FINISHED=false
# shellcheck disable=SC2329  # (the EXIT trap)
on_exit() {
  local rc=$?
  if ! $FINISHED && ! $DISCOVER_ONLY; then
    echo "!!! gpu.sh stopped early (exit $rc): recording what ran in $OUTDIR/gpu-check.json"
    python3 "$ROOT/bench/gpu_icd.py" record --work "$WORK" --out "$OUTDIR/gpu-check.json" \
      --stopped "$rc" || true
  fi
}
trap on_exit EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

say() { printf '\n=== %s\n' "$*"; }
note() { printf '  %s\n' "$*"; }
left() { echo $(( DEADLINE - $(date +%s) - RESERVE )); }
want() { [[ -z "$ONLY" || " $ONLY " == *" $1 "* ]]; }

# record NAME STATUS RC SECONDS LIMIT COMMAND LOG: one line of $WORK/steps.tsv
record() { printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$1" "$2" "$3" "$4" "$5" "${6//$'\t'/ }" "$7" >> "$WORK/steps.tsv"; }

# run_step NAME LIMIT COMMAND...: COMMAND under timeout (the smaller of LIMIT and the budget
# left), its output shown and kept in $WORK/logs/NAME.log; passed, failed or timed out.
run_step() {
  local name="$1" limit="$2"; shift 2
  local log="$WORK/logs/$name.log" rest
  rest=$(left)
  if (( rest < MIN_STEP )); then
    say "step $name: SKIPPED, ${rest}s left of the ${BUDGET}s budget"
    record "$name" "skipped (no time left)" "" 0 "" "$*" ""
    return 1
  fi
  (( limit > rest )) && limit=$rest
  say "step $name (limit ${limit}s): $*"
  local t0 t1 rc status
  t0=$(date +%s.%N)
  set +e
  timeout --kill-after=10 "$limit" "$@" 2>&1 | tee "$log"
  rc=${PIPESTATUS[0]}
  set -e
  t1=$(date +%s.%N)
  case "$rc" in
    0) status="passed" ;;
    124|137) status="timed out" ;;
    *) status="failed" ;;
  esac
  local secs
  secs=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }')
  echo "--- step $name: $(tr '[:lower:]' '[:upper:]' <<< "$status") (rc $rc, ${secs}s of ${limit}s)"
  record "$name" "$status" "$rc" "$secs" "$limit" "$*" "$log"
  [[ "$rc" == 0 ]]
}

not_asked() { record "$1" "skipped (not asked for)" "" 0 "" "" ""; }

# The bench scripts write bench/results/<name>-<device>.json next to themselves: run copies of
# them from $WORK/bench so that no result in the repository is overwritten, then copy what
# each wrote to $OUTDIR.
mkdir -p "$WORK/bench/results"
cp "$ROOT"/bench/*.py "$WORK/bench/"
copy_results() {
  local f
  for f in "$WORK"/bench/results/*.json; do
    [[ -e "$f" ]] || continue
    if ! grep -qxF "$(basename "$f")" "$WORK/copied.txt"; then
      cp "$f" "$OUTDIR/"
      basename "$f" >> "$WORK/copied.txt"
      note "copied $(basename "$f") to $OUTDIR"
    fi
  done
}

python3 - "$WORK/options.json" <<EOF
import json, sys
json.dump({"device": "$DEVICE", "quick": $($QUICK && echo True || echo False),
           "install": "$INSTALL", "wheels": "$WHEELS", "extra_wheels": "${EXTRA_WHEELS[*]:-}",
           "python": "$PYTHON", "venv": "$VENV", "pocl": $($POCL && echo True || echo False),
           "budget_s": $BUDGET, "large_max_memory": "$LARGE_MAX_MEMORY", "only": "$ONLY",
           "out": "$OUTDIR", "work": "$WORK", "repo": "$ROOT"}, open(sys.argv[1], "w"), indent=2)
EOF

say "clrough GPU check: device '$DEVICE', install mode '$INSTALL'$($QUICK && echo ', QUICK (CPU self-test sizes: not the GPU check)')"
note "repository $ROOT ($(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo 'no git'))"
note "work folder $WORK; results to $OUTDIR; budget ${BUDGET}s"

# ---- step 1: the NVIDIA OpenCL driver and its ICD file ---------------------------------------
# CLROUGH_GPU_LIB_DIRS (colon-separated folders: search only these), CLROUGH_GPU_NO_LDCONFIG=1
# and CLROUGH_OPENCL_VENDORS (the vendors folder to read) exist for tests/test_gpu_check.py.
say "step 1: the NVIDIA OpenCL driver (libnvidia-opencl.so.1) and ICD files"
discover=(python3 "$ROOT/bench/gpu_icd.py" discover --work "$WORK" --json "$WORK/discovery.json")
if [[ -n "${CLROUGH_GPU_LIB_DIRS:-}" ]]; then
  IFS=: read -r -a dirs <<< "$CLROUGH_GPU_LIB_DIRS"
  discover+=(--search "${dirs[@]}")
fi
[[ "${CLROUGH_GPU_NO_LDCONFIG:-0}" == 1 ]] && discover+=(--no-ldconfig)
[[ -n "${CLROUGH_OPENCL_VENDORS:-}" ]] && discover+=(--vendors "$CLROUGH_OPENCL_VENDORS")
set +e
"${discover[@]}"
discover_rc=$?
set -e
vendors=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["OCL_ICD_VENDORS"] or "")' \
  "$WORK/discovery.json" 2>/dev/null || true)
ld_add=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["LD_LIBRARY_PATH_add"] or "")' \
  "$WORK/discovery.json" 2>/dev/null || true)
if [[ -n "$vendors" ]]; then
  export OCL_ICD_VENDORS="$vendors"
  note "exported OCL_ICD_VENDORS=$OCL_ICD_VENDORS"
fi
if [[ -n "$ld_add" ]]; then
  export LD_LIBRARY_PATH="$ld_add${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  note "exported LD_LIBRARY_PATH=$LD_LIBRARY_PATH"
fi
if (( discover_rc != 0 )); then
  echo "!!! NO NVIDIA OpenCL DRIVER FOUND (libnvidia-opencl.so*): an NVIDIA device will not appear;"
  echo "!!! the check goes on with what exists, so that this is recorded, and exits nonzero."
fi

finish() {
  FINISHED=true
  say "record"
  local rc=0
  python3 "$ROOT/bench/gpu_icd.py" record --work "$WORK" --out "$OUTDIR/gpu-check.json" || rc=$?
  python3 - "$OUTDIR/gpu-check.json" <<'EOF' || true
import json, sys
r = json.load(open(sys.argv[1]))
for s in r["steps"]:
    print(f"  {s['name']:<12} {s['status']:<28} {s['seconds']:7.1f} s")
print("  OK: the device asked for was found and every step asked for passed" if r["ok"] else
      "  NOT OK:\n" + "\n".join(f"    - {p}" for p in r["problems"]))
EOF
  if [[ "$VENV" == "$WORK/venv" ]]; then rm -rf "$VENV"; fi   # the venv made for this run
  note "kept in $WORK: the step logs, the ICD folder if one was written"
  local files=(gpu-check.json gpu-check.log) f
  while read -r f; do files+=("$f"); done < "$WORK/copied.txt"
  note "total $(( $(date +%s) - START ))s; files in $OUTDIR: ${files[*]}"
  exec 1>&3 2>&4
  wait "$TEE_PID" 2>/dev/null || true
  exit "$rc"
}

if $DISCOVER_ONLY; then   # (tests/test_gpu_check.py): the discovery alone, as gpu-discovery.json
  cp "$WORK/discovery.json" "$OUTDIR/gpu-discovery.json"
  rm -f "$OUTDIR/gpu-check.log"
  exec 1>&3 2>&4
  wait "$TEE_PID" 2>/dev/null || true
  exit "$discover_rc"
fi

# ---- step 2: the environment -----------------------------------------------------------------
VPY="$VENV/bin/python"
# shellcheck disable=SC2329  # (run through `bash -c install_env` under timeout)
install_env() {
  set -euo pipefail
  local findlinks=(--no-index --find-links "$WHEELS") d reqs=()
  for d in "${EXTRA_WHEELS[@]}"; do findlinks+=(--find-links "$d"); done
  if [[ "$INSTALL" == none ]]; then
    echo "mode none: the existing environment $VENV, nothing installed"
    [[ -x "$VPY" ]] || { echo "no python at $VPY"; return 1; }
  else
    "$PYTHON" -c 'import sys; print("python", sys.version.split()[0], sys.executable)'
    if [[ "$INSTALL" == wheels ]]; then
      echo "mode wheels: OFFLINE, pip --no-index --find-links $WHEELS ${EXTRA_WHEELS[*]:-}"
      [[ -f "$WHEELS/requirements.txt" ]] || {
        echo "NO WHEELS: $WHEELS/requirements.txt is missing: run bench/gpu-wheels.sh where PyPI is reachable and carry $WHEELS"; return 1; }
      "$PYTHON" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 12))' || {
        echo "the wheels are for CPython 3.12; $PYTHON is not (use --python, or --install registry)"; return 1; }
      echo "pyvkfft: $(cat "$WHEELS/PYVKFFT" 2>/dev/null || echo 'no PYVKFFT note in the wheel folder')"
    else
      echo "mode registry: pip from PyPI"
    fi
    if [[ "$INSTALL" == wheels ]]; then
      # no ensurepip needed (Debian's and Ubuntu's Pythons lack it without python3-venv):
      # pip comes from its carried wheel
      local pipwheels=("$WHEELS"/pip-*.whl) pipwheel
      pipwheel="${pipwheels[0]}"
      [[ -f "$pipwheel" ]] || { echo "NO pip WHEEL in $WHEELS: run bench/gpu-wheels.sh again"; return 1; }
      "$PYTHON" -m venv --system-site-packages --without-pip "$VENV"
      "$VPY" "$pipwheel/pip" install -q --disable-pip-version-check --no-index \
        --ignore-installed "$pipwheel"   # into the venv, whatever pip the base Python has
      "$VPY" -m pip --version
    else
      "$PYTHON" -m venv --system-site-packages "$VENV"
    fi
    # A python3 that is itself a venv (the GPU image's is) does not pass its packages on through
    # --system-site-packages: name its site folders in a .pth file of the new venv.
    local site
    site=$("$VPY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
    "$PYTHON" -c 'import os, sys
print("\n".join(p for p in sys.path if os.path.basename(p) in ("site-packages", "dist-packages")
                and os.path.isdir(p)))' > "$site/zz-parent-environment.pth"
    echo "$PYTHON's package folders, named in $site/zz-parent-environment.pth:"
    sed 's/^/  /' "$site/zz-parent-environment.pth"
    $POCL && reqs+=(pocl-binary-distribution)
    if [[ "$INSTALL" == wheels ]]; then
      "$VPY" -m pip install --disable-pip-version-check "${findlinks[@]}" \
        -r "$WHEELS/requirements.txt" "${reqs[@]}"
      "$VPY" -m pip install --disable-pip-version-check "${findlinks[@]}" --no-deps \
        --no-build-isolation -e "$ROOT"
    else
      # the same list as the wheels' (bench/gpu-wheels.sh --print-requirements), from PyPI
      bash "$ROOT/bench/gpu-wheels.sh" --print-requirements > "$VENV/requirements.txt"
      "$VPY" -m pip install --disable-pip-version-check -r "$VENV/requirements.txt" "${reqs[@]}"
      "$VPY" -m pip install --disable-pip-version-check --no-deps --no-build-isolation -e "$ROOT"
      "$VPY" -m pip install --disable-pip-version-check pyvkfft \
        || echo "pyvkfft could NOT be installed from PyPI (it builds from its sdist): the FFT is scipy's"
    fi
  fi
  "$VPY" - <<'EOF'
import importlib, importlib.metadata
for name in ("numpy", "scipy", "pyopencl", "pytest", "clrough", "pyvkfft"):
    try:
        m = importlib.import_module(name)
        print(f"  {name} {importlib.metadata.version(name)}: {m.__file__}")
    except ImportError as exc:
        print(f"  {name}: NOT importable ({exc})")
EOF
  "$VPY" -c 'import numpy, scipy, pyopencl, pytest, clrough'
}
export -f install_env
export WHEELS INSTALL PYTHON VENV VPY POCL ROOT
export EXTRA_WHEELS_LIST="${EXTRA_WHEELS[*]:-}"

if want install; then
  # (arrays do not pass through export: install_env rebuilds EXTRA_WHEELS from the list)
  case "$INSTALL" in wheels) install_limit=150 ;; registry) install_limit=600 ;; none) install_limit=60 ;; esac
  # shellcheck disable=SC2016  # (expanded by the inner bash)
  run_step install "$install_limit" bash -c 'read -r -a EXTRA_WHEELS <<< "$EXTRA_WHEELS_LIST"; install_env' || true
else
  not_asked install
fi

# ---- the OpenCL platforms, and the device asked for ------------------------------------------
export CLROUGH_DEVICE="$DEVICE"
device_ok=false   # (listed whatever --only says: every later step depends on it)
if run_step platforms 60 "$VPY" "$ROOT/bench/gpu_icd.py" platforms --json "$WORK/platforms.json"; then
  device_ok=true
fi
if ! $device_ok; then
  echo "!!! THE DEVICE ASKED FOR (CLROUGH_DEVICE=$DEVICE) WAS NOT FOUND."
  if [[ -f "$WORK/platforms.json" ]] && python3 -c 'import json, sys; d = json.load(open(sys.argv[1])); sys.exit(not any(p["devices"] for p in d["platforms"]))' "$WORK/platforms.json"; then
    echo "!!! The steps below run on clrough's DEFAULT device instead, so that what exists is"
    echo "!!! recorded; the check exits nonzero all the same."
    unset CLROUGH_DEVICE
  else
    if [[ -f "$WORK/platforms.json" ]]; then
      echo "!!! No OpenCL device at all: the steps below are skipped; the check exits nonzero."
    else
      echo "!!! No list of OpenCL devices could be made (see the install and platforms steps):"
      echo "!!! the steps below are skipped; the check exits nonzero."
    fi
    for s in tests throughput scan large campaign methods; do
      if want "$s"; then record "$s" "skipped (no OpenCL device)" "" 0 "" "" ""; fi
    done
    finish
  fi
fi
if grep -q '"vkfft"' "$WORK/platforms.json" 2>/dev/null; then
  note "FFT: pyvkfft is importable: clrough uses VkFFT on a GPU device (scipy's FFT on a CPU device)"
else
  note "FFT: pyvkfft is NOT importable ($(cat "$WHEELS/PYVKFFT" 2>/dev/null || echo 'see the install step')): the runs use scipy's FFT on the host"
fi

# ---- step 3: the exactness tests and the benchmarks ------------------------------------------
PY_TESTS=(tests/test_scan.py tests/test_tilt.py tests/test_surface.py tests/test_stream.py)
if $QUICK; then
  TEST_SELECT="random_arrays or with_ties or signed_zero or tiny_sliders or philox or twin or fft_backends or same_seed"
  THROUGHPUT_ARGS=(--L 8 --numpy-up-to 8)
  SCAN_ARGS=(--L 20 44 --brute-positions 512 --check-positions 64 --stream-from 44 --max-memory 2G)
  LARGE_ARGS=(--L 44 --max-memory 2G)
  METHODS_L=(20)
  CAMPAIGN_ARGS=(--campaign paper-small)
  LIMITS=(tests=240 throughput=120 scan=180 large=120 campaign=120 methods=120)
else
  # test_scan.py: every test (all are exactness checks: the kernels against the numpy
  # reference, bit for bit, and the refusals); test_surface.py: the known answers and the
  # device-against-twin checks, not the three statistical ones.
  TEST_SELECT="not radial_periodogram and not gaussian_and_draws and not rq_and_lambda0"
  THROUGHPUT_ARGS=()
  SCAN_ARGS=()
  LARGE_ARGS=(--L 1389 --max-memory "$LARGE_MAX_MEMORY")
  METHODS_L=(327 1389)
  CAMPAIGN_ARGS=(--campaign paper-small)
  LIMITS=(tests=150 throughput=60 scan=100 large=80 campaign=60 methods=60)
fi
limit() {
  local kv
  for kv in "${LIMITS[@]}"; do
    if [[ "${kv%%=*}" == "$1" ]]; then echo "${kv#*=}"; fi
  done
}

if want tests; then
  run_step tests "$(limit tests)" "$VPY" -m pytest -q -p no:cacheprovider "${PY_TESTS[@]}" \
    -k "$TEST_SELECT" || true
else not_asked tests; fi

if want throughput; then
  run_step throughput "$(limit throughput)" "$VPY" "$WORK/bench/throughput.py" "${THROUGHPUT_ARGS[@]}" || true
  copy_results
else not_asked throughput; fi

if want scan; then
  run_step scan "$(limit scan)" "$VPY" "$WORK/bench/scan.py" "${SCAN_ARGS[@]}" || true
  copy_results
else not_asked scan; fi

if want large; then
  run_step large "$(limit large)" "$VPY" "$WORK/bench/large.py" "${LARGE_ARGS[@]}" || true
  copy_results
else not_asked large; fi

if want campaign; then   # after large: its fit of the paper campaign uses large's draws
  run_step campaign "$(limit campaign)" "$VPY" "$WORK/bench/campaign.py" "${CAMPAIGN_ARGS[@]}" \
    ${CLROUGH_DEVICE:+--device "$CLROUGH_DEVICE"} || true
  copy_results
else not_asked campaign; fi

if want methods; then
  for L in "${METHODS_L[@]}"; do
    run_step "methods-L$L" "$(limit methods)" "$VPY" "$ROOT/bench/gpu_icd.py" compare-methods \
      --L "$L" --work "$WORK" || true
  done
else not_asked methods; fi

finish
