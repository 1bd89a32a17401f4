"""A store's cases: its draws grouped by (alpha, b, L_tilde) and their extra axes, each group one
:class:`clrough.case.Case` whose summary is built by :class:`clrough.summary.Summary`."""

from __future__ import annotations

import json
from dataclasses import fields
from pathlib import Path

import numpy as np

from ..case import TILT_FILES, Case
from ..model import extra_values
from ..summary import MOMENTS, Summary, footprint_record
from ..target import Target, draw_means
from .draws import StoredDraw
from .folder import Store

STATISTICS = ("per_draw", *MOMENTS, "tilt")  # the fields Summary.of computes from the traces


def case_key(task: dict) -> tuple:
    """``(alpha, b, L_tilde)`` of a task, then its curved form and extra axes as ``(name,
    value)`` pairs where it has them: the case it is a draw of."""
    extras = [("slider_form", task["slider_form"])] if "slider_form" in task else []
    return (task["alpha"], task["b"], task["L_tilde"], *extras, *extra_values(task).items())


def cases(root: str | Path) -> tuple[list[Case], list[str]]:
    """``(cases, rejected)``: the store's cases (:class:`clrough.case.Case`), and the reasons
    of the files left out (see :meth:`Store.contents`).

    A case stacks its finished draws in draw order (contacts None if a draw lacks them); its
    summary is the first draw's, with ``params.draws``, ``per_draw``, ``mean``, ``std``,
    ``skew``, ``tilt`` (when every draw has the tilted slider's arrays) and ``timings``
    recomputed over all of them, and ``draw_indices`` and ``task_seeds`` added.
    """
    store = Store(root)
    draws, rejected = store.contents()
    target = store.target()
    groups = {}
    for draw in draws:
        groups.setdefault(case_key(draw.meta["task"]), []).append(draw)
    return [
        _case(sorted(groups[key], key=lambda d: d.meta["task"]["draw"]), target)
        for key in sorted(groups)
    ], rejected


def _case(members: list[StoredDraw], target: Target | None = None) -> Case:
    """The Case of one case key's stored draws, in draw order (``target``: the
    campaign's, recorded in its summary)."""
    d0 = np.stack([m.d0 for m in members])
    contacts = [m.contacts for m in members]
    tilt = None
    if all(m.tilt is not None for m in members):
        tilt = {name: np.stack([m.tilt[name] for m in members]) for name in TILT_FILES}
    summary = _summary(members, d0, tilt)
    summary.target = None if target is None else target.record(draw_means(d0))
    return Case(
        d0=d0,
        summary=summary.to_json(),
        tilt=tilt,
        contacts=None if any(c is None for c in contacts) else np.stack(contacts),
    )


def _summary(
    members: list[StoredDraw], d0: np.ndarray, tilt: dict[str, np.ndarray] | None
) -> Summary:
    """The Summary of a case's draws ``d0`` (and ``tilt``): the first draw's fields but the
    statistics, those of all of them, their draws, timings summed, draw indices, task seeds,
    and a curved slider's footprint over all of them."""
    first = Summary.from_json(json.loads(json.dumps(members[0].meta["summary"])))  # a copy
    kept = {f.name: getattr(first, f.name) for f in fields(Summary) if f.name not in STATISTICS}
    kept["params"] = {**first.params, "draws": len(members)}
    kept["timings"] = {
        k: sum(m.meta["summary"]["timings"][k] for m in members) for k in first.timings
    }
    kept["draw_indices"] = [m.meta["task"]["draw"] for m in members]
    kept["task_seeds"] = [m.meta["task_seed"] for m in members]
    if first.footprint is not None:  # a curved slider: the worst of its draws
        kept["footprint"] = footprint_record(
            first.footprint["edge_sag"],
            [m.meta["summary"]["footprint"]["height_range"] for m in members],
        )
    scale = None if tilt is None else first.tilt["rq_star_over_lambda0"]
    return Summary.of(d0, tilt=tilt, rq_star_over_lambda0=scale, **kept)
