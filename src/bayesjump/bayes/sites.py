"""Names of the model's sites, one constant each, and their dimensions (:data:`SITE_DIMS`).

The model (:mod:`bayesjump.bayes.model`), its initialiser, the runners and the result
tables all name a site through these constants, so a rename is one edit. No imports:
any module of ``bayes`` may import this one.
"""

from __future__ import annotations

__all__ = [
    "APEX_HEIGHT_M",
    "APEX_HEIGHT_PRIOR",
    "APEX_ROW_Z",
    "APEX_TIME_OFFSET_S",
    "APEX_TIME_Z",
    "BODY_APEX_JUMP_Z",
    "BODY_APEX_M",
    "BODY_APEX_PERSON_Z",
    "BODY_CURVATURE",
    "BODY_JUMP_Z",
    "BODY_PERSON_Z",
    "BODY_TAKEOFF_M",
    "DISTANCE_M",
    "DISTANCE_SCATTER_REL",
    "DISTANCE_TRIAL_M",
    "DISTANCE_Z",
    "DRIFT_M",
    "DRIFT_MEAN_M",
    "DRIFT_PRIOR",
    "DRIFT_REL",
    "DRIFT_SCATTER_M",
    "DRIFT_Z",
    "FOCAL_PX",
    "FOCAL_Z",
    "HEIGHT_M",
    "INNOVATION",
    "K_M_PER_PX",
    "LOG_SCALE",
    "LOG_SCALE_MEAN_Z",
    "LOG_SCALE_TRIAL",
    "LOG_SCALE_TRIAL_PRIOR",
    "LOG_SCALE_TRIAL_Z",
    "LOG_SCALE_Z",
    "MARKER_SIDE_M",
    "MARKER_SIDE_PRIOR",
    "MARKER_SIDE_Z",
    "MARKER_SIZE_Z",
    "NOISE_LENGTH_PRIOR",
    "NOISE_LENGTH_S",
    "NOISE_LOG_SD",
    "NOISE_LOG_SLOPE",
    "NOISE_OCTAVE_RATIO",
    "NOISE_PX",
    "NOISE_PX_PRIOR",
    "NOISE_QUIET_SPAN",
    "NOISE_TAU_S",
    "NOISE_WHITE_PX",
    "PITCH_DEG",
    "ROWS",
    "SITE_DIMS",
    "SIZE",
    "SIZE_NOISE_PX",
    "STANDING_ROW_PX",
    "STANDING_ROW_TRIAL_Z",
    "STANDING_ROW_Z",
    "STANDING_SCATTER_M",
    "STANDING_Z",
    "TAKEOFF_OFFSET_M",
    "TAKEOFF_WINDOW",
]

# camera and scale
FOCAL_Z = "focal_z"
FOCAL_PX = "focal_px"
PITCH_DEG = "pitch_deg"
LOG_SCALE_Z = "log_scale_z"
LOG_SCALE = "log_scale"
LOG_SCALE_MEAN_Z = "log_scale_mean_z"
LOG_SCALE_TRIAL_Z = "log_scale_trial_z"
LOG_SCALE_TRIAL = "log_scale_trial"
LOG_SCALE_TRIAL_PRIOR = "log_scale_trial_prior"
DISTANCE_Z = "distance_z"
DISTANCE_SCATTER_REL = "distance_scatter_rel"
DISTANCE_TRIAL_M = "distance_trial_m"
DISTANCE_M = "distance_m"
K_M_PER_PX = "k_m_per_px"
# standing
STANDING_ROW_Z = "standing_row_z"
STANDING_ROW_TRIAL_Z = "standing_row_trial_z"
STANDING_SCATTER_M = "standing_scatter_m"
STANDING_Z = "standing_z"
STANDING_ROW_PX = "standing_row_px"
# drift and take-off
DRIFT_MEAN_M = "drift_mean_m"
DRIFT_SCATTER_M = "drift_scatter_m"
DRIFT_REL = "drift_rel"
DRIFT_Z = "drift_z"
DRIFT_M = "drift_m"
DRIFT_PRIOR = "drift_prior"
TAKEOFF_OFFSET_M = "takeoff_offset_m"
TAKEOFF_WINDOW = "takeoff_window"
# apex
APEX_TIME_Z = "apex_time_z"
APEX_TIME_OFFSET_S = "apex_time_offset_s"
APEX_ROW_Z = "apex_row_z"
APEX_HEIGHT_M = "apex_height_m"
APEX_HEIGHT_PRIOR = "apex_height_prior"
HEIGHT_M = "height_m"
# noise
NOISE_PX = "noise_px"
NOISE_PX_PRIOR = "noise_px_prior"
NOISE_TAU_S = "noise_tau_s"
NOISE_LENGTH_S = "noise_length_s"
NOISE_LENGTH_PRIOR = "noise_length_prior"
NOISE_LOG_SLOPE = "noise_log_slope"
NOISE_LOG_SD = "noise_log_sd"
NOISE_WHITE_PX = "noise_white_px"
NOISE_OCTAVE_RATIO = "noise_octave_ratio"
NOISE_QUIET_SPAN = "noise_quiet_span"
# size channel
MARKER_SIDE_Z = "marker_side_z"
MARKER_SIZE_Z = "marker_size_z"
MARKER_SIDE_M = "marker_side_m"
MARKER_SIDE_PRIOR = "marker_side_prior"
SIZE_NOISE_PX = "size_noise_px"
# body block (bayesjump.bayes.body)
BODY_CURVATURE = "body_curvature"
"""Per jump: the tracked point's apparent-g deficit :math:`\\varepsilon_j`."""
BODY_PERSON_Z = "body_person_z"
BODY_JUMP_Z = "body_jump_z"
BODY_APEX_M = "body_apex_m"
"""Per jump: the point's highest position above the parabola's vertex :math:`a_j` (m)."""
BODY_APEX_PERSON_Z = "body_apex_person_z"
BODY_APEX_JUMP_Z = "body_apex_jump_z"
BODY_TAKEOFF_M = "body_takeoff_m"
"""Per trial: the tracked point's height above standing when the feet leave the ground."""
# the data
ROWS = "rows"
SIZE = "size"
INNOVATION = "innovation"

#: Dimensions of the sites (for ArviZ); sites not listed are scalars.
SITE_DIMS: dict[str, list[str]] = {
    FOCAL_Z: ["trial"],
    FOCAL_PX: ["trial"],
    PITCH_DEG: ["trial"],
    LOG_SCALE_TRIAL: ["trial"],
    DISTANCE_TRIAL_M: ["trial"],
    LOG_SCALE: ["jump"],
    DISTANCE_Z: ["jump"],
    APEX_TIME_OFFSET_S: ["jump"],
    APEX_TIME_Z: ["jump"],
    STANDING_ROW_Z: ["jump"],
    STANDING_ROW_TRIAL_Z: ["trial"],
    STANDING_Z: ["jump"],
    APEX_ROW_Z: ["jump"],
    LOG_SCALE_Z: ["jump"],
    LOG_SCALE_TRIAL_Z: ["trial"],
    LOG_SCALE_MEAN_Z: ["trial"],
    APEX_HEIGHT_M: ["jump"],
    DRIFT_MEAN_M: ["subject"],
    DRIFT_Z: ["jump"],
    DRIFT_M: ["jump"],
    NOISE_PX: ["trial"],
    NOISE_TAU_S: ["trial"],
    NOISE_LENGTH_S: ["trial"],
    NOISE_LOG_SD: ["trial"],
    NOISE_WHITE_PX: ["trial"],
    NOISE_OCTAVE_RATIO: ["trial"],
    MARKER_SIDE_M: ["trial"],
    MARKER_SIZE_Z: ["trial"],
    MARKER_SIDE_Z: [],
    NOISE_LOG_SLOPE: ["trial"],
    DRIFT_REL: ["jump"],
    TAKEOFF_OFFSET_M: ["trial"],
    SIZE_NOISE_PX: ["trial"],
    HEIGHT_M: ["jump"],
    DISTANCE_M: ["jump"],
    K_M_PER_PX: ["jump"],
    STANDING_ROW_PX: ["jump"],
    ROWS: ["jump", "frame"],
    SIZE: ["jump", "frame"],
    BODY_TAKEOFF_M: ["trial"],
    BODY_CURVATURE: ["jump"],
    BODY_PERSON_Z: ["subject"],
    BODY_JUMP_Z: ["jump"],
    BODY_APEX_M: ["jump"],
    BODY_APEX_PERSON_Z: ["subject"],
    BODY_APEX_JUMP_Z: ["jump"],
}
