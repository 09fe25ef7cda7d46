"""The model's handling of padded jumps (:func:`bayesjump.bayes.data.pad_study`).

A padded jump has no frames. Every term of the model that involves a jump's own
coordinates is masked out for it (its prior, the sums that couple the jumps of a trial
or subject), and each of its coordinates gets a standard normal of its own instead
(:func:`pad_factor`): the density of the real jumps' terms is then exactly the unpadded
study's, and the padded coordinates, coupled to nothing, sit at 0 at the mode.
Without padding (``jump_real`` None) every helper is the plain operation.

Layering: numpyro; ``bayesjump.bayes.data`` only.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpyro

from bayesjump.bayes.data import StudyData

__all__ = ["PAD_SUFFIX", "jump_sample", "pad_factor", "real_sum", "trial_total"]

PAD_SUFFIX = "_pad"
"""A padded site's factor is the site's name and this (:func:`pad_factor`)."""


def _real(data: StudyData):
    return None if data.jump_real is None else jnp.asarray(data.jump_real)


def pad_factor(name: str, data: StudyData, z) -> None:
    """A standard normal (up to a constant, 0 at 0) for the padded jumps' entries of the
    per-jump site ``name`` with value ``z``."""
    real = _real(data)
    if real is not None:
        numpyro.factor(name + PAD_SUFFIX, -0.5 * jnp.sum(jnp.where(real, 0.0, z * z)))


def jump_sample(name: str, data: StudyData, d):
    """Sample a per-jump site of the distribution ``d`` (batch shape ``(jump,)``), its
    density masked to the real jumps, the padded ones a standard normal."""
    real = _real(data)
    z = numpyro.sample(name, (d if real is None else d.mask(real)).to_event(1))
    pad_factor(name, data, z)
    return z


def real_sum(data: StudyData, x):
    """Sum of a per-jump quantity over the real jumps."""
    real = _real(data)
    return jnp.sum(x if real is None else jnp.where(real, x, 0.0))


def trial_total(data: StudyData, x):
    """Per trial, the sum of a per-jump quantity over its real jumps, ``(trial,)``."""
    real = _real(data)
    x = x if real is None else jnp.where(real, x, 0.0)
    return jnp.zeros(data.n_trials).at[jnp.asarray(data.jump_trial)].add(x)
