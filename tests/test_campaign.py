import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from clrough.campaign import load_campaign, parse_campaign, sweep
from clrough.cli import main
from clrough.errors import ParameterError
from clrough.store import Store, task_key

SMALL = """
draws = 3
seed = 4
[[grid]]
alpha = [3.5, 4.0]
b = 0.46
L_tilde = {start = 6, stop = 10, num = 2}
"""


def write(tmp_path, text, name="c.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def stored(root):
    """{key: d0 bytes} of a store: what must be identical between runs."""
    store = Store(root)
    return {p.stem: store.read(p).d0.tobytes() for p in sorted(store.draws.glob("*.npz"))}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The small campaign run once, uninterrupted, with one worker."""
    root = tmp_path_factory.mktemp("reference")
    campaign = load_campaign(write(root, SMALL))
    report = sweep(campaign, root / "store", workers=1, progress=False)
    assert report.failures == [] and report.total == 12
    return root / "store"


def test_expansion_order_and_seeds():
    c = parse_campaign(
        {"draws": 2, "seed": 1, "grid": [{"alpha": [4.0, 3.5], "b": 0.46, "L_tilde": [10, 6]}]}
    )
    assert c.cases == ((4.0, 0.46, 10.0), (4.0, 0.46, 6.0), (3.5, 0.46, 10.0), (3.5, 0.46, 6.0))
    tasks = c.tasks()
    assert [t["draw"] for t in tasks[:4]] == [0, 1, 0, 1]
    assert len({task_key(t) for t in tasks}) == len(tasks)


@pytest.mark.parametrize(
    "text, key",
    [
        ("draws = 2\ncolour = 1\n[[grid]]\nalpha = 4\nb = 0.5\nL_tilde = 10\n", "colour"),
        ("[[grid]]\nalpha = 4\nb = 0.5\nL_tilde = 10\nbeta = 1\n", "grid[0].beta"),
        (
            "[constraints]\nmin_Ls = 3\n[[grid]]\nalpha = 4\nb = 0.5\nL_tilde = 10\n",
            "constraints.min_Ls",
        ),
        (
            "[[grid]]\nalpha = 4\nb = 0.5\nL_tilde = {start = 20, stop = 10, num = 3}\n",
            "grid[0].L_tilde",
        ),
        ("[[grid]]\nalpha = []\nb = 0.5\nL_tilde = 10\n", "grid[0].alpha"),
        (
            "[constraints]\nmax_Ls = 5\n[[grid]]\nalpha = 4\nb = 0.5\nL_tilde = [10, 20]\n",
            "grid[0]",
        ),
        ("[[grid]]\nalpha = 4\nb = 0.5\nL_tilde = [1, 2]\n", "grid[0]"),
        ("draws = 0\n[[grid]]\nalpha = 4\nb = 0.5\nL_tilde = 10\n", "draws"),
        ("[[grid]]\nalpha = 4\nb = 0.5\n", "grid[0].L_tilde"),
    ],
)
def test_bad_campaign_is_refused_naming_the_key(tmp_path, capsys, text, key):
    path = write(tmp_path, text)
    with pytest.raises(ParameterError) as err:
        load_campaign(path)
    assert key in err.value.name
    assert main(["sweep", str(path), "--out", str(tmp_path / "store"), "--quiet"]) == 2
    assert key in capsys.readouterr().err
    assert not (tmp_path / "store").exists()


def test_builtin_campaigns_expand():
    paper = load_campaign("paper")
    assert paper.draws == 15
    assert (4.0, 0.46, 1389.0) in paper.cases
    assert any(s[:3] == (4.0, 0.46, 1.5) for s in paper.skipped)  # kL > kl: no plateau
    alphas = {c[0] for c in paper.cases}
    assert min(alphas) == 3.0 and max(alphas) == 4.0
    assert len(load_campaign("paper-small").tasks()) < len(paper.tasks())


@pytest.mark.slow
def test_store_and_summary_do_not_depend_on_workers_or_halves(tmp_path, reference):
    campaign = load_campaign(write(tmp_path, SMALL))
    two = tmp_path / "two"
    sweep(campaign, two, workers=2, progress=False)
    assert stored(two) == stored(reference)
    assert (two / "summary.csv").read_text() == (reference / "summary.csv").read_text()

    halves = tmp_path / "halves"
    first = load_campaign(write(tmp_path, SMALL.replace("[3.5, 4.0]", "[3.5]"), "half.toml"))
    sweep(first, halves, workers=1, progress=False)
    assert len(stored(halves)) == 6
    report = sweep(campaign, halves, workers=1, progress=False)
    assert report.skipped_done == 6
    assert stored(halves) == stored(reference)
    assert (halves / "summary.csv").read_text() == (reference / "summary.csv").read_text()


def test_summary_csv_rows(reference):
    lines = (reference / "summary.csv").read_text().splitlines()
    header = lines[0].split(",")
    assert len(lines) == 1 + 4
    row = dict(zip(header, lines[1].split(",")))
    assert int(row["draws"]) == 3
    assert float(row["N"]) == pytest.approx(4 / np.pi * float(row["L_tilde"]) ** 2)
    assert main(["collect", str(reference)]) == 0


@pytest.mark.slow
def test_truncated_result_is_detected_and_recomputed(tmp_path, reference, caplog):
    root = tmp_path / "store"
    campaign = load_campaign(write(tmp_path, SMALL))
    sweep(campaign, root, workers=1, progress=False)
    victim = sorted((root / "draws").glob("*.npz"))[3]
    victim.write_bytes(victim.read_bytes()[:500])
    report = sweep(campaign, root, workers=1, progress=False)
    assert len(report.recomputed) == 1 and victim.name in report.recomputed[0]
    assert "recomputing" in caplog.text  # a warning of clrough.campaign
    assert stored(root) == stored(reference)


@pytest.mark.slow
def test_draws_of_another_result_version_never_mix(tmp_path, reference, monkeypatch, caplog):
    """A store filled by an older clrough (another grid) is recomputed, not merged: its draws
    are reported as stale and left out of the cases and summary.csv."""
    import clrough.store as store
    from clrough.store import cases

    root = tmp_path / "store"
    old = [Store(reference).read(p) for p in sorted(Store(reference).draws.glob("*.npz"))]
    Store(root).draws.mkdir(parents=True)
    Store(root).scope("an earlier campaign", [draw.meta["task"] for draw in old])
    with monkeypatch.context() as patch:  # what the previous result version wrote
        patch.setattr(store, "RESULT_VERSION", store.RESULT_VERSION - 1)
        for draw in old:
            meta = draw.meta
            Store(root).write(
                meta["task"],
                draw.d0,
                {"summary": meta["summary"], "task_seed": meta["task_seed"]},
                draw.contacts,
            )
    found, rejected = cases(root)
    assert found == [] and len(rejected) == 12 and all("stale" in r for r in rejected)
    report = sweep(load_campaign(write(tmp_path, SMALL)), root, workers=1, progress=False)
    assert report.skipped_done == 0 and report.failures == []
    found, rejected = cases(root)
    assert [c.draws for c in found] == [3] * 4 and len(rejected) == 12
    assert "stale" in caplog.text  # collect names what it left out (a warning)


@pytest.mark.slow
@pytest.mark.parametrize(
    "change", [("seed = 4", "seed = 5"), ("draws = 3", "draws = 3\nkL_factor = 1.2")]
)
def test_a_store_returns_only_its_campaigns_draws(tmp_path, reference, change):
    """Another campaign swept into the same store (another seed, another kL factor): its
    cases hold exactly its own draws; the first campaign's files are reported as foreign."""
    import shutil

    from clrough.store import cases

    root = tmp_path / "store"
    shutil.copytree(reference, root)
    other = load_campaign(write(tmp_path, SMALL.replace(*change)))
    report = sweep(other, root, workers=1, progress=False)
    assert report.skipped_done == 0 and report.failures == []
    found, rejected = cases(root)
    assert len(found) == 4 and len(rejected) == 12 and all("foreign" in r for r in rejected)
    wanted = {tuple(sorted(t.items())) for t in other.tasks()}
    for case in found:
        assert case.summary["draw_indices"] == [0, 1, 2] and case.draws == 3
    stored_tasks = {tuple(sorted(d.meta["task"].items())) for d in Store(root).contents()[0]}
    assert stored_tasks == wanted


def test_a_file_under_another_tasks_name_is_not_used(tmp_path, reference):
    import shutil

    from clrough.store import cases

    root = tmp_path / "store"
    shutil.copytree(reference, root)
    first, second = sorted((root / "draws").glob("*.npz"))[:2]
    first.write_bytes(second.read_bytes())  # the key inside no longer matches the name
    found, rejected = cases(root)
    assert len(rejected) == 1 and first.name in rejected[0]
    assert sum(case.draws for case in found) == 11


def _claim(root, task, pid):
    import socket

    path = Store(root).claim_path(task)
    path.parent.mkdir(parents=True, exist_ok=True)
    Store(root).scope("the other sweep's", [task])  # as the other sweep made it
    path.write_text(json.dumps({"host": socket.gethostname(), "pid": pid, "time": time.time()}))
    return path


@pytest.mark.slow
def test_a_draw_claimed_by_a_live_sweep_is_left_to_it(tmp_path):
    root = tmp_path / "store"
    campaign = load_campaign(write(tmp_path, SMALL))
    held = _claim(root, campaign.tasks()[5], os.getpid())  # this process is alive
    report = sweep(campaign, root, workers=1, progress=False)
    assert (report.computed, report.claimed) == (11, 1) and held.exists()
    held.unlink()  # the other sweep "ends" without it
    report = sweep(campaign, root, workers=1, progress=False)
    assert (report.skipped_done, report.computed, report.claimed) == (11, 1, 0)
    assert not list((root / "draws").glob("*.claim"))


@pytest.mark.slow
@pytest.mark.parametrize("reaped", [True, False])
def test_a_claim_left_by_a_dead_process_is_taken_over(tmp_path, reference, reaped):
    """Its process is gone, or a zombie (killed, its parent killed too, not yet reaped)."""
    root = tmp_path / "store"
    campaign = load_campaign(write(tmp_path, SMALL))
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    if reaped:
        dead.wait()
    else:
        while Path(f"/proc/{dead.pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z":
            time.sleep(0.01)
    _claim(root, campaign.tasks()[0], dead.pid)
    report = sweep(campaign, root, workers=1, progress=False)
    dead.wait()
    assert (report.computed, report.claimed) == (12, 0)
    assert stored(root) == stored(reference)


@pytest.mark.slow
def test_two_concurrent_sweeps_compute_each_draw_once(tmp_path):
    """Two sweeps of one campaign on one store, started together: every draw is computed by
    one of them (their counts add up to the tasks), and the store is whole."""
    text = SMALL.replace("draws = 3", "draws = 12")
    campaign = write(tmp_path, text)
    out = tmp_path / "store"
    procs = [
        subprocess.Popen(
            _sweep_command(campaign, out, "--workers", "1"),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(2)
    ]
    outputs = [p.communicate(timeout=300) for p in procs]
    assert all(p.returncode == 0 for p in procs), outputs
    computed = [int(o.split(" computed")[0].rsplit(" ", 1)[1]) for o, _ in outputs]
    assert sum(computed) == 48
    assert len(Store(out).contents()[0]) == 48 and not list((out / "draws").glob("*.claim"))


def test_analyze_one_case_of_a_store(tmp_path, reference, capsys):
    import shutil

    root = tmp_path / "store"
    shutil.copytree(reference, root)
    assert main(["analyze", str(root)]) == 2  # four cases: which one?
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--case" in err and "3.5,0.46,6" in err
    assert main(["analyze", str(root), "--case", "3.5,0.46,6"]) == 0
    assert "EVT+1/2" in capsys.readouterr().out
    result = json.loads((root / "analysis" / "alpha3.5-b0.46-L6.json").read_text())
    assert result["run"]["params"]["draws"] == 3 and result["run"]["params"]["alpha"] == 3.5
    assert main(["analyze", str(root), "--case", "3.5,0.46,7"]) == 2
    assert "invalid --case" in capsys.readouterr().err


@pytest.mark.slow
def test_figures_of_one_case_of_a_store(tmp_path, reference, capsys):
    figs = tmp_path / "figs"
    assert main(["figures", str(reference), "--out", str(figs), "--case", "4,0.46,10"]) == 0
    fig7 = json.loads((figs / "fig7.json").read_text())
    assert [(p["alpha"], p["b"], p["L_tilde"]) for p in fig7["points"]] == [(4.0, 0.46, 10.0)]
    assert "fig6: not drawn" in capsys.readouterr().err  # one case has one slider size


def _sweep_command(campaign, out, *extra):
    return [
        sys.executable,
        "-m",
        "clrough.cli",
        "sweep",
        str(campaign),
        "--out",
        str(out),
        "--quiet",
        *extra,
    ]


@pytest.mark.slow
def test_killed_sweep_resumes_to_the_same_results(tmp_path):
    text = SMALL.replace("draws = 3", "draws = 8")
    campaign = write(tmp_path, text)
    out = tmp_path / "killed"
    proc = subprocess.Popen(
        _sweep_command(campaign, out, "--workers", "1"),
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    while len(list((out / "draws").glob("*.npz"))) < 3 and time.monotonic() < deadline:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done_at_kill = len(list((out / "draws").glob("*.npz")))
    assert 3 <= done_at_kill < 32
    assert subprocess.run(_sweep_command(campaign, out, "--workers", "1")).returncode == 0
    fresh = tmp_path / "fresh"
    sweep(load_campaign(campaign), fresh, workers=1, progress=False)
    assert stored(out) == stored(fresh)
    assert (out / "summary.csv").read_text() == (fresh / "summary.csv").read_text()


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_external_scheduler_and_worker(tmp_path, reference):
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    bindir = Path(sys.executable).parent
    scheduler = subprocess.Popen(
        [
            bindir / "dask",
            "scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            str(port),
            "--no-dashboard",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    worker = subprocess.Popen(
        [
            bindir / "dask",
            "worker",
            address,
            "--nworkers",
            "1",
            "--nthreads",
            "1",
            "--no-dashboard",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        out = tmp_path / "cluster"
        result = subprocess.run(
            _sweep_command(write(tmp_path, SMALL), out, "--scheduler", address), timeout=300
        )
        assert result.returncode == 0
        assert stored(out) == stored(reference)
    finally:
        for p in (worker, scheduler):
            p.terminate()
            p.wait(timeout=30)


def test_scan_method_does_not_change_the_store_key():
    """Both scan methods give the same d0 bit for bit: a draw is stored once for either."""
    spec = {"draws": 1, "grid": [{"alpha": 4.0, "b": 0.46, "L_tilde": 10}]}
    pruned = parse_campaign(spec).tasks()
    brute = parse_campaign({**spec, "scan": "brute"}).tasks()
    assert pruned[0]["scan"] == "pruned" and brute[0]["scan"] == "brute"
    assert task_key(pruned[0]) == task_key(brute[0])
    assert task_key(pruned[0]) != task_key({**pruned[0], "fft": "vkfft"})


@pytest.mark.slow
def test_tilted_campaign_stores_both_sliders(tmp_path, reference):
    """A tilted campaign: the same fixed d0 as the fixed campaign's draws (same seeds), the
    tilted slider's arrays in every stored draw and case, and fixed campaigns' task keys
    unchanged (their tasks name no slider freedom)."""
    from clrough.store import cases

    tilted = load_campaign(write(tmp_path, 'slider_dof = "tilt"\n' + SMALL))
    assert all(t["slider_dof"] == "tilt" for t in tilted.tasks())
    assert "slider_dof" not in load_campaign(write(tmp_path, SMALL, "f.toml")).tasks()[0]
    report = sweep(tilted, tmp_path / "store", workers=1, progress=False)
    assert report.failures == [] and report.computed == 12
    fixed_cases, _ = cases(reference)
    tilted_cases, rejected = cases(tmp_path / "store")
    assert rejected == []
    for fixed, tilt in zip(fixed_cases, tilted_cases):
        assert np.array_equal(fixed.d0.view(np.uint32), tilt.d0.view(np.uint32))
        assert tilt.tilt["d_tilt"].shape == tilt.d0.shape
        assert (tilt.tilt["d_tilt"] <= tilt.d0 + 1e-6).all()
        assert tilt.summary["tilt"]["mean"]["value"] < tilt.value("mean")


@pytest.mark.parametrize(
    "line, key", [('slider_dof = "wobble"', "slider_dof"), ("load_point = [0.5, 3]", "load_point")]
)
def test_tilt_keys_are_checked(tmp_path, line, key):
    with pytest.raises(ParameterError) as err:
        load_campaign(write(tmp_path, line + "\n" + SMALL))
    assert key in err.value.name
