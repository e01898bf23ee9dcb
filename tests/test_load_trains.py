"""Tests of bridges.load_trains against references written out by hand here.

Tolerances: positions are sums of a few decimal numbers, so they are compared with an absolute
tolerance of 1e-9 m. Forces derived from masses are compared with a relative tolerance of 1e-12.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from bridges.base.errors import DefinitionError
from bridges import load_trains as lt

TOL = 1e-9  # [m]

# EN 1991-2 HSLM-A table (N, D [m], d [m], P [kN]), typed again from data.md section 4.
HSLM_TABLE = {
    1: (18, 18, 2.0, 170), 2: (17, 19, 3.5, 200), 3: (16, 20, 2.0, 180), 4: (15, 21, 3.0, 190),
    5: (14, 22, 2.0, 170), 6: (13, 23, 2.0, 180), 7: (13, 24, 2.0, 190), 8: (12, 25, 2.5, 190),
    9: (11, 26, 2.0, 210), 10: (11, 27, 2.0, 210),
}


def _hslm_by_gaps(n: int, coach: float, d: float) -> list[float]:
    """HSLM-A built from axle-to-axle gaps, a different route than the library's bogie centres."""
    end_gap = coach - 1.5 * d - 3.525 / 2  # end-coach bogie's second axle to the first Jacobs bogie
    gaps = [3.0, 11.0, 3.0, 3.525, d, end_gap]
    for _ in range(n):
        gaps += [d, coach - d]
    gaps += [d, end_gap, d, 3.525, 3.0, 11.0, 3.0]
    return list(np.concatenate([[0.0], np.cumsum(gaps)]))


def test_hslm_a1_hand_values():
    train = lt.hslm_a(1)
    assert train.name == "HSLM-A1"
    assert train.n_axles == 2 * 18 + 14 == 50
    # 18.7625 + 18 -/+ 1 for the first Jacobs bogie
    expected_start = [0.0, 3.0, 14.0, 17.0, 20.525, 22.525, 35.7625, 37.7625, 53.7625, 55.7625]
    assert np.allclose(train.positions[:10], expected_start, atol=TOL, rtol=0)
    assert train.length == pytest.approx(37.525 + (18 + 2) * 18, abs=TOL)   # 397.525 m
    assert set(train.loads) == {170e3}
    assert train.total_load == pytest.approx(50 * 170e3)


@pytest.mark.parametrize("k", range(1, 11))
def test_hslm_a_geometry(k):
    n, coach, d, p_kn = HSLM_TABLE[k]
    train = lt.hslm_a(k)
    pos, loads = train.as_arrays()
    assert train.n_axles == 2 * n + 14
    assert np.allclose(loads, p_kn * 1e3, rtol=0, atol=0)
    assert train.length == pytest.approx(37.525 + (n + 2) * coach, abs=TOL)
    # mirror symmetry: x_i + x_(n-1-i) = total length
    assert np.allclose(pos + pos[::-1], train.length, atol=TOL, rtol=0)
    # spacing pattern between the first and last Jacobs-bogie axles alternates d, D - d
    inner = np.diff(pos[6:6 + 2 * (n + 1)])
    expected = np.array([d if i % 2 == 0 else coach - d for i in range(len(inner))])
    assert np.allclose(inner, expected, atol=TOL, rtol=0)
    # independent reconstruction from axle gaps
    assert np.allclose(pos, _hslm_by_gaps(n, coach, d), atol=TOL, rtol=0)


def test_hslm_a_all_and_bad_index():
    trains = lt.hslm_a_all()
    assert [t.name for t in trains] == [f"HSLM-A{k}" for k in range(1, 11)]
    for bad in (0, 11, 2.0, True):
        with pytest.raises(DefinitionError) as err:
            lt.hslm_a(bad)
        assert err.value.field == "k" and "1 .. 10" in err.value.allowed


def test_hslm_b_labelled_span():
    train = lt.hslm_b(3.5)  # Figure 6.14 label in hslm.toml: N = 20, d = 3.0 m
    assert train.n_axles == 20
    assert np.allclose(np.diff(train.positions), 3.0, atol=TOL, rtol=0)
    assert train.length == pytest.approx(19 * 3.0, abs=TOL)
    assert set(train.loads) == {170e3}


def test_hslm_b_explicit_values_and_errors():
    train = lt.hslm_b(3.0, n_forces=12, spacing=2.75)
    assert train.n_axles == 12 and train.length == pytest.approx(11 * 2.75, abs=TOL)
    with pytest.raises(DefinitionError) as err:          # not a labelled span, no values
        lt.hslm_b(3.0)
    assert err.value.field == "span_length" and "3.5" in err.value.allowed
    with pytest.raises(DefinitionError) as err:
        lt.hslm_b(7.0)
    assert err.value.field == "span_length" and "7" in err.value.allowed
    with pytest.raises(DefinitionError) as err:
        lt.hslm_b(3.0, n_forces=9, spacing=3.0)
    assert err.value.field == "n_forces" and "10 .. 20" in err.value.allowed
    with pytest.raises(DefinitionError) as err:
        lt.hslm_b(3.0, n_forces=12, spacing=3.6)
    assert err.value.field == "spacing"
    with pytest.raises(DefinitionError):                 # contradicts the label at 3.5 m
        lt.hslm_b(3.5, n_forces=10, spacing=3.0)
    with pytest.raises(DefinitionError):                 # only one of the two given
        lt.hslm_b(3.0, n_forces=12)


def test_load_train_names_case_insensitive():
    assert lt.load_train("hslm-a3").positions == lt.hslm_a(3).positions
    assert lt.load_train("HSLM-B", span_length=1.0).n_axles == 10
    assert lt.load_train("ice3").name == lt.load_train("AVE-S103").name == "ICE3"
    with pytest.raises(DefinitionError) as err:
        lt.load_train("HSLM-B")
    assert err.value.field == "span_length"


def test_unknown_train_lists_allowed_names():
    with pytest.raises(DefinitionError) as err:
        lt.load_train("HSLM-A11")
    assert err.value.field == "train" and "HSLM-A11" in str(err.value)
    for name in ("HSLM-A1", "HSLM-A10", "HSLM-B", "ICE3", "EUROSTAR-TYPE", "SHINKANSEN-300", ".csv"):
        assert name in err.value.allowed


def test_available_trains():
    names = lt.available_trains()
    assert names[:11] == [f"HSLM-A{k}" for k in range(1, 11)] + ["HSLM-B"]
    assert {"ICE3", "EUROSTAR-TYPE", "SHINKANSEN-300"} <= set(names)
    for name in names:
        if name != "HSLM-B":
            train = lt.load_train(name)
            assert train.source.strip()


def test_library_files_have_source_and_description():
    folder = Path(lt.__file__).parent / "data" / "trains"
    from bridges.base.schema import load_toml
    files = [f for f in folder.glob("*.toml") if f.name != "hslm.toml"]
    assert len(files) >= 3
    for f in files:
        data = load_toml(f)
        for key in ("name", "source", "description"):
            assert isinstance(data[key], str) and data[key].strip(), (f.name, key)


def test_ice3_hand_values():
    train = lt.load_train("ICE3")
    g = 9.81
    assert train.n_axles == 32
    # 2 x 25.835 + 6 x 24.775 = 200.32 m over the ends, minus (4.76 - 1.25) m at each nose
    assert train.length == pytest.approx(200.32 - 2 * (4.76 - 1.25), abs=TOL)
    assert np.allclose(train.positions[:6], [0.0, 2.5, 17.375, 19.875, 24.775, 27.275], atol=TOL, rtol=0)
    assert all(math.isclose(f, (47800 + 2 * 3500 + 4 * 1800) * g / 4, rel_tol=1e-12) for f in train.loads)
    pos = np.array(train.positions)
    assert np.allclose(pos + pos[::-1], train.length, atol=TOL, rtol=0)


def test_shinkansen_hand_values():
    train = lt.load_train("Shinkansen-300")
    assert train.n_axles == 16 * 4
    assert train.length == pytest.approx(16 * 25.0 - 2 * (3.75 - 1.25), abs=TOL)   # 395 m
    assert np.allclose(train.positions[:8], [0, 2.5, 17.5, 20, 25, 27.5, 42.5, 45], atol=TOL, rtol=0)
    axle = (41750 + 2 * 3040 + 4 * 1780) * 9.81 / 4
    assert all(math.isclose(f, axle, rel_tol=1e-12) for f in train.loads)


def test_eurostar_type_hand_values():
    train = lt.load_train("eurostar-type")
    assert train.n_axles == 4 + 2 + 7 * 2 + 2 + 4 == 26
    assert train.length == pytest.approx(2 * (17 + 3.525 + 1.5) + 8 * 18.7, abs=TOL)
    assert np.allclose(train.positions[:8], [0, 3, 14, 17, 20.525, 23.525, 39.225, 42.225], atol=TOL, rtol=0)
    pos, loads = train.as_arrays()
    assert np.allclose(pos + pos[::-1], train.length, atol=TOL, rtol=0)
    trailer = 29225 * 9.81 / 2
    assert np.allclose(loads[:4], 170e3) and np.allclose(loads[-4:], 170e3)
    assert np.allclose(loads[4:-4], trailer, rtol=1e-12, atol=0)


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def test_csv_round_trip(tmp_path):
    original = lt.hslm_a(5)
    shifted = np.array(original.positions) + 7.25
    lines = ["position_m,load_N"] + [f"{float(p)!r},{f!r}" for p, f in zip(shifted, original.loads)]
    train = lt.read_csv(_write(tmp_path / "a5.csv", "\n".join(lines) + "\n"))
    assert train.name == "a5"
    assert np.allclose(train.positions, original.positions, atol=TOL, rtol=0)
    assert train.loads == original.loads
    assert lt.load_train(str(tmp_path / "a5.csv")).n_axles == original.n_axles


def test_csv_short_header_and_comments(tmp_path):
    path = _write(tmp_path / "t.csv", "# my train\nposition,load\n2.0,100000\n\n4.5,120000\n")
    train = lt.read_csv(path)
    assert train.positions == (0.0, 2.5) and train.loads == (100000.0, 120000.0)


@pytest.mark.parametrize("text, fragment, where", [
    ("pos,force\n0,1\n", "bad header", "t.csv:1"),
    ("position_m,load_N\n0,170000\n3.0,abc\n", "non-numeric", "t.csv:3"),
    ("position_m,load_N\n0,170000\n3.0,-5\n", "negative load", "t.csv:3"),
    ("position_m,load_N\n0,170000\n3.0,0\n", "zero load", "t.csv:3"),
    ("position_m,load_N\n3,170000\n1.0,170000\n", "before the previous axle", "t.csv:3"),
    ("position_m,load_N\n0,170000,5\n", "expected 2 values", "t.csv:2"),
    ("position_m,load_N\n", "no axles", "t.csv"),
])
def test_csv_errors_name_the_problem(tmp_path, text, fragment, where):
    path = _write(tmp_path / "t.csv", text)
    with pytest.raises(DefinitionError) as err:
        lt.read_csv(path)
    assert fragment in str(err.value)
    assert err.value.field.endswith(where)


def test_csv_missing_file(tmp_path):
    with pytest.raises(DefinitionError) as err:
        lt.read_csv(tmp_path / "nope.csv")
    assert "not found" in str(err.value) and "nope.csv" in err.value.field


def test_user_toml_file_and_errors(tmp_path):
    good = _write(tmp_path / "two.toml", 'name = "two"\nsource = "test"\ndescription = "x"\n'
                  '[[axles]]\nposition_m = 1.0\nload_N = 5.0e4\n[[axles]]\nposition_m = 4.0\nload_N = 6.0e4\n')
    train = lt.load_train(str(good))
    assert train.positions == (0.0, 3.0) and train.loads == (5.0e4, 6.0e4)
    bad = _write(tmp_path / "bad.toml", 'name = "bad"\nsource = "test"\n[[bogies]]\nspacing_m = 0.0\n'
                 'wheelbase_m = 3.0\nmass_kg = 1000.0\n')
    with pytest.raises(DefinitionError) as err:
        lt.load_train(str(bad))
    assert "gravity_m_s2" in err.value.field
    both = _write(tmp_path / "both.toml", 'name = "b"\nsource = "t"\ngravity_m_s2 = 9.81\n[[bogies]]\n'
                  'spacing_m = 0.0\nwheelbase_m = 3.0\nmass_kg = 1.0\naxle_load_N = 1.0\n')
    with pytest.raises(DefinitionError) as err:
        lt.load_train(str(both))
    assert err.value.field == "both.toml.bogies[0]"


def test_loadtrain_validation():
    ok = lt.LoadTrain("t", (0.0, 1.0), (1.0, 2.0), "test")
    assert ok.length == 1.0 and ok.n_axles == 2 and ok.total_load == 3.0
    p, f = ok.as_arrays()
    p[0] = 9.0
    assert ok.positions[0] == 0.0  # as_arrays returns copies
    cases = [
        (((), ()), "positions"),
        (((0.0, 1.0), (1.0,)), "loads"),
        (((0.5, 1.0), (1.0, 1.0)), "positions[0]"),
        (((0.0, 2.0, 1.0), (1.0, 1.0, 1.0)), "positions[2]"),
        (((0.0, 1.0), (1.0, 0.0)), "loads[1]"),
        (((0.0, 1.0), (1.0, float("nan"))), "loads[1]"),
        (((0.0, float("inf")), (1.0, 1.0)), "positions[1]"),
    ]
    for (positions, loads), field in cases:
        with pytest.raises(DefinitionError) as err:
            lt.LoadTrain("t", positions, loads, "test")
        assert err.value.field == field
