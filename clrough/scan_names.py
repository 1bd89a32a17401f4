"""The scan's names, without OpenCL: its methods, the slider's degrees of freedom, the
tilted slider's load point and the slider's forms (:mod:`clrough.surface.form`).

:mod:`clrough.scan` re-exports them; they live outside that package, whose ``__init__``
imports pyopencl, so that reading a campaign file (:mod:`clrough.campaign`) loads no OpenCL.
"""

from .errors import ParameterError

METHODS = ("pruned", "brute")  # the keys of clrough.scan.STRATEGIES, the default first
SLIDER_DOFS = ("fixed", "tilt")  # the slider's degrees of freedom besides z
CENTRE = (0.5, 0.5)  # the default load point of a slider free to tilt
FORMS = ("flat", "sphere", "cylinder-x", "cylinder-y")  # the slider's forms; curved: R_tilde
FOOTPRINT_POLICIES = ("warn", "refuse")  # a curved slider whose edge could hold the contact


def check_load_point(load_point, name: str = "load_point") -> tuple[float, float]:
    """``(x, y)``: fractions of the slider's extent from its corner (i, j) = (0, 0); a
    ParameterError names the parameter ``name`` otherwise."""
    try:
        x, y = (float(v) for v in load_point)
    except (TypeError, ValueError):
        x = y = float("nan")
    if not (0 <= x <= 1 and 0 <= y <= 1):
        raise ParameterError(name, "two fractions of the slider side in [0, 1]", load_point)
    return x, y
