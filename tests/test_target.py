"""Draws until a target standard error (clrough.target): the rule, simulate --target-se,
a campaign's target_se, the summary fields, the bootstrap intervals, the refusals."""

import csv
import json

import numpy as np
import pytest

from clrough.analysis import bootstrap_ci
from clrough.campaign import parse_campaign, sweep
from clrough.cli import main
from clrough.errors import ParameterError
from clrough.model import Model
from clrough.simulate import simulate
from clrough.store import Store
from clrough.summary import Summary
from clrough.target import MIN_DRAWS, Target, parse_target, standard_error


def test_rule_is_tested_only_at_checkpoints_and_stops_at_the_first():
    rng = np.random.default_rng(1)
    means = 3 + 0.1 * rng.standard_normal(200)
    target = Target(0.02, max_draws=200)
    decision = target.decide(means)
    n = decision.draws
    assert decision.reason == "target reached" and n % MIN_DRAWS == 0
    assert standard_error(means[:n]) <= 0.02
    assert all(standard_error(means[:k]) > 0.02 for k in range(MIN_DRAWS, n, MIN_DRAWS))
    assert target.decide(means[: n - 1]) is None  # not decided before its checkpoint
    capped = Target(1e-6, max_draws=12).decide(means)
    assert (capped.draws, capped.reason) == (12, "max draws")  # the cap is a checkpoint too
    relative = parse_target("1%", 200).decide(means)
    assert standard_error(means[: relative.draws]) <= 0.01 * means[: relative.draws].mean()


@pytest.mark.parametrize("case, target", [((4.0, 0.46, 8), "1%"), ((3.5, 0.46, 10), 0.03)])
def test_same_draws_whatever_the_batch(device, case, target):
    model = Model.from_dimensionless(*case)
    goal = parse_target(target, 25)
    runs = [simulate(model, seed=3, device=device, target=goal, batch=b) for b in (1, 7)]
    assert np.array_equal(runs[0].d0, runs[1].d0)
    for key in ("params", "per_draw", "target", "scan_pairs"):
        assert runs[0].summary[key] == runs[1].summary[key]
    record, n = runs[0].summary["target"], len(runs[0].d0)
    assert runs[0].summary["params"]["draws"] == n
    assert record["standard_error"] <= record["threshold"] or (
        record["reason"] == "max draws" and n == 25
    )
    # draw k is the surfaces (seed, k): the first n draws of a plain run
    assert np.array_equal(simulate(model, draws=n, seed=3, device=device).d0, runs[0].d0)
    Summary.from_json(json.loads(json.dumps(runs[0].summary)))  # a valid summary


def _campaign(target):
    return parse_campaign(
        {
            "seed": 2,
            "target_se": target,
            "max_draws": 25,
            "grid": [{"alpha": 4.0, "b": 0.46, "L_tilde": [6, 8]}],
        },
        "se",
    )


def _files(root):
    return {p.name: p.read_bytes() for p in (root / "draws").glob("*.npz")}


@pytest.mark.slow
def test_sweep_same_draws_for_1_and_2_workers_and_a_tighter_rerun_adds(tmp_path):
    one, two = tmp_path / "one", tmp_path / "two"
    sweep(_campaign("3%"), one, workers=1, progress=False)
    sweep(_campaign("3%"), two, workers=2, progress=False)
    assert _files(one).keys() == _files(two).keys()
    assert all(
        np.array_equal(Store(one).read(one / "draws" / k).d0, Store(two).read(two / "draws" / k).d0)
        for k in _files(one)
    )
    before = _files(one)
    report = sweep(_campaign("1%"), one, workers=1, progress=False)
    after = _files(one)
    assert report.skipped_done == len(before) and report.computed == len(after) - len(before)
    assert len(after) > len(before) and all(after[k] == v for k, v in before.items())
    rows = list(csv.DictReader(open(one / "summary.csv")))
    for row in rows:
        se, goal = float(row["standard_error"]), float(row["target_se"])
        assert (row["stop_reason"] == "target reached" and se <= goal) or (
            row["stop_reason"] == "max draws" and row["draws"] == "25"
        )
        assert np.isclose(goal, 0.01 * float(row["mean"]))


def test_bootstrap_intervals_cover_and_are_deterministic():
    rng = np.random.default_rng(0)
    samples = rng.normal(1.0, 0.5, (300, 20))
    hits = 0
    for row in samples:
        ci = bootstrap_ci({"mean": row})
        hits += ci["mean"]["low"] <= 1.0 <= ci["mean"]["high"]
        assert ci["mean"]["low"] < row.mean() < ci["mean"]["high"]
    assert 0.88 <= hits / len(samples) <= 0.99  # 95 % nominal; percentile runs a bit short
    assert bootstrap_ci({"mean": samples[0]}) == bootstrap_ci({"mean": samples[0]})
    assert bootstrap_ci({"mean": samples[0, :1]}) is None


def test_analyze_prints_and_writes_the_intervals(tmp_path, capsys):
    out = tmp_path / "run"
    assert (
        main(
            [
                "simulate",
                "--alpha",
                "4",
                "--b",
                "0.46",
                "--L",
                "6",
                "--target-se",
                "5%",
                "--max-draws",
                "10",
                "--quiet",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["target"]["reason"] in ("target reached", "max draws")
    assert main(["analyze", str(out)]) == 0
    assert "95 % bootstrap interval" in capsys.readouterr().out
    result = json.loads((out / "analysis.json").read_text())
    for k in ("mean", "std", "skew"):
        ci = result["confidence"][k]
        assert ci["low"] <= result["moments"][k]["value"] <= ci["high"]


@pytest.mark.parametrize(
    "extra, name",
    [
        (["--target-se", "0"], "--target-se"),
        (["--target-se", "-0.1"], "--target-se"),
        (["--target-se", "nan"], "--target-se"),
        (["--target-se", "inf"], "--target-se"),
        (["--target-se", "abc"], "--target-se"),
        (["--target-se", "0%"], "--target-se"),
        (["--target-se", "150%"], "--target-se"),
        (["--target-se", "1%", "--max-draws", "4"], "--max-draws"),
        (["--target-se", "1%", "--max-draws", "7.5"], "--max-draws"),
        (["--max-draws", "20"], "--max-draws"),
        (["--target-se", "1%", "--draws", "10"], "--draws"),
    ],
)
def test_bad_target_exits_2_with_one_line_and_no_output(tmp_path, capsys, extra, name):
    out = tmp_path / "run"
    args = ["simulate", "--alpha", "4", "--b", "0.46", "--L", "6", "--quiet", "--out", str(out)]
    assert main([*args, *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"invalid {name}" in err
    assert not out.exists()


@pytest.mark.parametrize(
    "keys, name",
    [
        ({"target_se": "0%"}, "target_se"),
        ({"target_se": 0.01, "draws": 5}, "draws"),
        ({"max_draws": 20}, "max_draws"),
        ({"target_se": 0.01, "max_draws": 2}, "max_draws"),
    ],
)
def test_bad_campaign_target_is_refused_naming_the_key(keys, name):
    with pytest.raises(ParameterError, match=f"se: {name}"):
        parse_campaign({**keys, "grid": [{"alpha": 4.0, "b": 0.46, "L_tilde": 8}]}, "se")
