"""Write a scenario file for the ME / SSP tests."""

from pathlib import Path

import yaml


def write_scenario(folder: Path, data: dict, name: str = "scenario.yaml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path
