"""Component adapters: one interface for FMUs and Python blocks, as the master sees them."""

from .base import Component
from .factory import build_component

__all__ = ["Component", "build_component"]
