"""scenarios/swap_plant.yaml: a plant with other port names swapped in by aliases alone."""

import json
import pathlib

import numpy as np
import yaml

from cosim.api import run_scenario
from cosim.door.thirdparty import build_thirdparty_plant
from cosim.results.store import read_signals

REPO = pathlib.Path(__file__).resolve().parents[2]
SCEN = REPO / "scenarios"


def _short(tmp_path, name, fmu, stop=2.0):
    tmp_path.mkdir(parents=True, exist_ok=True)
    d = yaml.safe_load((SCEN / f"{name}.yaml").read_text())
    d["time"]["stop"] = stop
    d["components"]["plant"]["fmu"] = str(fmu)
    d["report"] = {"plots": []}
    p = tmp_path / f"{name}.yaml"
    p.write_text(yaml.safe_dump(d))
    return p


def test_swap_plant_by_aliases_gives_the_same_run(door_fmus, tmp_path):
    swap = yaml.safe_load((SCEN / "swap_plant.yaml").read_text())
    ref = yaml.safe_load((SCEN / "paper_numerical.yaml").read_text())
    # only the plant entry differs (fmu + ports); connections, records, metrics, plots are equal
    for key in ("connections", "record", "metrics", "report", "events", "variants"):
        assert swap.get(key) == ref.get(key), key
    plant = dict(swap["components"]["plant"])
    assert plant.pop("ports") and plant.pop("fmu") == "../fmus/ThirdPartyDoorRobot.fmu"
    ref_plant = dict(ref["components"]["plant"])
    ref_plant.pop("fmu")
    assert plant == ref_plant
    third = build_thirdparty_plant(door_fmus["fmi2"], tmp_path / "ThirdPartyDoorRobot.fmu")
    a = _short(tmp_path / "a", "swap_plant", third)
    b = _short(tmp_path / "b", "paper_numerical", door_fmus["fmi2"])
    run_scenario(a, "model_based", out=tmp_path / "ra", progress=False, report=False)
    run_scenario(b, "model_based", out=tmp_path / "rb", progress=False, report=False)
    ta, na, da = read_signals(tmp_path / "ra" / "model_based" / "signals.csv")
    tb, nb, db = read_signals(tmp_path / "rb" / "model_based" / "signals.csv")
    assert sorted(na) == sorted(nb) and "plant.base_pose[3]" in na and "plant.q[5]" in na
    np.testing.assert_array_equal(ta, tb)
    for name in nb:
        np.testing.assert_array_equal(da[:, na.index(name)], db[:, nb.index(name)], err_msg=name)
    ma = json.loads((tmp_path / "ra" / "metrics.json").read_text())["model_based"]
    mb = json.loads((tmp_path / "rb" / "metrics.json").read_text())["model_based"]
    assert {k: v for k, v in ma.items() if "wall" not in k} == {
        k: v for k, v in mb.items() if "wall" not in k
    }
