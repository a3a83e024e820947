"""Nets built in code: the fallback default net and the benchmark's large net."""

from __future__ import annotations

import math

import numpy as np

from core.nodenet import Nodenet


def demo_net() -> Nodenet:
    """A small net that shows every standard node type, reciprocal links and a node space."""
    net = Nodenet(name="demo")
    s = net.create_node("sensor", name="light", position=(0, 0), params={"datasource": "light"})
    see = net.create_node("concept", name="see", position=(4, 0))
    a = net.create_node("concept", name="approach", position=(8, 2))
    b = net.create_node("concept", name="reach", position=(12, 2))
    act = net.create_node("actuator", name="move", position=(16, 0), params={"datatarget": "motor"})
    net.create_link(s, "gen", see, "gen", 1.0)
    net.link_with_reciprocal(see, a, "por", 1.0)
    net.link_with_reciprocal(a, b, "por", 0.8)
    net.create_link(b, "gen", act, "gen", 1.0)
    ring = [net.create_node("register", name=f"r{k}", position=(4 + 4 * k, -5)) for k in range(3)]
    net.create_link(see, "gen", ring[0], "gen", 0.5)
    for k in range(3):
        net.create_link(ring[k], "gen", ring[(k + 1) % 3], "gen", 0.9)
    inh = net.create_node("register", name="inhibit", position=(16, -5))
    net.create_link(ring[2], "gen", inh, "gen", -0.6)
    net.create_node(
        "activator", name="por activator", position=(0, -5), params={"gate_type": "por"}
    )
    mem = net.create_nodespace(name="memory", position=(0, 5))
    m1 = net.create_node("concept", mem, name="m1", position=(0, 0))
    m2 = net.create_node("concept", mem, name="m2", position=(4, 0))
    net.link_with_reciprocal(m1, m2, "sub", 1.0)
    return net


def big_net(n_nodes: int = 1000, n_links: int = 3000, seed: int = 1) -> Nodenet:
    """``n_nodes`` registers on a grid with ``n_links`` short links, driven by 5 % sensors."""
    rng = np.random.default_rng(seed)
    net = Nodenet(name="big", seed=seed)
    side = int(math.ceil(math.sqrt(n_nodes)))
    n_sens = max(1, n_nodes // 20)
    xy = np.array([(3.0 * (k % side), 3.0 * (k // side)) for k in range(n_nodes)])
    sens_ix = rng.choice(n_nodes, n_sens, replace=False)
    is_sens = np.zeros(n_nodes, bool)
    is_sens[sens_ix] = True
    uids: list[str] = [""] * n_nodes
    reg = np.nonzero(~is_sens)[0]
    for k, u in zip(
        reg, net.create_nodes("register", count=len(reg), positions=xy[reg]), strict=True
    ):
        uids[k] = u
    for k in sens_ix:
        uids[k] = net.create_node("sensor", position=xy[k], params={"datasource": "drive"})
    src, dst, seen = [], [], set()
    while len(src) < n_links:
        i = int(rng.integers(n_nodes))
        dx, dy = rng.integers(-2, 3, 2)
        j = i + int(dx) + side * int(dy)
        if j == i or not (0 <= j < n_nodes) or is_sens[j] or (i, j) in seen:
            continue
        seen.add((i, j))
        src.append(uids[i])
        dst.append(uids[j])
    w = rng.uniform(0.2, 0.9, len(src)) * rng.choice([1, 1, 1, -1], len(src))
    net.create_links(src, ["gen"] * len(src), dst, ["gen"] * len(src), w)
    return net
