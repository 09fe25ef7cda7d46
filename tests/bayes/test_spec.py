"""Model specs: the shipped ones load; bad ones fail naming the file and the key."""

from __future__ import annotations

import pytest

from bayesjump.bayes.spec import list_models, load_model_spec
from bayesjump.errors import ModelSpecError


def test_shipped_models_load_with_their_switches():
    assert {"webering", "perspective", "hierarchical"} <= set(list_models())
    w = load_model_spec("webering")
    # paper 000's assumptions
    assert (w.pitch, w.drift, w.size_channel, w.correlation) == (False, False, False, "white")
    h = load_model_spec("hierarchical")
    assert h.pitch and h.drift and h.size_channel and h.pool_distance and h.pool_drift
    assert h.pool_standing and h.pool_marker
    p = load_model_spec("perspective")
    assert not (p.pool_standing or p.pool_marker or w.pool_standing or w.pool_marker)
    assert h.prior("pitch_deg").scale == 3.0


def _write(tmp_path, text):
    p = tmp_path / "my.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    ("body", "key"),
    [
        ('name = "x"\nbogus = 1\n', "bogus"),
        ('name = "x"\n[effects]\npitchh = true\n', "effects.pitchh"),
        (
            'name = "x"\n[priors]\npitch_deg = { dist = "normal", loc = 0, scale = -1 }\n',
            "priors.pitch_deg.scale",
        ),
        (
            'name = "x"\n[priors]\nnoise_px = { dist = "normal", loc = -5, scale = 1 }\n',
            "priors.noise_px",
        ),
        (
            'name = "x"\n[priors]\npitch_deg = { dist = "lognormal", loc = 0, scale = 1 }\n',
            "priors.pitch_deg.dist",
        ),
        ('name = "x"\n[priors]\nnoise_px = { dist = "halfnormal" }\n', "priors.noise_px.scale"),
        ('name = "x"\n[noise]\ndf = 1.5\n', "noise.df"),
        ('name = "x"\n[noise]\noctaves = 0\n', "noise.octaves"),
        ('name = "x"\n[noise]\noctaves = 2.5\n', "noise.octaves"),
        ('name = "x"\n[noise]\ncorrelation = "ar1"\noctaves = 2\n', "noise.octaves"),
        ('name = "x"\n[priors]\nfoo = { dist = "normal", loc = 0, scale = 1 }\n', "priors.foo"),
    ],
)
def test_bad_spec_names_file_and_key(tmp_path, body, key):
    p = _write(tmp_path, body)
    with pytest.raises(ModelSpecError) as exc:
        load_model_spec(p)
    assert str(p) in str(exc.value)
    assert key in str(exc.value)


def test_unknown_model_name_lists_known_ones():
    with pytest.raises(ModelSpecError, match="hierarchical"):
        load_model_spec("no_such_model")


def test_copied_spec_with_edited_prior_loads(tmp_path):
    from bayesjump.bayes.spec import models_dir

    text = (models_dir() / "hierarchical.toml").read_text()
    text = text.replace("scale = 3.0 }", "scale = 1.0 }")
    p = _write(tmp_path, text)
    assert load_model_spec(p).prior("pitch_deg").scale == 1.0
