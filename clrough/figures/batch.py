"""Every figure of :data:`~clrough.figures.registry.FIGURES` from one campaign, in one call."""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Iterable, Sequence
from contextlib import AbstractContextManager, nullcontext
from pathlib import Path
from typing import TYPE_CHECKING

from tqdm import tqdm
from tqdm.contrib.logging import logging_redirect_tqdm

from ..case import Case
from .registry import FIGURES
from .save import check_formats, save_figure
from .select import MissingInput, analyses_of

if TYPE_CHECKING:
    from ..device import Device

log = logging.getLogger(__name__)


def make_figures(
    cases: Iterable[Case],
    out_dir: str | Path,
    formats: Sequence[str] = ("png",),
    device: Device | str | None = None,
    progress: bool = True,
) -> dict[str, Path | dict[str, str]]:
    """Render every figure the cases support into ``out_dir``.

    Each figure is made and saved in :func:`~clrough.figures.style.journal_style` at the size
    of its :class:`~clrough.figures.registry.FigureSpec`; ``matplotlib.rcParams`` are left as
    they were. One INFO line per figure is logged.

    Parameters
    ----------
    cases : iterable of Case
        :class:`clrough.case.Case` objects (``clrough.results.load_cases``).
    out_dir : path
    formats : sequence of str
        Image formats (matplotlib names). PNG is always written too: the report embeds it.
    device : clrough.device.Device or str, optional
        For Fig. 3's topographies, made only then: the other figures need no OpenCL.
    progress : bool
        A progress bar over the figures on stderr (only if stderr is a terminal).

    Returns
    -------
    dict
        ``{"fig1": path of the PNG, ..., "figN": {"missing": reason}}`` in figure order.
    """
    cases = list(cases)
    formats = tuple(dict.fromkeys(("png", *check_formats(formats))))
    inputs = {"cases": cases, "analyses": analyses_of(cases), "device": device}
    results = {}
    bar = tqdm(FIGURES.items(), desc="figures", unit="figure", disable=None if progress else True)
    with _around(bar):
        for name, spec in bar:
            start = time.perf_counter()
            try:
                fig, data = spec.make(inputs)
            except MissingInput as exc:
                results[name] = {"missing": str(exc)}
                log.info("%s: not drawn, its inputs are missing", name)
                continue
            results[name] = save_figure(fig, data, out_dir, name, formats)["png"]
            log.info(
                "%s: wrote %s (%s) in %.1f s",
                name,
                results[name].with_suffix(""),
                ", ".join(formats),
                time.perf_counter() - start,
            )
    return results


def _around(bar: tqdm) -> AbstractContextManager:
    """While ``bar`` shows, the console log handlers of the ``clrough`` and root loggers write
    above it (:func:`tqdm.contrib.logging.logging_redirect_tqdm`), not across it."""
    if bar.disable:
        return nullcontext()
    loggers = [
        lg
        for lg in (logging.getLogger("clrough"), logging.getLogger())
        if any(
            isinstance(h, logging.StreamHandler) and h.stream in (sys.stdout, sys.stderr)
            for h in lg.handlers
        )
    ]
    return logging_redirect_tqdm(loggers)
