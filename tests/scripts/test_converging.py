"""Converging chains whose other head is inhibited (issue 16): request/confirm nodes decide
like the formal rules and the script-execution module; graded evidence is where the
mechanisms part (documented in docs/scripts.md, section 9)."""

from __future__ import annotations

from core.nodenet import Nodenet
from core.nodenet.scripts import Script, build_net, outcome, request, run_until_done

from .gen import run_formal, run_module, run_recon

# P contains a, b, z with a -> z and b -> z by por; every option has a true condition.
SHAPE = Script(
    top="P",
    contains={"P": ["a", "b", "z"]},
    succ=[("a", "z"), ("b", "z")],
    conditions={"a": ["ca"], "b": ["cb"], "z": ["cz"]},
)
TRUE = {"ca": 1.0, "cb": 1.0, "cz": 1.0}


def test_the_issue_example_decides_under_every_mechanism() -> None:
    # z can never start with b blocked; a is then the end of its chain and accomplishes P.
    for blocked, expected in [((), "success"), (("b",), "success"), (("a", "b"), "failure")]:
        got = (
            run_formal(SHAPE, TRUE, blocked=blocked),
            run_recon(SHAPE, TRUE, blocked=blocked),
            run_module(SHAPE, TRUE, blocked=blocked),
        )
        assert got == (expected,) * 3, (blocked, got)


def test_the_remaining_head_still_decides_the_outcome() -> None:
    failing_a = {**TRUE, "ca": -1.0}
    assert run_recon(SHAPE, failing_a, blocked=("b",)) == "failure"
    assert run_formal(SHAPE, failing_a, blocked=("b",)) == "failure"
    assert run_module(SHAPE, failing_a, blocked=("b",)) == "failure"


def test_the_join_is_cut_off_and_does_not_hold_back_its_other_head() -> None:
    net = Nodenet(seed=0)
    sn = build_net(SHAPE, net, kind="recon", wait=3, blocked=("b",))
    net.set_datasources(TRUE)
    request(net, sn.source)
    state, steps = run_until_done(net, sn.uid("P"), 200)
    assert outcome(state) == "success" and steps < 20


def test_graded_evidence_is_where_recon_and_the_module_part() -> None:
    # Fig. 7a weights: a conjunction of two parts with omega 0.5 each and theta 0.9. With
    # sensor values 0.6, recon's confirmations carry a_c = 0.6, so 0.5*0.6 + 0.5*0.6 = 0.6
    # does not exceed 0.9 and the conjunction fails; the module counts a part as done or not
    # (0.5 + 0.5 > 0.9) and succeeds. With evidence of 1 both succeed.
    s = Script(
        top="C",
        contains={"C": ["x", "y"]},
        conj=[("x", "y")],
        conditions={"x": ["cx"], "y": ["cy"]},
    )
    graded = {"cx": 0.6, "cy": 0.6}
    assert run_recon(s, graded, conj="weights") == "failure"
    assert run_module(s, graded, conj="weights") == "success"
    full = {"cx": 1.0, "cy": 1.0}
    assert run_recon(s, full, conj="weights") == run_module(s, full, conj="weights") == "success"
