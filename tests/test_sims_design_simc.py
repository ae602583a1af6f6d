"""Half rule (2.22)/(3.16) and SIMC PI tuning (3.10)–(3.12), (6.27) of
:mod:`sims.design.simc`, with the controller transfer function checked through
python-control and the branch points of (3.12) hit exactly."""

from __future__ import annotations

import random
from decimal import Decimal

import control
import numpy as np
import pytest

from sims.design.simc import half_rule, pi_fopdt_margins, simc_pi

S_POINTS = np.array([0.3j, 1.0j, 2.0 + 1.0j, -0.5 + 3.0j, 40.0j])


def _exact(a: float, b: float) -> float:
    """``a + b/2`` in decimal arithmetic (the inputs as written), then to float."""
    return float(Decimal(repr(a)) + Decimal(repr(b)) / 2)


def test_half_rule_of_the_lecture() -> None:  # (2.22), (3.16)
    assert half_rule(2.21, 2.13, 1.0) == (3.275, 2.065)
    assert half_rule(2.13, 2.21, 1.0) == (3.275, 2.065)  # T_1 ≥ T_2 is sorted out


def test_half_rule_returns_the_decimal_result_for_decimal_inputs() -> None:  # (2.22)
    """Time constants given to 0.01 s, from RC circuits (seconds) to tanks (up to 4000 s):
    the result is the decimal ``T_1 + T_2/2``, ``L_0 + T_2/2`` (3.275, not
    3.2750000000000004). Above 4096 s a double no longer resolves 5·10⁻¹³ s."""
    rng = random.Random(2022)
    cases = [(2556.4, 8.1, 1.0), (2610.81, 4.94, 5.48), (910.31, 6.82, 6.15),
             (30.0, 12.65, 3118.47), (40.0, 2.77, 2223.3)]
    cases += [(round(rng.uniform(0.05, 4000.0), 2), round(rng.uniform(0.01, 20.0), 2),
               round(rng.uniform(0.1, 4000.0), 2)) for _ in range(3000)]
    for T1, T2, L0 in cases:
        big, small = max(T1, T2), min(T1, T2)
        assert half_rule(T1, T2, L0) == (_exact(big, small), _exact(L0, small)), (T1, T2, L0)


def _controller(d) -> control.TransferFunction:
    c = d.extra["controller"]
    return control.tf(c["num"], c["den"])


def _check_pi(d, K_P: float, T_I: float) -> None:
    """The controller is ``K_P (1 + 1/(T_I s))`` (3.10): values, integrator, zero."""
    assert d.gains["K_P"] == pytest.approx(K_P, rel=1e-12)
    assert d.gains["T_I"] == pytest.approx(T_I, rel=1e-12)
    C = _controller(d)
    got = np.array([complex(C(s)) for s in S_POINTS])
    assert got == pytest.approx(K_P * (1 + 1 / (T_I * S_POINTS)), rel=1e-12)
    assert control.poles(C) == pytest.approx([0.0])
    assert control.zeros(C) == pytest.approx([-1 / T_I])


def test_simc_pi_of_the_lecture() -> None:  # (3.17): K_P = 0.807, T_I = 3.28 s
    d = simc_pi(0.983, 3.275, 2.065, 2.065)
    assert round(d.gains["K_P"], 3) == 0.807
    assert d.gains["T_I"] == 3.275  # printed rounded up to 3.28
    _check_pi(d, 3.275 / (0.983 * 4.13), 3.275)


@pytest.mark.parametrize("k,T,L,T_c", [(2.0, 10.0, 0.5, 0.25),  # T > 4(T_c + L) = 3
                                       (0.5, 1.0, 0.5, 1.0),  # T < 6
                                       (1.3, 230.0, 40.0, 40.0)])  # T < 320
def test_simc_pi_branches_of_3_12(k: float, T: float, L: float, T_c: float) -> None:
    d = simc_pi(k, T, L, T_c)
    _check_pi(d, T / (k * (T_c + L)), T if T < 4 * (T_c + L) else 4 * (T_c + L))
    _check_pi(simc_pi(k, T, L, T_c, rule="imc"), T / (k * (T_c + L)), T)  # (3.11)


@pytest.mark.parametrize("T_c,L", [(0.5, 0.25), (1.0, 2.0), (0.125, 0.375)])
def test_simc_pi_at_the_branch_point_of_3_12(T_c: float, L: float) -> None:
    """``T = 4(T_c + L)`` exactly (binary fractions): both branches give ``T_I = T``."""
    T = 4 * (T_c + L)
    d = simc_pi(1.7, T, L, T_c)
    assert d.gains["T_I"] == T
    _check_pi(d, T / (1.7 * (T_c + L)), T)
    # just above and below the branch point
    assert simc_pi(1.7, T * (1 + 1e-9), L, T_c).gains["T_I"] == T
    assert simc_pi(1.7, T * (1 - 1e-9), L, T_c).gains["T_I"] == T * (1 - 1e-9)


@pytest.mark.parametrize("k,L,T_c", [(0.1295, 0.1, 0.1), (2.0, 0.5, 1.5)])
def test_simc_pi_of_an_integrating_plant(k: float, L: float, T_c: float) -> None:  # (6.27)
    for rule in ("simc", "imc"):
        _check_pi(simc_pi(k, None, L, T_c, rule=rule), 1 / (k * (T_c + L)), 4 * (T_c + L))


def test_margins_of_the_lecture_design() -> None:  # (3.18)
    d = simc_pi(0.983, 3.275, 2.065, 2.065)
    m = pi_fopdt_margins(d.gains["K_P"], d.gains["T_I"], 0.983, 3.275, 2.065)
    assert m["w_gain_crossover"] == pytest.approx(0.242, abs=5e-4)
    assert m["phase_margin_deg"] == pytest.approx(61.9, abs=0.05)
    assert m["w_phase_crossover"] == pytest.approx(0.969, abs=5e-4)
    assert m["gain_margin"] == pytest.approx(4.0, abs=0.01)
