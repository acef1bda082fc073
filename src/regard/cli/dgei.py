"""``regard dgei``: the DGEI 2.0 score of a recorded gaze file."""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    """Add the ``dgei`` command to ``app``."""
