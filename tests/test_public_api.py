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
    "bayesjump.bayes": """BayesModel Diagnostics FitResult InferenceConfig JumpInput ModelSpec
        StudyData TrialInfo build_study_data list_models load_model_spec run_map run_nuts
        run_svi""",
    "bayesjump.body": "POINTS BodyPrior FlightFit body_dir body_term fit_flight load_body_prior",
    "bayesjump.manifest": """SETTING_COLUMNS BadTrial ManifestRow bad_trials_error is_manifest
        read_manifest read_trials""",
    "bayesjump.errors": """BayesJumpError ConfigError FitError InputError ModelSpecError
        SegmentationError TrackingError""",
    "bayesjump.gravity": """DEFAULT_ALTITUDE_M DEFAULT_LATITUDE_DEG FREE_AIR_GRADIENT G_EQUATOR
        G_RANGE G_STANDARD gravity gravity_with_source resolve_gravity trial_gravity""",
    "bayesjump.jumptable": """JUMP_COLUMNS LEADING_COLUMNS column_order format_jump_table
        read_jump_table seen_columns write_jump_table""",
    "bayesjump.trajectory": """META_ALIASES META_FOCAL META_FPS META_G META_IMAGE_H META_IMAGE_W
        META_SOURCE META_SUBJECT META_TRACKER META_TRIAL META_VFOV OPTIONAL_COLUMNS
        REQUIRED_COLUMNS Trajectory canonical_meta check_timestamps format_trajectory
        image_size_px meta_float parse_trajectory read_trajectory write_trajectory""",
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


def test_every_package_and_public_module_says_what_it_exports():
    """Each subpackage and each public top-level module of ``bayesjump`` has ``__all__``."""
    from pathlib import Path

    src = Path(importlib.import_module("bayesjump").__file__).parent
    units = [p.parent.name for p in src.glob("*/__init__.py")]
    units += [p.stem for p in src.glob("*.py") if not p.stem.startswith("_")]
    missing = [
        u for u in units if not hasattr(importlib.import_module(f"bayesjump.{u}"), "__all__")
    ]
    assert not missing, f"no __all__ in {missing}"
