"""cfsrad.reference.direct against closed forms."""

import numpy as np
import pytest

import cfsrad

# A 2 x 2 window in the plane y = 0 whose right-hand normal is +y (into the room).
WINDOW = [[-1, 0, -1], [-1, 0, 1], [1, 0, 1], [1, 0, -1]]


def corner_view_factor(a, b, d):
    """View factor from a small surface facing a rectangle a x b at distance d, the normal
    through one of its corners (the textbook closed form)."""
    x, y = a / d, b / d
    return (x / np.hypot(1, x) * np.arctan(y / np.hypot(1, x)) + y / np.hypot(1, y) * np.arctan(x / np.hypot(1, y))) / (2 * np.pi)


@pytest.mark.parametrize("d", [0.5, 1.0, 3.0])
def test_a_lambertian_window_gives_pi_l_times_the_view_factor(d):
    n = np.cross(np.subtract(WINDOW[1], WINDOW[0]), np.subtract(WINDOW[2], WINDOW[1]))
    assert n[1] > 0
    e = cfsrad.reference.direct(WINDOW, [0, d, 0, 0, -1, 0], lambertian=2.0)
    assert e.shape == (1,)
    want = 2.0 * np.pi * 4 * corner_view_factor(1.0, 1.0, d)
    assert abs(e[0] - want) < 1e-9 * want


def test_a_matrix_window_is_l_out_of_its_matrix():
    """Under a uniform sky of radiance L each column receives L·Ω_proj(i); the light leaving
    along row o is Σ_i f(o, i) L Ω_proj(i): a constant f = 0.5/π leaves with 0.5 L."""
    k = cfsrad.Basis("tregenza")
    b = cfsrad.Bsdf.from_matrix(np.full((len(k), len(k)), 0.5 / np.pi), "tregenza")
    lout = b.matrix() @ (10.0 * b.basis_in.proj_solid_angle)
    np.testing.assert_allclose(lout, 5.0, rtol=1e-12)
    sensors = np.array([[0, 1.0, 0, 0, -1, 0], [0.3, 2.0, -0.2, 0, -1, 0]])
    e = cfsrad.reference.direct(WINDOW, sensors, bsdf=b, sky=10.0)
    want = cfsrad.reference.direct(WINDOW, sensors, lambertian=5.0)
    assert e.shape == (2,)
    np.testing.assert_allclose(e, want, rtol=1e-6)


def test_from_matrix_is_oriented_as_matrix(tmp_path):
    """A matrix given as (outgoing, incident) comes back as it went in, through a file too."""
    rng = np.random.default_rng(1)
    m = rng.random((1297, 145))
    b = cfsrad.Bsdf.from_matrix(m, "tregenza", "5deg")
    assert (b.matrix() == m).all()
    b.save(tmp_path / "m.xml")
    back = cfsrad.Bsdf.load(tmp_path / "m.xml")
    np.testing.assert_allclose(back.matrix(), m, rtol=6e-8)
    with pytest.raises(cfsrad.Error, match="shape"):
        cfsrad.Bsdf.from_matrix(m.T, "tregenza", "5deg")


def test_bad_arguments_raise_cfsrad_error():
    with pytest.raises(cfsrad.Error, match="exactly one"):
        cfsrad.reference.direct(WINDOW, [0, 1, 0, 0, -1, 0])
    with pytest.raises(cfsrad.Error, match="shape"):
        cfsrad.reference.direct(WINDOW, [[0, 1, 0]], lambertian=1.0)
    with pytest.raises(cfsrad.Error, match=r"\(sky\):\d+:"):
        cfsrad.reference.direct(WINDOW, [0, 1, 0, 0, -1, 0], glass=0.9, sky="void brightfunc skyfunc\n2 skybr skybright.cal\n0\nnot numbers\n")
