"""Identification on the simulated drop of a 12-DOF vertical vehicle model.

A rough Manchester-benchmark-like vehicle (carbody, two bogie frames and an equipment box,
each in bounce, pitch and roll; equipment mounts *assumed*) is dropped 20 mm under the
paper's four wheel sets, simulated with Wilson-θ at 1 ms for 10 s, and "measured" by 13
accelerometers (5 carbody sections × 2 sides, one off-centre point per bogie frame and
on the equipment). The truth is the eigen solution; a mode counts as excited when its
share of the initial modal energy is at least 5 % (the issue's criterion, with the energy
of each damped mode's contribution to the initial state instead of the full MEM).
"""

from __future__ import annotations

import numpy as np
import pytest

from railmodal.dynamics import wilson_theta
from railmodal.identify import identify_free_decay

N_DOF = 12


def _point_row(body: int, x: float, y: float) -> np.ndarray:
    """Vertical displacement of body point (x forward, y left; m): z + x·θ + y·φ."""
    row = np.zeros(N_DOF)
    row[3 * body : 3 * body + 3] = [1.0, x, y]
    return row


def vehicle():
    """M, C, K (DOFs: carbody, bogie 1, bogie 2, equipment × (z, pitch, roll)), the wheel
    rows of the primary springs (8 × 12, axle 1 left/right … axle 4), k1 and sensors."""
    mass = np.diag([32000, 1.97e6, 56800, 2615, 1476, 1722, 2615, 1476, 1722,
                    2000, 1102, 435.0])
    stiffness = np.zeros((N_DOF, N_DOF))
    damping = np.zeros((N_DOF, N_DOF))
    k2, c2, k1, c1 = 0.43e6, 20e3, 1.22e6, 4e3
    ke, ce = 1.97e6, 3.14e3  # assumed: about 10 Hz, 5 % equipment bounce
    wheels = []
    for bogie, x_bogie in enumerate([9.5, -9.5]):
        for y in (1.0, -1.0):
            b = _point_row(0, x_bogie, y) - _point_row(1 + bogie, 0.0, y)
            stiffness += k2 * np.outer(b, b)
            damping += c2 * np.outer(b, b)
        for x_axle in (1.28, -1.28):
            for y in (1.0, -1.0):
                b = _point_row(1 + bogie, x_axle, y)
                stiffness += k1 * np.outer(b, b)
                damping += c1 * np.outer(b, b)
                wheels.append(b)
    for x_mount in (1.0, -1.0):
        for y in (0.6, -0.6):
            b = _point_row(3, x_mount, y) - _point_row(0, 2.0 + x_mount, y)
            stiffness += ke * np.outer(b, b)
            damping += ce * np.outer(b, b)
    sensors = [_point_row(0, x, y) for x in (9.5, 4.75, 0.0, -4.75, -9.5) for y in (1.3, -1.3)]
    sensors += [_point_row(1, 1.28, 1.0), _point_row(2, 1.28, 1.0), _point_row(3, 1.0, 0.6)]
    return mass, damping, stiffness, np.array(wheels), k1, np.array(sensors)


def excited_modes(mass, damping, stiffness, x0, threshold=0.05):
    """(damped frequency Hz, damping ratio, share) of modes with ≥ threshold of the
    initial energy."""
    n = mass.shape[0]
    state = np.block([[np.zeros((n, n)), np.eye(n)],
                      [-np.linalg.solve(mass, stiffness), -np.linalg.solve(mass, damping)]])
    eigenvalues, vectors = np.linalg.eig(state)
    amplitudes = np.linalg.solve(vectors, x0)
    modes = []
    for i in np.flatnonzero(eigenvalues.imag > 0):
        part = 2 * np.real(vectors[:, i] * amplitudes[i])
        q, qd = part[:n], part[n:]
        modes.append((eigenvalues[i], 0.5 * qd @ mass @ qd + 0.5 * q @ stiffness @ q))
    total = sum(e for _, e in modes)
    return [(p.imag / (2 * np.pi), -p.real / abs(p), e / total) for p, e in modes
            if e / total >= threshold]


CONDITIONS = {"a": range(8), "b": [0, 1], "c": [0, 1, 2, 3], "d": [1, 3, 5, 7]}


@pytest.mark.parametrize("condition", sorted(CONDITIONS))
def test_every_mode_excited_with_5_percent_energy_is_identified(condition):
    mass, damping, stiffness, wheels, k1, sensors = vehicle()
    drop = np.zeros(8)
    drop[list(CONDITIONS[condition])] = -0.02  # m
    # about the equilibrium after the drop, the vehicle starts displaced and at rest
    shift = np.linalg.solve(stiffness, k1 * wheels.T @ drop)
    response = wilson_theta(mass, damping, stiffness, None, 1e-3, u0=-shift, n_steps=10_000)
    accelerations = response.acceleration @ sensors.T
    result = identify_free_decay(accelerations.T, 1000.0, fmax_hz=20.0)
    excited = excited_modes(mass, damping, stiffness, np.concatenate([-shift, np.zeros(12)]))
    assert excited
    found = result.parametric.damped_frequencies_hz
    for damped_hz, zeta, share in excited:
        mode = result.parametric[int(np.argmin(np.abs(found - damped_hz)))]
        assert abs(mode.damped_frequency_hz / damped_hz - 1) < 0.005, (damped_hz, share, mode)
        assert abs(mode.damping_ratio / zeta - 1) < 0.10, (zeta, share, mode)
