"""Shared test configuration: hypothesis profiles, shared fixtures and the ``slow`` marker.

Hypothesis runs derandomized (a fixed seed per test) so that CI is deterministic; the examples
it finds are kept in ``.hypothesis/``. To hunt for new failing cases, run
``python -m pytest --hypothesis-profile=explore --hypothesis-seed=random``.

Layout (see CONTRIBUTING.md, "Tests layout"): ``tests/unit/`` holds fast, isolated tests of
one algorithm or module; ``tests/integration/`` the CLI, the demo, the built-in FE frame,
batch runs with services, the browser and end-to-end checks. Every test under
``tests/integration/`` is marked ``slow`` by ``tests/integration/conftest.py``; a slow test
under ``tests/unit/`` carries ``@pytest.mark.slow`` itself, or, in the modules listed in
:data:`SLOW_TESTS`, is marked from here. ``python -m pytest -m "not slow"`` is the fast subset
(under a minute); ``python -m pytest`` runs everything.
"""

from __future__ import annotations

import fnmatch
import warnings
from pathlib import Path

import pytest
from hypothesis import settings

from tests._helpers import DATA_DIR, REPO_ROOT, TESTS_DIR, shared_dir_candidates

settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, print_blob=True)
settings.load_profile("ci")

SLOW_TESTS: dict[str, tuple[str, ...]] = {
    "unit/test_numpydoc.py": (
        "test_numpydoc_clean_outside_the_pending_list",  # 2.7-7.8 s (imports every module)
    ),
    "unit/test_oma_refine.py": (
        "test_pipeline_with_refinement_reports_refined_and_unrefined_values",  # 3.1-4.4 s
        "test_refined_poles_reach_the_exact_truth_where_polymax_is_biased",  # 2.3 s
        "test_refinement_from_a_rough_start_and_with_ml_weights",  # 5.7 s
    ),
    "unit/test_oma_startup_imports.py": ("*",),  # 6.3 s (fresh interpreters)
    "unit/test_api_surface.py": (
        "test_oma_cli_path_does_not_import_scipy_signal",  # 1.2 s (a fresh interpreter)
        "test_oma_result_plot_stabilization_writes_a_png",  # 1.2 s (matplotlib)
    ),
    "unit/test_fem_assembly.py": (
        "test_native_assembly_equals_scikit_fem",  # 4.4 s (2 cases)
    ),
    "unit/test_fem_beam.py": (
        "test_free_free_timoshenko_beam_stubby",  # 7.3 s
        "test_timoshenko_reference_converges_and_tends_to_euler_bernoulli",  # 6.8 s
    ),
    "unit/test_fem_boundary.py": (
        "test_block_on_springs_bounce_and_yaw",  # 1.1 s (2 cases)
        "test_coupling_recovers_any_rigid_motion_of_the_patch",  # 0.5 s
        "test_distributed_springs_do_not_depend_on_the_mesh",  # 1.1 s
    ),
    "unit/test_fem_mesh_io.py": (
        "test_formats_round_trip_tet10",  # 13.2 s (4 cases)
        "test_gmsh_file_and_api_give_the_same_tet10_mesh",  # 11.0 s
    ),
    "unit/test_fem_plate.py": (
        "test_all_modes_in_a_band",  # 1.5 s
        "test_fv52_hard_form_converges_from_above_to_the_published_limit",  # 6.9 s
    ),
    "unit/test_fem_tracking.py": (
        "test_proportional_path_matches_the_closed_form",  # 1.5 s
    ),
    "unit/test_identify_era.py": (
        "test_overdamped_components_are_fitted_but_not_reported",  # 1.5 s (3 cases)
        "test_random_mode_sets_are_recovered_within_the_issue_bar",  # 3.9 s
        "test_vehicle_like_modes_with_heavy_damping_are_identified",  # 3.3 s (3 cases)
        "test_weak_low_frequency_modes_next_to_strong_bogie_modes",  # 4.5 s
        "test_era_stabilization_is_the_common_diagram",  # 2.1 s
    ),
    "unit/test_identify_vehicle_drop.py": ("*",),  # 2.3 s
    "unit/test_oma_accuracy.py": ("*",),  # 35.0 s
    "unit/test_oma_corpus.py": (
        "test_fdd_on_modes_three_percent_apart",  # 1.6 s (4 cases)
        "test_held_out_cases_meet_the_bars",  # 8.8 s (4 cases)
        "test_tuning_cases_meet_the_bars",  # 13.1 s (6 cases)
        "test_drifting_line_is_flagged_not_reported",  # 3.5 s (the module's records, once)
    ),
    "unit/test_oma_fdd.py": (
        "test_welch_of_the_simulated_sdof",  # 2.1 s
    ),
    "unit/test_oma_methods.py": (
        "test_efdd_finds_the_six_modes",  # 1.5 s
        "test_harmonic_is_flagged_not_reported",  # 3.1 s
        "test_manual_selection_and_bad_manual_frequency",  # 3.2 s
        "test_recording_and_array_inputs_agree_and_progress_is_reported",  # 2.1 s
        "test_stabilization_plot_is_a_png",  # 7.0 s
        "test_white_noise_gives_no_modes",  # 1.3 s
    ),
    "unit/test_oma_polymax.py": (
        "test_aberth_roots_equal_companion_eigenvalues",  # 4.1 s
    ),
    "unit/test_planning_chart.py": ("*",),  # 2.1 + 2.2 s (matplotlib)
    "unit/test_report_document.py": (
        "test_any_text_survives_the_page_exactly",  # 3.1 s
        "test_plotly_js_is_inlined_exactly_once",  # 0.5 s
    ),
    "unit/test_report_figures.py": (
        "test_mac_heatmap_png_is_a_png_of_the_requested_size",  # 2.0 s
        "test_mode_shape_frames_follow_the_harmonic_motion",  # 0.8 s
    ),
    # modules not yet ruff-formatted, edited in parallel: a decorator would need a reformat
    "unit/test_batch_inputs.py": (
        "test_full_windows_tile_the_record",  # 0.7 s
    ),
    "unit/test_dynamics_integrators.py": (
        "test_blocked_recurrence_equals_plain_loop",  # 1.5 s
        "test_integrators_converge_to_exact_reference_on_random_spd_systems",  # 1.1 s
    ),
    "unit/test_modal.py": (
        "test_mac_bounds_and_complex_scale_invariance",  # 1.1 s
    ),
    "unit/test_planning_criteria.py": (
        "test_eq10_windows_equal_per_mode_bands",  # 1.9 s
    ),
    "unit/test_planning_excitations.py": (
        "test_polygon_order_is_order_times_revolutions_per_second",  # 0.5 s
    ),
    "unit/test_planning_plan.py": (
        "test_conflict_ranges_are_exact",  # 1.6 s
    ),
    "unit/test_spectra.py": (
        "test_correlations_equal_direct_unbiased_sums",  # 0.8 s
        "test_peak_prominences_match_scipy_find_peaks",  # 3.7 s
    ),
    "unit/test_vehicle_drop_conditions.py": (
        "test_cli_height_02_warns_in_one_line_and_in_json",  # 0.6 s
        "test_condition_c_needs_the_axle_by_axle_drop",  # 0.6 s
        "test_each_condition_excites_its_target_motion",  # 4.1 s (2 cases)
        "test_wheel_lift_detected_at_the_papers_200_mm",  # 0.7 s
    ),
    "unit/test_vehicle_droptest.py": (
        "test_mem_reconstructs_state_and_energies_of_the_contributions",  # 3.2 s (4 cases)
        "test_response_is_linear_in_drop_height",  # 2.1 s
    ),
    "unit/test_vehicle_model.py": (
        "test_state_space_modes_consistent_for_random_vehicles",  # 0.7 s
    ),
    "unit/test_vehicle_motion_id.py": (
        "test_acceleration_peak_is_the_undamped_frequency",  # 0.7 s
        "test_per_motion_fft_gives_all_nine_rows_within_bars",  # 7.0 s (2 cases)
    ),
}
"""Slow tests of ``tests/unit/`` modules that carry no ``@pytest.mark.slow`` themselves: module
path (relative to ``tests/``) → test function names (``"*"``: every test of the module).
These modules were being edited in parallel work streams when the layout came in (OMA, FE,
report/identify), or are not yet ``ruff format``-clean so that a one-line decorator would
have meant reformatting the whole file. Prefer ``@pytest.mark.slow`` in the module; move an
entry there when the module is next edited. The times (comments) are the calls plus set-up,
summed over the cases, measured with ``--durations=0`` on the shared 2-core machine at a
load average of 10-16; a function was marked when one case took more than 0.5 s there."""


UNMARKED_SLOW_S = 1.0
"""A test not marked ``slow`` whose call takes longer than this (s) is named at the end of
the run, so that the fast subset stays fast as tests are added."""


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository clone (or worktree) these tests belong to."""
    return REPO_ROOT


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """``tests/data/``: the small test files kept in the repository."""
    return DATA_DIR


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """The shared test data folder (``../shared`` beside the clone), skipping when absent.

    Looked up in this order: ``RAILMODAL_SHARED_DIR`` (or the older ``RAILMODAL_SHARED``)
    when set, else ``shared/`` beside the clone, else, in a git worktree, ``shared/`` beside
    its main clone. The data are never copied into the repository.
    """
    candidates = shared_dir_candidates()
    for path in candidates:
        if path.is_dir():
            return path
    pytest.skip(
        "shared test data not found (looked in "
        + ", ".join(str(p) for p in candidates)
        + "; set RAILMODAL_SHARED_DIR)"
    )


def _slow_entry(item: pytest.Item) -> tuple[str, str] | None:
    """The :data:`SLOW_TESTS` key matching ``item``'s module and the item's function name."""
    try:
        module = item.path.relative_to(TESTS_DIR).as_posix()
    except ValueError:
        return None
    name = getattr(item, "originalname", item.name)
    for pattern in SLOW_TESTS:
        if fnmatch.fnmatch(module, pattern):
            return pattern, name
    return None


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark the tests listed in :data:`SLOW_TESTS` ``slow`` (before ``-m`` selects)."""
    seen: dict[str, set[str]] = {}
    for item in items:
        entry = _slow_entry(item)
        if entry is None:
            continue
        pattern, name = entry
        seen.setdefault(pattern, set()).add(name)
        names = SLOW_TESTS[pattern]
        if "*" in names or name in names:
            item.add_marker(pytest.mark.slow)
    for pattern, collected in seen.items():
        missing = set(SLOW_TESTS[pattern]) - collected - {"*"}
        if missing:
            warnings.warn(
                f"tests/conftest.py SLOW_TESTS names tests not in {pattern}: "
                + ", ".join(sorted(missing)),
                pytest.PytestWarning,
                stacklevel=1,
            )


_unmarked_slow: list[tuple[float, str]] = []


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    """Remember the calls of unmarked tests that took longer than :data:`UNMARKED_SLOW_S`."""
    if report.when == "call" and report.duration > UNMARKED_SLOW_S:
        if "slow" not in report.keywords:
            _unmarked_slow.append((report.duration, report.nodeid))


def pytest_terminal_summary(terminalreporter, exitstatus: int, config: pytest.Config) -> None:
    """Name the unmarked tests slower than :data:`UNMARKED_SLOW_S` (candidates for ``slow``)."""
    if not _unmarked_slow:
        return
    terminalreporter.section(f"tests not marked slow that took > {UNMARKED_SLOW_S:.1f} s")
    for seconds, nodeid in sorted(_unmarked_slow, reverse=True):
        terminalreporter.write_line(f"{seconds:7.2f} s  {nodeid}")
