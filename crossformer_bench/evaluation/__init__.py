"""Evaluation: protocols (trial counts, seeds, intervals), the episode runner and the results."""

from crossformer_bench.evaluation.pipeline import (
    EvaluationError,
    EvaluationResult,
    run_evaluation,
)
from crossformer_bench.evaluation.protocol import PROTOCOLS, Protocol, get_protocol
from crossformer_bench.evaluation.results import (
    REFERENCE_POLICIES,
    Reference,
    TaskResult,
    plot_results,
    reference_scores,
    render_markdown,
    summarize,
)
from crossformer_bench.evaluation.runner import RunConfig, evaluate

__all__ = [
    "EvaluationError",
    "EvaluationResult",
    "PROTOCOLS",
    "REFERENCE_POLICIES",
    "Reference",
    "Protocol",
    "RunConfig",
    "TaskResult",
    "evaluate",
    "get_protocol",
    "plot_results",
    "reference_scores",
    "run_evaluation",
    "render_markdown",
    "summarize",
]
