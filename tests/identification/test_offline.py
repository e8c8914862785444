"""Tests of fracpin.identification.offline: identify() on logs with known answers."""

from __future__ import annotations

import numpy as np
import pytest

import fracpin as fp
from _ident_logs import closed_loop_log, inverse_dynamics_log
from fracpin.errors import IdentificationError, LogError, ParameterError
from fracpin.identification.offline import IdentificationResult, identify, validate
from fracpin.identification.physical import perturbed_robot
from fracpin.identification.report import write_identification
from fracpin.regressors.joint_terms import COULOMB_SMOOTHING, coulomb_sign

PLANAR = "planar_2link_vertical"


@pytest.fixture(scope="module")
def rrp() -> fp.Robot:
    """The bundled revolute-revolute-prismatic arm (gravity, a prismatic joint)."""
    return fp.load_robot("rrp_3dof")


@pytest.fixture(scope="module")
def exact(rrp: fp.Robot) -> tuple[IdentificationResult, fp.Robot]:
    """Identification of a perturbed rrp_3dof from a noise-free 6 s log with friction."""
    plant = perturbed_robot(rrp, 0.3, seed=3).with_armature([0.05, 0.02, 0.1])
    log = inverse_dynamics_log(plant, 6.0, viscous=[0.3, 0.2, 0.5], coulomb=[0.2, 0.1, 0.4])
    result = identify(rrp, log, torque="sampled", velocity_cutoff=40.0)
    return result, plant


def test_noise_free_log_recovers_base_parameters(exact) -> None:
    """On an exact log the base estimate equals the plant's K x* to 1e-3 of its largest entry."""
    result, plant = exact
    terms = result.terms.values(
        armature=plant.armature, viscous=[0.3, 0.2, 0.5], coulomb=[0.2, 0.1, 0.4]
    )
    truth = np.concatenate([plant.parameters, terms])
    expected = result.regrouping @ truth
    assert np.max(np.abs(result.base - expected)) < 1e-3 * np.max(np.abs(expected))


def test_noise_free_log_recovers_friction_and_armature(exact) -> None:
    """Viscous, Coulomb and armature come back within 1 % on an exact log."""
    result, plant = exact
    np.testing.assert_allclose(result.viscous, [0.3, 0.2, 0.5], rtol=1e-2)
    np.testing.assert_allclose(result.coulomb, [0.2, 0.1, 0.4], rtol=1e-2)
    # yaw's and pitch's armatures regroup with their bodies' inertias; extend's is its own
    assert "extend.armature" in result.base_names
    np.testing.assert_allclose(result.armature[2], plant.armature[2], rtol=1e-2)


def test_held_out_prediction_is_exact_without_noise(exact) -> None:
    """W x = y holds on the held-out part of an exact log (relative error < 1e-3)."""
    result, _ = exact
    assert result.validation is not None
    assert result.validation.relative_error < 1e-3
    assert result.fit.relative_consistent < 1e-3


def test_consistent_estimate_is_physical(exact) -> None:
    """Every body of the consistent estimate passes Robot.with_parameters, friction >= 0."""
    result, _ = exact
    result.identified_robot()
    assert np.all(result.pseudo_inertia_margins > 0.0)
    assert np.all(result.viscous >= 0.0)
    assert np.all(result.coulomb >= 0.0)
    assert np.all(result.armature >= 0.0)


def test_statistics_are_reported(exact) -> None:
    """Condition number, standard deviations and the held-out errors per joint are finite."""
    result, _ = exact
    assert np.isfinite(result.fit.condition)
    assert result.fit.condition >= 1.0
    assert result.base_std.shape == result.base.shape
    assert np.all(np.isfinite(result.base_std))
    assert result.validation.per_joint.shape == (3,)


POINT_MASS_LINK2 = (
    '<origin xyz="0.002 0 0" rpy="0 0 0"/>\n      <mass value="2.0"/>\n'
    '      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/>'
)


def _point_mass_arm() -> tuple[fp.Robot, fp.Robot]:
    """The vertical 2-link arm and a plant whose link 2 is a point mass next to its axis."""
    prior = fp.load_robot(PLANAR)
    text = prior.urdf_xml
    assert text is not None
    start = text.index("<origin", text.index('<link name="link2">'))
    stop = text.index("</inertial>", start)
    plant = fp.Robot.from_urdf(text[:start] + POINT_MASS_LINK2 + text[stop:])
    return prior, plant


def test_non_physical_least_squares_is_made_physical_at_little_cost() -> None:
    """Link 2 near the physical boundary + torque noise: LS is not physical, the fit is.

    The plant's link 2 is a 2 kg point mass 2 mm from its axis (its inertia about
    the axis is 1e-5 kg m^2); with 0.5 N m torque noise least squares gives it a
    negative inertia about the axis (the base parameter ``joint2.Izz``), which no
    body has. The consistent estimate is physical and its residual is within 1 %
    of the least-squares one.
    """
    prior, plant = _point_mass_arm()
    log = inverse_dynamics_log(plant, 4.0, noise_q=1e-4, noise_tau=0.5, seed=1)
    result = identify(prior, log, friction=None, armature="known", torque="sampled")
    izz = result.base_names.index("joint2.Izz")
    assert result.base[izz] < 0.0  # no body has that
    assert "joint2" in result.non_physical_ls
    assert result.base_consistent[izz] >= 0.0
    assert np.all(result.pseudo_inertia_margins > 0.0)
    result.identified_robot()  # passes fracpin's body checks
    assert result.fit.residual_consistent <= 1.01 * result.fit.residual_ls


def test_nan_rows_and_gaps_are_survived() -> None:
    """A log with a NaN row and a gap identifies as well as the clean log."""
    prior, _ = _point_mass_arm()
    log = inverse_dynamics_log(prior, 4.0, seed=2)
    clean = identify(prior, log, friction=None, armature="known", torque="sampled", holdout=0.0)
    broken = {key: np.array(value, copy=True) for key, value in log.items()}
    broken["tau"][1500, 1] = np.nan
    keep = np.ones(broken["t"].size, bool)
    keep[2500:2600] = False  # a 0.1 s gap
    broken = {k: (v[keep] if k != "joint_names" else v) for k, v in broken.items()}
    result = identify(prior, broken, friction=None, armature="known", torque="sampled", holdout=0.0)
    assert result.log_summary["dropped_rows"] == [1501]
    assert len(result.log_summary["segments"]) == 3
    np.testing.assert_allclose(result.base, clean.base, rtol=1e-3, atol=1e-4)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"friction": "stiction"}, "friction"),
        ({"armature": "guess"}, "armature"),
        ({"holdout": 0.95}, "holdout"),
        ({"torque": "later"}, "torque"),
        ({"velocity_cutoff": 900.0}, "Nyquist"),
    ],
)
def test_bad_options_are_refused(options: dict, match: str) -> None:
    """Each bad option raises ParameterError naming it."""
    robot = fp.load_robot(PLANAR)
    log = inverse_dynamics_log(robot, 0.5)
    with pytest.raises(ParameterError, match=match):
        identify(robot, log, **options)


def test_too_short_log_is_refused() -> None:
    """A log too short for the number of base parameters raises IdentificationError."""
    robot = fp.load_robot(PLANAR)
    log = inverse_dynamics_log(robot, 0.06)
    with pytest.raises((IdentificationError, ParameterError)):
        identify(robot, log)


def test_log_for_another_robot_is_refused() -> None:
    """Columns for joints the robot does not have raise LogError naming them."""
    log = inverse_dynamics_log(fp.load_robot(PLANAR), 0.5)
    with pytest.raises(LogError, match="joint1"):
        identify(fp.load_robot("rrp_3dof"), log)


@pytest.mark.slow
def test_simulated_plant_log_predicts_another_trajectory_within_3_percent(tmp_path) -> None:
    """Closed-loop log of a plant unlike its URDF: held-out and new-trajectory torque within 3 %.

    Plant: rrp_3dof with every inertia off by up to 30 %, rotor inertia, viscous and
    (tanh-smoothed) Coulomb friction, RK4 at 0.2 ms; log at 1 kHz, 6 s, position noise
    1e-4 rad, no velocity column. The identified model predicts the torque of another
    trajectory (exact states, unfiltered), and its URDF passes fracpin's checks.
    """
    model = fp.load_robot("rrp_3dof")
    rng = np.random.default_rng(0)
    true = perturbed_robot(model, 0.3, seed=0).with_armature(rng.uniform(0.05, 0.3, 3))
    plant = fp.plants.PinocchioPlant(
        true, viscous=rng.uniform(0.2, 1.0, 3), coulomb=rng.uniform(0.2, 1.0, 3), timestep=2e-4
    )
    log = closed_loop_log(model, plant, 6.0, seed=0)
    other = closed_loop_log(model, plant, 2.0, seed=1)
    columns = ("t", "q", "tau", "joint_names")
    result = identify(model, {k: log[k] for k in columns})
    assert result.validation is not None
    assert result.validation.relative_error < 0.03
    assert validate(result, {k: other[k] for k in columns}).relative_error < 0.03
    identified = result.identified_robot()
    rows = range(0, other["t"].size, 5)
    predicted = np.array(
        [
            identified.inverse_dynamics(
                other["q_exact"][k], other["v_exact"][k], other["a_exact"][k]
            )
            for k in rows
        ]
    )
    v = other["v_exact"][::5]
    predicted += result.viscous * v + result.coulomb * coulomb_sign(v, COULOMB_SMOOTHING)
    measured = other["tau"][::5]
    assert np.linalg.norm(predicted - measured) / np.linalg.norm(measured) < 0.03
    files = write_identification(result, tmp_path)
    fp.Robot.from_urdf(files.urdf)  # fracpin's URDF checks accept it
