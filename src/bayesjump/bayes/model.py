"""The generative model of a study's pixel rows, in NumPyro.

Layering: this is one of the modules where numpyro is imported (with ``infer``); it uses
``bayesjump.camera.project`` for the projection and nothing above ``bayes``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import numpyro
import numpyro.distributions as dist

import bayesjump._jax  # noqa: F401  (x64 and the compile cache before any array)
from bayesjump.bayes import body as body_block
from bayesjump.bayes import sites as site
from bayesjump.bayes._pad import jump_sample, pad_factor, real_sum, trial_total
from bayesjump.bayes.data import NOISE_NEIGHBOURS, StudyData
from bayesjump.bayes.noise import (
    innovation_dist,
    matern32_conditional,
    matern32_from_lags,
    noise_coordinates,
    octave_gain,
    octave_sd_gain,
    shift_frames,
)
from bayesjump.bayes.sites import SITE_DIMS
from bayesjump.bayes.spec import PRIORS, ModelSpec, Prior

__all__ = [
    "APEX_ROW_SD_PX",
    "NOISE_NEIGHBOURS",
    "SITE_DIMS",
    "BayesModel",
    "Camera",
    "Noise",
    "Scale",
    "apex_block",
    "drift_block",
    "focal_block",
    "jump_model",
    "matern32_conditional",
    "matern32_from_lags",
    "noise_block",
    "noise_coordinates",
    "octave_gain",
    "octave_sd_gain",
    "predict_rows",
    "quiet_span_log_density",
    "residual_weights",
    "rows_block",
    "scale_block",
    "shares_marker",
    "size_block",
    "standing_block",
    "takeoff_block",
    "takeoff_window_log_density",
]

APEX_ROW_SD_PX = 1000.0
"""SD of the (nearly flat) base density of the apex row offset; the height prior of the
spec is what shapes the apex."""

TAKEOFF_WINDOW_SD_M = 0.01
"""Scale (m) of the soft bound on the take-off offset (:func:`takeoff_window_log_density`):
a shortfall of 1 cm costs 1/2 in log density, about one frame at 120-240 fps."""

QUIET_SPAN_LOG_SD = 0.2
"""Scale of the soft bound on the smooth noise's length scale (AR(1): correlation time)
beyond the trial's longest quiet window (:func:`quiet_span_log_density`): a length 22 %
beyond the window costs 1/2 in log density, twice the window 6."""


def _prior(p: Prior, positive: bool, shape: tuple[int, ...]) -> dist.Distribution:
    if p.dist == "lognormal":
        d = dist.LogNormal(p.loc, p.scale)
    elif p.dist == "halfnormal":
        d = dist.HalfNormal(p.scale)
    elif positive:
        d = dist.TruncatedNormal(p.loc, p.scale, low=0.0)
    else:
        d = dist.Normal(p.loc, p.scale)
    return d.expand(shape).to_event(len(shape)) if shape else d


def _flat(shape: tuple[int, ...]) -> dist.Distribution:
    """Improper flat base of a sampler coordinate whose prior is a ``numpyro.factor``."""
    return dist.ImproperUniform(dist.constraints.real, (), event_shape=shape)


def _log_prior_of_log(spec: ModelSpec, name: str, x):
    """Summed log prior density of ``log x`` (the prior of ``x`` times ``x``)."""
    d = _prior(spec.prior(name), PRIORS[name][0] == "positive", ())
    return jnp.sum(d.log_prob(x) + jnp.log(x))


def _sample(name: str, spec: ModelSpec, shape: tuple[int, ...] = (), prior: str | None = None):
    p = spec.prior(prior or name)
    return numpyro.sample(name, _prior(p, PRIORS[prior or name][0] == "positive", shape))


def _scaled(z_site: str, p: Prior, unit, shape: tuple[int, ...], centre=0.0, *, jumps=None):
    """Sample ``centre + unit * z`` (``z`` at site ``z_site``) with the normal prior ``p``
    on the result (exact).

    ``unit`` is a rough posterior SD (the least-squares standard error), so the sampler
    sees a posterior of scale ~1 in ``z``: NUTS then needs few leapfrog steps.
    ``jumps``: the study, for a per-jump site (padded jumps, :mod:`bayesjump.bayes._pad`).
    """
    d = dist.Normal((p.loc - centre) / unit, p.scale / unit)
    if jumps is not None:
        return centre + unit * jump_sample(z_site, jumps, d)
    z = numpyro.sample(z_site, d.to_event(len(shape)))
    return centre + unit * z


def jump_model(
    data: StudyData, spec: ModelSpec, *, observed: bool = True, for_sampling: bool = False
) -> None:
    """NumPyro model of every jump's standing and free-fall rows (and marker sizes).

    Parameters
    ----------
    data
        The padded study (see :func:`bayesjump.bayes.data.build_study_data`).
    spec
        Which effects are on and the priors (see :mod:`bayesjump.bayes.spec`).
    observed
        False samples the rows (and sizes) instead of conditioning on them: the prior
        predictive, used by simulation-based calibration.
    for_sampling
        The coordinates NUTS moves in; the same model (same density of the same
        quantities), only the parametrisation differs. True: the jumps' drifts are
        centred on the subject mean (the size channel pins every drift down, so
        standard-normal offsets would be tightly coupled to the subject terms: NUTS
        took 127 instead of 155 leapfrog steps per draw on 8 simulated jumps). False:
        non-centred (without drift, the centred joint mode is the funnel's neck, scatter
        -> 0; ``run_map`` and ``run_nuts`` check which applies).

    Notes
    -----
    Per jump *j* of trial *c*, with focal length :math:`f_c`, pitch :math:`\\alpha_c`,
    distance :math:`d_j` at take-off, standing row :math:`r_j`, apex height :math:`h_j`,
    apex time :math:`t_j` and depth drift :math:`\\Delta_j` over the flight time
    :math:`T_j = 2\\sqrt{2(h_j - h_{to})/g}` (:math:`h_{to}`: the CoM's height above standing
    at take-off, per trial), the tracked point relative to the camera height is

    .. math::
        U_j = d_j \\tan\\left(\\arctan\\frac{c_y - r_j}{f_c} + \\alpha_c\\right)
        \\quad\\text{(standing, at distance } d_j)

        U(t) = U_j + h_j - \\tfrac{g}{2}(t - t_j)^2,\\quad
        Z(t) = d_j + \\Delta_j\\left(\\frac{t - t_j}{T_j} + \\tfrac12\\right)
        \\quad\\text{(free fall)}

    and the row is the pinhole projection of :math:`(0, U, Z)` with pitch
    :math:`\\alpha_c` (:func:`bayesjump.camera.project`). :math:`T_j` is at least the
    span of the jump's free-fall frames about the apex, and :math:`h_j - h_{to}` carries a
    soft lower bound, the fall those frames show (:func:`takeoff_window_log_density`).
    Residuals (``correlation``):
    ``"matern32"``, a smooth Gaussian process (Matérn-3/2, SD :math:`\\sigma`, length
    scale :math:`\\ell`; with ``octaves`` K > 1 a sum of K such processes at lengths
    :math:`\\ell/2^o` and SDs :math:`\\sigma r^o`) plus white noise, each residual
    conditioned on the
    :data:`NOISE_NEIGHBOURS` before it (:func:`matern32_conditional`); ``"ar1"``, an
    AR(1) process with correlation :math:`\\rho = e^{-\\Delta t/\\tau}` between consecutive
    kept frames and innovations of variance :math:`\\sigma^2(1-\\rho^2)`; ``"white"``.
    Irregular timestamps are allowed;
    innovations are normal or Student-t. The marker's size is :math:`f_c\\,s_c / z_c` plus white
    noise, :math:`z_c` the point's depth in the camera frame.

    Hierarchy (``pool_*`` effects): the jumps of a trial share a distance (relative
    scatter ``distance_scatter_rel``) and a standing CoM height :math:`U_j` (scatter
    ``standing_scatter_m``, :func:`_pooled_standing_rows`); a subject's jumps share a
    mean drift; all trials share one marker side (:func:`_shared_marker_scales`).

    Identifiability: with zero pitch the rows depend on focal and distance only through
    the scale :math:`f/d` (px per metre), so the sampler works with
    :math:`\\log(f/d)` (well identified) and with focal length relative to its prior
    (identified only by the prior and, weakly, through pitch); the distance is derived.
    Drift is non-centred around the subject mean (weakly identified without the size
    channel); the noise scales are centred (they are well identified).

    The model is a chain of blocks, each a function of the data, the spec and what the
    blocks before it gave: :func:`focal_block`, :func:`scale_block` (f/d, hence the
    distance), the pitch and the apex time, :func:`standing_block`, :func:`drift_block`,
    the body term (:mod:`bayesjump.bayes.body`), :func:`apex_block`,
    :func:`noise_block`, :func:`takeoff_block`, the mean rows (:func:`predict_rows`),
    :func:`rows_block` (the likelihood) and :func:`size_block`. Site names are the
    constants of :mod:`bayesjump.bayes.sites`.

    References
    ----------
    P. Webering et al. (paper 000); the perturbation study (paper 001).
    """
    C, jt = data.n_trials, jnp.asarray(data.jump_trial)
    # the blocks in the order of their sites (the order the seeded draws and the summed
    # log density follow)
    log_f, focal = focal_block(data, spec)
    f_j = focal[jt]
    scale = scale_block(data, spec, log_f, f_j, observed=observed)
    d_j = scale.distance_m
    pitch = _sample(site.PITCH_DEG, spec, (C,)) if spec.pitch else jnp.zeros(C)
    pitch_j = pitch[jt]
    # per jump, gathered once for all the blocks (the gradient then sums their terms in
    # one place)
    cam = Camera(focal, pitch, f_j, pitch_j, jnp.deg2rad(pitch_j))
    se_t = jnp.asarray(data.se_t_apex_s)
    ta = _scaled(
        site.APEX_TIME_Z, spec.prior("apex_time_offset_s"), se_t, (data.n_jumps,), jumps=data
    )
    ta = numpyro.deterministic(site.APEX_TIME_OFFSET_S, ta)
    r0, u = standing_block(data, spec, cam, d_j)
    drift = drift_block(data, spec, d_j, observed=observed, for_sampling=for_sampling)
    eps = body_block.body_curvature(data, spec)  # zeros without the body term
    body_block.body_takeoff(data, spec)  # the point's own take-off height (prior only)
    h = apex_block(data, spec, cam, d_j, u, drift, observed=observed)
    noise = noise_block(data, spec, observed=observed)
    h_to = takeoff_block(data, spec, h, ta, eps)
    rows, zc = predict_rows(
        data,
        focal=f_j,
        pitch_deg=cam.pitch_j,
        distance_m=d_j,
        standing_row_px=r0,
        apex_height_m=h,
        apex_time_offset_s=ta,
        drift_m=drift,
        takeoff_offset_m=h_to,
        g_scale=1.0 - eps,
    )
    rows_block(data, spec, rows, noise, observed=observed)
    if spec.size_channel and data.has_size:
        size_block(data, spec, f_j, scale, zc, observed=observed)


class Scale(NamedTuple):
    """What :func:`scale_block` gives the rest of the model, per jump."""

    log_scale: jax.Array
    """Log of the scale f/d, px per metre, at the jump's take-off spot."""
    distance_m: jax.Array
    """Distance of the take-off spot from the camera."""
    log_side: jax.Array | None
    """Log side (m) of the one marker the study shares (:func:`shares_marker`), else None."""


class Camera(NamedTuple):
    """Focal length (px) and pitch (deg) per trial and per jump (the pitch per jump also
    in radians)."""

    focal_px: jax.Array
    pitch_deg: jax.Array
    focal_j: jax.Array
    pitch_j: jax.Array
    pitch_rad_j: jax.Array


class Noise(NamedTuple):
    """The tracking noise's parameters per trial (:func:`noise_block`); None where the
    correlation has no such term."""

    sigma_px: jax.Array
    tau_s: jax.Array | None
    length_s: jax.Array | None
    white_px: jax.Array | None
    ratio: jax.Array | float | None


def focal_block(data: StudyData, spec: ModelSpec):
    """Focal length per trial: ``(log f, f)`` in px, relative to its prior
    (:func:`focal_prior`, site ``focal_z``)."""
    f_ref, f_loc, f_sd = focal_prior(spec, data)
    focal_z = numpyro.sample(
        site.FOCAL_Z, dist.Normal(0.0, 1.0).expand((data.n_trials,)).to_event(1)
    )
    log_f = jnp.log(f_ref) + f_loc + f_sd * focal_z
    return log_f, numpyro.deterministic(site.FOCAL_PX, jnp.exp(log_f))


def scale_block(data: StudyData, spec: ModelSpec, log_f, f_j, *, observed: bool = True) -> Scale:
    """The scale f/d of every jump (px per metre), hence its distance ``f / scale``.

    The prior of the log scale is the distance prior moved by log f (exact for a
    lognormal distance). Without ``pool_distance`` every jump's log scale is sampled
    around its least-squares value (``log_scale_z``, in units of its standard error);
    with it, :func:`_pooled_log_scales`.
    """
    jt = jnp.asarray(data.jump_trial)
    if spec.pool_distance:
        log_s, log_side = _pooled_log_scales(data, spec, log_f, observed=observed)
    else:
        pd = spec.prior("distance_m")
        ls0 = jnp.log(jnp.asarray(data.init_scale_px_per_m))
        unit = jnp.asarray(data.se_log_scale)
        z = jump_sample(
            site.LOG_SCALE_Z, data, dist.Normal((log_f[jt] - pd.loc - ls0) / unit, pd.scale / unit)
        )
        log_s, log_side = numpyro.deterministic(site.LOG_SCALE, ls0 + unit * z), None
    d_j = numpyro.deterministic(site.DISTANCE_M, f_j * jnp.exp(-log_s))
    numpyro.deterministic(site.K_M_PER_PX, jnp.exp(-log_s))
    return Scale(log_s, d_j, log_side)


def _pooled_log_scales(data: StudyData, spec: ModelSpec, log_f, *, observed: bool):
    """Log scale of every jump when a trial's jumps share a distance (``pool_distance``).

    A jump's log scale is its trial's minus ``distance_scatter_rel`` times a standard
    normal offset (``distance_z``). Returns the jumps' log scales and the log side of a
    shared marker (None without one).
    """
    C, J = data.n_trials, data.n_jumps
    jt = jnp.asarray(data.jump_trial)
    n_c = jnp.asarray(data.trial_n_jumps)
    pd = spec.prior("distance_m")
    log_side = None
    # trial centre and unit: mean and pooled SE of the jumps' least-squares log scale
    ls0_c, unit_c = jnp.asarray(data.trial_log_scale), jnp.asarray(data.trial_se_log_scale)
    dz = jump_sample(site.DISTANCE_Z, data, dist.Normal(0.0, 1.0).expand((J,)))
    sd_d = _sample(site.DISTANCE_SCATTER_REL, spec)
    prior_c = dist.Normal(log_f - pd.loc, pd.scale)  # of the trial's log scale
    if observed:
        # The rows pin down the trial's *mean jump* log scale, not log_s_c: with
        # log_s_c sampled, the mean of the jumps' offsets and log_s_c trade off along
        # a ridge (66 jumps: posterior correlation matrix of condition ~2500). The
        # sampler moves the mean jump log scale (unit Jacobian given the offsets).
        if shares_marker(spec, data):
            # one marker for the whole study: its side is one unknown, shared by the trials
            mean_ls, log_jac, log_side = _shared_marker_scales(data, ls0_c, unit_c)
        else:
            zm = numpyro.sample(site.LOG_SCALE_MEAN_Z, _flat((C,)))
            mean_ls, log_jac = ls0_c + unit_c * zm, jnp.sum(jnp.log(unit_c))
        dz_mean = trial_total(data, dz) / n_c
        log_s_c = numpyro.deterministic(site.LOG_SCALE_TRIAL, mean_ls + sd_d * dz_mean)
        numpyro.factor(site.LOG_SCALE_TRIAL_PRIOR, jnp.sum(prior_c.log_prob(log_s_c)) + log_jac)
    else:
        z = numpyro.sample(
            site.LOG_SCALE_TRIAL_Z,
            dist.Normal((prior_c.loc - ls0_c) / unit_c, pd.scale / unit_c).to_event(1),
        )
        log_s_c = numpyro.deterministic(site.LOG_SCALE_TRIAL, ls0_c + unit_c * z)
    numpyro.deterministic(site.DISTANCE_TRIAL_M, jnp.exp(log_f - log_s_c))
    return log_s_c[jt] - sd_d * dz, log_side


def standing_block(data: StudyData, spec: ModelSpec, cam: Camera, d_j):
    """Standing row of every jump (px) and the standing CoM height relative to the
    camera (m), ``(r, U)``.

    Without ``pool_standing`` the row is the classic standing row plus an offset of
    prior ``standing_row_offset_px`` (``standing_row_z``, in units of its standard
    error) and :math:`U` follows from the row seen at the jump's distance; with it,
    :func:`_pooled_standing_rows`.
    """
    if spec.pool_standing:
        r0, u = _pooled_standing_rows(data, spec, cam.focal_px, cam.pitch_deg, d_j)
    else:
        r0 = jnp.asarray(data.init_standing_row_px) + _scaled(
            site.STANDING_ROW_Z,
            spec.prior("standing_row_offset_px"),
            jnp.asarray(data.se_standing_row_px),
            (data.n_jumps,),
            jumps=data,
        )
        u = None
    r0 = numpyro.deterministic(site.STANDING_ROW_PX, r0)
    if u is None:  # the standing CoM height relative to the camera, from the row
        H_j = jnp.asarray(data.image_h_px)[jnp.asarray(data.jump_trial)]
        u = d_j * jnp.tan(jnp.arctan((H_j / 2.0 - r0) / cam.focal_j) + cam.pitch_rad_j)
    return r0, u


def drift_block(
    data: StudyData, spec: ModelSpec, d_j, *, observed: bool = True, for_sampling: bool = False
):
    """Depth drift of every jump over its flight (m; zeros without ``drift``).

    With ``pool_drift`` a jump's drift scatters (``drift_scatter_m``) about its
    subject's mean (``drift_mean_m``): non-centred (``drift_z``), or for NUTS on data
    centred and relative to the distance (``drift_rel``; see :func:`jump_model`).
    """
    J, S = data.n_jumps, data.n_subjects
    if not spec.drift:
        return jnp.zeros(J)
    if not spec.pool_drift:
        p = spec.prior(site.DRIFT_M)
        return jump_sample(site.DRIFT_M, data, _prior(p, False, ()).expand((J,)))
    mu = _sample(site.DRIFT_MEAN_M, spec, (S,))
    sd = _sample(site.DRIFT_SCATTER_M, spec)
    subj = jnp.asarray(data.trial_subject)[jnp.asarray(data.jump_trial)]
    if for_sampling and observed:
        # centred, and relative to the jump's distance: the rows and sizes pin down
        # drift / distance, so focal length (hence distance) moves freely past it
        rel = numpyro.sample(site.DRIFT_REL, _flat((J,)))
        pad_factor(site.DRIFT_REL, data, rel)
        drift = numpyro.deterministic(site.DRIFT_M, d_j * rel)
        numpyro.factor(
            site.DRIFT_PRIOR,
            real_sum(data, dist.Normal(mu[subj], sd).log_prob(drift) + jnp.log(d_j)),
        )
        return drift
    # a centred drift lets the MAP run into the funnel (scatter -> 0)
    z = jump_sample(site.DRIFT_Z, data, dist.Normal(0.0, 1.0).expand((J,)))
    return numpyro.deterministic(site.DRIFT_M, mu[subj] + sd * z)


def apex_block(
    data: StudyData, spec: ModelSpec, cam: Camera, d_j, u, drift, *, observed: bool = True
):
    """Apex height above standing of every jump (m), the jump height.

    On data the sampler moves the apex row (``apex_row_z``, nearly uncorrelated with the
    scale) and the height follows: the apex seen at depth :math:`d + \\Delta/2` minus
    the standing height :math:`U`; the height prior is applied with the Jacobian of that
    change of variables (``apex_height_prior``). Forward (prior) sampling draws the
    height itself.
    """
    J = data.n_jumps
    jt = jnp.asarray(data.jump_trial)
    f_j, a_j = cam.focal_j, cam.pitch_rad_j
    H_j = jnp.asarray(data.image_h_px)[jt]
    z_apex = d_j + 0.5 * drift
    p_h = spec.prior("apex_height_m")
    if observed:
        r_apex = jnp.asarray(data.init_apex_row_px) + _scaled(
            site.APEX_ROW_Z,
            Prior("normal", 0.0, APEX_ROW_SD_PX),
            jnp.asarray(data.se_apex_row_px),
            (J,),
            jumps=data,
        )
        x = (H_j / 2.0 - r_apex) / f_j
        phi = jnp.arctan(x) + a_j
        h = z_apex * jnp.tan(phi) - u
        log_jac = jnp.log(z_apex) - 2.0 * jnp.log(jnp.cos(phi)) - jnp.log(f_j) - jnp.log1p(x * x)
        h_safe = jnp.maximum(h, 1e-6)
        lp = _prior(p_h, True, ()).log_prob(h_safe)
        numpyro.factor(
            site.APEX_HEIGHT_PRIOR,
            real_sum(data, jnp.where(h > 1e-6, lp, -1e3 * (1.0 - h)) + log_jac),
        )
        numpyro.deterministic(site.APEX_HEIGHT_M, h)
    else:
        h = _sample(site.APEX_HEIGHT_M, spec, (J,))
    # the tracked point's rise: the vertex's, plus the body's apex term when it has one
    numpyro.deterministic(site.HEIGHT_M, body_block.body_apex(data, spec, h))
    return h


def noise_block(data: StudyData, spec: ModelSpec, *, observed: bool = True) -> Noise:
    """The tracking noise's parameters per trial (``correlation``: see :func:`jump_model`),
    with the soft bound of :func:`quiet_span_log_density` on its correlation length."""
    C = data.n_trials
    # (Sampling (log step variance, log tau) instead removed a curved ridge for slow noise
    # but made the MAP optimiser run off on some studies; NUTS mixed no better with it.)
    tau = length = white = ratio = None
    if spec.correlation == "matern32":
        # The rows pin down the noise's rate of change far better than its SD or length:
        # the RMS derivative sqrt(3) (sigma / length) g(r), g(r)^2 = sum_o (2 r)^(2 o) over
        # the octaves. The sampler moves log((sigma / length) g(r)), length and the ratio
        # r (unit Jacobian), so that more octaves do not trade r against sigma.
        # With octaves the rows also pin down the total smooth SD, sigma m(r),
        # m(r)^2 = sum_o r^(2 o): at a fixed slope a larger ratio goes with a longer
        # length (66 jumps: posterior correlation 0.83-0.93 of log length and log ratio
        # per trial, the stiffest directions NUTS saw). There the sampler moves
        # log(sigma m(r)) instead of log length (unit Jacobian given slope and ratio).
        ratio = _sample(site.NOISE_OCTAVE_RATIO, spec, (C,)) if spec.octaves > 1 else 0.0
        if observed:
            slope = numpyro.sample(site.NOISE_LOG_SLOPE, _flat((C,)))
            gain = octave_gain(ratio, spec.octaves)
            if spec.octaves > 1:
                log_sd = numpyro.sample(site.NOISE_LOG_SD, _flat((C,)))
                sigma = jnp.exp(log_sd) / octave_sd_gain(ratio, spec.octaves)
                length = numpyro.deterministic(site.NOISE_LENGTH_S, sigma * gain * jnp.exp(-slope))
                numpyro.factor(
                    site.NOISE_LENGTH_PRIOR,
                    _log_prior_of_log(spec, site.NOISE_LENGTH_S, length),
                )
            else:
                length = _sample(site.NOISE_LENGTH_S, spec, (C,))
                sigma = jnp.exp(slope) * length / gain
            sigma = numpyro.deterministic(site.NOISE_PX, sigma)
            numpyro.factor(site.NOISE_PX_PRIOR, _log_prior_of_log(spec, site.NOISE_PX, sigma))
        else:  # forward sampling: the same prior, drawn directly
            length = _sample(site.NOISE_LENGTH_S, spec, (C,))
            sigma = _sample(site.NOISE_PX, spec, (C,))
        white = _sample(site.NOISE_WHITE_PX, spec, (C,))
    else:
        sigma = _sample(site.NOISE_PX, spec, (C,))
        tau = _sample(site.NOISE_TAU_S, spec, (C,)) if spec.correlation == "ar1" else None
    if observed and (length is not None or tau is not None):
        numpyro.factor(
            site.NOISE_QUIET_SPAN,
            jnp.sum(quiet_span_log_density(data, length if tau is None else tau)),
        )
    return Noise(sigma, tau, length, white, ratio)


def takeoff_block(data: StudyData, spec: ModelSpec, h, ta, eps):
    """The CoM's height above standing at take-off, per jump (m; zeros without drift).

    The drift runs over the time in the air, which starts when the CoM is already above
    standing (heel rise): an unknown, positive offset per trial, softly bounded by the
    free fall the rows show (:func:`takeoff_window_log_density`).
    """
    if not spec.drift:
        return jnp.zeros(data.n_jumps)
    h_to = _sample(site.TAKEOFF_OFFSET_M, spec, (data.n_trials,))[jnp.asarray(data.jump_trial)]
    numpyro.factor(
        site.TAKEOFF_WINDOW,
        real_sum(data, takeoff_window_log_density(data, h, ta, h_to, g_scale=1.0 - eps)),
    )
    return h_to


def residual_weights(data: StudyData, spec: ModelSpec, noise: Noise, rows):
    """Each residual given the one or two before it (zero weights across a break):
    the weights on the previous residuals (a list, one ``(jump, frame)`` array per
    neighbour) and the innovation SD ``(jump, frame)``."""
    jt = jnp.asarray(data.jump_trial)
    sigma = noise.sigma_px
    if spec.correlation == "matern32":
        # per lag pattern (a few per study), then looked up by every frame: one gather
        pt = jnp.asarray(data.pattern_trial)
        w_p, sd_p = matern32_from_lags(
            data.lag_pattern_s,
            sigma[pt],
            noise.length_s[pt],
            noise.white_px[pt],
            noise.ratio[pt] if spec.octaves > 1 else 0.0,
            octaves=spec.octaves,
        )
        # the barrier keeps XLA from fusing the weights' arithmetic into the stack and
        # the gather below, which recomputed it for every output
        w_p, sd_p = jax.lax.optimization_barrier((w_p, sd_p))
        table = jnp.stack([*w_p, sd_p], axis=-1)[jnp.asarray(data.frame_pattern)]
        return [table[..., a] for a in range(len(w_p))], table[..., -1]
    if spec.correlation == "ar1":
        rho = jnp.exp(-jnp.asarray(data.dt_s) / noise.tau_s[jt][:, None])
        return [rho], sigma[jt][:, None] * jnp.sqrt(1.0 - rho * rho)
    return [], sigma[jt][:, None] * jnp.ones_like(rows)


def rows_block(data: StudyData, spec: ModelSpec, rows, noise: Noise, *, observed: bool = True):
    """The likelihood of the tracked rows (site ``rows``) about the noise-free ``rows``,
    or, forward, rows drawn with the noise (innovations ``innovation``)."""
    w, innov_sd = residual_weights(data, spec, noise, rows)
    if observed:
        y = jnp.asarray(data.y_px)
        # materialised: fused into the shifts below, the rows were computed once per
        # neighbour
        r = jax.lax.optimization_barrier(y - rows)
        loc = rows + sum((wa * shift_frames(r, a + 1, 0.0) for a, wa in enumerate(w)), 0.0)
        mask = jnp.asarray(data.mask)
        numpyro.sample(site.ROWS, innovation_dist(spec, loc, innov_sd).mask(mask), obs=y)
        return
    J = data.n_jumps
    e = numpyro.sample(site.INNOVATION, innovation_dist(spec, 0.0, 1.0).expand((J, rows.shape[1])))
    m = max(len(w), 1)
    wm = jnp.stack(w or [jnp.zeros_like(rows)], axis=-1)  # (J, N, m)

    def step(prev, xs):  # prev: the last m residuals, newest first, (J, m)
        w_i, sd_i, e_i = xs
        cur = jnp.sum(w_i * prev, axis=-1) + sd_i * e_i
        return jnp.concatenate([cur[:, None], prev[:, :-1]], axis=1), cur

    xs = (jnp.swapaxes(wm, 0, 1), innov_sd.T, e.T)
    _, r = jax.lax.scan(step, jnp.zeros((J, m)), xs)
    numpyro.deterministic(site.ROWS, rows + r.T)


def size_block(data: StudyData, spec: ModelSpec, f_j, scale: Scale, zc, *, observed: bool = True):
    """The size channel: the marker's size in px is :math:`f s / z_c` plus white noise
    (``size_noise_px``), :math:`z_c` the point's camera-frame depth (from
    :func:`predict_rows`).

    The sizes pin down focal x side / distance = side x scale at the standing spot far
    better than the side: on data the sampler moves the log of that size in pixels
    (``marker_size_z``), or with a shared marker the one side (:func:`_shared_marker_scales`).
    """
    C = data.n_trials
    jt = jnp.asarray(data.jump_trial)
    n_c = jnp.asarray(data.trial_n_jumps)
    shared_marker = shares_marker(spec, data)
    log_s_ref = trial_total(data, scale.log_scale) / n_c
    ls_stand = jnp.asarray(data.log_size_stand_px)  # from the data, once
    centre = jnp.where(jnp.isfinite(ls_stand), jnp.nan_to_num(ls_stand), log_s_ref - 2.3)
    if observed and shared_marker:
        side = numpyro.deterministic(site.MARKER_SIDE_M, jnp.full(C, jnp.exp(scale.log_side)))
        numpyro.factor(site.MARKER_SIDE_PRIOR, _log_prior_of_log(spec, site.MARKER_SIDE_M, side[0]))
    elif observed:
        side = numpyro.deterministic(
            site.MARKER_SIDE_M,
            jnp.exp(centre + 0.01 * numpyro.sample(site.MARKER_SIZE_Z, _flat((C,))) - log_s_ref),
        )
        numpyro.factor(site.MARKER_SIDE_PRIOR, _log_prior_of_log(spec, site.MARKER_SIDE_M, side))
    elif shared_marker:
        side = jnp.full(C, _sample(site.MARKER_SIDE_M, spec))
    else:
        side = _sample(site.MARKER_SIDE_M, spec, (C,))
    size_sd = _sample(site.SIZE_NOISE_PX, spec, (C,))
    size_pred = f_j[:, None] * side[jt][:, None] / zc
    smask = jnp.asarray(data.size_mask)
    sd_full = size_sd[jt][:, None] * jnp.ones_like(size_pred)
    if observed:
        numpyro.sample(
            site.SIZE,
            dist.Normal(size_pred, sd_full).mask(smask),
            obs=jnp.where(smask, jnp.asarray(data.size_px), size_pred),
        )
    else:
        numpyro.sample(site.SIZE, dist.Normal(size_pred, sd_full))


def shares_marker(spec: ModelSpec, data: StudyData) -> bool:
    """Whether the model samples one marker side for the study (``pool_marker``: needs
    the pooled distance, the size channel and sizes in the data)."""
    return spec.pool_marker and spec.pool_distance and spec.size_channel and data.has_size


def focal_prior(spec: ModelSpec, data: StudyData):
    """Per trial ``(f_ref, loc, sd)``: the model's log focal length is
    ``log f_ref + loc + sd * focal_z``, ``focal_z ~ N(0, 1)``, relative to the header's
    focal length when the trajectory states one (prior ``focal_rel``), else to the image
    height (``focal_per_image_h``)."""
    known = jnp.isfinite(jnp.asarray(data.focal_px))
    f_ref = jnp.where(
        known, jnp.nan_to_num(jnp.asarray(data.focal_px)), jnp.asarray(data.image_h_px)
    )
    p_rel, p_h = spec.prior("focal_rel"), spec.prior("focal_per_image_h")
    return f_ref, jnp.where(known, p_rel.loc, p_h.loc), jnp.where(known, p_rel.scale, p_h.scale)


def _shared_marker_scales(data: StudyData, ls0_c, unit_c):
    """Mean jump log scale of every trial when one marker (one side length) is shared.

    The marker's standing size in pixels is ``side x scale``: the sizes pin each trial's
    log scale to its log standing size minus the log side, far better than the rows
    do; the rows' curvature (known g) pins the one log side, pooled over all trials.
    The sampler moves the log side (``marker_side_z``, in units of the pooled SE of the
    trials' least-squares log scales) and per trial the log standing size relative to
    the data (``marker_size_z``, 1 % per unit); a trial without sizes keeps the rows'
    mean log scale (``marker_size_z`` is then its ``log_scale_mean_z``).

    Returns the trials' mean jump log scale, the log Jacobian of the per-trial change of
    variables and the log side.
    """
    ls_stand = jnp.asarray(data.log_size_stand_px)
    has = jnp.isfinite(ls_stand)
    unit = jnp.asarray(data.marker_se_log_side)
    log_side = jnp.asarray(data.marker_log_side) + unit * numpyro.sample(
        site.MARKER_SIDE_Z, _flat(())
    )
    q = numpyro.sample(site.MARKER_SIZE_Z, _flat((data.n_trials,)))
    mean_ls = jnp.where(has, jnp.nan_to_num(ls_stand) + 0.01 * q - log_side, ls0_c + unit_c * q)
    log_jac = jnp.sum(jnp.where(has, math.log(0.01), jnp.log(unit_c))) + jnp.log(unit)
    return mean_ls, log_jac, log_side


def _pooled_standing_rows(data: StudyData, spec: ModelSpec, focal, pitch_deg, d_j):
    """Standing rows of the jumps when a trial's jumps share one standing posture.

    The sampler moves the trial's standing row (relative to the mean classic standing
    row, in units of its pooled least-squares SE) and standard-normal offsets ``z_j``;
    the standing CoM height relative to the camera is
    :math:`U_j = U_c + \\sigma_U z_j`, with :math:`U_c` the trial's standing row seen at
    the trial's mean distance, and each jump's row is :math:`U_j` projected at the
    jump's own distance (so distance scatter moves the row, not the height). A trial
    with one jump takes :math:`U_j = U_c`. Returns the rows and :math:`U_j`.
    """
    C = data.n_trials
    jt = jnp.asarray(data.jump_trial)
    H = jnp.asarray(data.image_h_px)
    n_c = jnp.asarray(data.trial_n_jumps)
    centre = jnp.asarray(data.trial_standing_row_px)
    unit = jnp.asarray(data.trial_se_standing_row_px)
    r_c = centre + _scaled(
        site.STANDING_ROW_TRIAL_Z, spec.prior("standing_row_offset_px"), unit, (C,)
    )
    d_c = trial_total(data, d_j) / n_c
    a_c = jnp.deg2rad(pitch_deg)
    u_c = d_c * jnp.tan(jnp.arctan((H / 2.0 - r_c) / focal) + a_c)
    sd_u = _sample(site.STANDING_SCATTER_M, spec)
    z = jump_sample(site.STANDING_Z, data, dist.Normal(0.0, 1.0).expand((data.n_jumps,)))
    # a trial of one jump has no scatter to speak of: its z would only add a ridge
    u_j = u_c[jt] + jnp.where(n_c[jt] > 1.0, sd_u * z, 0.0)
    return H[jt] / 2.0 - focal[jt] * jnp.tan(jnp.arctan(u_j / d_j) - a_c[jt]), u_j


def predict_rows(
    data: StudyData,
    *,
    focal,
    pitch_deg,
    distance_m,
    standing_row_px,
    apex_height_m,
    apex_time_offset_s,
    drift_m,
    takeoff_offset_m=0.0,
    g_scale=1.0,
):
    """Noise-free rows of every frame, and the point's camera-frame depth.

    All parameters are per jump, shape ``(jump,)``. See :func:`jump_model` (Notes).
    ``takeoff_offset_m`` is the CoM's height above standing at take-off: the drift runs
    over the flight time :math:`T = 2\\sqrt{2 (h - h_{to}) / g}` (0: from standing).
    ``g_scale`` (per jump) is the tracked point's apparent gravity over g,
    :math:`1 - \\varepsilon` of the body term (:mod:`bayesjump.bayes.body`).
    """
    jt = jnp.asarray(data.jump_trial)
    H = jnp.asarray(data.image_h_px)[jt]
    g = jnp.asarray(data.g)[jt] * g_scale
    flight = jnp.asarray(data.flight)
    t = jnp.asarray(data.t_rel_s)
    a = jnp.deg2rad(pitch_deg)
    # Where the subject stands in the standing frames: at the take-off spot (Z = d), or,
    # for standing frames after the landing (squat and drop jumps), where they landed
    # (Z = d + drift): ``standing_row_px`` is always the row those frames show.
    if data.standing_after is None:
        z_stand = distance_m
    else:
        z_stand = distance_m + jnp.where(jnp.asarray(data.standing_after), drift_m, 0.0)
    # Height of the standing point relative to the camera, from its row (exact inverse
    # of the pitched pinhole on the plane Z = z_stand).
    u = z_stand * jnp.tan(jnp.arctan((H / 2.0 - standing_row_px) / focal) + a)
    tau = t - apex_time_offset_s[:, None]
    h_air = jnp.maximum(jnp.abs(apex_height_m) - takeoff_offset_m, 1e-3)
    # The body is in the air at least while the rows show free fall: a take-off offset
    # near the apex height must not shrink the drift's flight time below that window
    # (otherwise the rows and sizes, which pin only the speed dd / T, let the drift and
    # the offset trade off towards T -> 0: a second, unphysical mode in the SBC). The
    # model also penalises such offsets (takeoff_window_log_density); the floor keeps
    # the drift's timing sane where the optimiser or sampler passes through them (the
    # bound alone: BFGS 643-912 steps on six bench studies against 628-719, docs/fit.md).
    tau_ff = _free_fall_half_window_s(data, apex_time_offset_s)
    T = jnp.maximum(2.0 * jnp.sqrt(2.0 * h_air / g), 2.0 * tau_ff)
    U = u[:, None] + jnp.where(flight, apex_height_m[:, None] - 0.5 * g[:, None] * tau**2, 0.0)
    Z = jnp.where(
        flight, distance_m[:, None] + drift_m[:, None] * (tau / T[:, None] + 0.5), z_stand[:, None]
    )
    # the pitched pinhole (bayesjump.camera.project, no distortion, camera at height 0),
    # written out: fewer operations per frame in every gradient
    ca, sa = jnp.cos(a)[:, None], jnp.sin(a)[:, None]
    zc = U * sa + Z * ca
    rows = (H / 2.0)[:, None] + focal[:, None] * (Z * sa - U * ca) / zc
    return rows, zc


def quiet_span_log_density(data: StudyData, length_s):
    """Soft bound: the smooth noise is correlated over no longer than a quiet window shows.

    ``length_s`` per trial: the Matérn-3/2 length scale of the slowest component, or the
    AR(1) correlation time. Beyond the trial's longest quiet-standing window :math:`W`
    (:attr:`~bayesjump.bayes.data.StudyData.trial_quiet_span_s`) the log density falls as
    :math:`-\\tfrac12 (\\log(\\ell / W) / s)^2`, :data:`QUIET_SPAN_LOG_SD`; nothing below
    :math:`W`. Over lags up to :math:`W` the standing frames show the noise on its own, so
    the likelihood ties its amplitude to them; a longer, larger wobble would leave the
    standing frames flat and bend the flight's rows, which is a jump: with nothing but
    the prior against it, it absorbed whole jumps (a squat jump landing 11 cm nearer:
    276 cm for 43 cm, noise 365 px). A trial without a quiet window (:math:`W = 0`) is not
    bounded. Returns the log density per trial.
    """
    if data.trial_quiet_span_s is None:
        return jnp.zeros(jnp.shape(length_s))
    w = jnp.asarray(data.trial_quiet_span_s)
    over = jnp.log(jnp.asarray(length_s) / jnp.where(w > 0.0, w, 1.0))
    over = jnp.where(w > 0.0, jnp.maximum(over, 0.0), 0.0)
    return -0.5 * jnp.square(over / QUIET_SPAN_LOG_SD)


def takeoff_window_log_density(
    data: StudyData, apex_height_m, apex_time_offset_s, takeoff_offset_m, *, g_scale=1.0
):
    """Soft bound: the CoM falls from its apex to take-off height no less than the rows'
    free fall shows.

    Every free-fall frame lies in the flight, so the fall from the apex to the take-off
    height, :math:`h - h_{to}`, is at least :math:`g \\tau_{ff}^2 / 2`,
    :math:`\\tau_{ff}` the longest time from the apex to a free-fall frame. A shortfall
    :math:`v` costs :math:`-\\tfrac12 (v / s)^2` (:data:`TAKEOFF_WINDOW_SD_M`), nothing
    when the bound holds. Without it a jump's apex can sink to standing height, below
    the take-off offset, a trial's slow noise absorbing the rows (a mode seen at 1 m with
    drifts of 15 cm SD); the flight-time floor of :func:`predict_rows` alone opened that
    path. Arguments per jump; returns the log density per jump.
    """
    g = jnp.asarray(data.g)[jnp.asarray(data.jump_trial)] * g_scale  # the point's
    tau_ff = _free_fall_half_window_s(data, apex_time_offset_s)
    short = 0.5 * g * tau_ff * tau_ff - (apex_height_m - takeoff_offset_m)
    return -0.5 * jnp.square(jnp.maximum(short, 0.0) / TAKEOFF_WINDOW_SD_M)


def _free_fall_half_window_s(data: StudyData, apex_time_offset_s):
    """Longest time from each jump's apex to one of its free-fall frames, ``(jump,)``.

    The distance to an apex time is largest at an end of the free-fall window, so the
    first and last free-fall times (precomputed in the data) suffice.
    """
    first = jnp.asarray(data.flight_first_s) - apex_time_offset_s
    last = jnp.asarray(data.flight_last_s) - apex_time_offset_s
    return jnp.maximum(jnp.abs(first), jnp.abs(last))


@dataclass(frozen=True)
class BayesModel:
    """A model spec bound to the NumPyro model function.

    ``for_sampling`` picks the coordinates NUTS moves in (see
    :func:`~bayesjump.bayes.model.jump_model`); ``run_nuts`` sets it.
    """

    spec: ModelSpec
    for_sampling: bool = False

    @property
    def name(self) -> str:
        return self.spec.name

    def __call__(self, data: StudyData, *, observed: bool = True) -> None:
        jump_model(data, self.spec, observed=observed, for_sampling=self.for_sampling)

    def init_values(self, data: StudyData) -> dict[str, jax.Array]:
        """Starting point from the classic fits (constrained values of the sample sites)."""
        spec = self.spec
        C, J = data.n_trials, data.n_jumps
        jt = data.jump_trial
        log_s = np.log(data.init_scale_px_per_m)
        v: dict[str, np.ndarray] = {
            site.FOCAL_Z: np.zeros(C),
            site.APEX_TIME_Z: np.zeros(J),
            site.APEX_ROW_Z: np.zeros(J),
        }
        if spec.pool_standing:
            # every jump's standing offset from its trial's mean classic row, in metres
            r_c = data.trial_standing_row_px
            v[site.STANDING_ROW_TRIAL_Z] = np.zeros(C)
            v[site.STANDING_SCATTER_M] = np.asarray(0.002)
            dev_m = (r_c[jt] - data.init_standing_row_px) / data.init_scale_px_per_m
            v[site.STANDING_Z] = np.clip(dev_m / 0.002, -3, 3)
        else:
            v[site.STANDING_ROW_Z] = np.zeros(J)
        if spec.pool_distance:
            ls_c = data.trial_log_scale
            if shares_marker(spec, data):
                v[site.MARKER_SIDE_Z] = np.asarray(0.0)
            else:
                v[site.LOG_SCALE_MEAN_Z] = np.zeros(C)
            v[site.DISTANCE_SCATTER_REL] = np.asarray(0.01)
            v[site.DISTANCE_Z] = np.clip((ls_c[jt] - log_s) / 0.01, -3, 3)
        else:
            v[site.LOG_SCALE_Z] = np.zeros(J)
        if spec.pitch:
            v[site.PITCH_DEG] = np.zeros(C)
        if spec.drift:
            v[site.TAKEOFF_OFFSET_M] = np.full(C, 0.04)
        if spec.body != "none":
            v[site.BODY_PERSON_Z] = np.zeros(data.n_subjects)
            v[site.BODY_JUMP_Z] = np.zeros(J)
            loc, _ = body_block.takeoff_log_params(spec.body)
            v[site.BODY_TAKEOFF_M] = np.full(C, math.exp(loc))
        if body_block.has_apex_term(spec):
            v[site.BODY_APEX_PERSON_Z] = np.zeros(data.n_subjects)
            v[site.BODY_APEX_JUMP_Z] = np.zeros(J)
        if spec.drift and spec.pool_drift:
            v[site.DRIFT_MEAN_M] = np.zeros(data.n_subjects)
            v[site.DRIFT_SCATTER_M] = np.asarray(0.03)
            v[site.DRIFT_REL if self.for_sampling else site.DRIFT_Z] = np.zeros(J)
        elif spec.drift:
            v[site.DRIFT_M] = np.zeros(J)
        v[site.NOISE_PX] = np.array([np.median(data.init_noise_px[jt == c]) for c in range(C)])
        if spec.correlation == "ar1":
            v[site.NOISE_TAU_S] = np.full(C, 0.01)
        elif spec.correlation == "matern32":
            v[site.NOISE_LENGTH_S] = np.full(C, 0.05)
            v[site.NOISE_WHITE_PX] = 0.5 * v[site.NOISE_PX]
            if spec.octaves > 1:
                v[site.NOISE_OCTAVE_RATIO] = np.full(C, 0.5)
            # a start of the same RMS derivative as one octave of that SD and length
            r = v.get(site.NOISE_OCTAVE_RATIO, 0.0)
            sigma = v.pop(site.NOISE_PX) / np.asarray(octave_gain(r, spec.octaves))
            v.update(noise_coordinates(sigma, v[site.NOISE_LENGTH_S], r, octaves=spec.octaves))
            if spec.octaves > 1:  # the length is derived from the coordinates
                del v[site.NOISE_LENGTH_S]
        if spec.size_channel and data.has_size:
            # the marker's standing size in px, relative to the trial's mean (the model)
            v[site.MARKER_SIZE_Z] = np.zeros(C)
            v[site.SIZE_NOISE_PX] = np.full(C, 0.5)
        if data.jump_real is not None:  # padded jumps start at their mode, 0
            for k, x in v.items():
                if SITE_DIMS.get(k) == ["jump"]:
                    v[k] = np.where(data.jump_real, x, 0.0)
        # jnp, not numpy: the values are substituted into traced code
        return {k: jnp.asarray(x, dtype=float) for k, x in v.items()}
