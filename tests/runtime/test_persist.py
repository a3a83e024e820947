"""Saved-net format: round trips, atomic save, clear errors, fuzzing, schema, example nets."""

from __future__ import annotations

import copy
import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from core.nodenet import NetFileError, Nodenet
from core.nodenet.examples import EXAMPLES
from core.nodenet.persist import (
    dumps,
    load_net,
    load_net_file,
    loads_net,
    net_to_model,
    save_net,
    schema_text,
)
from tests.waiting import limit

ROOT = Path(__file__).resolve().parents[2]
FUZZ_COUNT = {"cases": 0}


def sample_net() -> Nodenet:
    net = Nodenet(seed=5, name="sample")
    inner = net.create_nodespace(net.root, "inner", position=(1, 2), own_io=True)
    a = net.create_node("concept", name="a", position=(0.5, -1))
    b = net.create_node("concept", inner, name="b")
    s = net.create_node("sensor", inner, params={"datasource": "light"})
    act = net.create_node("actuator", params={"datatarget": "move"})
    net.create_link(s, "gen", b, "gen", 0.75, st=(1.0, 2.0, 0.0, 3.0))
    net.link_with_reciprocal(a, b, "sub", weight=0.5)
    net.create_link(b, "gen", act, "gen", -0.25)
    net.set_gate_params(b, "por", theta=0.1, fact="sigmoid", amp=2.0)
    net.set_activator(inner, "sur", 0.0)
    net.set_datasources({"light": 0.6}, inner)
    net.set_gate_output(a, "gen", 1.0)
    net.step(4)
    return net


def test_save_load_save_is_byte_identical(tmp_path: Path) -> None:
    net = sample_net()
    p1, p2 = tmp_path / "a.json", tmp_path / "b.json"
    save_net(net, p1, include_state=True)
    save_net(load_net(p1), p2, include_state=True)
    assert p1.read_bytes() == p2.read_bytes()


def test_loaded_net_steps_like_the_original(tmp_path: Path) -> None:
    net = sample_net()
    save_net(net, tmp_path / "n.json", include_state=True)
    other = load_net(tmp_path / "n.json")
    net.step(5)
    other.step(5)
    for uid in net.nodes():
        assert net.gates(uid) == other.gates(uid)
    assert other.link_info(other.links()[0]).st == (1.0, 2.0, 0.0, 3.0)
    assert other.activators("s1") == {"sur": 0.0}
    assert other.step_count == net.step_count == 9


def test_structure_only_save_has_no_state(tmp_path: Path) -> None:
    save_net(sample_net(), tmp_path / "n.json")
    data = json.loads((tmp_path / "n.json").read_text())
    assert data["state"] is None and data["format_version"] == 1
    assert load_net(tmp_path / "n.json").step_count == 0


@pytest.mark.parametrize(
    ("mutate", "where", "words"),
    [
        (lambda d: d["nodes"][1].__setitem__("type", "gizmo"), "$.nodes[1]", "unknown node type"),
        (lambda d: d["links"][0].__setitem__("weight", "heavy"), "$.links[0].weight", "number"),
        (lambda d: d["links"][0].pop("source"), "$.links[0].source", "source is missing"),
        (lambda d: d["links"][0].__setitem__("gate", "zap"), "$.links[0]", "no gate 'zap'"),
        (lambda d: d["nodes"][0].__setitem__("nodespace", "s99"), "$.nodes[0]", "s99"),
        (lambda d: d.__setitem__("format_version", 7), "$.format_version", "unsupported"),
        (
            lambda d: d["nodes"][0]["gates"].__setitem__("gen", {"fact": "zz"}),
            "$.nodes[0].gates.gen.fact",
            "",
        ),
        (lambda d: d["nodes"][1].__setitem__("uid", d["nodes"][0]["uid"]), "$.nodes[1]", "in use"),
        (lambda d: d["nodespaces"].pop(0), "$.nodespaces", "root"),
    ],
)
def test_bad_files_name_file_and_json_path(tmp_path: Path, mutate, where: str, words: str) -> None:
    net = sample_net()
    net.rename_node(net.nodes()[0], "first")
    data = json.loads(dumps(net_to_model(net)))
    mutate(data)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(NetFileError) as exc:
        load_net(path)
    assert exc.value.path == str(path)
    assert exc.value.where == where
    assert words in str(exc.value)


def test_nan_and_non_json_are_refused(tmp_path: Path) -> None:
    text = dumps(net_to_model(sample_net())).replace("0.75", "NaN")
    with pytest.raises(NetFileError, match="NaN is not a number JSON allows"):
        loads_net(text, "x.json")
    with pytest.raises(NetFileError, match="line 1 column"):
        loads_net("{nope", "x.json")
    with pytest.raises(NetFileError, match="cannot read file"):
        load_net(tmp_path / "missing.json")


def _mutations(text: str) -> st.SearchStrategy[str]:
    data = json.loads(text)

    def paths(obj, prefix=()):
        yield prefix
        if isinstance(obj, dict):
            for k, v in obj.items():
                yield from paths(v, prefix + (k,))
        elif isinstance(obj, list):
            for k, v in enumerate(obj):
                yield from paths(v, prefix + (k,))

    all_paths = [p for p in paths(data) if p]
    junk = st.one_of(
        st.none(),
        st.booleans(),
        st.integers(-5, 5),
        st.floats(allow_nan=True, allow_infinity=True),
        st.text(max_size=6),
        st.just([]),
        st.just({}),
        st.just("gen"),
        st.just("root"),
    )

    @st.composite
    def mutated(draw):
        d = json.loads(text)
        for _ in range(draw(st.integers(1, 3))):
            path = draw(st.sampled_from(all_paths))
            parent = d
            try:
                for k in path[:-1]:
                    parent = parent[k]
                action = draw(st.sampled_from(["set", "delete"]))
                if action == "delete" and isinstance(parent, (dict, list)):
                    del parent[path[-1]]
                else:
                    parent[path[-1]] = copy.deepcopy(draw(junk))  # no shared objects
            except (KeyError, IndexError, TypeError):
                pass
        out = json.dumps(d, allow_nan=True)
        if draw(st.booleans()):
            cut = draw(st.integers(0, len(out)))
            out = out[:cut]
        return out

    return mutated()


BASE_TEXT = dumps(net_to_model(sample_net(), include_state=True))


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_mutations(BASE_TEXT))
def test_fuzzed_files_load_or_raise_the_documented_error(text: str) -> None:
    FUZZ_COUNT["cases"] += 1
    try:
        net, _ = loads_net(text, "fuzz.json")
    except NetFileError as exc:
        assert exc.path == "fuzz.json" and exc.where
        return
    net.step(2)  # whatever loads must also run


def test_fuzz_case_count_reported() -> None:
    # runs after the fuzz test in file order; the count goes into the closing note
    print(f"\nloader fuzz cases run: {FUZZ_COUNT['cases']}")
    assert FUZZ_COUNT["cases"] >= 400


def test_schema_in_docs_is_current() -> None:
    assert (ROOT / "docs" / "net.schema.json").read_text() == schema_text(), (
        "docs/net.schema.json is stale: run `python -m core schema > docs/net.schema.json`"
    )


def test_killed_save_never_damages_the_previous_file(tmp_path: Path) -> None:
    path = tmp_path / "net.json"
    save_net(sample_net(), path)
    before = path.read_bytes()
    script = textwrap.dedent(
        f"""
        import os, sys, threading
        sys.path.insert(0, {str(ROOT)!r})
        import core.nodenet.persist as persist
        real_fsync = os.fsync
        def slow_fsync(fd):
            print("writing", flush=True)
            threading.Event().wait()  # until the test kills this process mid-save
            real_fsync(fd)
        os.fsync = slow_fsync
        from core.nodenet import Nodenet
        net = Nodenet(name="replacement")
        for _ in range(2000):
            net.create_node("register")
        persist.save_net(net, {str(path)!r})
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "writing"  # the temp file is being written
    proc.send_signal(signal.SIGKILL)
    proc.wait(limit())
    assert path.read_bytes() == before
    assert load_net(path).name == "sample"
    leftovers = [p for p in os.listdir(tmp_path) if p != "net.json"]
    assert all(p.endswith(".tmp") for p in leftovers)


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_shipped_example_nets_load_and_step(name: str) -> None:
    net, monitors = load_net_file(ROOT / "saved_nets" / f"{name}.json")
    built, _ = EXAMPLES[name]()
    assert net.node_count == built.node_count and net.link_count == built.link_count
    net.step(10)
    assert net.step_count >= 10
    assert monitors


def test_braitenberg_crosses_sensors_to_actuators() -> None:
    net = load_net(ROOT / "saved_nets" / "braitenberg.json")
    net.set_datasources({"light.left": 0.8, "light.right": 0.1})
    net.step(2)
    assert net.datatargets() == {"wheel_left": 0.1, "wheel_right": 0.8}


def test_face_partonomy_has_por_ordered_annotated_parts() -> None:
    net = load_net(ROOT / "saved_nets" / "face_partonomy.json")
    face = net.find_nodes("face")[0]
    parts = {net.node(li.target).name for li in net.outgoing_links(face, "sub")}
    assert parts == {"left eye", "right eye", "nose", "mouth"}
    eye = net.find_nodes("left eye")[0]
    (por,) = net.outgoing_links(eye, "por")
    assert net.node(por.target).name == "right eye" and por.st == (2.0, 0.0, 0.0, 1.0)
    mouth = net.find_nodes("mouth")[0]
    lips = {net.node(li.target).name for li in net.outgoing_links(mouth, "sub")}
    assert lips == {"upper lip", "lower lip"}


def test_nested_spaces_chain_runs_only_while_enabled() -> None:
    net = load_net(ROOT / "saved_nets" / "nested_spaces.json")
    c = net.find_nodes("c")[0]
    net.step(6)
    assert net.gate(c) == 1.0
    enable = net.find_nodes("enable")[0]
    net.delete_links(net.links(enable))
    net.set_gate_output(enable, "gen", 0.0)
    net.step(6)
    assert net.gate(c) == 0.0  # por activator is 0: the chain is silent


# ---------------------------------------------------------------- the saved state continues
def _feed(net: Nodenet, k: int) -> None:
    """Deterministic, changing DataSource values (so sensors matter in every step)."""
    names = net.datasource_names()
    if names:
        net.set_datasources({n: ((k * 7 + i * 3) % 5) / 4.0 for i, n in enumerate(names)})


def _request_scripts(net: Nodenet) -> None:
    """Switch on every script's request source (the shipped script nets rest until asked)."""
    for uid in net.nodes(type="register"):
        if net.node(uid).name.endswith("source"):
            net.set_gate_output(uid, "gen", 1.0)


def _trace(net: Nodenet, start: int, steps: int) -> list[Any]:
    from core.nodenet.recon import recon_states
    from core.nodenet.script_module import module_states

    out = []
    for k in range(start, start + steps):
        _feed(net, k)
        net.step()
        out.append(
            (
                {u: net.gates(u) for u in net.nodes()},
                net.datatargets(),
                recon_states(net),
                module_states(net),
                net.rng.integers(1 << 30),  # the generator's place matters too
            )
        )
    return out


@pytest.mark.parametrize("name", sorted(p.stem for p in (ROOT / "saved_nets").glob("*.json")))
def test_a_net_saved_with_its_state_continues_where_it_was(name: str, tmp_path: Path) -> None:
    """Saving with the state and loading gives the trajectory the net would have had."""
    net = load_net(ROOT / "saved_nets" / f"{name}.json")
    _request_scripts(net)
    _trace(net, 0, 7)
    save_net(net, tmp_path / "mid.json", include_state=True)
    again = load_net(tmp_path / "mid.json")
    assert again.step_count == net.step_count
    assert _trace(again, 7, 9) == _trace(net, 7, 9)


def test_kernel_states_and_the_generator_are_saved_when_not_at_rest(tmp_path: Path) -> None:
    net = load_net(ROOT / "saved_nets" / "face_recognition.json")
    assert "kernels" not in dumps(net_to_model(net, include_state=True))  # all at rest
    _request_scripts(net)
    _trace(net, 0, 5)
    saved = json.loads(dumps(net_to_model(net, include_state=True)))["state"]
    busy = net.kernel_states()["recon"]
    assert busy and saved["kernels"] == {"recon": busy}
    assert {v["state"] for v in busy.values()} <= {
        "requested",
        "requesting",
        "waiting",
        "confirmed",
        "failed",
    }
    assert saved["rng"] == net.rng.bit_generator.state


@pytest.mark.parametrize(
    ("change", "where", "problem"),
    [
        (lambda s: s["kernels"]["recon"].update({"nope": {}}), "$.state.kernels.recon", "nope"),
        (
            lambda s: next(iter(s["kernels"]["recon"].values())).update(state="dreaming"),
            "$.state.kernels.recon",
            "dreaming",
        ),
        (lambda s: s["kernels"].update({"concept": {}}), "$.state.kernels.concept", "concept"),
        (
            lambda s: s.update(rng={"bit_generator": "nope"}),
            "$.state.rng.bit_generator",
            "bit_generator must be 'PCG64', got the string 'nope'",
        ),
    ],
)
def test_a_bad_saved_state_is_refused_with_its_place(change, where: str, problem: str) -> None:
    net = load_net(ROOT / "saved_nets" / "face_recognition.json")
    _request_scripts(net)
    _trace(net, 0, 5)
    data = json.loads(dumps(net_to_model(net, include_state=True)))
    change(data["state"])
    with pytest.raises(NetFileError) as err:
        loads_net(json.dumps(data), "bad.json")
    assert err.value.where == where and problem in err.value.problem
