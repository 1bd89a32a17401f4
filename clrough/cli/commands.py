"""What each command does: a thin shell over the Python API (``args``: the parsed options)."""

from __future__ import annotations

import logging
import math

from ..errors import ParameterError

log = logging.getLogger(__name__)


def _devices(args):
    from ..device import all_devices, describe, find_device

    for index, device in enumerate(all_devices()):
        info = describe(device)
        print(
            f"{index}: {info['platform']}: {info['name']} [{info['type']}] "
            f"{info['compute_units']} compute units, "
            f"{info['global_mem_bytes'] / 2**30:.1f} GiB global, "
            f"{info['max_alloc_bytes'] / 2**30:.1f} GiB max buffer"
        )
    try:
        find_device()  # logs (-v) which device a command without --device gets, and why
    except ParameterError as exc:
        log.warning("%s", exc.message(args.flags | {"device": "--device"}))


def _model(args):
    from ..model import (
        POINTS_PER_SHORTEST_WAVELENGTH,
        Model,
        WhiteNoise,
        check_heights,
        check_points_per_wavelength,
    )

    psd_only = {
        "--alpha": args.alpha,
        "--b": args.b,
        "--L": args.L,
        "--kL-factor": args.kL_factor,
        "--points-per-wavelength": args.points_per_wavelength,
    }
    slider_stats = {
        "--slider-alpha": args.slider_alpha,
        "--slider-b": args.slider_b,
        "--slider-rq": args.slider_rq,
    }
    if args.model == "white":
        psd_only.update(slider_stats)
        if args.Ls is None:
            raise ParameterError("--Ls", "given with --model white (slider side in points)")
        given = [name for name, value in psd_only.items() if value is not None]
        if given:
            raise ParameterError(
                given[0],
                "given only with --model psd (white noise has no spectrum: its size is --Ls)",
            )
        return WhiteNoise(args.Ls, marginal=check_heights(*_heights(args)))
    if args.Ls is not None:
        raise ParameterError("--Ls", "given only with --model white (the PSD model's size is --L)")
    missing = [f"--{name}" for name in ("alpha", "b", "L") if getattr(args, name) is None]
    if missing:
        raise ParameterError(missing[0], "given with --model psd (with --alpha, --b, --L)")
    kL_factor = 1.0 if args.kL_factor is None else args.kL_factor
    points = check_points_per_wavelength(
        POINTS_PER_SHORTEST_WAVELENGTH
        if args.points_per_wavelength is None
        else args.points_per_wavelength
    )
    skewness, kurtosis = _heights(args)
    return Model.from_dimensionless(
        args.alpha,
        args.b,
        args.L,
        kL_factor=kL_factor,
        points_per_wavelength=points,
        slider_alpha=args.slider_alpha,
        slider_b=args.slider_b,
        slider_rq=args.slider_rq,
        skewness=skewness,
        kurtosis=kurtosis,
    )


def _heights(args) -> tuple[float, float]:
    """``--skewness`` and ``--kurtosis`` (default the Gaussian's, 0 and 3)."""
    return (
        0.0 if args.skewness is None else args.skewness,
        3.0 if args.kurtosis is None else args.kurtosis,
    )


def _slider_form(args):
    """The :class:`clrough.surface.form.SliderForm` of ``--slider-form``, ``--slider-radius``
    and ``--slider-form-file``."""
    from ..surface.form import SliderForm

    path = args.slider_form_file
    if path is not None:
        if args.slider_form != "flat" or args.slider_radius is not None:
            raise ParameterError(
                "--slider-form-file",
                "given without --slider-form and --slider-radius (the file is the form)",
                path,
            )
        return SliderForm.from_file(path)
    return SliderForm(args.slider_form, args.slider_radius)


def _check_load_point(args) -> None:
    """``--load-point`` only with ``--slider-dof tilt``, refused before any work (given at
    the centre too: the fixed slider has no load point)."""
    if args.load_point is not None and args.slider_dof != "tilt":
        raise ParameterError(
            "--load-point",
            "given only with --slider-dof tilt",
            ",".join(f"{v:g}" for v in args.load_point),
        )


def _inputs(args) -> dict:
    """{flag: path} of the files a run reads (``--track``, ``--slider``, ``--slider-form-file``)."""
    names = {"track": "--track", "slider": "--slider", "slider_form_file": "--slider-form-file"}
    return {
        flag: getattr(args, dest)
        for dest, flag in names.items()
        if getattr(args, dest, None) is not None
    }


def _simulate(args):
    from ..io import check_apart, output_lock
    from ..scan_names import CENTRE
    from ..simulate import Simulation, check_run_folder

    if args.out is None and not args.dry_run:
        raise ParameterError("--out", "given (the output folder), unless --dry-run")
    _check_load_point(args)
    if args.out is not None:  # a path that cannot take the run: refused before any work
        check_apart(args.out, _inputs(args))
        check_run_folder(args.out, None)
    target = _target(args)
    form = _slider_form(args)
    sim = Simulation(
        _model(args),
        draws=15 if args.draws is None else args.draws,
        device=args.device,
        fft=args.fft,
        scan=args.scan,
        max_memory=args.max_memory,
        keep_surfaces=args.save_surfaces,
        slider_dof=args.slider_dof,
        load_point=args.load_point or CENTRE,
        target=target,
        slider_form=form,
        footprint=args.footprint,
    )
    if args.dry_run:
        print(sim.plan.describe(sim.model.grid))
        print(
            f"device {sim.device.info['name']}, fft {sim.generator.fft_name}, "
            f"scan {sim.scanner.method}; nothing computed or written"
        )
        return
    with output_lock(args.out):  # one writer of args.out from the check to the rename
        # before any work (a target run's draws, in its params, are known only after it)
        check_run_folder(
            args.out,
            None if target else sim.params(args.seed),
            args.overwrite,
            needed_bytes=sim.output_bytes,
        )
        run = sim.run(seed=args.seed, progress=not args.quiet)
        run.write(args.out, overwrite=args.overwrite)
    if not args.quiet:
        case, s = run.case, run.summary
        print(
            f"{args.out}: {case.draws} draws, N = {case.N:.6g}, {_moments(case.value)} "
            f"(d0 / Rq*); device {s['device']['name']}, fft {s['fft_backend']}, scan "
            f"{s['scan_method']}, {s['timings']['total_s']:.2f} s"
        )
        if target is not None:
            t = s["target"]
            print(
                f"target: standard error of the mean {t['standard_error']:.4g} (target "
                f"{t['threshold']:.4g}, Rq*): {t['reason']}"
            )
        if case.tilt is not None:
            t = s["tilt"]
            print(
                f"tilted slider: {_moments(lambda k: t[k]['value'])} (d_tilt / Rq*); "
                "resting on 1, 2, 3 points: "
                + ", ".join(f"{100 * f:.1f} %" for f in t["support_fractions"].values())
            )


def _target(args):
    """The :class:`clrough.target.Target` of ``--target-se`` and ``--max-draws`` (None
    without a target); a ParameterError for bad values or ``--draws`` beside them."""
    from ..target import DEFAULT_MAX_DRAWS, parse_target

    if args.target_se is None:
        if args.max_draws is not None:
            raise ParameterError("--max-draws", "given only with --target-se", args.max_draws)
        return None
    if args.draws is not None:
        raise ParameterError(
            "--draws",
            "given only without --target-se (which decides the draws: --max-draws caps them)",
            args.draws,
        )
    cap = DEFAULT_MAX_DRAWS if args.max_draws is None else args.max_draws
    return parse_target(args.target_se, cap)


def _moments(value) -> str:
    """``mean M std S skew K`` of a ``value(moment)`` getter."""
    return " ".join(f"{k} {value(k):.4f}" for k in ("mean", "std", "skew"))


def _scan_measured(args):
    from ..io import check_apart, output_lock
    from ..measured import scan_measured
    from ..scan_names import CENTRE
    from ..simulate import check_run_folder
    from ..topography import parse_region

    _check_load_point(args)
    form = _slider_form(args)
    check_apart(args.out, _inputs(args))  # a run over its own track or slider: refused
    check_run_folder(args.out, None)  # a path that cannot take the run: before the lock
    with output_lock(args.out):
        run = scan_measured(
            args.track,
            args.slider,
            out=args.out,
            overwrite=args.overwrite,
            device=args.device,
            method=args.scan,
            slider_dof=args.slider_dof,
            load_point=args.load_point or CENTRE,
            window=args.window,
            rq_star=args.rq_star,
            keep_surfaces=args.save_surfaces,
            dx=args.dx,
            unit=args.unit,
            direction=args.direction,
            slider_face=args.slider_face,
            level_method=args.level,
            track_region=parse_region(args.track_region, "track_region"),
            slider_region=parse_region(args.slider_region, "slider_region"),
            resample_method=args.resample,
            step=args.step,
            slider_form=form,
            footprint=args.footprint,
            high_pass_track=args.high_pass_track,
        )
    if not args.quiet:
        case, m = run.case, run.summary["measured"]
        print(
            f"{args.out}: {case.d0.shape[1]} positions, N = {case.N:.6g}, "
            f"delta_z {case.delta_z:.4f}, Rq* {m['Rq_star']:.4g} {m['unit']}, lambda0 "
            f"{m['lambda0']:.4g} {m['unit']}; {_moments(case.value)} (d0 / Rq*)"
        )


def _evt(args):
    from ..evt import format_table, predictions
    from ..model import Model, check_heights

    marginal = check_heights(*_heights(args))  # before any computing

    delta = args.delta
    if (args.alpha is None) != (args.b is None):
        raise ParameterError(
            "--alpha" if args.alpha is None else "--b",
            "given together with --b / --alpha (to compute delta_z)",
        )
    if args.alpha is not None:
        if args.L is None:
            raise ParameterError(
                "--L", "given with --alpha and --b (delta_z depends on L_tilde through kL = 1/L)"
            )
        if delta is not None:
            raise ParameterError(
                "--delta", "given only without --alpha and --b (they set delta = delta_z)", delta
            )
        delta = Model.from_dimensionless(args.alpha, args.b, args.L).psd.delta_z
    out = predictions(
        N=args.N, delta=delta, L_tilde=args.L, form=args.slider_form, R_tilde=args.slider_radius
    )
    if marginal is not None:
        out.update(_nongaussian(marginal, args.N, args.L))
    print(format_table(out))


def _nongaussian(marginal, N, L_tilde):
    """The non-Gaussian theories of two bodies of Johnson's ``marginal`` (each of rms
    Rq*/sqrt(2), as ``simulate`` makes them) for ``N`` points (default ``(4/pi) L**2``)."""
    from ..evt import N_from_L, johnson, nongaussian_predictions

    body = johnson(marginal.record(), 1 / math.sqrt(2.0))
    N = float(N_from_L(L_tilde)) if N is None else N
    return nongaussian_predictions(body, body, N=N, L_tilde=L_tilde)


def _analyze(args):
    from ..analysis.estimators import check_cut
    from ..results import analyze_run, comparison_table, scale_errors_text

    check_cut(args.psd_cut)  # before any reading
    result = analyze_run(
        args.dir, args.case, psd_cut=args.psd_cut, nperseg=args.nperseg, window=args.psd_window
    )
    spectral = result["spectral"]
    print(comparison_table(result))
    if "scale_systematic" in result:  # given surfaces: the estimators of their scales
        print(scale_errors_text(result))
    print(
        "spectral: "
        + ", ".join(f"{k} {v['value']:.4g} +- {v['spread']:.2g}" for k, v in spectral.items())
    )
    ranges = result["spectral_sensitivity"]["range"]
    print(
        "their range over the estimator's choices: "
        + ", ".join(f"{k} {r['min']:.4g}..{r['max']:.4g}" for k, r in ranges.items())
    )
    if result["laws"]:
        print("paper's laws: " + ", ".join(f"{k} {v:.4g}" for k, v in result["laws"].items()))
    if "grid_bias" in result:
        bias = result["grid_bias"]
        print(
            f"grid bias of the mean (dx^2 law, dU = {bias['dU']:.4g}): "
            f"{bias['mean_bias']:.3g} ({100 * bias['relative']:.2g} %)"
        )
    print(f"wrote {result['written_to']}")


def _sweep(args):
    from ..campaign import load_campaign, sweep
    from ..store import CLAIM_LEASE_S

    campaign = load_campaign(args.campaign)
    for *case, reason in campaign.skipped:
        fields = campaign.case_fields(tuple(case))
        log.warning("skipped %s: %s", " ".join(f"{k}={v:g}" for k, v in fields.items()), reason)
    report = sweep(
        campaign,
        args.out,
        scheduler=args.scheduler,
        workers=args.workers,
        device=args.device,
        progress=not args.quiet,
    )
    print(
        f"{args.out}: {report.total} draws of {len(campaign.cases)} cases: "
        f"{report.skipped_done} already stored, {report.computed} computed "
        f"({len(report.recomputed)} recomputed), {report.claimed} left to another sweep, "
        f"{len(report.failures)} failed; {report.seconds:.1f} s"
    )
    if report.claimed:
        log.warning(
            "%d draws left to another sweep computing them: run `clrough collect %s` "
            "when it ends (a killed sweep's claims lapse %d s after it stopped: "
            "sweep again then)",
            report.claimed,
            args.out,
            CLAIM_LEASE_S,
        )
    causes = {}  # one line per cause, not per draw
    for task, cause in report.failures:
        causes.setdefault(cause, []).append(task)
    for cause, tasks in causes.items():
        log.error("failed: %d draw(s), the first %s: %s", len(tasks), tasks[0], cause)
    return 1 if report.failures else 0


def _export(args):
    from ..export import export

    print(f"wrote {export(args.dir, args.out, args.case, overwrite=args.overwrite)}")


def _collect(args):
    from ..results import collect

    print(f"wrote {collect(args.dir)}")


def _figures(args):
    from ..device import Device
    from ..figures import make_figures
    from ..figures.save import check_formats
    from ..io import WriteError, check_apart, check_replaceable, new_folder, output_lock
    from ..report import write_report
    from ..results import load_cases, store_case

    formats = check_formats([f.strip() for f in args.format.split(",") if f.strip()])
    check_apart(args.out, {"DIR": args.dir})  # figures over their own input: refused
    out = check_replaceable(args.out)  # all refusals before the first figure is drawn
    # Fig. 3's topographies: a device asked for is probed now; none asked, none is needed
    device = None if args.device is None else Device(args.device)
    cases = [store_case(args.dir, args.case)] if args.case else load_cases(args.dir)
    with output_lock(out):  # the whole set or none: drawn aside, swapped in at the end
        check_replaceable(out)
        try:
            with new_folder(out) as tmp:
                results = make_figures(
                    cases, tmp, formats=formats, device=device, progress=not args.quiet
                )
                write_report(cases, results, tmp)
        except OSError as exc:
            raise WriteError(out, exc) from exc
    for name, result in results.items():
        if isinstance(result, dict):
            log.warning("%s: not drawn: %s", name, result["missing"])
    print(f"wrote {out / 'report.html'}")
