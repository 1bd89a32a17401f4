"""One summary builder: every producer's summary.json round-trips through Summary."""

import json

import numpy as np
import pytest

from clrough.measured import scan_measured
from clrough.model import Model, WhiteNoise
from clrough.simulate import simulate
from clrough.summary import Summary


def round_trips(summary: dict) -> None:
    as_written = json.loads(json.dumps(summary))  # what summary.json holds
    assert Summary.from_json(as_written).to_json() == as_written
    assert list(Summary.from_json(as_written).to_json()) == list(as_written)  # and its order


@pytest.mark.parametrize("slider_dof", ["fixed", "tilt"])
def test_simulate_summaries_round_trip(device, slider_dof):
    run = simulate(
        Model.from_dimensionless(4, 0.46, 6), draws=2, seed=1, device=device, slider_dof=slider_dof
    )
    round_trips(run.summary)
    assert ("tilt" in run.summary) == (slider_dof == "tilt")
    round_trips(simulate(WhiteNoise(16), draws=2, seed=1, device=device).summary)


def test_scan_summaries_round_trip(device):
    rng = np.random.default_rng(3)
    run = scan_measured(
        rng.standard_normal((40, 200)), rng.standard_normal((40, 40)), dx=0.1, device=device
    )
    round_trips(run.summary)
    assert run.summary["measured"]["d0_unit_is"] == "measured Rq*"


def test_fields_of_a_newer_schema_are_kept():
    run = json.loads(json.dumps(simulate(WhiteNoise(16), draws=1, seed=1).summary))
    run["from_the_future"] = {"x": 1}
    assert Summary.from_json(run).to_json()["from_the_future"] == {"x": 1}


@pytest.mark.parametrize(
    "edit",
    [
        lambda s: s.pop("N"),
        lambda s: s.update(N=-1.0),
        lambda s: s["mean"].update(value="high"),
        lambda s: s.update(params=[]),
        lambda s: s["grid"].update(positions=True),
    ],
)
def test_a_summary_missing_what_readers_use_is_refused(edit):
    run = json.loads(json.dumps(simulate(WhiteNoise(16), draws=1, seed=1).summary))
    edit(run)
    with pytest.raises((KeyError, TypeError)):
        Summary.from_json(run)


@pytest.mark.slow
def test_a_store_case_summary_round_trips(tmp_path):
    """A store's case summary is a Summary too (built by it from its draws), tilted or not."""
    from clrough.campaign import parse_campaign, sweep
    from clrough.store import cases

    for name, tilt in (("fixed", {}), ("tilt", {"slider_dof": "tilt"})):
        campaign = parse_campaign(
            {"draws": 2, "seed": 4, **tilt, "grid": [{"alpha": 4.0, "b": 0.46, "L_tilde": 6}]}, name
        )
        sweep(campaign, tmp_path / name, workers=1, progress=False)
        [case], rejected = cases(tmp_path / name)
        assert rejected == [] and case.summary["params"]["draws"] == 2
        assert case.summary["draw_indices"] == [0, 1] and len(case.summary["task_seeds"]) == 2
        assert ("tilt" in case.summary) == bool(tilt)
        round_trips(case.summary)
