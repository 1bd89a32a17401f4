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

The apex (of the analytic forms) is the slider's centre, ``(n - 1)/2`` grid steps from its
first point along an axis of ``n`` points. Lengths and heights are those of the caller: the
simulation's (lambda0 and Rq*: ``R_tilde``), or given surfaces' unit (``clrough scan``: ``R``
itself, ``rq_star = 1``). :class:`FormApplier` adds a form to each slab's slider rows on the
device (``kernels/form.cl``) before the scan, so the pruned scan's bounds are those of the
curved slider; :meth:`SliderForm.sag_rows` is its numpy twin, bit for bit.
"""

from __future__ import annotations

import hashlib
import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pyopencl.array as cl_array

from ..device import typed_kernel
from ..errors import ParameterError
from ..memory import FLOAT32, Footprint
from ..model import check_R_tilde
from ..scan_names import FOOTPRINT_POLICIES, FORMS

if TYPE_CHECKING:
    from ..device import Device
    from ..model import Grid

log = logging.getLogger(__name__)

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
    source: str = field(default="slider_form", compare=False, repr=False)  # what errors name

    def __post_init__(self) -> None:
        if self.kind == TABLE:
            if (self.table is None) == (self.function is None):
                raise ParameterError("slider_form", "a table from an array or a callable")
            return
        if self.kind not in FORMS:
            raise ParameterError(
                "slider_form", f"one of {', '.join(FORMS)} (or a table)", self.kind
            )
        if self.kind == "flat":
            if self.R_tilde is not None:
                raise ParameterError(
                    "slider_radius", "given only with a curved {slider_form}", self.R_tilde
                )
            return
        if self.R_tilde is None:
            raise ParameterError(
                "slider_radius",
                f"given with {{slider_form}} {self.kind} (R_tilde = R Rq*/lambda0**2)",
            )
        object.__setattr__(self, "R_tilde", check_R_tilde(self.R_tilde, "slider_radius"))

    @classmethod
    def from_array(
        cls, heights: np.ndarray, name: str = "array", parameter: str = "slider_form"
    ) -> SliderForm:
        """A tabulated form: ``heights`` (Ls, Ls) [y, x], its sag in units of Rq*: real,
        finite and >= 0 (the sag, as the parabolas', lies above the form's lowest point).
        ``parameter``: what a refusal names."""
        heights = np.asarray(heights)
        real = np.issubdtype(heights.dtype, np.integer) or np.issubdtype(heights.dtype, np.floating)
        if not (heights.ndim == 2 and real and np.all(np.isfinite(heights))):
            raise ParameterError(
                parameter,
                "a 2-D array of finite real heights (Rq*) of the slider's shape",
                f"{name} {heights.dtype} {heights.shape}",
            )
        if heights.min() < 0:
            raise ParameterError(
                parameter,
                "a sag >= 0 everywhere (heights above the form's lowest point)",
                f"{name}: its lowest {heights.min():.4g}",
            )
        return cls(kind=TABLE, table=np.array(heights, np.float64), name=name, source=parameter)

    @classmethod
    def from_file(cls, path: str) -> SliderForm:
        """A tabulated form from a ``.npy`` file of heights in units of Rq* (see
        :meth:`from_array`)."""
        try:
            heights = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise ParameterError(
                "slider_form_file", "a .npy file of the slider's form (Rq*)", f"{path} ({exc})"
            ) from None
        return cls.from_array(heights, name=str(path), parameter="slider_form_file")

    @classmethod
    def from_callable(cls, function: Callable) -> SliderForm:
        """A form ``function(x_tilde, y_tilde)`` (arrays of the coordinates from the slider's
        centre, lambda0) giving the sag in units of Rq*."""
        if not callable(function):
            raise ParameterError("slider_form", "a callable f(x_tilde, y_tilde)", function)
        return cls(
            kind=TABLE,
            function=function,
            name=getattr(function, "__qualname__", type(function).__name__),
        )

    @property
    def flat(self) -> bool:
        """Whether there is no form at all (today's slider)."""
        return self.kind == "flat"

    def heights(self, shape: tuple[int, int], dx_tilde: float) -> np.ndarray:
        """A table's form (float64 ``shape = (ny, nx)``, Rq*) on the slider's grid of step
        ``dx_tilde`` (lambda0); a ParameterError if it is not of that shape or not finite."""
        if self.function is not None:
            x, y = (_centred(n) * dx_tilde for n in shape[::-1])
            table = np.asarray(self.function(x[None, :], y[:, None]), np.float64)
            table = np.broadcast_to(table, shape) if table.ndim == 2 else table
        else:
            table = self.table
        if table.shape != tuple(shape) or not np.all(np.isfinite(table)):
            raise ParameterError(
                self.source,
                f"finite heights of the slider's shape {tuple(shape)}",
                f"{self.name} of shape {table.shape}",
            )
        if table.min() < 0:
            raise ParameterError(
                self.source,
                "a sag >= 0 everywhere (heights above the form's lowest point)",
                f"{self.name}: its lowest {table.min():.4g}",
            )
        return table

    def table_heights(self, shape: tuple[int, int], dx_tilde: float, rq_star: float) -> np.ndarray:
        """A table's form in height units (float32 ``shape``), as it is added to the slider
        (``rq_star``: Rq* in height units)."""
        return (self.heights(shape, dx_tilde) * rq_star).astype(np.float32)

    def digest(self, shape: tuple[int, int], dx_tilde: float, rq_star: float) -> str:
        """The SHA-256 of a table's :meth:`table_heights`, as ``params`` record it."""
        return hashlib.sha256(self.table_heights(shape, dx_tilde, rq_star).tobytes()).hexdigest()

    def coefficients(self, rq_star: float, dx_tilde: float) -> tuple[np.float32, np.float32]:
        """A parabola's ``(cx, cy)``: sag per grid step squared along x and y, in the height
        unit of ``rq_star`` (Rq* in height units), float32."""
        c = rq_star * dx_tilde**2 / (2 * self.R_tilde)
        ax, ay = PARABOLAS[self.kind]
        return np.float32(ax * c), np.float32(ay * c)

    def sag_rows(
        self, shape: tuple[int, int], y0: int, y1: int, cx: np.float32, cy: np.float32
    ) -> np.ndarray:
        """A parabola's sag on rows ``y0 .. y1 - 1`` of a slider of ``shape = (ny, nx)``
        (float32 (y1 - y0, nx), height units), rounded as ``kernels/form.cl`` rounds it."""
        ny, nx = shape
        di = np.arange(nx, dtype=np.float32) - np.float32((nx - 1) / 2)
        dj = np.arange(y0, y1, dtype=np.float32) - np.float32((ny - 1) / 2)
        return cx * (di * di)[None, :] + cy * (dj * dj)[:, None]

    def sag(self, shape: tuple[int, int], dx_tilde: float) -> np.ndarray:
        """The whole form (float64 ``shape = (ny, nx)`` [y, x], Rq*), for records and tests."""
        if self.kind == TABLE:
            return self.heights(shape, dx_tilde)
        x, y = (_centred(n) for n in shape[::-1])
        if self.flat:
            return np.zeros(shape)
        ax, ay = PARABOLAS[self.kind]
        r2 = ax * (x**2)[None, :] + ay * (y**2)[:, None]
        return r2 * dx_tilde**2 / (2 * self.R_tilde)

    def edge_sag(self, shape: tuple[int, int], dx_tilde: float) -> float:
        """The lowest sag (Rq*, above the form's lowest point) on the slider's edges along
        the directions it curves (a parabola; every edge of a table): a slider point outside
        the footprint lies at least this far from the track."""
        form = self.sag(shape, dx_tilde)
        ax, ay = PARABOLAS.get(self.kind, (1, 1))
        edges = ([form[:, 0], form[:, -1]] if ax else []) + ([form[0], form[-1]] if ay else [])
        return float(min(e.min() for e in edges) - form.min())

    def params(self) -> dict:
        """What ``summary.json``'s params record of the form (nothing for a flat slider;
        ``slider_radius`` is R_tilde, or R in given surfaces' unit)."""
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
    shape : (int, int)
        The slider's ``(ny, nx)`` points.
    rq_star, dx_tilde : float
        Rq* in height units, and the grid step in lambda0 (given surfaces: 1, and the step).
    """

    def __init__(
        self,
        device: Device,
        form: SliderForm,
        shape: tuple[int, int],
        rq_star: float,
        dx_tilde: float,
    ) -> None:
        self.device, self.form, self.shape = device, form, tuple(shape)
        program = device.program("form")
        if form.kind == TABLE:
            self.table = form.table_heights(self.shape, dx_tilde, rq_star)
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
        return Footprint(
            host=grid.Ls**2 * FLOAT32,
            device=rows * grid.Ls * FLOAT32,
            largest=rows * grid.Ls * FLOAT32,
        )

    def __call__(self, rows: cl_array.Array, y0: int) -> None:
        """Add the form to the slider's rows ``y0 ..`` held in ``rows`` (device float32
        ``(n, nx)``), in place."""
        (ny, nx), n, queue = self.shape, rows.shape[0], self.device.queue
        if self.table is None:
            self._add(
                queue,
                (nx, n),
                None,
                rows.data,
                nx,
                y0,
                np.float32((nx - 1) / 2),
                np.float32((ny - 1) / 2),
                self.cx,
                self.cy,
            )
            return
        if self._rows is None or self._rows.shape[0] < n:
            self._rows = cl_array.empty(queue, (n, nx), np.float32)
        part = self._rows[:n]
        part.set(self.table[y0 : y0 + n])
        self._add(queue, (n * nx,), None, rows.data, part.data)


def _centred(n: int) -> np.ndarray:
    """Grid indices ``0 .. n - 1`` from the centre ``(n - 1)/2`` (float64)."""
    return np.arange(n) - (n - 1) / 2


def check_footprint(record: dict, policy: str, name: str, value: object) -> dict:
    """``record`` (:func:`clrough.summary.footprint_record`) if its footprint is ok; else a
    warning (one line naming ``name``, the slider's size parameter, and its ``value``), or
    with ``policy = "refuse"`` (one of :data:`clrough.scan_names.FOOTPRINT_POLICIES`,
    checked by the caller before any work) a ParameterError naming it."""
    if not record["ok"]:
        text = (
            f"a larger slider than {value:.6g} for this form: its edge sag "
            f"{record['edge_sag']:.4g} Rq* does not exceed the height range "
            f"{record['height_range']:.4g} Rq* that could win there"
        )
        if policy == "refuse":
            raise ParameterError(name, text)
        log.warning("%s: %s", name, text)
    return record


APEX_SAG = 0.02
"""A parabola's sag at its lowest grid points (the apex lies between them on a slider of an
even side) above which the grid does not resolve the form (Rq*)."""


def check_apex(form: SliderForm, shape: tuple[int, int], dx: float, unit: float) -> None:
    """Warn where the grid does not resolve a parabola's apex: its lowest grid points sag
    more than :data:`APEX_SAG` of ``unit`` (Rq*, in the form's height units; ``dx`` the grid
    step in the radius' units): ``R`` is then below ~``dx**2 / (4 APEX_SAG)``, and d0 is
    lowered by that sag, not set by the tip."""
    if form.flat or form.kind == TABLE:
        return
    sag = float(form.sag(shape, dx).min()) / unit
    if sag > APEX_SAG:
        log.warning(
            "the grid does not resolve the slider's apex: its lowest points sag %.3g Rq* "
            "(over %g), so d0 is lowered by that much; a finer grid or a larger radius than "
            "%.3g resolves it",
            sag,
            APEX_SAG,
            form.R_tilde,
        )


def check_form(form: SliderForm | None, slider_dof: str, footprint: str) -> SliderForm:
    """The slider's form (None: flat), refused with a slider free to tilt; ``footprint``
    one of :data:`clrough.scan_names.FOOTPRINT_POLICIES` (ParameterError otherwise)."""
    form = SliderForm() if form is None else form
    if not isinstance(form, SliderForm):
        raise ParameterError("slider_form", "a clrough.surface.form.SliderForm", form)
    if not form.flat and slider_dof == "tilt":
        raise ParameterError(
            "slider_dof",
            "fixed with a curved {slider_form} (a curved "
            "slider free to tilt is another problem, not implemented)",
            slider_dof,
        )
    if footprint not in FOOTPRINT_POLICIES:
        raise ParameterError("footprint", f"one of {', '.join(FOOTPRINT_POLICIES)}", footprint)
    return form
