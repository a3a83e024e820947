"""The file kinds the program reads, each with seed files, a mutator and a check.

* nets: every shipped net (but the 600 kB KBANN net) -> load, 3 steps, save with state, load
  the save, the same text again, and one more step of both gives the same state;
* worlds: the island and a small world with agents, objects and a pending move -> load, 3
  ticks, save, load the save, same text, one more tick of both the same;
* sweep specs (JSON and TOML) -> load with every check, the first run for at most 2 steps,
  the spec written back and read again equal;
* theories: the promoter theory and small ones -> parse, the text written back parses to the
  same clauses, the KBANN translation agrees with the theory on every input tried, and its
  node net steps, saves and loads back equal.
"""

from __future__ import annotations

import contextlib
import json
import random
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from .harness import Kind, Mismatch
from .mutate import mutate_json, mutate_theory, mutate_toml

ROOT = Path(__file__).resolve().parents[2]
CORPUS = Path(__file__).resolve().parent / "corpus"


@contextlib.contextmanager
def after_load(stage: str) -> Iterator[None]:
    """A project error after the file was accepted is a finding (it loaded, then failed)."""
    from core.errors import ProjectError

    try:
        yield
    except ProjectError as exc:
        raise Mismatch(f"{stage} raised {type(exc).__name__}", str(exc)) from exc


def _same(a: str, b: str, what: str) -> None:
    if a != b:
        a_data, b_data = json.loads(a), json.loads(b)
        raise Mismatch(what, _first_difference(a_data, b_data))


def _close(a: str, b: str, what: str, tol: float = 1e-6) -> None:
    """Like _same, but numbers may differ by ``tol`` (relative, or absolute near 0)."""
    x, y = json.loads(a), json.loads(b)
    stack = [(x, y, "$")]
    while stack:
        u, v, path = stack.pop()
        if isinstance(u, float | int) and isinstance(v, float | int) and not isinstance(u, bool):
            if abs(u - v) > tol * max(1.0, abs(u), abs(v)):
                raise Mismatch(what, f"{path}: {u!r} != {v!r}")
        elif isinstance(u, dict) and isinstance(v, dict) and u.keys() == v.keys():
            stack += [(u[k], v[k], f"{path}.{k}") for k in u]
        elif isinstance(u, list) and isinstance(v, list) and len(u) == len(v):
            stack += [(p, q, f"{path}[{i}]") for i, (p, q) in enumerate(zip(u, v, strict=True))]
        elif u != v:
            raise Mismatch(what, _first_difference(u, v, path))


def _first_difference(a: object, b: object, path: str = "$") -> str:
    if type(a) is not type(b):
        return f"{path}: {a!r:.80} != {b!r:.80}"
    if isinstance(a, dict):
        assert isinstance(b, dict)
        for k in dict.fromkeys([*a, *b]):
            if k not in a or k not in b:
                return f"{path}.{k}: only in one"
            if a[k] != b[k]:
                return _first_difference(a[k], b[k], f"{path}.{k}")
    if isinstance(a, list):
        assert isinstance(b, list)
        if len(a) != len(b):
            return f"{path}: {len(a)} items != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            if x != y:
                return _first_difference(x, y, f"{path}[{i}]")
    return f"{path}: {a!r:.80} != {b!r:.80}"


# ---------------------------------------------------------------------------------- nets
def net_seeds() -> list[tuple[str, str]]:
    files = sorted(p for p in (ROOT / "saved_nets").glob("*.json") if p.stat().st_size < 100_000)
    return [(p.name, p.read_text(encoding="utf-8")) for p in files]


def check_net(name: str, text: str, work: Path) -> None:
    from core.nodenet import script_module
    from core.nodenet.persist import dumps, loads_net, net_to_model, save_net

    net, monitors = loads_net(text, name, prepare=script_module.install)
    with after_load("net"):
        for _ in range(3):
            net.step()
        saved = work / "saved.json"
        save_net(net, saved, monitors, include_state=True)
        first = saved.read_text(encoding="utf-8")
        again, monitors2 = loads_net(first, str(saved), prepare=script_module.install)
        _same(first, dumps(net_to_model(again, monitors2, include_state=True)), "net reload")
        net.step()
        again.step()
        _same(
            dumps(net_to_model(net, monitors, include_state=True)),
            dumps(net_to_model(again, monitors2, include_state=True)),
            "net step after reload",
        )


# ---------------------------------------------------------------------------------- worlds
def world_seeds() -> list[tuple[str, str]]:
    out = [("island.json", (ROOT / "core/world/data/island.json").read_text(encoding="utf-8"))]
    out += [(p.name, p.read_text(encoding="utf-8")) for p in sorted(CORPUS.glob("*.world.json"))]
    saved = ROOT / "saved_worlds"
    if saved.is_dir():
        out += [(p.name, p.read_text(encoding="utf-8")) for p in sorted(saved.glob("*.json"))]
    return out


def check_world(name: str, text: str, work: Path) -> None:
    """Through ``Simulation`` (what ``python -m core world run`` and the world view use): the
    agents' nets are loaded and stepped with the world."""
    from core.agents.simulation import Simulation
    from core.world.persistence import parse_world_text, resolve_nets, world_from_model

    model = resolve_nets(parse_world_text(text, name), ROOT / "saved_worlds", name)
    sim = Simulation(world_from_model(model, name), name)
    with after_load("world"):
        sim.tick(3)
        saved = work / "saved.json"
        sim.save(saved)
        first = saved.read_text(encoding="utf-8")
        again = Simulation.loads(first, str(saved))
        _same(first, again.dumps(), "world reload")
        sim.tick(1)
        again.tick(1)
        # pymunk's contact caches are not saved (docs/world.md): bodies in contact may differ
        # in the last digits after a reload, nothing more
        _close(sim.dumps(), again.dumps(), "world tick after reload")
        for arr in sim.world.state_arrays().values():
            if isinstance(arr, np.ndarray) and arr.dtype.kind == "f" and not np.isfinite(arr).all():
                raise Mismatch("non-finite world state")


# ---------------------------------------------------------------------------------- sweeps
def spec_seeds() -> list[tuple[str, str]]:
    return [(p.name, p.read_text(encoding="utf-8")) for p in sorted(CORPUS.glob("*.sweep.*"))]


def mutate_spec(rng: random.Random, name: str, text: str) -> str:
    if name.endswith(".toml"):
        import tomllib

        return mutate_toml(rng, tomllib.loads(text))
    return mutate_json(rng, text)


def _spec_files(work: Path) -> None:
    """What the seed specs name: two nets and a world, next to the spec."""
    for net in ("braitenberg.json", "agent_default.json"):
        (work / net).write_bytes((ROOT / "saved_nets" / net).read_bytes())
    (work / "small.world.json").write_bytes((CORPUS / "small.world.json").read_bytes())


def check_spec(name: str, text: str, work: Path) -> None:
    from core.distributed.sweep import SweepSpec, expand, load_spec, run_one

    _spec_files(work)
    path = work / name
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    spec = load_spec(path)
    with after_load("sweep"):
        run = expand(spec, work)[0]
        run["steps"] = min(run["steps"], 2)
        row = run_one(run)
        if not isinstance(row.get("steps_survived"), int):
            raise Mismatch("sweep row without steps_survived")
        back = work / "back.sweep.json"
        back.write_text(json.dumps(spec.model_dump(mode="json")), encoding="utf-8")
        if load_spec(back) != spec:
            raise Mismatch("spec written back reads differently")
        SweepSpec.model_validate(spec.model_dump())


# ---------------------------------------------------------------------------------- theories
def theory_seeds() -> list[tuple[str, str]]:
    from core.learning.data import promoter_theory_text

    out = [("promoters.theory", promoter_theory_text())]
    out += [(p.name, p.read_text(encoding="utf-8")) for p in sorted(CORPUS.glob("*.theory"))]
    return out


def check_theory(name: str, text: str, work: Path) -> None:
    from core.learning.kbann import translate
    from core.learning.netbridge import build_nodenet
    from core.learning.theory import parse_theory
    from core.nodenet.persist import dumps, loads_net, net_to_model

    theory = parse_theory(text, source=name)
    written = "\n".join(str(c) for c in theory.clauses) + "\n"
    with after_load("theory"):
        back = parse_theory(written)
        shape = [(c.head, [(x.atom, x.negated) for x in c.body]) for c in theory.clauses]
        if shape != [(c.head, [(x.atom, x.negated) for x in c.body]) for c in back.clauses]:
            raise Mismatch("theory written back parses differently")
        if len(theory.inputs) > 300 or len(theory.clauses) > 300:
            return  # a long chain: parsed and ordered; translating it is not the point
    layered = translate(theory)  # may refuse (TheoryError: no omega makes it exact)
    with after_load("kbann"):
        rng = random.Random(len(text))
        for _ in range(4):
            values = {a: rng.random() < 0.5 for a in theory.inputs}
            x = np.array([[float(values[a]) for a in layered.inputs]])
            out = layered.predict(x)[0] if layered.outputs else []
            truth = theory.evaluate(values)
            for k, o in enumerate(layered.outputs):
                if (out[k] > 0.5) != truth[layered.units[o]]:
                    raise Mismatch("KBANN net disagrees with the theory")
        net, _ = build_nodenet(layered)
        for _ in range(3):
            net.step()
        first = dumps(net_to_model(net, include_state=True))
        again, _ = loads_net(first)
        _same(first, dumps(net_to_model(again, include_state=True)), "kbann net reload")


KINDS = {
    "nets": Kind("nets", net_seeds, lambda r, n, t: mutate_json(r, t), check_net, 120),
    "worlds": Kind("worlds", world_seeds, lambda r, n, t: mutate_json(r, t), check_world, 60),
    "sweeps": Kind("sweeps", spec_seeds, mutate_spec, check_spec, 60),
    "theories": Kind(
        "theories", theory_seeds, lambda r, n, t: mutate_theory(r, t), check_theory, 150
    ),
}
