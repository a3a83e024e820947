"""tests.waiting.wait_until: the value of the condition, or a timeout that says what it waited
for and, given ``detail``, what it saw then."""

from __future__ import annotations

import pytest

from tests.waiting import wait_until


def test_returns_the_conditions_first_truthy_value() -> None:
    values = iter([0, "", None, 7, 8])
    assert wait_until(lambda: next(values), timeout=5.0, interval=0.0) == 7


def test_a_timeout_names_what_it_waited_for_and_what_detail_says() -> None:
    seen = iter(["first look", "last look"])
    with pytest.raises(AssertionError) as e:
        wait_until(lambda: False, timeout=0.0, what="the door", detail=lambda: next(seen))
    assert str(e.value) == "timed out after 0 s waiting for the door: first look"
    with pytest.raises(AssertionError) as e:
        wait_until(lambda: False, timeout=0.0, what="the door")
    assert str(e.value) == "timed out after 0 s waiting for the door"
