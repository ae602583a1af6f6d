"""Mode decomposition of :mod:`sims.design.mode_decomposition` against identities it must
satisfy and the lecture's closed forms.

* (2.8), (6.10), (13.12): ``Ã = S A S⁻¹`` is block diagonal, its off-diagonal block exactly 0;
* (2.10), (6.12), (13.16): the state feedback ``u = F_1 z_1`` moves exactly one pole, to
  ``p_1``, and leaves ``eig(A_22)`` (the Padé poles) where they are — checked in the plant's
  own coordinates with an independent eigenvalue computation;
* (2.16): ``T_{y,v0}(0)`` is the DC gain of that closed loop (python-control);
* (2.7)–(2.10) for the first-order lag + 1st-order Padé (2.5), (2.6), derived with sympy;
* (13.33) has no solution when ``A_11`` and ``A_22`` share an eigenvalue (``2T = L``).
"""

from __future__ import annotations

import control
import numpy as np
import pytest
import sympy as sp

from sims.design.mode_decomposition import (
    first_order_closed_forms,
    mode_decomposition,
    sylvester_transform,
)
from sims.plants.delay import with_input_pade


def lecture_plant(k: float, T: float, L: float) -> tuple[np.ndarray, ...]:
    """(2.5), (2.6) as printed."""
    A = np.array([[-1 / T, 4 / L], [0.0, -2 / L]])
    return A, np.array([-1.0, 1.0]), np.array([k / T, 0.0])


def pade_plant(order: int, T: float | None, L: float, k: float = 1.0
               ) -> tuple[np.ndarray, ...]:
    """``k/(Ts + 1)`` (``T=None``: ``k/s``, ch. 6) after a Padé model of ``e^{-Ls}``."""
    A1 = np.array([[0.0 if T is None else -1.0 / T]])
    A, B, C = with_input_pade(A1, np.array([[1.0]]), np.array([[k]]), L, order)
    return A, B.ravel(), C.ravel()


def _sorted(p) -> np.ndarray:
    return np.sort_complex(np.asarray(p, complex))


def check_identities(A: np.ndarray, B: np.ndarray, C: np.ndarray, p1: float) -> dict:
    d = mode_decomposition(A, B, C, p1).to_dict()
    n = A.shape[0]
    S = np.array(d["S"])
    X = np.array(d["X"]).reshape(1, n - 1)
    # (13.33) holds for the X returned
    res = -A[:1, :1] @ X + X @ A[1:, 1:] + A[:1, 1:]
    assert np.max(np.abs(res)) <= 1e-9 * max(1.0, np.max(np.abs(A)) * max(1.0, np.max(abs(X))))
    # Ã block diagonal, the off-diagonal block exactly zero, the diagonal blocks A_11, A_22
    A_t = np.array(d["A_tilde"])
    assert np.all(A_t[0, 1:] == 0.0)
    assert np.all(A_t[1:, 0] == 0.0)
    assert A_t[0, 0] == pytest.approx(A[0, 0], abs=1e-9 * max(1.0, np.max(np.abs(A))))
    assert A_t[1:, 1:] == pytest.approx(A[1:, 1:], rel=1e-9, abs=1e-9)
    assert np.array(d["B_tilde"]) == pytest.approx(S @ B, rel=1e-12, abs=1e-12)
    # u = F_1 z_1 = F_1 S[0, :] x in the plant's coordinates: one pole at p1, eig(A_22) kept
    F_x = d["F_1"] * S[:1, :]
    closed = np.linalg.eigvals(A + B[:, None] @ F_x)
    expected = _sorted([p1, *np.linalg.eigvals(A[1:, 1:])])
    scale = max(1.0, float(np.max(np.abs(expected))))
    assert _sorted(closed) == pytest.approx(expected, abs=1e-7 * scale)
    poles = _sorted([complex(a, b) for a, b in d["closed_loop_poles"]])
    assert poles == pytest.approx(expected, abs=1e-7 * scale)
    # (2.16): T_{y,v0}(0), the DC gain from v_0 to y
    dc = control.dcgain(control.ss(A + B[:, None] @ F_x, B[:, None], C[None, :], 0.0))
    assert d["T_y_v0_0"] == pytest.approx(float(np.real(dc)), rel=1e-8)
    return d


# ----------------------------------------------------------- (2.5)–(2.10), first order

PARAMS = [(0.983, 3.275, 2.065, -0.5),  # the lecture's half-rule model (2.22)
          (0.983, 3.275, 2.065, -2.0), (2.0, 0.5, 0.3, -4.0), (1.0, 10.0, 0.2, -0.05),
          (0.5, 0.5, 3.0, -1.0),  # 2T < L: X < 0
          (0.2267, 230.0, 40.0, -0.01), (1.3, 0.05, 1e-3, -30.0)]


@pytest.mark.parametrize("k,T,L,p1", PARAMS)
def test_lecture_plant_identities(k: float, T: float, L: float, p1: float) -> None:
    check_identities(*lecture_plant(k, T, L), p1)


@pytest.mark.parametrize("k,T,L,p1", PARAMS)
def test_lecture_plant_matches_2_7_to_2_10(k: float, T: float, L: float, p1: float) -> None:
    """S (2.7), the transformed B, C (2.8), (2.9) and F_1 (2.10) as printed."""
    d = mode_decomposition(*lecture_plant(k, T, L), p1).to_dict()
    assert d["X"] == pytest.approx([4 * T / (2 * T - L)], rel=1e-10)
    assert d["B_tilde"] == pytest.approx([(2 * T + L) / (2 * T - L), 1.0], rel=1e-10)
    assert d["C_tilde"] == pytest.approx([k / T, -4 * k / (2 * T - L)], rel=1e-10)
    assert np.array(d["A_tilde"]) == pytest.approx(np.diag([-1 / T, -2 / L]))
    assert d["F_1"] == pytest.approx((2 * T - L) / (2 * T + L) * (p1 + 1 / T), rel=1e-10)


def _sympy_closed_forms() -> dict[str, sp.Expr]:
    """Solve (13.33) for the plant (2.5) with sympy: X, B̃_1 = B_1 + X B_2, F_1."""
    T, L, p1, X = sp.symbols("T L p1 X")
    A11, A12, A22 = -1 / T, 4 / L, -2 / L
    Xs = sp.solve(sp.Eq(-A11 * X + X * A22 + A12, 0), X)[0]
    B1 = sp.simplify(-1 + Xs * 1)  # B = [-1, 1]
    F1 = sp.simplify((p1 - A11) / B1)  # a_11 + b_1 F_1 = p_1 (2.10)
    return {"X": Xs, "B1": B1, "F_1": F1, "symbols": (T, L, p1)}


@pytest.mark.parametrize("k,T,L,p1", PARAMS)
def test_first_order_closed_forms_match_sympy_and_the_numerical_design(
        k: float, T: float, L: float, p1: float) -> None:  # (2.7), (2.8), (2.10)
    forms = first_order_closed_forms(k, T, L, p1)
    ref = _sympy_closed_forms()
    subs = dict(zip(ref["symbols"], (T, L, p1), strict=True))
    for key in ("X", "B1", "F_1"):
        assert forms[key] == pytest.approx(float(ref[key].subs(subs)), rel=1e-12), key
    d = mode_decomposition(*lecture_plant(k, T, L), p1).to_dict()
    assert forms["B1"] == pytest.approx(d["B_tilde"][0], rel=1e-10)
    assert forms["X"] == pytest.approx(d["X"][0], rel=1e-10)
    assert forms["F_1"] == pytest.approx(d["F_1"], rel=1e-10)


# --------------------------------------------------- higher order, integrator, scale


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("T", [None, 0.05, 1.0, 230.0])
@pytest.mark.parametrize("L", [1e-3, 2e-3, 0.01, 0.3, 2.065])
def test_pade_plants_decouple_exactly(order: int, T: float | None, L: float) -> None:
    """(6.10), (13.12): also for short dead times, whose Padé blocks are large (12/L²) and
    leave a rounding residue in S A S⁻¹ — cleared relative to the size of A."""
    if T is not None and order == 1 and abs(2 * T - L) < 1e-9:
        pytest.skip("2T = L")
    check_identities(*pade_plant(order, T, L, k=0.7), -2.0)


def test_larger_negative_entries_set_the_scale() -> None:
    """A plant whose largest entry is negative (a fast second mode): still exact zeros."""
    A = np.array([[-1.0, 0.5, 0.25], [0.0, 0.0, 1.0], [0.0, -1.2e7, -6e3]])
    check_identities(A, np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]), -3.0)


# ----------------------------------------------------------------- invalid plants


@pytest.mark.parametrize("A", [
    [[-1.0, 1.0], [0.5, -2.0]], [[-1.0, 1.0], [-0.5, -2.0]], [[-1.0, 1.0], [3.0, -2.0]],
    [[-1.0, 1.0, 0.0], [0.0, -2.0, 1.0], [1e-3, 0.0, -3.0]],  # one entry of A_21 only
    [[-1.0, 1.0, 0.0], [-2.0, -2.0, 1.0], [0.0, 0.0, -3.0]],
])
def test_a21_must_be_zero(A: list[list[float]]) -> None:
    A = np.array(A)
    with pytest.raises(ValueError, match="A_21"):
        mode_decomposition(A, np.ones(len(A)), np.eye(1, len(A)), -1.0)


@pytest.mark.parametrize("A", [
    [[-1.0, 2.0], [0.0, -1.0]],  # (2.5) with T = 1, L = 2
    [[-1.0, -2.0], [0.0, -1.0]],
    [[-1 / 3.275, 4 / 6.55], [0.0, -2 / 6.55]],  # the lecture's T with L = 2T
    [[-20.0, 40.0], [0.0, -20.0]],  # T = 0.05 s, L = 0.1 s
    [[-1.0, 1.0, 1.0], [0.0, -1.0, 0.0], [0.0, 0.0, -2.0]],  # one of two modes shared
    [[-2.0, 0.5, 1.0], [0.0, -1.0, 0.0], [0.0, 0.0, -2.0]],
    (1.5e-12 * np.array([[-1.0, 1.0], [0.0, -1.0]])).tolist(),  # a tiny plant, same shape
])
def test_shared_eigenvalue_has_no_decoupling(A: list[list[float]]) -> None:
    """``-A_11 X + X A_22 = -A_12`` (13.33) is singular when A_11 and A_22 share an
    eigenvalue; (2.7) ``X = 4T/(2T − L)`` is infinite at ``2T = L``. No design exists."""
    A = np.array(A)
    with pytest.raises(ValueError, match="share an eigenvalue"):
        mode_decomposition(A, np.ones(len(A)), np.eye(1, len(A)), -3.0)


def test_sylvester_transform_of_2_7() -> None:  # (2.7), (13.33)
    T, L = 0.5, 3.0
    X = sylvester_transform(np.array([[-1 / T]]), np.array([[4 / L]]), np.array([[-2 / L]]))
    assert X[0, 0] == pytest.approx(4 * T / (2 * T - L))


def test_uncontrollable_z1_is_an_error() -> None:
    """``B_1 + X B_2 = 0``: the input does not reach z_1, no F_1 places its pole."""
    A = np.array([[-1.0, 1.0], [0.0, -2.0]])  # X = 1
    with pytest.raises(ValueError, match="not controllable"):
        mode_decomposition(A, np.array([-1.0, 1.0]), np.array([1.0, 0.0]), -3.0)
    with pytest.raises(ValueError, match="not controllable"):
        mode_decomposition(A, np.array([9.9e-13, 0.0]), np.array([1.0, 0.0]), -3.0)
    with pytest.raises(ValueError, match="not controllable"):
        mode_decomposition(A, np.array([-1.0, 1.0 + 5e-13]), np.array([1.0, 0.0]), -3.0)


def test_weakly_controllable_z1_at_the_threshold_is_designed() -> None:
    """``b_1 = 10⁻¹²`` exactly is still controllable: the pole goes to p_1."""
    A = np.array([[-1.0, 1.0], [0.0, -2.0]])
    d = check_identities(A, np.array([1e-12, 0.0]), np.array([1.0, 0.0]), -3.0)
    assert d["B_tilde"][0] == 1e-12
    assert d["F_1"] == pytest.approx(-2e12)
