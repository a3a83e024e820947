"""The saved-net file format (pydantic v2 models), atomic saving and validating loading.

Loading goes through the project's validation layer (core/validation.py): the text is read
with :func:`core.validation.read_json` (nesting at most :data:`NET_DEPTH` levels, finite
numbers, text that can be saved), then validated strictly (no ``true`` for a number, no
``1.0`` for a whole number) with numbers that configure the net limited to
``MAX_MAGNITUDE``. A file that loads can be saved and loaded again to the same state."""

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

from ..files import atomic_write_text
from ..validation import (
    NET_DEPTH,
    Count,
    DocumentError,
    Float,
    Magnitude,
    RngState,
    Seed,
    Version,
    check_tree,
    describe,
    problem_of,
    read_json,
)
from .errors import BulkError, NetFileError, NodenetError
from .net import ROOT, Nodenet
from .registry import NodeTypeRegistry
from .types import ACTIVATION_FUNCTIONS

FORMAT_VERSION = 1
Position = tuple[Magnitude, Magnitude]
FactName = Literal["threshold", "sigmoid", "tanh", "relu", "absolute", "step", "identity"]
assert set(FactName.__args__) == set(ACTIVATION_FUNCTIONS)  # type: ignore[attr-defined]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class GateParams(_Model):
    """Gate parameters that differ from the node type's defaults."""

    theta: Magnitude | None = None
    minimum: Magnitude | None = None
    maximum: Magnitude | None = None
    amp: Magnitude | None = None
    fact: FactName | None = None


class NodespaceModel(_Model):
    """A node space; ``root`` has no parent."""

    uid: str = Field(min_length=1)
    name: str
    parent: str | None
    position: Position = (0.0, 0.0)
    own_io: bool = False
    activators: dict[str, Magnitude] = Field(default_factory=dict)


class NodeModel(_Model):
    """A node with its type, place, parameters and non-default gate parameters."""

    uid: str = Field(min_length=1)
    type: str
    name: str
    nodespace: str
    position: Position = (0.0, 0.0)
    parameters: dict[str, Any] = Field(default_factory=dict)
    gates: dict[str, GateParams] = Field(default_factory=dict)
    state: dict[str, Any] = Field(default_factory=dict)


class LinkModel(_Model):
    """A link from ``source.gate`` to ``target.slot`` with weight and st = (x, y, z, t)."""

    source: str
    gate: str
    target: str
    slot: str
    weight: Magnitude
    st: tuple[Magnitude, Magnitude, Magnitude, Magnitude] = (0.0, 0.0, 0.0, 0.0)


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

    step: Annotated[int, Field(ge=0, le=2**63 - 1)]
    gates: dict[str, dict[str, Float]] = Field(default_factory=dict)
    slots: dict[str, dict[str, Float]] = Field(default_factory=dict)
    datasources: dict[str, dict[str, Magnitude]] = Field(default_factory=dict)
    kernels: dict[str, dict[str, dict[str, Any]]] = Field(
        default_factory=dict,
        description="per kernel node type, uid -> the node's kernel state (nodes at rest omitted)",
    )
    rng: RngState | None = Field(
        None, description="numpy bit-generator state; absent: the generator as seeded"
    )
    uids: tuple[Count, Count] | None = Field(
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

    format_version: Version
    name: str
    seed: Seed = 0
    dtype: Literal["float64", "float32"] = Field(
        "float64", description="number type of the activations (absent: float64)"
    )
    nodespaces: list[NodespaceModel]
    nodes: list[NodeModel] = Field(default_factory=list)
    links: list[LinkModel] = Field(default_factory=list)
    monitors: list[MonitorModel] = Field(default_factory=list)
    state: StateModel | None = None

    @model_serializer(mode="wrap")
    def _compact(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        # a float64 net's file has no dtype field, so such files stay as they were
        data = handler(self)
        if data.get("dtype") == "float64":
            data.pop("dtype")
        return data


def schema() -> dict[str, Any]:
    """The JSON Schema of the net file format (kept in docs/net.schema.json)."""
    return NetFile.model_json_schema()


def schema_text() -> str:
    """The net format's JSON Schema as text (``python -m core schema``; docs/net.schema.json)."""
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
        parameters=info.params,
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
def nodespace_model(net: Nodenet, uid: str) -> NodespaceModel:
    """Describe node space ``uid`` of ``net`` (its parent, name, place, io and activators)."""
    info = net.nodespace(uid)
    return NodespaceModel(
        uid=uid,
        name=info.name,
        parent=info.parent,
        position=info.position,
        own_io=net.nodespace_owns_io(uid) if uid != ROOT else False,
        activators=net.activators(uid),
    )


def net_to_model(
    net: Nodenet, monitors: Sequence[MonitorModel] = (), include_state: bool = False
) -> NetFile:
    """Describe ``net`` as a :class:`NetFile` (nodes in creation order, links by id)."""
    with net.lock:
        spaces = [nodespace_model(net, uid) for uid in net.nodespaces()]
        nodes = [node_model(net, uid) for uid in net.nodes()]
        cols = net.link_columns()  # checked values from the net: no need to validate again
        links = [
            LinkModel.model_construct(source=a, gate=b, target=c, slot=d, weight=w, st=st)
            for a, b, c, d, w, st in zip(
                cols["source"],
                cols["gate"],
                cols["target"],
                cols["slot"],
                cols["weight"],
                cols["st"],
                strict=True,
            )
        ]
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
            try:
                state = StateModel(
                    step=net.step_count,
                    gates=g_state,
                    slots=s_state,
                    datasources=net.datasources(),
                    kernels=net.kernel_states(),
                    rng=None if rng == fresh else rng,
                    uids=net.uid_counters() if any(net.uid_counters()) else None,
                )
            except ValidationError as exc:  # a diverged net: an activation overflowed
                p = problem_of(exc)
                raise NodenetError(
                    f"cannot save the net's state at {p.where}: {p.problem}"
                ) from None
        try:
            model = NetFile(
                format_version=FORMAT_VERSION,
                name=net.name,
                seed=net.seed,
                dtype=net.dtype,  # type: ignore[arg-type]
                nodespaces=spaces,
                nodes=nodes,
                links=links,
                monitors=list(monitors),
                state=state,
            )
        except ValidationError as exc:
            p = problem_of(exc)
            raise NodenetError(f"cannot save the net at {p.where}: {p.problem}") from None
        # node and kernel states come from code (scripts, native modules): JSON values only
        for k, n in enumerate(nodes):
            _saveable(n.state, f"$.nodes[{k}].state", 3)
        if state is not None:
            _saveable(state.kernels, "$.state.kernels", 2)
        return model


def _saveable(value: Any, where: str, depth: int) -> None:
    """Raise NodenetError unless ``value`` (at ``where``, a JSON path of ``depth`` parts) can
    be written as JSON and read back equal within the file's nesting limit."""
    try:
        check_tree(value, max_depth=NET_DEPTH - depth)
    except DocumentError as exc:
        at = where + exc.where[1:]
        raise NodenetError(f"cannot save the net: at {at}: {exc.problem}") from None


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
    text = text.removeprefix("\ufeff")
    try:
        raw = read_json(text, max_depth=NET_DEPTH)
    except DocumentError as exc:
        raise NetFileError(path, exc.where, exc.problem) from None
    if not isinstance(raw, dict):
        raise NetFileError(path, "$", f"a net file is an object, got {describe(raw)}")
    version = raw.get("format_version", 1)
    if type(version) is int and version != 1:
        raise NetFileError(
            path,
            "$.format_version",
            f"unsupported format version {describe(version)[11:]} (this program reads 1)",
        )
    try:
        return NetFile.model_validate_json(text, strict=True)
    except ValidationError as exc:
        p = problem_of(exc, raw)
        raise NetFileError(path, p.where, p.problem) from None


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
    net = Nodenet(seed=model.seed, name=model.name, registry=registry, dtype=model.dtype)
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
        # runs of nodes of one type and node space are created at once (the bulk path)
        nodes = model.nodes
        k0 = 0
        while k0 < len(nodes):
            k1 = k0 + 1
            kind, space = nodes[k0].type, nodes[k0].nodespace
            while k1 < len(nodes) and nodes[k1].type == kind and nodes[k1].nodespace == space:
                k1 += 1
            run = nodes[k0:k1]
            where = f"$.nodes[{k0}]"
            try:
                net.create_nodes_from(
                    kind,
                    space,
                    [n.name for n in run],
                    [n.position for n in run],
                    [n.parameters for n in run],
                    [n.uid for n in run],
                )
            except BulkError as exc:
                raise NetFileError(path, f"$.nodes[{k0 + exc.index}]", str(exc)) from None
            for k in range(k0, k1):
                n = nodes[k]
                for g, gp in n.gates.items():
                    where = f"$.nodes[{k}].gates.{g}"
                    net.set_gate_params(n.uid, g, **gp.model_dump(exclude_none=True))
                if n.state:
                    net.set_state(n.uid, n.state)
            k0 = k1
        where = "$.links"
        if model.links:
            links = model.links
            try:
                net.create_links(
                    [li.source for li in links],
                    [li.gate for li in links],
                    [li.target for li in links],
                    [li.slot for li in links],
                    [li.weight for li in links],
                    [li.st for li in links],
                )
            except BulkError as exc:  # a bad end names its link; a repeated pair the list
                at = f"$.links[{exc.index}]" if exc.part == "end" else "$.links"
                raise NetFileError(path, at, str(exc)) from None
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
                    net.rng.bit_generator.state = st.rng.model_dump()
                except (TypeError, ValueError, KeyError, OverflowError) as exc:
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
    except ValueError as exc:  # a NUL in the path
        raise NetFileError(p, "$", f"cannot read file: {exc}") from None
    return loads_net(text, p, prepare, registry)


def load_net(
    path: str | os.PathLike[str],
    prepare: Prepare | None = None,
    registry: NodeTypeRegistry | None = None,
) -> Nodenet:
    """Load a net file (monitor definitions are dropped; see :func:`load_net_file`)."""
    return load_net_file(path, prepare, registry)[0]
