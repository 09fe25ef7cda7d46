"""Small synthetic studies with known truth: the model's inputs, frame by frame.

Built on the tests' one hand-written core (``tests/helpers.py``: the ballistic
:class:`~helpers.Flight` and the pitched pinhole camera), independent of the code under
test; the noise (white or AR(1)) and the least-squares start are written here.
"""

from __future__ import annotations

import math

import numpy as np

from bayesjump.bayes.data import JumpInput, TrialInfo

from helpers import Flight, G, pinhole_row_px, pinhole_size_px

W, H = 1080, 1920
F = (H / 2) / math.tan(math.radians(63.0) / 2)  # 1566.6 px, paper 001's phone


def row(Y, Z, *, f=F, pitch_deg=0.0):
    return pinhole_row_px(Y, Z, focal_px=f, cy_px=H / 2, pitch_deg=pitch_deg)


def ar1(rng, n, dt, sigma, tau):
    e = np.zeros(n)
    rho = math.exp(-dt / tau) if tau > 0 else 0.0
    for i in range(n):
        prev = e[i - 1] if i else 0.0
        e[i] = (
            rho * prev + sigma * math.sqrt(1 - rho**2) * rng.standard_normal()
            if i
            else (sigma * rng.standard_normal())
        )
    return e


def ls_init(t_st, y_st, t_fl, y_fl, g=G):
    """Paper 000's least-squares answer (independent: numpy.polyfit + mean)."""
    a, b, c = np.polyfit(t_fl, y_fl, 2)
    t_apex = -b / (2 * a)
    apex = c - b * b / (4 * a)
    y0 = float(np.mean(y_st))
    k = g / (2 * a)
    resid = np.polyval([a, b, c], t_fl) - y_fl
    return dict(
        t_apex_s=float(t_apex),
        standing_row_px=y0,
        height_m=float(k * (y0 - apex)),
        k_m_per_px=float(k),
        rmse_px=float(np.sqrt(np.mean(resid**2))),
    )


def make_study(
    *,
    n_subjects=2,
    n_jumps=3,
    distance_m=2.5,
    distance_sd_m=0.0,
    pitch_deg=0.0,
    drift_mean_m=0.0,
    drift_sd_m=0.0,
    noise_px=1.0,
    tau_s=0.0,
    fps=240.0,
    camera_height_m=1.0,
    side_m=0.1,
    size_noise_px=0.0,
    with_size=False,
    rng,
):
    """Jumps and trials of a small study, and the true heights (same order as the jumps)."""
    dt = 1.0 / fps
    jumps, trials, truth = [], [], []
    for s in range(n_subjects):
        subj, trial = f"S{s + 1}", "T1"
        trials.append(TrialInfo(subj, trial, G, W, H, F))
        Ys = 0.95 + 0.1 * rng.random()
        for j in range(n_jumps):
            h = 0.2 + 0.2 * rng.random()
            d = distance_m + distance_sd_m * rng.standard_normal()
            dd = drift_mean_m + drift_sd_m * rng.standard_normal()
            T = 2 * math.sqrt(2 * h / G)
            t_apex = 3.0 + 0.001 * rng.random()
            fl = Flight(t_apex, Ys, h, takeoff_offset_m=0.03)
            # 1 s of standing, ending 0.6 s before take-off
            t_st = np.arange(t_apex - T / 2 - 1.6, t_apex - T / 2 - 0.6, dt)
            # free fall: the frames whose CoM is above standing + 3 cm (feet extended)
            t_all = np.arange(t_apex - T / 2, t_apex + T / 2, dt)
            Yf = fl.Y_m(t_all)
            keep = Yf > fl.takeoff_Y_m
            t_fl = t_all[keep]
            Y_fl = Yf[keep]
            Z_fl = d + dd * ((t_fl - t_apex) / T + 0.5)
            Z_st = np.full(t_st.size, d)
            y_st = row(np.full(t_st.size, Ys - camera_height_m), Z_st, pitch_deg=pitch_deg)
            y_fl = row(Y_fl - camera_height_m, Z_fl, pitch_deg=pitch_deg)
            n_st, n_fl = t_st.size, t_fl.size
            if tau_s > 0:
                y_st = y_st + ar1(rng, n_st, dt, noise_px, tau_s)
                y_fl = y_fl + ar1(rng, n_fl, dt, noise_px, tau_s)
            else:
                y_st = y_st + noise_px * rng.standard_normal(n_st)
                y_fl = y_fl + noise_px * rng.standard_normal(n_fl)
            sz = None
            if with_size:
                cam = dict(side_m=side_m, focal_px=F, pitch_deg=pitch_deg)
                s_st = pinhole_size_px(Ys - camera_height_m, Z_st, **cam)
                s_st = s_st + size_noise_px * rng.standard_normal(n_st)
                s_fl = pinhole_size_px(Y_fl - camera_height_m, Z_fl, **cam)
                s_fl = s_fl + size_noise_px * rng.standard_normal(n_fl)
                sz = (s_st, s_fl)
            init = ls_init(t_st, y_st, t_fl, y_fl)
            jumps.append(
                JumpInput(
                    subject=subj,
                    trial=trial,
                    jump=j + 1,
                    t_stand_s=t_st,
                    y_stand_px=y_st,
                    t_flight_s=t_fl,
                    y_flight_px=y_fl,
                    size_stand_px=None if sz is None else sz[0],
                    size_flight_px=None if sz is None else sz[1],
                    **init,
                    extra={"t_apex_true_s": t_apex, "drift_true_m": dd, "distance_true_m": d},
                )
            )
            truth.append(h)
    return jumps, trials, np.array(truth)
