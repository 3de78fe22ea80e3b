"""The CrossFormer model: attention rules, invariances, shapes, learning, checkpoints."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import torch

from crossformer_bench import spec
from crossformer_bench.policies.checkpoint import (
    CheckpointError,
    load_checkpoint,
    save_checkpoint,
)
from crossformer_bench.policies.crossformer.attention import (
    ATTENTION_RULES,
    TokenGroup,
    assemble,
)
from crossformer_bench.policies.crossformer.configuration import (
    CrossFormerConfig,
    EncoderConfig,
    get_config,
    readout_group,
)
from crossformer_bench.policies.crossformer.modeling import (
    CrossFormerModel,
    example_batch,
    parameter_count,
)
from crossformer_bench.policies.crossformer.tokenizers import ImageTokenizer, ProprioTokenizer
from crossformer_bench.policies.language import LanguageEncoder

EMBODIMENTS = ("WidowX", "LoCoBot", "ALOHA", "Go1")


@pytest.fixture(scope="module")
def model():
    torch.manual_seed(0)
    return CrossFormerModel(get_config("tiny")).eval()


def _groups(b=2, w=3, d=4):
    g = torch.Generator().manual_seed(0)

    def tok(n, steps=w):
        return torch.randn(b, steps, n, d, generator=g)

    tasks = [
        TokenGroup("task_language", torch.randn(b, 1, d, generator=g), torch.ones(b, dtype=bool))
    ]
    steps = [
        TokenGroup("obs_primary", tok(2), torch.ones(b, w, dtype=bool)),
        TokenGroup("obs_proprio", tok(3), torch.tensor([[True, True, True], [False, True, True]])),
        TokenGroup("readout_a", tok(2), torch.ones(b, w, dtype=bool)),
        TokenGroup("readout_b", tok(1, steps=1), torch.ones(b, 1, dtype=bool)),
    ]
    return tasks, steps


def test_mask_obeys_every_rule():
    tasks, steps = _groups()
    x, layout = assemble(tasks, steps)
    w = 3
    where = {}  # token index -> (group, timestep)
    for name, slices in layout.slices.items():
        first = w - len(slices) if name != "task_language" else 0
        for i, s in enumerate(slices):
            for j in range(s.start, s.stop):
                where[j] = (name, -1 if name.startswith("task") else first + i)
    assert len(where) == x.shape[1]
    for b in range(2):
        for q, (qg, qt) in where.items():
            for k, (kg, kt) in where.items():
                qk, kk = qg.split("_")[0], kg.split("_")[0]
                rule = ATTENTION_RULES.get((qk, kk))
                allowed = (
                    rule == "all"
                    or (rule == "causal" and kt <= qt)
                    or (rule == "own_causal" and kt <= qt and qg == kg)
                )
                padded = kg == "obs_proprio" and b == 1 and kt == 0
                expected = (allowed and not padded) or q == k
                assert bool(layout.mask[b, q, k]) == expected, (b, qg, qt, kg, kt)
    # The rules in words: nothing but a readout group itself sees readouts; obs never see them.
    assert ("obs", "readout") not in ATTENTION_RULES and ("task", "readout") not in ATTENTION_RULES


def test_readouts_do_not_see_other_heads_or_the_future(model):
    """Perturbing another head's readouts, or an observation after timestep t, leaves a head's
    readout output at t unchanged; perturbing an earlier observation changes it."""
    batch = example_batch(model.config, "WidowX", 2)
    keys = ["image_primary"]
    heads = ["single_arm", "nav"]
    with torch.no_grad():
        tasks, steps = model.tokenize(batch, keys, heads)
        base = model.transformer(tasks, steps)[readout_group("single_arm")]

        def run_with(change):
            t2 = [TokenGroup(g.name, g.tokens.clone(), g.mask) for g in tasks]
            s2 = [TokenGroup(g.name, g.tokens.clone(), g.mask) for g in steps]
            change({g.name: g for g in t2 + s2})
            return model.transformer(t2, s2)[readout_group("single_arm")]

        def other_head(groups):
            groups[readout_group("nav")].tokens += torch.randn_like(
                groups[readout_group("nav")].tokens
            )

        def future_obs(groups):
            groups["obs_primary"].tokens[:, -1] += torch.randn_like(
                groups["obs_primary"].tokens[:, -1]
            )

        def past_obs(groups):
            groups["obs_primary"].tokens[:, 0] += torch.randn_like(
                groups["obs_primary"].tokens[:, 0]
            )

        assert torch.allclose(run_with(other_head), base, atol=1e-5)
        changed = run_with(future_obs)
        assert torch.allclose(changed[:, :-1], base[:, :-1], atol=1e-5)
        assert not torch.allclose(changed[:, -1], base[:, -1], atol=1e-3)
        assert not torch.allclose(run_with(past_obs), base, atol=1e-3)


def test_padded_layout_equals_per_head_layout(model):
    """Padding the context to every group changes nothing: padded tokens are never attended to."""
    for emb in EMBODIMENTS:
        batch = example_batch(model.config, emb, 2)
        head = spec.EMBODIMENTS[emb].head
        with torch.no_grad():
            dense = model.predict(batch)[head]
            full = _pad_to_all(model, batch)
            padded = model.predict(full, heads=[head], all_groups=True)[head]
        assert torch.allclose(dense, padded, atol=1e-5), emb


def _pad_to_all(model, batch):
    b, w = batch["observation"]["timestep_pad_mask"].shape
    s = model.config.image_size
    obs = dict(batch["observation"])
    masks = dict(obs["pad_mask_dict"])
    task = dict(batch["task"])
    task_masks = dict(task["pad_mask_dict"])
    for key in spec.IMAGE_KEYS:
        if key not in obs:
            obs[key] = torch.full((b, w, s, s, 3), 77, dtype=torch.uint8)
            masks[key] = torch.zeros(b, w, dtype=torch.bool)
            task[key] = torch.full((b, s, s, 3), 9, dtype=torch.uint8)
            task_masks[key] = torch.zeros(b, dtype=torch.bool)
    for key, dim in spec.PROPRIO_DIMS.items():
        if key not in obs:
            obs[key] = torch.full((b, w, dim), 3.0)
            masks[key] = torch.zeros(b, w, dtype=torch.bool)
    obs["pad_mask_dict"], task["pad_mask_dict"] = masks, task_masks
    return {**batch, "observation": obs, "task": task}


def test_output_shapes_for_every_head(model):
    for emb in EMBODIMENTS:
        head = spec.HEADS[spec.EMBODIMENTS[emb].head]
        batch = example_batch(model.config, emb, 3)
        out = model.predict(batch)
        assert set(out) == {head.name}
        k = model.config.readouts_of(head.name)
        assert out[head.name].shape == (3, k, head.chunk, head.action_dim)
        loss, metrics = model(batch)
        assert torch.isfinite(loss) and f"l1/{head.name}" in metrics


@pytest.mark.parametrize("hidden", [0, 8])
def test_each_proprio_scalar_has_its_own_token(hidden):
    """A scalar's token depends on that scalar alone, each scalar maps by weights of its own (two
    scalars of one value get different tokens), and with a hidden layer the map is not affine."""
    torch.manual_seed(0)
    tok = ProprioTokenizer(5, 16, hidden)
    x = torch.randn(3, 5)
    out = tok(x)
    assert out.shape == (3, 5, 16)
    y = x.clone()
    y[:, 2] += 1.0
    moved = (tok(y) - out).abs().amax(dim=(0, 2))
    assert moved[2] > 1e-3 and torch.all(moved[[0, 1, 3, 4]] == 0)
    same = tok(torch.ones(1, 5))[0]
    assert (same[0] - same[1]).abs().max() > 1e-3
    line = tok(torch.full((1, 5), 1.0)) + tok(torch.full((1, 5), -1.0)) - 2 * tok(torch.zeros(1, 5))
    assert (line.abs().max() > 1e-3) == bool(hidden)


def test_projected_tokens_shape_and_legacy_configs():
    """Projected tokens: as many as the map's cells, each moved by a change in any one cell of
    the image (``bench/image_tokens.py`` measures what they buy); a checkpoint's config from
    before the field reads as the grid tokens it was built with."""
    torch.manual_seed(0)
    cfg = EncoderConfig(widths=(8, 16), blocks=(1, 1), stem_width=8, groups=4, tokens="projected")
    enc = ImageTokenizer(cfg, 6, 24, None, cfg.cells(32))
    x = torch.rand(5, 6, 32, 32)
    base = enc(x)
    assert base.shape == (5, 16, 24)
    y = x.clone()
    y[:, :, :8, :8] = 0.0  # the image's first cell
    assert ((enc(y) - base).abs().amax(dim=(0, 2)) > 1e-4).all()
    with pytest.raises(ValueError, match="cell count"):
        ImageTokenizer(cfg, 3, 24, None)
    with pytest.raises(ValueError, match="tokens"):
        EncoderConfig(tokens="patches")
    legacy = {k: v for k, v in cfg.to_dict().items() if k not in EncoderConfig.ADDED}
    assert EncoderConfig.from_dict(legacy, "CrossFormer").tokens == "grid"
    assert get_config("cpu").encoder.tokens == "projected"


def test_a_head_window_reads_only_the_last_frames_and_old_configs_keep_the_whole():
    torch.manual_seed(0)
    cfg = get_config("tiny", window=4, head_window={"single_arm": 2})
    net = CrossFormerModel(cfg).eval()
    batch = example_batch(cfg, "WidowX", batch_size=2)
    out = net.predict(batch)["single_arm"]
    early = batch["observation"]["image_primary"].clone()
    early[:, :2] = 0  # the two frames the arm's window does not reach
    changed = {**batch, "observation": {**batch["observation"], "image_primary": early}}
    assert torch.equal(net.predict(changed)["single_arm"], out)
    late = batch["observation"]["image_primary"].clone()
    late[:, -1] = 0
    changed = {**batch, "observation": {**batch["observation"], "image_primary": late}}
    assert not torch.equal(net.predict(changed)["single_arm"], out)
    nav = example_batch(cfg, "LoCoBot", batch_size=2)
    assert net.predict(nav)["nav"].shape[1] == 4  # the nav head keeps the whole window
    assert cfg.readouts_of("single_arm") == 2 and cfg.window_of("nav") == 4
    legacy = {k: v for k, v in cfg.to_dict().items() if k != "head_window"}
    assert CrossFormerConfig.from_dict(legacy).head_window == {}
    with pytest.raises(ValueError, match="head_window"):
        get_config("tiny", head_window={"single_arm": 3})  # past the window of 2
    assert get_config("cpu").window_of("single_arm") == 1
    assert get_config("cpu_paper_window").window_of("single_arm") == 5


def test_stacked_frames_give_one_timestep_the_frames_before_it():
    torch.manual_seed(0)
    cfg = get_config("tiny", window=3, head_window={"single_arm": 1}, stack={"workspace": 2})
    net = CrossFormerModel(cfg).eval()
    assert net.image_encoders["workspace"].stem[0].in_channels == 9  # 2 frames and the goal
    batch = example_batch(cfg, "WidowX", batch_size=2)
    out = net.predict(batch)["single_arm"]
    assert out.shape[1] == 1

    def changed(t):
        frames = batch["observation"]["image_primary"].clone()
        frames[:, t] = 0
        obs = {**batch["observation"], "image_primary": frames}
        return not torch.equal(net.predict({**batch, "observation": obs})["single_arm"], out)

    assert changed(-1) and changed(-2) and not changed(-3)
    legacy = {k: v for k, v in cfg.to_dict().items() if k != "stack"}
    assert CrossFormerConfig.from_dict(legacy).stack == {}
    with pytest.raises(ValueError, match="stack"):
        get_config("tiny", stack={"eyes": 2})


def test_the_loader_builds_only_the_frames_the_heads_read():
    """``data_window``: a single-arm ``cpu`` model reads one timestep of 2 stacked frames, so its
    windows hold 2 frames, and the loss on the window's last 2 equals the loss on all 5."""
    assert get_config("cpu", heads=("single_arm",)).data_window == 2
    assert get_config("cpu", heads=("bimanual",)).data_window == 2
    assert get_config("cpu").data_window == 5  # navigation reads the paper's 5
    assert get_config("cpu_paper_window", heads=("single_arm",)).data_window == 5
    cfg = get_config(
        "tiny",
        window=4,
        heads=("single_arm",),
        head_window={"single_arm": 1},
        stack={"workspace": 2},
    )
    assert cfg.data_window == 2
    torch.manual_seed(0)
    net = CrossFormerModel(cfg).eval()
    batch = example_batch(cfg, "WidowX", batch_size=3)
    obs = batch["observation"]
    cut = {k: v[:, -2:] for k, v in obs.items() if k != "pad_mask_dict"}
    cut["pad_mask_dict"] = {k: v[:, -2:] for k, v in obs["pad_mask_dict"].items()}
    short = {
        **batch,
        "observation": cut,
        "action": batch["action"][:, -2:],
        "action_pad_mask": batch["action_pad_mask"][:, -2:],
    }
    with torch.no_grad():
        assert torch.equal(net(batch)[0], net(short)[0])


def test_plain_encoder_and_mlp_head_build_act_and_read_old_configs():
    """The ``plain`` encoder (a stride-2 conv a stage, FiLM after each) halves the map at every
    stage and keeps FiLM's identity start; ``head_mlp`` puts an MLP between readout and action.
    Checkpoint configs from before either field read as the ResNet and the linear head."""
    torch.manual_seed(0)
    enc = EncoderConfig(widths=(8, 16, 16), blocks=(1, 1, 1), groups=4, kind="plain")
    assert enc.stride == 8 and enc.cells(32) == 16
    tok = ImageTokenizer(enc, 6, 24, 384, enc.cells(32))
    assert isinstance(tok.stem, torch.nn.Identity) and len(tok.blocks) == 3
    x, lang = torch.rand(2, 6, 32, 32), torch.randn(2, 384)
    assert tok(x, lang).shape == (2, 4 * 4, 24)
    assert torch.equal(tok(x, lang), tok(x, torch.zeros(2, 384)))  # FiLM starts as identity
    with torch.no_grad():
        tok.blocks[0].film.proj.weight.normal_(0, 0.1)
    assert not torch.equal(tok(x, lang), tok(x, torch.zeros(2, 384)))  # then it reads it
    with pytest.raises(ValueError, match="kind"):
        EncoderConfig(kind="vit")
    cfg = get_config("tiny", head_mlp=16, **{"encoder.kind": "plain"})
    net = CrossFormerModel(cfg)
    assert isinstance(net.action_heads["single_arm"], torch.nn.Sequential)
    batch = example_batch(cfg, "WidowX", batch_size=2)
    loss, _ = net(batch)
    loss.backward()
    assert all(p.grad is not None for p in net.action_heads["single_arm"].parameters())
    legacy = cfg.to_dict()
    del legacy["head_mlp"], legacy["encoder"]["kind"]
    old = CrossFormerConfig.from_dict(legacy)
    assert old.head_mlp == 0 and old.encoder.kind == "resnet"
    with pytest.raises(ValueError, match="head_mlp"):
        get_config("tiny", head_mlp=-1)


def test_tiny_model_overfits_a_tiny_dataset():
    """Two embodiments, four fixed samples: the L1 falls to near zero (under 0.05 of the first
    step's by about step 100; 0.028 at 150)."""
    torch.manual_seed(0)
    m = CrossFormerModel(get_config("tiny"))
    batches = [example_batch(m.config, e, 2, seed=i) for i, e in enumerate(("WidowX", "Go1"))]
    opt = torch.optim.AdamW(m.parameters(), lr=3e-3)
    first = None
    for _ in range(150):
        loss = sum(m(b)[0] for b in batches)
        first = float(loss.detach()) if first is None else first
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert first > 1.0
    assert float(loss.detach()) < 0.05 * first, (first, float(loss.detach()))


def test_paper_config_is_about_130M_parameters():
    with torch.device("meta"):
        n = parameter_count(CrossFormerModel(get_config("paper")))
    assert 0.8 * 130e6 <= n <= 1.2 * 130e6, n


def test_config_round_trip_and_validation():
    cfg = get_config("cpu")
    assert CrossFormerConfig.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg
    with pytest.raises(ValueError, match="token_dim"):
        get_config("tiny", token_dim=33)
    with pytest.raises(ValueError, match="unknown CrossFormer config"):
        get_config("huge")
    with pytest.raises(ValueError, match="unknown CrossFormer config fields"):
        get_config("tiny", layer=3)
    with pytest.raises(ValueError, match="readout_steps"):
        get_config("tiny", readout_steps={"bimanual": 9})
    bad = cfg.to_dict() | {"surprise": 1}
    with pytest.raises(ValueError, match="unknown fields"):
        CrossFormerConfig.from_dict(bad)


def _save(model, path):
    lang = LanguageEncoder({"put the carrot on the plate": np.ones(384, np.float32)})
    stats = {"widowx_sim": {"actions": {"mean": [0.0] * 7, "std": [1.0] * 7}}}
    return save_checkpoint(
        path,
        policy="crossformer",
        model_config=model.config.to_dict(),
        state_dict=model.state_dict(),
        stats=stats,
        language=lang,
    )


def test_checkpoint_round_trip_gives_identical_actions(model, tmp_path):
    import copy

    from crossformer_bench.policies.batch_invariance import make_batch_invariant
    from crossformer_bench.policies.crossformer.policy import load_model

    path = _save(model, tmp_path / "ckpt")
    ckpt, loaded = load_model(path)
    # A loaded model's layers are batch-invariant, which sums a few layers in another order
    # than the plain ones: compare with the trained model made so too.
    trained = make_batch_invariant(copy.deepcopy(model).eval())
    batch = example_batch(model.config, "ALOHA", 2)
    with torch.no_grad():
        a, b = trained.predict(batch)["bimanual"], loaded.predict(batch)["bimanual"]
    assert torch.equal(a, b)
    assert "put the carrot on the plate" in ckpt.language.cache
    assert json.loads((path / "config.json").read_text())["image_size"] == 16


def test_an_exported_half_precision_checkpoint_acts_as_the_original(model, tmp_path):
    from crossformer_bench.policies.checkpoint import export_checkpoint, load_weights

    src = _save(model, tmp_path / "ckpt")
    dst = export_checkpoint(src, tmp_path / "half", "float16")
    half = load_checkpoint(dst)
    assert all(v.dtype == torch.float16 for v in half.state_dict.values() if v.is_floating_point())
    assert half.meta["weights_dtype"] == "float16"
    assert half.meta["exported_from"]["sha256"] == load_checkpoint(src).meta["model_sha256"]
    src_size = (src / "model.safetensors").stat().st_size
    assert (dst / "model.safetensors").stat().st_size < 0.55 * src_size
    copy = CrossFormerModel(CrossFormerConfig.from_dict(half.model_config)).eval()
    load_weights(copy, half)
    assert all(p.dtype == torch.float32 for p in copy.parameters())
    batch = example_batch(model.config, "WidowX", 2)
    with torch.no_grad():
        a, b = model.eval().predict(batch)["single_arm"], copy.predict(batch)["single_arm"]
    assert torch.allclose(a, b, atol=1e-2) and not torch.equal(a, b)
    with pytest.raises(ValueError, match="unknown weight dtype"):
        export_checkpoint(src, tmp_path / "bad", "int8")


def test_export_drops_the_heads_and_tokenizers_its_data_never_trained(model, tmp_path):
    """Trained on WidowX data alone (``_save``'s stats), the export keeps the single-arm head
    and the workspace encoder only, and acts exactly as the whole model does."""
    from crossformer_bench.policies.checkpoint import export_checkpoint, load_weights

    dst = export_checkpoint(_save(model, tmp_path / "ckpt"), tmp_path / "arm", "float32")
    arm = load_checkpoint(dst)
    assert arm.meta["heads"] == ["single_arm"] and set(arm.model_config["execution"]) == {
        "single_arm"
    }
    dropped = arm.meta["dropped_untrained"]
    assert {"image_encoders.nav", "action_heads.bimanual"} <= set(dropped["modules"])
    small = CrossFormerModel(CrossFormerConfig.from_dict(arm.model_config)).eval()
    load_weights(small, arm)
    assert set(small.image_encoders) == {"workspace"} and not small.proprio_tokenizers
    assert parameter_count(small) + dropped["parameters"] == parameter_count(model)
    batch = example_batch(model.config, "WidowX", 2)
    with torch.no_grad():
        assert torch.equal(model.predict(batch)["single_arm"], small.predict(batch)["single_arm"])
    aloha = example_batch(model.config, "ALOHA", 2)
    with pytest.raises(ValueError, match="no tokenizer for them"):
        small.predict(aloha, heads=["single_arm"])


@pytest.mark.parametrize(
    "damage, match",
    [
        (
            lambda p: (p / "model.safetensors").write_bytes(
                (p / "model.safetensors").read_bytes()[:-100]
            ),
            "corrupt or truncated",
        ),
        (lambda p: (p / "config.json").write_text("{not json"), "corrupt or not JSON"),
        (lambda p: (p / "config.json").write_text('{"format": "octo"}'), "foreign"),
        (lambda p: (p / "stats.json").unlink(), "stats.json: missing"),
        (lambda p: (p / "language.safetensors").write_bytes(b"\x80\x04pickle"), "language"),
        (lambda p: shutil.rmtree(p), "not a checkpoint folder"),
    ],
)
def test_bad_checkpoints_are_refused_by_name(model, tmp_path, damage, match):
    path = _save(model, tmp_path / "ckpt")
    damage(path)
    with pytest.raises(CheckpointError, match=match):
        load_checkpoint(path, "crossformer")


def test_checkpoint_of_another_shape_is_refused(model, tmp_path):
    from crossformer_bench.policies.checkpoint import load_weights

    path = _save(model, tmp_path / "ckpt")
    other = CrossFormerModel(get_config("tiny", token_dim=16))
    with pytest.raises(CheckpointError, match="do not fit"):
        load_weights(other, load_checkpoint(path, "crossformer"))
    with pytest.raises(CheckpointError, match="not 'act'"):
        load_checkpoint(path, "act")


def test_saving_over_a_checkpoint_keeps_it_whole_on_failure(model, tmp_path, monkeypatch):
    path = _save(model, tmp_path / "ckpt")
    before = (path / "model.safetensors").read_bytes()

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(LanguageEncoder, "save", boom)
    with pytest.raises(OSError):
        _save(model, path)
    assert (path / "model.safetensors").read_bytes() == before
    assert load_checkpoint(path, "crossformer")
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
