"""The generative model of a study's pixel rows, in NumPyro.

Layering: this is one of the modules where numpyro is imported (with ``infer``); it uses
``bayesjump.camera.project`` for the projection and nothing above ``bayes``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
import numpyro
import numpyro.distributions as dist

import bayesjump._jax  # noqa: F401  (x64 and the compile cache before any array)
from bayesjump.bayes import body as body_block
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
from bayesjump.bayes.spec import PRIORS, ModelSpec, Prior

__all__ = [
    "APEX_ROW_SD_PX",
    "NOISE_NEIGHBOURS",
    "SITE_DIMS",
    "BayesModel",
    "jump_model",
    "matern32_conditional",
    "matern32_from_lags",
    "noise_coordinates",
    "octave_gain",
    "octave_sd_gain",
    "predict_rows",
    "quiet_span_log_density",
    "shares_marker",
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

#: Dimensions of the sites (for ArviZ); sites not listed are scalars.
SITE_DIMS: dict[str, list[str]] = {
    "focal_z": ["trial"],
    "focal_px": ["trial"],
    "pitch_deg": ["trial"],
    "log_scale_trial": ["trial"],
    "distance_trial_m": ["trial"],
    "log_scale": ["jump"],
    "distance_z": ["jump"],
    "apex_time_offset_s": ["jump"],
    "apex_time_z": ["jump"],
    "standing_row_z": ["jump"],
    "standing_row_trial_z": ["trial"],
    "standing_z": ["jump"],
    "apex_row_z": ["jump"],
    "log_scale_z": ["jump"],
    "log_scale_trial_z": ["trial"],
    "log_scale_mean_z": ["trial"],
    "apex_height_m": ["jump"],
    "drift_mean_m": ["subject"],
    "drift_z": ["jump"],
    "drift_m": ["jump"],
    "noise_px": ["trial"],
    "noise_tau_s": ["trial"],
    "noise_length_s": ["trial"],
    "noise_log_sd": ["trial"],
    "noise_white_px": ["trial"],
    "noise_octave_ratio": ["trial"],
    "marker_side_m": ["trial"],
    "marker_size_z": ["trial"],
    "marker_side_z": [],
    "noise_log_slope": ["trial"],
    "drift_rel": ["jump"],
    "takeoff_offset_m": ["trial"],
    "size_noise_px": ["trial"],
    "height_m": ["jump"],
    "distance_m": ["jump"],
    "k_m_per_px": ["jump"],
    "standing_row_px": ["jump"],
    "rows": ["jump", "frame"],
    "size": ["jump", "frame"],
    **body_block.SITE_DIMS,
}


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


def _scaled(name: str, p: Prior, unit, shape: tuple[int, ...], centre=0.0):
    """Sample ``centre + unit * z`` with the normal prior ``p`` on the result (exact).

    ``unit`` is a rough posterior SD (the least-squares standard error), so the sampler
    sees a posterior of scale ~1 in ``z``: NUTS then needs few leapfrog steps.
    """
    z = numpyro.sample(
        name + "_z", dist.Normal((p.loc - centre) / unit, p.scale / unit).to_event(len(shape))
    )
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

    References
    ----------
    P. Webering et al. (paper 000); the perturbation study (paper 001).
    """
    J, C, S = data.n_jumps, data.n_trials, data.n_subjects
    jt = jnp.asarray(data.jump_trial)
    H = jnp.asarray(data.image_h_px)
    f_ref, f_loc, f_sd = focal_prior(spec, data)
    focal_z = numpyro.sample("focal_z", dist.Normal(0.0, 1.0).expand((C,)).to_event(1))
    log_f = jnp.log(f_ref) + f_loc + f_sd * focal_z
    focal = numpyro.deterministic("focal_px", jnp.exp(log_f))

    # Scale f/d: its prior is the distance prior moved by log f (exact for lognormal d).
    pd = spec.prior("distance_m")
    n_c = jnp.asarray(data.trial_n_jumps)
    # one marker for the whole study: its side is one unknown, shared by the trials
    shared_marker = shares_marker(spec, data)
    log_side = None
    if spec.pool_distance:
        # trial centre and unit: mean and pooled SE of the jumps' least-squares log scale
        ls0_c, unit_c = jnp.asarray(data.trial_log_scale), jnp.asarray(data.trial_se_log_scale)
        dz = numpyro.sample("distance_z", dist.Normal(0.0, 1.0).expand((J,)).to_event(1))
        sd_d = _sample("distance_scatter_rel", spec)
        prior_c = dist.Normal(log_f - pd.loc, pd.scale)  # of the trial's log scale
        if observed:
            # The rows pin down the trial's *mean jump* log scale, not log_s_c: with
            # log_s_c sampled, the mean of the jumps' offsets and log_s_c trade off along
            # a ridge (66 jumps: posterior correlation matrix of condition ~2500). The
            # sampler moves the mean jump log scale (unit Jacobian given the offsets).
            if shared_marker:
                mean_ls, log_jac, log_side = _shared_marker_scales(data, ls0_c, unit_c)
            else:
                zm = numpyro.sample("log_scale_mean_z", _flat((C,)))
                mean_ls, log_jac = ls0_c + unit_c * zm, jnp.sum(jnp.log(unit_c))
            dz_mean = jnp.zeros(C).at[jt].add(dz) / n_c
            log_s_c = numpyro.deterministic("log_scale_trial", mean_ls + sd_d * dz_mean)
            numpyro.factor("log_scale_trial_prior", jnp.sum(prior_c.log_prob(log_s_c)) + log_jac)
        else:
            z = numpyro.sample(
                "log_scale_trial_z",
                dist.Normal((prior_c.loc - ls0_c) / unit_c, pd.scale / unit_c).to_event(1),
            )
            log_s_c = numpyro.deterministic("log_scale_trial", ls0_c + unit_c * z)
        numpyro.deterministic("distance_trial_m", jnp.exp(log_f - log_s_c))
        log_s = log_s_c[jt] - sd_d * dz
    else:
        ls0 = jnp.log(jnp.asarray(data.init_scale_px_per_m))
        unit = jnp.asarray(data.se_log_scale)
        z = numpyro.sample(
            "log_scale_z",
            dist.Normal((log_f[jt] - pd.loc - ls0) / unit, pd.scale / unit).to_event(1),
        )
        log_s = numpyro.deterministic("log_scale", ls0 + unit * z)
    f_j = focal[jt]
    d_j = numpyro.deterministic("distance_m", f_j * jnp.exp(-log_s))
    numpyro.deterministic("k_m_per_px", jnp.exp(-log_s))

    pitch = _sample("pitch_deg", spec, (C,)) if spec.pitch else jnp.zeros(C)
    pitch_j = pitch[jt]

    ta = numpyro.deterministic(
        "apex_time_offset_s",
        _scaled("apex_time", spec.prior("apex_time_offset_s"), jnp.asarray(data.se_t_apex_s), (J,)),
    )
    if spec.pool_standing:
        r0, u = _pooled_standing_rows(data, spec, focal, pitch, d_j)
    else:
        r0 = jnp.asarray(data.init_standing_row_px) + _scaled(
            "standing_row",
            spec.prior("standing_row_offset_px"),
            jnp.asarray(data.se_standing_row_px),
            (J,),
        )
        u = None  # the standing height follows from the row (below)
    r0 = numpyro.deterministic("standing_row_px", r0)
    if spec.drift and spec.pool_drift:
        mu = _sample("drift_mean_m", spec, (S,))
        sd = _sample("drift_scatter_m", spec)
        subj = jnp.asarray(data.trial_subject)[jt]
        if for_sampling and observed:
            # centred, and relative to the jump's distance: the rows and sizes pin down
            # drift / distance, so focal length (hence distance) moves freely past it
            rel = numpyro.sample("drift_rel", _flat((J,)))
            drift = numpyro.deterministic("drift_m", d_j * rel)
            numpyro.factor(
                "drift_prior",
                jnp.sum(dist.Normal(mu[subj], sd).log_prob(drift) + jnp.log(d_j)),
            )
        else:
            # a centred drift lets the MAP run into the funnel (scatter -> 0)
            z = numpyro.sample("drift_z", dist.Normal(0.0, 1.0).expand((J,)).to_event(1))
            drift = numpyro.deterministic("drift_m", mu[subj] + sd * z)
    elif spec.drift:
        drift = _sample("drift_m", spec, (J,))
    else:
        drift = jnp.zeros(J)

    eps = body_block.body_curvature(data, spec)  # zeros without the body term
    # The apex: the sampler moves its row (nearly uncorrelated with the scale), the height
    # follows; the height prior is applied with the Jacobian of that change of variables.
    # Forward (prior) sampling draws the height itself.
    H_j, a_j = H[jt], jnp.deg2rad(pitch_j)
    if u is None:  # the standing CoM height relative to the camera
        u = d_j * jnp.tan(jnp.arctan((H_j / 2.0 - r0) / f_j) + a_j)
    z_apex = d_j + 0.5 * drift
    p_h = spec.prior("apex_height_m")
    if observed:
        r_apex = jnp.asarray(data.init_apex_row_px) + _scaled(
            "apex_row", Prior("normal", 0.0, APEX_ROW_SD_PX), jnp.asarray(data.se_apex_row_px), (J,)
        )
        x = (H_j / 2.0 - r_apex) / f_j
        phi = jnp.arctan(x) + a_j
        h = z_apex * jnp.tan(phi) - u
        log_jac = jnp.log(z_apex) - 2.0 * jnp.log(jnp.cos(phi)) - jnp.log(f_j) - jnp.log1p(x * x)
        h_safe = jnp.maximum(h, 1e-6)
        lp = _prior(p_h, True, ()).log_prob(h_safe)
        numpyro.factor(
            "apex_height_prior", jnp.sum(jnp.where(h > 1e-6, lp, -1e3 * (1.0 - h)) + log_jac)
        )
        numpyro.deterministic("apex_height_m", h)
    else:
        h = _sample("apex_height_m", spec, (J,))
    numpyro.deterministic("height_m", h)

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
        ratio = _sample("noise_octave_ratio", spec, (C,)) if spec.octaves > 1 else 0.0
        if observed:
            slope = numpyro.sample("noise_log_slope", _flat((C,)))
            gain = octave_gain(ratio, spec.octaves)
            if spec.octaves > 1:
                log_sd = numpyro.sample("noise_log_sd", _flat((C,)))
                sigma = jnp.exp(log_sd) / octave_sd_gain(ratio, spec.octaves)
                length = numpyro.deterministic("noise_length_s", sigma * gain * jnp.exp(-slope))
                numpyro.factor(
                    "noise_length_prior", _log_prior_of_log(spec, "noise_length_s", length)
                )
            else:
                length = _sample("noise_length_s", spec, (C,))
                sigma = jnp.exp(slope) * length / gain
            sigma = numpyro.deterministic("noise_px", sigma)
            numpyro.factor("noise_px_prior", _log_prior_of_log(spec, "noise_px", sigma))
        else:  # forward sampling: the same prior, drawn directly
            length = _sample("noise_length_s", spec, (C,))
            sigma = _sample("noise_px", spec, (C,))
        white = _sample("noise_white_px", spec, (C,))
    else:
        sigma = _sample("noise_px", spec, (C,))
        tau = _sample("noise_tau_s", spec, (C,)) if spec.correlation == "ar1" else None
    if observed and (length is not None or tau is not None):
        numpyro.factor(
            "noise_quiet_span",
            jnp.sum(quiet_span_log_density(data, length if tau is None else tau)),
        )

    # The drift runs over the time in the air, which starts when the CoM is already
    # above standing (heel rise): an unknown, positive take-off offset per trial.
    h_to = _sample("takeoff_offset_m", spec, (C,))[jt] if spec.drift else jnp.zeros(J)
    if spec.drift:
        numpyro.factor(
            "takeoff_window",
            jnp.sum(takeoff_window_log_density(data, h, ta, h_to, g_scale=1.0 - eps)),
        )
    rows, zc = predict_rows(
        data,
        focal=f_j,
        pitch_deg=pitch_j,
        distance_m=d_j,
        standing_row_px=r0,
        apex_height_m=h,
        apex_time_offset_s=ta,
        drift_m=drift,
        takeoff_offset_m=h_to,
        g_scale=1.0 - eps,
    )

    # Each residual given the one or two before it (zero weights across a break).
    dt = jnp.asarray(data.dt_s)
    if spec.correlation == "matern32":
        # per lag pattern (a few per study), then looked up by every frame: one gather
        pt = jnp.asarray(data.pattern_trial)
        w_p, sd_p = matern32_from_lags(
            data.lag_pattern_s,
            sigma[pt],
            length[pt],
            white[pt],
            ratio[pt] if spec.octaves > 1 else 0.0,
            octaves=spec.octaves,
        )
        # the barrier keeps XLA from fusing the weights' arithmetic into the stack and
        # the gather below, which recomputed it for every output
        w_p, sd_p = jax.lax.optimization_barrier((w_p, sd_p))
        table = jnp.stack([*w_p, sd_p], axis=-1)[jnp.asarray(data.frame_pattern)]
        w, innov_sd = [table[..., a] for a in range(len(w_p))], table[..., -1]
    elif spec.correlation == "ar1":
        rho = jnp.exp(-dt / tau[jt][:, None])
        w, innov_sd = [rho], sigma[jt][:, None] * jnp.sqrt(1.0 - rho * rho)
    else:
        w, innov_sd = [], sigma[jt][:, None] * jnp.ones_like(rows)
    mask = jnp.asarray(data.mask)
    if observed:
        y = jnp.asarray(data.y_px)
        # materialised: fused into the shifts below, the rows were computed once per
        # neighbour
        r = jax.lax.optimization_barrier(y - rows)
        loc = rows + sum((wa * shift_frames(r, a + 1, 0.0) for a, wa in enumerate(w)), 0.0)
        numpyro.sample("rows", innovation_dist(spec, loc, innov_sd).mask(mask), obs=y)
    else:
        e = numpyro.sample("innovation", innovation_dist(spec, 0.0, 1.0).expand((J, rows.shape[1])))
        m = max(len(w), 1)
        wm = jnp.stack(w or [jnp.zeros_like(rows)], axis=-1)  # (J, N, m)

        def step(prev, xs):  # prev: the last m residuals, newest first, (J, m)
            w_i, sd_i, e_i = xs
            cur = jnp.sum(w_i * prev, axis=-1) + sd_i * e_i
            return jnp.concatenate([cur[:, None], prev[:, :-1]], axis=1), cur

        xs = (jnp.swapaxes(wm, 0, 1), innov_sd.T, e.T)
        _, r = jax.lax.scan(step, jnp.zeros((J, m)), xs)
        numpyro.deterministic("rows", rows + r.T)

    if spec.size_channel and data.has_size:
        # The sizes pin down focal x side / distance = side x scale at the standing spot
        # far better than the side: the sampler moves the log of that size in pixels.
        log_s_ref = jnp.zeros(C).at[jt].add(log_s) / n_c
        ls_stand = jnp.asarray(data.log_size_stand_px)  # from the data, once
        centre = jnp.where(jnp.isfinite(ls_stand), jnp.nan_to_num(ls_stand), log_s_ref - 2.3)
        if observed and shared_marker:
            side = numpyro.deterministic("marker_side_m", jnp.full(C, jnp.exp(log_side)))
            numpyro.factor("marker_side_prior", _log_prior_of_log(spec, "marker_side_m", side[0]))
        elif observed:
            side = numpyro.deterministic(
                "marker_side_m",
                jnp.exp(centre + 0.01 * numpyro.sample("marker_size_z", _flat((C,))) - log_s_ref),
            )
            numpyro.factor("marker_side_prior", _log_prior_of_log(spec, "marker_side_m", side))
        elif shared_marker:
            side = jnp.full(C, _sample("marker_side_m", spec))
        else:
            side = _sample("marker_side_m", spec, (C,))
        size_sd = _sample("size_noise_px", spec, (C,))
        size_pred = f_j[:, None] * side[jt][:, None] / zc
        smask = jnp.asarray(data.size_mask)
        sd_full = size_sd[jt][:, None] * jnp.ones_like(size_pred)
        if observed:
            numpyro.sample(
                "size",
                dist.Normal(size_pred, sd_full).mask(smask),
                obs=jnp.where(smask, jnp.asarray(data.size_px), size_pred),
            )
        else:
            numpyro.sample("size", dist.Normal(size_pred, sd_full))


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
    log_side = jnp.asarray(data.marker_log_side) + unit * numpyro.sample("marker_side_z", _flat(()))
    q = numpyro.sample("marker_size_z", _flat((data.n_trials,)))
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
    r_c = centre + _scaled("standing_row_trial", spec.prior("standing_row_offset_px"), unit, (C,))
    d_c = jnp.zeros(C).at[jt].add(d_j) / n_c
    a_c = jnp.deg2rad(pitch_deg)
    u_c = d_c * jnp.tan(jnp.arctan((H / 2.0 - r_c) / focal) + a_c)
    sd_u = _sample("standing_scatter_m", spec)
    z = numpyro.sample("standing_z", dist.Normal(0.0, 1.0).expand((data.n_jumps,)).to_event(1))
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
            "focal_z": np.zeros(C),
            "apex_time_z": np.zeros(J),
            "apex_row_z": np.zeros(J),
        }
        if spec.pool_standing:
            # every jump's standing offset from its trial's mean classic row, in metres
            r_c = data.trial_standing_row_px
            v["standing_row_trial_z"] = np.zeros(C)
            v["standing_scatter_m"] = np.asarray(0.002)
            dev_m = (r_c[jt] - data.init_standing_row_px) / data.init_scale_px_per_m
            v["standing_z"] = np.clip(dev_m / 0.002, -3, 3)
        else:
            v["standing_row_z"] = np.zeros(J)
        if spec.pool_distance:
            ls_c = data.trial_log_scale
            if shares_marker(spec, data):
                v["marker_side_z"] = np.asarray(0.0)
            else:
                v["log_scale_mean_z"] = np.zeros(C)
            v["distance_scatter_rel"] = np.asarray(0.01)
            v["distance_z"] = np.clip((ls_c[jt] - log_s) / 0.01, -3, 3)
        else:
            v["log_scale_z"] = np.zeros(J)
        if spec.pitch:
            v["pitch_deg"] = np.zeros(C)
        if spec.drift:
            v["takeoff_offset_m"] = np.full(C, 0.04 if spec.body == "none" else 0.12)
        if spec.body != "none":
            v["body_person_z"] = np.zeros(data.n_subjects)
            v["body_jump_z"] = np.zeros(J)
        if spec.drift and spec.pool_drift:
            v["drift_mean_m"] = np.zeros(data.n_subjects)
            v["drift_scatter_m"] = np.asarray(0.03)
            v["drift_rel" if self.for_sampling else "drift_z"] = np.zeros(J)
        elif spec.drift:
            v["drift_m"] = np.zeros(J)
        v["noise_px"] = np.array([np.median(data.init_noise_px[jt == c]) for c in range(C)])
        if spec.correlation == "ar1":
            v["noise_tau_s"] = np.full(C, 0.01)
        elif spec.correlation == "matern32":
            v["noise_length_s"] = np.full(C, 0.05)
            v["noise_white_px"] = 0.5 * v["noise_px"]
            if spec.octaves > 1:
                v["noise_octave_ratio"] = np.full(C, 0.5)
            # a start of the same RMS derivative as one octave of that SD and length
            r = v.get("noise_octave_ratio", 0.0)
            sigma = v.pop("noise_px") / np.asarray(octave_gain(r, spec.octaves))
            v.update(noise_coordinates(sigma, v["noise_length_s"], r, octaves=spec.octaves))
            if spec.octaves > 1:  # the length is derived from the coordinates
                del v["noise_length_s"]
        if spec.size_channel and data.has_size:
            # the marker's standing size in px, relative to the trial's mean (the model)
            v["marker_size_z"] = np.zeros(C)
            v["size_noise_px"] = np.full(C, 0.5)
        # jnp, not numpy: the values are substituted into traced code
        return {k: jnp.asarray(x, dtype=float) for k, x in v.items()}
