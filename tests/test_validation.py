"""Every input is checked before any work or output: a refusal is one line naming the
parameter, exit code 2, nothing written (issue 16). Property-based over the command line and
the campaign loader (hypothesis, time-bounded: a deadline per example, a fixed number of
examples, no example database), then the cases the issue lists one by one."""

import errno
import json
import math
import os
import socket
import time
from datetime import timedelta
from pathlib import Path
from tempfile import TemporaryDirectory

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from conftest import rewrite_draw
from hypothesis import strategies as st

from clrough import campaign as campaign_module
from clrough.campaign import MAX_CASES, MAX_TASKS, load_campaign, run_task
from clrough.cli import main
from clrough.errors import ParameterError
from clrough.fft import available_backends
from clrough.store import Store

FAST = settings(
    deadline=timedelta(seconds=15),
    database=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

# --- helpers -------------------------------------------------------------------------------


def run(argv, capsys):
    """``clrough argv`` in this process: (exit code, stdout, stderr). Any exception but the
    parser's SystemExit propagates: that is the traceback a user would see."""
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def check_outcome(code, err):
    """Exit 0 or 2, no traceback; a refusal of ours is one line naming what is invalid."""
    assert code in (0, 2), err
    assert "Traceback" not in err
    if code == 2 and "usage:" not in err:  # argparse's own errors come with the usage
        lines = [line for line in err.strip().splitlines() if "WARNING" not in line]
        assert len(lines) == 1 and lines[0].startswith("clrough: error: invalid "), err


def snapshot(root):
    """Every path under ``root`` with its size: what "nothing written" compares."""
    return sorted(
        (str(p.relative_to(root)), p.stat().st_size if p.is_file() else -1)
        for p in Path(root).rglob("*")
    )


TEXT_NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**25), 10**25).map(str),
    st.sampled_from(
        [
            "1e400",
            "-1e400",
            "1e-320",
            "5e-324",
            "-0",
            "0",
            "2",
            "2.0000001",
            "20",
            "20.5",
            "0.46",
            "1",
            "8",
            "abc",
            "",
            "1_000",
            "0x10",
            " 3",
            "inf",
            "nan",
        ]
    ),
)
SIZES = st.sampled_from(
    ["1K", "nan", "inf", "1e400", "12G", "0", "-1", "100M", "abc", "5T", "0.2G", "1e12", "16"]
)


def option(name, values):
    """``[name, value]`` or nothing."""
    return st.one_of(st.just([]), values.map(lambda v: [name, v]))


def flag(name):
    return st.sampled_from([[], [name]])


@st.composite
def perturbed(draw, bases, values, flags=()):
    """The argv of one of the valid ``bases`` ({option: value}) with up to three options
    set to any of their ``values`` (None: left out), and some ``flags``: each check is
    reached with the others passing."""
    args = dict(draw(st.sampled_from(bases)))
    for _ in range(draw(st.integers(0, 3))):
        name = draw(st.sampled_from(sorted(values)))
        value = draw(st.one_of(st.none(), values[name]))
        if value is None:
            args.pop(name, None)
        else:
            args[name] = value
    argv = [x for item in args.items() for x in item]
    return argv + [f for f in flags if draw(st.booleans())]


def number(*valid):
    """One of the ``valid`` values, or any text of a number."""
    return st.one_of(st.sampled_from(valid), TEXT_NUMBERS)


# --- the command line ----------------------------------------------------------------------

PSD = {"--alpha": "3.2", "--b": "0.46", "--L": "8", "--draws": "2"}
WHITE = {"--model": "white", "--Ls": "16", "--draws": "2"}
SIMULATE_VALUES = {
    "--model": st.sampled_from(["psd", "white", "pink"]),
    "--alpha": number("4", "2.5", "20", "2"),
    "--b": number("1", "0.05", "1e-12"),
    "--L": number("44", "300", "1389", "1e5", "2"),
    "--kL-factor": number("0", "2"),
    "--Ls": st.one_of(
        st.integers(-3, 2**70).map(str), st.integers(0, 10**5).map(str), TEXT_NUMBERS
    ),
    "--draws": st.one_of(st.integers(-3, 10**22).map(str), TEXT_NUMBERS),
    "--seed": st.integers(-3, 2**66).map(str),
    "--max-memory": SIZES,
    "--device": st.sampled_from(["0", "7", "pthread", "no-such", ""]),
    "--fft": st.sampled_from(["scipy", "vkfft", "clfft", "fftw"]),
    "--scan": st.sampled_from(["pruned", "brute", "fast"]),
    "--slider-dof": st.sampled_from(["fixed", "tilt", "roll"]),
    "--load-point": st.sampled_from(["0.5,0.5", "2,2", "nan,1", "a", "0,1"]),
}
SIMULATE_WIDE = perturbed([PSD, WHITE], SIMULATE_VALUES, ["--save-surfaces"])


@pytest.mark.slow
@settings(FAST, max_examples=250)
@given(SIMULATE_WIDE)
def test_simulate_dry_run_with_any_values(capsys, args):
    """Random and extreme values, planned only (--dry-run): nothing is ever written."""
    with TemporaryDirectory() as root:
        out = Path(root) / "run"
        argv = ["simulate", "--dry-run", "--out", str(out), *args]
        code, _, err = run(argv, capsys)
        check_outcome(code, err)
        assert snapshot(root) == []


OUT_KINDS = ("new", "nested/new", "file", "other", "empty", "file/sub", "", "/proc/clrough")


def make_out(root, kind):
    """An --out of each kind under ``root``."""
    root = Path(root)
    if kind.startswith("/") or kind == "":
        return kind
    (root / "file").write_text("not a folder")
    (root / "other").mkdir()
    (root / "other" / "notes.txt").write_text("someone's")
    (root / "empty").mkdir()
    return str(root / kind)


SMALL_VALUES = {
    "--model": st.sampled_from(["psd", "white"]),
    "--Ls": st.integers(-1, 24).map(str),
    "--alpha": st.sampled_from(["2", "2.5", "3.2", "4", "21", "inf"]),
    "--b": st.sampled_from(["0", "0.46", "1", "1.5", "1e-13"]),
    "--L": st.sampled_from(["0", "2", "6", "8", "12", "nan", "1e400"]),
    "--kL-factor": st.sampled_from(["0", "1", "2", "1e300", "-1"]),
    "--draws": st.sampled_from(["-1", "0", "1", "2", "3", "1e9", "x"]),
    "--seed": st.sampled_from(["0", "7", "-1", str(2**64)]),
    "--max-memory": SIZES,
    "--slider-dof": st.sampled_from(["fixed", "tilt"]),
    "--load-point": st.sampled_from(["0.5,0.5", "2,2"]),
}
SIMULATE_SMALL = perturbed([PSD, WHITE], SMALL_VALUES, ["--save-surfaces", "--overwrite"])


@pytest.mark.slow
@settings(FAST, max_examples=100)
@given(SIMULATE_SMALL, st.sampled_from(OUT_KINDS))
def test_simulate_small_runs_write_all_or_nothing(capsys, args, kind):
    """Small cases actually run, into every kind of --out: exit 0 with a whole run folder,
    or exit 2 with the folder tree as it was."""
    with TemporaryDirectory() as root:
        out = make_out(root, kind)
        before = snapshot(root)
        code, _, err = run(["simulate", "-q", "--out", out, *args], capsys)
        check_outcome(code, err)
        if code == 0:
            assert (Path(out) / "manifest.json").is_file() and (Path(out) / "d0.npy").is_file()
            assert not list(Path(out).parent.glob(".*tmp*"))
        else:
            assert snapshot(root) == before


EVT_VALUES = {
    "--N": number("100", "1e6", "1.5", "1e300"),
    "--delta": number("0.41", "0", "1"),
    "--L": number("44", "5", "1e100"),
    "--alpha": number("3.2", "4"),
    "--b": number("0.46", "1"),
}
EVT = perturbed(
    [
        {"--N": "2423"},
        {"--L": "44"},
        {"--L": "44", "--alpha": "3.2", "--b": "0.46"},
        {"--N": "100", "--delta": "0.41"},
    ],
    EVT_VALUES,
)


@pytest.mark.slow
@settings(FAST, max_examples=200)
@given(EVT)
def test_evt_with_any_values(capsys, args):
    code, out, err = run(["evt", *args], capsys)
    check_outcome(code, err)
    if code == 0:
        assert "EVT+1/2" in out


# --- the campaign loader -------------------------------------------------------------------

SCALARS = st.one_of(
    st.sampled_from([3.2, 4.0, 0.46, 1.0, 8, 10, 6.0]),  # valid, to reach later checks
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(2**63), 2**63 - 1),
    st.booleans(),
    st.text(max_size=4),
    st.sampled_from([0, 1, 2, 20, 21, 1e-12, 1e-13, 1e300, 1e9, -1]),
)
NUMS = st.one_of(st.integers(1, 4), st.sampled_from([0, -1, 10_001, 10**9, 1.5, True, "3"]))
RANGES = st.fixed_dictionaries(
    {"start": SCALARS, "stop": SCALARS},
    optional={"num": NUMS, "spacing": st.sampled_from(["linear", "log", "cubic"]), "step": SCALARS},
)
AXIS = st.one_of(SCALARS, st.lists(SCALARS, max_size=4), RANGES)
VALID_GRID = {"alpha": [3.2, 4.0], "b": 0.46, "L_tilde": {"start": 6, "stop": 10, "num": 2}}
TOP_VALUES = {
    "draws": st.one_of(st.integers(1, 3), st.sampled_from([0, 10**9, 2.0, 40_000]), SCALARS),
    "seed": SCALARS,
    "fft": st.one_of(st.sampled_from(["scipy", "vkfft"]), SCALARS),
    "scan": st.sampled_from(["pruned", "brute", "fast"]),
    "kL_factor": SCALARS,
    "slider_dof": st.sampled_from(["fixed", "tilt", "x"]),
    "load_point": st.one_of(st.just([0.5, 0.5]), st.lists(SCALARS, max_size=3)),
    "constraints": st.one_of(
        st.fixed_dictionaries(
            {}, optional={"max_Ls": st.one_of(st.just(17000), SCALARS), "min_Ls": SCALARS}
        ),
        SCALARS,
    ),
    "colour": SCALARS,
    "grid": st.one_of(SCALARS, st.just([])),
}
GRID_VALUES = {"alpha": AXIS, "b": AXIS, "L_tilde": AXIS, "L": AXIS, "beta": SCALARS}


@st.composite
def campaign_specs(draw):
    """A valid campaign with up to four of its keys or its grids' axes set to any value (or
    left out), and sometimes more grids."""
    spec = {"draws": 2, "seed": 0, "grid": [dict(VALID_GRID)]}
    for _ in range(draw(st.integers(0, 2))):
        spec["grid"].append(dict(VALID_GRID))
    for _ in range(draw(st.integers(0, 4))):
        grids = spec.get("grid")
        if draw(st.booleans()) and isinstance(grids, list) and grids:
            grid = draw(st.sampled_from(grids))
            key = draw(st.sampled_from(sorted(GRID_VALUES)))
            value = draw(st.one_of(st.none(), GRID_VALUES[key]))
            table = grid
        else:
            key = draw(st.sampled_from(sorted(TOP_VALUES)))
            value = draw(st.one_of(st.none(), TOP_VALUES[key]))
            table = spec
        if value is None:
            table.pop(key, None)
        else:
            table[key] = value
    return spec


def toml_value(v):
    """``v`` as a TOML value (inline tables for dicts)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return (
            "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
        )
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + "}"


def toml(spec):
    """A campaign file: the tables as inline tables, the grids as an array of them."""
    return "".join(f"{k} = {toml_value(v)}\n" for k, v in spec.items())


@pytest.mark.slow
@settings(FAST, max_examples=300)
@given(
    st.one_of(
        campaign_specs().map(toml),
        campaign_specs().map(toml),
        st.text(max_size=200),
        st.binary(max_size=200),
    )
)
def test_campaign_loader_with_any_file(capsys, content):
    """A campaign file of random keys and values, or random text or bytes: loaded within its
    caps or refused naming the key; `clrough sweep` then refuses (or, for a valid file,
    refuses --workers 0) with one line and writes no store."""
    with TemporaryDirectory() as root:
        path = Path(root) / "c.toml"
        path.write_bytes(content if isinstance(content, bytes) else content.encode())
        try:
            campaign = load_campaign(path)
        except ParameterError:
            campaign = None
        if campaign is not None:
            assert 1 <= len(campaign.cases) <= MAX_CASES
            assert len(campaign.tasks()) <= MAX_TASKS
            assert all(math.isfinite(v) for case in campaign.cases for v in case)
        store = Path(root) / "store"
        code, _, err = run(["sweep", str(path), "--out", str(store), "--workers", "0"], capsys)
        check_outcome(code, err)
        assert code == 2 and not store.exists()
        assert snapshot(root) == [("c.toml", path.stat().st_size)]


# --- the cases, one by one ---------------------------------------------------------

CASE = ["simulate", "--alpha", "3.2", "--b", "0.46", "--L", "8", "--draws", "1", "-q"]


@pytest.mark.parametrize(
    "args, name",
    [
        (["--alpha", "inf"], "alpha"),
        (["--alpha", "1e300"], "alpha"),
        (["--alpha", "200"], "alpha"),
        (["--L", "inf"], "L_tilde"),
        (["--L", "1e300"], "L_tilde"),
        (["--L", "1e9"], "L_tilde"),
        (["--kL-factor", "1e300"], "kL_factor"),
        (["--draws", "1000000000"], "draws"),
        (["--max-memory", "1K"], "--max-memory"),
        (["--load-point", "0.2,0.2"], "--load-point"),
        (["--seed", "-1"], "seed"),
        (["--Ls", "5"], "--Ls"),
    ],
)
def test_simulate_refusals_name_the_parameter(tmp_path, capsys, args, name):
    argv = [*CASE, "--out", str(tmp_path / "run")]
    for option_name, value in zip(args[::2], args[1::2]):  # replace or add
        if option_name in argv:
            argv[argv.index(option_name) + 1] = value
        else:
            argv += [option_name, value]
    started = time.perf_counter()
    code, _, err = run(argv, capsys)
    assert code == 2 and err.startswith(f"clrough: error: invalid {name}"), err
    assert len(err.strip().splitlines()) == 1
    assert time.perf_counter() - started < 10
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize(
    "args, name",
    [
        (["--Ls", "100000000000"], "Ls"),
        (["--Ls", "1"], "Ls"),
        (["--Ls", "64", "--alpha", "3"], "--alpha"),
    ],
)
def test_white_noise_refusals_name_Ls(capsys, args, name):
    code, _, err = run(["simulate", "--model", "white", "--dry-run", *args], capsys)
    assert code == 2 and err.startswith(f"clrough: error: invalid {name}"), err


@pytest.mark.parametrize("size", ["nan", "inf", "1e400"])
def test_max_memory_must_be_finite(capsys, size):
    code, _, err = run([*CASE, "--dry-run", "--max-memory", size], capsys)
    assert code == 2 and "--max-memory" in err and "Traceback" not in err


def test_draws_refusal_gives_the_most_that_fit(device):
    import psutil

    from clrough.model import Model
    from clrough.simulate import Simulation

    model = Model.from_dimensionless(3.2, 0.46, 8)
    budget = psutil.Process().memory_info().rss + 2**28  # this process, and 0.25 GiB more
    with pytest.raises(ParameterError) as err:
        Simulation(model, draws=10**12, device=device, max_memory=budget)
    assert err.value.name == "draws"
    most = int(err.value.allowed.split()[2])  # to the process's size when planned
    Simulation(model, draws=int(0.9 * most), device=device, max_memory=budget)
    with pytest.raises(ParameterError):
        Simulation(model, draws=int(1.1 * most), device=device, max_memory=budget)


@pytest.mark.parametrize(
    "args",
    [
        ["--N", "100", "--alpha", "3.2", "--b", "0.46"],
        ["--alpha", "3.2", "--L", "10"],
        ["--L", "10", "--alpha", "3.2", "--b", "0.46", "--delta", "0.3"],
        ["--L", "1e300"],
    ],
)
def test_evt_options_are_never_silently_ignored(capsys, args):
    code, _, err = run(["evt", *args], capsys)
    assert code == 2 and err.startswith("clrough: error: invalid "), err


def test_euler_characteristic_names_its_L():
    from clrough.evt import EulerCharacteristic

    with pytest.raises(ParameterError) as err:
        EulerCharacteristic(-1.0, lambda2=2.0)
    assert err.value.name == "L"


def test_L_tilde_has_one_spelling_everywhere(tmp_path, capsys):
    """--L, --L-tilde and --L_tilde on the command line; L or L_tilde in a campaign."""
    for spelling in ("--L", "--L-tilde", "--L_tilde"):
        code, _, err = run(
            ["simulate", "--alpha", "3.2", "--b", "0.46", spelling, "8", "--dry-run"], capsys
        )
        assert code == 0, err
    text = "draws = 1\n[[grid]]\nalpha = 3.2\nb = 0.46\n{} = [8, 10]\n"
    for key in ("L", "L_tilde"):
        (tmp_path / f"{key}.toml").write_text(text.format(key))
    assert (
        load_campaign(tmp_path / "L.toml").cases == load_campaign(tmp_path / "L_tilde.toml").cases
    )
    (tmp_path / "both.toml").write_text(text.format("L") + "L_tilde = 8\n")
    with pytest.raises(ParameterError, match=r"grid\[0\]\.L"):
        load_campaign(tmp_path / "both.toml")


@pytest.mark.parametrize(
    "text, key",
    [
        ("draws = 1\n[[grid]]\nalpha = inf\nb = 0.46\nL_tilde = 10\n", "grid[0].alpha"),
        ("draws = 1\n[[grid]]\nalpha = 3.2\nb = 0.46\nL_tilde = inf\n", "grid[0].L_tilde"),
        ("draws = 1\n[[grid]]\nalpha = [true, 3.2]\nb = 0.46\nL_tilde = 10\n", "grid[0].alpha[0]"),
        (
            "draws = 1\nkL_factor = true\n[[grid]]\nalpha = 3.2\nb = 0.46\nL_tilde = 10\n",
            "kL_factor",
        ),
        (
            "draws = 1\n[[grid]]\nalpha = 3.2\nb = 0.46\nL_tilde = {start = 10, stop = 20, "
            "num = 1000000000}\n",
            "grid",
        ),
        ("draws = 1000000000\n[[grid]]\nalpha = 3.2\nb = 0.46\nL_tilde = 10\n", "draws"),
        (
            "draws = 20000\n[[grid]]\nalpha = 3.2\nb = 0.46\nL_tilde = [10, 11, 12, 13, 14, 15]\n",
            "draws",
        ),
        (
            "draws = 1\n[[grid]]\nalpha = {start = 2.5, stop = 4, num = 100}\nb = {start = 0.1, "
            "stop = 1, num = 100}\nL_tilde = {start = 10, stop = 20, num = 100}\n",
            "grid",
        ),
        (
            "draws = 1\nload_point = [0.2, 0.2]\n[[grid]]\nalpha = 3.2\nb = 0.46\nL_tilde = 10\n",
            "load_point",
        ),
    ],
)
def test_campaign_refusals_are_immediate(tmp_path, text, key):
    path = tmp_path / "c.toml"
    path.write_text(text)
    started = time.perf_counter()
    with pytest.raises(ParameterError) as err:
        load_campaign(path)
    assert err.value.name.endswith(key)
    assert time.perf_counter() - started < 2


def test_binary_or_endless_campaign_files_are_refused(tmp_path):
    path = tmp_path / "c.toml"
    path.write_bytes(bytes(range(256)) * 4)
    for source in (path, "/dev/zero", tmp_path):
        with pytest.raises(ParameterError) as err:
            load_campaign(source)
        assert err.value.name == "CAMPAIGN"


@pytest.mark.parametrize(
    "summary",
    ["[]", "{}", '{"params": {}}', '{"params": {"draws": 1}, "grid": {"positions": 361}}'],
)
def test_analyze_of_a_summary_without_its_fields(tmp_path, capsys, summary):
    import hashlib

    out = tmp_path / "run"
    assert main([*CASE, "--out", str(out)]) == 0
    (out / "summary.json").write_text(summary)
    manifest = json.loads((out / "manifest.json").read_text())  # as if written so
    manifest["files"]["summary.json"] = hashlib.sha256(summary.encode()).hexdigest()
    (out / "manifest.json").write_text(json.dumps(manifest))
    code, _, err = run(["analyze", str(out)], capsys)
    assert code == 2 and err.startswith("clrough: error: invalid DIR"), err


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize(
    "args, name",
    [
        (["--workers", "-2"], "--workers"),
        (["--workers", "0"], "--workers"),
        (["--scheduler", "garbage"], "--scheduler"),
        (["--device", "99"], "--device"),
        (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "--workers"),
        (["--scheduler", "unreachable"], "--scheduler"),
    ],
)
def test_sweep_refusals_start_nothing_and_write_nothing(tmp_path, capsys, monkeypatch, args, name):
    monkeypatch.setattr(campaign_module, "SCHEDULER_TIMEOUT_S", 1)
    args = [f"tcp://127.0.0.1:{_free_port()}" if a == "unreachable" else a for a in args]
    path = tmp_path / "c.toml"
    path.write_text("draws = 1\n[[grid]]\nalpha = 3.2\nb = 0.46\nL_tilde = 8\n")
    started = time.perf_counter()
    code, _, err = run(["sweep", str(path), "--out", str(tmp_path / "store"), *args], capsys)
    assert code == 2 and err.startswith(f"clrough: error: invalid {name}"), err
    assert len(err.strip().splitlines()) == 1
    assert time.perf_counter() - started < 20
    assert not (tmp_path / "store").exists()


@pytest.mark.skipif("vkfft" in available_backends(), reason="VkFFT is installed here")
def test_sweep_with_a_missing_backend_is_refused_up_front(tmp_path, capsys):
    path = tmp_path / "c.toml"
    path.write_text('draws = 1\nfft = "vkfft"\n[[grid]]\nalpha = 3.2\nb = 0.46\nL_tilde = 8\n')
    code, _, err = run(["sweep", str(path), "--out", str(tmp_path / "store")], capsys)
    assert code == 2 and "fft='vkfft'" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "store").exists()


@pytest.mark.parametrize("kind", ["file", "other", "", "/proc/clrough", "file/sub"])
def test_sweep_out_is_checked_first(tmp_path, capsys, kind):
    out = make_out(tmp_path, kind)
    path = tmp_path / "c.toml"
    path.write_text("draws = 1\n[[grid]]\nalpha = 3.2\nb = 0.46\nL_tilde = 8\n")
    before = snapshot(tmp_path)
    code, _, err = run(["sweep", str(path), "--out", out], capsys)
    assert code == 2 and err.startswith("clrough: error: invalid --out"), err
    assert snapshot(tmp_path) == before


def test_a_refused_task_is_returned_not_raised(tmp_path):
    """What cannot succeed is a failure of the task, never retried by Dask."""
    task = {
        "alpha": 3.2,
        "b": 0.46,
        "L_tilde": 8.0,
        "draw": 0,
        "seed": 0,
        "kL_factor": 1.0,
        "fft": "scipy",
        "scan": "pruned",
    }
    outcome = run_task(task, tmp_path / "store", device_spec="99")
    assert outcome.startswith("failed: invalid device='99'")
    assert not list((tmp_path / "store" / "draws").glob("*.claim"))


@pytest.mark.slow
def test_failures_log_lists_the_last_sweep_only(tmp_path, capsys):
    path = tmp_path / "c.toml"
    path.write_text("draws = 1\nseed = 3\n[[grid]]\nalpha = 4.0\nb = 0.46\nL_tilde = 6\n")
    store = tmp_path / "store"
    Store(store).draws.mkdir(parents=True)
    Store(store).scope("an earlier campaign", [])
    (store / "failures.log").write_text('{"task": {}, "cause": "an old failure"}\n')
    code, _, err = run(["sweep", str(path), "--out", str(store), "--workers", "1", "-q"], capsys)
    assert code == 0, err
    assert not (store / "failures.log").exists()
    assert (store / "summary.csv").read_text().count("\n") == 2


@pytest.mark.parametrize("existing", [False, True])
def test_a_full_disk_while_writing_leaves_no_partial_run(tmp_path, capsys, monkeypatch, existing):
    out = tmp_path / "run"
    if existing:
        assert main([*CASE, "--out", str(out)]) == 0
    before = snapshot(tmp_path)
    real_save = np.save

    def full(f, array, *args, **kwargs):
        if array.size > 100:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_save(f, array, *args, **kwargs)

    monkeypatch.setattr("clrough.io.folder.np.save", full)
    code, _, err = run([*CASE, "--out", str(out), "--seed", "5", "--overwrite"], capsys)
    assert code == 2 and "No space left on device" in err and len(err.splitlines()) == 1
    assert snapshot(tmp_path) == before  # the old run, whole, or nothing; no temporaries


def test_out_without_room_is_refused_before_any_work(tmp_path, capsys, monkeypatch):
    import shutil

    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(
        "clrough.io.atomic.shutil.disk_usage", lambda path: usage._replace(free=1000)
    )
    code, _, err = run([*CASE, "--out", str(tmp_path / "run")], capsys)
    assert code == 2 and "room for the output" in err
    assert not (tmp_path / "run").exists()


# --- a store's files, corrupted at random --------------------------------------------------

STORE_CAMPAIGN = "draws = 2\nseed = 3\n[[grid]]\nalpha = 4.0\nb = 0.46\nL_tilde = 6\n"


@pytest.fixture(scope="module")
def small_store(tmp_path_factory):
    """A store of one case, two draws, as `clrough sweep` writes it."""
    from clrough.campaign import sweep

    root = tmp_path_factory.mktemp("small-store")
    (root / "c.toml").write_text(STORE_CAMPAIGN)
    sweep(load_campaign(root / "c.toml"), root / "store", workers=1, progress=False)
    return root / "store"


VALUES = st.one_of(
    SCALARS,
    st.none(),
    st.lists(SCALARS, max_size=2),
    st.dictionaries(st.text(max_size=3), SCALARS, max_size=2),
)


RECORD_KEYS = st.one_of(
    st.sampled_from(
        [
            "",
            "format",
            "schema",
            "campaign",
            "tasks",
            "alpha",
            "seed",
            "draw",
            "fft",
            "checksum",
            "key",
            "task_seed",
            "N",
            "delta_z",
            "grid",
            "timings",
        ]
    ),
    st.text(max_size=6),
)


@st.composite
def store_corruptions(draw):
    """(file, how): bytes of campaign.json or of a draw flipped, cut or inserted; a key of
    campaign.json, of one of its tasks or of a draw's meta (or its summary) set to any value
    or removed."""
    target = draw(st.sampled_from(["campaign.json", "draw 0", "draw 1"]))
    kind = draw(st.sampled_from(["flip", "cut", "insert", "key"]))
    if kind == "key":
        where = draw(
            st.sampled_from(
                ["top", "task", "summary"] if target != "campaign.json" else ["top", "task"]
            )
        )
        return target, (kind, where, draw(RECORD_KEYS), draw(VALUES))
    return target, (kind, draw(st.integers(0, 10**6)), draw(st.binary(min_size=1, max_size=8)))


def _corrupt_bytes(data, how):
    kind, at, junk = how
    at %= max(len(data), 1)
    if kind == "flip":
        return data[:at] + bytes([data[at] ^ junk[0] or 1]) + data[at + 1 :]
    return data[:at] if kind == "cut" else data[:at] + junk + data[at:]


def _corrupt_record(record, how):
    """``record`` (campaign.json's, or a draw's meta) with one key set or removed."""
    _, where, key, value = how
    table = {
        "top": record,
        "task": record["tasks"][0] if "tasks" in record else record["task"],
        "summary": record.get("summary"),
    }[where]
    key = key or sorted(table)[0]  # "": the first key
    if value is None:
        table.pop(key, None)
    else:
        table[key] = value


def _apply(root, target, how):
    from clrough.store import Store

    if target == "campaign.json":
        path = root / "campaign.json"
        if how[0] == "key":
            record = json.loads(path.read_text())
            _corrupt_record(record, how)
            path.write_text(json.dumps(record))
        else:
            path.write_bytes(_corrupt_bytes(path.read_bytes(), how))
        return
    path = sorted(Store(root).draws.glob("*.npz"))[int(target[-1])]
    if how[0] != "key":
        path.write_bytes(_corrupt_bytes(path.read_bytes(), how))
        return
    rewrite_draw(path, lambda meta, arrays: _corrupt_record(meta, how))


def _rows(path):
    lines = path.read_text().splitlines()
    return [dict(zip(lines[0].split(","), line.split(","))) for line in lines[1:]]


@pytest.mark.slow
@settings(FAST, max_examples=50)
@given(store_corruptions())
def test_a_store_corrupted_at_random(capsys, small_store, corruption):
    """`clrough collect` of a store with one file corrupted: exit 0 with the rows of the
    draws that are whole (a case of both draws as it was, or fewer draws), or exit 2 with
    one line; never a traceback, never a hang; the user's file in it untouched."""
    import shutil

    with TemporaryDirectory() as tmp:
        root = Path(tmp) / "store"
        shutil.copytree(small_store, root)
        (root / "notes.txt").write_text("the user's")
        _apply(root, *corruption)
        code, _, err = run(["collect", str(root)], capsys)
        check_outcome(code, err)
        assert (root / "notes.txt").read_text() == "the user's"
        if code == 0:
            reference = _rows(small_store / "summary.csv")
            for row in _rows(root / "summary.csv"):
                assert row == reference[0] if row["draws"] == "2" else row["draws"] == "1"
