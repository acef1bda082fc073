"""``regard evaluate``: evaluations such as 002's engagement-detection F1."""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    """Add this module's commands to ``app``."""
