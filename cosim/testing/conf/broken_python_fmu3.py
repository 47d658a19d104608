"""The FMI 3.0 (pythonfmu3) twin of ``broken_python_fmu.py``: its class imports a module that
exists only while the FMU is built, so ``fmi3InstantiateCoSimulation`` fails where it runs."""

from pythonfmu3 import Float64, Fmi3Causality, Fmi3Slave


class BrokenPython3(Fmi3Slave):
    author = "cosim test-suite"
    description = "imports a module that is missing where it runs"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        import cosim_conf_vanishing_helper as helper  # noqa: F401  (present only at build time)

        self.time = 0.0
        self.y = helper.GAIN
        self.register_variable(Float64("time", causality=Fmi3Causality.independent))
        self.register_variable(Float64("y", causality=Fmi3Causality.output))

    def do_step(self, current_time, step_size):
        return True
