"""Scenarios and sweep files for the sweep tests (Python-only, plus the C mass-spring-damper)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pyarrow.parquet as pq
import yaml

from cosim.sweep.journal import VOLATILE

HERE = Path(__file__).parent


def tracking_scenario(stop=1.0, step=0.002, killer: dict | None = None, substeps=4) -> dict:
    data = {
        "name": "tracking",
        "time": {"start": 0.0, "stop": stop, "step": step},
        "algorithm": "gauss-seidel",
        "components": {
            "ref": {
                "python": "cosim.sweep.demo:Reference",
                "parameters": {"target": 0.5, "duration": 0.5, "t0": 0.1},
            },
            "ctrl": {
                "python": "cosim.sweep.demo:Controller",
                "parameters": {"kp": 40.0, "kd": 8.0, "m_hat": 2.0},
            },
            "plant": {
                "python": "cosim.sweep.demo:Plant",
                "parameters": {"m": 2.0, "mu": 0.05, "disturbance": 0.5, "substeps": substeps},
            },
        },
        "connections": [
            "ref.r -> ctrl.r",
            "ref.rd -> ctrl.rd",
            "ref.rdd -> ctrl.rdd",
            "plant.x -> ctrl.x",
            "plant.v -> ctrl.v",
            "ctrl.F -> plant.F",
        ],
        "metrics": "cosim.sweep.demo:tracking_metrics",
        "variants": {
            "model_based": {},
            "robust_adaptive": {
                "components": {"ctrl": {"parameters": {"kp": 160.0, "kd": 25.0, "ki": 120.0, "m_hat": 2.2}}}
            },
        },
    }
    if killer is not None:
        data["components"]["killer"] = {"python": f"{HERE / 'sweep_blocks.py'}:Killer", "parameters": killer}
    return data


def small_sweep(samples=3, grid=None, **extra) -> dict:
    data = {
        "name": "small",
        "scenario": "scenario.yaml",
        "grid": grid if grid is not None else {"components.ctrl.parameters.kd": [6.0, 10.0]},
        "monte_carlo": {
            "samples": samples,
            "seed": 3,
            "parameters": {
                "components.plant.parameters.m": {"uniform": [1.5, 2.5]},
                "components.plant.parameters.mu": {"normal": [0.05, 0.01]},
                "components.ctrl.parameters.m_hat": {"scale_uniform": [-0.1, 0.1]},
            },
        },
        "report": {"worst": 4, "run_reports": 1},
    }
    data.update(extra)
    return data


def write(folder: Path, scenario: dict, sweep: dict, fmus: dict | None = None) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    if fmus:
        (folder / "fmus").mkdir(exist_ok=True)
        for name, path in fmus.items():
            shutil.copy(path, folder / "fmus" / name)
    (folder / "scenario.yaml").write_text(yaml.safe_dump(scenario, sort_keys=False))
    path = folder / "sweep.yaml"
    path.write_text(yaml.safe_dump(sweep, sort_keys=False))
    return path


def table(out: Path) -> list[dict]:
    return pq.read_table(str(out / "runs.parquet")).to_pylist()


def stable(rows: list[dict]) -> list[dict]:
    """Rows without timing/placement columns, sorted by key."""
    return sorted(({k: v for k, v in r.items() if k not in VOLATILE} for r in rows), key=lambda r: r["key"])


def journal_lines(out: Path) -> list[dict]:
    path = out / "journal.jsonl"
    return (
        [json.loads(line) for line in path.read_text().splitlines() if line.strip()] if path.exists() else []
    )
