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
   refuse a slider that is a copy of a window of the track (:func:`check_not_copy`);
   with ``high_pass_track``, remove from both the wavenumbers ``|k| < 1/Lx`` (``Lx`` the
   slider's length along x: ``simulate``'s ``kL = 1/L``; :func:`clrough.topography.high_pass`);
7. turn the slider over onto the track (``slider_face = "up"``, the default: the file holds
   its face measured face-up, so seen from the track its heights are ``-h(x, -y)``, turned
   about its centre line along the sliding axis x; ``"down"``: the heights are already its
   face as seen from the track, used as they are).

A slider and a track cut from one surface (the same file, or equal arrays) must not overlap:
the slider would meet its own copy (:func:`check_distinct`).

:func:`scan_measured` then scans them exactly (:mod:`clrough.scan`) and returns a
:class:`clrough.simulate.Run` whose folder ``analyze`` reads as any other. The scales
(:func:`surface_moments`) come from one estimator, the heights and their slopes
(:func:`clrough.topography.gradient_moments`: no window): d0.npy is ``d0 / Rq*`` with
``Rq* = sqrt(Rq_track**2 + Rq_slider**2)`` (the rms of the composite ``track(x + u) -
slider(x)``; for two surfaces of one PSD, the paper's ``sqrt(2) Rq``), ``u`` in units of the
composite's ``lambda0 = pi Rq*/Rdq*``, ``Rdq* = sqrt(Rdq_track**2 + Rdq_slider**2)`` (the
moments of the difference of independent surfaces are the sums of theirs), ``L_tilde =
sqrt(Lx Ly)/lambda0`` (the slider's area as a square), ``N = (4/pi) L_tilde**2``, the
composite's gradient covariance (for the Euler characteristic of an anisotropic pair);
``delta_z``, which needs M1, from the periodogram (``window``). The periodogram's own scales
(Hann and no window) are kept as alternatives, their spread as a systematic error
(``measured.scales``). Physical values (unit, Rq*, lambda0, the moments of each surface) are
in the summary's ``measured`` record; ``d0 * Rq*`` is d0 in the surfaces' unit.

A curved slider (``slider_form``, :mod:`clrough.surface.form`) is given in physical units: its
radius ``R`` in the surfaces' length unit (metres for files in metres), a table's heights in
their height unit; the summary records ``R_tilde = R Rq*/lambda0**2`` (measured Rq* and
lambda0) in ``measured`` and the footprint check in ``footprint`` (``docs/curved.md``).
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
from .evt.heights import MIN_EXCEEDANCES, TAIL_FRACTION, EmpiricalHeights
from .scan import make_scanner
from .scan_names import CENTRE
from .simulate import Run
from .spectral import bandwidth
from .summary import Summary, footprint_record
from .surface.form import FormApplier, SliderForm, check_apex, check_footprint, check_form
from .topography import (
    STEP_RTOL,
    WINDOWS,
    Region,
    Topography,
    TopographySource,
    as_topography,
    check_defined,
    check_rough,
    cut,
    gradient_moments,
    high_pass,
    level,
    resample,
    spectral_moments,
    to_unit,
    window_correlation,
)

DIRECTIONS = ("x", "y")
SLIDER_FACES = ("up", "down")
"""How the slider's heights were measured: face-up (turned over onto the track here) or
already as seen from the track."""
MIN_POSITIONS = 32
"""Fewest slider positions accepted: the analysis needs a trace to take a spectrum of."""
KS_CAP = 0.2
"""``ks_tilde`` is at most this fraction of the d0 trace's sampling rate ``1/dU`` (so the
tail fit of ``analyze``, from ks_tilde to half the Nyquist, keeps a range)."""
ESTIMATOR = "gradient"
"""The estimator of the scales (``measured.scales.estimator``)."""
ESTIMATORS = {
    "gradient": "Rq: rms of the levelled heights; Rdq: rms gradient, forward differences "
    "between neighbouring points (gradient covariance: also the two diagonals); "
    "M2 = Rdq^2/(2 pi)^2, lambda0 = pi Rq/Rdq (no window); delta_z = sqrt(1 - "
    "M1^2/(M0 M2)) from the periodogram ({window} window: M1 has no local "
    "estimate); composite = sum of the track's and the slider's moments",
    "periodogram": "M0, M1, M2: sum over the 2-D FFT grid of |k|^i S(k) dkx dky, S the "
    "periodogram of the levelled heights ({window} window, its mean square "
    "divided out), k in cycles per length; Rq* = sqrt(M0), lambda0 = "
    "sqrt(M0/M2)/2, delta_z = sqrt(1 - M1^2/(M0 M2)); gradient covariance "
    "(2 pi)^2 sum k_i k_j S; composite = sum of the moments",
}
"""Each estimator in words; k_s (analyze's tail fit) is always the periodogram's: the radial
wavenumber below which 99 % of its M2 lies."""
SCALES = ("Rq_star", "lambda0", "delta_z", "L_tilde", "N")
"""The scales each estimator gives, whose spread is their systematic error."""
COPY_CORRELATION = 0.9999
"""A slider whose plane-levelled heights correlate with a window of the track's by this
much or more is a copy of it (:func:`check_not_copy`): copies through float32, unit
conversion or levelling stay within 1e-7 of 1; independent rough surfaces of even a few
patches stay far below."""


@dataclass(frozen=True)
class Prepared:
    """The two surfaces as scanned (heights float64 ``[y, x]``, x the sliding direction,
    one step) and what was done to them (``steps``, for the summary)."""

    track: Topography
    slider: Topography
    steps: dict


def prepare(
    track: TopographySource,
    slider: TopographySource,
    *,
    dx: float | None = None,
    unit: str | None = None,
    track_region: Region | None = None,
    slider_region: Region | None = None,
    direction: str = "x",
    slider_face: str = "up",
    level_method: str = "plane",
    resample_method: str | None = None,
    step: float | None = None,
    high_pass_track: bool = False,
) -> Prepared:
    """Both surfaces read, cut, checked, levelled, resampled, oriented, high-passed if asked
    and the slider turned over onto the track (module docstring).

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
    high_pass_track : bool
        Remove from both surfaces their wavenumbers ``|k| < 1/Lx`` (cycles per length; ``Lx``
        the slider's length along the sliding direction), as ``simulate``'s PSD is zero below
        ``kL = 1/L``: the track's wavelengths longer than the slider (and the slider's half
        wave). Default off: d0 then includes the track's long waves (docs/measured.md).
    """
    _check_options(direction, slider_face, resample_method, step)
    t, s = _levelled(track, slider, dx, unit, track_region, slider_region, level_method)
    steps: dict[str, object] = {
        "read": {"track": t.record(), "slider": s.record()},
        "track_region": _list(track_region),
        "slider_region": _list(slider_region),
        "level": level_method,
        "resample": resample_method,
        "direction": direction,
        "slider_face": slider_face,
        "high_pass_track": None,
    }
    if resample_method is not None:
        step = max(t.dx, t.dy, s.dx, s.dy) if step is None else float(step)
        t, s = resample(t, step, resample_method), resample(s, step, resample_method)
        steps["step"] = step
    _check_steps(t, s)
    check_not_copy(t, s)
    if direction == "y":
        t, s = (replace(v, heights=v.heights.T, dx=v.dy, dy=v.dx) for v in (t, s))
    _check_shapes(t, s)
    if high_pass_track:
        k_cut = 1.0 / (s.shape[1] * s.dx)
        t, s = high_pass(t, k_cut), high_pass(s, k_cut)
        steps["high_pass_track"] = {"k_cut": k_cut, "method": "DCT-II, |k| < k_cut removed"}
    if slider_face == "up":
        s = turn_over(s)
    return Prepared(t, s, steps)


def _check_options(
    direction: str, slider_face: str, resample_method: str | None, step: float | None
) -> None:
    """Refuse (ParameterError) options :func:`prepare` cannot take, before reading."""
    if direction not in DIRECTIONS:
        raise ParameterError("direction", "x or y", direction)
    if slider_face not in SLIDER_FACES:
        raise ParameterError(
            "slider_face",
            "up (measured face-up: turned over onto the track) or down (already facing the track)",
            slider_face,
        )
    if step is not None and resample_method is None:
        raise ParameterError("step", "given only with {resample_method}", step)


def _levelled(
    track: TopographySource,
    slider: TopographySource,
    dx: float | None,
    unit: str | None,
    track_region: Region | None,
    slider_region: Region | None,
    level_method: str,
) -> tuple[Topography, Topography]:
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


def check_distinct(
    track: Topography, slider: Topography, track_region: Region | None, slider_region: Region | None
) -> None:
    """Refuse (ParameterError naming ``--slider-region``) a slider whose region overlaps the
    track's region of the same surface: a slider cut from the track's own points meets its
    own copy (face down: d0 = 0 at the aligned position). The same surface: equal heights
    and shape (one file given twice, one array, or a copy of it); ``None`` regions are
    the whole surface. Disjoint regions of one file are accepted."""
    if track.shape != slider.shape or not np.array_equal(
        track.heights, slider.heights, equal_nan=True
    ):
        return
    ny, nx = track.shape
    (tx0, tx1, ty0, ty1), (sx0, sx1, sy0, sy1) = (
        (0, nx, 0, ny) if r is None else r for r in (track_region, slider_region)
    )
    if max(tx0, sx0) < min(tx1, sx1) and max(ty0, sy0) < min(ty1, sy1):
        raise ParameterError(
            "slider_region",
            f"disjoint from {{track_region}} "
            f"({_text(track_region)}) when the slider and the track are one "
            f"surface ({track.source}): the slider would meet its own copy",
            _text(slider_region),
        )


def check_not_copy(track: Topography, slider: Topography) -> None:
    """Refuse (ParameterError naming ``slider``) a slider that is a copy of a window of the
    track: the largest correlation of its plane-levelled heights with a window's
    (:func:`clrough.topography.window_correlation`) at least ``COPY_CORRELATION`` (one array
    given twice, or a crop of the track saved to another file, levelled or not). Any face:
    turned over, it is still the track's own surface."""
    r, (y0, x0) = window_correlation(track.heights, slider.heights)
    if r >= COPY_CORRELATION:
        ny, nx = slider.shape
        raise ParameterError(
            "slider",
            f"a surface of its own, not a copy of the track's: "
            f"its heights match the track's points {x0}:{x0 + nx},"
            f"{y0}:{y0 + ny} (correlation {r:.6f} >= {COPY_CORRELATION}; "
            f"it would meet its own copy)",
            slider.source,
        )


def _text(region: Region | None) -> str:
    return "all" if region is None else "{}:{},{}:{}".format(*region)


def _list(region) -> list | None:
    return None if region is None else [int(v) for v in region]


def _check_steps(t: Topography, s: Topography) -> None:
    steps = {"track dx": t.dx, "track dy": t.dy, "slider dx": s.dx, "slider dy": s.dy}
    if not all(math.isclose(v, t.dx, rel_tol=STEP_RTOL) for v in steps.values()):
        shown = ", ".join(f"{k} {v:g}" for k, v in steps.items())
        raise ParameterError(
            "resample_method",
            f"given when the grid steps differ ({shown} "
            f"{t.unit}): fourier or linear, to {{step}} (default the coarsest)",
        )


def _check_shapes(t: Topography, s: Topography) -> None:
    (ny_t, nx_t), (ny_s, nx_s) = t.shape, s.shape
    if ny_t != ny_s:
        raise ParameterError(
            "track_region",
            f"as many rows across the sliding direction "
            f"as the slider ({ny_s}; the track has {ny_t})",
        )
    if nx_s >= nx_t:
        raise ParameterError(
            "slider_region",
            f"shorter than the track along the sliding "
            f"direction ({nx_t} points; the slider has {nx_s})",
        )
    if nx_t - nx_s + 1 < MIN_POSITIONS:
        raise ParameterError(
            "track",
            f"at least {MIN_POSITIONS - 1} points longer than the "
            f"slider along the sliding direction (>= {MIN_POSITIONS} "
            f"positions; {nx_t} vs {nx_s} gives {nx_t - nx_s + 1})",
        )


def surface_moments(prepared: Prepared, window: str = "hann") -> dict:
    """The moments of each surface and of their composite, and the dimensionless scales
    ``Rq_star``, ``lambda0``, ``delta_z``, ``L_tilde``, ``N`` (``ESTIMATOR``: heights and
    slopes; ``delta_z`` and ``k_s`` from the periodogram with ``window``), with ``scales``:
    the periodogram's own scales for each window as alternatives, and their spread."""
    if window not in WINDOWS:
        raise ParameterError("window", f"one of {', '.join(WINDOWS)}", window)
    slopes = {name: gradient_moments(v, name) for name, v in _surfaces(prepared)}
    spectra = {
        w: {name: spectral_moments(v, w, name) for name, v in _surfaces(prepared)} for w in WINDOWS
    }
    composite = {
        "M0": sum(m["M0"] for m in slopes.values()),
        "gradient_covariance": _sum_matrices(m["gradient_covariance"] for m in slopes.values()),
    }
    primary = _scales(
        prepared,
        math.hypot(*(m["Rq"] for m in slopes.values())),
        composite["gradient_covariance"],
        _delta_z(spectra[window]),
    )
    alternatives = {
        f"periodogram, {w} window": _periodogram_scales(prepared, spectra[w]) for w in WINDOWS
    }
    ks = max(spectra[window][name]["k_s"] for name in slopes)
    lambda0, dx = primary["lambda0"], prepared.track.dx
    return {
        "unit": prepared.track.unit,
        **primary,
        "ks_tilde": min(ks * lambda0, KS_CAP * lambda0 / dx),
        "k_s": ks,
        **{name: {**slopes[name], "periodogram": spectra[window][name]} for name in slopes},
        "composite": {
            **composite,
            "Rq": primary["Rq_star"],
            "Rdq": math.pi * primary["Rq_star"] / lambda0,
            "lambda0": lambda0,
            "delta_z": primary["delta_z"],
        },
        "scales": _spread(primary, alternatives, window),
        "estimator": ESTIMATORS[ESTIMATOR].format(window=window),
    }


def _surfaces(prepared: Prepared) -> tuple[tuple[str, Topography], ...]:
    return ("track", prepared.track), ("slider", prepared.slider)


def _sum_matrices(matrices) -> list[list[float]]:
    return np.sum([np.asarray(m, dtype=np.float64) for m in matrices], axis=0).tolist()


def _delta_z(spectra: dict) -> float:
    """``delta_z`` of the composite of two periodograms' moments (their sums)."""
    M0, M1, M2 = (sum(m[k] for m in spectra.values()) for k in ("M0", "M1", "M2"))
    return bandwidth(M0, M1, M2)


def _scales(
    prepared: Prepared, rq_star: float, gradient: list[list[float]], delta_z: float
) -> dict:
    """The scales of a composite of rms ``rq_star`` and gradient covariance ``gradient``:
    ``lambda0 = pi rq_star/sqrt(trace)``, ``L_tilde = sqrt(Lx Ly)/lambda0``, ``N = (4/pi)
    L_tilde**2``; ``Lx, Ly`` the slider's sides (the surfaces' unit)."""
    ny, nx = prepared.slider.shape
    Lx, Ly = nx * prepared.slider.dx, ny * prepared.slider.dy
    lambda0 = math.pi * rq_star / math.sqrt(gradient[0][0] + gradient[1][1])
    L_tilde = math.sqrt(Lx * Ly) / lambda0
    return {
        "Rq_star": rq_star,
        "lambda0": lambda0,
        "delta_z": delta_z,
        "L_tilde": L_tilde,
        "N": 4 / math.pi * L_tilde**2,
        "Lx": Lx,
        "Ly": Ly,
        "gradient_covariance": gradient,
    }


def _periodogram_scales(prepared: Prepared, spectra: dict) -> dict:
    """The scales from the periodogram's own moments alone (its M0 too)."""
    rq_star = math.hypot(*(math.sqrt(m["M0"]) for m in spectra.values()))
    gradient = _sum_matrices(m["gradient_covariance"] for m in spectra.values())
    return _scales(prepared, rq_star, gradient, _delta_z(spectra))


def _spread(primary: dict, alternatives: dict, window: str) -> dict:
    """``measured.scales``: the estimator, each alternative's scales, and for each scale the
    range over all estimators (``low``, ``high``) and the largest relative deviation of an
    alternative from the estimator's value (``relative``), the systematic error."""
    values = [primary, *alternatives.values()]
    systematic = {
        k: {
            "low": min(v[k] for v in values),
            "high": max(v[k] for v in values),
            "relative": max(
                abs(v[k] / primary[k] - 1) if primary[k] else 0.0 for v in alternatives.values()
            ),
        }
        for k in SCALES
    }
    return {
        "estimator": ESTIMATOR,
        "alternatives": alternatives,
        "systematic": systematic,
        "descriptions": {
            ESTIMATOR: ESTIMATORS[ESTIMATOR].format(window=window),
            **{
                name: ESTIMATORS["periodogram"].format(window=w)
                for name, w in zip(alternatives, WINDOWS)
            },
        },
    }


def measured_params(
    prepared: Prepared,
    window: str,
    slider_dof: str,
    load_point: tuple[float, float],
    rq_star: float | None,
) -> dict:
    """The ``params`` of the summary: the inputs (with the SHA-256 of the scanned heights)
    and every choice that made them, so a folder of another input is another run."""
    params = {
        "model": "measured",
        "draws": 1,
        **prepared.steps,
        "window": window,
        "heights_sha256": {
            name: hashlib.sha256(np.ascontiguousarray(v.heights, np.float32).tobytes()).hexdigest()
            for name, v in (("track", prepared.track), ("slider", prepared.slider))
        },
    }
    if rq_star is not None:
        params["rq_star"] = float(rq_star)
    if slider_dof == "tilt":
        params.update(slider_dof="tilt", load_point=[float(v) for v in load_point])
    return params


def scan_measured(
    track: TopographySource,
    slider: TopographySource,
    *,
    out: str | Path | None = None,
    overwrite: bool = False,
    device: Device | str | None = None,
    method: str = "pruned",
    slider_dof: str = "fixed",
    load_point: tuple[float, float] = CENTRE,
    window: str = "hann",
    rq_star: float | None = None,
    keep_surfaces: bool = False,
    slider_form: SliderForm | None = None,
    footprint: str = "warn",
    **options: Any,
) -> Run:
    """d0 of a given track and slider: a :class:`clrough.simulate.Run` of one draw.

    ``track``, ``slider`` and ``options`` (dx, unit, regions, direction, slider_face,
    level_method, resample_method, step, high_pass_track) as :func:`prepare`: by default
    (``slider_face = "up"``) the slider is turned over about the sliding axis x,
    ``z_slider(x, y) = -h(x, -y)``;
    ``slider_face="down"`` scans its heights as given (as ``simulate``'s slider, already seen
    from the track). ``window`` for the moments (:func:`surface_moments`). ``rq_star`` (the
    surfaces' unit) replaces the measured Rq* as the unit of d0.npy (e.g. ``sqrt(2) Rq`` of a
    model, to compare with ``simulate`` bit for bit). ``out``: also write the run folder there
    (checked before the scan). ``slider_dof``, ``load_point``: the tilting slider, as in
    ``simulate``. Contact indices, the load point and the supports refer to the slider as
    scanned: turned over, its row ``j`` is the input's row ``ny - 1 - j``. ``slider_form``:
    a curved slider in the surfaces' units (see the module docstring), added to the slider
    as scanned (its apex the slider's centre); ``footprint`` as in ``simulate``.
    """
    form = check_form(slider_form, slider_dof, footprint)
    prepared = prepare(track, slider, **options)
    measured = surface_moments(prepared, window)
    _check_rq_star(rq_star, measured["Rq_star"])
    params = {**measured_params(prepared, window, slider_dof, load_point, rq_star), **form.params()}
    if form.kind == "table":
        params["slider_form_sha256"] = form.digest(prepared.slider.shape, prepared.track.dx, 1.0)
    if out is not None:
        from .simulate import check_run_folder

        check_run_folder(out, params, overwrite)
    device = device if isinstance(device, Device) else Device(device)
    scanner = make_scanner(device, method, slider_dof, load_point=load_point)
    start = time.perf_counter()
    t32, s32 = (
        np.ascontiguousarray(v.heights, np.float32) for v in (prepared.track, prepared.slider)
    )
    track_dev, slider_dev = (cl_array.to_device(device.queue, a) for a in (t32, s32))
    dx = prepared.track.dx
    if not form.flat:  # in the surfaces' units: R (length), heights as they are
        check_apex(form, s32.shape, dx, measured["Rq_star"])
        FormApplier(device, form, s32.shape, 1.0, dx)(slider_dev, 0)
    result = scanner(track_dev, slider_dev)
    seconds = time.perf_counter() - start
    unit = measured["Rq_star"] if rq_star is None else float(rq_star)
    measured["heights"] = outward_heights(prepared, unit)
    result = result.in_units(unit, unit * dx / measured["lambda0"])
    fp = (
        None
        if form.flat
        else check_footprint(
            footprint_record(
                form.edge_sag(s32.shape, dx) / unit,
                [(t32.max() - s32.min()) / unit - float(result.d0.min())],
            ),
            footprint,
            "L_tilde",
            measured["L_tilde"],
        )
    )
    if form.R_tilde is not None:
        measured = {
            **measured,
            "R_tilde": form.R_tilde * measured["Rq_star"] / measured["lambda0"] ** 2,
        }
    run = _run(
        result, params, measured, prepared, scanner, device, unit, seconds, slider_dof == "tilt", fp
    )
    if keep_surfaces:
        run.surfaces.append((s32 if form.flat else slider_dev.get(), t32))
    if out is not None:
        run.write(out, overwrite)
    return run


def outward_heights(prepared: Prepared, unit: float) -> dict:
    """The bodies' outward height distributions in units of d0's unit, the non-Gaussian
    theories' input (:class:`clrough.evt.EmpiricalHeights` records): the track's heights and
    minus the slider's as scanned (its outward heights: turned over if face up, so
    ``d = track - slider`` is their sum). ``{"omitted": reason}`` for a surface too small for
    the tail fit."""
    small = [
        f"the {name} has {v.heights.size}"
        for name, v in (("track", prepared.track), ("slider", prepared.slider))
        if v.heights.size * TAIL_FRACTION < MIN_EXCEEDANCES
    ]
    if small:
        return {
            "omitted": f"{'; '.join(small)} points; the tail fit needs >= "
            f"{MIN_EXCEEDANCES / TAIL_FRACTION:.0f}"
        }
    return {
        "track": EmpiricalHeights.fit(prepared.track.heights / unit).record(),
        "slider": EmpiricalHeights.fit(-prepared.slider.heights / unit).record(),
    }


RQ_STAR_RANGE = 1e6
"""A given ``rq_star`` is within this factor of the measured Rq* (d0 / rq_star stays a
finite, meaningful number)."""


def _check_rq_star(rq_star: float | None, measured: float) -> None:
    """Refuse (ParameterError naming ``--rq-star``) a unit of d0 that is not a finite height
    within ``RQ_STAR_RANGE`` of the measured Rq*."""
    if rq_star is None:
        return
    low, high = measured / RQ_STAR_RANGE, measured * RQ_STAR_RANGE
    real(
        rq_star,
        "rq_star",
        f"a height in [{low:.3g}, {high:.3g}] (the measured Rq* "
        f"{measured:.4g} within a factor {RQ_STAR_RANGE:g})",
        lambda v: low <= v <= high,
    )


def _run(
    result,
    params,
    measured,
    prepared,
    scanner,
    device,
    unit,
    seconds,
    tilted: bool,
    footprint: dict | None = None,
) -> Run:
    d0 = result.d0[None, :]
    ny, Ls = prepared.slider.shape
    dx, lambda0 = prepared.track.dx, measured["lambda0"]
    grid = {
        "slider_shape": [ny, Ls],
        "track_shape": list(prepared.track.shape),
        "positions": int(d0.shape[1]),
        "dx": dx,
        "dU": dx / lambda0,
        "L": Ls * dx,
        "ks_tilde": measured["ks_tilde"],
        "nyquist_tilde": 0.5 * lambda0 / dx,
        "unit": measured["unit"],
        "rule": "given surfaces: their own step (after resampling, if asked)",
    }
    tilt = None
    if tilted:
        tilt = {k: np.asarray(v, TILT_FILES[k][1])[None] for k, v in tilt_outputs(result).items()}
    summary = Summary.of(
        d0,
        tilt=tilt,
        rq_star_over_lambda0=unit / lambda0,
        params=params,
        grid=grid,
        N=measured["N"],
        delta_z=measured["delta_z"],
        measured={
            **measured,
            "d0_unit": unit,
            "d0_unit_is": "measured Rq*" if "rq_star" not in params else "given rq_star",
        },
        device=device.info,
        fft_backend=None,
        scan_method=scanner.method,
        scan_pairs=result.work.exact_pairs,
        scan_pairs_fraction=result.work.fraction,
        timings={"scan_s": seconds, "total_s": seconds},
        footprint=footprint,
    )
    return Run(d0=d0, summary=summary.to_json(), contacts=result.contacts[None], tilt=tilt)
