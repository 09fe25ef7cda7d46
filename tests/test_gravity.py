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


# Hand-worked values of IGF 1980 (truncated series) minus the free-air gradient:
#   45°: sin²45 = 1/2, sin²90 = 1: 9.780327 (1 + 0.0026512 - 0.0000058)
#        = 9.780327 x 1.0026454 = 9.806199877 m/s² at sea level, 9.803113877 at 1000 m.
#   30°: sin²30 = 1/4, sin²60 = 3/4: 9.780327 (1 + 0.0013256 - 0.00000435)
#        = 9.780327 x 1.00132125 = 9.793249 m/s² at sea level; 55 m: - 0.00016973.
G_45_0 = 9.806199877
G_45_1000 = 9.806199877 - 3.086e-3
G_30_55 = 9.780327 * 1.00132125 - 55 * 3.086e-6


def _igf_by_hand(lat_deg, alt_m):
    """The same formula written out again here, to check the default site."""
    import math

    s = math.sin(lat_deg * math.pi / 180.0)
    c = math.cos(lat_deg * math.pi / 180.0)
    return 9.780327 * (1 + 0.0053024 * s * s - 0.0000058 * (2 * s * c) ** 2) - 3.086e-6 * alt_m


def test_hand_worked_values():
    assert gravity(45.0, 0.0) == pytest.approx(G_45_0, abs=1e-9)
    assert gravity(45.0, 1000.0) == pytest.approx(G_45_1000, abs=1e-9)
    assert gravity(30.0, 55.0) == pytest.approx(G_30_55, abs=1e-9)


@pytest.mark.parametrize(
    ("g", "lat", "alt", "expected"),
    [
        (None, None, None, _igf_by_hand(52.0, 55.0)),  # paper 000's site: 52° N *and* 55 m
        (None, 45.0, 0.0, G_45_0),
        (None, 45.0, 1000.0, G_45_1000),
        (None, 45.0, None, G_45_0 - 55 * 3.086e-6),  # a missing altitude: the site's 55 m
        (None, None, 1000.0, _igf_by_hand(52.0, 1000.0)),  # altitude alone is not ignored
        (9.8, None, None, 9.8),
    ],
)
def test_one_rule(g, lat, alt, expected):
    assert resolve_gravity(g, lat, alt) == pytest.approx(expected, abs=1e-9)


def test_default_site_is_not_sea_level():
    # 55 m of altitude is 0.17 mm/s² less than sea level: small, but the documented site
    assert resolve_gravity() == pytest.approx(_igf_by_hand(52.0, 0.0) - 55 * 3.086e-6, abs=1e-9)
    assert resolve_gravity() < gravity(52.0, 0.0)


def test_header_g_is_used_only_without_options():
    assert resolve_gravity(header_g="9.79") == 9.79
    assert resolve_gravity(None, 45.0, 0.0, header_g="9.79") == pytest.approx(G_45_0)
    assert resolve_gravity(header_g="oops") == pytest.approx(_igf_by_hand(52.0, 55.0))
    with pytest.raises(InputError, match="not both"):
        resolve_gravity(9.8, None, 100.0)


CASES = [
    ([], _igf_by_hand(52.0, 55.0)),
    (["--altitude", "1000"], _igf_by_hand(52.0, 1000.0)),
    (["--latitude", "45", "--altitude", "1000"], G_45_1000),
    (["--latitude", "30"], G_30_55),
    (["--g", "9.8"], 9.8),
]


@pytest.mark.parametrize(("opts", "expected"), CASES)
def test_analyze_and_fit_resolve_g_alike(tmp_path, capsys, opts, expected):
    """Every command turns the same options into the same g (hand-worked values)."""
    import re

    from bayesjump.cli._main import build_parser, main
    from bayesjump.cli.fit import load_items
    from bayesjump.trajectory import write_trajectory

    from helpers import as_trajectory, hand_trial

    path = write_trajectory(as_trajectory(hand_trial((0.3,))), tmp_path / "t.csv")
    assert main(["analyze", str(path), *opts]) == 0
    g_analyze = float(re.search(r"g = ([0-9.]+) m/s", capsys.readouterr().out).group(1))
    assert g_analyze == pytest.approx(expected, abs=6e-6)  # printed with 5 decimals
    args = build_parser().parse_args(["fit", str(path), "-o", str(tmp_path / "f"), *opts])
    ((_, _, _, g_fit, *_),) = load_items(args)
    assert g_fit == pytest.approx(expected, abs=1e-9)


def test_manifest_site_wins_for_its_trial(tmp_path):
    from bayesjump.cli._main import build_parser
    from bayesjump.cli.fit import load_items
    from bayesjump.trajectory import write_trajectory

    from helpers import as_trajectory, hand_trial

    for name in ("a", "b", "c"):
        write_trajectory(as_trajectory(hand_trial((0.3,))), tmp_path / f"{name}.csv")
    (tmp_path / "m.csv").write_text(
        "subject,trial,path,latitude,altitude\n1,1,a.csv,45,1000\n1,2,b.csv,,\n1,3,c.csv,,1000\n"
    )
    args = build_parser().parse_args(
        ["fit", str(tmp_path / "m.csv"), "-o", str(tmp_path / "f"), "--latitude", "30"]
    )
    gs = [item[3] for item in load_items(args)]
    assert gs == pytest.approx([G_45_1000, G_30_55, _igf_by_hand(52.0, 1000.0)], abs=1e-9)
