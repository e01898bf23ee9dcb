"""Tests of bridges.en1991 against values computed by hand here.

Tolerance: the rules are closed-form, so results are compared to 1e-12 relative (pytest.approx
rel=1e-12) or exactly where no arithmetic is involved.
"""
from __future__ import annotations

import numpy as np
import pytest

from bridges.base.errors import DefinitionError
from bridges import en1991 as en

REL = 1e-12


@pytest.mark.parametrize("deck, span, percent", [
    ("prestressed_concrete", 10.0, 1.0 + 0.07 * 10.0),     # 1.7 %
    ("prestressed_concrete", 25.0, 1.0),
    ("steel_composite", 5.0, 0.5 + 0.125 * 15.0),          # 2.375 %
    ("steel_composite", 20.0, 0.5),
    ("steel_composite", 40.0, 0.5),
    ("reinforced_concrete", 12.0, 1.5 + 0.07 * 8.0),       # 2.06 %
    ("filler_beam", 12.0, 1.5 + 0.07 * 8.0),
    ("reinforced_concrete", 30.0, 1.5),
])
def test_table_6_6(deck, span, percent):
    assert en.damping_ratio(deck, span) == pytest.approx(percent / 100.0, rel=REL)


def test_table_6_6_hand_point_and_continuity():
    assert en.damping_ratio("prestressed_concrete", 10.0) == pytest.approx(0.017, rel=REL)
    for deck in ("steel_composite", "prestressed_concrete", "reinforced_concrete", "filler_beam"):
        below, above = en.damping_ratio(deck, 20.0 - 1e-9), en.damping_ratio(deck, 20.0)
        assert below == pytest.approx(above, abs=1e-10)


def test_damping_ratio_errors():
    with pytest.raises(DefinitionError) as err:
        en.damping_ratio("timber", 10.0)
    assert err.value.field == "deck_type" and "prestressed_concrete" in err.value.allowed
    for bad in (0.0, -3.0, float("nan")):
        with pytest.raises(DefinitionError) as err:
            en.damping_ratio("steel_composite", bad)
        assert err.value.field == "span"


def test_additional_damping():
    # L = 10 m: (0.187 - 0.064) / (1 - 0.441 - 0.44 + 0.255) = 0.123 / 0.374 %
    assert en.additional_damping(10.0) == pytest.approx(0.123 / 0.374 / 100.0, rel=REL)
    # L = 20 m: (0.374 - 0.256) / (1 - 0.882 - 1.76 + 2.04) = 0.118 / 0.398 %
    assert en.additional_damping(20.0) == pytest.approx(0.118 / 0.398 / 100.0, rel=REL)
    assert en.additional_damping(30.0) == 0.0
    assert en.additional_damping(45.0) == 0.0
    assert en.additional_damping(29.0) > 0.0
    with pytest.raises(DefinitionError):
        en.additional_damping(0.0)


@pytest.mark.parametrize("f1, f3, cutoff", [
    (5.0, 20.0, 30.0),     # 30 Hz floor governs
    (25.0, 30.0, 37.5),    # 1.5 f1 governs
    (10.0, 45.0, 45.0),    # f3 governs
])
def test_acceleration_cutoff(f1, f3, cutoff):
    assert en.acceleration_cutoff(f1, f3) == pytest.approx(cutoff, rel=REL)


def test_acceleration_cutoff_errors():
    with pytest.raises(DefinitionError) as err:
        en.acceleration_cutoff(0.0, 10.0)
    assert err.value.field == "f1"
    with pytest.raises(DefinitionError) as err:
        en.acceleration_cutoff(3.0, -1.0)
    assert err.value.field == "f3"


def test_acceleration_limit():
    assert en.acceleration_limit("ballasted") == 3.5
    assert en.acceleration_limit("direct_fastening") == 5.0
    with pytest.raises(DefinitionError) as err:
        en.acceleration_limit("slab")
    assert err.value.field == "track" and "ballasted" in err.value.allowed


def test_resonance_speeds():
    # f = 4 Hz, d = 18 m: v = 72, 36, 24 m/s
    assert np.allclose(en.resonance_speeds(4.0, 18.0), [72.0, 36.0, 24.0], rtol=REL, atol=0)
    assert np.allclose(en.resonance_speeds(5.0, 25.0, orders=(1, 4)), [125.0, 31.25], rtol=REL, atol=0)
    with pytest.raises(DefinitionError):
        en.resonance_speeds(4.0, 18.0, orders=(0, 1))
    with pytest.raises(DefinitionError):
        en.resonance_speeds(-4.0, 18.0)


def test_cancellation_spans():
    assert np.allclose(en.cancellation_spans(18.0), [9.0, 27.0, 45.0], rtol=REL, atol=0)
    assert np.allclose(en.cancellation_spans(25.0, orders=(2,)), [37.5], rtol=REL, atol=0)
    with pytest.raises(DefinitionError):
        en.cancellation_spans(0.0)


def test_speed_range():
    speeds = en.speed_range(40.0, 100.0, 10.0)      # up to 1.2 x 100 = 120 m/s
    assert np.allclose(speeds, np.arange(40.0, 121.0, 10.0), rtol=REL, atol=0)
    uneven = en.speed_range(40.0, 100.0, 7.0)      # 40, 47, ..., 117, then 120
    assert uneven[0] == 40.0 and uneven[-1] == 120.0
    assert np.allclose(np.diff(uneven[:-1]), 7.0, rtol=REL, atol=0)
    assert uneven[-2] == pytest.approx(117.0, rel=REL)
    with pytest.raises(DefinitionError) as err:
        en.speed_range(130.0, 100.0, 5.0)
    assert err.value.field == "min_speed"
    with pytest.raises(DefinitionError) as err:
        en.speed_range(40.0, 100.0, 0.0)
    assert err.value.field == "step"
