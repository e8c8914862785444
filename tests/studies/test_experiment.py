"""Composite adaptation on base parameters for n-joint arms, from a wrong model (issue 5).

For Panda (7 joints), UR5 (6) and Kinova Gen2 (6, three continuous joints):
optimised Fourier excitation, least-squares gain, every inertial quantity of
the model scaled by seeded factors in [0.5, 1.5], the true robot as plant.
"""

from __future__ import annotations

import numpy as np
import pytest

import fracpin as fp
from fracpin.studies.experiment import prepare, summarize

DURATION = 20.0
DT = 1e-3


@pytest.mark.slow
@pytest.mark.parametrize("name", ["panda", "ur5", "kinova"])
def test_base_parameters_converge_from_a_wrong_model(name):
    """After 20 s: parameter error <= 2%, held-out torque error <= 2% RMS, tracking <= 1e-3 rad."""
    plant = fp.load_robot(name)
    setup = prepare(plant, dt=DT, seed=0, model_error=0.5, maxiter=15)
    assert setup.info["condition"] < setup.info["initial_condition"]
    result = fp.simulate(
        setup.model,
        setup.controller,
        setup.trajectory,
        duration=DURATION,
        dt=DT,
        plant=plant,
        q0=setup.q0,
        progress=False,
        theta_true=setup.theta_true,
    )
    summary = summarize(setup, result, settle=2.0)
    print(name, {k: summary[k] for k in (
        "parameter_error_initial", "parameter_error_final", "held_out_torque_error",
        "held_out_torque_error_initial", "tracking_rms_max", "condition")})  # fmt: skip
    assert summary["parameter_error_initial"] > 0.05  # the model really is wrong
    assert summary["parameter_error_final"] <= 0.02
    assert summary["held_out_torque_error"] <= 0.02
    assert summary["tracking_rms_max"] <= 1e-3
    assert np.all(np.isfinite(result.theta))
