"""The theories' predictions as a plain-text table, beside a simulation's."""

from __future__ import annotations


def format_table(
    predictions: dict[str, dict[str, float]], simulation: dict[str, float] | None = None
) -> str:
    """Plain-text table of predictions, optionally with relative differences to a simulation.

    Parameters
    ----------
    predictions : dict
        As returned by ``predictions``.
    simulation : dict, optional
        ``{"mean", "std", "skew"}`` measured values; adds a row and, per theory, the relative
        differences ``(theory - simulation)/|simulation|`` in percent.

    Returns
    -------
    str
    """
    keys = ("mean", "std", "skew")
    head = f"{'theory':<22}" + "".join(f"{k:>10}" for k in keys)
    if simulation is not None:
        head += "".join(f"{'d' + k + ' %':>10}" for k in keys)
    lines = [head, "-" * len(head)]
    if simulation is not None:
        lines.append(f"{'simulation':<22}" + "".join(f"{simulation[k]:>10.4f}" for k in keys))
    for name, row in predictions.items():
        line = f"{name:<22}" + "".join(f"{row[k]:>10.4f}" for k in keys)
        if simulation is not None:
            line += "".join(
                f"{100 * (row[k] - simulation[k]) / abs(simulation[k]):>+10.2f}" for k in keys
            )
        lines.append(line)
    return "\n".join(lines)
