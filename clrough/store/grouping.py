"""A store's cases: its draws grouped by (alpha, b, L_tilde), each group one
:class:`clrough.case.Case`."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..analysis import moments, tilt_summary
from ..case import MOMENTS, TILT_FILES, Case
from .draws import StoredDraw
from .folder import Store


def case_key(task: dict) -> tuple[float, float, float]:
    """``(alpha, b, L_tilde)`` of a task: the case it is a draw of."""
    return (task["alpha"], task["b"], task["L_tilde"])


def cases(root: str | Path) -> tuple[list[Case], list[str]]:
    """``(cases, rejected)``: the store's cases (:class:`clrough.case.Case`), and the reasons
    of the files left out (see :meth:`Store.contents`).

    A case stacks its finished draws in draw order (contacts None if a draw lacks them); its
    summary is the first draw's, with ``params.draws``, ``per_draw``, ``mean``, ``std``,
    ``skew`` and ``timings`` recomputed over all of them, and ``draw_indices`` and
    ``task_seeds`` added.
    """
    draws, rejected = Store(root).contents()
    groups = {}
    for draw in draws:
        groups.setdefault(case_key(draw.meta["task"]), []).append(draw)
    return [_case(sorted(groups[key], key=lambda d: d.meta["task"]["draw"]))
            for key in sorted(groups)], rejected


def _case(members: list[StoredDraw]) -> Case:
    """The Case of one (alpha, b, L_tilde)'s stored draws, in draw order."""
    d0 = np.stack([m.d0 for m in members])
    first = members[0].meta["summary"]
    summary = json.loads(json.dumps(first))
    stats = moments(d0)
    summary["params"]["draws"] = len(members)
    summary["per_draw"] = [dict(zip(stats["per_draw"], v))
                           for v in zip(*stats["per_draw"].values())]
    summary.update({k: stats[k] for k in MOMENTS})
    summary["timings"] = {k: sum(m.meta["summary"]["timings"][k] for m in members)
                          for k in summary["timings"]}
    summary["draw_indices"] = [m.meta["task"]["draw"] for m in members]
    summary["task_seeds"] = [m.meta["task_seed"] for m in members]
    contacts = [m.contacts for m in members]
    tilt = None
    if all(m.tilt is not None for m in members):
        tilt = {name: np.stack([m.tilt[name] for m in members]) for name in TILT_FILES}
        summary["tilt"] = tilt_summary(tilt, first["tilt"]["rq_star_over_lambda0"])
    return Case(d0=d0, summary=summary, tilt=tilt,
                contacts=None if any(c is None for c in contacts) else np.stack(contacts))
