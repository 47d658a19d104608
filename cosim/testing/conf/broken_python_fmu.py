"""A pythonfmu FMU whose code needs a module the hosting Python does not have.

Built by ``cosim.testing.conf.build_broken_python_fmu`` with the helper module on the path;
where it runs, the import in ``__init__`` fails, so ``fmi2Instantiate`` fails inside the FMU.
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class BrokenPython(Fmi2Slave):
    author = "cosim test-suite"
    description = "imports a module that is missing where it runs"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        import cosim_conf_vanishing_helper as helper  # noqa: F401  (present only at build time)

        self.y = helper.GAIN
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        return True
