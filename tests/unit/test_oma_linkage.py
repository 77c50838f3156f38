"""The numpy average linkage and flat clusters against ``scipy.cluster.hierarchy``."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.cluster import hierarchy
from scipy.spatial.distance import pdist, squareform

from railmodal.oma._linkage import average_linkage, flat_clusters


def _scipy(dist: np.ndarray, thresholds) -> tuple[np.ndarray, list[np.ndarray]]:
    tree = hierarchy.linkage(squareform(dist, checks=False), method="average")
    return tree, [hierarchy.fcluster(tree, t, criterion="distance") for t in thresholds]


def _check(dist: np.ndarray) -> None:
    heights = np.unique(dist[np.triu_indices(dist.shape[0], 1)])
    thresholds = [0.0, *np.quantile(heights, [0.1, 0.3, 0.5, 0.9]), heights.max() + 1.0]
    tree = average_linkage(dist)
    expected_tree, expected_labels = _scipy(dist, thresholds)
    np.testing.assert_array_equal(tree[:, [0, 1, 3]], expected_tree[:, [0, 1, 3]])
    np.testing.assert_allclose(tree[:, 2], expected_tree[:, 2], rtol=1e-14, atol=0)
    for threshold, expected in zip(thresholds, expected_labels, strict=True):
        np.testing.assert_array_equal(flat_clusters(tree, threshold), expected)
    # the labels also follow from the scipy tree itself (no dependence on rounding)
    for threshold, expected in zip(thresholds, expected_labels, strict=True):
        np.testing.assert_array_equal(flat_clusters(expected_tree, threshold), expected)


@settings(max_examples=60, deadline=None)
@given(
    n_points=st.integers(2, 60),
    n_dims=st.integers(1, 4),
    seed=st.integers(0, 100_000),
)
def test_continuous_distances_match_scipy(n_points, n_dims, seed):
    points = np.random.default_rng(seed).standard_normal((n_points, n_dims))
    _check(squareform(pdist(points)))


@settings(max_examples=60, deadline=None)
@given(
    n_points=st.integers(2, 40),
    levels=st.integers(1, 5),
    seed=st.integers(0, 100_000),
)
def test_tied_and_zero_distances_match_scipy(n_points, levels, seed):
    """Few distinct distances (many ties) and duplicate points (zero distances)."""
    rng = np.random.default_rng(seed)
    points = rng.integers(0, levels + 1, size=(n_points, 2)).astype(float)
    _check(squareform(pdist(points, "cityblock")))


def test_pole_like_clusters_match_scipy():
    """Groups of near-identical points at several scales, as poles over model orders."""
    rng = np.random.default_rng(7)
    centres = rng.uniform(1, 50, size=8)
    points = np.concatenate([c + 1e-3 * c * rng.standard_normal(30) for c in centres])
    dist = np.abs(points[:, None] - points[None, :]) / (0.5 * (points[:, None] + points[None, :]))
    _check(dist)


def test_two_points_and_a_hand_worked_hierarchy():
    # 0 and 1 at 1; {0,1} to 2 at the mean (4 + 6)/2 = 5
    dist = np.array([[0.0, 1.0, 4.0], [1.0, 0.0, 6.0], [4.0, 6.0, 0.0]])
    tree = average_linkage(dist)
    np.testing.assert_array_equal(tree, [[0, 1, 1.0, 2], [2, 3, 5.0, 3]])
    np.testing.assert_array_equal(flat_clusters(tree, 1.0), [1, 1, 2])
    np.testing.assert_array_equal(flat_clusters(tree, 0.5), [1, 2, 3])
    np.testing.assert_array_equal(flat_clusters(tree, 5.0), [1, 1, 1])
    np.testing.assert_array_equal(
        average_linkage(np.array([[0.0, 2.0], [2.0, 0.0]])), [[0, 1, 2.0, 2]]
    )


@pytest.mark.parametrize(
    "bad",
    [np.zeros((1, 1)), np.zeros((2, 3)), np.array([[0.0, np.nan], [np.nan, 0.0]])],
)
def test_bad_matrices_raise(bad):
    with pytest.raises(ValueError, match="distance matrix"):
        average_linkage(bad)
