import json
import subprocess
import sys

import pytest

from clrough.cli import main

CASE = ["--alpha", "4", "--b", "0.46", "--draws", "1", "--quiet"]


# The child's own peak: VmHWM of its address space. (ru_maxrss would not do: Linux keeps it
# across exec, so a child forked from a large pytest process reports the parent's size.)
CHILD = """
import re, sys
from pathlib import Path
from clrough.cli import main
code = main(sys.argv[1:])
status = Path("/proc/self/status").read_text()
print("MAXRSS", re.search(r"VmHWM:\\s+(\\d+) kB", status)[1], file=sys.stderr)
sys.exit(code)
"""


def run_child(args, case=CASE):
    """`clrough simulate` in a fresh process: (exit code, stderr, its own peak RSS, bytes)."""
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, "simulate", *case, *args], capture_output=True, text=True
    )
    lines = proc.stderr.strip().splitlines()
    peak = int(lines[-1].split()[1]) * 1024  # Linux reports kilobytes
    return proc.returncode, "\n".join(lines[:-1]), peak


@pytest.mark.slow
def test_plan_is_not_below_the_peak(tmp_path):
    """L_tilde = 100, one draw (the issue's case): the plan is not more than 10 % below the
    process's measured peak, nor far above it (bench/plan.py: within 10 % on the tests'
    cases). After a warm-up run: the first launch of a kernel for new work sizes has PoCL
    compile it (~20 MiB, once per machine), which the plan does not count."""
    run_child(["--L", "100", "--out", str(tmp_path / "warm-up")])
    code, err, peak = run_child(["--L", "100", "--out", str(tmp_path / "run")])
    assert code == 0, err
    planned = json.loads((tmp_path / "run" / "summary.json").read_text())["memory_plan"]
    assert 0.9 * peak <= planned["host_bytes"] <= 1.2 * peak


@pytest.mark.slow
@pytest.mark.parametrize("extra", [[], ["--max-memory", "0.35G"]])
def test_plan_estimates_the_peak_within_10_percent(tmp_path, extra):
    """L_tilde = 300 (a 3750 x 18750 track) in one slab, then in slabs of a 0.35 GiB budget.

    Measured after warm-up runs: the first runs on a machine also hold the OpenCL compiler's
    memory (PoCL builds and caches the programs, then each kernel for the launch shapes a
    plan brings), which the plan counts only as far as it is in the process when planning.
    The first warm-up has no budget (a cold compile alone can exceed 0.35 GiB), the second
    the measured one's.
    """
    out = tmp_path / "run"
    for i, args in enumerate([[], extra]):
        run_child(["--L", "300", "--out", str(tmp_path / f"warm-up-{i}"), *args])
    code, err, peak = run_child(["--L", "300", "--out", str(out), *extra])
    assert code == 0, err
    plan = json.loads((out / "summary.json").read_text())["memory_plan"]
    assert (plan["slabs"] == 1) == (not extra)
    assert plan["host_bytes"] == pytest.approx(peak, rel=0.10)


def test_case_beyond_the_budget_is_refused_before_allocating(tmp_path):
    out = tmp_path / "run"
    code, err, peak = run_child(["--L", "2778", "--max-memory", "2G", "--out", str(out)])
    assert code == 2
    assert err.strip().startswith("clrough: error: invalid L_tilde") and "GiB" in err
    assert len(err.strip().splitlines()) == 1
    assert peak < 1.0 * 2**30  # the track alone would be 21 GiB
    assert not out.exists()


def test_dry_run_prints_the_plan_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", *CASE, "--L", "1389", "--dry-run", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "17280 x 86400" in text and "slabs" in text and "GiB" in text
    assert not out.exists()


def test_bad_memory_budget(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["simulate", *CASE, "--L", "20", "--max-memory", "lots", "--dry-run"])
    assert exc.value.code == 2
    assert "--max-memory" in capsys.readouterr().err


class FakeGPU:
    """A GPU as the plan sees it: its type and its memory limits (bytes)."""

    is_gpu = True

    def __init__(self, global_mem, max_alloc):
        self.info = {"global_mem_bytes": global_mem, "max_alloc_bytes": max_alloc}


def _gpu_plan(device, fake, max_memory=None, L=1389):
    from clrough.model import Model
    from clrough.plan import Outputs, make_plan
    from clrough.scan import make_scanner
    from clrough.surface import SlabBuffers, make_source

    model = Model.from_dimensionless(4, 0.46, L)
    source = make_source(device, model, "vkfft")
    parts = [SlabBuffers(device, source.streamed), make_scanner(device, "brute"), Outputs(1)]
    return make_plan(model.grid, source, parts, fake, max_memory, size=("L_tilde", L))


vkfft = pytest.mark.skipif(
    "vkfft" not in __import__("clrough.fft").fft.available_backends(),
    reason="pyvkfft not installed",
)


@vkfft
def test_a_draw_larger_than_the_gpu_streams_in_slabs_there(device):
    """With VkFFT the surfaces stream on the device: a GPU too small for the whole draw
    (L~ = 1389: planned, not allocated) gets slabs whose device peak is within its budget (80 %
    of its memory, or --max-memory), instead of a refusal; the slabs stay a multiple of 64 rows."""
    roomy = _gpu_plan(device, FakeGPU(64 << 30, 16 << 30))
    small = FakeGPU(roomy.device_bytes, 16 << 30)
    plan = _gpu_plan(device, small)
    assert plan.slab_rows < roomy.slab_rows and plan.slab_rows % 64 == 0
    rows = [y for slab in plan.slabs for y in range(*slab)]
    assert rows == list(range(roomy.slabs[-1][1]))  # every row once, in order
    assert plan.device_bytes <= 0.8 * small.info["global_mem_bytes"] < roomy.device_bytes
    capped = _gpu_plan(device, FakeGPU(64 << 30, 16 << 30), max_memory=plan.device_bytes)
    assert capped.device_bytes <= plan.device_bytes and capped.slab_rows < roomy.slab_rows
    assert capped.budget_bytes == plan.device_bytes  # the host's budget is the same number


@vkfft
@pytest.mark.parametrize("limit", ["global", "alloc"])
def test_a_gpu_too_small_for_one_slab_is_refused_naming_the_size(device, limit):
    from clrough.errors import ParameterError

    fake = FakeGPU(1 << 20, 16 << 30) if limit == "global" else FakeGPU(64 << 30, 1 << 20)
    with pytest.raises(ParameterError) as err:
        _gpu_plan(device, fake)
    assert err.value.name == "L_tilde"
    assert ("device memory" if limit == "global" else "one device buffer") in str(err.value)
