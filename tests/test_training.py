import dataclasses

import numpy as np
import pytest
import torch

from pacer_plus_core.env.pedestrian_env import PedestrianEnv
from pacer_plus_core.env.references import build_pool
from pacer_plus_core.policy.networks import Discriminator, RunningNorm
from pacer_plus_core.terrain import make_terrain
from pacer_plus_core.training import amp
from pacer_plus_core.training.checkpoint import CheckpointError
from pacer_plus_core.training.config import load_config, override, preset
from pacer_plus_core.training.ppo import gae, ppo_losses
from pacer_plus_core.training.runner import Trainer


def test_gae_hand_values():
    r = torch.tensor([[1.0], [1.0], [1.0]])
    v = torch.tensor([[0.5], [0.5], [0.5]])
    adv, ret = gae(r, v, torch.tensor([[0.0], [0.0], [1.0]]), torch.tensor([10.0]), 0.9, 0.8)
    # t2: 1 - 0.5 = 0.5; t1: 0.95 + 0.72 * 0.5 = 1.31; t0: 0.95 + 0.72 * 1.31 = 1.8932
    torch.testing.assert_close(adv[:, 0], torch.tensor([1.8932, 1.31, 0.5]))
    torch.testing.assert_close(ret[:, 0], torch.tensor([2.3932, 1.81, 1.0]))
    adv2, _ = gae(r, v, torch.zeros(3, 1), torch.tensor([2.0]), 0.9, 0.8)
    # bootstraps from the last value: t2: 1 + 1.8 - 0.5 = 2.3
    torch.testing.assert_close(adv2[:, 0], torch.tensor([2.82632, 2.606, 2.3]))


def test_ppo_losses_hand_values():
    out = ppo_losses(
        new_log_prob=torch.log(torch.tensor([1.5, 0.5])), old_log_prob=torch.zeros(2),
        advantages=torch.tensor([1.0, -1.0]), values=torch.tensor([1.0, 2.0]), old_values=torch.zeros(2),
        returns=torch.ones(2), action_mean=torch.tensor([[1.5, 0.0], [-2.0, 0.5]]),
    )  # fmt: skip
    torch.testing.assert_close(out["policy"], torch.tensor(-0.2))  # min(1.2, -0.8) averaged, negated
    torch.testing.assert_close(out["value"], torch.tensor(0.41))  # 0.5 * mean(max(0, .64), max(1, .64))
    torch.testing.assert_close(out["bounds"], torch.tensor(0.625))  # mean(0.5^2, 1^2)
    assert out["clip_frac"] == 1.0


def test_gradient_penalty_of_a_linear_discriminator():
    disc = Discriminator(3, ())
    lin = disc.net[0]
    with torch.no_grad():
        lin.weight[:] = torch.tensor([[1.0, -2.0, 2.0]])
    out = amp.discriminator_loss(disc, torch.randn(16, 3), torch.randn(16, 3), gp_weight=1.0)
    torch.testing.assert_close(out["grad_penalty"], torch.tensor(9.0), rtol=1e-4, atol=1e-4)


def test_running_norm_matches_batch_statistics():
    x = torch.randn(1000, 4) * 3 + 1
    norm = RunningNorm(4, eps=0.0)
    norm.update(x[:300])
    norm.update(x[300:])
    torch.testing.assert_close(norm.mean, x.double().mean(0))
    torch.testing.assert_close(norm.var, x.double().var(0, unbiased=False))
    assert abs(float(norm(x).mean())) < 0.05


def test_configs_and_overrides(tmp_path):
    cpu, paper = preset("cpu"), preset("paper")
    assert cpu.env.with_prior and cpu.env.residual_actions and not paper.env.with_prior
    assert paper.ppo.actor_hidden == (2048, 1024) and paper.env.reward.w_amp == 0.5
    c = load_config("cpu", ["ppo.lr=1e-4", "env.num_envs=8", "ppo.actor_hidden=128,64"])
    assert c.ppo.lr == 1e-4 and c.env.num_envs == 8 and c.ppo.actor_hidden == (128, 64)
    assert cpu.ppo.lr != 1e-4  # presets are never mutated
    (tmp_path / "c.yaml").write_text("base: paper\nppo:\n  epochs: 3\nenv:\n  reward:\n    w_prior: 0.1\n")
    y = load_config(str(tmp_path / "c.yaml"))
    assert y.name == "paper" and y.ppo.epochs == 3 and y.env.reward.w_prior == 0.1
    with pytest.raises(ValueError, match="unknown setting"):
        override(cpu, "ppo.lrr", 1.0)


@pytest.fixture(scope="module")
def tiny():
    terrain = make_terrain("flat")
    pool = build_pool(terrain, n_plans=2, duration=14.0, seed=0)
    cfg = load_config("cpu", ["env.num_envs=4", "ppo.horizon=8", "ppo.minibatch=16", "ppo.disc_batch=16",
                              "ppo.replay_size=256", "ppo.actor_hidden=32,32", "ppo.critic_hidden=32,32",
                              "ppo.disc_hidden=16"])  # fmt: skip
    return cfg, pool, terrain


def _trainer(tiny, out):
    cfg, pool, terrain = tiny
    return Trainer(cfg, out, env=PedestrianEnv(cfg.env, pool=pool, terrain=terrain))


def test_resume_continues_exactly(tiny, tmp_path):
    a = _trainer(tiny, tmp_path / "a")
    for _ in range(2):
        a.iterate()
    a.save()
    a.iterate()
    b = _trainer(tiny, tmp_path / "a")
    b.resume()
    b.iterate()
    for (name, pa), (_, pb) in zip(a.model.state_dict().items(), b.model.state_dict().items(), strict=True):
        torch.testing.assert_close(pa, pb, rtol=0, atol=0, msg=name)
    np.testing.assert_array_equal(a.obs, b.obs)
    assert a.progress.samples == b.progress.samples == 3 * 32


def test_resume_onto_a_differently_planned_pool_restarts_the_episodes(tiny, tmp_path, caplog):
    """A run resumed after the pool's plans changed (the planner, the pool's settings) keeps its networks
    and counters and starts every episode afresh on the new pool."""
    cfg, _, terrain = tiny
    a = _trainer(tiny, tmp_path / "a")
    a.iterate()
    a.save()
    other = build_pool(terrain, n_plans=3, duration=14.0, seed=1)
    b = Trainer(cfg, tmp_path / "a", env=PedestrianEnv(cfg.env, pool=other, terrain=terrain))
    with caplog.at_level("WARNING"):
        b.resume()
    assert "every episode restarts" in caplog.text
    assert b.progress.samples == a.progress.samples and b.obs.shape == a.obs.shape
    b.iterate()
    assert b.progress.samples == 2 * 32


def test_checkpoint_errors(tiny, tmp_path):
    t = _trainer(tiny, tmp_path / "c")
    with pytest.raises(CheckpointError, match="no checkpoint"):
        t.resume()
    t.save()
    st = tmp_path / "c" / "checkpoint.safetensors"
    st.write_bytes(st.read_bytes()[:1000])  # truncated / tampered
    with pytest.raises(CheckpointError, match="unreadable"):
        _trainer(tiny, tmp_path / "c").resume()


def test_export_policy_is_small_fp16(tiny, tmp_path):
    from safetensors.torch import load_file

    t = _trainer(tiny, tmp_path / "e")
    path = t.export_policy(tmp_path / "policy.safetensors")
    tensors = load_file(str(path))
    assert not any(k.startswith("critic") for k in tensors)
    assert tensors["actor.0.weight"].dtype == torch.float16 and "norm.mean" in tensors


def test_export_from_a_checkpoint_alone_equals_the_trainers_export(tiny, tmp_path):
    from safetensors import safe_open
    from safetensors.torch import load_file

    from pacer_plus_core.training.checkpoint import export_checkpoint

    t = _trainer(tiny, tmp_path / "run")
    t.iterate()
    t.save()
    snap = tmp_path / "snap"  # only the two checkpoint files, no environment state
    snap.mkdir()
    for name in ("checkpoint.json", "checkpoint.safetensors"):
        (snap / name).write_bytes((tmp_path / "run" / name).read_bytes())
    a = load_file(str(t.export_policy(tmp_path / "a.safetensors")))
    b_path = export_checkpoint(snap, tmp_path / "b.safetensors")
    b = load_file(str(b_path))
    assert a.keys() == b.keys()
    for k in a:
        torch.testing.assert_close(a[k], b[k], rtol=0, atol=0, msg=k)
    assert safe_open(str(b_path), "pt").metadata()["samples"] == str(t.progress.samples)
    with pytest.raises(CheckpointError, match="cannot read"):
        export_checkpoint(tmp_path / "missing", tmp_path / "c.safetensors")
    from pacer_plus_core.cli import main

    assert main(["train", "--resume", str(snap), "--export", str(tmp_path / "d.safetensors"), "--export-only"]) == 0
    d_path = tmp_path / "d.safetensors"
    assert safe_open(str(d_path), "pt").metadata() == safe_open(str(b_path), "pt").metadata()
    for k, v in load_file(str(d_path)).items():
        torch.testing.assert_close(v, b[k], rtol=0, atol=0, msg=k)


def test_average_policies_is_the_mean_of_the_files(tiny, tmp_path):
    import importlib.util
    from pathlib import Path

    from safetensors import safe_open
    from safetensors.torch import load_file

    from pacer_plus_core.policy import Policy

    spec = importlib.util.spec_from_file_location(
        "average_policies", Path(__file__).parents[1] / "training" / "average_policies.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    t = _trainer(tiny, tmp_path / "run")
    files = []
    for i in range(2):
        t.iterate()
        files.append(t.export_policy(tmp_path / f"p{i}.safetensors"))
    out = mod.average(files, tmp_path / "mean.safetensors")
    a, b, m = (load_file(str(f)) for f in (*files, out))
    assert not torch.equal(a["actor.0.weight"], b["actor.0.weight"])
    for k in m:
        torch.testing.assert_close(m[k].double(), ((a[k].double() + b[k].double()) / 2).to(m[k].dtype).double(),
                                   rtol=0, atol=1e-3, msg=k)  # fmt: skip
    assert "averaged_from" in safe_open(str(out), "pt").metadata()
    Policy(out)  # loads like any policy file
    with pytest.raises(ValueError, match="at least two"):
        mod.average(files[:1], tmp_path / "x.safetensors")


@pytest.mark.slow
def test_policy_learns_the_easy_task():
    """~100k samples (~2 min alone on 2 cores): survival and imitation return rise clearly."""
    from pacer_plus_core.training.learning_check import learning_check

    result = learning_check(iterations=100, overrides=["env.assist=0.4"], eval_every=100)
    first, last = result["curve"][0], result["curve"][-1]
    print(result)
    assert last["survival_steps"] > 1.4 * first["survival_steps"]  # measured 50.5 -> 78.2 (assist held at 0.4)
    assert last["imitation_return"] > 1.2 * first["imitation_return"]  # measured 10.1 -> 12.7


def test_periodic_eval_and_warm_start(tiny, tmp_path):
    cfg, pool, terrain = tiny
    cfg = override(override(override(cfg, "eval_every", 1), "eval_envs", 3), "eval_steps", 12)
    a = Trainer(cfg, tmp_path / "a", env=PedestrianEnv(cfg.env, pool=pool, terrain=terrain))
    starts = a.eval_starts(3, 12)
    assert len(set(starts)) == 3 and all(0 <= s < pool.starts[-1] - 12 for s in starts)
    a.progress.assist = 0.5
    a.train(max_samples=2 * 32, progress_print=lambda s: None)
    assert len(a.progress.evals) == 2
    ev = a.progress.evals[-1]
    assert 0 < ev["unassisted_survival_steps"] <= 12 and 0 < ev["assisted_survival_steps"] <= 12
    assert np.isfinite(ev["unassisted_jpos"]) and ev["assist"] <= 0.5
    # the same deterministic evaluation twice gives the same numbers
    assert a.evaluate(12, starts, 0.0) == a.evaluate(12, starts, 0.0)
    # the best check so far is kept as a policy file
    best = max(a.progress.evals, key=lambda e: e["unassisted_survival_steps"])
    assert a.progress.best_eval["unassisted_survival_steps"] == best["unassisted_survival_steps"]
    assert (tmp_path / "a" / "best_policy.safetensors").is_file()
    a._keep_best({**best, "unassisted_survival_steps": best["unassisted_survival_steps"] - 1})  # worse: kept
    assert a.progress.best_eval == best
    b = Trainer(cfg, tmp_path / "b", env=PedestrianEnv(cfg.env, pool=pool, terrain=terrain))
    b.init_from(tmp_path / "a")
    for (name, pa), (_, pb) in zip(a.model.state_dict().items(), b.model.state_dict().items(), strict=True):
        torch.testing.assert_close(pa, pb, rtol=0, atol=0, msg=name)
    assert b.progress.samples == 0 and b.progress.assist == a.progress.assist
    assert b.progress.init_from["samples"] == 64
    # an explicit env.assist (``--set env.assist=X`` with --init) is kept instead of the source's
    cfg_d = override(cfg, "env.assist", "0.3")
    d = Trainer(cfg_d, tmp_path / "d", env=PedestrianEnv(cfg_d.env, pool=pool, terrain=terrain))
    d.init_from(tmp_path / "a", keep_assist=True)
    assert d.progress.assist == 0.3 == d.env.assist_scale != a.progress.assist


def test_warm_start_from_a_policy_file(tiny, tmp_path):
    """``--init FILE.safetensors``: the actor from the file, a fresh critic that trains alone first."""
    from pacer_plus_core.policy import PolicyError

    cfg, pool, terrain = tiny
    cfg = override(cfg, "ppo.critic_warmup", "2")
    a = Trainer(cfg, tmp_path / "a", env=PedestrianEnv(cfg.env, pool=pool, terrain=terrain))
    a.train(max_samples=32, progress_print=lambda s: None)
    path = a.export_policy(tmp_path / "a.safetensors")
    b = Trainer(cfg, tmp_path / "b", env=PedestrianEnv(cfg.env, pool=pool, terrain=terrain))
    critic_before = {k: v.clone() for k, v in b.model.state_dict().items() if k.startswith("critic")}
    b.init_from(path)
    for name, value in a.model.state_dict().items():
        if name.startswith("critic"):  # not in the file: b keeps its own fresh critic
            continue
        stored = value.half().to(value.dtype) if value.dtype == torch.float32 else value  # fp16 in the file
        torch.testing.assert_close(b.model.state_dict()[name], stored, rtol=0, atol=0, msg=name)
    assert b.progress.init_from == {"policy": str(path), "samples": a.progress.samples}
    assert b.progress.critic_warmup_left == 2
    actor = {k: v.clone() for k, v in b.model.state_dict().items() if not k.startswith("critic") and k != "norm.count"}
    b.iterate()
    after = b.model.state_dict()
    assert b.progress.critic_warmup_left == 1
    for name in ("actor.0.weight", "log_std"):  # the warm-up leaves the actor alone ...
        torch.testing.assert_close(after[name], actor[name], rtol=0, atol=0)
    assert not torch.equal(after["critic.0.weight"], critic_before["critic.0.weight"])  # ... and fits the critic
    b.iterate()
    b.iterate()  # warm-up over: the actor learns again
    assert b.progress.critic_warmup_left == 0 and not torch.equal(b.model.actor[0].weight, actor["actor.0.weight"])
    # a file that does not fit the config's networks, or is no policy at all, is refused clearly
    wide = override(cfg, "ppo.actor_hidden", "64,32")
    c = Trainer(wide, tmp_path / "c", env=PedestrianEnv(wide.env, pool=pool, terrain=terrain))
    with pytest.raises(ValueError, match="actor_hidden"):
        c.init_from(path)
    (tmp_path / "junk.safetensors").write_bytes(b"not a policy")
    with pytest.raises(PolicyError, match="unreadable"):
        b.init_from(tmp_path / "junk.safetensors")

def test_warm_start_adds_reference_preview_inputs_that_change_nothing_at_first(tiny, tmp_path):
    """``--init`` a file without a preview into a config with ``env.ref_preview``: the same actions."""
    from pacer_plus_core.env.layout import observation_size
    from pacer_plus_core.policy import Policy

    cfg, pool, terrain = tiny
    a = Trainer(cfg, tmp_path / "a", env=PedestrianEnv(cfg.env, pool=pool, terrain=terrain))
    a.train(max_samples=32, progress_print=lambda s: None)
    path = a.export_policy(tmp_path / "a.safetensors")
    wide = override(cfg, "env.ref_preview", "5,10")
    b = Trainer(wide, tmp_path / "b", env=PedestrianEnv(wide.env, pool=pool, terrain=terrain))
    b.init_from(path)
    obs = b.obs
    assert obs.shape[1] == observation_size(True, 2) == observation_size(True) + 22
    before = Policy(path)(obs[:, :-22])
    with torch.no_grad():
        after = b.model.distribution(torch.from_numpy(obs)).mean.numpy()
    np.testing.assert_allclose(after, before, atol=1e-5)
    assert np.abs(obs[:, -22:]).max() > 0.1  # the preview is not empty ...
    var = b.model.norm.var[-22:].numpy()
    assert np.all(var > 0) and not np.allclose(var, 1.0)  # ... and is normalised by its own statistics
    b.train(max_samples=64, progress_print=lambda s: None)
    out = Policy(b.export_policy(tmp_path / "b.safetensors"))
    assert out.ref_preview == (5, 10) and out.env_overrides()["ref_preview"] == (5, 10)
    assert out(obs).shape == (len(obs), 69)
    with pytest.raises(ValueError, match="ref_preview"):  # a preview file is not shrunk back silently
        Trainer(cfg, tmp_path / "c", env=PedestrianEnv(cfg.env, pool=pool, terrain=terrain)).init_from(
            tmp_path / "b.safetensors")


def test_side_layer_learns_the_preview_faster_and_folds_into_the_policy_file(tiny, tmp_path):
    """``ppo.side_lr_scale``: a separate zero-started layer for the preview, at a multiple of the rate."""
    from pacer_plus_core.policy import Policy

    cfg, pool, terrain = tiny
    cfg = override(override(cfg, "env.ref_preview", "5,10"), "ppo.critic_warmup", "0")
    a = Trainer(cfg, tmp_path / "a", env=PedestrianEnv(cfg.env, pool=pool, terrain=terrain))
    a.train(max_samples=32, progress_print=lambda s: None)
    path = a.export_policy(tmp_path / "a.safetensors")
    grown = {}
    for scale in (0.0, 30.0):
        c = override(cfg, "ppo.side_lr_scale", str(scale))
        t = Trainer(c, tmp_path / f"s{scale}", env=PedestrianEnv(c.env, pool=pool, terrain=terrain))
        t.init_from(path)
        start = t.model.actor[0].weight[:, -22:].detach().clone()
        if scale:
            assert torch.count_nonzero(t.model.actor_side.weight) == 0
            assert [g["lr_scale"] for g in t.opt.param_groups] == [1.0, 30.0]
        for _ in range(3):
            t.iterate()
        fold_w = t.model.actor[0].weight[:, -22:].detach()
        if scale:
            fold_w = fold_w + t.model.actor_side.weight.detach()
        grown[scale] = float((fold_w - start).abs().max())
        obs = torch.from_numpy(t.obs)
        with torch.no_grad():
            want = t.acting_model.distribution(obs).mean.numpy()
        exported = Policy(t.export_policy(tmp_path / f"s{scale}.safetensors"))
        np.testing.assert_allclose(exported(t.obs), want, atol=2e-3)  # one linear map, stored in fp16
        t.save()
        r = Trainer(c, tmp_path / f"s{scale}", env=PedestrianEnv(c.env, pool=pool, terrain=terrain))
        r.resume()
        torch.testing.assert_close(r.model.state_dict(), t.model.state_dict(), rtol=0, atol=0)
    assert grown[30.0] > 5 * grown[0.0] > 0


def test_weight_average_is_checked_exported_and_resumed(tiny, tmp_path):
    """``ppo.ema_decay``: an average of the weights that moves by (1 - decay) per actor update."""
    from pacer_plus_core.policy import Policy
    from pacer_plus_core.training.checkpoint import export_checkpoint

    cfg, pool, terrain = tiny
    cfg = override(cfg, "ppo.ema_decay", "0.5")
    a = Trainer(cfg, tmp_path / "a", env=PedestrianEnv(cfg.env, pool=pool, terrain=terrain))
    start = a.model.actor[0].weight.detach().clone()
    torch.testing.assert_close(a.ema.actor[0].weight, start)
    a.iterate()
    after_one = a.model.actor[0].weight.detach().clone()
    assert not torch.equal(after_one, start)
    torch.testing.assert_close(a.ema.actor[0].weight, 0.5 * start + 0.5 * after_one)
    torch.testing.assert_close(a.ema.norm.mean, a.model.norm.mean)  # the normaliser is copied
    assert a.acting_model is a.ema
    a.save()
    # the exported file is the average; --export-raw gives the current weights
    avg = Policy(export_checkpoint(tmp_path / "a", tmp_path / "avg.safetensors"))
    raw = Policy(export_checkpoint(tmp_path / "a", tmp_path / "raw.safetensors", raw=True))
    obs = np.random.default_rng(0).normal(size=(4, a.obs.shape[1])).astype(np.float32)
    with torch.no_grad():
        want_avg = a.ema.act(torch.from_numpy(obs), deterministic=True).numpy()
        want_raw = a.model.act(torch.from_numpy(obs), deterministic=True).numpy()
    np.testing.assert_allclose(avg(obs), want_avg, atol=2e-2)
    np.testing.assert_allclose(raw(obs), want_raw, atol=2e-2)
    assert np.abs(avg(obs) - raw(obs)).max() > 1e-3
    # a resume restores the average; a run without it starts its average at the weights resumed
    b = Trainer(cfg, tmp_path / "a", env=PedestrianEnv(cfg.env, pool=pool, terrain=terrain))
    b.resume()
    torch.testing.assert_close(b.ema.actor[0].weight, a.ema.actor[0].weight, rtol=0, atol=0)
    plain = override(cfg, "ppo.ema_decay", "0")
    c = Trainer(plain, tmp_path / "c", env=PedestrianEnv(plain.env, pool=pool, terrain=terrain))
    c.iterate()
    c.save()
    d = Trainer(cfg, tmp_path / "c", env=PedestrianEnv(cfg.env, pool=pool, terrain=terrain))
    d.resume()
    torch.testing.assert_close(d.ema.actor[0].weight, c.model.actor[0].weight, rtol=0, atol=0)


def test_resume_keeps_yaml_mask_mix(tmp_path):
    from pacer_plus_core.cli.train_cmd import _flatten_overrides
    from pacer_plus_core.training.config import to_dict

    (tmp_path / "c.yaml").write_text("base: cpu\nenv:\n  terrain: flat\n  masks:\n    probs: [[whole, 1.0]]\n")
    cfg = load_config(str(tmp_path / "c.yaml"))
    import json

    saved = json.loads(json.dumps(to_dict(cfg)))
    back = preset("cpu")
    for k, v in _flatten_overrides(saved):
        back = override(back, k, v)
    assert back == cfg and back.env.masks.probs == (("whole", 1.0),)


def test_value_normalisation_learns_in_normalised_units(tiny, tmp_path):
    cfg, pool, terrain = tiny
    cfg = override(cfg, "ppo.value_norm", True)
    t = Trainer(cfg, tmp_path / "v", env=PedestrianEnv(cfg.env, pool=pool, terrain=terrain))
    stats = t.iterate()
    norm = t.model.critic_norm
    assert float(norm.count) > 30 and float(norm.mean) > 0.5  # returns of ~1 per step, γ = 0.99
    assert np.isfinite(stats["loss/explained_variance"])
    obs = torch.from_numpy(t.obs)
    with torch.no_grad():  # value() is the critic's output in the returns' units
        scaled = t.model.value_normalized(obs) * torch.sqrt(norm.var.float() + 1e-8) + norm.mean.float()
        torch.testing.assert_close(t.model.value(obs), scaled)


def test_checkpoints_from_before_value_normalisation_still_load(tiny, tmp_path):
    from safetensors.torch import load_file, save_file

    t = _trainer(tiny, tmp_path / "old")
    t.iterate()
    t.save()
    st = tmp_path / "old" / "checkpoint.safetensors"
    tensors = {k: v for k, v in load_file(str(st)).items() if "critic_norm" not in k}  # as written before
    save_file(tensors, str(st))
    b = _trainer(tiny, tmp_path / "old")
    b.resume()
    assert float(b.model.critic_norm.mean) == 0.0 and float(b.model.critic_norm.var) == 1.0  # identity
    torch.testing.assert_close(b.model.log_std, t.model.log_std, rtol=0, atol=0)


def test_shipped_training_configs_load():
    from pathlib import Path

    root = Path(__file__).parents[1] / "training"
    files = sorted((root / "configs").glob("*.yaml")) + sorted((root / "lab" / "configs").glob("*.yaml"))
    assert len(files) > 2
    for f in files:
        cfg = load_config(str(f))
        assert cfg.name == "cpu" and cfg.max_samples > 0, f
    shipped = load_config(str(root / "configs" / "physics_assist.yaml"))
    assert shipped.env.assist == 0.6 and shipped.env.reward.assist_coef == 0.5 and shipped.ppo.assist_decay == 0.003


def test_adaptive_learning_rate_follows_the_update_kl(tiny, tmp_path):
    cfg, pool, terrain = tiny
    cfg = override(override(cfg, "ppo.kl_target", 0.008), "ppo.lr", 3e-4)
    t = Trainer(cfg, tmp_path / "kl", env=PedestrianEnv(cfg.env, pool=pool, terrain=terrain))
    stats = t.iterate()
    assert stats["loss/lr"] == 3e-4 and stats["loss/update_kl"] > 0
    kl = stats["loss/update_kl"]
    expected = 3e-4 / 1.5 if kl > 0.016 else 3e-4 * 1.5 if kl < 0.004 else 3e-4
    assert t.progress.lr == pytest.approx(expected)
    assert t._adapt_lr(1e-4, 1.0) == pytest.approx(1e-4 / 1.5)  # too far: slower
    assert t._adapt_lr(1e-4, 0.0) == pytest.approx(1.5e-4)  # hardly moved: faster
    assert t._adapt_lr(1e-4, 0.008) == 1e-4
    assert t._adapt_lr(cfg.ppo.lr_min, 1.0) == cfg.ppo.lr_min  # bounded
    t.progress.lr = 2e-4
    t.save()
    b = Trainer(cfg, tmp_path / "kl", env=PedestrianEnv(cfg.env, pool=pool, terrain=terrain))
    b.resume()
    assert b.iterate()["loss/lr"] == 2e-4  # the adapted rate survives a resume


def test_policy_files_record_their_physics_and_are_run_with_it(tiny, tmp_path):
    import json

    from safetensors import safe_open
    from safetensors.torch import load_file, save_file

    from pacer_plus_core.humanoid.mjcf import PhysicsConfig
    from pacer_plus_core.policy import Policy, PolicyError, physics_hz

    cfg, pool, terrain = tiny
    path = _trainer(tiny, tmp_path / "p").export_policy(tmp_path / "policy.safetensors")
    policy = Policy(path)
    assert policy.physics_hz == physics_hz() == 240.0
    assert policy.physics == cfg.env.physics == PhysicsConfig()
    assert policy.env_overrides()["physics"] == PhysicsConfig()
    with safe_open(str(path), framework="pt") as f:
        meta = dict(f.metadata())
    tensors = load_file(str(path))
    config = json.loads(meta["config"])
    config["env"].pop("physics")  # as files were written before 2026-12-18: only the rate recorded
    legacy = meta | {"config": json.dumps(config), "physics_hz": "120"}
    old = tmp_path / "old.safetensors"
    save_file(tensors, str(old), metadata=legacy)
    assert Policy(old).physics == PhysicsConfig(substeps=4, contact_timeconst=0.02, refsafe=True)
    older = tmp_path / "older.safetensors"  # before the rate was recorded: 60 Hz
    save_file(tensors, str(older), metadata={k: v for k, v in legacy.items() if k != "physics_hz"})
    assert Policy(older).physics.substeps == 2
    env = PedestrianEnv(dataclasses.replace(cfg.env, **Policy(old).env_overrides()), pool=pool, terrain=terrain)
    assert env.model.opt.timestep == pytest.approx(1 / 120) and env.model.geom_solref[0, 0] == pytest.approx(0.02)
    bad = tmp_path / "bad.safetensors"
    save_file(tensors, str(bad), metadata=meta | {"physics_hz": "fast"})
    with pytest.raises(PolicyError, match="physics"):
        Policy(bad)
    with pytest.raises(ValueError, match="substeps"):
        PhysicsConfig(substeps=0)


def test_checkpoints_saved_before_the_physics_setting_resume_and_export_at_120_hz(tiny, tmp_path):
    import json

    from pacer_plus_core.cli import main
    from pacer_plus_core.policy import Policy
    from pacer_plus_core.training.checkpoint import export_checkpoint

    t = _trainer(tiny, tmp_path / "run")
    t.iterate()
    t.save()
    meta_path = tmp_path / "run" / "checkpoint.json"
    meta = json.loads(meta_path.read_text())
    meta["config"]["env"].pop("physics")
    meta["config"]["env"] |= {"terrain": "flat", "pool_plans": 2, "pool_seconds": 14.0}  # a cheap pool to rebuild
    meta_path.write_text(json.dumps(meta))
    assert Policy(export_checkpoint(tmp_path / "run", tmp_path / "a.safetensors")).physics.hz == 120.0
    assert main(["train", "--resume", str(tmp_path / "run"), "--max-samples", "1", "--export",
                 str(tmp_path / "b.safetensors")]) == 0  # fmt: skip
    assert Policy(tmp_path / "b.safetensors").physics.hz == 120.0


def test_learning_check_keeps_its_checkpoint_for_a_warm_start(tmp_path):
    from pacer_plus_core.training.learning_check import learning_check

    small = ["env.num_envs=4", "ppo.horizon=8", "ppo.minibatch=16", "ppo.actor_hidden=32,32",
             "ppo.critic_hidden=32,32", "threads=1", "env.threads=1"]  # fmt: skip
    out = learning_check(iterations=1, overrides=small, eval_every=1, eval_steps=4, out=tmp_path / "lc")
    assert out["curve"][-1]["samples"] == 32
    cfg = load_config("cpu", small)
    t = Trainer(cfg, tmp_path / "warm")
    assert t.init_from(tmp_path / "lc")["progress"]["samples"] == 32


def test_symmetry_loss_makes_the_actor_mirror_symmetric(tiny, tmp_path):
    """With ``ppo.sym_coef`` the updates keep an action close to the mirror of the mirrored state's action.

    A fresh actor's mean is near zero (symmetric); three updates without the loss grow the gap.
    """
    from pacer_plus_core.env.mirror import mirror_actions, mirror_observations

    cfg, pool, terrain = tiny

    def gap(trainer, obs):
        with torch.no_grad():
            mean = trainer.model.distribution(obs).mean
            mirrored = trainer.model.distribution(mirror_observations(obs, cfg.env.with_prior)).mean
        return float(((mean - mirror_actions(mirrored)) ** 2).mean())

    gaps = {}
    for coef in (0.0, 200.0):
        c = dataclasses.replace(cfg, ppo=dataclasses.replace(cfg.ppo, sym_coef=coef, lr=1e-3, epochs=4))
        torch.manual_seed(0)
        t = Trainer(c, tmp_path / f"s{coef}", env=PedestrianEnv(cfg.env, pool=pool, terrain=terrain))
        obs = t._rollout()["obs"].reshape(-1, t.obs.shape[-1])
        for _ in range(3):
            stats = t.iterate()
        gaps[coef] = gap(t, obs)
        assert ("loss/sym" in stats) == (coef > 0)
    assert gaps[200.0] < 0.3 * gaps[0.0], gaps


def test_train_json_prints_one_json_document_and_progress_on_stderr(tmp_path, capsys):
    import json

    from pacer_plus_core.cli import main

    small = ["env.num_envs=4", "ppo.horizon=8", "ppo.minibatch=16", "ppo.actor_hidden=32,32", "ppo.critic_hidden=32,32",
             "threads=1", "env.threads=1", "env.pool_plans=2", "env.pool_seconds=4", "log_every=1", "eval_every=0"]
    args = ["train", "--config", "cpu", "--out", str(tmp_path / "run"), "--max-samples", "64", "--json"]
    assert main([*args, *[x for kv in small for x in ("--set", kv)]]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["samples"] >= 64  # the whole of standard output is the summary
    assert "samples" in out.err  # progress lines went to standard error


def test_a_run_saved_with_retired_settings_off_resumes_and_one_that_used_them_does_not():
    from pacer_plus_core.training.config import without_retired

    saved = [("ppo.lr", 1e-4), ("env.reward.w_feet", 0.0), ("ppo.warm_log_std", None)]
    assert without_retired(saved) == [("ppo.lr", 1e-4)]
    with pytest.raises(ValueError, match=r"retired settings .*w_feet=0.2"):
        without_retired([("env.reward.w_feet", 0.2)])


@pytest.mark.parametrize("block", [None, slice(100, 500)])
def test_the_numpy_actor_is_the_torch_actor(block):
    """``policy.actor.Actor`` (what the runtime runs, without torch) gives the trainer's deterministic
    actions, with and without the height-map embedding, on normalised inputs inside and past the clip."""
    from pacer_plus_core.policy.actor import Actor, actor_shapes
    from pacer_plus_core.policy.networks import ActorCritic

    torch.manual_seed(0)
    model = ActorCritic(600, 69, (64, 32), (16,), embed_block=block, embed_dim=8)
    x = torch.randn(256, 600, dtype=torch.float64) * 3 + 1
    model.norm.update(x)
    state = {k: v.numpy() for k, v in model.state_dict().items() if not k.startswith("critic")}
    assert {k: v.shape for k, v in state.items()} == actor_shapes(600, 69, (64, 32), block, 8)
    obs = (torch.randn(40, 600) * 20).float()  # far past the normaliser's clip in places
    want = model.act(obs, deterministic=True).numpy()
    got = Actor(state, block)(obs.numpy())
    np.testing.assert_allclose(got, want, atol=1e-5)
