"""Differential test (issue 4, item 7): the script-execution module and request/confirm nodes
run the same generated scripts to the same outcome, and so does the formal executor."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from core.nodenet import Nodenet
from core.nodenet.recon import recon_states
from core.nodenet.scripts import build_net, request

from .gen import (
    converging_with_blocked_head,
    random_blocked,
    random_script,
    run_formal,
    run_module,
    run_recon,
)


class Drawn:
    """The generator's random choices, drawn from hypothesis (so failures shrink)."""

    def __init__(self, data: st.DataObject) -> None:
        self.data = data

    def choice(self, seq):
        return self.data.draw(st.sampled_from(list(seq)))

    def random(self) -> float:
        return self.data.draw(st.sampled_from([0.0, 0.25, 0.5, 0.75]))

    def randint(self, a: int, b: int) -> int:
        return self.data.draw(st.integers(a, b))


@settings(max_examples=60, deadline=None)
@given(
    data=st.data(),
    conj=st.sampled_from(["clique", "weights"]),
    seed=st.integers(0, 1000),
    dtype=st.sampled_from(["float64", "float32"]),
)
def test_module_recon_and_formal_agree(data, conj, seed, dtype):
    drawn = Drawn(data)
    script, values = random_script(drawn)
    # inhibited sub-plans, anywhere below the top; with the fig. 7a weights a blocked member
    # makes θ unreachable in the nets while the formal model only knows "and", so clique only
    blocked = random_blocked(drawn, script) if conj == "clique" else []
    formal = run_formal(script, values, blocked=blocked)
    # the same outcome in both number types (docs/semantics.md "Number type")
    assert run_recon(script, values, conj=conj, blocked=blocked, dtype=dtype) == formal
    assert run_module(script, values, conj=conj, seed=seed, blocked=blocked, dtype=dtype) == formal


@settings(max_examples=40, deadline=None)
@given(data=st.data(), seed=st.integers(0, 1000))
def test_converging_chains_with_a_blocked_head_agree(data, seed) -> None:
    # issue 16: a join behind an inhibited head never starts; the other head ends the chain
    script, values, blocked = converging_with_blocked_head(Drawn(data))
    formal = run_formal(script, values, blocked=blocked)
    assert run_recon(script, values, blocked=blocked) == formal
    assert run_module(script, values, seed=seed, blocked=blocked) == formal


def test_generator_covers_every_construct():
    # the differential test means little unless the scripts mix all constructs and outcomes
    seen = {
        "succ": 0,
        "conj": 0,
        "alt": 0,
        "converging": 0,
        "action": 0,
        "nested": 0,
        "success": 0,
        "failure": 0,
    }
    for seed in range(40):
        s, v = random_script(random.Random(seed))
        seen["succ"] += bool(s.succ)
        seen["conj"] += bool(s.conj)
        seen["alt"] += any(
            len(k) > 1 and not any(a in k for p in s.succ + s.conj for a in p)
            for k in s.contains.values()
        )
        seen["converging"] += any(len(s.preds(o)) > 1 for o in s.options)
        seen["action"] += bool(s.actions)
        seen["nested"] += any(c in s.contains for k in s.contains.values() for c in k)
        seen[run_formal(s, v)] += 1
    assert all(n >= 3 for n in seen.values()), seen


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_confirm_activation_never_exceeds_request_activation(seed):
    script, values = random_script(random.Random(seed))
    net = Nodenet()
    sn = build_net(script, net, kind="recon", wait=3)
    net.set_datasources(values)
    request(net, sn.source)
    for _ in range(60):
        net.step()
        for uid, state in recon_states(net).items():
            a_r = min(max(net.slot(uid, "sub"), 0.0), 1.0)
            for gate in ("sur", "por"):
                a_c = net.gate(uid, gate)
                assert a_c == -1.0 and state == "failed" or 0.0 <= a_c <= a_r
