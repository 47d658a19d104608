"""The scenario: what to run, as the user wrote it.

``schema`` (pydantic models, variants), ``yamlsource`` (strict YAML with file:line), ``loader``
(the one place that decides what kind of file it was given: YAML, SSP, OSP), ``ssp`` and ``osp``
(the system-file readers) over shared ``xml`` helpers.

Layer: imports the base layer, ``cosim.fmi`` (model descriptions of an SSP's FMUs) and
``cosim.units``; never components, the system or anything above.
"""

from cosim.scenario.loader import load_scenario
from cosim.scenario.schema import (
    ComponentSpec,
    ConnectionSpec,
    EventSpec,
    LoadedScenario,
    Scenario,
    deep_merge,
    parse_assignment,
    scenario_fingerprint,
)

__all__ = [
    "ComponentSpec",
    "ConnectionSpec",
    "EventSpec",
    "LoadedScenario",
    "Scenario",
    "deep_merge",
    "load_scenario",
    "parse_assignment",
    "scenario_fingerprint",
]
