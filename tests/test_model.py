import numpy as np
import pytest
from scipy.integrate import quad

from clrough.errors import ParameterError
from clrough.model import PSD, Model


def quad_moment(psd, i):
    """M_i = 2 pi int k^(i+1) S(k) dk by adaptive quadrature, piece by piece."""

    def f(k):
        return 2 * np.pi * k ** (i + 1) * float(psd(k))

    pieces = [(psd.kL, psd.kl), (psd.kl, psd.ks)]
    return sum(quad(f, a, b, epsabs=0, epsrel=1e-13, limit=200)[0] for a, b in pieces if b > a)


@pytest.mark.parametrize("alpha", [3.0, 3.2, 3.5, 4.0])
@pytest.mark.parametrize("b", [0.05, 0.46, 1.0])
@pytest.mark.parametrize("kL", [0.0, 0.01])
@pytest.mark.parametrize("i", [0, 1, 2])
def test_closed_form_moments_equal_quadrature(alpha, b, kL, i):
    psd = PSD(S0=2.5, kL=kL, kl=b * 1.7, ks=1.7, alpha=alpha)
    assert psd.moment(i) == pytest.approx(quad_moment(psd, i), rel=1e-10)


@pytest.mark.parametrize("alpha", [3.0, 4.0])
def test_log_cases_are_continuous(alpha):
    """The alpha = 3 (M1) and alpha = 4 (M2) log cases join the general formula."""
    i = int(alpha) - 2
    at = PSD(1.0, 0.01, 0.3, 1.0, alpha).moment(i)
    near = [PSD(1.0, 0.01, 0.3, 1.0, alpha + e).moment(i) for e in (-1e-7, 1e-7)]
    assert near == pytest.approx([at, at], rel=1e-6)


@pytest.mark.parametrize(
    "alpha, b, L_tilde", [(3.2, 0.46, 44), (4.0, 0.46, 1389), (3.0, 0.05, 760), (3.6, 1.0, 100)]
)
def test_dimensionless_units(alpha, b, L_tilde):
    m = Model.from_dimensionless(alpha, b, L_tilde)
    assert m.psd.Rq == pytest.approx(1, rel=1e-12)
    assert m.psd.lambda0 == pytest.approx(1, rel=1e-12)
    assert m.psd.kL == pytest.approx(1 / L_tilde)
    assert m.psd.b == pytest.approx(b)
    assert m.L_tilde == pytest.approx(L_tilde)
    assert m.grid.track_shape == (m.grid.Ls, 5 * m.grid.Ls)
    assert m.grid.positions == 4 * m.grid.Ls + 1


# The worked example of docs/conventions.md, "The grid" (alpha = 4, b = 0.46, L_tilde = 1389),
# and delta_z of the paper's Fig. 6 case.
def test_conventions_checkpoints():
    m = Model.from_dimensionless(4.0, 0.46, 1389)
    assert m.psd.lambda0 * m.psd.ks == pytest.approx(1.0145, abs=1e-4)
    assert round(m.L_over_dx_max) == 16909  # the paper's count at dx = 1/(12 ks)
    assert m.grid.Ls == 17280 and m.grid.L == pytest.approx(1389, rel=1e-14)  # 2**7 3**3 5
    assert Model.from_dimensionless(3.2, 0.46, 44).psd.delta_z == pytest.approx(0.41, abs=0.005)
    assert Model.from_dimensionless(3.2, 0.46, 44).N == pytest.approx(4 / np.pi * 44**2)


def test_physical_and_dimensionless_agree():
    d = Model.from_dimensionless(3.5, 0.2, 80)
    scale = 3.0  # every length and height x3: k / 3 and S0 (height^2 length^2) x 3^4
    p = Model.from_physical(
        S0=d.psd.S0 * scale**4, kl=d.psd.kl / scale, ks=d.psd.ks / scale, alpha=3.5, L=80 * scale
    )
    assert p.psd.lambda0 == pytest.approx(scale, rel=1e-12)
    assert p.psd.Rq == pytest.approx(scale, rel=1e-12)
    assert p.L_tilde == pytest.approx(80, rel=1e-12)
    assert p.grid.Ls == d.grid.Ls
    assert p.psd.delta_z == pytest.approx(d.psd.delta_z, rel=1e-12)
    assert p.psd.H == pytest.approx(0.75)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(alpha=2.0, b=0.5, L_tilde=50), "alpha"),
        (dict(alpha=3.0, b=0.0, L_tilde=50), "b"),
        (dict(alpha=3.0, b=1.5, L_tilde=50), "b"),
        (dict(alpha=3.0, b=0.46, L_tilde=2.0), "L_tilde"),
    ],
)
def test_bad_parameters_are_named(kwargs, name):
    with pytest.raises(ParameterError) as err:
        Model.from_dimensionless(**kwargs)
    assert err.value.name == name
    assert str(err.value).startswith(f"invalid {name}=")


def test_smallest_L_tilde_in_message_is_the_threshold():
    with pytest.raises(ParameterError) as err:
        Model.from_dimensionless(3.0, 0.46, 2.0)
    threshold = float(err.value.allowed.split()[1])
    Model.from_dimensionless(3.0, 0.46, threshold * 1.01)
    with pytest.raises(ParameterError):
        Model.from_dimensionless(3.0, 0.46, threshold * 0.99)
