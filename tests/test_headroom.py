"""Headroom (slow): on the extended protocol, no evaluated row can be passed without looking.

The experts reach the spec's floor; the blind policies (``replay``, ``mean-action``) and
``random`` stay under the spec's ceilings on every success and navigation row; on Go1's
normalised reward they are only run (docs/results/index.md reports them). Each check runs the
first TRIALS seeds of the extended protocol."""

import pytest

from crossformer_bench.evaluation import RunConfig, evaluate, summarize
from crossformer_bench.spec import BLIND_CEILING, EXPERT_FLOOR, RANDOM_CEILING, suite_env_specs

TRIALS = 24
ROWS = [s for s in suite_env_specs("all") if s.registered]


def _score(spec, policy, tmp_path):
    config = RunConfig(policy, "extended", trials=TRIALS, image_size=64)
    episodes = evaluate([spec], config, tmp_path / policy, workers=2)
    (result,) = summarize(episodes, [spec], "extended")
    assert result.trials == TRIALS and result.diverged == 0
    return result.score


# Each policy's bound on a row's score: (ceiling, floor) by metric.
BOUNDS = {
    "replay": lambda metric: (BLIND_CEILING[metric], 0.0),
    "mean-action": lambda metric: (BLIND_CEILING[metric], 0.0),
    "random": lambda metric: (RANDOM_CEILING, 0.0),
    "expert": lambda metric: (1.0, EXPERT_FLOOR),
}


@pytest.mark.slow
@pytest.mark.parametrize("policy", list(BOUNDS))
@pytest.mark.parametrize("spec", ROWS, ids=lambda s: s.id.split("/")[-1])
def test_scores_stay_within_the_targets(spec, policy, tmp_path):
    if spec.metric not in BLIND_CEILING:
        pytest.skip(f"{spec.metric}: reported, no target")
    ceiling, floor = BOUNDS[policy](spec.metric)
    score = _score(spec, policy, tmp_path)
    assert floor <= score <= ceiling, f"{policy} scores {score:.2f} on {spec.id}"
