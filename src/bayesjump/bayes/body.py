"""The model's body block: the tracked point's departure from the centre of mass.

With ``[body] point`` on (:class:`bayesjump.bayes.spec.ModelSpec`), every jump's
tracked point flies with the apparent gravity :math:`g (1 - \\varepsilon_j)`
(:mod:`bayesjump.body`): its departure from the CoM's parabola is
:math:`\\delta(\\tau) = \\varepsilon_j g \\tau^2 / 2` about the apex (metres; the model
turns it into rows through the jump's scale and camera like the rest of the height), with

.. math::
    \\varepsilon_j = \\mu + s_p z_{p(j)} + s_j z_j, \\qquad z \\sim N(0, 1)

from the point's learned prior (:func:`bayesjump.body.load_body_prior`): :math:`z_p`
per subject (people differ), :math:`z_j` per jump. The rows cannot tell
:math:`\\varepsilon` from the scale (both set the parabola's curvature in pixels), so
its prior passes straight into the heights' intervals: that is the point of the term.
The wave part of the departure is left to the smooth tracking-noise term.

The point's apex is not the parabola's vertex: the wave puts the point's highest position
:math:`a_j = \\mu_a + s_{a,p} z_{a,p(j)} + s_{a,j} z_{a,j}` above it (learned over the
same window, :func:`body_apex`), and the rows cannot tell that wave from tracking noise,
so the reported height (``height_m``) is the vertex's plus :math:`a_j`, with the prior's
spread (people differ by about 8 mm for the sacrum).

The centre of mass's rise from take-off to the apex, what force plates and flight-time
apps report, follows from the draws (:func:`bayesjump.bayes.study.takeoff_heights`), with
the point's take-off height from its prior (:func:`body_takeoff`): the video does not see
the take-off, and paper 000's window starts in contact, below it.
"""

from __future__ import annotations

import functools

import jax.numpy as jnp
import numpyro
import numpyro.distributions as dist

from bayesjump.bayes import sites as site
from bayesjump.bayes._pad import jump_sample
from bayesjump.bayes.data import StudyData
from bayesjump.bayes.spec import ModelSpec
from bayesjump.body import BodyPrior, load_body_prior

__all__ = [
    "body_apex",
    "body_curvature",
    "body_takeoff",
    "has_apex_term",
    "takeoff_log_params",
]


@functools.cache
def _prior(point: str) -> BodyPrior:
    """The body prior of ``point`` (a spec's ``body``), read from its file once per
    process: the model asks for it at every trace and in its starting values. Its files
    are the shipped priors or paths checked when the spec was read, not rewritten in a
    run; :class:`BodyPrior` is frozen, so sharing one is safe."""
    return load_body_prior(point)


def has_apex_term(spec: ModelSpec) -> bool:
    """Whether the spec's body prior gives the point's apex a spread (an ``[apex]`` table)."""
    if spec.body == "none":
        return False
    p = _prior(spec.body)
    return p.apex_subject_sd_m > 0.0 or p.apex_jump_sd_m > 0.0


def body_curvature(data: StudyData, spec: ModelSpec):
    """Sample the body block; returns :math:`\\varepsilon_j` per jump (zeros when off)."""
    J, S = data.n_jumps, data.n_subjects
    if spec.body == "none":
        return jnp.zeros(J)
    p = _prior(spec.body)
    subj = jnp.asarray(data.trial_subject)[jnp.asarray(data.jump_trial)]
    zp = numpyro.sample(site.BODY_PERSON_Z, dist.Normal(0.0, 1.0).expand((S,)).to_event(1))
    zj = jump_sample(site.BODY_JUMP_Z, data, dist.Normal(0.0, 1.0).expand((J,)))
    eps = p.curvature_mean + p.curvature_subject_sd * zp[subj] + p.curvature_jump_sd * zj
    return numpyro.deterministic(site.BODY_CURVATURE, eps)


def body_apex(data: StudyData, spec: ModelSpec, h):
    """The tracked point's rise to its apex: the parabola's ``h`` plus :math:`a_j`
    (``h`` itself without an apex term). Nothing in the likelihood sees :math:`a_j`: its
    prior passes into the height's interval."""
    if not has_apex_term(spec):
        return h
    p = _prior(spec.body)
    J, S = data.n_jumps, data.n_subjects
    subj = jnp.asarray(data.trial_subject)[jnp.asarray(data.jump_trial)]
    zp = numpyro.sample(site.BODY_APEX_PERSON_Z, dist.Normal(0.0, 1.0).expand((S,)).to_event(1))
    zj = numpyro.sample(site.BODY_APEX_JUMP_Z, dist.Normal(0.0, 1.0).expand((J,)).to_event(1))
    a = p.apex_mean_m + p.apex_subject_sd_m * zp[subj] + p.apex_jump_sd_m * zj
    return h + numpyro.deterministic(site.BODY_APEX_M, a)


def takeoff_log_params(point) -> tuple[float, float]:
    """(loc, scale) of the lognormal with the body prior's take-off mean and SD."""
    return _prior(str(point)).takeoff_lognormal()


def body_takeoff(data: StudyData, spec: ModelSpec):
    """Sample the point's take-off height per trial from the body prior (nothing when off).
    Nothing in the likelihood sees it: its prior is its posterior."""
    if spec.body == "none":
        return None
    loc, scale = takeoff_log_params(spec.body)
    d = dist.LogNormal(loc, scale).expand((data.n_trials,)).to_event(1)
    return numpyro.sample(site.BODY_TAKEOFF_M, d)
