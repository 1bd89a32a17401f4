"""The summary of a run (``summary.json``): one typed value that every producer builds.

``clrough simulate`` (:mod:`clrough.simulate`), ``clrough scan`` (:mod:`clrough.measured`)
and a store's cases (:mod:`clrough.store`) make a :class:`Summary` with :meth:`Summary.of`
(statistics computed from the traces) and write :meth:`Summary.to_json`; readers check a
file's content with :meth:`Summary.from_json`. Its fields are documented once, in
``docs/summary.md``; ``SCHEMA_VERSION`` changes when they do.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from . import __version__
from .analysis import moments, tilt_summary

SCHEMA_VERSION = 1
MOMENTS = ("mean", "std", "skew")
OPTIONAL = (
    "memory_plan",
    "measured",
    "tilt",
    "draw_indices",
    "task_seeds",
    "target",
    "footprint",
    "slider",
    "heights",
)
"""Fields a summary has only where they apply (absent, not null, otherwise)."""


@dataclass
class Summary:
    """A run's parameters, grid, statistics and provenance (``docs/summary.md``).

    Statistics (``per_draw``, ``mean``, ``std``, ``skew``: d0 in units of Rq*) and the
    tilted slider's record (``tilt``) are those of :func:`clrough.analysis.moments` and
    :func:`clrough.analysis.tilt_summary`; lengths of ``grid`` in lambda0 unless it says
    otherwise (given surfaces: their unit).
    """

    params: dict
    grid: dict
    N: float
    delta_z: float | None
    per_draw: list[dict]
    mean: dict
    std: dict
    skew: dict
    device: dict
    fft_backend: str | None
    scan_method: str
    scan_pairs: int
    scan_pairs_fraction: float
    timings: dict
    memory_plan: dict | None = None
    measured: dict | None = None
    tilt: dict | None = None
    draw_indices: list[int] | None = None
    task_seeds: list[int] | None = None
    target: dict | None = None  # a run with a target standard error: clrough.target.Target.record
    footprint: dict | None = None  # a curved slider: footprint_record
    slider: dict | None = None  # a slider unlike its track: the composite spectrum's units
    heights: dict | None = None  # non-Gaussian heights: clrough.model.Johnson.record
    version: str = __version__
    schema_version: int = SCHEMA_VERSION
    extra: dict = field(default_factory=dict)  # fields of a newer schema, kept as read

    @classmethod
    def of(
        cls,
        d0: np.ndarray,
        *,
        tilt: dict[str, np.ndarray] | None = None,
        rq_star_over_lambda0: float | None = None,
        **values: Any,
    ) -> Summary:
        """The summary of traces ``d0`` (float32 (draws, positions), units of Rq*), their
        tilted slider's arrays ``tilt`` (the factor ``rq_star_over_lambda0`` makes its
        angles radians) and the other fields ``values``."""
        stats = moments(d0)
        per_draw = [dict(zip(stats["per_draw"], row)) for row in zip(*stats["per_draw"].values())]
        record = None if tilt is None else tilt_summary(tilt, rq_star_over_lambda0)
        return cls(per_draw=per_draw, **{k: stats[k] for k in MOMENTS}, tilt=record, **values)

    def to_json(self) -> dict:
        """The ``summary.json`` content: every field that is set, in the schema's order."""
        out = {"schema_version": self.schema_version, "version": self.version}
        for f in fields(self):
            value = getattr(self, f.name)
            if (
                f.name not in out
                and f.name != "extra"
                and not (f.name in OPTIONAL and value is None)
            ):
                out[f.name] = value
        return {**out, **self.extra}

    @classmethod
    def from_json(cls, obj: dict) -> Summary:
        """The summary of a ``summary.json`` content; KeyError or TypeError unless it has
        what every reader takes of it (see :func:`check`)."""
        check(obj)
        names = {f.name for f in fields(cls)} - {"extra"}
        return cls(
            **{k: v for k, v in obj.items() if k in names},
            extra={k: v for k, v in obj.items() if k not in names},
        )


def check(summary: dict) -> None:
    """KeyError or TypeError unless ``summary`` has what every reader takes of it: params
    (a table), the draws and positions (integers >= 1), the grid's dU and ks_tilde and N
    (finite numbers > 0), the provenance (``version``, ``scan_method`` text, ``device`` a
    table with its ``name``, ``fft_backend`` text or null), the moments (tables with a
    ``value`` and a ``spread``)."""
    if (
        not isinstance(summary, dict)
        or not isinstance(summary.get("params"), dict)
        or not isinstance(summary["grid"], dict)
    ):
        raise TypeError("params and grid must be tables")
    device, fft = summary["device"], summary["fft_backend"]
    if not (
        isinstance(summary["version"], str)
        and isinstance(summary["scan_method"], str)
        and isinstance(device, dict)
        and isinstance(device.get("name"), str)
        and (fft is None or isinstance(fft, str))
    ):
        raise TypeError("version, scan_method, device and fft_backend must be as written")
    for value in (summary["params"]["draws"], summary["grid"]["positions"]):
        if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
            raise TypeError(f"{value!r}: not a count")
    for value in (summary["grid"]["dU"], summary["grid"]["ks_tilde"], summary["N"]):
        if not _positive(value):
            raise TypeError(f"{value!r}: not a finite number > 0")
    for moment in MOMENTS:
        if not all(_finite(summary[moment][k]) for k in ("value", "spread")):
            raise TypeError(f"{moment}: not a value and a spread")


def _finite(value: object) -> bool:
    return (
        isinstance(value, (int, float)) and not isinstance(value, bool) and bool(np.isfinite(value))
    )


def _positive(value: object) -> bool:
    return _finite(value) and value > 0


def footprint_record(edge_sag: float, spans: Iterable[float]) -> dict:
    """Whether a curved slider's square was large enough (``docs/curved.md``): ``edge_sag``
    (Rq*, :meth:`clrough.surface.form.SliderForm.edge_sag`) against the worst of the draws'
    ``spans`` (Rq*: ``max track - min slider roughness - min d0`` of each).

    A slider point whose sag is at least ``edge_sag`` (every point beyond the square, along
    the directions the form curves) reaches at most ``max track - min slider roughness -
    edge_sag``; where that stays below the lowest d0 of the draw it never held the contact,
    and a larger square would give the same d0. ``margin = edge_sag - height_range``, ``ok``
    when it is > 0."""
    height_range = float(max(spans))
    return {
        "edge_sag": float(edge_sag),
        "height_range": height_range,
        "margin": float(edge_sag) - height_range,
        "ok": bool(edge_sag > height_range),
    }
