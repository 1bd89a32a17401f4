"""The results contract: one value type for a case, whether a run folder or a case of a store.

A :class:`Case` holds the d0_tilde traces with their u_tilde coordinate, the contact points
when recorded, and the summary (parameters, grid, statistics, provenance) as
``clrough simulate`` writes it in ``summary.json``. Analysis, figures, report, CSV, export and
CLI read cases through its properties, not through the summary's JSON paths.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .errors import ParameterError
from .io import read_json, read_npy, verify_folder
from .model import CASE_AXES
from .summary import check

if TYPE_CHECKING:
    from .scan.tilt import TiltResult

TILT_FILES = {
    "d_tilt": ((), np.float32),
    "tilt_angles": ((2,), np.float32),
    "supports": ((3, 2), np.int32),
    "support_count": ((), np.int8),
}
"""The tilted slider's arrays (``<name>.npy``): trailing shape after (draws, positions),
dtype; see :mod:`clrough.simulate`."""


def tilt_outputs(result: TiltResult) -> dict[str, np.ndarray]:
    """A tilted scan's arrays of one draw (:class:`clrough.scan.TiltResult`) by their name in
    :data:`TILT_FILES`; the slopes are ``tilt_angles``."""
    return {
        "d_tilt": result.d_tilt,
        "tilt_angles": result.slopes,
        "supports": result.supports,
        "support_count": result.support_count,
    }


RUN_HINT = "a folder written by `clrough simulate` (with summary.json, d0.npy and manifest.json)"


@dataclass(frozen=True, eq=False)
class Case:
    """One case's traces and summary.

    Parameters
    ----------
    d0 : numpy.ndarray
        float32 ``(draws, positions)``: d0 / (sqrt(2) Rq) at each ``u`` (see there).
    summary : dict
        The ``summary.json`` content (for a store's case, recomputed over its draws).
    contacts : numpy.ndarray or None
        int32 ``(draws, positions, 2)``: slider indices (i, j) of each contact point.
    tilt : dict or None
        With a slider free to tilt: its arrays by name (:data:`TILT_FILES`).
    """

    d0: np.ndarray
    summary: dict
    contacts: np.ndarray | None = None
    tilt: dict[str, np.ndarray] | None = None

    @classmethod
    def read(cls, path: str | Path) -> Case:
        """The case of a run folder, its files checked against ``manifest.json``."""
        path = Path(path)
        if not path.is_dir():
            raise ParameterError("DIR", RUN_HINT, str(path))
        verify_folder(
            path,
            ["summary.json", "d0.npy"],
            ["contacts.npy", *(f"{name}.npy" for name in TILT_FILES)],
        )
        try:
            summary = read_json(path / "summary.json")
            shape = (summary["params"]["draws"], summary["grid"]["positions"])
            check(summary)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ParameterError("DIR", RUN_HINT, str(path)) from exc
        d0 = _load(path / "d0.npy", f"a float32 array of shape {shape} as summary.json says")
        if d0.dtype != np.float32 or d0.shape != shape or not np.isfinite(d0).all():
            raise ParameterError(
                "d0.npy", f"a float32 array of shape {shape}, finite", str(path / "d0.npy")
            )
        contacts = None
        if (path / "contacts.npy").exists():
            contacts = _load(path / "contacts.npy", "an int32 array as clrough simulate writes")
            if contacts.shape != (*shape, 2):
                raise ParameterError(
                    "contacts.npy", f"of shape {(*shape, 2)}", str(path / "contacts.npy")
                )
        tilt = _read_tilt(path, shape) if "tilt" in summary else None
        return cls(d0=d0, summary=summary, contacts=contacts, tilt=tilt)

    @property
    def params(self) -> dict:
        """``summary["params"]``: the run's parameters."""
        return self.summary["params"]

    @property
    def grid(self) -> dict:
        """``summary["grid"]``: the grid record."""
        return self.summary["grid"]

    @property
    def is_psd(self) -> bool:
        """Whether the case is of the PSD model (else white noise)."""
        return self.params.get("model", "psd") == "psd"

    @property
    def key(self) -> tuple[float, float, float]:
        """``(alpha, b, L_tilde)``, to 12 significant digits: lambda0 = 1 is solved to
        ~1e-15, so L_tilde = L/lambda0 carries float noise (8.000000000000002)."""
        alpha, b, L_tilde = (float(f"{self.params[k]:.12g}") for k in ("alpha", "b", "L_tilde"))
        return alpha, b, L_tilde

    @property
    def extras(self) -> dict:
        """What the case is beyond :attr:`key`: its curved ``slider_form`` and the values of
        the axes of :data:`clrough.model.CASE_AXES` its params record (to 12 significant
        digits), by axis name; empty for the paper's case."""
        form = self.params.get("slider_form")
        out = {} if form is None else {"slider_form": form}
        return {
            **out,
            **{
                name: float(f"{self.params[axis.param]:.12g}")
                for name, axis in CASE_AXES.items()
                if axis.param in self.params
            },
        }

    @property
    def label(self) -> str:
        """``ALPHA,B,L_TILDE`` and its :attr:`extras` as ``NAME=VALUE``, as ``--case`` takes it."""
        return ",".join(
            [
                "{:g},{:g},{:g}".format(*self.key),
                *(
                    f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                    for k, v in self.extras.items()
                ),
            ]
        )

    @property
    def alpha(self) -> float:
        """Slope of the PSD tail."""
        return self.key[0]

    @property
    def b(self) -> float:
        """``kl/ks``."""
        return self.key[1]

    @property
    def L_tilde(self) -> float:
        """Slider side in lambda0 (of given surfaces: ``sqrt(Lx Ly)/lambda0``, from their
        measured lambda0)."""
        if self.is_measured:
            return float(self.summary["measured"]["L_tilde"])
        return self.key[2]

    @property
    def is_measured(self) -> bool:
        """Whether the case is of given (measured) surfaces (``clrough scan``)."""
        return self.params.get("model") == "measured"

    @property
    def theory_L_tilde(self) -> float | None:
        """``L_tilde`` where the case has one (PSD model, given surfaces), else None."""
        return self.L_tilde if self.is_measured else self.params.get("L_tilde")

    @property
    def N(self) -> float:
        """The paper's number of independent patches."""
        return float(self.summary["N"])

    @property
    def delta_z(self) -> float | None:
        """Spectral bandwidth of the topographies (None for white noise)."""
        return self.summary.get("delta_z")

    @property
    def dU(self) -> float:
        """Step of u_tilde between positions, lambda0."""
        return float(self.grid["dU"])

    @property
    def ks_tilde(self) -> float:
        """Highest wavenumber of the topographies, cycles per lambda0."""
        return float(self.grid["ks_tilde"])

    @property
    def u(self) -> np.ndarray:
        """u_tilde of each position, lambda0."""
        return np.arange(self.d0.shape[1]) * self.dU

    @property
    def slider_dof(self) -> str:
        """``fixed`` (the paper's slider) or ``tilt``."""
        return self.params.get("slider_dof", "fixed")

    @property
    def draws(self) -> int:
        """Number of draws (traces)."""
        return self.d0.shape[0]

    def value(self, moment: str) -> float:
        """``mean``, ``std`` or ``skew`` of d0_tilde: the mean over draws of each draw's."""
        return float(self.summary[moment]["value"])

    def spread(self, moment: str) -> float:
        """The standard deviation over draws of ``value(moment)``."""
        return float(self.summary[moment]["spread"])


def _load(path: Path, allowed: str) -> np.ndarray:
    try:
        return read_npy(path)
    except (OSError, ValueError, EOFError) as exc:
        raise ParameterError(path.name, allowed, str(path)) from exc


def _read_tilt(path: Path, shape: tuple[int, int]) -> dict[str, np.ndarray]:
    """The tilted slider's arrays of a run folder, each checked for its shape and dtype."""
    tilt = {}
    for name, (tail, dtype) in TILT_FILES.items():
        file = path / f"{name}.npy"
        allowed = f"a {np.dtype(dtype).name} array of shape {(*shape, *tail)}"
        array = _load(file, allowed)
        if array.dtype != dtype or array.shape != (*shape, *tail):
            raise ParameterError(file.name, allowed, str(file))
        tilt[name] = array
    return tilt
