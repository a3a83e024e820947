"""The motivational system (paper §2, fig. 2): urges, motives, modulators, pleasure.

Pure arithmetic on floats, no node net: the agent exposes the results to its net as DataSources
(`urge.*`, `motive.*`, `mod.*`, `emo.*`) and reads modulator overrides from DataTargets
(`mod.*`). Every formula is listed in docs/agent.md.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

PHYSICAL: tuple[str, ...] = ("food", "water", "integrity")
COGNITIVE: tuple[str, ...] = ("competence", "certainty")
SOCIAL: tuple[str, ...] = ("affiliation",)
URGES: tuple[str, ...] = (*PHYSICAL, *COGNITIVE, *SOCIAL)
MODULATORS: tuple[str, ...] = ("activation", "resolution", "selection_threshold", "securing")

TOLERANCE = 0.2  # a physical level within this band below its target raises no urge
COGNITIVE_WEIGHT = 0.25  # cognitive and social needs are less pressing than bodily ones
E_MIN = 0.3  # expectancy of an urge without any known goal: trial and error may still work
URGENCY_LEVEL = 0.35  # below this physical level the motive's pull grows steeply ...
URGENCY_GAIN = 3.0  # ... up to (1 + this) times at level 0: a demand about to kill comes first
AROUSAL_GAIN = 5.0  # how strongly a sudden urge change raises activation
COMPETENCE_RATE = 0.1
CERTAINTY_RATE = 0.05
AFFILIATION_DECAY = 0.0002  # per tick
AFFILIATION_GAIN = 0.01  # per tick and unit of signal heard (the others' friendly signals)


def _clip(x: float, lo: float = 0.0, hi: float = 1.0) -> float:
    return lo if x < lo else hi if x > hi else x


def _check_level(name: str, v: float) -> float:
    if not (isinstance(v, int | float) and math.isfinite(v)):
        raise ValueError(f"level {name!r} must be a finite number, got {v!r}")
    return float(v)


@dataclass
class Motivation:
    """Levels (1 = satisfied), urge intensities, the current motive and the modulators.

    ``update(levels)`` runs once per world tick; ``note_outcome`` / ``note_expectation`` feed
    competence and certainty; ``select(expectancies, rng)`` picks the motive.
    """

    levels: dict[str, float] = field(
        default_factory=lambda: {
            "food": 1.0,
            "water": 1.0,
            "integrity": 1.0,
            "competence": 0.5,
            "certainty": 0.0,
            "affiliation": 1.0,
        }
    )
    urges: dict[str, float] = field(default_factory=lambda: dict.fromkeys(URGES, 0.0))
    change: dict[str, float] = field(default_factory=lambda: dict.fromkeys(URGES, 0.0))
    modulators: dict[str, float] = field(
        default_factory=lambda: {
            "activation": 0.0,
            "resolution": 1.0,
            "selection_threshold": 0.05,
            "securing": 0.5,
        }
    )
    pleasure: float = 0.0
    motive: str | None = None
    strengths: dict[str, float] = field(default_factory=lambda: dict.fromkeys(URGES, 0.0))
    overrides: dict[str, float] = field(default_factory=dict)

    # ------------------------------------------------------------------ urges
    @staticmethod
    def intensity(name: str, level: float) -> float:
        """Urge intensity in [0, 1] from a level in [0, 1] whose target is 1."""
        if name not in URGES:
            raise ValueError(f"unknown urge {name!r}; known: {', '.join(URGES)}")
        level = _clip(_check_level(name, level))
        if name in PHYSICAL:
            return _clip((1.0 - level - TOLERANCE) / (1.0 - TOLERANCE))
        return COGNITIVE_WEIGHT * (1.0 - level)

    def update(self, body: Mapping[str, float], heard: float = 0.0) -> None:
        """One tick: physical levels from the body, affiliation from the signals heard from
        other agents (``signal.heard``: positive signals satisfy it, negative ones frustrate
        it), then the urges, their changes (pleasure/displeasure) and the modulators."""
        for name in PHYSICAL:
            if name in body:
                self.levels[name] = _clip(_check_level(name, body[name]))
        if not math.isfinite(heard):
            raise ValueError(f"the signal heard must be finite, got {heard}")
        aff = self.levels["affiliation"] - AFFILIATION_DECAY + AFFILIATION_GAIN * heard
        self.levels["affiliation"] = _clip(aff)
        for name in URGES:
            new = self.intensity(name, self.levels[name])
            self.change[name] = new - self.urges[name]
            self.urges[name] = new
        # A falling urge is pleasure, a rising one displeasure (paper §2).
        self.pleasure = -sum(self.change.values())
        self._modulate()

    def note_outcome(self, success: bool) -> None:
        """A goal-directed action or plan succeeded or failed: competence follows (EMA)."""
        c = self.levels["competence"]
        self.levels["competence"] = c + COMPETENCE_RATE * (float(success) - c)

    def note_expectation(self, expected: bool) -> None:
        """An action's outcome was (not) what memory predicted: certainty follows (EMA)."""
        k = self.levels["certainty"]
        self.levels["certainty"] = k + CERTAINTY_RATE * (float(expected) - k)

    @staticmethod
    def urgency(name: str, level: float) -> float:
        """Factor on a motive's strength: 1 for cognitive urges and physical levels above
        URGENCY_LEVEL, rising quadratically to 1 + URGENCY_GAIN at level 0."""
        if name not in PHYSICAL:
            return 1.0
        x = _clip(1.0 - level / URGENCY_LEVEL)
        return 1.0 + URGENCY_GAIN * x * x

    # ------------------------------------------------------------- modulators
    def _modulate(self) -> None:
        u = self.urges
        top = max(u[n] for n in URGES)
        arousal = sum(abs(self.change[n]) for n in PHYSICAL)
        act = _clip(top + AROUSAL_GAIN * arousal)
        comp, cert = self.levels["competence"], self.levels["certainty"]
        cur = u[self.motive] if self.motive else 0.0
        computed = {
            "activation": act,
            "resolution": _clip(1.0 - act, 0.1, 1.0),
            "selection_threshold": 0.1 + 0.4 * act,
            "securing": _clip(0.5 * (1.0 - comp) + 0.5 * (1.0 - cert) - 0.5 * act * cur),
        }
        for name, value in computed.items():
            # A modulator set by an actuator in the net replaces the computed value.
            self.modulators[name] = _clip(self.overrides.get(name, value))

    def set_overrides(self, values: Mapping[str, float]) -> None:
        """Modulator values written by the net (DataTargets ``mod.<name>``); 0 = no override."""
        self.overrides = {}
        for name, v in values.items():
            if name not in MODULATORS:
                raise ValueError(f"unknown modulator {name!r}; known: {', '.join(MODULATORS)}")
            if math.isfinite(v) and v != 0.0:
                self.overrides[name] = float(v)
        if self.overrides:
            self._modulate()

    # ---------------------------------------------------------------- motives
    def select(self, expectancies: Mapping[str, float], rng: np.random.Generator) -> str | None:
        """Pick the motive: strength = expectancy · intensity · urgency; a rival replaces the current
        motive only if it is stronger by more than the selection threshold (a fraction of the
        current strength); among the rivals
        that qualify, the chance is proportional to strength."""
        s = {}
        for name in URGES:
            e = _clip(float(expectancies.get(name, E_MIN)))
            s[name] = e * self.urges[name] * self.urgency(name, self.levels[name])
        self.strengths = s
        sigma = self.modulators["selection_threshold"]
        cur = self.motive
        bar = s[cur] * (1.0 + sigma) if cur is not None and s[cur] > 0.0 else 0.0
        rivals = [n for n in URGES if n != cur and s[n] > bar]
        if cur is not None and s[cur] > 0.0 and not rivals:
            return cur
        if not rivals:
            self.motive = None
            return None
        w = np.array([s[n] for n in rivals])
        self.motive = rivals[int(rng.choice(len(rivals), p=w / w.sum()))]
        return self.motive

    # ------------------------------------------------------------- exposure
    def datasources(self) -> dict[str, float]:
        """The DataSources the net reads: urges, motive strengths, modulators, emotion."""
        out = {f"urge.{n}": self.urges[n] for n in URGES}
        out.update({f"level.{n}": self.levels[n] for n in URGES})
        out.update({f"motive.{n}": (self.strengths[n] if n == self.motive else 0.0) for n in URGES})
        out.update({f"mod.{n}": self.modulators[n] for n in MODULATORS})
        out.update(
            {
                "emo.pleasure": self.pleasure,
                "emo.competence": self.levels["competence"],
                "emo.certainty": self.levels["certainty"],
            }
        )
        return out

    def emotional_configuration(self) -> dict[str, float]:
        """Modulators with pleasure, competence and certainty (paper §2)."""
        return {
            **self.modulators,
            "pleasure": self.pleasure,
            "competence": self.levels["competence"],
            "certainty": self.levels["certainty"],
        }

    def to_dict(self) -> dict[str, object]:
        """Levels, demands and modulators as plain data (saved with an agent's state)."""
        return {
            "levels": dict(self.levels),
            "urges": dict(self.urges),
            "modulators": dict(self.modulators),
            "pleasure": self.pleasure,
            "motive": self.motive,
        }


# What a motivated agent adds to the world's DataSources (read by its net's sensors) and the
# DataTargets its net may write besides the world's actions (docs/agent.md, docs/world.md).
MOTIVATIONAL_DATASOURCES: tuple[str, ...] = tuple(Motivation().datasources())
MOTIVATIONAL_DATATARGETS: tuple[str, ...] = tuple(f"mod.{m}" for m in MODULATORS)
