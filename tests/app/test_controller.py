"""The controller and view logic without a browser (a fake port stands in for viser).

The controller sits on core: edits go through ``runner.edit`` (core commands and History),
stepping, monitors, step-back and stop conditions are the core Runner's.
"""

from __future__ import annotations

import threading
from concurrent.futures import Future
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from app.editor.controller import Controller
from app.editor.screen import project
from app.editor.session import Session
from app.editor.view import activation_colors, build_layout, hit_test
from core.nodenet import Nodenet
from tests.waiting import limit, wait_until


class FakePort:
    def __init__(self) -> None:
        self.notes: list[tuple[str, str, str]] = []
        self.layouts: list[Any] = []
        self.activity: list[Any] = []
        self.status: Any = None
        self.downloads: list[tuple[str, bytes]] = []
        self.framed: list[str] = []

    def show_layout(self, lay: Any) -> None:
        self.layouts.append(lay)

    def frame(self, lay: Any) -> None:
        self.framed.append(lay.nodespace)

    def show_positions(self, lay: Any, pos: Any) -> None:
        pass

    def show_activity(self, lay: Any, act: Any) -> None:
        self.activity.append(act)

    def show_selection(self, *a: Any) -> None:
        pass

    def show_status(self, st: Any) -> None:
        self.status = st

    def show_inspector(self, insp: Any) -> None:
        self.insp = insp

    def show_monitors(self, series: Any) -> None:
        self.series = series

    def notify(self, title: str, body: str, color: str = "blue") -> None:
        self.notes.append((title, body, color))

    def download(self, name: str, content: bytes) -> None:
        self.downloads.append((name, content))


def _net() -> Nodenet:
    net = Nodenet(name="t")
    a = net.create_node("concept", name="a", position=(0, 0))
    b = net.create_node("concept", name="b", position=(10, 0))
    net.create_node("register", name="c", position=(0, 10))
    net.create_link(a, "gen", b, "gen", 0.5)
    return net


@pytest.fixture
def ctl(tmp_path: Path) -> tuple[Controller, FakePort]:
    c = Controller(Session(_net()), tmp_path)
    port = FakePort()
    do(c, None, c.connect, 1, port)
    return c, port


def do(c: Controller, cid: int | None, handler: Any, *args: Any, **kw: Any) -> Any:
    """Apply one request synchronously, then publish, as the controller thread would."""
    fut: Future[Any] = Future()
    c.handle(cid, handler, args, kw, fut)
    c.publish()
    return fut.result() if fut.exception() is None else fut.exception()


def uid(c: Controller, name: str) -> str:
    return c.net.find_nodes(name)[0]


def test_create_at_point_and_select(ctl: Any) -> None:
    c, port = ctl
    do(c, 1, c.edits.set_place, "register")
    assert do(c, 1, c.edits.click, 20.0, 20.0) == "create"
    new = c.clients[1].selection[0]
    assert c.net.node(new).position == (20.0, 20.0)
    assert do(c, 1, c.edits.click, 30.0, 30.0) == "none"  # one node per choice of type
    assert c.net.node_count == 4
    assert port.layouts[-1].uids[-1] == new
    do(c, 1, c.edits.click, 0.0, 0.0)
    do(c, 1, c.edits.click, 10.0, 0.0, "shift")
    assert c.clients[1].selection == [uid(c, "a"), uid(c, "b")]
    do(c, 1, c.edits.click, 10.0, 0.0, "shift")
    assert c.clients[1].selection == [uid(c, "a")]


def test_link_from_gate_creates_reciprocal_pair(ctl: Any) -> None:
    c, _ = ctl
    net = c.net
    a, b, r = uid(c, "a"), uid(c, "b"), uid(c, "c")
    lay = c.clients[1].layout
    k = lay.uids.index(a)
    gk = [
        i for i in range(len(lay.gate_name)) if lay.gate_node[i] == k and lay.gate_name[i] == "por"
    ]
    gx, gy = lay.gate_pos()[gk[0]]
    assert do(c, 1, c.edits.click, gx, gy) == "gate"
    assert do(c, 1, c.edits.click, 10.0, 0.0) == "link"
    assert net.find_link(a, "por", b, "gen") is not None
    assert net.find_link(b, "ret", a, "gen") is not None
    do(c, 1, c.edits.undo)
    assert net.find_link(a, "por", b, "gen") is None and net.find_link(b, "ret", a, "gen") is None
    # a register has no ret gate: the reciprocal cannot be made, so nothing is created
    do(c, 1, c.edits.click, gx, gy)
    n_links = net.link_count
    do(c, 1, c.edits.click, 0.0, 10.0)
    assert net.link_count == n_links and c.clients[1].link_source is not None
    assert "reciprocal" in c.clients[1].port.notes[-1][1]
    assert r


def test_drag_moves_selection_in_one_undo_step(ctl: Any) -> None:
    c, _ = ctl
    net = c.net
    a, b = uid(c, "a"), uid(c, "b")
    do(c, 1, c.edits.select, [a, b])
    do(c, 1, c.edits.drag, "start", a, 0.0, 0.0)
    do(c, 1, c.edits.drag, "update", a, 1.0, 1.0)
    assert net.node(a).position == (0.0, 0.0)  # nothing is committed while dragging
    do(c, 1, c.edits.drag, "end", a, 2.0, 3.0)
    assert net.node(a).position == (2.0, 3.0) and net.node(b).position == (12.0, 3.0)
    do(c, 1, c.edits.undo)
    assert net.node(a).position == (0.0, 0.0) and net.node(b).position == (10.0, 0.0)
    do(c, 1, c.edits.redo)
    assert net.node(b).position == (12.0, 3.0)


class PositionsPort(FakePort):
    """Records the drag previews (layout, node positions) the controller sends."""

    def __init__(self) -> None:
        super().__init__()
        self.previews: list[tuple[Any, Any]] = []

    def show_positions(self, lay: Any, pos: Any) -> None:
        self.previews.append((lay, pos.copy()))


def test_drag_moves_nodes_and_node_spaces_in_one_undo_step(tmp_path: Path) -> None:
    net = _net()
    a, b = net.find_nodes("a")[0], net.find_nodes("b")[0]
    ns = net.create_nodespace(net.root, "inner", position=(5, 5))
    inside = net.create_node("register", ns, name="in", position=(1, 1))
    net.create_link(a, "gen", inside, "gen", 1.0)  # drawn from a to the node space's square
    c = Controller(Session(net), tmp_path)
    port = PositionsPort()
    do(c, None, c.connect, 1, port)
    do(c, 1, c.edits.select, [a], [ns])
    do(c, 1, c.edits.drag, "start", ns, 5.0, 5.0, "nodespace")
    do(c, 1, c.edits.drag, "update", ns, 6.0, 7.0, "nodespace")
    assert net.nodespace(ns).position == (5.0, 5.0)  # nothing is committed while dragging
    lay, pos = port.previews[-1]
    assert lay.ns_pos.tolist() == [[6.0, 7.0]]
    assert lay.x_end.tolist() == [[6.0, 7.0]]  # the border-crossing link follows the square
    assert pos[lay.uids.index(a)].tolist() == [1.0, 2.0]
    do(c, 1, c.edits.drag, "end", ns, 7.0, 9.0, "nodespace")
    assert net.nodespace(ns).position == (7.0, 9.0) and net.node(a).position == (2.0, 4.0)
    assert net.node(b).position == (10.0, 0.0) and net.node(inside).position == (1.0, 1.0)
    do(c, 1, c.edits.undo)  # one step for the whole selection
    assert net.nodespace(ns).position == (5.0, 5.0) and net.node(a).position == (0.0, 0.0)
    do(c, 1, c.edits.redo)
    assert net.nodespace(ns).position == (7.0, 9.0) and net.node(a).position == (2.0, 4.0)


def test_dragging_an_unselected_node_space_selects_it_alone(tmp_path: Path) -> None:
    net = _net()
    a = net.find_nodes("a")[0]
    ns = net.create_nodespace(net.root, "inner", position=(5, 5))
    c = Controller(Session(net), tmp_path)
    do(c, None, c.connect, 1, FakePort())
    do(c, 1, c.edits.select, [a])
    do(c, 1, c.edits.drag, "start", ns, 5.0, 5.0, "nodespace")
    assert c.clients[1].selection == [] and c.clients[1].ns_selection == [ns]
    do(c, 1, c.edits.drag, "end", ns, 5.0, 5.0, "nodespace")  # no movement: no edit
    assert net.nodespace(ns).position == (5.0, 5.0) and not c.runner.history.can_undo
    do(c, 1, c.edits.drag, "start", "nope", 5.0, 5.0, "nodespace")  # unknown: ignored
    do(c, 1, c.edits.drag, "end", "nope", 9.0, 9.0, "nodespace")
    assert net.nodespace(ns).position == (5.0, 5.0) and net.node(a).position == (0.0, 0.0)


def test_delete_undo_restores_links_and_gate_parameters(ctl: Any) -> None:
    c, _ = ctl
    net = c.net
    a, b = uid(c, "a"), uid(c, "b")
    do(c, 1, c.edits.select, [b])
    gate = dict(theta="0.3", minimum="-0.5", maximum="2", amp="1.5", fact="sigmoid")
    do(c, 1, c.edits.set_gate, "gen", **gate)
    do(c, 1, c.edits.delete)
    assert not net.has_node(b) and net.link_count == 0
    do(c, 1, c.edits.undo)
    assert net.has_node(b) and net.find_link(a, "gen", b, "gen") is not None
    assert net.gate_params(b, "gen") == {
        "theta": 0.3,
        "minimum": -0.5,
        "maximum": 2.0,
        "amp": 1.5,
        "fact": "sigmoid",
    }
    assert c.dirty


@pytest.mark.parametrize(
    "action,args",
    [
        ("edits.set_gate", ("gen",)),
        ("stepper.step", ("0",)),
        ("stepper.step", ("2.5",)),
        ("stepper.set_rate", ("-1",)),
        ("edits.rename", ("",)),
        ("edits.set_params", ('{"nope": 1}',)),
        ("files.save_as", ("../evil",)),
        ("edits.set_link", ("nan", "0,0,0,0")),
    ],
)
def test_bad_input_is_refused_and_changes_nothing(ctl: Any, action: str, args: tuple) -> None:
    c, port = ctl
    role, name = action.split(".")
    handler = getattr(getattr(c, role), name)
    net = c.net
    do(c, 1, c.edits.select, [uid(c, "a")])
    if action == "edits.set_link":
        c.clients[1].link = net.links()[0]
    before = (net.version, net.step_count, c.rate, c.runner.history.can_undo)
    if action == "edits.set_gate":
        res = do(c, 1, handler, *args, theta="abc", minimum="0", maximum="1", amp="1", fact="relu")
    else:
        res = do(c, 1, handler, *args)
    assert isinstance(res, Exception)
    assert port.notes[-1][0] == "Refused" and port.notes[-1][2] == "red"
    assert (net.version, net.step_count, c.rate, c.runner.history.can_undo) == before


def test_min_above_max_is_refused(ctl: Any) -> None:
    c, port = ctl
    a = uid(c, "a")
    do(c, 1, c.edits.select, [a])
    old = c.net.gate_params(a, "gen")
    do(c, 1, c.edits.set_gate, "gen", theta="0", minimum="2", maximum="1", amp="1", fact="relu")
    assert "above maximum" in port.notes[-1][1]
    assert c.net.gate_params(a, "gen") == old


def test_step_back_monitors_and_csv(ctl: Any) -> None:
    c, port = ctl
    net = c.net
    a = uid(c, "a")
    net.set_gate_output(a, "gen", 1.0)
    do(c, 1, c.edits.select, [a])
    mid = do(c, 1, c.monitors.add, "slot", "gen")
    do(c, 1, c.stepper.step, "3")
    assert net.step_count == 3 and port.status.step == 3
    assert port.activity[-1].step == 3
    do(c, 1, c.stepper.step_back, 2)
    assert net.step_count == 1
    assert c.runner.monitors.get(mid).steps == [1]  # core records after each step
    assert c.runner.can_step_back == 1
    text = do(c, 1, c.monitors.export_csv)
    assert text.splitlines()[0] == "step,a.gen" and port.downloads[-1][0] == "monitors.csv"


def test_reset_clears_step_back_history(ctl: Any) -> None:
    c, port = ctl
    net = c.net
    a = uid(c, "a")
    net.set_gate_output(a, "gen", 1.0)
    do(c, 1, c.stepper.step, "4")
    assert net.step_count == 4 and c.runner.can_step_back == 4
    do(c, 1, c.stepper.reset)
    assert net.step_count == 0 and c.runner.can_step_back == 0
    refused = do(c, 1, c.stepper.step_back, 1)
    assert str(refused) == "no earlier step is stored"
    assert net.step_count == 0 and net.gate(a) == 0.0  # not back to the steps before Reset
    assert port.notes[-1][1] == "no earlier step is stored"
    do(c, 1, c.stepper.step, "2")
    assert do(c, 1, c.stepper.step_back, 5) == 2 and net.step_count == 0


def test_run_until_monitor_condition_stops(ctl: Any) -> None:
    c, port = ctl
    net = c.net
    b = uid(c, "b")
    do(c, 1, c.edits.select, [b])
    mid = do(c, 1, c.monitors.add, "gate", "gen")
    c.session.before_step = lambda n: n.set_gate_output(uid(c, "a"), "gen", 1.0)
    do(c, 1, c.stepper.set_condition, kind="monitor crosses up", monitor=mid, value="0.5")
    assert c.runner.conditions and c.runner.conditions[0].monitor == mid
    done = do(c, 1, c.stepper.step, "50")
    # the monitor reads 0 after step 1 and 0.5 after step 2: it crossed 0.5 upwards there
    assert done == 2 and net.gate(b, "gen") == 0.5  # stopped at the crossing, not after 50
    assert port.notes[-1][0] == "Condition met" and "crossed 0.5" in port.notes[-1][1]


def test_nodespaces_enter_leave_and_breadcrumb(ctl: Any) -> None:
    c, port = ctl
    do(c, 1, c.edits.create, "node space", 5.0, 5.0, "inner")
    ns = c.clients[1].ns_selection[0]
    do(c, 1, c.edits.enter)
    assert port.status.breadcrumb == [("root", "root"), (ns, "inner")]
    do(c, 1, c.edits.create, "register", 0.0, 0.0, "deep")
    assert c.net.node(uid(c, "deep")).nodespace == ns
    do(c, 1, c.edits.leave)
    assert port.status.breadcrumb == [("root", "root")] and c.clients[1].ns_selection == [ns]
    do(c, 1, c.edits.set_activator, "por", "0.5")
    assert c.net.activators("root") == {"por": 0.5}


def test_files_save_open_new(ctl: Any, tmp_path: Path) -> None:
    c, port = ctl
    do(c, 1, c.files.save_as, "one")
    assert (tmp_path / "one.json").is_file() and not c.dirty
    do(c, 1, c.edits.create, "register", 3.0, 3.0, "extra")
    assert c.dirty and port.status.dirty
    do(c, 1, c.files.open, "one")
    assert not c.net.find_nodes("extra") and c.net.node_count == 3
    assert port.status.nets == ["one.json"]
    do(c, 1, c.files.new)
    assert c.net.node_count == 0 and c.session.path is None


def test_concurrent_posts_are_all_applied_in_one_thread(tmp_path: Path) -> None:
    c = Controller(Session(Nodenet()), tmp_path)
    c.start()
    try:
        c.call(None, c.connect, 1, FakePort())

        def worker(k: int) -> None:
            for j in range(25):
                c.post(1, c.edits.create, "register", float(k), float(j))

        threads = [threading.Thread(target=worker, args=(k,)) for k in range(8)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        c.flush()
        net = c.net
        assert net.node_count == 200
        assert len({net.node(u).position for u in net.nodes()}) == 200
    finally:
        c.stop()


def test_view_hit_test_projection_and_colours() -> None:
    net = _net()
    lay = build_layout(net, "root")
    assert hit_test(lay, (0.0, 0.0)).uid == uid_of(net, "a")
    assert hit_test(lay, (5.0, 5.0)).kind == "none"
    mid = lay.segments()[0].mean(axis=0)
    assert hit_test(lay, tuple(mid)).kind == "link"
    # a top-down camera at (0, 0, 10) looking at the origin sees the origin in the centre
    wxyz = (0.0, 1.0, 0.0, 0.0)  # 180° about x: camera +z (forward) points down
    uv = project(np.array([[0.0, 0.0], [1.0, 1.0]]), wxyz, (0, 0, 10), 1.0, 1.0)
    assert np.allclose(uv[0], 0.5) and uv[1, 0] > 0.5 and uv[1, 1] < 0.5
    c = activation_colors(np.array([-1.0, 0.0, 1.0, np.nan]))
    assert len({tuple(x) for x in c[:3]}) == 3 and tuple(c[3]) == tuple(c[1])


def uid_of(net: Nodenet, name: str) -> str:
    return net.find_nodes(name)[0]


def test_native_module_types_and_reload_notice(tmp_path: Path) -> None:
    from app.editor import EditorPanel
    from core.nodenet.native import NativeModules

    folder = tmp_path / "natives"
    folder.mkdir()
    src = (
        "from core.nodenet.native import native_module\n"
        "@native_module(slots=['gen'], gates=['gen'])\n"
        "def Doubler(node, net):\n"
        "    node.set_gate('gen', 2 * node.slot('gen'))\n"
    )
    (folder / "doubler.py").write_text(src)
    natives = NativeModules(folder)
    natives.load()
    panel = EditorPanel(Session(Nodenet()), tmp_path, natives=natives)
    c = panel.controller
    port = FakePort()
    do(c, None, c.connect, 1, port)
    uid_ = do(c, 1, c.edits.create, "Doubler", 1.0, 2.0)
    assert c.net.node(uid_).type == "Doubler"
    (folder / "doubler.py").write_text(src.replace("2 *", "3 *"))
    natives.load()  # what the watcher does on a change
    fut = c._q.get_nowait()
    c.handle(*fut)
    assert port.notes[-1][0] == "Native modules" and "Doubler" in port.notes[-1][1]
    (folder / "doubler.py").write_text("this is not python")
    natives.load()
    c.handle(*c._q.get_nowait())
    assert port.notes[-1][2] == "red" and "doubler.py" in port.notes[-1][1]


# ---------------------------------------------------------------------- on core's Runner
def test_edits_are_core_commands_in_one_shared_history(ctl: Any) -> None:
    from core.nodenet import commands

    c, _ = ctl
    net = c.net
    do(c, 1, c.edits.create, "register", 1.0, 1.0, "ui-made")
    # another front end edits the same net through the same runner
    other = c.runner.edit(commands.CreateNode("register", "root", "api-made", (2.0, 2.0)))
    assert c.runner.history.can_undo
    # the UI undoes the API's edit first: one history
    assert do(c, 1, c.edits.undo) == "create node"
    assert not net.has_node(other) and net.find_nodes("ui-made")
    assert c.runner.undo() == "create node"  # and the API undoes the UI's
    assert not net.find_nodes("ui-made")
    do(c, 1, c.edits.redo)
    assert net.find_nodes("ui-made")


def test_delete_node_and_node_space_is_one_undo_step(ctl: Any) -> None:
    c, _ = ctl
    net = c.net
    ns = do(c, 1, c.edits.create, "node space", 5.0, 5.0, "inner")
    do(c, 1, c.edits.enter, ns)
    inner = do(c, 1, c.edits.create, "register", 0.0, 0.0, "deep")
    do(c, 1, c.edits.leave)
    a = uid(c, "a")
    do(c, 1, c.edits.link, a, "gen", inner, "gen", "0.7")
    do(c, 1, c.edits.select, [a], [ns])
    assert do(c, 1, c.edits.delete) == 2
    assert not net.has_node(a) and not net.has_nodespace(ns) and not net.has_node(inner)
    do(c, 1, c.edits.undo)
    assert net.has_nodespace(ns) and net.node(inner).nodespace == ns
    lid = net.find_link(a, "gen", inner, "gen")
    assert lid is not None and net.link_info(lid).weight == 0.7


def test_run_steps_in_the_runner_thread_and_stops_at_condition(tmp_path: Path) -> None:
    c = Controller(Session(_net()), tmp_path)
    c.start()
    port = FakePort()
    try:
        c.call(None, c.connect, 1, port)
        c.call(1, c.stepper.set_condition, kind="at step", step="5")
        c.call(1, c.stepper.run, 200)
        assert c.runner.wait(limit())  # the runner's own thread stopped at the condition
        assert c.net.step_count == 5 and c.runner.stop_reason == "reached step 5"
        c.flush()
        _wait(lambda: any(n[0] == "Condition met" for n in port.notes))
        _wait(lambda: c.published_step == 5)  # the controller published the last step
        c.call(1, c.stepper.set_condition, kind="none")
        c.call(1, c.stepper.run, 50)
        _wait(lambda: c.net.step_count >= 8)
        c.call(1, c.stepper.pause)
        assert not c.runner.running
        n = c.net.step_count
        assert c.call(1, c.stepper.step_back, 2) == 2 and c.net.step_count == n - 2
    finally:
        c.stop()


def _wait(cond: Any) -> None:
    wait_until(cond, what="the controller's state", interval=0.01)


def test_monitors_are_saved_with_the_net_and_restored_on_open(ctl: Any, tmp_path: Path) -> None:
    from core.nodenet.persist import load_net_file

    c, port = ctl
    do(c, 1, c.edits.select, [uid(c, "b")])
    do(c, 1, c.monitors.add, "gate", "gen")
    do(c, 1, c.monitors.add, "slot", "gen")
    do(c, 1, c.files.save_as, "with_monitors")
    _, models = load_net_file(tmp_path / "with_monitors.json")
    assert [(m.kind, m.name) for m in models] == [("gate", "b.gen"), ("slot", "b.gen")]
    do(c, 1, c.files.new)
    assert len(c.runner.monitors) == 0
    do(c, 1, c.files.open, "with_monitors")
    assert [m.name for m in c.runner.monitors] == ["b.gen", "b.gen"]
    assert port.status.monitors == [(m.id, m.name) for m in c.runner.monitors]
    do(c, 1, c.stepper.step, "2")
    assert all(len(m.values) == 2 for m in c.runner.monitors)


def test_python_monitor_on_loopback(tmp_path: Path) -> None:
    c = Controller(Session(_net()), tmp_path, allow_python=True)
    port = FakePort()
    do(c, None, c.connect, 1, port)
    assert port.status.python_monitors
    mid = do(c, 1, c.monitors.add_custom, "net.step_count * 2 + net.gate(net.find_nodes('a')[0])")
    do(c, 1, c.stepper.step, "3")
    assert c.runner.monitors.get(mid).values == [2.0, 4.0, 6.0]
    bad = do(c, 1, c.monitors.add_custom, "1 +")
    assert isinstance(bad, Exception) and "not valid Python" in port.notes[-1][1]
    do(c, 1, c.files.save_as, "py")
    c2 = Controller(Session(Nodenet()), tmp_path, allow_python=True)
    do(c2, None, c2.connect, 1, FakePort())
    do(c2, 1, c2.files.open, "py")
    assert [m.model.kind for m in c2.runner.monitors] == ["custom"]


def test_python_monitor_refused_when_not_on_loopback(tmp_path: Path) -> None:
    """A server bound to another interface never evaluates Python from the UI or a file."""
    from app.editor import EditorPanel
    from core.nodenet.persist import MonitorModel, load_net_file, save_net

    net = _net()
    save_net(net, tmp_path / "py.json", [MonitorModel(kind="custom", expression="net.step_count")])
    panel = EditorPanel(Session(Nodenet()), tmp_path, allow_python=True)

    class NotLoopback:  # what EditorPanel.start reads from the app server
        loopback = False

    panel.start(NotLoopback())
    c = panel.controller
    try:
        assert not c.allow_python and not c.runner.monitors.allow_python
        port = FakePort()
        c.call(None, c.connect, 1, port)
        with pytest.raises(Exception, match="loopback"):
            c.call(1, c.monitors.add_custom, "net.step_count")
        _wait(lambda: bool(port.notes))
        assert port.notes[-1][0] == "Refused" and len(c.runner.monitors) == 0
        assert port.status is not None and not port.status.python_monitors
        # core refuses it too, whatever the UI does
        with pytest.raises(Exception, match="disabled"):
            c.runner.monitors.add_custom(c.net, "net.step_count")
        c.call(1, c.files.open, "py")  # the file's custom monitor is kept, not evaluated ...
        assert len(c.runner.monitors) == 0 and port.notes[-1][0] == "Monitor not loaded"
        c.call(1, c.files.save)  # ... and saving writes it back unchanged
        assert [m.kind for m in load_net_file(tmp_path / "py.json")[1]] == ["custom"]
    finally:
        panel.stop()


def test_loopback_app_server_allows_python_monitors(tmp_path: Path) -> None:
    from app.editor import EditorPanel
    from app.server import AppServer

    panel = EditorPanel(Session(_net()), tmp_path)
    server = AppServer([panel], host="127.0.0.1", port=0)
    try:
        assert server.loopback and panel.controller.allow_python
    finally:
        server.stop()


def test_links_into_other_node_spaces_are_drawn_to_spaces_and_portals() -> None:
    from app.editor.view import xheads

    net = Nodenet()
    a = net.create_node("register", name="a", position=(0, 0))
    child = net.create_nodespace("root", "child", (10, 0))
    deep = net.create_nodespace(child, "deep", (0, 0))
    d = net.create_node("register", deep, name="d", position=(0, 0))
    other = net.create_nodespace("root", "other", (0, 10))
    o = net.create_node("register", other, name="o", position=(3, 3))
    net.create_link(a, "gen", d, "gen", 0.5)  # into a grandchild: drawn to the child space
    net.create_link(o, "gen", d, "gen", -0.4)  # between two other spaces: not in root's view
    net.create_link(o, "gen", a, "gen", 0.3)  # from a child space
    root = build_layout(net, "root")
    assert sorted(root.x_out.tolist()) == [False, True] and root.portal_uids == []
    k = root.x_out.tolist().index(True)
    assert np.allclose(root.x_end[k], (10, 0))  # the child space's square
    assert np.allclose(root.x_end[1 - k], (0, 10))
    # "child" holds no node itself: links that only pass through it are not drawn there
    mid = build_layout(net, child)
    assert mid.portal_uids == [] and mid.x_ids == []
    # seen from "other": o -> d leads to the "deep" portal, o -> a to the root portal
    side = build_layout(net, other)
    assert sorted(side.portal_uids) == sorted([deep, "root"]) and side.x_out.all()
    assert sorted(side.portal_names) == ["deep", "root"]
    seg = side.xsegments()
    assert {tuple(p) for p in seg[:, 1]} == {tuple(p) for p in side.portal_pos}
    tip, _ = xheads(side)
    assert len(tip) == 2
    assert hit_test(side, tuple(side.portal_pos[0])).kind == "portal"


def test_click_on_portal_enters_its_node_space(tmp_path: Path) -> None:
    net = _net()
    other = net.create_nodespace("root", "other", (0, 20))
    o = net.create_node("register", other, name="o", position=(0, 0))
    net.create_link(uid_of(net, "a"), "gen", o, "gen", 1.0)
    c = Controller(Session(net), tmp_path)
    port = FakePort()
    do(c, None, c.connect, 1, port)
    do(c, 1, c.edits.enter, other)
    lay = c.clients[1].layout
    assert lay.portal_uids == ["root"]
    assert do(c, 1, c.edits.click, *map(float, lay.portal_pos[0])) == "portal"
    assert c.clients[1].nodespace == "root"


@pytest.mark.parametrize(
    "host,expected",
    [
        ("127.0.0.1", True),
        ("127.0.0.2", True),
        ("::1", True),
        ("localhost", True),
        ("0.0.0.0", False),
        ("192.168.1.5", False),
        ("::", False),
        ("example.org", False),
    ],
)
def test_is_loopback(host: str, expected: bool) -> None:
    from app.server import is_loopback

    assert is_loopback(host) is expected


def test_link_mesh_has_a_wedge_and_a_head_per_link() -> None:
    from app.editor.view import link_mesh

    seg = np.array([[[0, 0], [10, 0]], [[0, 0], [0, 5]], [[1, 1], [4, 1]]], float)
    tip = np.array([[9, 0], [0, 4], [3, 1]], float)
    neg = np.array([False, True, False])
    v, f = link_mesh(seg, np.full(3, 0.4), tip, 0.5, neg, -0.1)
    assert v.shape == (2 * 6 + 7, 3) and np.all(v[:, 2] == np.float32(-0.1))
    assert len(f) == 2 * 2 + 3 and f.max() == len(v) - 1  # arrows: 2 triangles, bars: 3
    assert np.allclose(v[3, :2], (9.5, 0))  # the first arrow's head points along its link
