"""The sliding separation of given (measured, or any) topographies: one track, one slider.

:func:`prepare` turns each input (a file, an array with its step and unit, a
SurfaceTopography object) into the heights that are scanned, in this order:

1. read (:func:`clrough.topography.as_topography`), in the track's length unit;
2. cut the region used (``track_region``, ``slider_region``: grid points of the file);
3. refuse undefined points (NaN, masked) in that region;
4. level each surface on its own (least-squares plane by default: heights from their own
   mean planes, as the convention says);
5. resample both to one step when asked (``resample``, ``step``; default step the coarser
   of the two) — steps that differ, or ``dx != dy``, are refused otherwise;
6. orient: ``direction = "y"`` slides along the file's y (both transposed);
7. turn the slider over onto the track (``slider_face = "up"``, the default: the file holds
   its face measured face-up, so seen from the track its heights are ``-h(x, -y)``, turned
   about its centre line along the sliding axis x; ``"down"``: the heights are already its
   face as seen from the track, used as they are).

A slider and a track cut from one surface (the same file, or equal arrays) must not overlap:
the slider would meet its own copy (:func:`check_distinct`).

:func:`scan_measured` then scans them exactly (:mod:`clrough.scan`) and returns a
:class:`clrough.simulate.Run` whose folder ``analyze`` reads as any other: d0.npy is
``d0 / Rq*`` with ``Rq* = sqrt(Rq_track**2 + Rq_slider**2)`` (the rms of the composite
``track(x + u) - slider(x)``; for two surfaces of one PSD, the paper's ``sqrt(2) Rq``), ``u``
in units of the composite's ``lambda0 = sqrt((M0_t + M0_s)/(M2_t + M2_s))/2`` (the PSD of
the difference of independent surfaces is the sum of theirs), ``delta_z`` of the composite,
``L_tilde = sqrt(Lx Ly)/lambda0`` (the slider's area as a square) and ``N = (4/pi)
L_tilde**2``. Physical values (unit, Rq*, lambda0, the moments of each surface) are in the
summary's ``measured`` record; ``d0 * Rq*`` is d0 in the surfaces' unit.
"""

from __future__ import annotations

import hashlib
import math
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pyopencl.array as cl_array

from .case import TILT_FILES, tilt_outputs
from .device import Device
from .errors import ParameterError, real
from .scan import make_scanner
from .scan_names import CENTRE
from .simulate import Run
from .summary import Summary
from .topography import (STEP_RTOL, Region, Topography, TopographySource, as_topography,
                         check_defined, check_rough, cut, level, moments_record, resample,
                         spectral_moments, to_unit)

DIRECTIONS = ("x", "y")
SLIDER_FACES = ("up", "down")
"""How the slider's heights were measured: face-up (turned over onto the track here) or
already as seen from the track."""
MIN_POSITIONS = 32
"""Fewest slider positions accepted: the analysis needs a trace to take a spectrum of."""
KS_CAP = 0.2
"""``ks_tilde`` is at most this fraction of the d0 trace's sampling rate ``1/dU`` (so the
tail fit of ``analyze``, from ks_tilde to half the Nyquist, keeps a range)."""
ESTIMATOR = ("Rq: rms of the levelled heights; M0, M1, M2: sum over the 2-D FFT grid of "
             "|k|^i S(k) dkx dky, S the periodogram of the levelled heights ({window} "
             "window, its mean square divided out), k in cycles per length; lambda0 = "
             "sqrt(M0/M2)/2, delta_z = sqrt(1 - M1^2/(M0 M2)); composite = track + slider "
             "moments; k_s: the radial wavenumber below which 99 % of M2 lies")


@dataclass(frozen=True)
class Prepared:
    """The two surfaces as scanned (heights float64 ``[y, x]``, x the sliding direction,
    one step) and what was done to them (``steps``, for the summary)."""

    track: Topography
    slider: Topography
    steps: dict


def prepare(track: TopographySource, slider: TopographySource, *, dx: float | None = None,
            unit: str | None = None, track_region: Region | None = None,
            slider_region: Region | None = None, direction: str = "x", slider_face: str = "up",
            level_method: str = "plane", resample_method: str | None = None,
            step: float | None = None) -> Prepared:
    """Both surfaces read, cut, checked, levelled, resampled, oriented and the slider turned
    over onto the track (module docstring).

    Parameters
    ----------
    track, slider
        Paths, :class:`~clrough.topography.Topography`, SurfaceTopography topographies, or
        arrays ``z[y, x]`` (then ``dx`` and ``unit`` give their step).
    dx : float, optional
        Grid step (``unit``) of inputs that do not state one.
    unit : str, optional
        Length unit of such inputs (heights in the same unit).
    track_region, slider_region : (x0, x1, y0, y1), optional
        Grid points of each input used (ends exclusive); default all.
    direction : {"x", "y"}
        The sliding direction, along the inputs' x (axis 1) or y (axis 0).
    slider_face : {"up", "down"}
        ``"up"`` (default): the slider's heights ``h`` were measured face-up, as a surface
        lies on a profilometer; it is turned over onto the track about the sliding axis x
        (its centre line along x, so it covers the same track rows): the heights scanned
        are ``z_slider(x, y) = -h(x, -y)``, rows across the sliding direction in reverse
        order and negated, after levelling, resampling and orienting. ``"down"``: the
        heights are already the slider's face as seen from the track (``z_slider = h``,
        as ``simulate``'s slider).
    level_method : {"plane", "mean", "quadratic", "none"}
        :func:`clrough.topography.level`, each surface on its own.
    resample_method : {"fourier", "linear"}, optional
        Resample both surfaces to ``step`` (default: the coarsest of their steps).
    step : float, optional
        With ``resample_method``: the common step, the track's unit.
    """
    _check_options(direction, slider_face, resample_method, step)
    t, s = _levelled(track, slider, dx, unit, track_region, slider_region, level_method)
    steps: dict[str, object] = {"read": {"track": t.record(), "slider": s.record()},
             "track_region": _list(track_region), "slider_region": _list(slider_region),
             "level": level_method, "resample": resample_method, "direction": direction,
             "slider_face": slider_face}
    if resample_method is not None:
        step = max(t.dx, t.dy, s.dx, s.dy) if step is None else float(step)
        t, s = resample(t, step, resample_method), resample(s, step, resample_method)
        steps["step"] = step
    _check_steps(t, s)
    if direction == "y":
        t, s = (replace(v, heights=v.heights.T, dx=v.dy, dy=v.dx) for v in (t, s))
    _check_shapes(t, s)
    if slider_face == "up":
        s = turn_over(s)
    return Prepared(t, s, steps)


def _check_options(direction: str, slider_face: str, resample_method: str | None,
                   step: float | None) -> None:
    """Refuse (ParameterError) options :func:`prepare` cannot take, before reading."""
    if direction not in DIRECTIONS:
        raise ParameterError("direction", "x or y", direction)
    if slider_face not in SLIDER_FACES:
        raise ParameterError("slider_face", "up (measured face-up: turned over onto the "
                             "track) or down (already facing the track)", slider_face)
    if step is not None and resample_method is None:
        raise ParameterError("step", "given only with {resample_method}", step)


def _levelled(track: TopographySource, slider: TopographySource, dx: float | None,
              unit: str | None, track_region: Region | None, slider_region: Region | None,
              level_method: str) -> tuple[Topography, Topography]:
    """Both surfaces read (the slider in the track's unit), cut to their regions, checked
    (distinct, defined) and levelled, each then checked rough."""
    t = as_topography(track, "track", dx, None, unit)
    s = to_unit(as_topography(slider, "slider", dx, None, unit), t.unit, "slider")
    cut_t, cut_s = cut(t, track_region, "track"), cut(s, slider_region, "slider")
    check_distinct(t, s, track_region, slider_region)
    check_defined(cut_t, "track")
    check_defined(cut_s, "slider")
    levelled = level(cut_t, level_method), level(cut_s, level_method)
    for read, done, name in zip((cut_t, cut_s), levelled, ("track", "slider")):
        check_rough(read, done, name)
    return levelled


def turn_over(slider: Topography) -> Topography:
    """A face-up slider turned over onto the track about the sliding axis x: heights
    ``-h(x, -y)`` (rows ``[y, x]`` in reverse order, negated), about its centre line along x,
    so that it covers the same rows of the track. Exact (no rounding)."""
    return replace(slider, heights=-slider.heights[::-1, :])


def check_distinct(track: Topography, slider: Topography, track_region: Region | None,
                   slider_region: Region | None) -> None:
    """Refuse (ParameterError naming ``--slider-region``) a slider whose region overlaps the
    track's region of the same surface: a slider cut from the track's own points meets its
    own copy (face down: d0 = 0 at the aligned position). The same surface: equal heights
    and shape (one file given twice, one array, or a copy of it); ``None`` regions are
    the whole surface. Disjoint regions of one file are accepted."""
    if track.shape != slider.shape or not np.array_equal(track.heights, slider.heights,
                                                         equal_nan=True):
        return
    ny, nx = track.shape
    (tx0, tx1, ty0, ty1), (sx0, sx1, sy0, sy1) = (
        (0, nx, 0, ny) if r is None else r for r in (track_region, slider_region))
    if max(tx0, sx0) < min(tx1, sx1) and max(ty0, sy0) < min(ty1, sy1):
        raise ParameterError("slider_region", f"disjoint from {{track_region}} "
                             f"({_text(track_region)}) when the slider and the track are one "
                             f"surface ({track.source}): the slider would meet its own copy",
                             _text(slider_region))


def _text(region: Region | None) -> str:
    return "all" if region is None else "{}:{},{}:{}".format(*region)


def _list(region) -> list | None:
    return None if region is None else [int(v) for v in region]


def _check_steps(t: Topography, s: Topography) -> None:
    steps = {"track dx": t.dx, "track dy": t.dy, "slider dx": s.dx, "slider dy": s.dy}
    if not all(math.isclose(v, t.dx, rel_tol=STEP_RTOL) for v in steps.values()):
        shown = ", ".join(f"{k} {v:g}" for k, v in steps.items())
        raise ParameterError("resample_method", f"given when the grid steps differ ({shown} "
                             f"{t.unit}): fourier or linear, to {{step}} (default the coarsest)")


def _check_shapes(t: Topography, s: Topography) -> None:
    (ny_t, nx_t), (ny_s, nx_s) = t.shape, s.shape
    if ny_t != ny_s:
        raise ParameterError("track_region", f"as many rows across the sliding direction "
                             f"as the slider ({ny_s}; the track has {ny_t})")
    if nx_s >= nx_t:
        raise ParameterError("slider_region", f"shorter than the track along the sliding "
                             f"direction ({nx_t} points; the slider has {nx_s})")
    if nx_t - nx_s + 1 < MIN_POSITIONS:
        raise ParameterError("track", f"at least {MIN_POSITIONS - 1} points longer than the "
                             f"slider along the sliding direction (>= {MIN_POSITIONS} "
                             f"positions; {nx_t} vs {nx_s} gives {nx_t - nx_s + 1})")


def surface_moments(prepared: Prepared, window: str = "hann") -> dict:
    """The spectral moments of each surface and of their composite, and the dimensionless
    scales: ``Rq_star``, ``lambda0``, ``delta_z``, ``L_tilde``, ``N``, ``ks_tilde``."""
    t = spectral_moments(prepared.track, window, "track")
    s = spectral_moments(prepared.slider, window, "slider")
    comp = moments_record(*(t[m] + s[m] for m in ("M0", "M1", "M2")))
    lambda0, dx = comp["lambda0"], prepared.track.dx
    ny, Ls = prepared.slider.shape
    L_tilde = math.sqrt(Ls * ny) * dx / lambda0
    ks = max(t["k_s"], s["k_s"])
    return {"unit": prepared.track.unit, "Rq_star": math.hypot(t["Rq"], s["Rq"]),
            "lambda0": lambda0, "delta_z": comp["delta_z"], "L_tilde": L_tilde,
            "N": 4 / math.pi * L_tilde ** 2, "Lx": Ls * dx, "Ly": ny * dx,
            "ks_tilde": min(ks * lambda0, KS_CAP * lambda0 / dx), "k_s": ks,
            "track": t, "slider": s, "composite": comp,
            "estimator": ESTIMATOR.format(window=window)}


def measured_params(prepared: Prepared, window: str, slider_dof: str,
                    load_point: tuple[float, float],
                    rq_star: float | None) -> dict:
    """The ``params`` of the summary: the inputs (with the SHA-256 of the scanned heights)
    and every choice that made them, so a folder of another input is another run."""
    params = {"model": "measured", "draws": 1, **prepared.steps, "window": window,
              "heights_sha256": {name: hashlib.sha256(np.ascontiguousarray(
                  v.heights, np.float32).tobytes()).hexdigest()
                  for name, v in (("track", prepared.track), ("slider", prepared.slider))}}
    if rq_star is not None:
        params["rq_star"] = float(rq_star)
    if slider_dof == "tilt":
        params.update(slider_dof="tilt", load_point=[float(v) for v in load_point])
    return params


def scan_measured(track: TopographySource, slider: TopographySource, *,
                  out: str | Path | None = None, overwrite: bool = False,
                  device: Device | str | None = None, method: str = "pruned",
                  slider_dof: str = "fixed", load_point: tuple[float, float] = CENTRE,
                  window: str = "hann", rq_star: float | None = None,
                  keep_surfaces: bool = False, **options: Any) -> Run:
    """d0 of a given track and slider: a :class:`clrough.simulate.Run` of one draw.

    ``track``, ``slider`` and ``options`` (dx, unit, regions, direction, slider_face,
    level_method, resample_method, step) as :func:`prepare`: by default (``slider_face =
    "up"``) the slider is turned over about the sliding axis x, ``z_slider(x, y) = -h(x, -y)``;
    ``slider_face="down"`` scans its heights as given (as ``simulate``'s slider, already seen
    from the track). ``window`` for the moments (:func:`surface_moments`). ``rq_star`` (the
    surfaces' unit) replaces the measured Rq* as the unit of d0.npy (e.g. ``sqrt(2) Rq`` of a
    model, to compare with ``simulate`` bit for bit). ``out``: also write the run folder there
    (checked before the scan). ``slider_dof``, ``load_point``: the tilting slider, as in
    ``simulate``. Contact indices, the load point and the supports refer to the slider as
    scanned: turned over, its row ``j`` is the input's row ``ny - 1 - j``.
    """
    prepared = prepare(track, slider, **options)
    measured = surface_moments(prepared, window)
    _check_rq_star(rq_star, measured["Rq_star"])
    params = measured_params(prepared, window, slider_dof, load_point, rq_star)
    if out is not None:
        from .simulate import check_run_folder
        check_run_folder(out, params, overwrite)
    device = device if isinstance(device, Device) else Device(device)
    scanner = make_scanner(device, method, slider_dof,
                           **({"load_point": load_point} if slider_dof == "tilt" else {}))
    start = time.perf_counter()
    t32, s32 = (np.ascontiguousarray(v.heights, np.float32)
                for v in (prepared.track, prepared.slider))
    result = scanner(*(cl_array.to_device(device.queue, a) for a in (t32, s32)))
    seconds = time.perf_counter() - start
    unit = measured["Rq_star"] if rq_star is None else float(rq_star)
    dx = prepared.track.dx
    result = result.in_units(unit, unit * dx / measured["lambda0"])
    run = _run(result, params, measured, prepared, scanner, device, unit, seconds,
               slider_dof == "tilt")
    if keep_surfaces:
        run.surfaces.append((s32, t32))
    if out is not None:
        run.write(out, overwrite)
    return run


RQ_STAR_RANGE = 1e6
"""A given ``rq_star`` is within this factor of the measured Rq* (d0 / rq_star stays a
finite, meaningful number)."""


def _check_rq_star(rq_star: float | None, measured: float) -> None:
    """Refuse (ParameterError naming ``--rq-star``) a unit of d0 that is not a finite height
    within ``RQ_STAR_RANGE`` of the measured Rq*."""
    if rq_star is None:
        return
    low, high = measured / RQ_STAR_RANGE, measured * RQ_STAR_RANGE
    real(rq_star, "rq_star", f"a height in [{low:.3g}, {high:.3g}] (the measured Rq* "
         f"{measured:.4g} within a factor {RQ_STAR_RANGE:g})", lambda v: low <= v <= high)


def _run(result, params, measured, prepared, scanner, device, unit, seconds,
         tilted: bool) -> Run:
    d0 = result.d0[None, :]
    ny, Ls = prepared.slider.shape
    dx, lambda0 = prepared.track.dx, measured["lambda0"]
    grid = {"slider_shape": [ny, Ls], "track_shape": list(prepared.track.shape),
            "positions": int(d0.shape[1]), "dx": dx, "dU": dx / lambda0, "L": Ls * dx,
            "ks_tilde": measured["ks_tilde"], "nyquist_tilde": 0.5 * lambda0 / dx,
            "unit": measured["unit"],
            "rule": "given surfaces: their own step (after resampling, if asked)"}
    tilt = None
    if tilted:
        tilt = {k: np.asarray(v, TILT_FILES[k][1])[None]
                for k, v in tilt_outputs(result).items()}
    summary = Summary.of(
        d0, tilt=tilt, rq_star_over_lambda0=unit / lambda0, params=params, grid=grid,
        N=measured["N"], delta_z=measured["delta_z"],
        measured={**measured, "d0_unit": unit, "d0_unit_is": "measured Rq*"
                  if "rq_star" not in params else "given rq_star"},
        device=device.info, fft_backend=None, scan_method=scanner.method,
        scan_pairs=result.work.exact_pairs, scan_pairs_fraction=result.work.fraction,
        timings={"scan_s": seconds, "total_s": seconds})
    return Run(d0=d0, summary=summary.to_json(), contacts=result.contacts[None], tilt=tilt)
