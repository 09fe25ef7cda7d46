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

The centre of mass's rise from take-off to the apex, what force plates and flight-time
apps report, follows from the draws (:func:`bayesjump.bayes.study.takeoff_heights`).
"""

from __future__ import annotations

import jax.numpy as jnp
import numpyro
import numpyro.distributions as dist

from bayesjump.bayes._pad import jump_sample
from bayesjump.bayes.data import StudyData
from bayesjump.bayes.spec import ModelSpec
from bayesjump.body import load_body_prior

__all__ = [
    "SITE_BODY_CURVATURE",
    "SITE_BODY_JUMP_Z",
    "SITE_BODY_PERSON_Z",
    "body_curvature",
]

SITE_BODY_CURVATURE = "body_curvature"
"""Per jump: the tracked point's apparent-g deficit :math:`\\varepsilon_j`."""
SITE_BODY_PERSON_Z = "body_person_z"
SITE_BODY_JUMP_Z = "body_jump_z"

SITE_DIMS = {
    SITE_BODY_CURVATURE: ["jump"],
    SITE_BODY_PERSON_Z: ["subject"],
    SITE_BODY_JUMP_Z: ["jump"],
}


def body_curvature(data: StudyData, spec: ModelSpec):
    """Sample the body block; returns :math:`\\varepsilon_j` per jump (zeros when off)."""
    J, S = data.n_jumps, data.n_subjects
    if spec.body == "none":
        return jnp.zeros(J)
    p = load_body_prior(spec.body)
    subj = jnp.asarray(data.trial_subject)[jnp.asarray(data.jump_trial)]
    zp = numpyro.sample(SITE_BODY_PERSON_Z, dist.Normal(0.0, 1.0).expand((S,)).to_event(1))
    zj = jump_sample(SITE_BODY_JUMP_Z, data, dist.Normal(0.0, 1.0).expand((J,)))
    eps = p.curvature_mean + p.curvature_subject_sd * zp[subj] + p.curvature_jump_sd * zj
    return numpyro.deterministic(SITE_BODY_CURVATURE, eps)
