"""``regard attention``: the attention engine and selection machine on a scenario."""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    """Add this module's commands to ``app``."""
