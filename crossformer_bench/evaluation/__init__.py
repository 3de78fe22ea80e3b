"""Evaluation: protocols (trial counts, seeds, intervals), the episode runner and the results."""

from crossformer_bench.evaluation.protocol import PROTOCOLS, Protocol, get_protocol
from crossformer_bench.evaluation.results import (
    TaskResult,
    plot_results,
    render_markdown,
    summarize,
)
from crossformer_bench.evaluation.runner import RunConfig, evaluate

__all__ = [
    "PROTOCOLS",
    "Protocol",
    "RunConfig",
    "TaskResult",
    "evaluate",
    "get_protocol",
    "plot_results",
    "render_markdown",
    "summarize",
]
