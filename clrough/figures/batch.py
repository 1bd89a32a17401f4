"""Every figure of :data:`~clrough.figures.registry.FIGURES` from one campaign, in one call."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from ..case import Case
from .registry import FIGURES
from .save import save_figure
from .select import MissingInput, analyses_of

if TYPE_CHECKING:
    from ..device import Device


def make_figures(cases: Iterable[Case], out_dir: str | Path, formats: Sequence[str] = ("png",),
                 device: Device | str | None = None) -> dict[str, Path | dict[str, str]]:
    """Render every figure the cases support into ``out_dir``.

    Parameters
    ----------
    cases : iterable of Case
        :class:`clrough.case.Case` objects (``clrough.results.load_cases``).
    out_dir : path
    formats : sequence of str
        Image formats (matplotlib names). PNG is always written too: the report embeds it.
    device : clrough.device.Device or str, optional
        For Fig. 3's topographies, made only then: the other figures need no OpenCL.

    Returns
    -------
    dict
        ``{"fig1": path of the PNG, ..., "figN": {"missing": reason}}`` in figure order.
    """
    cases = list(cases)
    formats = tuple(dict.fromkeys(("png", *formats)))
    inputs = {"cases": cases, "analyses": analyses_of(cases), "device": device}
    results = {}
    for name, spec in FIGURES.items():
        try:
            fig, data = spec.make(inputs)
        except MissingInput as exc:
            results[name] = {"missing": str(exc)}
            continue
        results[name] = save_figure(fig, data, out_dir, name, formats)["png"]
    return results
