"""Runs and campaign cases as labelled xarray datasets, and as netCDF files.

A dataset holds ``d0`` (d0/(sqrt(2) Rq), dimensionless) over dims ``draw`` and ``u``
(u/lambda0, dimensionless), the contact point's slider indices ``contact_i``, ``contact_j``
when recorded, and the run's parameters, grid and provenance as attributes (netCDF allows
numbers and strings only: lists and tables are stored as JSON text, integers past 32 bits
as decimal text).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from .errors import ParameterError

if TYPE_CHECKING:
    import xarray

    from .case import Case


def _xarray() -> ModuleType:
    try:
        import xarray
    except ImportError as exc:
        raise ParameterError("export", "xarray installed: pip install 'clrough[xarray]'") from exc
    return xarray


def to_dataset(case: Case) -> xarray.Dataset:
    """The ``xarray.Dataset`` of a :class:`clrough.case.Case`."""
    xr = _xarray()
    draws = case.summary.get("draw_indices", list(range(case.draws)))
    coords = {
        "draw": ("draw", np.asarray(draws, np.int32), {"long_name": "draw index"}),
        "u": ("u", case.u, {"long_name": "slider position u/lambda0", "units": "1"}),
    }
    variables = {
        "d0": (("draw", "u"), case.d0, {"long_name": "separation d0/(sqrt(2) Rq)", "units": "1"})
    }
    if case.contacts is not None:
        for axis, name in enumerate(("contact_i", "contact_j")):
            variables[name] = (
                ("draw", "u"),
                case.contacts[..., axis].astype(np.int32),
                {"long_name": f"slider {'xy'[axis]} index of the contact point"},
            )
    return xr.Dataset(variables, coords=coords, attrs=_attributes(case.summary))


def _attributes(summary: dict) -> dict[str, str | int | float]:
    """The summary flattened to netCDF attributes: ``params_alpha``, ``grid_dx``, ..."""
    out = {}
    for key, value in summary.items():
        items = value.items() if key in ("params", "grid") else [(None, value)]
        for sub, v in items:
            name = key if sub is None else f"{key}_{sub}"
            if isinstance(v, bool) or v is None or isinstance(v, (list, dict)):
                v = json.dumps(v)
            elif isinstance(v, int) and not -(2**31) <= v < 2**31:
                v = str(v)  # netCDF-3 integers are 32-bit: 64-bit seeds go as text
            out[name] = v
    return out


def export(
    path: str | Path,
    out: str | Path,
    case: tuple[float, float, float] | None = None,
    overwrite: bool = False,
) -> Path:
    """Write the run folder (or one case of the store) at ``path`` to the netCDF file ``out``.

    ``case``: ``(alpha, b, L_tilde)`` of a store's case (needless if it holds only one).
    ``out`` must be new (an existing file is replaced only with ``overwrite``), not a
    symbolic link, and outside every run folder and store. Written under a temporary name
    and renamed when complete, holding the file's lock (``clrough.io.output_lock``).
    """
    from .case import Case
    from .io import WriteError, check_apart, check_outside_outputs, check_output_file, output_lock
    from .results import store_case

    path = Path(path)
    out = _check_export_path(out, overwrite)
    check_apart(out, {"DIR": path})
    check_outside_outputs(out, "out")
    if (path / "draws").is_dir():
        found = store_case(path, case)
    else:
        if case is not None:
            raise ParameterError("case", "given only for a campaign store", case)
        found = Case.read(path)
    dataset = to_dataset(found)
    check_output_file(out, "out", ".nc", needed_bytes=2 * dataset.nbytes)
    with output_lock(out):
        _check_export_path(out, overwrite)  # again, as the lock's holder
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(f".{out.name}.tmp-{os.getpid()}")
        try:
            dataset.to_netcdf(tmp)
            os.replace(tmp, out)
        except OSError as exc:
            raise WriteError(out, exc) from exc
        finally:
            tmp.unlink(missing_ok=True)
    return out


def _check_export_path(out: str | Path, overwrite: bool) -> Path:
    """``out`` as a Path if a netCDF file may be written there: :func:`clrough.io.
    check_output_file`'s path, not a symbolic link, new unless ``overwrite``."""
    from .io import check_output_file

    out = check_output_file(out, "out", ".nc")
    if out.is_symlink():
        raise ParameterError("out", "a file path that is not a symbolic link", str(out))
    if out.exists() and not overwrite:
        raise ParameterError(
            "out", "a new file (this one exists: {overwrite} replaces it)", str(out)
        )
    return out
