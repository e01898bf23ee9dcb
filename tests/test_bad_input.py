"""Bad input gives one clear DefinitionError naming the field and the allowed range, before any
FE work starts (the assembly is patched to fail if it is reached)."""
import math

import pytest

from bridges import Bearing, BridgeDefinition, DefinitionError, Material, ModeSelection, Section
from bridges import beam_model
from bridges.moving_loads import MovingLoadCase
from trainmbs.scenario import scenario_from_mapping, load_scenario


@pytest.fixture(autouse=True)
def no_fe(monkeypatch):
    def fail(*a, **k):
        raise AssertionError("FE assembly reached")
    monkeypatch.setattr(beam_model.BeamModel, "assemble", classmethod(lambda cls, d: fail()))


@pytest.mark.parametrize("table, field, allowed", [
    ({"spans": [30.0, 0.0]}, "bridge.spans[1]", "> 0 m"),
    ({"spans": [-5.0]}, "bridge.spans[0]", "> 0 m"),
    ({"material": {"E": -1.0}}, "bridge.material.E", "> 0 Pa"),
    ({"material": {"rho": 0.0}}, "bridge.material.rho", "> 0 kg/m³"),
    ({"superimposed_mass": -10.0}, "bridge.superimposed_mass", ">= 0 kg/m"),
    ({"section": {"width": 0.0}}, "bridge.section.width", "> 0 m"),
    ({"bearings": [{"kind": "elastic", "kz": -1e8}, {"kind": "roller"}]}, "bridge.bearings[0].kz", "> 0 N/m"),
    ({"bearings": [{"kind": "hinged"}, {"kind": "roller"}]}, "bridge.bearings[0].kind", "'pinned'"),
    ({"bearings": [{"kind": "roller"}, {"kind": "roller"}]}, "bridge.bearings (span 0)", "pinned"),
    ({"modes": {"count": 0}}, "bridge.modes.count", "> 0"),
    ({"sectoin": {}}, "bridge.sectoin", "section"),
])
def test_bridge_field_errors(table, field, allowed):
    with pytest.raises(DefinitionError) as exc:
        scenario_from_mapping({"bridge": table})
    assert exc.value.field == field
    assert allowed in str(exc.value)


def test_misspelled_key_suggests_the_right_one():
    with pytest.raises(DefinitionError, match="did you mean 'superimposed_mass'"):
        scenario_from_mapping({"bridge": {"superimposed_mas": 1.0}})


@pytest.mark.parametrize("table, field", [
    ({"moving_load": {"speed_kmh": 0.0}}, "moving_load.speed_kmh"),
    ({"moving_load": {"speed_kmh": -300.0}}, "moving_load.speed_kmh"),
    ({"moving_load": {"solver": "ansys"}}, "moving_load.solver"),
    ({"moving_load": {"track": 3}}, "moving_load.track"),
    ({"sweep": {"speed_step_kmh": 0.0}}, "sweep.speed_step_kmh"),
    ({"sweep": {"speed_min_kmh": 500.0, "design_speed_kmh": 300.0}}, "sweep.speed_max_kmh"),
])
def test_run_field_errors(table, field):
    with pytest.raises(DefinitionError) as exc:
        scenario_from_mapping(table)
    assert exc.value.field == field


def test_unknown_train_names_field_and_lists_choices():
    sc = scenario_from_mapping({"moving_load": {"train": "TGV-Duplex-9000"}})
    with pytest.raises(DefinitionError) as exc:
        sc.moving_load_train()
    assert exc.value.field == "moving_load.train"
    assert "HSLM-A1" in str(exc.value) and "ICE3" in str(exc.value)


def test_more_modes_than_the_mesh_can_give():
    d = BridgeDefinition(spans=(8.0,), modes=ModeSelection(count=500), section=Section(width=2.0, height=1.0))
    with pytest.raises(DefinitionError) as exc:
        beam_model.build_beam_basis(d)
    assert exc.value.field == "modes.count" and "free DOFs" in str(exc.value)


def test_negative_speed_in_python_api():
    with pytest.raises(DefinitionError, match="speed"):
        MovingLoadCase((0.0,), (1e5,), -10.0)


def test_malformed_toml_names_the_file(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[bridge]\nspans = [30.0,\n")
    with pytest.raises(DefinitionError) as exc:
        load_scenario(p)
    assert "bad.toml" in exc.value.field and "malformed TOML" in str(exc.value)


def test_python_api_validates_too():
    with pytest.raises(DefinitionError, match="E"):
        Material(E=0.0)
    with pytest.raises(DefinitionError, match="kz"):
        Bearing("elastic", kz=math.nan)


# --- issue 12: non-finite and absurd numbers, files, sizes -------------------------------------
DEFECTS = {"sinusoid": {"kind": "sinusoid", "amplitude": 1e-3, "wavelength": 5.0},
           "dip": {"kind": "cosine_dip", "depth": 2e-3, "length": 0.5, "position": 6.0}}


def _with(base, **kw):
    return {**base, **kw}


@pytest.mark.parametrize("data, field, allowed", [
    ({"bridge": {"spans": [1e4]}}, "bridge.spans[0]", "<= 2500 m"),                 # a 10 km span
    ({"bridge": {"spans": [math.inf]}}, "bridge.spans[0]", "<= 2500 m"),
    ({"bridge": {"material": {"rho": 1e300}}}, "bridge.material.rho", "<= 25000 kg/m³"),
    ({"bridge": {"material": {"E": math.inf}}}, "bridge.material.E", "<= 1.2e+12 Pa"),
    ({"bridge": {"bearings": [{"kind": "elastic", "kz": 1e300}, {"kind": "roller"}]}},
     "bridge.bearings[0].kz", "<= 1e+13 N/m, or inf"),
    ({"bridge": {"superimposed_mass": math.inf}}, "bridge.superimposed_mass", "<= 100000 kg/m"),
    ({"bridge": {"section": {"width": 1e300}}}, "bridge.section.width", "<= 100 m"),
    ({"bridge": {"tracks": [{"eccentricity": math.nan}]}}, "bridge.tracks[0].eccentricity", ">= -50 m"),
    ({"bridge": {"spans": [2000.0], "mesh": {"element_length": 0.05}}}, "bridge.mesh.element_length", "20000"),
    ({"run": {"duration": 1e300}}, "run.duration", "<= 600 s"),
    ({"run": {"tail": math.inf}}, "run.tail", "<= 120 s"),
    ({"solver": {"step": 1e-300}}, "solver.step", ">= 1e-06 s"),
    ({"solver": {"output_rate": math.inf}}, "solver.output_rate", "<= 100000 Hz"),
    ({"sweep": {"speed_max_kmh": 1e15}}, "sweep.speed_max_kmh", "<= 1000 km/h"),
    ({"sweep": {"speed_step_kmh": 1e-6}}, "sweep.speed_step_kmh", "km/h"),
    ({"trains": [{"consist": "ICE3-8", "start_position": math.inf}]}, "trains[0].start_position", "or nan"),
    ({"trains": [{"consist": "ICE3-8", "profile_start": math.inf}]}, "trains[0].profile_start", "<= 600 s"),
    ({"irregularity": {"defects": [_with(DEFECTS["sinusoid"], amplitude=math.nan)]}},
     "irregularity.defects[0].amplitude", "<= 0.1 m"),
    ({"irregularity": {"defects": [_with(DEFECTS["sinusoid"], start=math.nan)]}},
     "irregularity.defects[0].start", "m"),
    ({"irregularity": {"defects": [_with(DEFECTS["dip"], depth=math.nan)]}}, "irregularity.defects[0].depth", ">= 0 m"),
    # sign convention: depth >= 0 lowers the rail; a negative depth (a hump, which gave 15 800 kN
    # wheel loads without a word) is rejected
    ({"irregularity": {"defects": [_with(DEFECTS["dip"], depth=-2e-3)]}}, "irregularity.defects[0].depth", ">= 0 m"),
    ({"irregularity": {"n_bins": 2**62}}, "irregularity.n_bins", "<= 131072"),
    ({"earthquake": {"omega_g": 1e300}}, "earthquake.omega_g", "<= 300 rad/s"),
    ({"earthquake": {"trigger_position": -math.inf}}, "earthquake.trigger_position", "or nan"),
    ({"earthquake": {"kind": "synthetic", "pga": 1.0, "components": [0.0, 0.0, 0.0]}}, "earthquake.components", "> 0"),
    ({"output": {"deck_scale": math.inf}}, "output.deck_scale", "<= 1e+06"),
])
def test_non_finite_and_absurd_numbers_name_the_field(data, field, allowed):
    """inf passed every field without an upper bound and NaN every field without a range; huge
    values crashed deep inside (OverflowError, allocations of PiB) or blamed another field."""
    with pytest.raises(DefinitionError) as exc:
        scenario_from_mapping(data)
    assert exc.value.field == field
    assert allowed in str(exc.value)


def test_documented_inf_and_nan_still_pass():
    """A rigid elastic bearing (inf) and the "unused" NaN of start_position stay valid."""
    sc = scenario_from_mapping({"bridge": {"bearings": [{"kind": "elastic", "kz": math.inf}, {"kind": "roller"}]},
                                "trains": [{"consist": "ICE3-8", "start_position": math.nan}]})
    assert sc.bridge.bearings[0].kz == math.inf and math.isnan(sc.trains[0].start_position)


def test_huge_vehicle_values_in_a_file_name_the_field(tmp_path):
    (tmp_path / "car.toml").write_text('[[vehicle]]\nname = "X"\nkind = "moving_mass"\n'
                                       "car_body = { mass = 1e300 }\n")
    sc = scenario_from_mapping({"trains": [{"cars": ["car.toml"]}]})
    with pytest.raises(DefinitionError) as exc:
        sc.make_trains(tmp_path)
    assert exc.value.field == "trains[0].cars[0]: car.toml:vehicle[0].car_body.mass" and "<= 1e+10 kg" in str(exc.value)


def test_vehicle_file_with_a_table_instead_of_an_array(tmp_path):
    """[vehicle] instead of [[vehicle]] was a KeyError traceback."""
    (tmp_path / "car.toml").write_text('[vehicle]\nname = "X"\nkind = "moving_mass"\n')
    sc = scenario_from_mapping({"trains": [{"cars": ["car.toml"]}]})
    with pytest.raises(DefinitionError, match=r"car\.toml.*\[\[vehicle\]\].*double brackets"):
        sc.make_trains(tmp_path)


def test_unknown_car_names_its_list_entry():
    sc = scenario_from_mapping({"trains": [{"cars": ["ICE3-MOTOR", ""]}]})
    with pytest.raises(DefinitionError) as exc:
        sc.make_trains()
    assert exc.value.field == "trains[0].cars[1]"


@pytest.mark.parametrize("content, message", [
    (bytes(range(256)), "binary file"),
    ("name = 'Zürich'\n".encode("latin-1"), "not UTF-8 text (byte 9, line 1)"),
    ("name = 'x'\n".encode("utf-16"), "UTF-16"),
    (b"name = 'a'\nname = 'b'\n", "a key or table is given twice"),
])
def test_unreadable_scenario_files_name_the_file(tmp_path, content, message):
    p = tmp_path / "s.toml"
    p.write_bytes(content)
    with pytest.raises(DefinitionError) as exc:
        load_scenario(p)
    assert exc.value.field == str(p) and message in str(exc.value)


def test_a_folder_given_as_a_file(tmp_path):
    """IsADirectoryError tracebacks for a scenario, a record and a profile."""
    from bridges.ground_motion import from_csv, read_at2
    from irregularities import TrackIrregularity
    for read in (load_scenario, read_at2, from_csv, TrackIrregularity.from_csv):
        with pytest.raises(DefinitionError, match="is a folder"):
            read(tmp_path)


AT2_HEAD = "PEER NGA STRONG MOTION DATABASE RECORD\nTEST 1999\nACCELERATION TIME SERIES IN UNITS OF G\n"


@pytest.mark.parametrize("line4, data, message", [
    ("NPTS=    3, DT= 1.2.3 SEC", "0.1 0.2 0.3", "line 4 has no NPTS/DT"),            # was a ValueError
    ("NPTS= 5000, DT= 100 SEC", "0.1 " * 5000, "0 < DT <= 0.1 s"),                  # hung resampling 5e5 s
    ("NPTS= 200000, DT= 0.01 SEC", "0.1 " * 200000, "<= 1000 s"),
    ("NPTS= 3, DT= 0.01 SEC", "0.1 \x1b[2J\x00" + "x" * 500, "binary"),
    ("NPTS= 3, DT= 0.01 SEC", "0.1 \x1b[2J" + "x" * 500, "non-numeric data: '?[2Jxxxxxxxxxxxxxxxx…'"),
])
def test_at2_header_and_data_errors(tmp_path, line4, data, message):
    from bridges.ground_motion import read_at2
    p = tmp_path / "r.AT2"
    p.write_text(AT2_HEAD + line4 + "\n" + data + "\n")
    with pytest.raises(DefinitionError) as exc:
        read_at2(p)
    assert exc.value.field == str(p) and message in str(exc.value)
    assert len(str(exc.value)) < 200 + len(str(p))       # a short quote, not the file's line


def test_at2_error_quotes_a_short_printable_prefix(tmp_path):
    from bridges.ground_motion import read_at2
    p = tmp_path / "r.AT2"
    p.write_text("a\nb\n" + "\x1b[31m" + "G" * 10000 + "\nNPTS= 3, DT= 0.01\n1 2 3\n")
    with pytest.raises(DefinitionError) as exc:
        read_at2(p)
    assert "\x1b" not in str(exc.value) and len(str(exc.value)) < 200 + len(str(p))


def test_empty_csv_record(tmp_path):
    from bridges.ground_motion import from_csv
    p = tmp_path / "r.csv"
    p.write_text("")
    with pytest.raises(DefinitionError, match="empty file"):
        from_csv(p)


def test_irregularity_sizes_are_estimated_before_allocating():
    """A 20 000 km profile (--length 2e7) and a cosine sum of 10⁵ bins over 100 km tried to allocate
    GiB–EiB; both are refused with the limit before any array exists."""
    from irregularities import IrregularityConfig, build
    with pytest.raises(DefinitionError) as exc:
        build(IrregularityConfig(kind="spectrum"), 2e7)
    assert exc.value.field == "irregularity.dx" and "4000000 points" in str(exc.value)
    with pytest.raises(DefinitionError) as exc:
        build(IrregularityConfig(kind="spectrum", n_bins=100000), 1e5)
    assert exc.value.field == "irregularity.n_bins" and "<= 2 GiB" in str(exc.value)
