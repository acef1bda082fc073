"""``regard train``: train the attention-regulation policy of 000 §III-B on simulated people.

``regard train --population 0 --out runs/default`` trains the goal-conditioned DQN of the
shipped configuration (``regard/data/gcrl/default.toml``) on participants 0..199 of simulated
population 0, evaluates the greedy policy on held-out participants every ``eval_every`` steps,
writes checkpoints (model and replay buffer) that a second call with the same ``--out``
resumes, a metrics CSV, snapshots of the greedy policy, the final policy ``policy.npz``, the
best evaluated one ``best_policy.npz`` and the snapshot ensemble of the run's second half
``ensemble_policy.npz`` (load any with ``--policy runs/default/ensemble_policy.npz`` or
``load_policy``). With a ``[calm_rule]`` table in the config (the shipped one has it) it then
chooses the calm decision rule per goal for the ensemble on selection people of the same
population and writes ``calm_policy.npz``. Training is deterministic for a config, seed and
population: the shipped ``regard/data/policies/default.npz`` is that command's
``calm_policy.npz``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Annotated

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from regard.cli.console import check_output_dir, escape, fail, out_console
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
        on a real person.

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
        from regard.behavior.modulation.participants import SampledParticipant
        from regard.behavior.modulation.sb3_dqn import configure_torch
        from regard.behavior.modulation.training import (
            Trainer,
            TrainProgress,
            load_train_config,
        )
        from regard.sim import ParticipantPopulation, PopulationConfig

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
            if her is not None:
                changes["dqn"] = dataclasses.replace(config.dqn, her=her)
            config = dataclasses.replace(config, **changes)  # type: ignore[arg-type]
            people = ParticipantPopulation(
                population, PopulationConfig(latent_share=config.latent_share)
            )
            trainee = SampledParticipant(people, config.population_size)
            held_out = SampledParticipant(
                people, config.eval_participants * 10, offset=config.eval_offset
            )
            selection = None
            if config.calm_rule is not None:  # the calm rule is chosen on its own mixture
                choosing = ParticipantPopulation(
                    population, PopulationConfig(latent_share=config.calm_rule.latent_share)
                )
                selection = SampledParticipant(
                    choosing, config.calm_rule.people, offset=config.calm_rule.offset
                )
            with Progress(
                TextColumn("[bold]training"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("eps {task.fields[eps]:.2f}  in band {task.fields[tib]}"),
                TimeRemainingColumn(),
                console=console,
            ) as bar:
                task = bar.add_task("train", total=config.steps, eps=1.0, tib="-")

                def on_step(progress: TrainProgress) -> None:
                    if progress.metrics is not None:
                        bar.update(task, tib=f"{progress.metrics['tib_mean']:.2f}")
                    bar.update(task, completed=progress.step, eps=progress.epsilon)

                trainer = Trainer(config, trainee, out, eval_participant=held_out, progress=on_step)
                if resume and trainer.has_checkpoint():
                    console.print(f"resuming the checkpoint in {escape(out)}", highlight=False)
                result = trainer.train(resume=resume)
                calm_path, calm_rules = None, None
                if selection is not None:
                    from regard.behavior.modulation.calm_selection import choose_after_training

                    calm_task = bar.add_task("calm", total=None, eps=0.0, tib="calm rule")

                    def on_rule(done: int, total: int) -> None:
                        bar.update(calm_task, completed=done, total=total)

                    calm_path, calm_rules = choose_after_training(
                        config, result, selection, progress=on_rule
                    )
        except RegardError as exc:
            fail(exc)
        table = Table(
            title=f"time in band on held-out participants ({escape(out / 'metrics.csv')})"
        )
        for column in ("step", "wall_s", "epsilon", "tib_low", "tib_medium", "tib_high"):
            table.add_column(column, justify="right")
        for row in result.metrics:
            table.add_row(
                *(
                    f"{row[c]:g}"
                    for c in ("step", "wall_s", "epsilon", "tib_low", "tib_medium", "tib_high")
                )
            )
        console.print(table)
        state = "paused" if result.paused else "done"
        console.print(
            f"{state}: {result.steps} steps in {result.wall_s:.0f} s; "
            f"policy {escape(result.policy_path)}",
            highlight=False,
        )
        if result.best_policy_path is not None:
            console.print(
                f"best evaluated policy ({result.best_score:.2f} mean time in band): "
                f"{escape(result.best_policy_path)}",
                highlight=False,
            )
        if result.ensemble_policy_path is not None:
            scored = (
                ""
                if result.ensemble_score is None
                else f" ({result.ensemble_score:.2f} mean time in band)"
            )
            console.print(
                f"snapshot ensemble{scored}: {escape(result.ensemble_policy_path)}",
                highlight=False,
            )
        if calm_path is not None and calm_rules is not None:
            from regard.behavior.modulation.calm_selection import rule_label

            kept = calm_rules.items()
            rules = ", ".join(f"{goal.name.lower()} {rule_label(rule)}" for goal, rule in kept)
            console.print(f"calm rule per goal ({rules}): {escape(calm_path)}", highlight=False)
