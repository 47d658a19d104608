"""Every connection-transform path against a hand computation, at t = 0 and later steps.

Targets whose outputs show exactly what they were given:

* the C "all types" FMU (co-simulation): ``Real_out = Real_in + k`` after k steps, the input
  it was given before the step (``cosim.testing.types_fmu``);
* the mass-spring-damper with k = c = x0 = v0 = 0: ``a = F / m`` at every step, also at t0
  (a direct-feedthrough output computed in initialization mode from the t0 input).

Each transform must reach the FMU exactly once per gather: at t0 (the master's gather before
the FMU leaves initialization mode) and at every step (the algorithm's gather), in process and
in an isolated host process, with the Jacobi and the Gauss-Seidel rule.
"""

import zipfile

import numpy as np
import pytest
from me_helpers import write_scenario

import cosim
from cosim.scenario.loader import load_scenario
from cosim.system.build import build_system
from cosim.testing.types_fmu import build_types_fmu

STEP, STOP = 0.1, 0.4
N = round(STOP / STEP)
K = np.arange(N + 1)  # the tick of each recorded row
RAMP = K * STEP  # a ramp source y = t, sampled at the communication points


@pytest.fixture(scope="module")
def types2(fmu_dir):
    return build_types_fmu(2, fmu_dir)


def _run(tmp_path, data, **kw):
    path = write_scenario(tmp_path, {"name": "t", "time": {"start": 0, "stop": STOP, "step": STEP}, **data})
    [run] = cosim.run_scenario(path, out=tmp_path / "out", progress=False, report=False, **kw)
    assert run.ok, run.outcome.stop_reason
    return run.results


RAMP_BLOCK = (
    "from cosim.block import Block, Output\n"
    "class Ramp(Block):\n    y = Output(unit='km')\n"
    "    def setup(self, t0):\n        self.y = t0\n"
    "    def step(self, t, dt):\n        self.y = t + dt\n"
    "class KiloNewton(Block):\n    y = Output(unit='kN')\n"
    "    def setup(self, t0):\n        self.y = 0.002 + t0\n"
    "    def step(self, t, dt):\n        self.y = 0.002 + t + dt\n"
)


def _expected_echo(src: np.ndarray, factor: float, offset: float, algorithm: str) -> np.ndarray:
    """Real_out of the types FMU after each tick, given its source's values per tick: at t0 the
    t0 input; after step k the input it was given for that step (Jacobi: the source at t_k;
    Gauss-Seidel, source first: the source at t_k+1) plus k + 1."""
    given = factor * src + offset
    out = np.empty(N + 1)
    out[0] = given[0]
    out[1:] = (given[:-1] if algorithm == "jacobi" else given[1:]) + K[1:]
    return out


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
@pytest.mark.parametrize("isolation", ["none", "process"])
def test_yaml_factor_offset_on_a_cs_fmu(tmp_path, types2, algorithm, isolation):
    """A constant 2 with factor 10, offset 1 arrives as 21 at t0 (it arrived as 211 in process,
    the transform applied twice), and a ramp as 10 t + 1 at every later step."""
    (tmp_path / "ramp.py").write_text(RAMP_BLOCK)
    res = _run(
        tmp_path,
        {
            "algorithm": algorithm,
            "components": {
                "c": {"python": "cosim.blocks:Constant", "parameters": {"value": 2.0}},
                "r": {"python": "ramp.py:Ramp"},
                "f": {"fmu": str(types2), "isolation": isolation},
                "g": {"fmu": str(types2), "isolation": isolation},
            },
            "connections": [
                {"from": "c.y", "to": "f.Real_in", "factor": 10.0, "offset": 1.0},
                {"from": "r.y", "to": "g.Real_in", "factor": 10.0, "offset": 1.0},
                {"from": "r.y", "to": "g.x[2]", "factor": -3.0},
            ],
            "record": ["f.Real_out", "g.Real_out", "g.y[2]"],
        },
    )
    assert res["f.Real_out"][0] == 21.0
    np.testing.assert_allclose(res["f.Real_out"], _expected_echo(np.full(N + 1, 2.0), 10, 1, algorithm))
    np.testing.assert_allclose(res["g.Real_out"], _expected_echo(RAMP, 10, 1, algorithm), rtol=1e-12)
    np.testing.assert_allclose(res["g.y[2]"], _expected_echo(RAMP, -3, 0, algorithm), rtol=1e-12)


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
@pytest.mark.parametrize("isolation", ["none", "process"])
def test_unit_conversion_into_a_cs_fmu(tmp_path, msd2_fmu, algorithm, isolation):
    """kN -> the FMU's N: a = F / m with F = 1000 (0.002 + t), exact at t0 (computed in
    initialization mode from the t0 input) and later (a is a direct feedthrough of F)."""
    (tmp_path / "ramp.py").write_text(RAMP_BLOCK)
    m = 4.0
    res = _run(
        tmp_path,
        {
            "algorithm": algorithm,
            "components": {
                "s": {"python": "ramp.py:KiloNewton"},
                "m": {
                    "fmu": str(msd2_fmu),
                    "isolation": isolation,
                    "parameters": {"m": m, "k": 0.0, "c": 0.0, "x0": 0.0, "v0": 0.0},
                },
            },
            "connections": ["s.y -> m.F"],
            "record": ["m.a", "s.y"],
        },
    )
    force = 1000 * (0.002 + RAMP)  # N, per tick
    given = force if algorithm == "gauss-seidel" else np.concatenate([[force[0]], force[:-1]])
    assert res["m.a"][0] == pytest.approx(2.0 / m, rel=1e-12)
    np.testing.assert_allclose(res["m.a"], given / m, rtol=1e-12)


SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="lin">
  <ssd:System name="root">
    <ssd:Elements>
      <ssd:Component name="a" source="resources/AllTypes.fmu"/>
      <ssd:Component name="b" source="resources/AllTypes.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="Real_out" endElement="b" endConnector="Real_in">
        <ssc:LinearTransformation factor="10.0" offset="1.0"/>
      </ssd:Connection>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="0.4"/>
</ssd:SystemStructureDescription>
"""


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
@pytest.mark.parametrize("isolation", ["none", "process"])
def test_ssp_linear_transformation(tmp_path, types2, algorithm, isolation):
    """a.Real_out = 1.5 + k drives b.Real_in through LinearTransformation(10, 1)."""
    ssp = tmp_path / "lin.ssp"
    with zipfile.ZipFile(ssp, "w") as zf:
        zf.writestr("SystemStructure.ssd", SSD)
        zf.write(types2, "resources/AllTypes.fmu")
    overrides = {
        "algorithm": algorithm,
        "time": {"step": STEP},
        "components": {n: {"isolation": isolation} for n in "ab"},
        "record": ["a.Real_out", "b.Real_out"],
    }
    [run] = cosim.run_scenario(ssp, out=tmp_path / "out", progress=False, report=False, overrides=overrides)
    assert run.ok, run.outcome.stop_reason
    src = 1.5 + K
    np.testing.assert_allclose(run.results["a.Real_out"], src)
    np.testing.assert_allclose(run.results["b.Real_out"], _expected_echo(src, 10, 1, algorithm))


def test_transform_is_part_of_the_gather(tmp_path, types2):
    """The transform is data of the gather, components are left as they are."""
    path = write_scenario(
        tmp_path,
        {
            "name": "t",
            "time": {"start": 0, "stop": STOP, "step": STEP},
            "components": {
                "c": {"python": "cosim.blocks:Constant", "parameters": {"value": 2.0}},
                "f": {"fmu": str(types2)},
            },
            "connections": [{"from": "c.y", "to": "f.Real_in", "factor": 10.0, "offset": 1.0}],
        },
    )
    system = build_system(load_scenario(path))
    f = system.component("f")
    assert not {"push_inputs", "start"} & set(vars(f))
    tr = system.gather_of("f").transform
    assert tr is not None and tr.items() == [(f.in_offsets["Real_in"], 10.0, 1.0)]
    assert system.gather_of("c").transform is None


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_factor_offset_into_a_model_exchange_fmu(tmp_path, types2, algorithm):
    """The same FMU through Model Exchange (it never steps: Real_out = the input it holds). The
    t0 gather's transformed value is what it integrates over the first step, and so on; its row
    at t0 is its initialization output (start values: Model Exchange leaves initialization
    before the inputs are gathered)."""
    (tmp_path / "ramp.py").write_text(RAMP_BLOCK)
    res = _run(
        tmp_path,
        {
            "algorithm": algorithm,
            "components": {
                "r": {"python": "ramp.py:Ramp"},
                "f": {"fmu": str(types2), "interface": "model-exchange"},
            },
            "connections": [{"from": "r.y", "to": "f.Real_in", "factor": 10.0, "offset": 1.0}],
            "record": ["f.Real_out"],
        },
    )
    given = 10 * RAMP + 1
    assert res["f.Real_out"][0] == 1.5
    np.testing.assert_allclose(res["f.Real_out"][1:], given[:-1] if algorithm == "jacobi" else given[1:])
