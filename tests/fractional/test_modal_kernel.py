"""Tests of fracpin.fractional.modal_kernel: the one-pass modal step and the flush."""

from __future__ import annotations

import numpy as np

from fracpin.fractional.modal_kernel import flush_tiny, modal_step


def test_impulse_response_with_first_order_hold() -> None:
    """h_0 = D1, h_1 = D0 + sum w, h_j = sum w a^(j-1): output before the update, held input."""
    poles = np.array([0.5, 0.9])
    out = np.array([[0.2, 0.1, 0.3, 0.7]])  # weights, direct (u), held (u_prev)
    state, held = np.zeros((2, 3)), np.zeros(3)
    y = np.empty((1, 3))
    seen = []
    for k in range(6):
        modal_step(poles, out, state, held, np.full(3, 1.0 if k == 0 else 0.0), y, True)
        seen.append(y[0].copy())
    expected = [0.3, 0.7 + 0.3] + [0.2 * 0.5 ** (j - 1) + 0.1 * 0.9 ** (j - 1) for j in range(2, 6)]
    np.testing.assert_allclose(np.array(seen), np.repeat(np.array(expected)[:, None], 3, 1))


def test_flush_sets_only_tiny_states_to_zero() -> None:
    """States below the threshold in magnitude become 0, the others are kept exactly."""
    state = np.array([[1e-250, -1e-250, 1e-10], [-3.0, 1e-201, 0.0]])
    flush_tiny(state, 1e-200)
    np.testing.assert_array_equal(state, [[0.0, 0.0, 1e-10], [-3.0, 0.0, 0.0]])


def _dense_step(
    poles: np.ndarray, out: np.ndarray, state: np.ndarray, u: np.ndarray, y: np.ndarray
) -> None:
    """The kernel's arithmetic without skipping zero weights (zero-order hold), in Python."""
    m = poles.size
    for j in range(out.shape[0]):
        y[j] = out[j, m] * u
    for i in range(m):
        for j in range(out.shape[0]):
            y[j] = y[j] + out[j, i] * state[i]
        state[i] = poles[i] * state[i] + u


def test_a_bank_skipping_zero_weights_gives_the_dense_bits() -> None:
    """Block-sparse output weights (one order's modes per row): the same bits as the dense sum."""
    rng = np.random.default_rng(0)
    poles = rng.uniform(0.1, 0.99, 7)
    out = np.zeros((3, 8))
    out[0, 0], out[1, 1:4], out[2, 4:7] = 0.4, rng.random(3), rng.random(3)
    out[:, 7] = rng.random(3)  # direct terms
    state, state_ref = np.zeros((7, 5)), np.zeros((7, 5))
    y, y_ref = np.empty((3, 5)), np.empty((3, 5))
    for _ in range(40):
        u = rng.standard_normal(5)
        modal_step(poles, out, state, np.zeros(5), u, y, False)
        _dense_step(poles, out, state_ref, u, y_ref)
        np.testing.assert_array_equal(y, y_ref)
    np.testing.assert_array_equal(state, state_ref)
