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
        lines.append(f"{'simulation':<22}" + "".join(_cell(f"{simulation[k]:.4f}") for k in keys))
    for name, row in predictions.items():
        line = f"{name:<22}" + "".join(_cell(f"{row[k]:.4f}") for k in keys)
        if simulation is not None:
            line += "".join(
                _cell(f"{100 * (row[k] - simulation[k]) / abs(simulation[k]):+.2f}") for k in keys
            )
        lines.append(line)
    return "\n".join(lines)


def _cell(text: str, width: int = 10) -> str:
    """``text`` right-aligned in ``width`` characters, or after a space if it is wider (a
    large number never runs into its neighbour)."""
    return text.rjust(width) if len(text) < width else " " + text
