"""Van der Pol oscillator as a pythonfmu (FMI 2.0 Co-Simulation) slave.

    x0' = x1
    x1' = mu (1 - x0^2) x1 - x0 + u

Integrated in ``do_step`` with ``substeps`` classic RK4 steps, ``u`` held
constant over the communication step.  ``xs[1]``, ``xs[2]`` mirror ``x0``,
``x1`` so that array-style ports can be tested.

This file is copied into the FMU by pythonfmu and imported there as a
top-level module, so it must not use relative imports or cosim itself.
"""

from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real


class VanDerPol(Fmi2Slave):
    author = "cosim"
    description = "Van der Pol oscillator (cosim test FMU, RK4 sub-steps)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u = 0.0
        self.mu = 1.0
        self.substeps = 10
        self.x0_start = 2.0
        self.x1_start = 0.0
        self.x0 = self.x0_start
        self.x1 = self.x1_start

        par, out = Fmi2Causality.parameter, Fmi2Causality.output
        fixed, tunable = Fmi2Variability.fixed, Fmi2Variability.tunable
        self.register_variable(Real("u", causality=Fmi2Causality.input, description="forcing"))
        self.register_variable(Real("mu", causality=par, variability=tunable, description="damping"))
        self.register_variable(
            Integer(
                "substeps", causality=par, variability=fixed, description="RK4 steps per communication step"
            )
        )
        # The start parameters are registered before the states so that restoring
        # an FMU state (which replays setters in registration order) ends with the
        # saved state values, not the start values.
        self.register_variable(
            Real(
                "x0_start",
                causality=par,
                variability=fixed,
                setter=self._set_x0_start,
                description="initial x0",
            )
        )
        self.register_variable(
            Real(
                "x1_start",
                causality=par,
                variability=fixed,
                setter=self._set_x1_start,
                description="initial x1",
            )
        )
        self.register_variable(Real("x0", causality=out, description="position"))
        self.register_variable(Real("x1", causality=out, description="velocity"))
        self.register_variable(Real("xs[1]", causality=out, getter=lambda: self.x0, description="= x0"))
        self.register_variable(Real("xs[2]", causality=out, getter=lambda: self.x1, description="= x1"))

    def _set_x0_start(self, value):
        self.x0_start = self.x0 = float(value)

    def _set_x1_start(self, value):
        self.x1_start = self.x1 = float(value)

    def _rhs(self, x0, x1):
        return x1, self.mu * (1.0 - x0 * x0) * x1 - x0 + self.u

    def do_step(self, current_time, step_size):
        n = max(int(self.substeps), 1)
        h = step_size / n
        x0, x1 = self.x0, self.x1
        for _ in range(n):
            k1 = self._rhs(x0, x1)
            k2 = self._rhs(x0 + 0.5 * h * k1[0], x1 + 0.5 * h * k1[1])
            k3 = self._rhs(x0 + 0.5 * h * k2[0], x1 + 0.5 * h * k2[1])
            k4 = self._rhs(x0 + h * k3[0], x1 + h * k3[1])
            x0 += h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
            x1 += h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
        self.x0, self.x1 = x0, x1
        return True

    def to_xml(self, model_options=dict()):
        """pythonfmu omits InitialUnknowns and output dependencies; add them.

        Without ``dependencies=""`` an importer must assume every output
        depends directly on ``u`` and would report false algebraic loops;
        without InitialUnknowns fmpy's validation rejects the FMU.
        """
        from xml.etree.ElementTree import SubElement

        root = super().to_xml(model_options)
        structure = root.find("ModelStructure")
        outputs = structure.find("Outputs")
        index = {v.name: i for i, v in enumerate(self.vars.values(), start=1)}
        initial = {"x0": "x0_start", "x1": "x1_start", "xs[1]": "x0_start", "xs[2]": "x1_start"}
        inits = SubElement(structure, "InitialUnknowns")
        for unknown in outputs.findall("Unknown"):
            unknown.set("dependencies", "")
            name = next(n for n, i in index.items() if str(i) == unknown.get("index"))
            SubElement(
                inits, "Unknown", {"index": unknown.get("index"), "dependencies": str(index[initial[name]])}
            )
        return root
