"""The action loss every learned policy trains with: L1 on each head's chunks, masked.

Predictions are ``{head: (B, k, chunk, action_dim)}`` at the last ``k`` timesteps of the window
(a model may predict fewer steps than the head's chunk: the first ``chunk`` of them are scored);
the loss is masked by ``action_pad_mask`` (past an episode's end, unused action dims) and by the
batch's ``head_mask``, and each head's share is weighted by its fraction of the batch.
"""

from __future__ import annotations

import torch

from crossformer_bench import spec
from crossformer_bench.data.windows import HEAD_NAMES


def batch_heads(batch: dict, model_heads: tuple[str, ...], asked: list[str] | None) -> list[str]:
    """The heads to predict: ``asked``, or the model's heads present in the batch's
    ``head_mask``; a head the model lacks is an error naming its heads."""
    if asked is None:
        present = batch["head_mask"].any(0)
        return [h for h in model_heads if present[HEAD_NAMES.index(h)]]
    unknown = [h for h in asked if h not in model_heads]
    if unknown:
        raise ValueError(f"the model has the heads {tuple(model_heads)} only, asked for {unknown}")
    return list(asked)


def head_errors(preds: dict[str, torch.Tensor], batch: dict):
    """Per head of ``preds`` present in the batch: ``(head, rows, error, mask)``, the error of its
    rows' predictions against the targets (B_head, k, c, action_dim) at the last ``k`` timesteps
    and first ``c`` chunk steps it predicts, and the float mask of the real targets."""
    action, pad = batch["action"].float(), batch["action_pad_mask"].bool()
    head_mask = batch["head_mask"].bool()
    for head, pred in preds.items():
        rows = head_mask[:, HEAD_NAMES.index(head)]
        if not rows.any():
            continue
        h = spec.HEADS[head]
        k, c = pred.shape[1], min(pred.shape[2], h.chunk)
        err = pred[rows] - action[rows, -k:, :c, : h.action_dim]
        yield head, rows, err, pad[rows, -k:, :c, : h.action_dim].float()


def masked_l1(preds: dict[str, torch.Tensor], batch: dict) -> tuple[torch.Tensor, dict]:
    """The loss and its metrics (``l1/<head>``, ``mse/<head>`` normalised, ``loss``)."""
    loss = batch["action"].new_zeros((), dtype=torch.float32)
    metrics: dict[str, float] = {}
    for head, rows, err, mask in head_errors(preds, batch):
        n = mask.sum().clamp(min=1.0)
        l1 = (err.abs() * mask).sum() / n
        loss = loss + l1 * rows.float().mean()
        metrics[f"l1/{head}"] = float(l1.detach())
        metrics[f"mse/{head}"] = float(((err**2) * mask).sum().detach() / n)
    metrics["loss"] = float(loss.detach())
    return loss, metrics


def first_action_mse(preds: dict[str, torch.Tensor], batch: dict) -> dict[str, float]:
    """The normalised MSE of each head's first chunk action, per action dimension
    (``dim/<head>/<name>``, names from ``spec.HEADS``): one MSE over all dimensions hides which
    ones a model gets wrong (on WidowX the rotations, moved by the expert's noise alone, hold
    0.8-1.0 for every model, so a model worse on x, y and the gripper looks only a little worse)."""
    out: dict[str, float] = {}
    for head, _, err, mask in head_errors(preds, batch):
        first, real = err[:, -1, 0], mask[:, -1, 0]
        sums, counts = ((first**2) * real).sum(0), real.sum(0)
        for i, name in enumerate(spec.HEADS[head].action_names):
            if counts[i] > 0:
                out[f"dim/{head}/{name}"] = float(sums[i] / counts[i])
    return out
