"""The one compiled read-out a step is published from equals the simulator's own read-outs.

:meth:`Simulator.readout` (``core/readout.py``) gives every per-step number in one call;
the messages are patched from it. Each slot is checked, at every step of rides that reach
each branch (massless and heavy cable, the 3D model with a crosswind and a gust, devices
engaged, a pendulum), against the read-out the rest of the code uses: ``anchor_forces``,
``body_acceleration``, ``wind``, ``device_array``, ``tension``, ``brake_force``, the
world frame rebuilt here from the state's named properties (positions and velocities of the
trolley and the body, independent of ``readout.world_values``), and /tf's rider-in-trolley
pose composed back (with a rotation matrix) to the body's pose.
"""

import math
import sys

from conftest import scenario
from hypothesis import example, given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from slide_sim.core import devices as dev
from slide_sim.core import readout as ro
from slide_sim.core.run import Run


def _qmul(a, b):
    (ax, ay, az, aw), (bx, by, bz, bw) = a, b
    return np.array([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz])


def _rotate(q, v):
    # The rotation matrix of the unit quaternion q (x, y, z, w), applied to v.
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]) @ np.asarray(v)


RIDES = [
    ('zipline', {}),                       # massless, devices (eddy brake, arrestor)
    ('real_12mm_rope', {}),                # a cable with weight: the catenary solved
    ('paper_long_pendulum', {}),           # a swinging rider
    ('zipline', {'wind__speed': 8.0, 'wind__direction': 60.0, 'wind__gust': 'eog',
                 'wind__gust_time': 2.0}),  # the 3D model, massless
    ('real_12mm_rope', {'wind__speed': 6.0, 'wind__direction': 100.0}),  # 3D, heavy
]


@pytest.mark.timeout(300)
@pytest.mark.parametrize('name, extra', RIDES)
def test_every_slot_of_the_read_out_equals_the_simulator_s_own_read_outs(name, extra):
    run = Run(scenario(name, sim__duration=45.0, **extra))
    sim = run.sim
    engaged = steps = 0
    while True:
        out = sim.readout()
        upper, lower = sim.anchor_forces()
        assert out[ro.O_UPPER:ro.O_UPPER + 3].tolist() == upper.tolist(), run.t
        assert out[ro.O_LOWER:ro.O_LOWER + 3].tolist() == lower.tolist(), run.t
        assert out[ro.O_ACCEL:ro.O_ACCEL + 3].tolist() == sim.body_acceleration().tolist()
        assert tuple(out[ro.O_WIND:ro.O_WIND + 3].tolist()) == sim.wind()
        assert out[ro.O_TENSION] == sim.tension and out[ro.O_BRAKE] == sim.brake_force
        assert out[ro.O_ZERO] == 0.0
        readings = sim.device_array()
        for d in range(dev.N_DEV):
            o = ro.O_DEVICES + 3 * d
            assert out[o:o + 3].tolist() == [readings[d, dev.R_X], readings[d, dev.R_PD],
                                             readings[d, dev.R_FA]], (d, run.t)
        engaged += bool((readings[:, dev.R_X] > 0.0).any())
        # The world frame, from the named state: x = a, y lateral, z = -f.
        s = sim.state
        w = sim.state.world()
        lateral = sim.lateral
        assert w.trolley_position == (s.a, w.trolley_position[1], -s.f)
        assert w.trolley_velocity[0] == s.u and w.trolley_velocity[2] == -s.v
        if not lateral:
            assert w.body_position == pytest.approx((s.body_a, 0.0, -s.body_f), abs=1e-12)
            assert w.body_velocity == pytest.approx((s.body_u, 0.0, -s.body_v), abs=1e-12)
            assert w.body_angular_velocity == (0.0, -s.omega, 0.0)
            half = -0.5 * s.theta
            assert w.body_orientation == (0.0, math.sin(half), 0.0, math.cos(half))
        for q in (w.trolley_orientation, w.body_orientation):
            assert math.isclose(sum(c * c for c in q), 1.0, rel_tol=1e-14)
        # /tf's trolley -> rider: composed with the trolley's pose it gives the body's.
        t, q = np.array(w.trolley_position), np.array(w.trolley_orientation)
        local = out[ro.O_RIDER_POS:ro.O_RIDER_POS + 3]
        rel = out[ro.O_RIDER_Q:ro.O_RIDER_Q + 4]
        assert t + _rotate(q, local) == pytest.approx(w.body_position, abs=1e-9)
        assert _qmul(q, rel) == pytest.approx(w.body_orientation, abs=1e-12)
        assert out[:ro.N_WORLD].tolist() == [
            *w.trolley_position, *w.trolley_velocity, *w.trolley_orientation,
            *w.body_position, *w.body_velocity, *w.body_orientation,
            *w.body_angular_velocity, w.swing_angle, w.lateral_angle]
        steps += 1
        if run.done:
            break
        run.step()
    assert steps > 100
    assert sim.lateral == bool(extra)
    if name == 'zipline' and not extra:
        assert engaged > 0  # the device columns were read while a device worked


def test_the_trolley_is_pitched_along_the_path_tangent_perpendicular_to_the_cable_pull():
    # Independent of the code's formula: the path tangent at the trolley is perpendicular to
    # the massless cable's pull (the ellipse's normal), and points toward the lower support.
    run = Run(scenario('zipline', sim__duration=20.0))
    sim = run.sim
    checked = 0
    while not run.done:
        run.step()
        if run.k % 50:
            continue
        w = sim.state.world()
        qy, qw = w.trolley_orientation[1], w.trolley_orientation[3]
        pitch = 2.0 * math.atan2(qy, qw)          # about +y, nose down positive
        tangent = (math.cos(pitch), -math.sin(pitch))  # (x, z) of the body's x axis
        x, z = w.trolley_position[0], w.trolley_position[2]
        span, h = sim.span, sim.height_difference
        to_a = np.array([0.0 - x, 0.0 - z])
        to_b = np.array([span - x, -h - z])
        pull = to_a / np.linalg.norm(to_a) + to_b / np.linalg.norm(to_b)
        assert abs(np.dot(pull, tangent)) < 1e-9 * np.linalg.norm(pull) + 1e-12
        assert tangent[0] > 0.0
        checked += 1
    assert checked > 10


@settings(max_examples=3000, deadline=None)
@given(st.floats(-1e6, 1e6), st.floats(-1e6, 1e6))
@example(6.885115607845965e-305, 6.885115607845965e-305)  # once handed to numba's hypot
def test_the_compiled_hypot_gives_cpython_s_bits(a, b):
    # The path pitch is computed with it, so that the trolley's orientation keeps the bits
    # it had when it was computed in Python (recordings made before reproduce to the bit).
    # Where both are subnormal (below 2.2e-308, never a cable length) CPython's result
    # could not be matched bit for bit: within two of the smallest subnormals there.
    for x, y in ((a, b), (a * 1e-9, b)):
        if max(abs(x), abs(y)) >= sys.float_info.min or x == y == 0.0:
            assert ro.hypot(x, y) == math.hypot(x, y)
        else:
            assert abs(ro.hypot(x, y) - math.hypot(x, y)) <= 2 * 5e-324
