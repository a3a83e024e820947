"""``micropsi layout FILE...``: a net file's node spaces laid out in place (only positions
change); a bad file among them stops the command before any file is written."""

from __future__ import annotations

import json
from pathlib import Path

from core.nodenet import Nodenet
from core.nodenet.native import NativeModules
from core.nodenet.persist import load_net, save_net

from .test_cli_inputs import run_cli


def _chain(path: Path) -> Path:
    """a -por-> b -por-> c, all saved at the origin (as a file without positions loads)."""
    net = Nodenet(name="chain")
    a, b, c = (net.create_node("concept", net.root, name=n, position=(0, 0)) for n in "abc")
    net.create_link(a, "por", b, "gen", 1.0)
    net.create_link(b, "por", c, "gen", 1.0)
    save_net(net, path)
    return path


def test_layout_places_a_por_chain_left_to_right_and_keeps_the_rest(tmp_path: Path) -> None:
    f = _chain(tmp_path / "chain.json")
    before = json.loads(f.read_text())
    code, out, err = run_cli("layout", str(f))
    assert (code, err) == (0, "")
    assert out == f"{f}: 3 positions\n"
    after = json.loads(f.read_text())
    pos = {n["name"]: tuple(n["position"]) for n in after["nodes"]}
    assert pos["a"][0] < pos["b"][0] < pos["c"][0]  # por runs left to right
    assert pos["a"][1] == pos["b"][1] == pos["c"][1]  # one row: no sub/sur
    for n in before["nodes"] + after["nodes"]:
        n.pop("position")
    assert before == after  # nothing but positions changed
    assert load_net(f).link_count == 2


def test_a_bad_file_stops_layout_before_anything_is_written(tmp_path: Path) -> None:
    good = _chain(tmp_path / "good.json")
    text = good.read_text()
    bad = tmp_path / "bad.json"
    bad.write_text('{"nodes": 3}')
    code, out, err = run_cli("layout", str(good), str(bad))
    assert code == 2 and out == ""
    assert err.startswith("error: ") and err.count("\n") == 1 and "bad.json" in err, err
    assert good.read_text() == text  # the good file, listed first, is untouched


COUNTER = """
from core.nodenet.native import native_module

@native_module(slots=["gen"], gates=["gen"])
def Counter(node, net):
    node.set_gate("gen", node.slot("gen"))
"""


def test_nets_with_native_node_types_are_laid_out_with_the_native_modules(tmp_path: Path) -> None:
    (tmp_path / "nm").mkdir()
    (tmp_path / "nm" / "counter.py").write_text(COUNTER)
    natives = NativeModules(tmp_path / "nm")
    assert natives.load().ok
    net = Nodenet(name="native")
    natives.install(net)
    a = net.create_node("concept", net.root, name="a", position=(0, 0))
    c = net.create_node("Counter", net.root, name="c", position=(0, 0))
    net.create_link(a, "por", c, "gen", 1.0)
    native = tmp_path / "native.json"
    save_net(net, native)
    plain = _chain(tmp_path / "plain.json")  # listed first: written only if both lay out
    code, out, err = run_cli(
        "layout", str(plain), str(native), "--native-modules", str(tmp_path / "nm")
    )
    assert (code, err) == (0, "")
    assert out == f"{plain}: 3 positions\n{native}: 2 positions\n"
    pos = {n["name"]: tuple(n["position"]) for n in json.loads(native.read_text())["nodes"]}
    assert pos["a"][0] < pos["c"][0] and pos["a"][1] == pos["c"][1]  # por: left to right
    assert load_net(plain).link_count == 2
