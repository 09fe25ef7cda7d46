"""Tracking noise from a real trajectory: amplitude and correlation in its quiet phases."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from bayesjump.errors import InputError, SegmentationError

__all__ = ["MIN_QUIET_FRAMES", "PilotNoise", "noise_stats", "pilot_noise"]

MIN_QUIET_FRAMES = 10
#: fractal f0 candidates (Hz) the pilot's correlation is matched against
BASE_HZ = (1.0, 2.0, 5.0, 10.0, 20.0)
#: below this lag-1 autocorrelation the noise is taken as white (Gaussian)
WHITE_LAG1 = 0.3


@dataclass(frozen=True)
class PilotNoise:
    """The simulator's noise settings that reproduce a pilot's quiet-phase statistics."""

    kind: str
    noise_px: float
    fractal_base_hz: float
    sd_px: float
    lag1: float
    corr_time_s: float
    fps: float
    n_windows: int
    n_frames: int

    def to_dict(self) -> dict:
        return asdict(self)

    def summary(self) -> str:
        return (
            f"{self.n_windows} quiet phase(s), {self.n_frames} frames: SD {self.sd_px:.2f} px, "
            f"lag-1 autocorrelation {self.lag1:.2f}, correlation time {1e3 * self.corr_time_s:.0f}"
            f" ms -> {self.kind} noise A = {self.noise_px:.2f} px"
            + (f", f0 = {self.fractal_base_hz:g} Hz" if self.kind == "fractal" else "")
        )


def noise_stats(windows, fps: float) -> tuple[float, float, float]:
    """Pooled SD about each window's mean, lag-1 autocorrelation, 1/e correlation time.

    ``windows`` is a list of 1-D arrays of rows (px), each a quiet phase.
    """
    res = [np.asarray(w, float) - np.mean(w) for w in windows if len(w) >= 3]
    ss = sum(float(np.sum(r * r)) for r in res)
    dof = sum(r.size - 1 for r in res)
    sd = math.sqrt(ss / dof) if dof > 0 else math.nan
    max_lag = max(1, min(r.size for r in res) // 2)
    acf = []
    for lag in range(1, max_lag + 1):
        num = sum(float(np.sum(r[:-lag] * r[lag:])) for r in res if r.size > lag)
        acf.append(num / ss if ss > 0 else 0.0)
    lag1 = acf[0]
    below = [i + 1 for i, a in enumerate(acf) if a < 1 / math.e]
    corr = (below[0] if below else max_lag) / fps
    return sd, lag1, corr


def _unit_stats(kind: str, base_hz: float, lengths, fps: float, *, n_rep: int = 200):
    """noise_stats of unit-amplitude simulated noise in windows of the pilot's lengths.

    One draw of ``n_rep`` traces as long as the longest window; each window length is
    cut from the start of every trace.
    """
    import jax

    from bayesjump.simulate.noise import pixel_noise

    n_max = int(max(lengths))
    t = np.arange(n_max) / fps
    z = pixel_noise(
        jax.random.key(12345),
        np.broadcast_to(t, (n_rep, n_max)),
        kind,
        np.ones(n_rep),
        duration_s=float(n_max / fps),
        fps=fps,
        base_hz=base_hz,
    )
    z = np.asarray(z)
    return noise_stats([z[r, :n] for r in range(n_rep) for n in set(lengths)], fps)


def pilot_noise(path: str | Path, *, g: float | None = None) -> PilotNoise:
    """Estimate the tracking noise of a real trajectory from its quiet standing phases.

    The quiet phases are the still stretches next to each jump that paper 000's
    algorithm (default protocol) uses as the standing level. The rows of each are
    taken about their mean; their pooled SD and autocorrelation are matched to the
    simulator's noise (:mod:`bayesjump.simulate.noise`): white (Gaussian) when the
    lag-1 autocorrelation is below :data:`WHITE_LAG1`, else fractal with the f0 of
    :data:`BASE_HZ` whose 1/e correlation time is nearest (in ratio); the amplitude A is the
    pilot's SD over the unit-amplitude noise's SD in windows of the same lengths.

    Raises
    ------
    InputError
        Unreadable file, no jump found, or no quiet phase of at least
        :data:`MIN_QUIET_FRAMES` frames.
    """
    from bayesjump.classic import ClassicConfig, analyze_trajectory
    from bayesjump.simulate.study import G_SITE
    from bayesjump.trajectory import read_trajectory

    traj = read_trajectory(path)
    msg = (
        "no quiet phase to measure the tracking noise on (a still stretch of at least "
        "0.3 s next to a jump); give a recording with a still pause before or after a jump"
    )
    try:
        results = analyze_trajectory(traj, g=g or G_SITE, config=ClassicConfig())
    except SegmentationError:
        raise InputError(msg, path=path) from None
    windows = []
    for r in results:
        idx = np.asarray(r.standing_idx, int)
        if idx.size:
            idx = idx[traj.valid[idx]]
        if idx.size >= MIN_QUIET_FRAMES:
            windows.append(traj.y_px[idx])
    if not windows:
        raise InputError(msg, path=path)
    dt = np.diff(traj.t_s)
    fps = float(1.0 / np.median(dt[dt > 0]))
    sd, lag1, corr = noise_stats(windows, fps)
    lengths = [len(w) for w in windows]
    if lag1 < WHITE_LAG1:
        kind, f0 = "gaussian", 5.0
        unit_sd = _unit_stats(kind, f0, lengths, fps)[0]
    else:
        kind = "fractal"
        cands = [(f, _unit_stats(kind, f, lengths, fps)) for f in BASE_HZ]
        # at 60-240 fps every f0 has a lag-1 autocorrelation near 1; the 1/e time tells
        f0, st = min(cands, key=lambda c: abs(math.log(max(c[1][2], 1e-9) / max(corr, 1e-9))))
        unit_sd = st[0]
    return PilotNoise(
        kind=kind,
        noise_px=float(sd / unit_sd),
        fractal_base_hz=float(f0),
        sd_px=sd,
        lag1=lag1,
        corr_time_s=corr,
        fps=fps,
        n_windows=len(windows),
        n_frames=int(sum(lengths)),
    )
