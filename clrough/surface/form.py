"""The slider's form: its heights are roughness + form (``docs/curved.md``).

A form is a sag ``f(x, y) >= 0`` added to the slider's heights, which are its face seen from
the track (``d0 = max track - slider``): a curved slider's face recedes from the track away
from its apex, so the contact stays near the apex. The kinds (:data:`FORMS`):

- ``flat``: no form, the paper's slider (nothing is computed: today's d0 bit for bit);
- ``sphere``: the parabola ``r~**2 / (2 R~)`` about the slider's centre, in units of Rq* with
  ``r~`` in lambda0 and ``R~ = R Rq* / lambda0**2`` (the parabola, not the exact sphere: it
  keeps the curved case a one-parameter dimensionless family, and differs from the sphere by
  ``r**4/(8 R**3)``, below a float32 ulp of the sag wherever the contact can be);
- ``cylinder-x`` / ``cylinder-y``: the parabola across y only (axis along x, the sliding
  direction) / along x only (axis across sliding);
- ``table``: a given array of the slider's shape, or a callable ``f(x~, y~)`` of the
  coordinates from the slider's centre in lambda0, both in units of Rq*.

The apex (of the analytic forms) is the slider's centre, ``(Ls - 1)/2`` grid steps from its
first point along each axis. :class:`FormApplier` adds a form to each slab's slider rows on the
device (``kernels/form.cl``) before the scan, so the pruned scan's bounds are those of the
curved slider; :meth:`SliderForm.sag_rows` is its numpy twin, bit for bit.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pyopencl.array as cl_array

from ..device import typed_kernel
from ..errors import ParameterError, real
from ..memory import FLOAT32, Footprint

if TYPE_CHECKING:
    from ..device import Device
    from ..model import Grid

FORMS = ("flat", "sphere", "cylinder-x", "cylinder-y")
PARABOLAS = {"sphere": (1, 1), "cylinder-x": (0, 1), "cylinder-y": (1, 0)}  # (along x, y)
TABLE = "table"


@dataclass(frozen=True)
class SliderForm:
    """A slider's form (see the module docstring).

    Parameters
    ----------
    kind : str
        One of :data:`FORMS`, or ``table`` (use :meth:`from_array` or :meth:`from_callable`).
    R_tilde : float, optional
        With a parabolic kind: ``R~ = R Rq*/lambda0**2``, a finite number > 0.
    """

    kind: str = "flat"
    R_tilde: float | None = None
    table: np.ndarray | None = field(default=None, compare=False, repr=False)
    function: Callable | None = field(default=None, compare=False, repr=False)
    name: str | None = None  # a table's record: the callable's name or the file's

    def __post_init__(self) -> None:
        if self.kind == TABLE:
            if (self.table is None) == (self.function is None):
                raise ParameterError("slider_form", "a table from an array or a callable")
            return
        if self.kind not in FORMS:
            raise ParameterError("--slider-form", f"one of {', '.join(FORMS)} (or a table)",
                                 self.kind)
        if self.kind == "flat":
            if self.R_tilde is not None:
                raise ParameterError("--slider-radius", "given only with a curved "
                                     "--slider-form", self.R_tilde)
            return
        if self.R_tilde is None:
            raise ParameterError("--slider-radius", f"given with --slider-form {self.kind} "
                                 "(R_tilde = R Rq*/lambda0**2)")
        object.__setattr__(self, "R_tilde", real(
            self.R_tilde, "--slider-radius", "a finite number > 0 (R_tilde = R Rq*/lambda0**2)",
            lambda v: v > 0))

    @classmethod
    def from_array(cls, heights: np.ndarray, name: str = "array") -> SliderForm:
        """A tabulated form: ``heights`` (Ls, Ls) [y, x] in units of Rq*, finite."""
        heights = np.asarray(heights)
        if heights.ndim != 2 or not np.issubdtype(heights.dtype, np.number) \
                or not np.all(np.isfinite(heights)):
            raise ParameterError("--slider-form", "a 2-D array of finite heights (Rq*) of "
                                 "the slider's shape", f"{name} {heights.dtype} {heights.shape}")
        return cls(kind=TABLE, table=np.array(heights, np.float64), name=name)

    @classmethod
    def from_file(cls, path: str) -> SliderForm:
        """A tabulated form from a ``.npy`` file of heights in units of Rq* (see
        :meth:`from_array`)."""
        try:
            heights = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise ParameterError("--slider-form", "a .npy file of the slider's form (Rq*)",
                                 f"{path} ({exc})") from None
        return cls.from_array(heights, name=str(path))

    @classmethod
    def from_callable(cls, function: Callable) -> SliderForm:
        """A form ``function(x_tilde, y_tilde)`` (arrays of the coordinates from the slider's
        centre, lambda0) giving the sag in units of Rq*."""
        if not callable(function):
            raise ParameterError("slider_form", "a callable f(x_tilde, y_tilde)", function)
        return cls(kind=TABLE, function=function,
                   name=getattr(function, "__qualname__", type(function).__name__))

    @property
    def flat(self) -> bool:
        """Whether there is no form at all (today's slider)."""
        return self.kind == "flat"

    def heights(self, Ls: int, dx_tilde: float) -> np.ndarray:
        """A table's form (float64 (Ls, Ls), Rq*) on the slider's grid of step ``dx_tilde``
        (lambda0); a ParameterError if it is not of that shape or not finite."""
        if self.function is not None:
            x = (np.arange(Ls) - (Ls - 1) / 2) * dx_tilde
            table = np.asarray(self.function(x[None, :], x[:, None]), np.float64)
            table = np.broadcast_to(table, (Ls, Ls)) if table.ndim == 2 else table
        else:
            table = self.table
        if table.shape != (Ls, Ls) or not np.all(np.isfinite(table)):
            raise ParameterError("--slider-form", f"finite heights of the slider's shape "
                                 f"({Ls}, {Ls})", f"{self.name} of shape {table.shape}")
        return table

    def coefficients(self, rq_star: float, dx_tilde: float) -> tuple[np.float32, np.float32]:
        """A parabola's ``(cx, cy)``: sag per grid step squared along x and y, in the height
        unit of ``rq_star`` (Rq* in height units), float32."""
        c = rq_star * dx_tilde**2 / (2 * self.R_tilde)
        ax, ay = PARABOLAS[self.kind]
        return np.float32(ax * c), np.float32(ay * c)

    def sag_rows(self, Ls: int, y0: int, y1: int, cx: np.float32,
                 cy: np.float32) -> np.ndarray:
        """A parabola's sag on rows ``y0 .. y1 - 1`` (float32 (y1 - y0, Ls), height units),
        rounded as ``kernels/form.cl`` rounds it."""
        centre = np.float32((Ls - 1) / 2)
        di = np.arange(Ls, dtype=np.float32) - centre
        dj = np.arange(y0, y1, dtype=np.float32) - centre
        return cx * (di * di)[None, :] + cy * (dj * dj)[:, None]

    def sag(self, Ls: int, dx_tilde: float) -> np.ndarray:
        """The whole form (float64 (Ls, Ls) [y, x], Rq*), for records and tests."""
        if self.kind == TABLE:
            return self.heights(Ls, dx_tilde)
        c = np.arange(Ls) - (Ls - 1) / 2
        ax, ay = (0, 0) if self.flat else PARABOLAS[self.kind]
        r2 = ax * (c**2)[None, :] + ay * (c**2)[:, None]
        return r2 * dx_tilde**2 / (2 * self.R_tilde) if not self.flat else r2 * 0.0

    def edge_sag(self, Ls: int, dx_tilde: float) -> float:
        """The lowest sag (Rq*, above the form's lowest point) on the slider's edges along
        the directions it curves (a parabola; every edge of a table): a slider point outside
        the footprint lies at least this far from the track."""
        form = self.sag(Ls, dx_tilde)
        ax, ay = PARABOLAS.get(self.kind, (1, 1))
        edges = ([form[:, 0], form[:, -1]] if ax else []) + ([form[0], form[-1]] if ay else [])
        return float(min(e.min() for e in edges) - form.min())

    def params(self) -> dict:
        """What ``summary.json``'s params record of the form (nothing for a flat slider)."""
        if self.flat:
            return {}
        if self.kind == TABLE:
            return {"slider_form": TABLE, "slider_form_name": self.name}
        return {"slider_form": self.kind, "slider_radius": self.R_tilde}


class FormApplier:
    """Adds a form to slabs of a slider's rows on a device (``kernels/form.cl``).

    Parameters
    ----------
    device : clrough.device.Device
    form : SliderForm
        Not flat.
    Ls : int
        Slider points per side.
    rq_star, dx_tilde : float
        Rq* in height units, and the grid step in lambda0.
    """

    def __init__(self, device: Device, form: SliderForm, Ls: int, rq_star: float,
                 dx_tilde: float) -> None:
        self.device, self.form, self.Ls = device, form, Ls
        program = device.program("form")
        if form.kind == TABLE:
            table = form.heights(Ls, dx_tilde)
            self.table = (table * rq_star).astype(np.float32)
            self.digest = hashlib.sha256(self.table.tobytes()).hexdigest()
            self._add = typed_kernel(program, "add_rows")
            self._rows: cl_array.Array | None = None
        else:
            self.table = None
            self.cx, self.cy = form.coefficients(rq_star, dx_tilde)
            self._add = typed_kernel(program, "add_parabola")

    def footprint(self, grid: Grid, rows: int) -> Footprint:
        """A table's whole form on the host and one slab of its rows on the device."""
        if self.table is None:
            return Footprint()
        return Footprint(host=grid.Ls**2 * FLOAT32, device=rows * grid.Ls * FLOAT32,
                         largest=rows * grid.Ls * FLOAT32)

    def __call__(self, rows: cl_array.Array, y0: int) -> None:
        """Add the form to the slider's rows ``y0 ..`` held in ``rows`` (device float32
        ``(n, Ls)``), in place."""
        n, queue = rows.shape[0], self.device.queue
        if self.table is None:
            self._add(queue, (self.Ls, n), None, rows.data, self.Ls, y0,
                      np.float32((self.Ls - 1) / 2), self.cx, self.cy)
            return
        if self._rows is None or self._rows.shape[0] < n:
            self._rows = cl_array.empty(queue, (n, self.Ls), np.float32)
        part = self._rows[:n]
        part.set(self.table[y0:y0 + n])
        self._add(queue, (n * self.Ls,), None, rows.data, part.data)
