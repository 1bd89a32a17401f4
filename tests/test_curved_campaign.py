"""Campaign axes beyond (alpha, b, L_tilde): R_tilde and the slider's statistics (issue 22).
Existing campaigns' tasks, seeds and store keys must not change; a store's cases split by
the extra axes; each stored draw is the simulation of its task."""

import csv

import numpy as np
import pytest

from clrough.campaign import load_campaign, parse_campaign, sweep, task_seed
from clrough.cli import main
from clrough.errors import ParameterError
from clrough.model import CASE_AXES, Model
from clrough.results import store_case
from clrough.simulate import simulate
from clrough.store import cases, task_key
from clrough.surface.form import SliderForm

GRID = {"alpha": 4.0, "b": 0.46, "L_tilde": 8}
CURVED = {
    "draws": 2,
    "seed": 3,
    "slider_form": "sphere",
    "grid": [{**GRID, "R_tilde": [1.0, 4.0]}, {**GRID, "R_tilde": 2.0, "slider_rq": [0.0, 0.5]}],
}


def test_extra_axes_expand_and_old_tasks_are_unchanged():
    c = parse_campaign(CURVED)
    assert c.extra_axes == ("R_tilde", "slider_rq")
    assert c.cases == (
        (4.0, 0.46, 8.0, 1.0, None),
        (4.0, 0.46, 8.0, 4.0, None),
        (4.0, 0.46, 8.0, 2.0, 0.0),
        (4.0, 0.46, 8.0, 2.0, 0.5),
    )
    tasks = c.tasks()
    assert len(tasks) == 8 and all(t["slider_form"] == "sphere" for t in tasks)
    assert "slider_rq" not in tasks[0] and tasks[-1]["slider_rq"] == 0.5
    assert len({task_key(t) for t in tasks}) == 8 and len({task_seed(t) for t in tasks}) == 8
    # a campaign without the axes: its tasks have none of their fields, and its seeds
    # are the (seed, alpha, b, L_tilde, draw) hash they always were
    flat = parse_campaign({"draws": 1, "grid": [GRID]}).tasks()[0]
    assert set(flat) == {"alpha", "b", "L_tilde", "draw", "seed", "kL_factor", "fft", "scan"}
    assert task_seed({**flat, "R_tilde": 1.0, "slider_form": "sphere"}) != task_seed(flat)
    paper = load_campaign("paper-small")
    assert paper.extra_axes == () and all(len(case) == 3 for case in paper.cases)


def test_every_registered_axis_is_a_grid_key_checked_by_its_domain():
    for name in CASE_AXES:
        form = {"slider_form": "sphere"} if name != "R_tilde" else {}
        extra = {} if name == "R_tilde" else {"R_tilde": 5.0}
        with pytest.raises(ParameterError) as err:
            parse_campaign(
                {"slider_form": "sphere", **form, "grid": [{**GRID, **extra, name: -100.0}]}
            )
        assert name in err.value.name


@pytest.mark.parametrize(
    "spec, key",
    [
        ({"grid": [{**GRID, "R_tilde": 3.0}]}, "R_tilde"),  # flat form: no radius
        ({"slider_form": "sphere", "grid": [GRID]}, "R_tilde"),  # curved: a radius
        ({"slider_form": "cone", "grid": [{**GRID, "R_tilde": 3.0}]}, "slider_form"),
        (
            {"slider_form": "sphere", "slider_dof": "tilt", "grid": [{**GRID, "R_tilde": 3.0}]},
            "slider_dof",
        ),
        ({"grid": [{**GRID, "slider_b": 1e-9}]}, "grid"),  # kL > the slider's kl: no case
    ],
)
def test_bad_curved_campaigns_are_refused_naming_the_key(spec, key):
    with pytest.raises(ParameterError) as err:
        parse_campaign(spec)
    assert key in err.value.name


@pytest.mark.slow
def test_curved_sweep_stores_each_case_as_its_simulation(tmp_path, capsys):
    campaign = parse_campaign(CURVED)
    report = sweep(campaign, tmp_path / "store", workers=1, progress=False)
    assert report.failures == [] and report.computed == 8
    found, rejected = cases(tmp_path / "store")
    assert rejected == [] and len(found) == 4
    tasks = campaign.tasks()
    for case in campaign.cases:
        fields = campaign.case_fields(case)
        model = Model.from_dimensionless(4.0, 0.46, 8, slider_rq=fields.get("slider_rq"))
        stored = next(
            c
            for c in found
            if c.extras.get("R_tilde") == fields["R_tilde"]
            and c.extras.get("slider_rq", 1.0) == fields.get("slider_rq", 1.0)
        )
        runs = [
            simulate(
                model,
                draws=1,
                seed=task_seed(t),
                slider_form=SliderForm("sphere", fields["R_tilde"]),
            )
            for t in tasks
            if {k: t.get(k) for k in fields} == fields
        ]
        assert np.array_equal(stored.d0, np.concatenate([r.d0 for r in runs]))
        # the case's footprint: the worst of its draws'
        assert stored.summary["footprint"]["height_range"] == max(
            r.summary["footprint"]["height_range"] for r in runs
        )
    assert len({c.label for c in found}) == 4
    # analyze picks a case by its extras; the bare (alpha, b, L_tilde) is ambiguous
    store = str(tmp_path / "store")
    assert main(["analyze", store, "--case", "4,0.46,8", "--quiet"]) == 2
    assert "R_tilde" in capsys.readouterr().err
    assert main(["analyze", store, "--case", "4,0.46,8,R_tilde=4", "--quiet"]) == 0
    assert list((tmp_path / "store" / "analysis").glob("*R_tilde4*.json"))
    # R_tilde 2 alone is its two slider_rq cases; each case's own label picks it
    assert main(["analyze", store, "--case", "4,0.46,8,R_tilde=2", "--quiet"]) == 2
    assert "slider_rq" in capsys.readouterr().err
    for c in found:
        assert store_case(store, (*c.key, *c.extras.items())).label == c.label
    # summary.csv tells the rows apart
    rows = list(csv.DictReader(open(tmp_path / "store" / "summary.csv")))
    assert {r["slider_form"] for r in rows} == {"sphere"}
    assert sorted((r["R_tilde"], r["slider_rq"]) for r in rows) == [
        ("1", ""),
        ("2", "0"),
        ("2", "0.5"),
        ("4", ""),
    ]
