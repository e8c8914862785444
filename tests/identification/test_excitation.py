"""Tests for fracpin.identification.excitation."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import fracpin as fp
from fracpin.errors import ExcitationWarning, FracpinWarning, ParameterError, TrajectoryError
from fracpin.identification.excitation import (
    check_excitation,
    optimize_excitation,
    stacked_regressor,
)
from fracpin.robots.chain import chain_urdf
from fracpin.trajectories import Cosine, FourierSeries, JointLimits, check_limits


@pytest.fixture(scope="module")
def ur5():
    return fp.load_robot("ur5")


@pytest.fixture(scope="module")
def ur5_excitation(ur5):
    return optimize_excitation(ur5, harmonics=3, base_frequency=0.25, samples=40, maxiter=8, seed=0)


def test_optimised_condition_is_lower_than_start(ur5_excitation):
    """SLSQP lowers the condition number of the stacked base regressor below its start."""
    res = ur5_excitation
    assert np.isfinite(res.condition)
    assert res.condition < res.initial_condition


def test_optimised_respects_every_limit_at_every_sample(ur5, ur5_excitation):
    """Position, velocity and acceleration stay within the limits at dense samples."""
    res = ur5_excitation
    lim = res.limits
    t = np.linspace(0.0, 2 * res.series.period, 4001)
    q, v, a = res.series(t)
    assert np.all(q >= lim.lower - 1e-9)
    assert np.all(q <= lim.upper + 1e-9)
    assert np.all(np.abs(v) <= lim.velocity + 1e-9)
    assert np.all(np.abs(a) <= lim.acceleration + 1e-9)
    # the URDF's own limits hold too (the optimiser used 90% of them)
    assert np.all(q >= ur5.lower_limits - 1e-9)
    assert np.all(np.abs(v) <= ur5.velocity_limits + 1e-9)
    check_limits(res.series, lim, duration=res.series.period)


def test_optimised_starts_and_ends_at_rest(ur5_excitation):
    """The excitation is at rest at t = 0 and at the end of each period."""
    series = ur5_excitation.series
    for t in (0.0, series.period):
        _, v, a = series(t)
        np.testing.assert_allclose(v, 0.0, atol=1e-10)
        np.testing.assert_allclose(a, 0.0, atol=1e-9)


def test_condition_matches_stacked_regressor(ur5, ur5_excitation):
    """The reported condition number is that of the stacked base regressor."""
    res = ur5_excitation
    Y = stacked_regressor(ur5, res.trajectory, res.sample_times)
    assert Y.shape == (res.sample_times.size * ur5.nv, fp.BaseParameters(ur5).dim)
    assert np.linalg.cond(Y) == pytest.approx(res.condition, rel=1e-6)


def test_same_seed_same_trajectory(ur5):
    """Two runs with the same seed return the same coefficients."""
    kw = {"harmonics": 2, "base_frequency": 0.25, "samples": 20, "maxiter": 3}
    a = optimize_excitation(ur5, seed=5, **kw)
    b = optimize_excitation(ur5, seed=5, **kw)
    np.testing.assert_array_equal(a.series.a, b.series.a)
    np.testing.assert_array_equal(a.series.offset, b.series.offset)


def test_continuous_joints_return_configurations():
    """For kinova (continuous joints) the trajectory returns nq-sized configurations."""
    robot = fp.load_robot("kinova")
    res = optimize_excitation(robot, harmonics=2, base_frequency=0.25, samples=20, maxiter=3)
    q, v, a = res.trajectory(0.3)
    assert q.shape == (robot.nq,)
    assert v.shape == a.shape == (robot.nv,)
    angles = res.series(0.3)[0]
    np.testing.assert_allclose(robot.difference(robot.neutral(), q), angles, atol=1e-12)


def test_rank_deficient_trajectory_warns(ur5):
    """A trajectory moving a single joint leaves most directions unexcited: ExcitationWarning."""
    amp = np.zeros(6)
    amp[1] = 0.3
    traj = Cosine(amplitude=amp, frequency=0.5)
    with pytest.warns(ExcitationWarning, match="condition number") as record:
        report = check_excitation(ur5, traj, samples=50)
    assert report.rank < report.dim
    assert report.unexcited
    assert "unexcited" in str(record[0].message)


def test_missing_urdf_limit_is_reported_and_replaced():
    """A joint without a velocity limit is named in a warning and gets the given one."""
    text = chain_urdf(2).replace('velocity="2.5"', 'velocity="0"', 1)
    robot = fp.Robot.from_urdf(text)
    with pytest.warns(FracpinWarning, match="velocity: joint_1"):
        res = optimize_excitation(
            robot, harmonics=2, base_frequency=0.25, samples=20, maxiter=2, velocity=0.7
        )
    assert res.limits.velocity[0] == pytest.approx(0.7)
    assert res.limits.velocity[1] == pytest.approx(0.9 * 2.5)
    assert any("joint_1" in m for m in res.limits.missing)


def test_trajectory_outside_urdf_limits_names_joint(ur5):
    """A cosine beyond UR5's velocity limit raises TrajectoryError with joint, time and limit."""
    traj = Cosine(amplitude=[0.1, 0.1, 2.0, 0.1, 0.1, 0.1], frequency=1.0)
    with pytest.raises(TrajectoryError, match="velocity") as info:
        check_limits(traj, ur5)
    assert info.value.joint == ur5.joint_names[2]
    assert 0.0 < info.value.time < 1.0


def test_bad_arguments(ur5):
    """Too few harmonics or a non-positive frequency are ParameterErrors."""
    with pytest.raises(ParameterError):
        optimize_excitation(ur5, harmonics=1)
    with pytest.raises(ParameterError):
        optimize_excitation(ur5, base_frequency=0.0)


def test_fourier_series_is_a_valid_excitation_input(ur5):
    """A hand-made Fourier series moving every joint excites every base direction."""
    rng = np.random.default_rng(7)
    series = FourierSeries(0.2 * rng.normal(size=(6, 4)), 0.2 * rng.normal(size=(6, 4)), 0.2)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ExcitationWarning)
        report = check_excitation(ur5, series, samples=100)
    assert report.rank == report.dim


def _fourier(robot, amplitude: float, seed: int = 0):
    limits = JointLimits.from_robot(robot, lower=-np.pi, upper=np.pi, scale=0.9)
    rng = np.random.default_rng(seed)
    shape = (robot.nv, 4)
    return FourierSeries(
        rng.uniform(-amplitude, amplitude, shape),
        rng.uniform(-amplitude, amplitude, shape),
        0.2,
        at_rest=True,
        start=0.5 * (limits.lower + limits.upper),
    )


def test_poorly_identifiable_directions_are_named():
    """so100: two directions excited ~1e6 times less than the best are named in a warning."""
    robot = fp.load_robot("so100")
    with pytest.warns(ExcitationWarning, match="poorly identifiable") as caught:
        report = check_excitation(robot, _fourier(robot, 0.1))
    assert report.rank == report.dim  # identifiable in theory
    assert len(report.poorly_excited) == 2
    text = str(caught[0].message)
    assert "elbow_flex.mx" in text
    assert "shoulder_pan.mz" in text
    assert report.condition > 1e6


def test_well_excited_arm_gives_no_warning():
    """UR5 with a seeded Fourier series (condition ~500): no poorly identifiable direction."""
    robot = fp.load_robot("ur5")
    with warnings.catch_warnings():
        warnings.simplefilter("error", ExcitationWarning)
        report = check_excitation(robot, _fourier(robot, 0.3, seed=1))
    assert report.poorly_excited == []
