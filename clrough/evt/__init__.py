"""Extreme-value predictions for the separation at single-point contact, d0.

All heights are in units of the equivalent rms roughness ``Rq* = sqrt(2)*Rq`` (the paper's
``d0_tilde = d0/(sqrt(2) Rq)``) and all in-plane lengths in units of the topographies'
central wavelength ``lambda0`` (``L_tilde = L/lambda0``).

One theory per module, the distributions over a shared base (``base.py``: ``scipy.stats``-style
methods, moments by quadrature):

``MaxGaussian(N, offset)`` (``maxgauss.py``)
    The paper's EVT (Eq. eq_pdf): the maximum of ``N`` independent standard Gaussians,
    ``G(y) = Phi(y)**N``, with ``N = (4/pi) L_tilde**2`` (Eq. EqN2, ``N_from_L``).
    ``offset = 0.5`` is the paper's empirical ``+Rq*/2``.
``gumbel_limit(N)`` (``gumbel.py``)
    The ``N -> oo`` Gumbel limit of the above.
``OrderStatistic(N, k)`` (``order.py``)
    The ``k``-th largest of the same ``N`` Gaussians (Poisson limit).
``tilt_prediction(N, offset)`` (``tilt.py``)
    New: the rest height of a slider free to tilt (``clrough.scan.tilt``), loaded at its
    centre: the maximum lowered by a universal multiple of the top spacing, from the
    Poisson limit of the highest points (``TILT_GAP``).
``preumont(N, delta)`` (``semiempirical.py``)
    Preumont's semi-empirical mean and standard deviation (Eqs. preumont1-4).
``EulerCharacteristic(L)`` (``euler.py``)
    New, parameter-free: the expected-Euler-characteristic heuristic for the maximum of the
    continuous 2-D difference field over the slider; its derivation is
    ``docs/euler_characteristic.md``.

``CurvedMaxGaussian(form)``, ``CurvedEulerCharacteristic(form)`` (``curved.py``)
    New: the two above for a curved slider (``SliderForm``, ``form.py``: a sphere or a
    cylinder of radius ``R_tilde``), the level raised by the sag away from the apex; exact
    for the flat form and for ``R_tilde -> 0``. Derivation: ``docs/curved.md``, Theory.

Non-Gaussian heights (``docs/nongaussian.md``, section Theory), each body's outward height
distribution a :class:`Marginal` (``heights.py``: ``Translated`` of a ``scipy.stats`` law,
``johnson`` of a Johnson fit's record, ``EmpiricalHeights`` of measured heights with a
generalised Pareto tail):

``MaxComposite(CompositeHeights(track, slider), N, offset)`` (``composite.py``)
    The non-Gaussian EVT: ``G(y) = F_c(y)**N``, ``F_c`` the composite's cdf, the
    convolution of the track's and the turned slider's outward heights.
``TranslatedEC(track, slider, L_tilde)`` (``translated.py``)
    The Euler-characteristic prediction of translated fields: the Gaussian kinematic formula
    for the composite, a function of two Gaussian fields.

``predictions`` and ``nongaussian_predictions`` (``theories.py``) gather every theory's mean,
standard deviation and skewness; ``scale_predictions`` and ``scale_systematic`` (``scales.py``)
do so for given surfaces' measured scales (the Euler characteristic from their 2-D gradient
covariance, ``EulerCharacteristic.rectangle``) and over the estimators of those scales,
``rescaled`` into another height unit; ``format_table`` (``table.py``) prints them, beside a
simulation's.

Accuracy
--------
Distribution functions are evaluated in log space (``log_ndtr``, ``ndtri_exp``) and are
accurate to a few ulp-relative for ``1 <= N <= 1e12`` and beyond. Moments come from adaptive
quadrature (``scipy.integrate.quad``, ``epsrel = 1e-12``) between the ``1e-30`` and
``1 - 1e-30`` quantiles, with breakpoints at the ``1e-6``, ``0.5`` and ``1 - 1e-6``
quantiles; the neglected tail mass is below ``1e-28`` and the results are accurate to about
``1e-10`` relative (skewness ``1e-9`` absolute).
"""

from .base import Distribution
from .curved import CurvedEulerCharacteristic, CurvedMaxGaussian, large_sphere_ec
from .composite import CompositeHeights, MaxComposite
from .euler import LAMBDA2_TILDE, EulerCharacteristic
from .form import FORMS, SliderForm
from .gumbel import GUMBEL_SKEWNESS, gumbel_limit, gumbel_normalisation
from .heights import EmpiricalHeights, Marginal, Translated, gaussian, johnson
from .maxgauss import MaxGaussian, N_from_L
from .order import OrderStatistic
from .scales import rescaled, scale_predictions, scale_systematic
from .semiempirical import preumont, preumont_kappas
from .table import format_table
from .theories import (
    L_TILDE_MAX,
    curved_predictions,
    ec_shift,
    nongaussian_predictions,
    predictions,
)
from .tilt import TILT_GAP, TILT_SKEW, TILT_STD, poisson_tilt_sample, tilt_prediction
from .translated import TranslatedEC

__all__ = [
    "FORMS",
    "GUMBEL_SKEWNESS",
    "LAMBDA2_TILDE",
    "L_TILDE_MAX",
    "TILT_GAP",
    "TILT_SKEW",
    "TILT_STD",
    "CompositeHeights",
    "CurvedEulerCharacteristic",
    "CurvedMaxGaussian",
    "Distribution",
    "EmpiricalHeights",
    "EulerCharacteristic",
    "Marginal",
    "MaxComposite",
    "MaxGaussian",
    "N_from_L",
    "OrderStatistic",
    "SliderForm",
    "Translated",
    "TranslatedEC",
    "curved_predictions",
    "ec_shift",
    "format_table",
    "gaussian",
    "gumbel_limit",
    "gumbel_normalisation",
    "johnson",
    "large_sphere_ec",
    "nongaussian_predictions",
    "poisson_tilt_sample",
    "predictions",
    "preumont",
    "preumont_kappas",
    "rescaled",
    "scale_predictions",
    "scale_systematic",
    "tilt_prediction",
]
