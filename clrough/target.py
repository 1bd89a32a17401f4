"""Draws until a target standard error: the stopping rule of ``--target-se`` (no OpenCL).

Each draw's mean of d0_tilde is one sample; the standard error of their mean after n draws
is ``sd(ddof=1) / sqrt(n)`` (units of Rq*). The rule is tested only at the checkpoints
n = ``MIN_DRAWS``, 2 ``MIN_DRAWS``, ... (and at the cap ``max_draws``), in that order: the
run stops at the first checkpoint whose error is at most the target, or at the cap. The
checkpoints depend on nothing but n, and draw k is always the surfaces (seed, k), so the
stopping n and the draws kept are the same whatever the batch size, device or workers.

``MIN_DRAWS`` = 5: below that the sample standard deviation of the means is too noisy to
trust (with 2 or 3 draws it can come out small by chance and stop a run far too early;
with 5 its relative error is about 35 %). ``DEFAULT_MAX_DRAWS`` = 1000: the spread of a
draw's mean is a few % of the mean on small cases, so 1000 draws bring the error to
~0.1 % of the mean, past any target worth asking for, while bounding the run (1000 draws
of the paper's L_tilde = 44 case take about an hour on 2 cores).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .errors import ParameterError

MIN_DRAWS = 5
"""Draws before the rule is first tested, and the step between its checkpoints."""
DEFAULT_MAX_DRAWS = 1000
"""The cap on the draws of a run with a target, unless one is given."""
TARGET_REACHED, MAX_DRAWS, NOT_REACHED = "target reached", "max draws", "not reached"
"""Stopping reasons (``not reached``: a campaign's case whose draws stopped short, e.g. a
failed or interrupted sweep)."""
TARGET_HINT = (
    "a finite number > 0 (Rq*), or a percentage of the mean in (0%, 100%), e.g. 0.01 or 1%"
)


def draw_means(d0: ArrayLike) -> np.ndarray:
    """Each draw's mean of ``d0`` (float (draws, positions), Rq*), in float64 (as
    :func:`clrough.analysis.moments` takes them)."""
    return np.asarray(d0, dtype=np.float64).mean(axis=1)


def standard_error(means: ArrayLike) -> float:
    """``sd(means, ddof=1) / sqrt(n)`` (units of ``means``); nan for fewer than 2."""
    means = np.asarray(means, dtype=np.float64)
    if len(means) < 2:
        return math.nan
    return float(means.std(ddof=1) / math.sqrt(len(means)))


@dataclass(frozen=True)
class Decision:
    """Where a run stops: its draws and why (``TARGET_REACHED`` or ``MAX_DRAWS``)."""

    draws: int
    reason: str


@dataclass(frozen=True)
class Target:
    """A target standard error of the mean of d0_tilde and the cap on the draws.

    Parameters
    ----------
    se : float
        The target, Rq* (``relative``: a fraction of the mean over the draws so far).
    relative : bool
        Whether ``se`` is a fraction of the current mean.
    max_draws : int
        The cap, >= ``MIN_DRAWS``.
    """

    se: float
    relative: bool = False
    max_draws: int = DEFAULT_MAX_DRAWS

    def threshold(self, means: ArrayLike) -> float:
        """The target in Rq* for the draws' ``means``: ``se``, or ``se |mean(means)|``."""
        return self.se * abs(float(np.mean(np.asarray(means)))) if self.relative else self.se

    def checkpoint_after(self, n: int) -> int:
        """The first checkpoint past ``n`` draws (capped at ``max_draws``)."""
        return min(self.max_draws, max(MIN_DRAWS, (n // MIN_DRAWS + 1) * MIN_DRAWS))

    def decide(self, means: ArrayLike) -> Decision | None:
        """The stop among the first ``len(means)`` draws (their means in draw order, Rq*):
        the first checkpoint whose standard error is at most the target, else the cap if
        reached; None if neither is."""
        means = np.asarray(means, dtype=np.float64)
        n = self.checkpoint_after(0)
        while n <= len(means):
            if standard_error(means[:n]) <= self.threshold(means[:n]):
                return Decision(n, TARGET_REACHED)
            if n == self.max_draws:
                return Decision(n, MAX_DRAWS)
            n = self.checkpoint_after(n)
        return None

    def record(self, means: ArrayLike) -> dict:
        """The summary's ``target`` record of a run whose draws have ``means`` (Rq*)."""
        decision = self.decide(means)
        return {
            "target_se": self.se,
            "relative": self.relative,
            "threshold": self.threshold(means),
            "standard_error": standard_error(means),
            "max_draws": self.max_draws,
            "min_draws": MIN_DRAWS,
            "reason": decision.reason if decision else NOT_REACHED,
        }

    def as_dict(self) -> dict:
        """The target as a store records it (:meth:`from_dict` reads it back)."""
        return {"target_se": self.se, "relative": self.relative, "max_draws": self.max_draws}

    @classmethod
    def from_dict(cls, record: dict) -> Target:
        """The target of :meth:`as_dict`'s record; ParameterError if it is not one."""
        if not isinstance(record, dict) or record.keys() != {"target_se", "relative", "max_draws"}:
            raise ParameterError("target", "a record of target_se, relative, max_draws")
        target = parse_target(
            record["target_se"], record["max_draws"], "target", "target.max_draws"
        )
        relative = record["relative"]
        if not isinstance(relative, bool) or (relative and target.se >= 1):
            raise ParameterError("target.relative", "true (a fraction < 1) or false", relative)
        return cls(target.se, relative, target.max_draws)


def parse_target(
    value: object,
    max_draws: object = DEFAULT_MAX_DRAWS,
    name: str = "target_se",
    cap_name: str = "max_draws",
) -> Target:
    """A :class:`Target` of ``value`` (a number > 0 in Rq*, or text: such a number, or a
    percentage ``P%`` of the mean, 0 < P < 100) and ``max_draws`` (an integer >=
    ``MIN_DRAWS``); a ParameterError naming ``name`` or ``cap_name`` otherwise."""
    relative = isinstance(value, str) and value.strip().endswith("%")
    number = value
    if isinstance(value, str):
        try:
            number = float(value.strip().removesuffix("%"))
        except ValueError:
            raise ParameterError(name, TARGET_HINT, value) from None
    if (
        isinstance(number, bool)
        or not isinstance(number, (int, float))
        or not math.isfinite(number)
        or number <= 0
        or (relative and number >= 100)
    ):
        raise ParameterError(name, TARGET_HINT, value)
    return Target(
        number / 100 if relative else float(number), relative, check_max_draws(max_draws, cap_name)
    )


def check_max_draws(value: object, name: str = "max_draws") -> int:
    """``value`` if it is an integer >= ``MIN_DRAWS`` (text: its digits), else a
    ParameterError naming ``name``."""
    number = value
    if isinstance(value, str):
        number = int(value) if value.strip().isdigit() else None
    if isinstance(number, bool) or not isinstance(number, int) or number < MIN_DRAWS:
        raise ParameterError(
            name, f"an integer >= {MIN_DRAWS} (the draws before the target is first tested)", value
        )
    return number
