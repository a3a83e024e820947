"""The batched stepper (issue 17, item 3): K nets stepped as one block-diagonal program give
bit-for-bit what each gives when stepped alone, through edits between steps; nets it cannot
batch (native modules) are named and stepped alone."""

from __future__ import annotations

import random
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from core.nodenet import Nodenet, NodenetError
from core.nodenet.batch import BatchStepper
from core.nodenet.scripts import build_net, request

from ..scripts.gen import random_script
from .helpers import register_natives
from .reference import Reference
from .test_differential import FAST_TYPES, TYPES, Twin

PLAIN_TYPES = tuple(t for t in TYPES if t not in ("scaler", "clock"))


class Fanout:
    """Forwards every call to several nets (edits reach all copies alike); answers come from
    the first, so a random builder written for one net builds identical twins."""

    def __init__(self, nets: list[Nodenet]) -> None:
        self._nets = nets

    def __getattr__(self, name: str) -> Any:
        first = getattr(self._nets[0], name)
        if not callable(first):
            return first

        def call(*args: Any, **kw: Any) -> Any:
            out = first(*args, **kw)
            for net in self._nets[1:]:
                getattr(net, name)(*args, **kw)
            return out

        return call


class Copies(Twin):
    """A random net built twice, call for call: ``alone`` and ``batched``."""

    def __init__(self, data: st.DataObject, types: tuple[str, ...], dtype: str) -> None:
        super().__init__(data, fast=types is FAST_TYPES, dtype=dtype)
        self.types = types
        self.alone = Nodenet(seed=0, dtype=dtype)
        self.batched = Nodenet(seed=0, dtype=dtype)
        for net in (self.alone, self.batched):
            register_natives(net)
        self.net = Fanout([self.alone, self.batched])  # type: ignore[assignment]
        self.ref = Reference.from_net(self.alone)


def bits(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a).tobytes()


def assert_same(a: Nodenet, b: Nodenet, where: str) -> None:
    """Every dynamic value identical to the bit."""
    sa, sb = a.snapshot(), b.snapshot()
    assert a.step_count == b.step_count, where
    for key in ("g_in", "g_out", "s_in", "act_value"):
        assert sa[key].dtype == sb[key].dtype, (key, where)
        assert bits(sa[key]) == bits(sb[key]), (key, where)
    assert bits(a.get_link_weights(a.links())) == bits(b.get_link_weights(b.links())), where
    assert sa.ds == sb.ds and sa.dt == sb.dt, where
    assert sa.states == sb.states and sa.kernels.keys() == sb.kernels.keys(), where
    for ns in a.nodespaces():
        if a.nodespace_owns_io(ns):
            assert a.datatargets(ns) == b.datatargets(ns), where
    assert a.native_errors == b.native_errors, where


@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(st.data(), st.sampled_from(["float64", "float32"]))
def test_batched_nets_step_bit_for_bit_as_alone(data: st.DataObject, dtype: str) -> None:
    k = data.draw(st.integers(2, 5), label="nets")
    copies = []
    for _ in range(k):
        kinds = data.draw(st.sampled_from([PLAIN_TYPES, FAST_TYPES, TYPES]), label="types")
        c = Copies(data, kinds, dtype)
        c.build()
        copies.append(c)
    batch = BatchStepper([c.batched for c in copies])
    for r in range(data.draw(st.integers(3, 8), label="rounds")):
        n = data.draw(st.integers(1, 4), label="steps")
        for c in copies:
            c.alone.step(n)
        batch.step(n)
        for i, c in enumerate(copies):
            assert_same(c.alone, c.batched, f"net {i}, round {r}, edits {c.edits[-4:]}")
        for c in copies:
            if data.draw(st.booleans(), label="edit?"):
                c.random_edit()
            if data.draw(st.booleans(), label="write an output?"):
                uids = [u for u in c.alone.nodes() if c.alone.node_type(u).gates]
                if uids:
                    u = data.draw(st.sampled_from(uids))
                    g = c.alone.node_type(u).gates[0]
                    c.net.set_gate_output(u, g, data.draw(c.grid_st))
    for c in copies:
        c.alone.step()
    batch.step()
    for i, c in enumerate(copies):
        assert_same(c.alone, c.batched, f"net {i}, at the end")
    # nets with native modules were named and stepped alone, the others could be batched
    natives = {
        i
        for i, c in enumerate(copies)
        if c.alone.nodes(type="scaler") or c.alone.nodes(type="clock")
    }
    assert set(batch.alone) == natives
    assert all("native modules" in why for why in batch.alone.values())
    assert not natives & {i for g in batch.groups for i in g}


def _recon_net(seed: int, dtype: str) -> Nodenet:
    script, values = random_script(random.Random(seed))
    net = Nodenet(seed=0, dtype=dtype)
    sn = build_net(script, net, kind="recon", wait=3)
    net.set_datasources(values)
    request(net, sn.source)
    return net


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_request_confirm_nets_batch_like_alone(dtype: str) -> None:
    seeds = list(range(6))
    alone = [_recon_net(s, dtype) for s in seeds]
    batched = [_recon_net(s, dtype) for s in seeds]
    batch = BatchStepper(batched)
    for r in range(40):
        for net in alone:
            net.step(2)
        batch.step(2)
        for i, (a, b) in enumerate(zip(alone, batched, strict=True)):
            assert_same(a, b, f"net {i}, round {r}")
            assert repr(a.snapshot().kernels) == repr(b.snapshot().kernels)
    assert batch.alone == {} and len(batch.groups) >= 1
    assert sorted(i for g in batch.groups for i in g) == list(range(6))


def test_a_net_changed_between_batched_steps_is_rebuilt_into_the_batch() -> None:
    def make() -> tuple[Nodenet, list[str]]:
        net = Nodenet()
        uids = net.create_nodes("register", count=4)
        net.create_links(uids[:3], ["gen"] * 3, uids[1:], ["gen"] * 3, [1.0, 0.5, 0.5])
        net.set_gate_output(uids[0], "gen", 1.0)
        return net, uids

    (a, ua), (b, ub) = make(), make()
    (c, _), (d, _) = make(), make()
    batch = BatchStepper([b, d])
    a.step(2), c.step(2), batch.step(2)
    for net, uids in ((a, ua), (b, ub)):
        extra = net.create_node("register")  # grows the tables: the batch must notice
        net.create_link(uids[3], "gen", extra, "gen", 2.0)
        net.create_link(extra, "gen", uids[0], "gen", 1.0)
    a.step(5), c.step(5), batch.step(5)
    assert_same(a, b, "after growing")
    assert_same(c, d, "the other net")
    assert b.gate(ub[3]) == a.gate(ua[3]) and b.step_count == 7
    b.step(3)  # stepped alone again after the batch: its own arrays are still its own
    a.step(3)
    assert_same(a, b, "stepped alone afterwards")


def test_a_net_only_once_per_batch() -> None:
    net = Nodenet()
    with pytest.raises(NodenetError, match="a net appears twice in the batch"):
        BatchStepper([net, net])
    with pytest.raises(NodenetError, match="non-negative integer"):
        BatchStepper([net]).step(-1)


def test_two_batches_sharing_a_net_still_give_its_own_results() -> None:
    def make() -> Nodenet:
        net = Nodenet()
        u = net.create_nodes("register", count=3)
        net.create_links(u, ["gen"] * 3, u[1:] + u[:1], ["gen"] * 3, [0.9, 0.8, 1.1])
        net.set_gate_output(u[0], "gen", 1.0)
        return net

    alone = [make() for _ in range(3)]
    shared = [make() for _ in range(3)]
    one, two = BatchStepper(shared[:2]), BatchStepper(shared[1:])
    for _ in range(4):
        for net in alone:
            net.step()
        one.step()  # steps nets 0 and 1
        two.step()  # steps nets 1 and 2 (net 1 twice per round, like alone[1] below)
        alone[1].step()
    for a, b in zip(alone, shared, strict=True):
        assert_same(a, b, "shared")


def test_lockstep_with_batched_nets_is_the_lockstep_of_nets_alone() -> None:
    from core.agents.reflexes import forager_net, seeker_net
    from core.distributed.demo import demo_world
    from core.world import Lockstep, WorldAdapter

    runs = []
    for batch in (False, True):
        world, ids = demo_world(3, wheeled=2, grid=1)
        nets = [seeker_net("mushroom", 3), forager_net(3), forager_net(4)]
        adapters = [WorldAdapter(world, a, n) for a, n in zip(ids, nets, strict=True)]
        loop = Lockstep(world, adapters, batch=batch)
        loop.tick(40)
        runs.append((world.state_arrays(), nets, loop))
    (w0, n0, _), (w1, n1, loop) = runs
    assert loop.steppers, "the nets were stepped together"
    for k in w0:
        assert (
            np.array_equal(w0[k], w1[k], equal_nan=True)
            if k not in ("tick", "rng")
            else (w0[k] == w1[k])
        ), k
    for a, b in zip(n0, n1, strict=True):
        assert_same(a, b, "lockstep")


def _zero_net(amp: float, activator: float | None) -> Nodenet:
    net = Nodenet()
    u = net.create_nodes("register", count=2)
    net.create_links(u, ["gen"] * 2, u[::-1], ["gen"] * 2, [1.0, 1.0])
    net.set_gate_output(u[0], "gen", 1.0)
    for x in u:
        net.set_gate_params(x, "gen", amp=amp)
    if activator is not None:
        net.set_activator(None, "gen", activator)
    return net


def _clip_net() -> Nodenet:
    """One threshold gate (θ 0.5, bounds [-1, 0]) always fed -0.5: x · (x >= θ) is -0, and numpy's
    clip of a one-element run keeps -0 where a longer run gives +0."""
    net = Nodenet()
    src, dst = net.create_nodes("register", count=2)
    net.create_link(src, "gen", dst, "gen", -0.5)
    net.create_link(src, "gen", src, "gen", 1.0)  # keeps src at 1, so dst is fed every step
    net.set_gate_output(src, "gen", 1.0)
    net.set_gate_params(dst, "gen", theta=0.5, minimum=-1.0, maximum=0.0)
    return net


@pytest.mark.parametrize(
    "make",
    [lambda: _zero_net(-1.0, 0.0), _clip_net],
    ids=["gain of -0 (amp -1, activator 0)", "-0 through a one-gate clip"],
)
def test_a_zero_output_is_plus_zero_alone_and_batched(make: Any) -> None:
    """Every zero a step writes is +0, so a gate's bits do not depend on its neighbours or on
    the nets batched beside it (hypothesis runs of the test above found both cases: a gate
    left out of slot space for its gain of -0 read +0 alone but -0 once a batch multiplied the
    gains in; a lone threshold gate's clip kept -0 where a batch's longer run gave +0)."""
    alone, batched = [make(), _zero_net(0.5, None)], [make(), _zero_net(0.5, None)]
    for net in alone:
        net.step(2)
    batch = BatchStepper(batched)
    batch.step(2)
    assert batch.groups == [[0, 1]]  # stepped as one program, not alone
    for net in (alone[0], batched[0]):
        out = net.snapshot()["g_out"]
        assert not np.any(np.signbit(out[out == 0])), out  # +0, not -0
    assert np.count_nonzero(batched[0].snapshot()["g_out"] == 0) >= 1  # a zero was written
    for i, (a, b) in enumerate(zip(alone, batched, strict=True)):
        assert_same(a, b, f"net {i}")
