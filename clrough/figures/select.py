"""Which cases a figure draws, and the analysis of each case, made once per campaign.

Figures name what they lack with :class:`MissingInput`. Cases are chosen by their shape
(alpha, b): the one nearest a target of the paper's (by ``|alpha - alpha_t| + |b - b_t|``),
the largest L_tilde first.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..case import Case
from ..results import analyze_case


class MissingInput(ValueError):
    """A figure's inputs are not in the campaign; the message says what is missing."""


def psd_cases(cases: Sequence[Case], figure: str, needed: int = 1) -> list[int]:
    """Indices of the PSD-model cases of the paper's geometry (flat slider like its track:
    no :attr:`~clrough.case.Case.extras`; curved ones are Figs. 12-13's).

    Raises
    ------
    MissingInput
        If there are fewer than ``needed``; ``figure`` (e.g. ``"Fig. 6"``) starts the message.
    """
    index = [i for i, case in enumerate(cases) if case.is_psd and not case.extras]
    if len(index) < needed:
        raise MissingInput(
            f"{figure} needs at least {needed} run(s) of the PSD model "
            "(alpha, b, L_tilde) with the paper's flat slider like its track; "
            f"the campaign has {len(index)}"
        )
    return index


def model_of(
    cases: Sequence[Case], default: tuple[float, float, float] = (3.2, 0.46, 44.0)
) -> tuple[float, float, float]:
    """The first PSD-model case's (alpha, b, L_tilde), or ``default`` (the paper's Fig. 6)."""
    for case in cases:
        if case.is_psd:
            return case.key
    return default


def _distance(alpha: float, b: float, target: tuple[float, float]) -> float:
    """``|alpha - alpha_t| + |b - b_t|``, rounded so that ties stay ties."""
    return round(abs(alpha - target[0]) + abs(b - target[1]), 9)


def pick(cases: Sequence[Case], index: Sequence[int], target: tuple[float, float]) -> int:
    """Index of the case closest to ``target = (alpha, b)``, the largest L_tilde first."""

    def rank(i):
        alpha, b, L_tilde = cases[i].key
        return (_distance(alpha, b, target), -L_tilde)

    return min(index, key=rank)


def two_sizes(
    cases: Sequence[Case], index: Sequence[int], target: tuple[float, float], figure: str
) -> tuple[int, int]:
    """Indices of the smallest and largest L_tilde of one (alpha, b), the one nearest ``target``.

    Raises
    ------
    MissingInput
        If no (alpha, b) has two L_tilde; the message lists the campaign's cases.
    """
    groups = {}
    for i in index:
        alpha, b, L_tilde = cases[i].key
        groups.setdefault((alpha, b), []).append((L_tilde, i))
    usable = {k: v for k, v in groups.items() if len({L for L, _ in v}) >= 2}
    if not usable:
        have = ", ".join(f"({a:g}, {b:g}, {L:.3g})" for (a, b), v in groups.items() for L, _ in v)
        raise MissingInput(
            f"{figure} needs runs of two slider sizes L_tilde with the same "
            f"(alpha, b); the campaign has (alpha, b, L_tilde) = {have or 'none'}"
        )
    best = min(usable, key=lambda shape: _distance(*shape, target))
    sizes = sorted(usable[best])
    return sizes[0][1], sizes[-1][1]


def analyses_of(cases: Sequence[Case]) -> list[dict | None]:
    """The analysis of each PSD-model case as ``clrough analyze`` makes it
    (:func:`clrough.results.analyze_case`), None for the others (white noise)."""
    return [analyze_case(c) if c.is_psd else None for c in cases]


def analysis_at(cases: Sequence[Case], analyses: Sequence[dict | None] | None, i: int) -> dict:
    """``analyses[i]`` (as :func:`analyses_of` makes them) or, without ``analyses``, made now."""
    return analyses[i] if analyses is not None else analyze_case(cases[i])
