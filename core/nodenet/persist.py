"""The saved-net file format (pydantic v2 models), atomic saving and validating loading."""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    SerializerFunctionWrapHandler,
    ValidationError,
    model_serializer,
)

from ..files import atomic_write_text, json_path
from .errors import NetFileError, NodenetError
from .net import ROOT, Nodenet
from .registry import NodeTypeRegistry
from .types import ACTIVATION_FUNCTIONS

FORMAT_VERSION = 1
FactName = Literal["threshold", "sigmoid", "tanh", "relu", "absolute", "step", "identity"]
assert set(FactName.__args__) == set(ACTIVATION_FUNCTIONS)  # type: ignore[attr-defined]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class GateParams(_Model):
    """Gate parameters that differ from the node type's defaults."""

    theta: float | None = None
    minimum: float | None = None
    maximum: float | None = None
    amp: float | None = None
    fact: FactName | None = None


class NodespaceModel(_Model):
    """A node space; ``root`` has no parent."""

    uid: str = Field(min_length=1)
    name: str
    parent: str | None
    position: tuple[float, float] = (0.0, 0.0)
    own_io: bool = False
    activators: dict[str, float] = Field(default_factory=dict)


class NodeModel(_Model):
    """A node with its type, place, parameters and non-default gate parameters."""

    uid: str = Field(min_length=1)
    type: str
    name: str
    nodespace: str
    position: tuple[float, float] = (0.0, 0.0)
    parameters: dict[str, Any] = Field(default_factory=dict)
    gates: dict[str, GateParams] = Field(default_factory=dict)
    state: dict[str, Any] = Field(default_factory=dict)


class LinkModel(_Model):
    """A link from ``source.gate`` to ``target.slot`` with weight and st = (x, y, z, t)."""

    source: str
    gate: str
    target: str
    slot: str
    weight: float
    st: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)


class MonitorModel(_Model):
    """A monitor definition (values are not saved; export them as CSV or .npz)."""

    kind: Literal["gate", "slot", "link", "activator", "datasource", "custom"]
    name: str = ""
    node: str | None = None
    gate: str | None = None
    slot: str | None = None
    target: str | None = None
    nodespace: str | None = None
    gate_type: str | None = None
    datasource: str | None = None
    expression: str | None = None


class StateModel(_Model):
    """The dynamic state (a net's ``NetState`` by uid): the step, non-zero gate outputs, slot
    inputs and DataSource values, kernel node states and the random generator. Node states
    are saved with the nodes; what every step recomputes (gate inputs, activators,
    DataTargets) is not saved."""

    step: Annotated[int, Field(ge=0)]
    gates: dict[str, dict[str, float]] = Field(default_factory=dict)
    slots: dict[str, dict[str, float]] = Field(default_factory=dict)
    datasources: dict[str, dict[str, float]] = Field(default_factory=dict)
    kernels: dict[str, dict[str, dict[str, Any]]] = Field(
        default_factory=dict,
        description="per kernel node type, uid -> the node's kernel state (nodes at rest omitted)",
    )
    rng: dict[str, Any] | None = Field(
        None, description="numpy bit-generator state; absent: the generator as seeded"
    )
    uids: tuple[Annotated[int, Field(ge=0)], Annotated[int, Field(ge=0)]] | None = Field(
        None,
        description="how far fresh node and node-space uids have counted (n<k>, s<k>), so "
        "nodes made after a load get the uids the original would have given them; absent: "
        "fresh uids fill the gaps",
    )

    @model_serializer(mode="wrap")
    def _compact(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        # written only when there is something to say, so files without them stay as they were
        data = handler(self)
        if not data.get("kernels"):
            data.pop("kernels", None)
        if data.get("rng") is None:
            data.pop("rng", None)
        if data.get("uids") is None:
            data.pop("uids", None)
        return data


class NetFile(_Model):
    """A saved node net (``format_version`` 1)."""

    format_version: Literal[1]
    name: str
    seed: int = 0
    nodespaces: list[NodespaceModel]
    nodes: list[NodeModel] = Field(default_factory=list)
    links: list[LinkModel] = Field(default_factory=list)
    monitors: list[MonitorModel] = Field(default_factory=list)
    state: StateModel | None = None


def schema() -> dict[str, Any]:
    """The JSON Schema of the net file format (kept in docs/net.schema.json)."""
    return NetFile.model_json_schema()


def schema_text() -> str:
    return json.dumps(schema(), indent=2, sort_keys=True) + "\n"


def node_model(net: Nodenet, uid: str) -> NodeModel:
    """One node as saved: type, place, parameters, non-default gate parameters and state."""
    info = net.node(uid)
    t = net.types[info.type]
    gates: dict[str, GateParams] = {}
    for g in t.gates:
        have = net.gate_params(uid, g)
        default = t.defaults_for(g).as_dict()
        diff = {k: v for k, v in have.items() if v != default[k]}
        if diff:
            gates[g] = GateParams(**diff)
    return NodeModel(
        uid=uid,
        type=info.type,
        name=info.name,
        nodespace=info.nodespace,
        position=info.position,
        parameters=info.parameters,
        gates=gates,
        state=net.node_state(uid),
    )


def link_model(net: Nodenet, lid: int) -> LinkModel:
    """One link as saved."""
    li = net.link_info(lid)
    return LinkModel(
        source=li.source, gate=li.gate, target=li.target, slot=li.slot, weight=li.weight, st=li.st
    )


# ---------------------------------------------------------------------- net -> model
def net_to_model(
    net: Nodenet, monitors: Sequence[MonitorModel] = (), include_state: bool = False
) -> NetFile:
    """Describe ``net`` as a :class:`NetFile` (nodes in creation order, links by id)."""
    with net.lock:
        spaces = []
        for uid in net.nodespaces():
            info = net.nodespace(uid)
            spaces.append(
                NodespaceModel(
                    uid=uid,
                    name=info.name,
                    parent=info.parent,
                    position=info.position,
                    own_io=net.nodespace_owns_io(uid) if uid != ROOT else False,
                    activators=net.activators(uid),
                )
            )
        nodes = [node_model(net, uid) for uid in net.nodes()]
        links = [link_model(net, lid) for lid in net.links()]
        state = None
        if include_state:
            g_state: dict[str, dict[str, float]] = {}
            s_state: dict[str, dict[str, float]] = {}
            for uid in net.nodes():
                gv = {g: v for g, v in net.gates(uid).items() if v != 0.0}
                sv = {s: v for s, v in net.slots(uid).items() if v != 0.0}
                if gv:
                    g_state[uid] = gv
                if sv:
                    s_state[uid] = sv
            rng = net.rng.bit_generator.state
            fresh = np.random.default_rng(net.seed).bit_generator.state
            state = StateModel(
                step=net.step_count,
                gates=g_state,
                slots=s_state,
                datasources=net.datasources(),
                kernels=net.kernel_states(),
                rng=None if rng == fresh else rng,
                uids=net.uid_counters() if any(net.uid_counters()) else None,
            )
        return NetFile(
            format_version=FORMAT_VERSION,
            name=net.name,
            seed=net.seed,
            nodespaces=spaces,
            nodes=nodes,
            links=links,
            monitors=list(monitors),
            state=state,
        )


def dumps(model: NetFile) -> str:
    """The canonical text of a net file (deterministic: save → load → save is identical)."""
    return json.dumps(model.model_dump(mode="json"), indent=1, ensure_ascii=False) + "\n"


def save_net(
    net: Nodenet,
    path: str | os.PathLike[str],
    monitors: Sequence[MonitorModel] = (),
    include_state: bool = False,
) -> None:
    """Save ``net`` atomically as JSON."""
    atomic_write_text(path, dumps(net_to_model(net, monitors, include_state)))


# ---------------------------------------------------------------------- model -> net
def parse_net_text(text: str, path: str = "<text>") -> NetFile:
    """Validate the text of a net file; raises :class:`NetFileError` with the JSON path."""

    def no_constants(token: str) -> Any:
        raise ValueError(f"{token} is not a valid number in a net file")

    try:
        raw = json.loads(text, parse_constant=no_constants)
    except json.JSONDecodeError as exc:
        raise NetFileError(path, f"line {exc.lineno} column {exc.colno}", exc.msg) from None
    except (TypeError, ValueError) as exc:
        raise NetFileError(path, "$", str(exc)) from None
    if isinstance(raw, dict) and "format_version" in raw and raw["format_version"] != 1:
        raise NetFileError(
            path,
            "$.format_version",
            f"unsupported format version {raw['format_version']!r} (this program reads 1)",
        )
    try:
        return NetFile.model_validate(raw)
    except ValidationError as exc:
        err = exc.errors()[0]
        raise NetFileError(path, json_path(err["loc"]), err["msg"]) from None


def model_to_net(
    model: NetFile,
    path: str = "<net>",
    prepare: Callable[[Nodenet], None] | None = None,
    registry: NodeTypeRegistry | None = None,
) -> Nodenet:
    """Build a fresh net from a validated model; raises :class:`NetFileError` on bad content.

    The net starts with every node type of ``registry`` (default: every type the project
    ships, ``core.nodenet.registry.SHIPPED``; native modules add theirs in a child registry).
    ``prepare`` runs on the empty net first (another way to register types).
    """
    net = Nodenet(seed=model.seed, name=model.name, registry=registry)
    if prepare is not None:
        prepare(net)
    where = "$"
    try:
        spaces = {s.uid: (k, s) for k, s in enumerate(model.nodespaces)}
        if ROOT not in spaces:
            raise NetFileError(path, "$.nodespaces", "the root node space 'root' is missing")
        k_root, root = spaces[ROOT]
        if root.parent is not None:
            raise NetFileError(path, f"$.nodespaces[{k_root}].parent", "root has no parent")
        if len(spaces) != len(model.nodespaces):
            seen: set[str] = set()
            for k, s in enumerate(model.nodespaces):
                if s.uid in seen:
                    raise NetFileError(path, f"$.nodespaces[{k}].uid", f"duplicate uid {s.uid!r}")
                seen.add(s.uid)
        net.rename_nodespace(ROOT, root.name)
        net.move_nodespace(ROOT, root.position)
        created = {ROOT}
        pending = [s for s in model.nodespaces if s.uid != ROOT]
        while pending:  # parents may come after children in a hand-written file
            progress = False
            for s in list(pending):
                if s.parent in created:
                    where = f"$.nodespaces[{spaces[s.uid][0]}]"
                    net.create_nodespace(s.parent, s.name, s.position, uid=s.uid, own_io=s.own_io)
                    created.add(s.uid)
                    pending.remove(s)
                    progress = True
            if not progress:
                s = pending[0]
                raise NetFileError(
                    path,
                    f"$.nodespaces[{spaces[s.uid][0]}].parent",
                    f"unknown parent node space {s.parent!r} (or a cycle)",
                )
        for k, s in enumerate(model.nodespaces):
            for g, v in s.activators.items():
                where = f"$.nodespaces[{k}].activators.{g}"
                net.set_activator(s.uid, g, v)
        for k, n in enumerate(model.nodes):
            where = f"$.nodes[{k}]"
            uid = net.create_node(n.type, n.nodespace, n.name, n.position, n.parameters, uid=n.uid)
            for g, gp in n.gates.items():
                where = f"$.nodes[{k}].gates.{g}"
                net.set_gate_params(uid, g, **gp.model_dump(exclude_none=True))
            if n.state:
                net.set_state(uid, n.state)
        where = "$.links"
        if model.links:
            for k, li in enumerate(model.links):
                where = f"$.links[{k}]"
                net.find_link(li.source, li.gate, li.target, li.slot)  # validates ends
            where = "$.links"
            net.create_links(
                [li.source for li in model.links],
                [li.gate for li in model.links],
                [li.target for li in model.links],
                [li.slot for li in model.links],
                [li.weight for li in model.links],
                [li.st for li in model.links],
            )
        if model.state is not None:
            st = model.state
            for uid, gv in st.gates.items():
                for g, v in gv.items():
                    where = f"$.state.gates.{uid}.{g}"
                    net.set_gate_output(uid, g, v)
            for uid, sv in st.slots.items():
                for s_name, v in sv.items():
                    where = f"$.state.slots.{uid}.{s_name}"
                    net.set_slot_input(uid, s_name, v)
            for ns, values in st.datasources.items():
                where = f"$.state.datasources.{ns}"
                net.set_datasources(values, ns)
            for kind, per in st.kernels.items():
                where = f"$.state.kernels.{kind}"
                net.set_kernel_states({kind: per})
            if st.rng is not None:
                where = "$.state.rng"
                try:
                    net.rng.bit_generator.state = st.rng
                except (TypeError, ValueError, KeyError) as exc:
                    raise NodenetError(f"not a random generator state: {exc}") from None
            if st.uids is not None:
                where = "$.state.uids"
                net.set_uid_counters(*st.uids)
            net.step_count = st.step
    except NetFileError:
        raise
    except NodenetError as exc:
        raise NetFileError(path, where, str(exc)) from None
    return net


Prepare = Callable[[Nodenet], None]


def loads_net(
    text: str,
    path: str = "<text>",
    prepare: Prepare | None = None,
    registry: NodeTypeRegistry | None = None,
) -> tuple[Nodenet, list[MonitorModel]]:
    """Parse and build a net from text; returns the net and its monitor definitions."""
    model = parse_net_text(text, path)
    return model_to_net(model, path, prepare, registry), list(model.monitors)


def load_net_file(
    path: str | os.PathLike[str],
    prepare: Prepare | None = None,
    registry: NodeTypeRegistry | None = None,
) -> tuple[Nodenet, list[MonitorModel]]:
    """Load a net file; returns the net and its monitor definitions.

    This is the one loader of the project: the CLI, the editor, the world view, sweeps, Ray
    actors and the tests all come here, with the shipped registry or a child of it that also
    holds the user's native modules (``NativeModules.registry``).
    """
    p = str(path)
    try:
        text = Path(p).read_text(encoding="utf-8")
    except OSError as exc:
        raise NetFileError(p, "$", f"cannot read file: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise NetFileError(p, "$", f"not UTF-8 text: {exc.reason}") from None
    return loads_net(text, p, prepare, registry)


def load_net(
    path: str | os.PathLike[str],
    prepare: Prepare | None = None,
    registry: NodeTypeRegistry | None = None,
) -> Nodenet:
    """Load a net file (monitor definitions are dropped; see :func:`load_net_file`)."""
    return load_net_file(path, prepare, registry)[0]
