"""Shared pieces of the benchmark scripts: machine description and result files."""

import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import scipy.fft

import clrough
from clrough.fft.host import CHUNK_BYTES

RESULTS = Path(__file__).resolve().parent / "results"


def machine():
    """CPU model, cores and memory of this machine."""
    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import psutil

    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "memory_bytes": psutil.virtual_memory().total,
        "system": platform.platform(),
        "python": platform.python_version(),
    }


def best_of(fn, repeat=3):
    """Best wall time of ``fn()`` over ``repeat`` calls, seconds (after one warm-up call)."""
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def bare_transforms(model, workers=None):
    """The bare scipy.fft transforms of a draw's two surfaces, as a function to time: the
    inverse FFT along y of the band's kept columns (complex64, in place) and the inverse real
    FFT of every row along x, in chunks of rows, of the slider's and the track's shapes (the
    least any FFT generator of ``model``'s grid does; ``workers``: scipy's threads, default
    every core)."""
    grid, workers = model.grid, workers or os.cpu_count()
    rng = np.random.default_rng(0)
    data = []
    for shape in (grid.slider_shape, grid.track_shape):
        kept = min(shape[1] // 2 + 1, model.band(shape).columns)
        columns = rng.standard_normal((shape[0], kept, 2), np.float32)
        data.append((shape, columns.view(np.complex64)[..., 0]))

    def run():
        for (ny, nx), columns in data:
            columns = scipy.fft.ifft(columns, axis=0, workers=workers, overwrite_x=True)
            chunk = max(1, CHUNK_BYTES // (nx * 4))
            for y0 in range(0, ny, chunk):  # scipy's threads, a fresh output each chunk
                scipy.fft.irfft(columns[y0 : y0 + chunk], n=nx, axis=1, workers=workers)

    return run


def save(name, device, results):
    """Write ``bench/results/<name>-<device>.json`` with the machine and device, and print it."""
    RESULTS.mkdir(exist_ok=True)
    record = {
        "benchmark": name,
        "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "clrough": clrough.__version__,
        "machine": machine(),
        "device": device.info,
        "results": results,
    }
    tag = "".join(c if c.isalnum() else "-" for c in device.info["name"])[:40].strip("-")
    path = RESULTS / f"{name}-{tag}.json"
    path.write_text(json.dumps(record, indent=2) + "\n")
    print(f"saved {path}")
    return path


# A child's own peak: VmHWM of its address space at exit (ru_maxrss would not do: Linux keeps
# it across exec, so a child forked from a large process reports the parent's size).
CHILD = """
import re, sys
from pathlib import Path
from clrough.cli import main
code = main(sys.argv[1:])
status = Path("/proc/self/status").read_text()
print("VMHWM", re.search(r"VmHWM:\\s+(\\d+) kB", status)[1], file=sys.stderr)
sys.exit(code)
"""


def simulate_child(args, device=None):
    """`clrough simulate ARGS --out TMP --quiet` in a fresh process: (its summary, its peak
    resident memory in bytes, its wall time in s)."""
    with tempfile.TemporaryDirectory() as root:
        out = Path(root) / "run"
        cmd = [sys.executable, "-c", CHILD, "simulate", *args, "--out", str(out), "--quiet"]
        if device is not None:
            cmd += ["--device", device]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        lines = proc.stderr.strip().splitlines()
        if proc.returncode or not lines or not lines[-1].startswith("VMHWM"):
            raise SystemExit(f"simulate {' '.join(args)} failed:\n{proc.stderr}")
        summary = json.loads((out / "summary.json").read_text())
    return summary, int(lines[-1].split()[1]) * 1024, wall
