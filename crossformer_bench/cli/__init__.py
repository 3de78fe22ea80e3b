"""The ``crossformer-bench`` command: list the envs, evaluate a policy, check leaderboard files.

A thin layer: each module of this package parses one group's options and prints what the
library returns (``crossformer_bench.evaluation.run_evaluation`` for ``evaluate``). The commands
are registered here, in the order ``--help`` lists them.
"""

from __future__ import annotations

import typer

from crossformer_bench.cli import data, evaluate, generate, info, leaderboard, report, serve, train
from crossformer_bench.policies import POLICIES
from crossformer_bench.spec import ENVS

__all__ = ["ENVS", "POLICIES", "app", "data_app", "leaderboard_app"]

app = typer.Typer(
    help="CrossFormer's evaluation, rebuilt in MuJoCo: list the envs, evaluate a policy.",
    no_args_is_help=True,
    add_completion=False,
)
leaderboard_app = typer.Typer(
    help="Check leaderboard submissions, add them to the board, show it.", no_args_is_help=True
)
data_app = typer.Typer(help="Inspect generated datasets.", no_args_is_help=True)
app.add_typer(leaderboard_app, name="leaderboard")
app.add_typer(data_app, name="data")

for _name, _command in (
    ("list", info.list_envs),
    ("checkpoints", info.checkpoints_cmd),
    ("evaluate", evaluate.evaluate_cmd),
    ("train-expert", train.train_expert_cmd),
    ("train", train.train_cmd),
    ("select", train.select_cmd),
    ("audit", report.audit_cmd),
    ("compare", report.compare_cmd),
    ("export", train.export_cmd),
    ("plan", report.plan_cmd),
    ("configs", info.configs_cmd),
    ("generate", generate.generate_cmd),
    ("export-data", generate.export_data_cmd),
    ("view", data.view_cmd),
    ("serve", serve.serve_cmd),
    ("references", leaderboard.references_cmd),
    ("report", report.report_cmd),
):
    app.command(_name)(_command)
for _name, _command in (
    ("validate", leaderboard.validate_cmd),
    ("add", leaderboard.leaderboard_add_cmd),
    ("show", leaderboard.leaderboard_show_cmd),
):
    leaderboard_app.command(_name)(_command)
data_app.command("list")(data.data_list_cmd)
data_app.command("info")(data.data_info_cmd)
