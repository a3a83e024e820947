"""The promoter benchmark: leave-one-out errors of the theory, KBANN and plain backprop."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from pydantic import BaseModel, Field, field_validator

from core.learning.backprop import TrainConfig, train, train_many
from core.learning.data import (
    Dataset,
    load_promoters,
    promoter_theory_path,
    promoter_theory_text,
)
from core.learning.kbann import DEFAULT_OMEGA, extend, perceptron_net, translate
from core.learning.netbridge import build_nodenet, read_layered, run_in_net, write_back
from core.learning.network import LayeredNet, forward_units
from core.learning.theory import TheoryError, parse_theory
from core.nodenet import Nodenet


class PromoterConfig(BaseModel):
    """Fixed in advance (see docs/learning.md); not tuned on the leave-one-out result.

    ``omegas`` are the candidate theory weights; each training set picks its own by
    ``inner_folds``-fold cross-validation on that training set alone (nested
    cross-validation), so the held-out example never influences the choice.
    """

    seed: int = 0
    omegas: tuple[float, ...] = (2.0, 3.0, 4.0)
    inner_folds: int = Field(5, ge=2)
    hidden_per_level: int = Field(2, ge=0)
    weak: float = Field(0.05, ge=0)
    kbann: TrainConfig = TrainConfig(
        epochs=100, learning_rate=0.5, momentum=0.9, precision="float32"
    )
    mlp_hidden: int = Field(4, ge=1)
    mlp_scale: float = Field(0.1, gt=0)
    mlp: TrainConfig = TrainConfig(epochs=100, learning_rate=0.5, momentum=0.9)

    @field_validator("omegas")
    @classmethod
    def _omegas_valid(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        if not v or any(not np.isfinite(o) or o <= 0 for o in v) or len(set(v)) != len(v):
            raise ValueError("omegas must be distinct positive finite numbers, at least one")
        return v


def kbann_layered(
    data: Dataset, config: PromoterConfig, seed: int | None = None, omega: float = DEFAULT_OMEGA
) -> LayeredNet:
    """The extended KBANN net of the promoter theory over all 228 one-hot inputs."""
    source = str(promoter_theory_path())
    theory = parse_theory(promoter_theory_text(), source=source)
    rng = np.random.default_rng(config.seed if seed is None else seed)
    try:
        base = translate(theory, data.features, omega=omega)
    except TheoryError as exc:  # an antecedent the data has no feature for
        raise TheoryError(exc.message, exc.line, exc.column, source) from None
    return extend(base, rng, hidden_per_level=config.hidden_per_level, weak=config.weak)


def kbann_nodenet(
    data: Dataset, config: PromoterConfig, omega: float = DEFAULT_OMEGA
) -> tuple[Nodenet, str]:
    """The untrained KBANN hierarchy as a node net; returns the net and its node space."""
    net, binding = build_nodenet(kbann_layered(data, config, omega=omega), name="promoters")
    return net, binding.nodespace


def held_out_outputs(
    net: LayeredNet, data: Dataset, config: TrainConfig, train_sets: np.ndarray
) -> np.ndarray:
    """Train one copy per row of ``train_sets`` (F, n) and return every copy's outputs (F, n)."""
    w, theta = train_many(net, data.x, data.y, train_sets, config)
    groups, sources = net.level_groups(), net.level_sources()
    return forward_units(w, theta, data.x, net.n_inputs, groups, sources)[:, :, net.outputs[0]]


def loo_outputs(net: LayeredNet, data: Dataset, config: TrainConfig) -> np.ndarray:
    """Leave-one-out: 106 trainings at once; entry f is fold f's output for example f."""
    n = len(data.y)
    out = held_out_outputs(net, data, config, 1.0 - np.eye(n))
    return out[np.arange(n), np.arange(n)]


def loo_errors(net: LayeredNet, data: Dataset, config: TrainConfig) -> int:
    """Leave-one-out errors of ``net`` trained by ``config``."""
    return errors(loo_outputs(net, data, config), data.y)


def errors(outputs: np.ndarray, y: np.ndarray) -> int:
    """Misclassifications at the 0.5 threshold."""
    return int(((outputs > 0.5) != (y > 0.5)).sum())


def inner_folds(train_sets: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """Split each training set (row of a 0/1 array) into k folds: (F, n) fold numbers, -1 outside."""
    fold = np.full(train_sets.shape, -1, dtype=int)
    for f, row in enumerate(train_sets):
        members = rng.permutation(np.flatnonzero(row > 0))
        for j in range(k):
            fold[f, members[j::k]] = j
    return fold


def omega_scores(
    data: Dataset, config: PromoterConfig, train_sets: np.ndarray, seed: int | None = None
) -> np.ndarray:
    """Inner cross-validation log-loss (len(omegas), F): lower is better.

    For every training set, every candidate omega is trained on k-1 of its inner folds and
    scored by the cross-entropy on the remaining fold, summed over the k folds.
    """
    k = config.inner_folds
    s = config.seed if seed is None else seed
    fold = inner_folds(train_sets, k, np.random.default_rng(1000 + s))
    n_sets = len(train_sets)
    # Row f*k + j trains on training set f without its inner fold j.
    sets = np.concatenate([(fold[:, None, :] >= 0) & (fold[:, None, :] != j) for j in range(k)], 1)
    sets = sets.reshape(n_sets * k, -1).astype(float)
    held = np.stack([fold == j for j in range(k)], 1).reshape(n_sets * k, -1)
    scores = np.zeros((len(config.omegas), n_sets))
    for i, omega in enumerate(config.omegas):
        net = kbann_layered(data, config, s, omega)
        p = np.clip(held_out_outputs(net, data, config.kbann, sets), 1e-6, 1 - 1e-6)
        loss = -(data.y * np.log(p) + (1 - data.y) * np.log(1 - p))
        scores[i] = np.where(held, loss, 0.0).reshape(n_sets, k, -1).sum(axis=(1, 2))
    return scores


def nested_loo(data: Dataset, config: PromoterConfig, seed: int | None = None) -> dict:
    """Leave-one-out of KBANN with omega chosen per fold by inner cross-validation.

    Returns the errors, the omega each fold chose, the held-out outputs, and (for
    information only) the leave-one-out errors of every fixed omega.
    """
    n = len(data.y)
    s = config.seed if seed is None else seed
    scores = omega_scores(data, config, 1.0 - np.eye(n), s)
    chosen = scores.argmin(axis=0)  # ties (practically never) go to the smaller omega
    per_omega = np.stack(
        [
            loo_outputs(kbann_layered(data, config, s, om), data, config.kbann)
            for om in config.omegas
        ]
    )
    outputs = per_omega[chosen, np.arange(n)]
    return {
        "errors": errors(outputs, data.y),
        "wrong": np.flatnonzero((outputs > 0.5) != (data.y > 0.5)).tolist(),
        "chosen": {str(om): int((chosen == i).sum()) for i, om in enumerate(config.omegas)},
        "fixed_omega_errors": {
            str(om): errors(per_omega[i], data.y) for i, om in enumerate(config.omegas)
        },
    }


def choose_omega(data: Dataset, config: PromoterConfig) -> tuple[float, list[float]]:
    """The omega inner cross-validation picks on all examples, and every candidate's score."""
    scores = omega_scores(data, config, np.ones((1, len(data.y))))[:, 0]
    return config.omegas[int(scores.argmin())], scores.round(4).tolist()


def untrained_errors(net: LayeredNet, data: Dataset) -> int:
    """Errors of the untrained theory (no training, so leave-one-out is plain evaluation)."""
    return errors(net.predict(data.x)[:, 0], data.y)


def run_benchmark(
    config: PromoterConfig | None = None, save_to: Path | None = None, spread_seeds: int = 1
) -> dict:
    """The leave-one-out table; trains the final net on all data and saves it if asked.

    ``spread_seeds`` > 1 repeats the nested KBANN leave-one-out for seeds 1, 2, ... (the
    random weak weights and inner folds) to show how much the figure depends on the seed.
    """
    cfg = config or PromoterConfig()
    data = load_promoters()
    result: dict = {"examples": len(data.y)}
    t0 = time.perf_counter()
    net, ns = kbann_nodenet(data, cfg)
    from_net, _ = read_layered(net, ns)  # the weights come from the node net
    result["untrained_theory"] = {
        "errors": untrained_errors(from_net, data),
        "omega": DEFAULT_OMEGA,
    }
    result["untrained_theory"]["seconds"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    result["kbann"] = nested_loo(data, cfg)
    result["kbann"]["seconds"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    mlp = perceptron_net(
        data.features, cfg.mlp_hidden, np.random.default_rng(cfg.seed), cfg.mlp_scale
    )
    result["backprop"] = {"errors": loo_errors(mlp, data, cfg.mlp)}
    result["backprop"]["seconds"] = time.perf_counter() - t0
    if spread_seeds > 1:
        t0 = time.perf_counter()
        seeds = list(range(cfg.seed, cfg.seed + spread_seeds))
        per_seed = [result["kbann"]["errors"]]
        per_seed += [nested_loo(data, cfg, seed)["errors"] for seed in seeds[1:]]
        result["kbann_seed_spread"] = {"seeds": seeds, "errors": per_seed}
        result["kbann_seed_spread"]["seconds"] = time.perf_counter() - t0
    # The final net: omega by inner cross-validation on all 106 examples, then trained on
    # all of them and written back into the node net.
    t0 = time.perf_counter()
    omega, scores = choose_omega(data, cfg)
    net, ns = kbann_nodenet(data, cfg, omega)
    from_net, binding = read_layered(net, ns)
    trained = train(from_net, data.x, data.y, cfg.kbann)
    write_back(net, binding, trained)
    in_net = run_in_net(net, binding, trained, data.x)[:, trained.outputs[0]]
    gap = float(np.abs(in_net - trained.predict(data.x)[:, 0]).max())
    result["final_net"] = {
        "omega": omega,
        "omega_scores": dict(zip(map(str, cfg.omegas), scores, strict=True)),
        "training_errors": errors(in_net, data.y),
        "max_gap_net_vs_trainer": gap,
        "links": net.link_count,
        "nodes": net.node_count,
        "seconds": time.perf_counter() - t0,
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
