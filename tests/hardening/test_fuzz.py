"""Fuzzed arguments (hypothesis): finite results of the right shape, or a FracpinError.

Arrays of random shape, dtype (float, int, bool, complex) and content
(moderate numbers, NaN, infinities) go into the robot's dynamics, the
regressor, the fractional filter and the composite controller. Whatever
comes in, the call either returns a finite array of the documented shape or
raises a :class:`fracpin.FracpinError`; nothing else escapes.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import fracpin as fp

ROBOT = fp.load_robot("planar_2link")
REGRESSOR = fp.Regressor(ROBOT)
SETTINGS = settings(
    max_examples=80, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)


def arrays() -> st.SearchStrategy[Any]:
    """Arrays of 0-2 dimensions (sizes 0-3), of any common dtype, sometimes NaN or inf."""
    floats = st.floats(-1e3, 1e3) | st.sampled_from([np.nan, np.inf, -np.inf])
    dtypes = st.sampled_from([np.float64, np.int64, np.bool_, np.complex128, np.float32])

    def elements(dtype: Any) -> st.SearchStrategy[Any]:
        if dtype == np.bool_:
            return st.booleans()
        if dtype == np.int64:
            return st.integers(-1000, 1000)
        if dtype == np.complex128:
            return st.complex_numbers(max_magnitude=1e3)
        if dtype == np.float32:
            return st.floats(-1e3, 1e3, width=32)
        return floats

    shapes = hnp.array_shapes(min_dims=0, max_dims=2, min_side=0, max_side=3)
    return dtypes.flatmap(
        lambda dtype: hnp.arrays(dtype, shapes, elements=elements(dtype))
    ) | st.sampled_from([None, "ab", [1.0, "x"], object()])


def check(call: Callable[[], Any], shape: tuple[int, ...]) -> None:
    """``call()`` returns a finite array of ``shape`` or raises a FracpinError."""
    try:
        out = call()
    except fp.FracpinError:
        return
    out = np.asarray(out)
    assert out.shape == shape
    assert np.all(np.isfinite(out))


@SETTINGS
@given(q=arrays(), v=arrays())
def test_fuzzed_dynamics(q: Any, v: Any) -> None:
    """Robot dynamics on fuzzed q, v: finite (nv,) / (nv, nv) results or a FracpinError."""
    check(lambda: ROBOT.inverse_dynamics(q, v, np.zeros(2)), (2,))
    check(lambda: ROBOT.forward_dynamics(q, v, np.ones(2)), (2,))
    check(lambda: ROBOT.mass_matrix(q), (2, 2))


@SETTINGS
@given(q=arrays(), vr=arrays())
def test_fuzzed_regressor(q: Any, vr: Any) -> None:
    """Regressor.slotine_li on fuzzed q, vr: finite (nv, 20) or FracpinError."""
    check(lambda: REGRESSOR.slotine_li(q, np.zeros(2), vr, np.zeros(2)), (2, 20))


@SETTINGS
@given(u=st.lists(arrays(), min_size=1, max_size=3))
def test_fuzzed_filter_steps(u: list[Any]) -> None:
    """FractionalLowPass.step on fuzzed inputs: finite output of the input shape or FracpinError."""
    lowpass = fp.FractionalLowPass(0.6, 120.0, 1e-3)
    for value in u:
        try:
            out = lowpass.step(value)
        except fp.FracpinError:
            continue
        assert out.shape == lowpass.shape
        assert np.all(np.isfinite(out))


@pytest.fixture(scope="module")
def controller() -> fp.CompositeAdaptiveController:
    return fp.CompositeAdaptiveController(
        ROBOT, Lambda=20.0, KD=10.0, Gamma=1.0, lam_f=120.0, alphas=[1.0, 0.5], dt=1e-3
    )


@SETTINGS
@given(q=arrays(), v=arrays(), a_d=arrays())
def test_fuzzed_controller_update(
    controller: fp.CompositeAdaptiveController, q: Any, v: Any, a_d: Any
) -> None:
    """CompositeAdaptiveController.update on fuzzed samples: finite torque (nv,) or FracpinError."""
    controller.reset()
    check(lambda: controller.update(0.0, q, v, np.zeros(2), np.zeros(2), a_d), (2,))
    assert np.all(np.isfinite(controller.theta))  # a refused sample never enters the state
