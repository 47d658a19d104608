"""User-facing errors: one exception type the CLI prints without a traceback."""


class CosimError(Exception):
    """A problem the user can fix: bad scenario, missing file, wrong port, failing FMU.

    ``where`` names the place (file:line, component.port, component call) and the
    message says what is wrong and what would be valid.
    """

    def __init__(self, message: str, where: str | None = None):
        self.where = where
        super().__init__(f"{where}: {message}" if where else message)


class ScenarioError(CosimError):
    """The scenario file is malformed or refers to something that does not exist."""


class ComponentError(CosimError):
    """A component failed during the run (FMU status Error/Fatal/Discard, NaN output, exception)."""

    def __init__(self, message: str, where: str | None = None, time: float | None = None):
        self.time = time
        super().__init__(message, where)


class FmuRefused(ComponentError):
    """An FMU that cannot run here at all (it fails to instantiate): bad input, exit code 2."""
