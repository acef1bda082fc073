"""``regard train``: train the attention-regulation policy of 000 §III-B on simulated people.

``regard train --population 0 --out runs/default`` trains the goal-conditioned DQN of the
shipped configuration (``regard/data/gcrl/default.toml``) on participants 0..199 of simulated
population 0, evaluates the greedy policy on held-out participants every ``eval_every`` steps,
writes checkpoints (model and replay buffer) that a second call with the same ``--out``
resumes, a metrics CSV, snapshots of the greedy policy, the final policy ``policy.npz``, the
best evaluated one ``best_policy.npz`` and the snapshot ensemble of the run's second half
``ensemble_policy.npz`` (load any with ``--policy runs/default/ensemble_policy.npz`` or
``load_policy``). A config of several ``runs`` trains each in ``--out``/run_K (seeds on from
the config's; ``--jobs N`` trains N at once) and pools them into one ensemble
(:mod:`regard.cli.train_sim`). With a ``[calm_rule]`` table in the config (the shipped one has
it) it then chooses the calm decision rule per goal for the ensemble on selection people of the
same population and writes ``calm_policy.npz``. Training is deterministic for a config, seed
and population: the shipped ``regard/data/policies/default.npz`` is that command's
``calm_policy.npz``. Ctrl-C pauses every run at its current step with a checkpoint (exit
status 130); the same command resumes.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Annotated

import typer

from regard.cli.console import INTERRUPTED_EXIT, check_output_dir, fail, out_console
from regard.errors import RegardError

__all__ = ["register"]


def register(app: typer.Typer) -> None:
    """Add the ``train`` command to ``app``."""

    @app.command("train")
    def train(
        config_path: Annotated[
            Path | None,
            typer.Option("--config", help="Training TOML (default: the shipped default.toml)."),
        ] = None,
        steps: Annotated[
            int | None, typer.Option("--steps", min=1, help="Environment steps (3 s each).")
        ] = None,
        population: Annotated[
            int, typer.Option("--population", min=0, help="Seed of the simulated population.")
        ] = 0,
        out: Annotated[
            Path, typer.Option("--out", help="Output directory (checkpoints, metrics, policy).")
        ] = Path("runs/gcrl"),
        seed: Annotated[
            int | None, typer.Option("--seed", min=0, help="Override the config's seed.")
        ] = None,
        observation: Annotated[
            str | None, typer.Option("--observation", help="Override: paper, rich or history.")
        ] = None,
        her: Annotated[
            bool | None, typer.Option("--her/--no-her", help="Override hindsight replay.")
        ] = None,
        resume: Annotated[
            bool, typer.Option("--resume/--no-resume", help="Resume a checkpoint in --out.")
        ] = True,
        runs: Annotated[
            int | None,
            typer.Option("--runs", min=1, help="Override: independent runs pooled (seeds on)."),
        ] = None,
        jobs: Annotated[
            int, typer.Option("--jobs", min=1, help="Runs trained at once (processes).")
        ] = 1,
        online: Annotated[
            bool, typer.Option("--online", help="Personalise with a real person (--source).")
        ] = False,
        source: Annotated[
            str, typer.Option(help="Online: camera:0, video:PATH or pepper-camera:IP.")
        ] = "camera:0",
        robot: Annotated[str, typer.Option(help="Online: sim or pepper:IP.")] = "sim",
        aois: Annotated[
            Path | None, typer.Option(help="Online: the person's calibration (regard calibrate).")
        ] = None,
        start_from: Annotated[str, typer.Option(help="Online: the policy to start from.")] = (
            "default"
        ),
        minutes: Annotated[float, typer.Option(help="Online: session length, minutes.")] = 10.0,
        max_volume: Annotated[int, typer.Option(help="Online: highest volume level, 0-10.")] = 6,
        max_minutes: Annotated[
            float, typer.Option(help="Online: hard cap on the session, minutes.")
        ] = 30.0,
        reconnect_window: Annotated[
            float, typer.Option(help="Online: seconds a lost robot connection is retried.")
        ] = 30.0,
        ui: Annotated[
            bool, typer.Option("--ui", help="Online: follow and steer it in the web console.")
        ] = False,
        ui_host: Annotated[
            str, typer.Option(help="Online: console address (beyond 127.0.0.1: a token).")
        ] = "127.0.0.1",
        ui_port: Annotated[int, typer.Option(help="Online: console port (0: any).")] = 8765,
        ui_token: Annotated[str | None, typer.Option(help="Online: console token.")] = None,
        ui_hold: Annotated[
            float, typer.Option(help="Online: seconds the console stays open at the end.")
        ] = 0.0,
    ) -> None:
        """Train the goal-conditioned DQN (000 §III-B) on a simulated population, or --online
        on a real person. On simulated people, Ctrl-C pauses every run at its current step with a
        checkpoint (exit status 130); the same command resumes.

        Example: ``regard train --online --source camera:0 --robot pepper:10.0.0.5 --aois
        aois.toml --start-from default --minutes 10 --out runs/P07``
        """
        if online:
            from regard.cli.progress_view import UiOptions
            from regard.cli.train_online import train_online

            online_console = out_console()
            try:
                outcome = train_online(
                    online_console, source=source, robot=robot, aois=aois,
                    start_from=start_from, minutes=minutes, out=out, resume=resume,
                    max_volume=max_volume, max_minutes=max_minutes, config_path=config_path,
                    reconnect_window=reconnect_window,
                    ui=UiOptions(ui_host, ui_port, ui_token, ui_hold) if ui else None,
                )  # fmt: skip
            except RegardError as exc:
                fail(exc)
            tib = "-" if outcome.time_in_band is None else f"{outcome.time_in_band:.2f}"
            online_console.print(
                f"{outcome.stopped_by}: {outcome.steps} steps ({outcome.skipped} invalid, not "
                f"learned), time in band {tib}; policy {outcome.policy_path}, "
                f"report {outcome.report_path}"
            )
            return
        from regard.behavior.modulation.multi_run import RunFailed
        from regard.behavior.modulation.sb3_dqn import configure_torch
        from regard.behavior.modulation.training import load_train_config
        from regard.cli.train_sim import train_simulated

        console = out_console()
        try:
            check_output_dir(out, "--out folder")
            configure_torch()  # process-wide: one thread, deterministic (reproducible runs)
            config = load_train_config(config_path)
            changes: dict[str, object] = {}
            if seed is not None:
                changes["seed"] = seed
            if observation is not None:
                changes["observation"] = observation
            if steps is not None:
                changes["steps"] = steps
            if runs is not None:
                changes["runs"] = runs
            if her is not None:
                changes["dqn"] = dataclasses.replace(config.dqn, her=her)
            config = dataclasses.replace(config, **changes)  # type: ignore[arg-type]
            finished = train_simulated(console, config, population, out, resume=resume, jobs=jobs)
        except RunFailed as exc:
            fail(exc, 1)
        except RegardError as exc:
            fail(exc)
        if not finished:
            raise typer.Exit(INTERRUPTED_EXIT)
