"""Defects (exact values and slopes) and the [irregularity] scenario section."""
import math

import numpy as np
import pytest

import irregularities as ir
from bridges.base.errors import DefinitionError
from bridges.base.schema import load_toml


# --- defects ----------------------------------------------------------------------------------------
def _fd_check(defect, s, h, third, jump=0.0):
    """Central difference vs the exact slope: |error| ≤ h²/6·max|r‴| (``third``) where r is smooth and
    ≤ h/4·|jump of r″| (``jump``) next to the ends of a C¹ defect, plus rounding."""
    v, d = defect.evaluate(s)
    vp, _ = defect.evaluate(s + h)
    vm, _ = defect.evaluate(s - h)
    assert np.max(np.abs((vp - vm) / (2 * h) - d)) <= h**2 / 6 * third + h / 4 * jump + 1e-9 * np.abs(d).max()
    return v, d


def test_sinusoid_values_and_slope():
    A, lam = 2e-3, 12.0
    k = 2 * math.pi / lam
    d = ir.Sinusoid(amplitude=A, wavelength=lam, start=10.0, length=36.0)
    s = np.linspace(10.5, 45.5, 301)
    v, _ = _fd_check(d, s, 1e-3, A * k**3)
    np.testing.assert_allclose(v, A * np.sin(k * (s - 10.0)), atol=1e-15)
    assert d.evaluate(np.array([9.9, 46.1]))[0].tolist() == [0.0, 0.0]


def test_cosine_dip_values_and_slope():
    """Depth at the centre, 0 value and 0 slope at ±length/2, r‴ ≤ (depth/2)(2π/length)³."""
    D, L, x0 = 3e-3, 0.8, 50.0
    d = ir.CosineDip(depth=D, length=L, position=x0)
    s = np.linspace(x0 - 0.5, x0 + 0.5, 1001)
    _fd_check(d, s, 1e-5, 0.5 * D * (2 * math.pi / L) ** 3, 0.5 * D * (2 * math.pi / L) ** 2)
    v, p = d.evaluate(np.array([x0, x0 - L / 2, x0 + L / 2, x0 + L / 4]))
    assert v[0] == pytest.approx(-D) and abs(v[1]) < 1e-18 and abs(v[2]) < 1e-18
    assert abs(p[1]) < 1e-15 and p[3] == pytest.approx(0.5 * D * 2 * math.pi / L)


def test_step_values_and_slope():
    """h after, 0 before, C¹ transition with peak slope πh/(2L) at the position."""
    H, x0, L = 1.5e-3, 20.0, 0.1
    d = ir.Step(height=H, position=x0, smoothing=L)
    s = np.linspace(x0 - 0.2, x0 + 0.2, 801)
    _fd_check(d, s, 1e-6, 0.5 * H * (math.pi / L) ** 3, 0.5 * H * (math.pi / L) ** 2)
    v, p = d.evaluate(np.array([x0 - 0.06, x0, x0 + 0.06]))
    assert v.tolist() == pytest.approx([0.0, H / 2, H]) and p[1] == pytest.approx(math.pi * H / (2 * L))


def test_defects_on_track_targets_and_exact_at():
    """Defects add to the chosen rails; at() evaluates them exactly (a 0.3 m dip on a 0.25 m grid
    would be badly sampled); combine == with_defects."""
    x = np.arange(0.0, 100.25, 0.25)
    base = ir.TrackIrregularity.zero(x)
    dip = ir.CosineDip(depth=2e-3, length=0.3, position=40.1, rail="left")
    lat = ir.Sinusoid(amplitude=1e-3, wavelength=10.0, direction="lateral")
    t = ir.combine(base, dip, lat)
    assert t.defects == base.with_defects(dip, lat).defects
    v, d = t.at(np.array([40.1]))
    assert v[:2, 0].tolist() == pytest.approx([-2e-3, 0.0])
    assert v[2, 0] == v[3, 0] == pytest.approx(1e-3 * math.sin(2 * math.pi * 40.1 / 10.0))
    v, d = t.at(np.array([2.5]))
    assert v[:, 0].tolist() == pytest.approx([0.0, 0.0, 1e-3, 1e-3])
    assert d[2, 0] == pytest.approx(0.0, abs=1e-15)


def test_defect_errors():
    with pytest.raises(DefinitionError, match="wavelength.*> 0"):
        ir.Sinusoid(amplitude=1e-3, wavelength=0.0)
    with pytest.raises(DefinitionError, match="rail.*'both'"):
        ir.Step(height=1e-3, position=1.0, rail="middle")


# --- config -----------------------------------------------------------------------------------------
def _cfg(**kw):
    return ir.config_from_mapping(kw)


@pytest.mark.parametrize("data, pattern", [
    ({"kind": "spectrum", "track_class": 7}, r"irregularity\.track_class: 7 is out of range.*<= 6"),
    ({"kind": "spectrum", "track_class": 0}, r"irregularity\.track_class.*>= 1"),
    ({"kind": "spectrum", "sead": 3}, r"irregularity\.sead: unknown key 'sead'; did you mean 'seed'"),
    ({"kind": "random"}, r"irregularity\.kind: unknown value 'random'.*'none', 'spectrum', 'file'"),
    ({"kind": "spectrum", "spectrum": "german", "level": "medium"}, r"irregularity\.level.*'low', 'high'"),
    ({"kind": "spectrum", "level": "low"}, r"irregularity\.level.*has no levels"),
    ({"kind": "spectrum", "spectrum": "sncf", "components": ["alignment"]},
     r"irregularity\.components\[0\].*'vertical'"),
    ({"kind": "spectrum", "band": [80.0, 1.0]}, r"irregularity\.band.*lambda_min < lambda_max"),
    ({"kind": "spectrum", "band": [-1.0, 1.0]}, r"irregularity\.band\[0\].*> 0"),
    ({"kind": "spectrum", "seed": -2}, r"irregularity\.seed.*>= 0"),
    ({"kind": "spectrum", "dx": 0}, r"irregularity\.dx.*> 0"),
    ({"kind": "spectrum", "method": "fft"}, r"irregularity\.method.*'cosine_sum', 'ifft'"),
    ({"kind": "file"}, r"irregularity\.file: required"),
    ({"kind": "spectrum", "spectrum": "table"}, r"irregularity\.tables: required"),
    ({"defects": [{"kind": "cosine_dip", "depth": 1e-3, "length": 0.5}]},
     r"irregularity\.defects\[0\]\.position: required for a cosine_dip"),
    ({"defects": [{"kind": "step", "height": 1e-3, "position": 1.0, "hight": 2}]},
     r"irregularity\.defects\[0\]\.hight: unknown key.*did you mean 'height'"),
])
def test_config_errors_name_field_and_range(data, pattern):
    with pytest.raises(DefinitionError, match=pattern):
        _cfg(**data)


def test_build_none_and_defects():
    cfg = _cfg(kind="none", dx=0.5, defects=[{"kind": "step", "height": 1e-3, "position": 30.0}])
    t = ir.build(cfg, 100.0, start_m=-20.0)
    assert t.x[0] == -20.0 and t.x[-1] >= 80.0 and np.all(t.rails == 0)
    assert t.at(40.0)[0][:2].tolist() == pytest.approx([1e-3, 1e-3])


def test_build_spectrum_streams_ramp_and_coverage(tmp_path):
    """build() = the generators with PCG64([seed, i]) per component, combined and ramped; dropping a
    component leaves the others unchanged; the profile set covers [start, start + length]."""
    toml = tmp_path / "s.toml"
    toml.write_text('[irregularity]\nkind = "spectrum"\nspectrum = "german"\nlevel = "high"\n'
                    'seed = 7\nramp = 10.0\ndx = 0.2\n')
    cfg = ir.config_from_mapping(load_toml(toml)["irregularity"])
    t = ir.build(cfg, 300.0, start_m=-50.0)
    assert t.x[0] == -50.0 and t.x[-1] >= 250.0 - 1e-9
    v = ir.spectral_representation(ir.german("high", "vertical"), 300.0, 0.2, [7, 0], x0=-50.0)
    c = ir.spectral_representation(ir.german("high", "cross_level"), 300.0, 0.2, [7, 2], x0=-50.0)
    after = t.x >= -40.0
    np.testing.assert_allclose(0.5 * (t.z_left + t.z_right)[after], v.values[after], atol=1e-15)
    np.testing.assert_allclose((t.z_left - t.z_right)[after], c.values[after], atol=1e-15)
    assert np.all(t.rails[:, 0] == 0)
    only_v = ir.build(_cfg(kind="spectrum", spectrum="german", level="high", seed=7, ramp=10.0, dx=0.2,
                           components=["vertical"]), 300.0, start_m=-50.0)
    np.testing.assert_allclose(only_v.z_left, 0.5 * (t.z_left + t.z_right), rtol=0, atol=1e-15)
    assert np.all(only_v.y_left == 0)


def test_build_ifft_fra_default_and_file(tmp_path):
    t = ir.build(_cfg(kind="spectrum", method="ifft", seed=1), 500.0)
    assert t.slopes is not None and np.std(t.z_left) > 0
    path = t.to_csv(tmp_path / "p.csv")
    back = ir.build(_cfg(kind="file", file="p.csv", ramp=0.0), 500.0, base=tmp_path)
    np.testing.assert_array_equal(back.rails, t.rails)


def test_build_table_spectrum(tmp_path):
    lam = np.geomspace(1.0, 100.0, 9)
    (tmp_path / "v.csv").write_text("wavelength_m,psd_m2_per_rad_per_m\n" + "".join(
        f"{a:.17g},{1e-7 * (2 * math.pi / a) ** -3:.17g}\n" for a in lam))
    cfg = _cfg(kind="spectrum", spectrum="table", tables={"vertical": "v.csv"}, seed=2)
    assert cfg.components == ("vertical",)
    t = ir.build(cfg, 200.0, base=tmp_path)
    assert np.all(t.y_left == 0) and np.std(t.z_left) > 0
