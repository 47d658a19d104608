"""The test FMUs in cosim.testing are themselves correct.

Everything is checked through fmpy only (an independent importer), so a
later failure in cosim's own FMU tests points at cosim, not at these FMUs.
"""

import ctypes
import re
import zipfile

import numpy as np
import pytest
from fmpy import extract, instantiate_fmu, read_model_description, simulate_fmu
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from cosim.testing import MSD_VALUE_REFERENCES as VR
from cosim.testing import build_msd_fmu, msd_exact
from cosim.testing.cfmu import fmi_headers_dir


@pytest.fixture(params=[2, 3], ids=["fmi2", "fmi3"])
def msd_fmu(request):
    """Both C variants; most checks must hold for each."""
    return request.getfixturevalue(f"msd{request.param}_fmu")


def _logger(messages):
    """fmpy logger callback for FMI 2 and 3: status is 3rd, message last."""
    return lambda *args: messages.append((args[-3], args[-1].decode()))


def _underdamped(t, m, k, c, x0, v0):
    """Closed-form free response (zeta < 1), independent of any matrix exponential."""
    wn = np.sqrt(k / m)
    sigma = c / (2 * m)
    wd = np.sqrt(wn**2 - sigma**2)
    e, cs, sn = np.exp(-sigma * t), np.cos(wd * t), np.sin(wd * t)
    x = e * (x0 * cs + (v0 + sigma * x0) / wd * sn)
    v = e * (v0 * cs - (sigma * v0 + wn**2 * x0) / wd * sn)
    return x, v


# ---- mass-spring-damper (C, FMI 2.0 and 3.0) -------------------------------


def test_msd_validates(msd_fmu):
    assert validate_fmu(str(msd_fmu)) == []


def test_msd_model_description(msd2_fmu, msd3_fmu):
    md2, md3 = read_model_description(str(msd2_fmu)), read_model_description(str(msd3_fmu))
    assert md2.coSimulation.modelIdentifier == "MassSpringDamper"
    assert md3.coSimulation.modelIdentifier == "MassSpringDamper3"
    assert md2.guid != md3.guid
    for md in (md2, md3):
        vrs = {v.name: v.valueReference for v in md.modelVariables if v.name != "time"}
        assert vrs == VR
        # only the acceleration has direct feedthrough from the input F
        feedthrough = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
        assert feedthrough == {"x": [], "v": [], "a": ["F"], "steps": [], "moving": []}


def test_msd_exports_every_header_function(msd_fmu, tmp_path):
    version = 3 if msd_fmu.stem.endswith("3") else 2
    header = (fmi_headers_dir() / f"fmi{version}Functions.h").read_text()
    declared = set(re.findall(rf"FMI{version}_Export\s+fmi{version}\w+TYPE\s+(fmi{version}\w+)", header))
    assert len(declared) > 40
    with zipfile.ZipFile(msd_fmu) as zf:
        (so,) = [n for n in zf.namelist() if n.endswith(".so")]
        lib = ctypes.CDLL(zf.extract(so, tmp_path))
    assert [f for f in sorted(declared) if not hasattr(lib, f)] == []


def test_msd_free_response_matches_analytic(msd_fmu):
    p = dict(m=2.0, k=8.0, c=0.8, x0=1.0, v0=0.5)
    r = simulate_fmu(str(msd_fmu), stop_time=5.0, output_interval=0.01, start_values=p)
    x, v = _underdamped(r["time"], **p)
    assert r["time"][-1] == pytest.approx(5.0)
    np.testing.assert_allclose(r["x"], x, rtol=0, atol=1e-11)
    np.testing.assert_allclose(r["v"], v, rtol=0, atol=1e-11)
    np.testing.assert_allclose(r["a"], (-p["k"] * x - p["c"] * v) / p["m"], rtol=0, atol=1e-10)


@pytest.mark.parametrize("dt", [0.01, 0.5])
def test_msd_exact_for_constant_force(msd_fmu, dt):
    """The exact step makes the result independent of the communication step."""
    p = dict(m=1.0, k=4.0, c=0.4, x0=0.0, v0=0.0)
    force = np.array([(0.0, 2.0), (10.0, 2.0)], dtype=[("time", float), ("F", float)])
    r = simulate_fmu(str(msd_fmu), stop_time=4.0, output_interval=dt, start_values=p, input=force)
    ref = msd_exact(r["time"], F=2.0, **p)
    np.testing.assert_allclose(r["x"], ref[:, 0], rtol=0, atol=1e-11)
    np.testing.assert_allclose(r["v"], ref[:, 1], rtol=0, atol=1e-11)


def test_msd_integer_and_boolean_outputs(msd_fmu):
    # critically damped: starts moving, comes to rest well before t = 10
    r = simulate_fmu(
        str(msd_fmu),
        stop_time=10.0,
        output_interval=0.1,
        start_values=dict(m=1.0, k=4.0, c=4.0, x0=1.0, v0=0.0),
    )
    assert r["steps"].dtype.kind == "i" and r["moving"].dtype == bool
    np.testing.assert_array_equal(r["steps"], np.arange(len(r)))
    np.testing.assert_array_equal(r["moving"], np.abs(r["v"]) > 1e-3)
    assert r["moving"].any() and not r["moving"][-1]


def test_msd_fail_at_returns_error_and_logs(msd_fmu):
    messages = []
    with pytest.raises(Exception, match="DoStep"):
        simulate_fmu(
            str(msd_fmu),
            stop_time=1.0,
            output_interval=0.01,
            start_values={"fail_at": 0.5},
            logger=_logger(messages),
        )
    assert [s for s, m in messages if "fail_at" in m] == [3]  # one Error message


def test_msd_nan_at_gives_nan(msd_fmu):
    r = simulate_fmu(str(msd_fmu), stop_time=1.0, output_interval=0.1, start_values={"nan_at": 0.5})
    late = r["time"] >= 0.5 - 1e-12
    assert np.isnan(r["x"][late]).all() and late.sum() == 6
    assert np.isfinite(r["x"][~late]).all() and np.isfinite(r["v"]).all()


def test_msd_warn_at_warns_once_and_continues(msd_fmu):
    messages = []
    r = simulate_fmu(
        str(msd_fmu),
        stop_time=1.0,
        output_interval=0.1,
        start_values={"warn_at": 0.3},
        logger=_logger(messages),
    )
    assert r["time"][-1] == pytest.approx(1.0)
    assert [s for s, m in messages if "warn_at" in m] == [1]  # one Warning message


def _initialized(fmu_path, tmp_path, messages):
    """Instantiate and initialize an FMU by hand through fmpy (FMI 2 or 3).

    Returns the instance and its Real/Float64 and Integer/Int32 accessors.
    """
    md = read_model_description(str(fmu_path))
    fmu = instantiate_fmu(extract(str(fmu_path), unzipdir=tmp_path), md, logger=_logger(messages))
    if md.fmiVersion == "2.0":
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        return fmu, fmu.setReal, fmu.getReal, fmu.getInteger
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    return fmu, fmu.setFloat64, fmu.getFloat64, fmu.getInt32


def test_msd_rejects_illegal_sets_after_init(msd_fmu, tmp_path):
    messages = []
    fmu, set_real, get_real, _ = _initialized(msd_fmu, tmp_path, messages)
    try:
        set_real([VR["k"]], [9.0])  # tunable: fine
        assert get_real([VR["k"]]) == [9.0]
        for name, value in [("x0", 2.0), ("fail_at", 1.0), ("x", 0.0), ("m", 0.0)]:
            with pytest.raises(Exception):
                set_real([VR[name]], [value])
        with pytest.raises(Exception):
            get_real([999])
        assert sum(s == 3 for s, _ in messages) == 5
    finally:
        fmu.terminate()
        fmu.freeInstance()


def test_msd_fmu_state_roundtrip(msd_fmu, tmp_path):
    messages = []
    fmu, _, get_real, get_int = _initialized(msd_fmu, tmp_path, messages)
    get_state = getattr(fmu, "getFMUState", None) or fmu.getFMUstate
    set_state = getattr(fmu, "setFMUState", None) or fmu.setFMUstate
    deserialize = getattr(fmu, "deserializeFMUState", None) or fmu.deSerializeFMUstate
    probe = [VR["x"], VR["v"]]
    try:
        fmu.doStep(0.0, 0.5)
        saved = get_state()
        blob = fmu.serializeFMUState(saved)
        fmu.doStep(0.5, 0.5)
        after = get_real(probe)
        set_state(saved)
        fmu.doStep(0.5, 0.5)
        assert get_real(probe) == after
        set_state(deserialize(blob))
        fmu.doStep(0.5, 0.5)
        assert get_real(probe) == after
        assert get_int([VR["steps"]]) == [2]
        assert messages == []
    finally:
        fmu.terminate()
        fmu.freeInstance()


def test_msd_build_is_cached(msd2_fmu):
    mtime = msd2_fmu.stat().st_mtime_ns
    assert build_msd_fmu(2, msd2_fmu.parent) == msd2_fmu
    assert msd2_fmu.stat().st_mtime_ns == mtime


# ---- Van der Pol (pythonfmu, FMI 2.0) --------------------------------------


def _vdp_reference(t, mu, u, x0=2.0, x1=0.0):
    rhs = lambda _, x: [x[1], mu * (1 - x[0] ** 2) * x[1] - x[0] + u]  # noqa: E731
    return solve_ivp(rhs, (t[0], t[-1]), [x0, x1], method="DOP853", t_eval=t, rtol=1e-12, atol=1e-12).y


def test_vdp_validates(vdp_fmu):
    assert validate_fmu(str(vdp_fmu)) == []
    md = read_model_description(str(vdp_fmu))
    assert {u.variable.name: u.dependencies for u in md.outputs} == {
        "x0": [],
        "x1": [],
        "xs[1]": [],
        "xs[2]": [],
    }


@pytest.mark.parametrize("mu, u", [(1.0, 0.0), (2.5, 0.5)])
def test_vdp_matches_solve_ivp(vdp_fmu, mu, u):
    forcing = np.array([(0.0, u), (10.0, u)], dtype=[("time", float), ("u", float)])
    r = simulate_fmu(
        str(vdp_fmu), stop_time=5.0, output_interval=0.01, start_values={"mu": mu}, input=forcing
    )
    ref = _vdp_reference(r["time"], mu, u)
    np.testing.assert_allclose(r["x0"], ref[0], rtol=0, atol=1e-7)
    np.testing.assert_allclose(r["x1"], ref[1], rtol=0, atol=1e-7)
    np.testing.assert_array_equal(r["xs[1]"], r["x0"])
    np.testing.assert_array_equal(r["xs[2]"], r["x1"])


def test_vdp_start_values_and_substeps(vdp_fmu):
    r = simulate_fmu(
        str(vdp_fmu),
        stop_time=2.0,
        output_interval=0.05,
        start_values={"x0_start": 0.5, "x1_start": -1.0, "substeps": 50},
    )
    assert (r["x0"][0], r["x1"][0]) == (0.5, -1.0)
    ref = _vdp_reference(r["time"], 1.0, 0.0, x0=0.5, x1=-1.0)
    np.testing.assert_allclose(r["x0"], ref[0], rtol=0, atol=1e-8)
