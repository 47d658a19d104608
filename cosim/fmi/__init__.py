"""The FMU model shared by every FMU adapter, and the FMI calls they make.

* ``description``: reading (one cached reader per file version) and checking a model
  description, its variables as ports, ``cosim inspect``'s summaries;
* ``cache``: each FMU file extracted once per process (and simultaneous instance);
* ``model``: ``FmuModel`` (one file: description, calls, metadata, extraction) and
  ``FmuPorts`` (one component's ports, settable variables, name and parameter checks);
* ``status``: what each FMI status means (log level, error), an instance's log, the
  process-wide FMI 2 logger;
* ``calls``: the FMI 2 / FMI 3 differences, one small object per version;
* ``transfer``: the batched get / set calls on fixed buffers (the hot path).

Layer: imports only the base layer (errors, ports, checks, builders); the adapters in
``cosim.components`` and the SSP/OSP readers in ``cosim.scenario`` build on it.
"""
