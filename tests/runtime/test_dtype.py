"""float32 nets (issue 17, item 2): the dtype is the net's, saved in its file (absent means
float64, so older files load as they were), and carried by snapshots and the batch."""

from __future__ import annotations

import json

import numpy as np
import pytest

from core.nodenet import Nodenet, NodenetError
from core.nodenet.persist import dumps, loads_net, net_to_model


def small(dtype: str) -> tuple[Nodenet, list[str]]:
    net = Nodenet(seed=2, dtype=dtype)
    a, b = net.create_node("register"), net.create_node("concept")
    s = net.create_node("sensor", params={"datasource": "x"})
    net.create_link(a, "gen", b, "gen", 0.1)
    net.create_link(b, "por", a, "gen", 3.0)
    net.create_link(s, "gen", a, "gen", 0.5)
    net.set_datasources({"x": 0.3})
    net.set_gate_output(a, "gen", 1.0)
    return net, [a, b, s]


def test_a_float32_net_computes_in_float32() -> None:
    net, (a, b, s) = small("float32")
    assert net.dtype == "float32"
    net.step(3)
    snap = net.snapshot()
    assert snap.g_out.dtype == np.float32 and snap.s_in.dtype == np.float32
    # by hand in float32: step 1 a = 0.5·0.3 (sensor gen was 0), b = 0.1·1; step 2 ...
    f = np.float32
    a1, b1 = f(0.0) + f(0.5) * f(0.0), f(0.1) * f(1.0)
    s1 = f(0.3)
    a2, b2 = f(3.0) * b1 + f(0.5) * s1, f(0.1) * a1
    a3, b3 = min(f(3.0) * b2 + f(0.5) * s1, f(1.0)), f(0.1) * a2
    assert (net.gate(a), net.gate(b), net.gate(s)) == (float(a3), float(b3), float(s1))
    # parameters and weights stay exactly as set
    assert net.get_link_weights(net.links()).tolist() == [0.1, 3.0, 0.5]


def test_float32_and_float64_nets_agree_closely() -> None:
    (n64, u), (n32, _) = small("float64"), small("float32")
    for _ in range(20):
        n64.step(), n32.step()
        assert np.allclose(n64.snapshot().g_out, n32.snapshot().g_out, rtol=1e-6, atol=1e-7)
    assert n64.gate(u[0]) != n32.gate(u[0]) or n64.gate(u[1]) != n32.gate(u[1])


def test_the_dtype_is_saved_and_absent_means_float64() -> None:
    n32, _ = small("float32")
    n32.step(2)
    text = dumps(net_to_model(n32, include_state=True))
    assert json.loads(text)["dtype"] == "float32"
    back, _ = loads_net(text, "f32.json")
    assert back.dtype == "float32"
    assert back.snapshot().g_out.tobytes() == n32.snapshot().g_out.tobytes()
    back.step(3), n32.step(3)
    assert back.snapshot().g_out.tobytes() == n32.snapshot().g_out.tobytes()
    n64, _ = small("float64")
    plain = dumps(net_to_model(n64))
    assert "dtype" not in json.loads(plain)  # float64 files are as they were
    assert loads_net(plain, "f64.json")[0].dtype == "float64"


@pytest.mark.parametrize("bad", ["float16", "int32", "double", 32])
def test_a_bad_dtype_is_refused(bad) -> None:  # noqa: ANN001
    with pytest.raises(NodenetError, match="dtype must be one of float64, float32"):
        Nodenet(dtype=bad)
    text = dumps(net_to_model(small("float64")[0]))
    doc = json.loads(text)
    doc["dtype"] = bad
    with pytest.raises(NodenetError, match=r"at \$\.dtype"):
        loads_net(json.dumps(doc), "bad.json")


def test_a_float64_snapshot_restores_into_a_float32_net() -> None:
    n64, _ = small("float64")
    n32, _ = small("float32")
    n64.step(4)
    n32.restore(n64.snapshot())
    assert np.array_equal(n32.snapshot().g_out, n64.snapshot().g_out.astype(np.float32))
    assert n32.snapshot().g_out.dtype == np.float32


def test_the_cli_runs_and_describes_a_float32_file(tmp_path) -> None:  # noqa: ANN001
    import io

    from core.cli import main
    from core.nodenet.persist import save_net

    net, _ = small("float32")
    path = tmp_path / "f32.json"
    save_net(net, path)
    out, err = io.StringIO(), io.StringIO()
    assert main(["info", str(path)], out, err) == 0, err.getvalue()
    assert out.getvalue().splitlines()[0] == "net 'net': 3 nodes, 3 links (float32)"
    out, err = io.StringIO(), io.StringIO()
    assert main(["run", str(path), "--steps", "5"], out, err) == 0, err.getvalue()
