"""What an idle motivated agent does next (paper §2, §4.3): the motive it serves, then a
consumptive action in reach, a trial, a plan to a remembered place, or exploration.

``Deciding`` holds these choices for ``core.agents.agent.Agent``, which it is mixed into: they
read the agent's memory, motivation, field and life log, and act through its ``_pulse`` (one
action through the net) and ``_start_plan`` (a plan as a request/confirm script).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np

from .memory import CONSUMPTIVE, MOVES, REVERSE, ProtocolMemory
from .motivation import E_MIN, PHYSICAL, Motivation
from .percepts import Field
from .planner import Plan, make_plan
from .state import LifeLog

DEPTH_MIN, DEPTH_RES = 40, 60  # BFS depth 40 + 60 R: even a hurried plan can lead home
GOAL_MIN = 0.1  # predicted (scaled) satisfaction that makes a place a goal
SATED = 0.95  # a consuming motive keeps control until its level is back here
GOAL_PAUSE = 400  # ticks a place where consuming just failed (used up) is left alone


class Deciding:
    """The deciding half of a motivated agent (mixed into ``Agent``, which sets these)."""

    memory: ProtocolMemory
    motivation: Motivation
    field: Field
    log: LifeLog
    rng: np.random.Generator
    sit: str | None
    harmed_by: str | None
    depleted: dict[tuple[tuple[int, int], str], int]
    _serving: dict[str, tuple[int, int, dict[str, str]]]
    _reversed: bool
    _heading: str | None
    _pulse: Callable[[str], None]
    _start_plan: Callable[[Plan, str | None], None]

    def _expectancies(self) -> dict[str, float]:
        out = {}
        for u in PHYSICAL:
            g = self.memory.affordance_total(u)
            out[u] = E_MIN + (1 - E_MIN) * (1 - math.exp(-g))
        out["competence"] = self.motivation.levels["competence"]
        out["certainty"] = 0.5
        out["affiliation"] = E_MIN
        return out

    def _avoid(self, do: str) -> bool:
        return self.memory.harm(do) < -0.05

    def _serves(self, features: tuple[str, ...], urge: str) -> str | None:
        """The consumptive action expected to satisfy ``urge`` where these features are in
        reach, if the expected change summed over all levels is a gain too (a fly agaric
        feeds but poisons more); the strongest first, else None."""
        best, val = None, GOAL_MIN
        for a in CONSUMPTIVE:
            pred = self.memory.predict(features, a)
            if pred.get(urge, 0.0) > val and sum(pred.values()) > GOAL_MIN:
                best, val = a, pred[urge]
        return best

    def _targets(self, urge: str) -> dict[str, str]:
        """Remembered situations where a consumptive action is expected to satisfy ``urge``
        (by what was within reach there), leaving out places found used up lately."""
        mem = self.memory
        version, done, serving = self._serving.get(urge, (-1, 0, {}))
        if version != mem.aff_version:  # learning changed the predictions: look at all again
            done, serving = 0, {}
        if done < len(mem.situation):  # only the situations added since the last look
            for uid in itertools.islice(mem.situation, done, None):
                a = self._serves(mem.here_of[uid], urge)
                if a is not None:
                    serving[uid] = a
            self._serving[urge] = (mem.aff_version, len(mem.situation), serving)
        return {
            uid: a
            for uid, a in serving.items()
            if not self._recently_depleted(mem.situation[uid].place, a)
        }

    def _decide(self, values: dict[str, float]) -> None:
        mot, mem = self.motivation, self.memory
        percept = self.field.situation
        here = percept.here() if percept is not None else ()
        cur = mot.motive
        at_hand = self._serves(here, cur) if cur in PHYSICAL else None
        if (
            at_hand is not None
            and mot.levels[cur] < SATED  # type: ignore[index]
            and not self._recently_depleted(mem.situation[self.sit].place, at_hand)
        ):
            motive = cur  # consummation: the goal is in reach, go on until sated
        else:
            motive = mot.select(self._expectancies(), self.rng)
        R = mot.modulators["resolution"]
        depth = int(DEPTH_MIN + DEPTH_RES * R)
        if self.rng.random() < 0.1 * mot.modulators["securing"]:
            self._pulse("focus")  # orientation behaviour
            return
        if motive in PHYSICAL:
            a = self._serves(here, motive)
            place = mem.situation[self.sit].place
            if a is not None and not self._recently_depleted(place, a):
                self._pulse(a)  # what is in reach now serves the motive
                return
            if self._trial(motive):
                return
            targets = self._targets(motive)
            plan = make_plan(mem, self.sit, targets, depth, avoid=self._avoid) if targets else None
            if plan is not None:
                self._start_plan(plan, motive)
                return
        elif motive is None and self.rng.random() > 0.3 + mot.modulators["activation"]:
            return  # little action readiness: rest this tick
        self._explore(depth)

    def _recently_depleted(self, place: tuple[int, int], action: str) -> bool:
        return self.log.ticks - self.depleted.get((place, action), -(10**9)) < GOAL_PAUSE

    def _trial(self, motive: str) -> bool:
        """Trial and error: a consumptive action where something within reach was never tried
        with it."""
        percept = self.field.situation
        here = percept.here() if percept is not None else ()
        mem = self.memory
        for a in CONSUMPTIVE:
            if not mem.untested(here, a):
                continue
            # a new feature is tried even beside a known harm (a nut on a bush like the
            # thorn bush that hurt): only trying tells which of them the harm belongs to
            self.log.trials += 1
            self._pulse(a)
            return True
        return False

    def _explore(self, depth: int) -> None:
        mem = self.memory
        self.log.explorations += 1
        harmed, self.harmed_by = self.harmed_by, None
        if harmed in REVERSE and not self._reversed:
            back = REVERSE[harmed]
            do = mem.do_of.get((self.sit, back))
            if do is None or not self._avoid(do):
                self._reversed = True  # undo what hurt, but never undo an undo
                self._pulse(back)
                return
        self._reversed = False
        # Ballistic exploration: keep a direction until it fails or hurts (covers ground in
        # a straight line, unlike a random walk); a new direction prefers untried moves.
        d = self._heading
        if d is not None:
            do = mem.do_of.get((self.sit, d))
            if (do is not None and self._avoid(do)) or self.rng.random() < 0.05:
                d = None
        if d is None:
            untried = [a for a in MOVES if not mem.succ.get(mem.do_of.get((self.sit, a)), {})]
            harm = [
                mem.harm(mem.do_of[(self.sit, a)]) if (self.sit, a) in mem.do_of else 0.0
                for a in MOVES
            ]
            safe = [a for a, h in zip(MOVES, harm, strict=True) if h >= -0.05 and a in untried]
            safe = safe or [a for a, h in zip(MOVES, harm, strict=True) if h >= -0.05]
            safe = safe or [MOVES[int(np.argmax(harm))]]  # every way hurts: the least harmful
            d = safe[int(self.rng.integers(len(safe)))]
        self._heading = d
        self._pulse(d)


__all__ = ["Deciding"]
