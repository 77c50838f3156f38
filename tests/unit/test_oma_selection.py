"""Automatic selection (:mod:`railmodal.oma.selection`) on constructed stabilization diagrams.

Truth: the diagrams are built from known pole columns (frequency, damping, shape per model
order), so the modes the selection must return are known exactly.
"""

from __future__ import annotations

import numpy as np

from railmodal.oma.poles import PoleSet
from railmodal.oma.selection import select_modes
from railmodal.oma.stabilization import stabilization_diagram


def _diagram(columns, n_orders=30, doublet_orders=(), seed=0):
    """Poles of ``columns`` = [(f_hz, zeta, shape)] at every order, with small scatter."""
    rng = np.random.default_rng(seed)
    orders, poles, shapes = [], [], []
    for order in range(1, n_orders + 1):
        for f, zeta, shape in columns:
            copies = 2 if order in doublet_orders and f == columns[0][0] else 1
            for _ in range(copies):
                fk = f * (1 + 2e-5 * rng.standard_normal())
                zk = zeta * (1 + 0.01 * rng.standard_normal())
                wn = 2 * np.pi * fk
                poles.append(complex(-zk * wn, wn * np.sqrt(1 - zk**2)))
                shapes.append(shape + 1e-3 * rng.standard_normal(shape.size))
                orders.append(order)
    shapes = np.array(shapes, dtype=complex)
    shapes /= np.linalg.norm(shapes, axis=1, keepdims=True)
    pole_set = PoleSet(
        np.array(orders), np.array(poles), np.zeros((len(poles), 0), complex), shapes, "constructed"
    )
    return stabilization_diagram(pole_set)


def test_close_pair_with_alike_shapes_is_split_by_the_two_poles_per_order():
    # 0.45 % apart, shapes with MAC 0.989: the clustering distance alone merges them into one
    # mode at 10.014 Hz (measured with the split disabled)
    shape_a = np.array([1.0, 0.9, 0.2, 0.1])
    shape_b = np.array([1.0, 0.9, 0.35, 0.1])
    result = select_modes(_diagram([(10.0, 0.01, shape_a), (10.045, 0.012, shape_b)]))
    found = np.array([m.frequency_hz for m in result.modes])
    assert found.size == 2, found
    np.testing.assert_allclose(found, [10.0, 10.045], rtol=2e-5)
    np.testing.assert_allclose([m.damping_ratio for m in result.modes], [0.01, 0.012], rtol=0.02)


def test_one_column_is_not_split_even_with_doublets_at_a_few_orders():
    shape = np.array([1.0, -0.5, 0.3, 0.8])
    result = select_modes(_diagram([(25.0, 0.02, shape)], doublet_orders=(5, 9, 17)))
    assert len(result.modes) == 1
    assert abs(result.modes[0].frequency_hz - 25.0) / 25.0 < 1e-4
