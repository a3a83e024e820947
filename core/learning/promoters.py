"""The promoter benchmark: leave-one-out errors of the theory, KBANN and plain backprop."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from pydantic import BaseModel, Field

from core.learning.backprop import TrainConfig, train, train_many
from core.learning.data import Dataset, load_promoters, promoter_theory_text
from core.learning.kbann import extend, perceptron_net, translate
from core.learning.netbridge import build_nodenet, read_layered, run_in_net, write_back
from core.learning.network import LayeredNet, forward
from core.learning.theory import parse_theory
from core.nodenet import Nodenet


class PromoterConfig(BaseModel):
    """Fixed in advance (see docs/learning.md); not tuned on the leave-one-out result."""

    seed: int = 0
    hidden_per_level: int = Field(2, ge=0)
    weak: float = Field(0.05, ge=0)
    kbann: TrainConfig = TrainConfig(epochs=100, learning_rate=0.5, momentum=0.9)
    mlp_hidden: int = Field(4, ge=1)
    mlp_scale: float = Field(0.1, gt=0)
    mlp: TrainConfig = TrainConfig(epochs=100, learning_rate=0.5, momentum=0.9)


def kbann_layered(data: Dataset, config: PromoterConfig, seed: int | None = None) -> LayeredNet:
    """The extended KBANN net of the promoter theory over all 228 one-hot inputs."""
    theory = parse_theory(promoter_theory_text())
    rng = np.random.default_rng(config.seed if seed is None else seed)
    base = translate(theory, data.features)
    return extend(base, rng, hidden_per_level=config.hidden_per_level, weak=config.weak)


def kbann_nodenet(data: Dataset, config: PromoterConfig) -> tuple[Nodenet, str]:
    """The untrained KBANN hierarchy as a node net; returns the net and its node space."""
    net, binding = build_nodenet(kbann_layered(data, config), name="promoters")
    return net, binding.nodespace


def loo_errors(net: LayeredNet, data: Dataset, config: TrainConfig) -> int:
    """Leave-one-out errors: 106 trainings at once, fold f leaves out example f."""
    n = len(data.y)
    folds = 1.0 - np.eye(n)
    w, theta = train_many(net, data.x, data.y, folds, config)
    a = forward(w, theta, data.x, net.n_inputs, net.level_groups())
    held_out = a[np.arange(n), np.arange(n), net.n_inputs + net.outputs[0]]
    return int(((held_out > 0.5) != (data.y > 0.5)).sum())


def untrained_errors(net: LayeredNet, data: Dataset) -> int:
    """Errors of the untrained theory (no training, so leave-one-out is plain evaluation)."""
    return int(((net.predict(data.x)[:, 0] > 0.5) != (data.y > 0.5)).sum())


def run_benchmark(
    config: PromoterConfig | None = None, save_to: Path | None = None, spread_seeds: int = 5
) -> dict:
    """The leave-one-out table; trains the final net on all data and saves it if asked."""
    cfg = config or PromoterConfig()
    data = load_promoters()
    result: dict = {"examples": len(data.y)}
    t0 = time.perf_counter()
    net, ns = kbann_nodenet(data, cfg)
    from_net, binding = read_layered(net, ns)  # the weights come from the node net
    result["untrained_theory"] = {"errors": untrained_errors(from_net, data), "seconds": 0.0}
    result["untrained_theory"]["seconds"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    result["kbann"] = {"errors": loo_errors(from_net, data, cfg.kbann)}
    result["kbann"]["seconds"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    mlp = perceptron_net(
        data.features, cfg.mlp_hidden, np.random.default_rng(cfg.seed), cfg.mlp_scale
    )
    result["backprop"] = {"errors": loo_errors(mlp, data, cfg.mlp)}
    result["backprop"]["seconds"] = time.perf_counter() - t0
    if spread_seeds > 1:
        t0 = time.perf_counter()
        per_seed = [
            loo_errors(kbann_layered(data, cfg, seed), data, cfg.kbann)
            for seed in range(spread_seeds)
        ]
        result["kbann_seed_spread"] = {"seeds": list(range(spread_seeds)), "errors": per_seed}
        result["kbann_seed_spread"]["seconds"] = time.perf_counter() - t0
    # The final net: trained on all 106 examples, written back into the node net.
    trained = train(from_net, data.x, data.y, cfg.kbann)
    write_back(net, binding, trained)
    in_net = run_in_net(net, binding, trained, data.x)[:, trained.outputs[0]]
    gap = float(np.abs(in_net - trained.predict(data.x)[:, 0]).max())
    result["final_net"] = {
        "training_errors": int(((in_net > 0.5) != (data.y > 0.5)).sum()),
        "max_gap_net_vs_trainer": gap,
        "links": net.link_count,
        "nodes": net.node_count,
    }
    if save_to is not None:
        save_promoter_net(net, save_to)
        result["final_net"]["saved"] = str(save_to)
    result["config"] = cfg.model_dump()
    return result


def save_promoter_net(net: Nodenet, path: Path) -> None:
    """Save through the engine's persistence (an ordinary net file the editor opens)."""
    from core.nodenet.persist import save_net

    path.parent.mkdir(parents=True, exist_ok=True)
    save_net(net, path)
