"""Average-linkage (UPGMA) hierarchical clustering and flat clusters cut at a distance.

The automatic mode selection (:mod:`railmodal.oma.selection`) clusters the stable poles of
the stabilization diagram. This module holds the two steps it needs, in numpy alone, so that
the command line does not import ``scipy.cluster`` (which pulls in ``scipy.spatial``, about
0.1 s of start-up):

* :func:`average_linkage` — agglomerative clustering where the distance between two clusters
  is the mean of the distances between their members, built with the nearest-neighbour-chain
  algorithm (Müllner, "Modern hierarchical, agglomerative clustering algorithms",
  arXiv:1109.2378, 2011, Fig. 4), and the Lance–Williams update
  ``d(i, x ∪ y) = (|x| d(i, x) + |y| d(i, y)) / (|x| + |y|)``;
* :func:`flat_clusters` — the clusters whose cophenetic distance stays within a threshold.

The output follows the linkage-matrix convention of ``scipy.cluster.hierarchy`` (rows
``[left, right, height, size]`` sorted by height, cluster ``n + k`` formed at row ``k``,
``left < right``) and the same tie-breaking, so the merges, heights and flat-cluster labels
are those of ``hierarchy.linkage(..., method="average")`` and
``hierarchy.fcluster(..., criterion="distance")``; the tests compare the two.
"""

from __future__ import annotations

import numpy as np


def average_linkage(distances: np.ndarray) -> np.ndarray:
    """Average-linkage (UPGMA) hierarchy of ``n`` points from their distance matrix.

    Parameters
    ----------
    distances : numpy.ndarray
        Square ``(n, n)`` matrix of pairwise distances (dimensionless, ≥ 0, finite), n ≥ 2;
        only the part above the diagonal is read.

    Returns
    -------
    numpy.ndarray
        ``(n − 1, 4)`` linkage matrix: row ``k`` merges clusters ``left < right`` (indices
        below ``n`` are points, ``n + j`` is the cluster made at row ``j``) at ``height`` (the
        mean distance between their members) into a cluster of ``size`` points; rows sorted
        by height (stable).

    Raises
    ------
    ValueError
        If the matrix is not square with n ≥ 2 or holds non-finite values.
    """
    upper = np.asarray(distances, dtype=float)
    if upper.ndim != 2 or upper.shape[0] != upper.shape[1] or upper.shape[0] < 2:
        raise ValueError(f"expected a square distance matrix of n ≥ 2 points, got {upper.shape}")
    n = upper.shape[0]
    upper = np.triu(upper, 1)
    if not np.all(np.isfinite(upper)):
        raise ValueError("the distance matrix must hold only finite values")
    # working matrix: inf on the diagonal and for merged-away clusters, so a row's argmin is
    # its nearest active neighbour (the first one on ties)
    work = upper + upper.T
    np.fill_diagonal(work, np.inf)
    size = [1.0] * n
    first_active = 0
    merges: list[tuple[int, int, float, float]] = []
    chain: list[int] = []
    for _ in range(n - 1):
        if not chain:
            while size[first_active] == 0.0:
                first_active += 1
            chain.append(first_active)
        while True:
            x = chain[-1]
            row = work[x]
            y = int(row.argmin())
            nearest = float(row[y])
            if len(chain) > 1:
                previous = chain[-2]
                if row[previous] <= nearest:  # prefer the previous link: no cycles
                    y, nearest = previous, float(row[previous])
                    break
            chain.append(y)
        del chain[-2:]
        x, y = min(x, y), max(x, y)
        n_x, n_y = size[x], size[y]
        merges.append((x, y, nearest, n_x + n_y))
        # cluster y becomes x ∪ y and x is dropped: its column turns inf (its row is never
        # read again); the diagonal stays inf (inf · size + finite = inf)
        size[x] = 0.0
        size[y] = n_x + n_y
        updated = (n_x * work[x] + n_y * work[y]) / (n_x + n_y)
        work[y] = updated
        work[:, y] = updated
        work[:, x] = np.inf
    table = np.array(merges)
    table = table[np.argsort(table[:, 2], kind="stable")]
    return _relabel(table, n)


def _relabel(merges: np.ndarray, n: int) -> np.ndarray:
    """Rename the points of each merge to the clusters they belong to, in row order."""
    parent = list(range(2 * n - 1))
    size = [1.0] * (2 * n - 1)

    def root(node: int) -> int:
        top = node
        while parent[top] != top:
            top = parent[top]
        while parent[node] != top:  # path compression
            parent[node], node = top, parent[node]
        return top

    out = merges.copy()
    for k, (left, right) in enumerate(merges[:, :2].astype(int).tolist()):
        first, second = root(left), root(right)
        new = n + k
        parent[first] = parent[second] = new
        size[new] = size[first] + size[second]
        out[k, 0], out[k, 1] = min(first, second), max(first, second)
        out[k, 3] = size[new]
    return out


def flat_clusters(linkage: np.ndarray, threshold: float) -> np.ndarray:
    """Flat clusters of a hierarchy: members joined within a cophenetic distance.

    Two points share a cluster when the highest merge on the path between them (their
    cophenetic distance) is at most ``threshold``. Labels are numbered from 1 in the order of
    a depth-first walk from the root (merged children before point children, left before
    right), as ``scipy.cluster.hierarchy.fcluster(..., criterion="distance")`` numbers them.

    Parameters
    ----------
    linkage : numpy.ndarray
        ``(n − 1, 4)`` linkage matrix from :func:`average_linkage`.
    threshold : float
        Largest cophenetic distance within a cluster (same unit as the distances).

    Returns
    -------
    numpy.ndarray
        ``(n,)`` integer cluster label of each point, from 1.
    """
    tree = np.asarray(linkage, dtype=float)
    n = tree.shape[0] + 1
    children = tree[:, :2].astype(int).tolist()
    highest = tree[:, 2].tolist()  # highest merge within each cluster
    for k in range(n - 1):
        for child in children[k]:
            if child >= n:
                highest[k] = max(highest[k], highest[child - n])
    labels = np.zeros(n, dtype=int)
    count = 0
    # depth-first walk; a stack entry is (row, inside a cluster already, children pushed)
    stack: list[tuple[int, bool, bool]] = [(n - 2, False, False)]
    while stack:
        row, inside, expanded = stack.pop()
        if not expanded:
            if not inside and highest[row] <= threshold:
                count += 1
                inside = True
            stack.append((row, inside, True))
            for child in reversed(children[row]):
                if child >= n:
                    stack.append((child - n, inside, False))
            continue
        for child in children[row]:
            if child < n:
                if not inside:
                    count += 1
                labels[child] = count
    return labels
