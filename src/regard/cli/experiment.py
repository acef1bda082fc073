"""``regard experiment``: 000's Experiments 01 and 02 in simulation."""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    """Add this module's commands to ``app``."""
