"""Process-level runtime services: the crash breadcrumb, the FMI-call watchdog, signal handling.

Layer: imports only the base layer (errors); everything else may import it.
"""
