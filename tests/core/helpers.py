"""Helpers for the core tests: write a scenario next to copies of the test FMUs."""

import shutil
from pathlib import Path

import yaml


def write_scenario(
    folder: Path, data: dict, fmus: dict[str, Path] | None = None, name: str = "scenario.yaml"
) -> Path:
    """Write ``data`` as YAML into ``folder``; copy ``fmus`` ({file name: path}) into folder/fmus."""
    folder.mkdir(parents=True, exist_ok=True)
    if fmus:
        (folder / "fmus").mkdir(exist_ok=True)
        for fname, path in fmus.items():
            shutil.copy(path, folder / "fmus" / fname)
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path
