"""Tests of fracpin.simulation.sensors: seeded noise, quantization, delay, differenced velocity."""

from __future__ import annotations

import json

import numpy as np
import pytest

import fracpin as fp
from _sim_helpers import PD, planar_2link, sine_traj
from fracpin.simulation.sensors import Sensor
from fracpin.studies.experiment import prepare

DT = 1e-3


def _measure_line(sensor: Sensor, robot, q_of_t, n: int, v_of_t=None):
    """Feed ``n`` samples of a known motion; return the measured (q, v) rows."""
    nv = robot.nv
    v_of_t = v_of_t or (lambda t: np.zeros(nv))
    sensor.reset(robot, q_of_t(0.0), v_of_t(0.0), DT)
    rows = [sensor.measure(q_of_t(k * DT), v_of_t(k * DT)) for k in range(n)]
    return np.array([r.q for r in rows]), np.array([r.v for r in rows])


def test_ideal_sensor_passes_the_state_through():
    """Sensor() returns the true state unchanged (and copies)."""
    robot = fp.load_robot("ur5")
    sensor = Sensor()
    assert sensor.is_ideal
    q, v = robot.random_configuration(0), np.arange(6.0)
    sensor.reset(robot, q, v, DT)
    measured = sensor.measure(q, v)
    np.testing.assert_array_equal(measured.q, q)
    np.testing.assert_array_equal(measured.v, v)
    measured.q[:] = 0.0
    np.testing.assert_array_equal(sensor.measure(q, v).q, q)


def test_noise_has_the_given_standard_deviation_and_is_seeded():
    """Gaussian noise of sigma_q, sigma_v per joint; the same seed repeats it, another does not."""
    robot = fp.load_robot("ur5")
    q = robot.neutral()
    sigma_q = np.array([1e-4, 2e-4, 3e-4, 4e-4, 5e-4, 6e-4])
    sensor = Sensor(noise_q=sigma_q, noise_v=1e-3, seed=7)
    qs, vs = _measure_line(sensor, robot, lambda t: q, 4000)
    np.testing.assert_allclose(qs.std(axis=0), sigma_q, rtol=0.05)
    np.testing.assert_allclose(vs.std(axis=0), 1e-3, rtol=0.05)
    assert np.abs(qs.mean(axis=0)).max() < 4 * sigma_q.max() / np.sqrt(4000)
    again, _ = _measure_line(sensor, robot, lambda t: q, 4000)
    np.testing.assert_array_equal(qs, again)  # reset restarts the noise
    other, _ = _measure_line(Sensor(noise_q=sigma_q, seed=8), robot, lambda t: q, 10)
    assert not np.array_equal(qs[:10], other)


def test_quantization_rounds_to_the_encoder_counts():
    """Positions are whole multiples of the resolution, within half a count of the truth."""
    robot = fp.load_robot("ur5")
    step = 2 * np.pi / 2**14
    sensor = Sensor(quantization=step)
    motion = lambda t: np.full(6, 0.3) + 0.5 * np.sin(t)  # noqa: E731
    qs, _ = _measure_line(sensor, robot, motion, 500)
    counts = qs / step
    np.testing.assert_allclose(counts, np.round(counts), rtol=0, atol=1e-9)
    truth = np.array([motion(k * DT) for k in range(500)])
    assert np.abs(qs - truth).max() <= 0.5 * step + 1e-15


def test_quantization_of_continuous_joints_counts_the_angle():
    """On kinova's continuous joints the angle is quantized and (cos, sin) stays unit."""
    robot = fp.load_robot("kinova")
    step = 1e-2
    sensor = Sensor(quantization=step)
    q = robot.integrate(robot.neutral(), np.full(robot.nv, 2.0001))
    sensor.reset(robot, q, np.zeros(robot.nv), DT)
    measured = sensor.measure(q, np.zeros(robot.nv)).q
    angles = robot.difference(robot.neutral(), measured)
    np.testing.assert_allclose(angles / step, np.round(angles / step), atol=1e-9)
    np.testing.assert_allclose(angles, 2.0, atol=0.5 * step + 1e-12)


def test_delay_returns_the_measurement_of_k_samples_ago():
    """delay=k: sample n gets the measurement of sample n - k (the first one before that)."""
    robot = fp.load_robot("ur5")
    motion = lambda t: np.full(6, t)  # noqa: E731
    qs, _ = _measure_line(Sensor(delay=3), robot, motion, 10)
    expected = np.array([np.full(6, max(k - 3, 0) * DT) for k in range(10)])
    np.testing.assert_allclose(qs, expected, rtol=0, atol=1e-15)


def test_differentiated_velocity_is_the_backward_difference():
    """velocity='differentiated': (q_k - q_{k-1})/dt, exact on a ramp, zero at the first sample."""
    robot = fp.load_robot("kinova")  # continuous joints: differences on the manifold
    rate = np.linspace(-3.0, 3.0, robot.nv)
    q0 = robot.integrate(robot.neutral(), np.full(robot.nv, 3.1))  # crosses +-pi
    motion = lambda t: robot.integrate(q0, rate * t)  # noqa: E731
    _, vs = _measure_line(Sensor(velocity="differentiated"), robot, motion, 50)
    np.testing.assert_array_equal(vs[0], np.zeros(robot.nv))
    np.testing.assert_allclose(vs[1:], np.tile(rate, (49, 1)), rtol=0, atol=1e-9)


def test_seeded_sensor_gives_bit_identical_runs():
    """Two closed-loop runs with the same seeded noisy, delayed sensor are bit-identical."""
    sensor = Sensor(noise_q=1e-4, noise_v=1e-3, delay=2, quantization=1e-5, seed=3)
    runs = [
        fp.simulate(planar_2link(), PD(2), sine_traj, 0.3, DT, sensor=sensor, progress=False)
        for _ in range(2)
    ]
    for field in ("q", "v", "tau"):
        np.testing.assert_array_equal(getattr(runs[0], field), getattr(runs[1], field))
    np.testing.assert_array_equal(runs[0].extras["q_measured"], runs[1].extras["q_measured"])
    assert not np.array_equal(runs[0].extras["q_measured"], runs[0].q)
    assert runs[0].metadata["sensor"] == json.loads(json.dumps(sensor.describe()))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"delay": -1}, "delay"),
        ({"delay": 1.5}, "delay"),
        ({"noise_q": -1e-3}, "noise_q"),
        ({"noise_v": [[1e-3]]}, "noise_v"),
        ({"quantization": 0.0}, "quantization"),
        ({"velocity": "estimated"}, "velocity"),
        ({"velocity": "differentiated", "noise_v": 1e-3}, "noise_v"),
        ({"seed": -2}, "seed"),
    ],
)
def test_bad_settings_are_named(kwargs, name):
    """Each bad setting raises a ParameterError naming the argument."""
    with pytest.raises(fp.ParameterError) as info:
        Sensor(**kwargs)
    assert info.value.name == name


def test_wrong_size_and_measure_before_reset():
    """Per-joint values of the wrong size fail at reset; measure before reset is refused."""
    robot = fp.load_robot("ur5")
    with pytest.raises(fp.ParameterError, match="reset"):
        Sensor().measure(robot.neutral(), np.zeros(6))
    with pytest.raises(fp.DimensionError):
        Sensor(noise_q=[1e-3, 1e-3]).reset(robot, robot.neutral(), np.zeros(6), DT)


@pytest.mark.slow
def test_known_delay_recovers_the_estimate_without_delay():
    """A delay of 1 or 2 samples known to the controller: theta is the no-delay one to 0.05 %.

    2-link, 5 s at 1 kHz; filters paired with the right torque (the state as measured for
    tracking): more than ten times closer than not compensated; with the state predicted
    for tracking too (predict_state=True), also within 0.05 %.
    """
    setup = prepare(fp.load_robot("planar_2link"), dt=DT, seed=0, maxiter=10)
    c = setup.controller

    def estimate(delay: int, known: int, predict: bool = False) -> np.ndarray:
        ctrl = fp.CompositeAdaptiveController(
            setup.model, c.Lambda, c.KD, c.Gamma, c.lam_f, alpha=1.0, dt=DT,
            gain="least_squares", forgetting=2.0, parametrization=c.parametrization,
            theta0=setup.theta0, delay=known, predict_state=predict,
        )  # fmt: skip
        result = fp.simulate(
            setup.model, ctrl, setup.trajectory, 5.0, DT, plant=setup.plant, q0=setup.q0,
            sensor=Sensor(delay=delay), progress=False,
        )  # fmt: skip
        return result.theta[-1]

    reference = estimate(0, 0)
    for delay in (1, 2):
        compensated = np.linalg.norm(estimate(delay, delay) - reference)
        assert compensated < 5e-4 * np.linalg.norm(reference)
        assert np.linalg.norm(estimate(delay, 0) - reference) > 10 * compensated
        predicted = np.linalg.norm(estimate(delay, delay, predict=True) - reference)
        assert predicted < 5e-4 * np.linalg.norm(reference)
