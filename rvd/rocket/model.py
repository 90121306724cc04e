"""Registry hook of the rigid variable-mass rocket model (Cornelisse ch. 4)."""

from __future__ import annotations


def registry_models() -> dict:
    """Model name -> zero-argument builder."""
    return {}


def registry_entries() -> list[tuple]:
    """``(name, build, description, source, model_name, units)`` for every Function."""
    return []
