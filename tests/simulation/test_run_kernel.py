"""The compiled loop's own arithmetic: projections, the selector's sample, the fallback step."""

from __future__ import annotations

import numpy as np

import fracpin as fp
from fracpin.controllers.gain import AdaptationGain
from fracpin.controllers.order_selection import OrderSelector
from fracpin.simulation import run_kernel


def test_projection_is_the_column_gather_or_the_matrix_product() -> None:
    """``_project``: ``Y[:, columns]`` exactly; ``Y @ E`` to rounding."""
    rng = np.random.default_rng(11)
    Y = rng.standard_normal((3, 20))
    columns = np.array([0, 4, 7, 19], dtype=np.int64)
    out = np.empty((3, 4))
    run_kernel._project(Y, columns, np.zeros((0, 0)), out)
    np.testing.assert_array_equal(out, Y[:, columns])
    E = rng.standard_normal((20, 5))
    out = np.empty((3, 5))
    run_kernel._project(Y, np.zeros(0, dtype=np.int64), E, out)
    np.testing.assert_allclose(out, Y @ E, rtol=1e-13, atol=1e-13)


def test_the_selector_sample_is_order_selection_update() -> None:
    """``_sample`` accumulates Q and the a-priori residuals as ``OrderSelector.update`` does."""
    rng = np.random.default_rng(5)
    n, nv, dim = 3, 2, 4
    selector = OrderSelector([1.0, 0.7, 0.5], dim, 2e-4)
    theta = rng.standard_normal(dim)
    Q = np.ascontiguousarray(rng.random((n, dim, dim)))
    residual = rng.random(n)
    selector.Q, selector.residual = Q.copy(), residual.copy()
    selector._last_switch = 0.0
    output = rng.standard_normal((n, nv * (dim + 1)))
    bank = output.reshape(n, nv, dim + 1)
    W_all, y_all = bank[..., :dim], bank[..., dim]
    a_priori = np.einsum("jnd,d->jn", W_all, theta) - y_all
    selector._count = selector._stride  # a sampling step, not a refresh
    selector.update(0.1, W_all, a_priori)
    weight = selector._stride * selector.dt
    run_kernel._sample(output, nv, dim, theta, Q, residual, selector._decay, weight, True)
    np.testing.assert_allclose(Q, selector.Q, rtol=1e-14)
    np.testing.assert_allclose(residual, selector.residual, rtol=1e-14)


def test_the_fallback_step_solves_the_midpoint_normal_equations() -> None:
    """``_fallback`` on an indefinite information matrix: the numpy fallback's estimate."""
    rng = np.random.default_rng(2)
    nv, dim, dt = 2, 4, 2e-4
    gain = AdaptationGain(np.eye(dim), "least_squares", dt)
    W, y, Yts = rng.standard_normal((nv, dim)), rng.standard_normal(nv), rng.standard_normal(dim)
    theta = rng.standard_normal(dim)
    gain.step(theta, Yts, W, y)  # keeps the first sample
    gain.step(theta, 1.1 * Yts, 0.9 * W, 1.2 * y)  # the averages are in the midpoint buffer
    gain.P_inv = -np.eye(dim)
    P_inv = gain.P_inv.copy()
    expected = gain.midpoint_fallback(theta, (nv, dim))
    theta_next = np.empty(dim)
    run_kernel._fallback(P_inv, gain._midpoint.data, nv, dim, theta, dt, theta_next)
    np.testing.assert_allclose(theta_next, expected, rtol=1e-10)
    np.testing.assert_allclose(P_inv, gain.P_inv, rtol=1e-14)


def test_every_step_counts_once_in_the_order_selector_compiled_or_not() -> None:
    """The compiled stretches and Python's refresh steps together: one count a step."""
    robot, paper = fp.load_robot("planar_2link"), fp.paper
    ctrl = fp.CompositeAdaptiveController(
        robot, paper.LAMBDA, paper.KD, paper.GAMMA, paper.LAM_F, alphas=[1.0, 0.5], dt=2e-4,
        parametrization=paper.paper_parametrization(robot), theta0=paper.THETA0,
    )  # fmt: skip
    plant = fp.plants.PinocchioPlant(robot, engine="compiled")
    result = fp.simulate(robot, ctrl, paper.trajectory(), 0.1, 2e-4, plant=plant, q0=paper.Q0,
                         progress=False)  # fmt: skip
    assert result.complete
    assert ctrl.selector._count == result.nsteps  # one count a step, compiled or not
