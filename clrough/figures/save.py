"""Writing a figure: each image format and, beside them, the plotted data as JSON.

Every file is written under a temporary name in its folder and renamed
(:func:`clrough.io.write_bytes`), so a reader never sees half a figure.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..errors import ParameterError
from ..io import save_json, write_bytes
from .style import DPI, journal_style


def check_formats(formats: Sequence[str]) -> tuple[str, ...]:
    """The image formats, each one matplotlib writes (ParameterError naming ``--format``
    otherwise): checked before any figure is drawn."""
    supported = sorted(FigureCanvasAgg.get_supported_filetypes())
    for fmt in formats:
        if fmt not in supported:
            raise ParameterError(
                "formats", f"comma-separated formats among {', '.join(supported)}", fmt
            )
    return tuple(formats)


def save_figure(
    fig: Figure, data: dict, out_dir: str | Path, name: str, formats: Sequence[str] = ("png",)
) -> dict[str, Path]:
    """Write ``name.<format>`` for each format, and ``name.json`` (the data).

    Images are saved inside :func:`~clrough.figures.style.journal_style`: raster formats at
    ``DPI`` (300), PDF and PostScript with TrueType (Type 42) fonts.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    data : dict
        JSON-serialisable once numpy arrays and scalars are made lists and Python numbers.
    out_dir : path
        Made if missing.
    name : str
        File name without extension, e.g. ``"fig6"``.
    formats : sequence of str
        matplotlib format names.

    Returns
    -------
    dict
        ``{format: path}``.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {}
    for fmt in formats:
        buffer = io.BytesIO()
        with journal_style():
            fig.savefig(buffer, format=fmt, dpi=DPI)
        paths[fmt] = out_dir / f"{name}.{fmt}"
        write_bytes(paths[fmt], buffer.getvalue())
    save_json(out_dir / f"{name}.json", _jsonable(data))
    return paths


def _jsonable(obj):
    """``obj`` with numpy arrays and scalars made lists and Python numbers, keys strings."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    return obj
