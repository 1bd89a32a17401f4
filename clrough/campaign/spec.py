"""Campaign files: their parsing and validation, the built-in campaigns, task expansion.

The format and its rules are the package's (:mod:`clrough.campaign`). Nothing here imports
OpenCL.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

import numpy as np

from ..errors import ParameterError
from ..fft import BACKENDS
from ..model import (
    CASE_AXES,
    POINTS_PER_SHORTEST_WAVELENGTH,
    check_alpha,
    check_b,
    check_kL_factor,
    check_L_tilde,
    check_points_per_wavelength,
    extra_values,
)
from ..scan_names import CENTRE, FORMS, METHODS, SLIDER_DOFS, check_load_point
from ..target import DEFAULT_MAX_DRAWS, Target, parse_target

TOP_KEYS = {
    "draws",
    "seed",
    "fft",
    "scan",
    "kL_factor",
    "slider_dof",
    "load_point",
    "constraints",
    "grid",
    "target_se",
    "max_draws",
    "points_per_wavelength",
    "slider_form",
}
CURVED_FORMS = FORMS[1:]  # clrough.surface.form's, each with its R_tilde
CONSTRAINT_KEYS = {"max_Ls"}
AXES = ("alpha", "b", "L_tilde")  # every case's; beyond them, clrough.model.CASE_AXES
AXIS_ALIASES = {"L": "L_tilde"}  # the command line's spelling
RANGE_KEYS = {"start", "stop", "num", "spacing"}
MAX_CASES = 10_000  # cases of a campaign (the paper's: 190)
MAX_TASKS = 100_000  # draws of a campaign in all, one Dask task each (the paper's: 2850)
MAX_FILE_BYTES = 1 << 20  # a campaign file
BUILTIN = ("paper", "paper-small", "paper-small-tilt", "curved-small", "smoke")


@dataclass(frozen=True)
class Campaign:
    """An expanded campaign: its cases, draws per case and settings."""

    name: str
    cases: tuple[tuple, ...]  # (alpha, b, L_tilde, *one value per extra axis, None: not given)
    skipped: tuple[tuple, ...]  # (*case, reason)
    draws: int
    seed: int
    fft: str = "scipy"
    scan: str = "pruned"
    kL_factor: float = 1.0
    slider_dof: str = "fixed"
    load_point: tuple[float, float] = CENTRE
    target: Target | None = None  # draws until it is reached (``draws`` is then its cap)
    points_per_wavelength: int = POINTS_PER_SHORTEST_WAVELENGTH
    extra_axes: tuple[str, ...] = ()  # the clrough.model.CASE_AXES its grids give
    slider_form: str = "flat"  # a curved form: each case's R_tilde is its radius

    def case_fields(self, case: tuple) -> dict:
        """A case's task fields: alpha, b, L_tilde, and the extra axes it gives."""
        alpha, b, L, *extras = case
        given = {k: v for k, v in zip(self.extra_axes, extras) if v is not None}
        return {"alpha": alpha, "b": b, "L_tilde": L, **given}

    def tasks(self, counts: dict[tuple, int] | None = None) -> list[dict]:
        """One dict per (case, draw), in the campaign's deterministic order (a tilted
        campaign's tasks also name the slider's freedom and load point; a grid of other
        than 12 points per shortest wavelength, its ``points_per_wavelength``; a curved
        slider, its ``slider_form``; a case of extra axes, their values: a default
        campaign's tasks, and so their store keys, are those before the options); ``counts``:
        the draws of each case (default ``draws`` each)."""
        tilt = (
            {"slider_dof": "tilt", "load_point": list(self.load_point)}
            if self.slider_dof == "tilt"
            else {}
        )
        points = self.points_per_wavelength
        grid = {} if points == POINTS_PER_SHORTEST_WAVELENGTH else {"points_per_wavelength": points}
        form = {} if self.slider_form == "flat" else {"slider_form": self.slider_form}
        counts = counts or dict.fromkeys(self.cases, self.draws)
        return [
            {
                **self.case_fields(case),
                "draw": d,
                "seed": self.seed,
                "kL_factor": self.kL_factor,
                "fft": self.fft,
                "scan": self.scan,
                **tilt,
                **grid,
                **form,
            }
            for case in self.cases
            for d in range(counts[case])
        ]


def task_seed(task: dict) -> int:
    """The 64-bit seed of one task's surfaces, from the campaign seed, case and draw (the
    case's extra axes, and a curved form, only where the task has them: the seeds of a
    campaign without them are unchanged)."""
    extras = [[k, v] for k, v in extra_values(task).items()]
    extras += [["slider_form", task["slider_form"]]] if "slider_form" in task else []
    blob = json.dumps(
        [
            task["seed"],
            task["alpha"],
            task["b"],
            task["L_tilde"],
            task["draw"],
            *([extras] if extras else []),
        ]
    )
    return int.from_bytes(hashlib.sha256(blob.encode()).digest()[:8], "little")


def load_campaign(source: str | Path) -> Campaign:
    """A :class:`Campaign` from a TOML file path or a built-in name (``paper``, ``paper-small``)."""
    allowed = f"a TOML file (UTF-8, at most {MAX_FILE_BYTES >> 10} KiB) or one of {BUILTIN}"
    if str(source) in BUILTIN:
        text, name = (files("clrough.campaigns") / f"{source}.toml").read_text(), str(source)
    else:
        name = str(source)
        try:
            if not Path(source).is_file():  # not a folder, nor /dev/zero
                raise ParameterError("CAMPAIGN", allowed, name)
            with open(source, "rb") as f:
                data = f.read(MAX_FILE_BYTES + 1)
            if len(data) > MAX_FILE_BYTES:
                raise ParameterError("CAMPAIGN", allowed, name)
            text = data.decode("utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ParameterError("CAMPAIGN", allowed, name) from exc
    try:
        spec = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, RecursionError) as exc:
        raise ParameterError(name, f"valid TOML ({exc})") from None
    return parse_campaign(spec, name)


def parse_campaign(spec: dict, name: str = "campaign") -> Campaign:
    """Validate a campaign dict (from TOML) and expand its grids; errors name the key."""
    settings = _settings(spec, name)
    max_Ls = settings.pop("max_Ls")
    grids = spec.get("grid")
    if not isinstance(grids, list) or not grids:
        raise ParameterError(f"{name}: grid", "one or more [[grid]] tables with alpha, b, L_tilde")
    wheres = [f"{name}: grid[{g}]" for g in range(len(grids))]
    tables = [_grid_table(grid, where) for grid, where in zip(grids, wheres)]
    extra_axes = tuple(a for a in CASE_AXES if any(a in t for t in tables))
    _check_form(settings["slider_form"], settings["slider_dof"], tables, wheres, name)
    _count_cases(tables, wheres, name)
    cases, skipped = _expand(
        tables, wheres, settings["kL_factor"], max_Ls, settings["points_per_wavelength"], extra_axes
    )
    draws = settings["draws"]
    if len(cases) * draws > MAX_TASKS:
        key = "max_draws" if settings["target"] else "draws"
        raise ParameterError(
            f"{name}: {key}",
            f"at most {MAX_TASKS // len(cases)} for "
            f"{len(cases)} cases (at most {MAX_TASKS} draws in all)",
            draws,
        )
    return Campaign(
        name=name, cases=tuple(cases), skipped=tuple(skipped), extra_axes=extra_axes, **settings
    )


def _check_form(
    form: str, slider_dof: str, tables: list[dict], wheres: list[str], name: str
) -> None:
    """A curved ``slider_form`` needs ``R_tilde`` in every grid and a fixed slider; a flat
    one, none."""
    for table, where in zip(tables, wheres):
        if form == "flat" and "R_tilde" in table:
            raise ParameterError(
                f"{where}.R_tilde",
                f"given only with a curved slider_form (one of {', '.join(CURVED_FORMS)})",
            )
        if form != "flat" and "R_tilde" not in table:
            raise ParameterError(
                f"{where}.R_tilde",
                f"given with slider_form = {form!r} (R_tilde = R Rq*/lambda0**2)",
            )
    if form != "flat" and slider_dof == "tilt":
        raise ParameterError(
            f"{name}: slider_dof",
            "fixed with a curved slider_form (a curved slider free to tilt is not implemented)",
            slider_dof,
        )


def _settings(spec: dict, name: str) -> dict:
    """The campaign's settings but its grids (and ``max_Ls``), each checked, in the order
    the errors name them: ``draws``, ``seed``, ``fft``, ``scan``, ``kL_factor``,
    ``slider_dof``, ``load_point``, ``points_per_wavelength``."""
    _no_unknown(spec, TOP_KEYS, name)
    constraints = spec.get("constraints", {})
    _no_unknown(constraints, CONSTRAINT_KEYS, f"{name}: constraints")
    draws = _integer(spec.get("draws", 15), f"{name}: draws", 1)
    seed = _integer(spec.get("seed", 0), f"{name}: seed", 0)
    max_Ls = _integer(constraints.get("max_Ls", 17000), f"{name}: constraints.max_Ls", 2)
    kL_factor = check_kL_factor(spec.get("kL_factor", 1.0), f"{name}: kL_factor")
    if draws > MAX_TASKS:
        raise ParameterError(f"{name}: draws", f"an integer in [1, {MAX_TASKS}]", draws)
    fft, scan = spec.get("fft", "scipy"), spec.get("scan", "pruned")
    if fft not in BACKENDS:
        raise ParameterError(f"{name}: fft", f"one of {BACKENDS}", fft)
    if scan not in METHODS:
        raise ParameterError(f"{name}: scan", f"one of {METHODS}", scan)
    slider_dof = spec.get("slider_dof", "fixed")
    if slider_dof not in SLIDER_DOFS:
        raise ParameterError(f"{name}: slider_dof", f"one of {SLIDER_DOFS}", slider_dof)
    if "load_point" in spec and slider_dof != "tilt":
        raise ParameterError(
            f"{name}: load_point", 'given only with slider_dof = "tilt"', spec["load_point"]
        )
    target = _target(spec, name)
    slider_form = spec.get("slider_form", "flat")
    if slider_form not in ("flat", *CURVED_FORMS):
        raise ParameterError(
            f"{name}: slider_form", f"one of flat, {', '.join(CURVED_FORMS)}", slider_form
        )
    return {
        "draws": target.max_draws if target else draws,
        "seed": seed,
        "fft": fft,
        "slider_form": slider_form,
        "scan": scan,
        "kL_factor": float(kL_factor),
        "slider_dof": slider_dof,
        "max_Ls": max_Ls,
        "load_point": _load_point(spec, slider_dof, name),
        "target": target,
        "points_per_wavelength": check_points_per_wavelength(
            spec.get("points_per_wavelength", POINTS_PER_SHORTEST_WAVELENGTH),
            f"{name}: points_per_wavelength",
        ),
    }


def _target(spec: dict, name: str) -> Target | None:
    """The campaign's ``target_se`` and ``max_draws`` (:func:`clrough.target.parse_target`),
    or None; ``draws`` beside ``target_se``, or ``max_draws`` without it, refused."""
    if "target_se" not in spec:
        if "max_draws" in spec:
            raise ParameterError(
                f"{name}: max_draws", "given only with target_se", spec["max_draws"]
            )
        return None
    if "draws" in spec:
        raise ParameterError(
            f"{name}: draws",
            "given only without target_se (which decides the draws: max_draws caps them)",
            spec["draws"],
        )
    return parse_target(
        spec["target_se"],
        spec.get("max_draws", DEFAULT_MAX_DRAWS),
        f"{name}: target_se",
        f"{name}: max_draws",
    )


def _load_point(spec: dict, slider_dof: str, name: str) -> tuple[float, float]:
    """The load point of a tilted campaign, checked (:func:`clrough.scan_names.check_load_point`);
    else the centre, unused."""
    if slider_dof != "tilt":
        return CENTRE
    return check_load_point(spec.get("load_point", CENTRE), f"{name}: load_point")


def _count_cases(tables: list[dict], wheres: list[str], name: str) -> None:
    """A ParameterError if the grids hold more than ``MAX_CASES`` cases, counted in closed
    form: no axis is expanded before the campaign's size is known."""
    counted = 0
    for table, where in zip(tables, wheres):
        counted += math.prod(
            _axis_length(table[axis], f"{where}.{axis}")
            for axis in (*AXES, *CASE_AXES)
            if axis in table
        )
        if counted > MAX_CASES:
            raise ParameterError(
                f"{name}: grid",
                f"grids of at most {MAX_CASES} cases in all "
                f"(up to {where.rsplit(': ', 1)[-1]}: {counted})",
            )


def _expand(
    tables: list[dict],
    wheres: list[str],
    kL_factor: float,
    max_Ls: int,
    points: int,
    extra_axes: tuple[str, ...] = (),
) -> tuple[list[tuple], list[tuple]]:
    """``(cases, skipped)`` of the grids, in order, each case once (``extra_axes``: a value
    each after alpha, b, L_tilde, None where a grid does not give it); a ParameterError
    naming a grid none of whose cases meets the constraints."""
    cases, skipped, accepted, seen = [], [], set(), set()  # sets: no quadratic search
    for table, where in zip(tables, wheres):
        axes = [_axis(table, axis, where) for axis in AXES] + [
            _axis(table, axis, where) if axis in table else [None] for axis in extra_axes
        ]
        kept = 0
        for case in (_canonical(c, extra_axes) for c in itertools.product(*axes)):
            if case not in seen:  # duplicates run once
                seen.add(case)
                extras = {k: v for k, v in zip(extra_axes, case[3:]) if v is not None}
                reason = _violation(case[:3], kL_factor, max_Ls, points, extras)
                if reason:
                    skipped.append((*case, reason))
                else:
                    cases.append(case)
                    accepted.add(case)
            kept += case in accepted
        if not kept:
            _refuse_grid(where, axes, skipped, max_Ls)
    return cases, skipped


def _canonical(case: tuple, extra_axes: tuple[str, ...]) -> tuple:
    """The case as it runs: -0.0 as 0.0, and a group of axes given at the values that make
    them no option (Gaussian heights: skewness 0, kurtosis 3; a slider like its track: its
    alpha and b the track's, rq 1; each given or left at that value) as not given, so the
    case is the one without them: its seeds and store key those of a campaign without
    these axes, its label the one ``summary.json`` gives it."""
    alpha, b, _ = case[:3]
    values = [v + 0.0 if isinstance(v, float) else v for v in case[3:]]
    named = dict(zip(extra_axes, values))
    for plain in (
        {"skewness": 0.0, "kurtosis": 3.0},
        {"slider_alpha": alpha, "slider_b": b, "slider_rq": 1.0},
    ):
        given = [n for n in plain if named.get(n) is not None]
        if given and all(named[n] == plain[n] for n in given):
            named.update(dict.fromkeys(given))
    return (*case[:3], *(named[n] for n in extra_axes))


def _refuse_grid(where: str, axes: list[list[float]], skipped: list[tuple], max_Ls: int) -> None:
    """The ParameterError of a grid with no admissible case, naming the latest reason one
    of its cases was skipped for."""
    listed = set(itertools.product(*axes))
    why = next((r for *case, r in reversed(skipped) if tuple(case) in listed), "")
    raise ParameterError(
        where,
        "a grid with at least one case meeting the constraints"
        f" (kL < kl, L/dx_max < max_Ls={max_Ls}); none does" + (f" (one: {why})" if why else ""),
    )


def _no_unknown(table: object, allowed: set[str], where: str) -> None:
    if not isinstance(table, dict):
        raise ParameterError(where, "a table")
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ParameterError(
            f"{where}.{unknown[0]}", f"one of the known keys {sorted(allowed)} (unknown key)"
        )


def _integer(value: object, where: str, minimum: int) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < minimum:
        raise ParameterError(where, f"an integer >= {minimum}", value)
    return value


CHECKS = {"alpha": check_alpha, "b": check_b, "L_tilde": check_L_tilde}  # the model's domain


def _grid_table(grid: object, where: str) -> dict:
    """A ``[[grid]]`` table with its axes under their names (``L`` read as ``L_tilde``)."""
    _no_unknown(grid, set(AXES) | set(AXIS_ALIASES) | set(CASE_AXES), where)
    table = dict(grid)
    for alias, axis in AXIS_ALIASES.items():
        if alias in table:
            if axis in table:
                raise ParameterError(f"{where}.{alias}", f"given without {axis} (the same axis)")
            table[axis] = table.pop(alias)
    for axis in AXES:
        if axis not in table:
            raise ParameterError(
                f"{where}.{axis}", "given (a number, a list, or {start, stop, num})"
            )
    return table


def _axis_length(value: object, key: str) -> int:
    """How many values an axis lists, from its form alone (``num`` of a range)."""
    if isinstance(value, list):
        return len(value)
    if isinstance(value, dict):
        _no_unknown(value, RANGE_KEYS, key)
        return _integer(value.get("num", 0), f"{key}.num", 1)
    return 1


def _axis(grid: dict, axis: str, where: str) -> list[float]:
    """The values of one axis, each in the model's domain: a number, a list of numbers, or
    {start, stop, num, spacing} (its size checked by :func:`_axis_length` first)."""
    key = f"{where}.{axis}"
    value = grid[axis]
    check = CHECKS[axis] if axis in CHECKS else CASE_AXES[axis].check
    if isinstance(value, list):
        if not value:
            raise ParameterError(key, "a non-empty list of numbers", value)
        return [check(v, f"{key}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, dict):
        num = _axis_length(value, key)
        start = check(value.get("start"), f"{key}.start")
        stop = check(value.get("stop"), f"{key}.stop")
        spacing = value.get("spacing", "linear")
        if start > stop:
            raise ParameterError(key, "a range with start <= stop (it is empty)", value)
        if spacing not in ("linear", "log"):
            raise ParameterError(f"{key}.spacing", "linear or log", spacing)
        points = (np.geomspace if spacing == "log" else np.linspace)(start, stop, num)
        # rounded to 10 decimals for tidy keys, but for a tiny value that would round to 0
        tidy = [float(np.round(v, 10)) for v in points]
        return [check(t if t > 0 else float(v), key) for t, v in zip(tidy, points)]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return [check(value, key)]
    raise ParameterError(key, "a number, a list of numbers, or {start, stop, num}", value)


def _violation(
    case: tuple[float, float, float],
    kL_factor: float,
    max_Ls: int,
    points_per_wavelength: int,
    extras: dict | None = None,
) -> str | None:
    """Why a case (``extras``: its extra axes by name) breaks the constraints, or None."""
    from ..model import Model, model_options

    alpha, b, L = case
    try:
        points = Model.from_dimensionless(
            alpha,
            b,
            L,
            kL_factor=kL_factor,
            points_per_wavelength=points_per_wavelength,
            **model_options(extras or {}),
        ).L_over_dx_max
    except ParameterError as exc:
        return str(exc)
    return None if points < max_Ls else f"L/dx_max={points:.0f} >= max_Ls={max_Ls}"
