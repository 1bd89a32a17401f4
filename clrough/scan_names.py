"""The scan's names, without OpenCL: its methods and the slider's degrees of freedom.

:mod:`clrough.scan` re-exports them; they live outside that package, whose ``__init__``
imports pyopencl, so that reading a campaign file (:mod:`clrough.campaign`) loads no OpenCL.
"""

METHODS = ("pruned", "brute")  # the keys of clrough.scan.STRATEGIES, the default first
SLIDER_DOFS = ("fixed", "tilt")  # the slider's degrees of freedom besides z
CENTRE = (0.5, 0.5)  # the default load point of a slider free to tilt (clrough.scan.tilt's)
