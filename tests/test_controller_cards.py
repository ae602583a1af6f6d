"""One card per controller: everything else that names a controller agrees with the cards.

The cards (``sims/controllers/cards.py``) are the source; the firmware header
``controller_cards.hpp`` and the PROTOCOL.md §5 table are generated from them
(``make -C hardware cards``) and must be up to date; the host codec's ``Controller`` enum,
the vector generator's ids, the firmware's HELLO_REPLY and what the scenarios build must
match them (the core's HELLO_REPLY: ``tests/test_hardware_upload.py``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hardware import controller_cards as gen
from hardware import protocol as pr
from hardware.vectors import make_vectors as mv
from sims import list_scenarios
from sims.controllers.card import in_domain
from sims.controllers.cards import CARDS, SIMULATION_ONLY, by_id, by_name, for_step, step_name
from sims.runner import validate_request
from sims.scenarios.base import Setup

ROOT = Path(__file__).resolve().parents[1]
STALE = "stale: run `make -C hardware cards` and commit the result"


def test_header_is_generated_from_the_cards() -> None:
    assert gen.HEADER.read_text() == gen.render_header(), f"controller_cards.hpp {STALE}"


def test_protocol_table_is_generated_from_the_cards() -> None:
    text = gen.PROTOCOL.read_text()
    assert gen.protocol_with_table(text) == text, f"PROTOCOL.md §5 {STALE}"
    section = text.split("## 5. Controllers")[1].split("## 6.")[0]
    for card in CARDS:  # each card has its row, found by id and name
        assert f"\n| {card.wire_id} | {card.name} | `[{', '.join(card.params)}" in section


def test_stale_outputs_are_detected() -> None:
    """A changed card changes the generated texts (the staleness tests have teeth)."""
    import dataclasses

    moved = tuple(dataclasses.replace(c, equations=c.equations + " (x)") for c in CARDS)
    assert gen.render_header(moved) != gen.render_header()
    assert gen.render_table(moved) != gen.render_table()
    with pytest.raises(ValueError, match="0…n−1"):
        gen.render_header(CARDS[1:])


def test_codec_enum_and_vector_ids_are_the_cards() -> None:
    assert {m.name.lower(): int(m) for m in pr.Controller} == {c.name: c.wire_id
                                                              for c in CARDS}
    assert mv.CONTROLLER_IDS == {c.name: c.wire_id for c in CARDS}
    for card in CARDS:
        assert by_name(card.name) is card and by_id(card.wire_id) is card
        assert for_step(card.step) is card
        # the plain function too (there is none apart under NUMBA_DISABLE_JIT=1)
        assert for_step(getattr(card.step, "py_func", card.step)) is card


def test_cpp_symbols_are_generated() -> None:
    header = gen.HEADER.read_text()
    for card in CARDS:
        assert f"  {card.symbol} = {card.wire_id}," in header
    used = (ROOT / "hardware" / "firmware" / "core" / "controllers.cpp").read_text()
    for card in CARDS:  # every controller has its case in the firmware's step
        assert f"case {card.symbol}:" in used


#: the scenarios whose controller is the state-feedback step (chs. 7–11, 15 method (1), 16)
STATE_FEEDBACK_SCENARIOS = {"fig7.6", "fig7.8", "fig8.7", "fig8.9", "fig8.11", "fig9.11",
                            "fig9.13", "fig9.15", "fig9.17", "fig10.6", "fig10.8", "fig10.10",
                            "fig10.12", "fig11.7", "fig11.10", "fig11.14", "fig11.17",
                            "fig11.21", "fig15.10", "fig15.14", "fig16.5",
                            "fig16.7", "fig16.9", "fig16.11", "smc-fig2", "smc-fig3",
                            "smc-fig4", "smc-fig5", "parallel-fig13"}
#: what a scenario needs on a device instead of its defaults: seed 001's simulation feeds
#: back the true velocities, its experiment the angles' filtered differences (sec. 7.2)
DEVICE_PARAMS = {"smc-fig2": {"velocity": "filtered"}, "smc-fig3": {"velocity": "filtered"}}
#: the scenarios of the crane's own steps (ch. 15, methods (2), (3))
CRANE_SCENARIOS = {"crane_linearizing": {"fig15.16", "fig15.20"},
                   "crane_ip": {"fig15.22", "fig15.26"}}


def _built_setups():
    for sc in list_scenarios():
        values, plant, duration, _ = validate_request(sc, None, None, None, None)
        setup = sc.build(values, plant, sc.dt, min(duration, 20 * sc.dt))
        if not isinstance(setup, Setup):  # frequency and static kinds: no controller
            continue
        yield sc, setup


def _built_controllers():
    for sc, setup in _built_setups():
        yield sc, setup.controller


def test_scenarios_build_what_their_card_says() -> None:
    """Every controller a scenario builds with a card fits it: count, domains at the
    scenario's Δt, state size, logged signals (named by the card, or by the scenario within
    the card's count), measured signals the plant has."""
    seen: dict[str, set[str]] = {}
    for sc, setup in _built_setups():
        ctrl = setup.controller
        card = for_step(ctrl.step)
        if card is None:
            # open loop, or a step the firmware cannot run yet (and says why)
            assert (step_name(ctrl.step).endswith(".pass_step")
                    or step_name(ctrl.step) in SIMULATION_ONLY), sc.id
            continue
        seen.setdefault(card.name, set()).add(sc.id)
        p = np.asarray(ctrl.params, float)
        lo, hi = card.n_params
        assert lo <= len(p) <= hi, (sc.id, card.name)
        for i, v in enumerate(p):
            assert in_domain(float(v), card.domain(i), sc.dt), (sc.id, card.name, i, v)
        assert card.state_size(p) == len(ctrl.state0), (sc.id, card.name)
        if card.log_names is None:  # the scenario names them, the params count them
            assert len(ctrl.log_names) == card.n_log(p) <= card.max_log, (sc.id, card.name)
        else:
            assert tuple(ctrl.log_names) == card.log_names, (sc.id, card.name)
        assert 1 <= card.n_signals(p) <= setup.plant.ny, (sc.id, card.name)
    assert set(seen) == {c.name for c in CARDS} - {"cart_velocity"}
    assert seen["state_feedback"] == STATE_FEEDBACK_SCENARIOS
    for name, ids in CRANE_SCENARIOS.items():
        assert seen[name] == ids, name


def test_the_state_feedback_scenarios_fit_the_firmware_bounds() -> None:
    """The laws of chs. 7, 8, 9, 16 within the card's layout: sizes within ``MAX_*``,
    ``6 + n_rows + 1 + 2·nnz`` values, the measured signals r and θ (q = r + Lθ (7.4),
    (16.14) is computed in the law)."""
    from sims.controllers import state_feedback as sf

    card = by_name("state_feedback")
    for sc, setup in _built_setups():
        if sc.id not in STATE_FEEDBACK_SCENARIOS:
            continue
        p = np.asarray(setup.controller.params, float)
        n_w, n_y, n_log, n_s, start, column = sf.pattern(p)
        assert (0 <= n_w <= sf.MAX_W and 1 <= n_y <= sf.MAX_Y and 0 <= n_log <= sf.MAX_LOG
                ), sc.id
        assert len(p) == sf.start_index(p) + sf.n_rows(p) + 1 + 2 * start[-1] \
            <= sf.MAX_PARAMS, sc.id
        assert start[0] == 0 and list(start) == sorted(start), sc.id
        assert all(0 <= c < n_w + n_y + 1 + n_s for c in column), sc.id
        assert 0 <= n_s <= sf.MAX_S, sc.id
        assert all(c < n_w + n_y for c in column[start[0]:start[1]]), sc.id
        # y = the plant's first outputs: the cart (wheel) position r and the angle θ (and
        # the crane's rope length L, ch. 15; the rotary pendulum's arm and pendulum angles
        # and, in simulation, their velocities, seed 001)
        assert setup.plant.output_names[:n_y] in (
            ("r", "theta"), ("r", "theta", "L"), ("phi", "theta"),
            ("phi", "theta", "phi_dot", "theta_dot"), ("phi", "theta_1", "theta_2")), sc.id
        assert card.n_signals(p) == n_y, sc.id
        assert card.state_size(p) == 1 + n_w and card.n_log(p) == n_log, sc.id


def test_every_closed_loop_step_has_a_card() -> None:
    """Every controller a scenario builds is a firmware controller (its card; the open
    loop of the identification runs is the ``open_loop`` card, u = r); a
    step the firmware cannot run yet (:data:`SIMULATION_ONLY`) is named with its reason and
    has no card; scenarios without a card are not offered for a device, the
    state-feedback and crane scenarios are."""
    import importlib

    from hardware.upload import board_hello, build_upload, runnable, support

    for name, why in SIMULATION_ONLY.items():
        module, func = name.rsplit(".", 1)
        step = getattr(importlib.import_module(module), func)
        assert for_step(step) is None and why
    open_loop = set()
    for sc, ctrl in _built_controllers():
        card = for_step(ctrl.step)
        if card is not None:
            if card.name == "open_loop":
                assert step_name(ctrl.step).endswith(".pass_step"), sc.id
                open_loop.add(sc.id)
            continue
        name = step_name(ctrl.step)
        assert name in SIMULATION_ONLY, (sc.id, name)
        assert support(sc.id) == (False, []), sc.id
        assert runnable(sc.id), sc.id  # with the reason
    # the identification runs of chs. 1, 4, 6, 12, 14 forward the reference (u = r): the
    # open-loop card; those of chs. 1, 4 (the drive) and 6 run on their apparatus, real
    # and virtual (issue 15 item 8)
    assert {"fig1.2", "fig1.4", "fig4.7", "fig6.4", "fig12.5", "fig14.5"} <= open_loop
    for sid, kind in (("fig1.2", "rc1"), ("fig1.4", "rc2"), ("fig4.7", "cart_drive"),
                      ("fig6.4", "cart_drive"), ("fig4.12", "cart"), ("fig4.14", "cart"),
                      ("fig12.5", "tank"), ("fig12.6", "tank")):
        assert support(sid) == (True, [kind]), (sid, runnable(sid))
    # fig. 14.5 on the real tank only (its twin is the linear tank, it draws Torricelli's)
    assert support("fig14.5") == (True, [])
    # not yet, with its reason: the rotary pendulum's identification inputs (paper 000's
    # §4, no SET_REFERENCE shape)
    later = {sid for sid in open_loop if runnable(sid) is not None}
    assert later <= {"parallel-fig6", "parallel-fig7", "parallel-fig8", "parallel-fig9"}, later
    for sid in sorted(STATE_FEEDBACK_SCENARIOS.union(*CRANE_SCENARIOS.values())):
        if sid in DEVICE_PARAMS:  # the default feeds back what no sensor measures
            assert "feeds back 4 signals" in runnable(sid), sid
            assert "measures 2 (phi, theta)" in runnable(sid), sid
            build_upload(sid, DEVICE_PARAMS[sid], None, None, board_hello("rotary"),
                         virtual_kind=None)
            continue
        assert runnable(sid) is None, (sid, runnable(sid))
