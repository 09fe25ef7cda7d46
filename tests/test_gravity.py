"""Gravity against the published values of the International Gravity Formula 1980."""

import pytest

from bayesjump.errors import InputError
from bayesjump.gravity import gravity, resolve_gravity


def test_equator_published_value():
    # GRS80 normal gravity at the equator (Moritz 2000): 9.780327 m/s^2.
    assert gravity(0.0) == pytest.approx(9.780327, abs=1e-9)


@pytest.mark.parametrize("lat", [90.0, -90.0])
def test_poles_published_value(lat):
    # GRS80 normal gravity at the poles (Moritz 2000): 9.832186 m/s^2.
    assert gravity(lat) == pytest.approx(9.832186, abs=1e-6)


def test_paper000_site():
    # Paper 000, section V-E: 52 N, 55 m above sea level -> "approximately 9.81".
    assert gravity(52.0, 55.0) == pytest.approx(9.81, abs=0.005)


def test_free_air_gradient():
    # 1000 m of altitude removes 3.086 mm/s^2.
    assert gravity(45.0, 0.0) - gravity(45.0, 1000.0) == pytest.approx(3.086e-3, rel=1e-9)


@pytest.mark.parametrize("lat", [91.0, -91.0, float("nan")])
def test_bad_latitude(lat):
    with pytest.raises(InputError, match="latitude"):
        gravity(lat)


def test_resolve_prefers_explicit_g_and_rejects_both():
    assert resolve_gravity(9.8) == 9.8
    assert resolve_gravity(None, 0.0, 0.0) == pytest.approx(9.780327)
    with pytest.raises(InputError):
        resolve_gravity(9.8, 10.0)
    with pytest.raises(InputError):
        resolve_gravity(98.1)
