"""The rounds of a sweep: the tasks it runs, all at once, or with a target standard error
(``target_se``) round by round until each case's stopping rule (:mod:`clrough.target`) ends.

Each round asks, of every case still open, for its draws up to its next checkpoint; the
draws stored so far (of this sweep or an earlier one, in draw order) decide where each case
stops. The checkpoints depend on the draw count alone, so the cases stop at the same draws
whatever the workers; a tighter target only adds rounds, reusing the stored draws.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

from ..store import CorruptResult
from ..target import draw_means

if TYPE_CHECKING:
    from ..store import Store
    from .spec import Campaign


def rounds(campaign: Campaign, store: Store) -> Iterator[list[dict]]:
    """The tasks of each round (in the campaign's order; the last round's are the
    campaign's tasks, which the store records). Without a target: one round of all of them.
    With one, the next round is asked for once the last one's draws are stored; the rounds
    end when every case has stopped, or when a case lacks a draw it asked for (failed, or
    left to another sweep: a later sweep goes on from there)."""
    target = campaign.target
    if target is None:
        yield campaign.tasks()
        return
    means = {case: _stored_means(store, campaign, case, []) for case in campaign.cases}
    counts, open_cases = {}, []
    for case in campaign.cases:
        decision = target.decide(means[case])
        counts[case] = decision.draws if decision else target.checkpoint_after(len(means[case]))
        if decision is None:
            open_cases.append(case)
    while True:
        yield campaign.tasks(counts)
        if not open_cases:
            return
        for case in list(open_cases):
            if len(_stored_means(store, campaign, case, means[case])) < counts[case]:
                return
            decision = target.decide(means[case])
            if decision is None:
                counts[case] = target.checkpoint_after(counts[case])
            else:
                open_cases.remove(case)


def _stored_means(
    store: Store,
    campaign: Campaign,
    case: tuple,
    means: list[float],
) -> list[float]:
    """``means`` (each draw's mean of d0, Rq*, of the case's first draws) extended by the
    case's next stored draws, in draw order, up to the first one missing or not whole."""
    while len(means) < campaign.draws:
        task = campaign.tasks({**dict.fromkeys(campaign.cases, 0), case: len(means) + 1})[-1]
        try:
            d0 = store.read(store.path(task), task).d0
        except CorruptResult:  # missing, or not whole
            break
        means.append(float(draw_means(d0[None])[0]))
    return means
