"""``regard experiment``: 000's Experiments 01 and 02 in simulation.

``regard experiment 02 --policy default --participants 30 --out runs/exp02`` runs Experiment 02
(10 simulated participants per condition) with the shipped policy and writes the results table
(``results.csv``, ``results.json``), the score time series (``timeseries.csv``) and the paper's
figures (Fig. 3 for Experiment 01, Figs. 4, 6 and 8 per mode). The participants come from
simulated population ``--population`` (default 1: the shipped policy was trained on
population 0, so these people are new to it).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from regard.cli.console import check_output_dir, escape, fail, out_console
from regard.errors import RegardError

__all__ = ["register"]


def register(app: typer.Typer) -> None:
    """Add the ``experiment`` command to ``app``."""

    @app.command("experiment")
    def experiment(
        name: Annotated[str, typer.Argument(help="Which experiment: 01 or 02 (000 §IV).")],
        policy: Annotated[
            str,
            typer.Option("--policy", help="default, random, heuristic, or a policy file (.npz)."),
        ] = "default",
        participants: Annotated[
            int, typer.Option("--participants", min=1, help="Sessions (simulated people).")
        ] = 30,
        out: Annotated[
            Path, typer.Option("--out", help="Directory for the table and the figures.")
        ] = Path("runs/experiment"),
        population: Annotated[
            int, typer.Option("--population", min=0, help="Seed of the simulated population.")
        ] = 1,
        seed: Annotated[int, typer.Option("--seed", min=0, help="Seed of the sessions.")] = 0,
        settle: Annotated[
            float, typer.Option("--settle", min=0.0, help="Settling seconds per phase.")
        ] = 20.0,
        source: Annotated[
            str | None, typer.Option(help="Live: camera:0, video:PATH or pepper-camera:IP.")
        ] = None,
        participant: Annotated[
            str | None, typer.Option(help="Live: the participant's code (P07).")
        ] = None,
        robot: Annotated[str, typer.Option(help="Live: sim or pepper:IP.")] = "sim",
        aois: Annotated[
            Path | None, typer.Option(help="Live: the participant's calibration.")
        ] = None,
        countdown: Annotated[int, typer.Option(help="Live: countdown, seconds.")] = 3,
        max_volume: Annotated[int, typer.Option(help="Live: highest volume level.")] = 6,
        phase_s: Annotated[
            float | None, typer.Option(help="Live 01: seconds per goal phase (60).")
        ] = None,
        inactive_s: Annotated[
            float | None, typer.Option(help="Live 02: inactive seconds (60).")
        ] = None,
        active_s: Annotated[float | None, typer.Option(help="Live 02: active seconds (180).")] = (
            None
        ),
        combine: Annotated[
            bool, typer.Option("--combine", help="Results of all live sessions in --out.")
        ] = False,
        reconnect_window: Annotated[
            float, typer.Option(help="Live: seconds a lost robot connection is retried.")
        ] = 30.0,
        ui: Annotated[
            bool, typer.Option("--ui", help="Live: follow and steer it in the web console.")
        ] = False,
        ui_host: Annotated[
            str, typer.Option(help="Live: console address (beyond 127.0.0.1: a token).")
        ] = "127.0.0.1",
        ui_port: Annotated[int, typer.Option(help="Live: console port (0: any).")] = 8765,
        ui_token: Annotated[str | None, typer.Option(help="Live: console token.")] = None,
        ui_hold: Annotated[
            float, typer.Option(help="Live: seconds the console stays open at the end.")
        ] = 0.0,
    ) -> None:
        """Run Experiment 01 or 02 of 000 §IV on simulated participants, or live.

        Live: ``regard experiment 02 --source camera:0 --aois aois.toml --participant P07
        --out runs/exp02``; then ``regard experiment 02 --combine --out runs/exp02``.
        """
        if source is not None or combine:
            from regard.cli import experiment_live
            from regard.cli.progress_view import UiOptions

            live_console = out_console()
            try:
                if combine:
                    combined, written = experiment_live.combine(live_console, name=name, out=out)
                    live_console.print(f"{combined.n} session(s) combined")
                else:
                    if participant is None:
                        raise RegardError("--source needs --participant (P07)")
                    written = experiment_live.live_session(
                        live_console, name=name, source=source or "", robot=robot, aois=aois,
                        participant=participant, policy=policy, out=out, settle=settle,
                        countdown=countdown, max_volume=max_volume, phase_s=phase_s,
                        inactive_s=inactive_s, active_s=active_s,
                        reconnect_window=reconnect_window,
                        ui=UiOptions(ui_host, ui_port, ui_token, ui_hold) if ui else None,
                    )  # fmt: skip
            except RegardError as exc:
                fail(exc)
            for path in written:
                live_console.print(f"wrote {path}")
            return
        from regard.behavior.modulation.loading import load_policy
        from regard.sim import ParticipantPopulation
        from regard.study.evaluation import evaluate_policy
        from regard.study.figures import write_figures
        from regard.study.protocol_file import resolve_protocol

        console = out_console()
        try:
            check_output_dir(out, "--out folder")
            protocol = resolve_protocol(name)
            chosen = load_policy(policy, seed=seed)
            people = ParticipantPopulation(population)
            with console.status(f"Experiment {protocol.name}: {participants} session(s)"):
                results = evaluate_policy(
                    chosen,
                    people,
                    protocol,
                    participants,
                    seed,
                    settle_s=settle,
                    policy_name=policy,
                )
                files = results.write(out)
                files += write_figures(results, out)
        except RegardError as exc:
            fail(exc)
        table = Table(
            title=f"Experiment {protocol.name}, policy {escape(policy)}, n = {participants}"
        )
        for column in ("phase", "n", "mean", "std", "in band", "MAE ref", "MAE G*", "top actions"):
            table.add_column(
                column, justify="left" if column in ("phase", "top actions") else "right"
            )
        for row in results.summaries():
            table.add_row(
                row.phase,
                str(row.sessions),
                f"{row.mean:.1f}",
                f"{row.std:.1f}",
                f"{row.time_in_band:.2f}",
                f"{row.mae_reference:.1f}",
                f"{row.mae_midpoint:.1f}",
                row.top_actions,
            )
        console.print(table)
        for path in files:
            console.print(f"wrote {escape(path)}", highlight=False)
