"""The public API, frozen: each package's ``__all__`` as written here.

A change to a public name is a change to users' code; it should be made on purpose, here
and in the docs, not as a side effect. Every listed name must also resolve.
"""

import importlib

import pytest

PUBLIC = {
    "bayesjump.classic": """ClassicConfig JumpResult PROTOCOLS Parabola amplitude_px
        analyze_trajectory find_jumps fit_parabola flight_time_height_m free_fall_indices
        jump_height_m quiet_window scale_m_per_px standing_level still_stretch""",
    "bayesjump.track": """ArucoTracker DEFAULT_DICTIONARY DICTIONARIES Detection FaceTracker
        PoseTracker TRACKER_NAMES pose_available
        Frame OverlayJump VIDEO_SUFFIXES VideoInfo VideoReader VideoWriter load_face_detector
        looks_like_video make_tracker marker_centre track_video write_overlay""",
    "bayesjump.plots": """bland_altman_figure jump_check_figure plot_heights plot_trajectory
        roc_figure save_figure sweep_figure""",
    "bayesjump.camera": """CameraSpec META_KEYS camera_frame distort focal_from_vfov
        metres_per_px project undistort unproject""",
    "bayesjump.checks": """CHECK_COLUMNS DISCREPANCIES JumpCheck ParabolaPosterior
        check_flights check_jump check_rows check_session check_trajectory_jumps
        discrepancies fit_parabola_ar1 pareto_k ppc standing_noise""",
    "bayesjump.agreement": """BlandAltman ICCResult bland_altman differences icc
        icc_two_methods markdown_table read_paired_table summarize""",
    "bayesjump.reference": """ForceJump ForceRecord MarkerData MarkerJump analyze_force
        body_weight flight_threshold marker_jump_heights read_c3d read_force read_markers
        read_trc read_vicon_trajectories tare_offset""",
    "bayesjump.design": """FACTORS DesignResult Factor PilotNoise apply_factor default_study
        loa_ci_halfwidth parse_vary pilot_noise point_metrics run_design subjects_needed
        variance_decomposition write_design""",
    "bayesjump.report": """DesignDir FitDir RUN_INFO is_design_dir read_design_dir
        read_fit_dir render_design_report render_fit_report run_info write_report
        write_run_info""",
}


@pytest.mark.parametrize("name", sorted(PUBLIC))
def test_public_names_are_the_frozen_ones(name):
    mod = importlib.import_module(name)
    assert sorted(mod.__all__) == sorted(PUBLIC[name].split()), (
        f"{name}.__all__ changed: update tests/test_public_api.py and the docs on purpose"
    )
    missing = [n for n in mod.__all__ if not hasattr(mod, n)]
    assert not missing, f"{name}.__all__ lists names it does not define: {missing}"


def test_simulate_lists_what_it_exports():
    mod = importlib.import_module("bayesjump.simulate")
    assert {"StudyConfig", "Perturbations", "simulate_study", "simulate_trial"} <= set(mod.__all__)
    assert all(hasattr(mod, n) for n in mod.__all__)
