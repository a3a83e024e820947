"""Urges, motives and modulators (paper §2, fig. 2) on hand-computed values."""

import numpy as np
import pytest

from core.agents.motivation import Motivation


def test_physical_intensity_follows_deviation_from_target():
    # tolerance 0.2: level 0.8 -> 0, level 0.4 -> (0.6 - 0.2) / 0.8 = 0.5, level 0 -> 1
    assert Motivation.intensity("water", 0.8) == pytest.approx(0.0)
    assert Motivation.intensity("water", 0.4) == pytest.approx(0.5)
    assert Motivation.intensity("food", 0.0) == pytest.approx(1.0)
    # cognitive: weight 0.25 times the deviation
    assert Motivation.intensity("certainty", 0.2) == pytest.approx(0.2)


def test_urge_change_is_pleasure_and_modulators():
    m = Motivation()
    m.update({"food": 0.4, "water": 1.0, "integrity": 1.0})
    # from all-zero urges: food 0 -> 0.5, competence (level 0.5) -> 0.125, certainty (level 0)
    # -> 0.25, affiliation (1 -> 0.9998) -> 0.00005; the sum of rises is displeasure
    assert m.urges["food"] == pytest.approx(0.5)
    assert m.pleasure == pytest.approx(-(0.5 + 0.125 + 0.25 + 0.00005), abs=1e-9)
    # activation = clip(max urge 0.5 + 5 * 0.5) = 1; resolution = 1 - 1 -> clipped to 0.1
    assert m.modulators["activation"] == pytest.approx(1.0)
    assert m.modulators["resolution"] == pytest.approx(0.1)
    assert m.modulators["selection_threshold"] == pytest.approx(0.5)
    m.update({"food": 0.4, "water": 1.0, "integrity": 1.0})  # no change: arousal 0
    assert m.modulators["activation"] == pytest.approx(0.5)
    assert m.modulators["resolution"] == pytest.approx(0.5)
    # securing = 0.5 (1 - 0.5) + 0.5 (1 - 0) - 0.5 * 0.5 * 0 (no motive) = 0.75
    assert m.modulators["securing"] == pytest.approx(0.75)
    m.update({"food": 0.8, "water": 1.0, "integrity": 1.0})  # ate: urge falls, pleasure
    assert m.pleasure > 0.49


def test_selection_threshold_keeps_motive_against_slightly_stronger_rival():
    m = Motivation()
    rng = np.random.default_rng(0)
    m.update({"food": 0.4, "water": 0.44, "integrity": 1.0})
    m.modulators["selection_threshold"] = 0.2
    m.motive = "water"  # water 0.45 vs food 0.5 at equal expectancy: 0.5 < 0.45 * 1.2
    assert m.select({"food": 1, "water": 1, "integrity": 1}, rng) == "water"
    m.motive = "water"
    m.update({"food": 0.2, "water": 0.44, "integrity": 1.0})  # food 0.75 > 0.54
    m.modulators["selection_threshold"] = 0.2
    assert m.select({"food": 1, "water": 1, "integrity": 1}, rng) == "food"


def test_selection_chance_proportional_to_expectancy_times_intensity():
    m = Motivation()
    m.update({"food": 0.4, "water": 0.4, "integrity": 1.0})
    rng = np.random.default_rng(1)
    picks = []
    for _ in range(2000):
        m.motive = None
        picks.append(
            m.select(
                {
                    "food": 0.75,
                    "water": 0.25,
                    "integrity": 1,
                    "competence": 0,
                    "certainty": 0,
                    "affiliation": 0,
                },
                rng,
            )
        )
    share = picks.count("food") / len(picks)
    assert share == pytest.approx(0.75, abs=0.04)  # 0.375 / (0.375 + 0.125)


def test_overrides_and_bad_input():
    m = Motivation()
    m.update({"food": 1.0, "water": 1.0, "integrity": 1.0})
    m.set_overrides({"activation": 0.3})
    assert m.modulators["activation"] == pytest.approx(0.3)
    with pytest.raises(ValueError, match="unknown modulator"):
        m.set_overrides({"fear": 1.0})
    with pytest.raises(ValueError, match="finite"):
        m.update({"food": float("nan")})
    with pytest.raises(ValueError, match="unknown urge"):
        Motivation.intensity("greed", 0.5)
