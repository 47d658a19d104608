"""Connection transforms (factor/offset, unit conversion) and port aliases."""

import numpy as np
import pytest
from me_helpers import write_scenario

import cosim
from cosim.errors import ScenarioError
from cosim.scenario.loader import load_scenario
from cosim.system.build import build_system
from cosim.units import parse_unit, unit_conversion


def _scenario(tmp_path, components, connections, **extra):
    return write_scenario(
        tmp_path,
        {
            "name": "t",
            "time": {"start": 0, "stop": 0.1, "step": 0.01},
            "components": components,
            "connections": connections,
            **extra,
        },
    )


def test_unit_table():
    assert unit_conversion(None, "km/h", None, "m/s", "") == pytest.approx((1 / 3.6, 0.0))
    assert unit_conversion(None, "mm", None, "m", "") == pytest.approx((1e-3, 0.0))
    assert unit_conversion(None, "deg", None, "rad", "") == pytest.approx((np.pi / 180, 0.0))
    assert unit_conversion(None, "degC", None, "K", "") == pytest.approx((1.0, 273.15))
    assert unit_conversion(None, "N.m", None, "kN m", "") == pytest.approx((1e-3, 0.0))
    assert parse_unit("m/s2") == parse_unit("m.s-2")
    assert parse_unit("furlong") is None
    with pytest.raises(ScenarioError, match="'m/s'.*'N'"):
        unit_conversion(None, "m/s", None, "N", "x")


def test_factor_offset_connection(tmp_path):
    sc = _scenario(
        tmp_path,
        {
            "src": {"python": "cosim.blocks:Constant", "parameters": {"value": 3.0}},
            "g": {"python": "cosim.blocks:Gain", "parameters": {"k": 1.0}},
        },
        [{"from": "src.y", "to": "g.u", "factor": 2.0, "offset": 1.0}],
    )
    [run] = cosim.run_scenario(sc, out=tmp_path / "out", progress=False, report=False)
    assert run.ok
    assert np.all(run.results["g.y"][1:] == 7.0)
    assert run.results["src.y"][-1] == 3.0  # the bus keeps the source value


def test_plain_connection_has_no_transform(tmp_path):
    sc = _scenario(
        tmp_path,
        {
            "src": {"python": "cosim.blocks:Constant", "parameters": {"value": 3.0}},
            "g": {"python": "cosim.blocks:Gain"},
        },
        ["src.y -> g.u"],
    )
    system = build_system(load_scenario(sc))
    assert system.gather_of("g").transform is None  # a plain take
    assert "push_inputs" not in vars(system.component("g"))


def test_unit_conversion_between_fmus(tmp_path, msd2_fmu):
    """msd.x [m] -> a Python block's input declared in mm: converted by 1000."""
    blocks = tmp_path / "mm_block.py"
    blocks.write_text(
        "from cosim.block import Block, Input, Output\n"
        "class Mm(Block):\n    u = Input(unit='mm')\n    y = Output(unit='mm')\n"
        "    direct_feedthrough = True\n"
        "    def setup(self, t0):\n        self.y = self.u\n"
        "    def step(self, t, dt):\n        self.y = self.u\n"
        "class Speed(Block):\n    u = Input(unit='N')\n    def step(self, t, dt):\n        pass\n"
    )
    sc = _scenario(
        tmp_path,
        {"m": {"fmu": str(msd2_fmu)}, "b": {"python": "mm_block.py:Mm"}},
        ["m.x -> b.u"],
        algorithm="gauss-seidel",
    )
    [run] = cosim.run_scenario(sc, out=tmp_path / "out", progress=False, report=False)
    assert run.ok
    np.testing.assert_allclose(run.results["b.y"], 1000 * run.results["m.x"], rtol=1e-12)
    bad = _scenario(
        tmp_path, {"m": {"fmu": str(msd2_fmu)}, "b": {"python": "mm_block.py:Speed"}}, ["m.v -> b.u"]
    )
    with pytest.raises(ScenarioError, match=r"'m/s' cannot be converted to 'N'"):
        build_system(load_scenario(bad))
    off = _scenario(
        tmp_path,
        {"m": {"fmu": str(msd2_fmu)}, "b": {"python": "mm_block.py:Speed"}},
        [{"from": "m.v", "to": "b.u", "unit_conversion": False}],
    )
    build_system(load_scenario(off))


def test_aliases_rename_and_assemble(tmp_path, msd2_fmu):
    """'position' is the FMU's x; 'state[1..2]' assembles the scalars x and v; parameters too."""
    sc = _scenario(
        tmp_path,
        {
            "m": {
                "fmu": str(msd2_fmu),
                "ports": {"position": "x", "state[1]": "x", "state[2]": "v", "force": "F", "stiffness": "k"},
                "parameters": {"stiffness": 4.0},
            },
            "g": {"python": "cosim.blocks:Gain", "parameters": {"k": -1.0}},
        },
        ["m.position -> g.u", "g.y -> m.force"],
        record=["m.position", "m.state", "m.v"],
        events=[{"at": 0.05, "set": {"m.stiffness": 2.0}}],
    )
    with pytest.raises(ScenarioError, match="'x' is aliased twice"):
        build_system(load_scenario(sc))  # x cannot be both 'position' and 'state[1]'


@pytest.mark.parametrize("isolation", ["none", "process"])
def test_aliases_run(tmp_path, msd2_fmu, isolation):
    """Also isolated: the host renames its ports the same way, so both lay them out alike."""
    sc = _scenario(
        tmp_path,
        {
            "m": {
                "fmu": str(msd2_fmu),
                "isolation": isolation,
                "ports": {"state[1]": "x", "state[2]": "v", "force": "F", "stiffness": "k"},
                "parameters": {"stiffness": 4.0},
            },
            "g": {"python": "cosim.blocks:Gain", "parameters": {"k": -1.0}},
        },
        ["m.state[1] -> g.u", "g.y -> m.force"],
        record=["m.state", "m.a", "g.y"],
        events=[{"at": 0.05, "set": {"m.stiffness": 2.0}}],
    )
    [run] = cosim.run_scenario(sc, out=tmp_path / "out", progress=False, report=False)
    assert run.ok, run.outcome.stop_reason
    assert run.results.names[:3] == ["m.state[1]", "m.state[2]", "m.a"]
    ref = _scenario(
        tmp_path / "ref",
        {
            "m": {"fmu": str(msd2_fmu), "parameters": {"k": 4.0}},
            "g": {"python": "cosim.blocks:Gain", "parameters": {"k": -1.0}},
        },
        ["m.x -> g.u", "g.y -> m.F"],
        record=["m.x", "m.v", "m.a", "g.y"],
        events=[{"at": 0.05, "set": {"m.k": 2.0}}],
    )
    [r2] = cosim.run_scenario(ref, out=tmp_path / "out2", progress=False, report=False)
    np.testing.assert_array_equal(run.results["m.state[1]"], r2.results["m.x"])
    np.testing.assert_array_equal(run.results["m.state[2]"], r2.results["m.v"])
    np.testing.assert_array_equal(run.results["g.y"], r2.results["g.y"])
    assert run.results.meta["components"][0].get("isolation", "none") == isolation


def test_alias_to_unknown_port(tmp_path, msd2_fmu):
    sc = _scenario(tmp_path, {"m": {"fmu": str(msd2_fmu), "ports": {"q": "joint_position"}}}, [])
    with pytest.raises(ScenarioError, match="joint_position"):
        build_system(load_scenario(sc))


def test_isolation_of_a_model_exchange_fmu_is_refused(tmp_path, me_fmus):
    """ME is integrated by cosim's solver in this process: asking for a host is an error, not ignored."""
    me = {"fmu": str(me_fmus[("vdp", 2)]), "interface": "model-exchange", "isolation": "process"}
    sc = _scenario(tmp_path, {"m": me}, [])
    with pytest.raises(ScenarioError, match="isolation: process is not available for Model Exchange"):
        build_system(load_scenario(sc), None)
