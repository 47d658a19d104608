"""The FMU model shared by every FMU adapter: reading and checking a model description
(``description``) and extracting each FMU file once per process (``cache``).

Layer: imports only the base layer (errors, ports, builders); the adapters in
``cosim.components`` and the SSP/OSP readers in ``cosim.scenario`` build on it.
"""
