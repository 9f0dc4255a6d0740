"""The training loop: rollouts, PPO and AMP updates, logging, checkpoints, resume.

One iteration: ``horizon`` steps of every environment with the current policy, the observation
normaliser updated from them, a discriminator update (AMP), then ``epochs`` passes of PPO. A
checkpoint (everything needed to continue bit-for-bit: networks, optimisers, normalisers, RNG
states, the environments' simulation state, the AMP replay buffer) is written every few minutes
and on SIGINT/SIGTERM; ``export_policy`` writes the small fp16 policy file that ships.
"""

from __future__ import annotations

import copy
import json
import logging
import signal
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import torch

from pacer_plus_core.env.layout import PREVIEW_WIDTH, observation_layout, observation_size
from pacer_plus_core.env.pedestrian_env import PedestrianEnv
from pacer_plus_core.env.rewards import Termination
from pacer_plus_core.policy import save_policy
from pacer_plus_core.policy.networks import ActorCritic
from pacer_plus_core.training import amp as amp_lib
from pacer_plus_core.training import checkpoint, warm_start
from pacer_plus_core.training.config import TrainConfig, override, to_dict
from pacer_plus_core.training.ppo import gae, ppo_epochs

log = logging.getLogger("pacer_plus.training")


@dataclass
class Progress:
    """Counters that a resume restores."""

    samples: int = 0
    iterations: int = 0
    wall_s: float = 0.0
    best_reward: float = -1e9
    assist: float = 0.0
    failure_rate: float = 0.0
    history: list[dict] = field(default_factory=list)
    evals: list[dict] = field(default_factory=list)
    init_from: dict | None = None
    lr: float | None = None  # the adaptive learning rate (``ppo.kl_target``), None before the first update
    best_eval: dict | None = None  # the periodic check with the longest unassisted survival so far
    critic_warmup_left: int = 0  # iterations that still update only the critic (warm start from a policy file)


def eval_starts(pool, count: int, steps: int) -> np.ndarray:
    """``count`` fixed start frames spread over a pool's plans, each with ``steps`` frames left."""
    starts, ends = pool.starts[:-1], pool.starts[1:]
    room = ends - starts - steps - 3
    plans = np.flatnonzero(room > 0)
    if len(plans) == 0:
        raise ValueError(f"no plan in the pool is longer than {steps} frames")
    pick = plans[np.arange(count) % len(plans)]
    offsets = (np.arange(count) // len(plans) + 0.5) / max(1, int(np.ceil(count / len(plans))))
    return (starts[pick] + offsets * room[pick]).astype(np.int64)


class Trainer:
    """PPO (+ AMP) on the pedestrian environment."""

    def __init__(self, cfg: TrainConfig, out: Path, env: PedestrianEnv | None = None) -> None:
        torch.set_num_threads(cfg.threads)
        torch.manual_seed(cfg.seed)
        self.cfg = cfg
        self.out = Path(out)
        self.env = env or PedestrianEnv(cfg.env)
        p = cfg.ppo
        k = len(cfg.env.ref_preview)
        obs_dim = observation_size(cfg.env.with_prior, k)
        block = observation_layout(cfg.env.with_prior, k)["height_map"].slice if p.height_map_embed else None
        side = k * PREVIEW_WIDTH if p.side_lr_scale > 0 else 0
        self.model = ActorCritic(obs_dim, 69, p.actor_hidden, p.critic_hidden, p.init_log_std, block,
                                 p.height_map_embed or 32, side_inputs=side)  # fmt: skip
        if side:
            rest = [w for n, w in self.model.named_parameters() if not n.startswith("actor_side.")]
            groups = [{"params": rest, "lr_scale": 1.0},
                      {"params": list(self.model.actor_side.parameters()), "lr_scale": p.side_lr_scale}]  # fmt: skip
            self.opt = torch.optim.Adam(groups, lr=p.lr)
        else:
            self.opt = torch.optim.Adam(self.model.parameters(), lr=p.lr)
        # the weight average that is checked and exported (``ppo.ema_decay``)
        self.ema = copy.deepcopy(self.model).requires_grad_(False) if p.ema_decay > 0 else None
        self.progress = Progress(assist=cfg.env.assist, failure_rate=1.0 / max(p.assist_target_steps, 1))
        try:
            self._assist_kinds = [int(Termination[k.upper()]) for k in p.assist_failures]
        except KeyError as exc:
            valid = ", ".join(t.name.lower() for t in Termination if t not in (Termination.NONE, Termination.TIMEOUT))
            raise ValueError(f"ppo.assist_failures: unknown termination {exc}; valid: {valid}") from None
        self.style = amp_lib.Style(p, cfg.seed, self.env.terrain) if p.amp else None
        self.disc, self.disc_opt, self.replay = (self.style.disc, self.style.opt, self.style.replay) if self.style \
            else (None, None, None)  # fmt: skip
        if self.style is not None:
            self.env.amp_reward_fn = self.style.reward
        self.rng = np.random.default_rng(cfg.seed + 1)
        self.obs = self.env.reset()
        self.env_steps_before_reset = np.zeros(self.env.num_envs, dtype=np.int64)
        self._stop = False
        self.timing = {"simulation": 0.0, "inference": 0.0, "update": 0.0}

    # -- one iteration --------------------------------------------------------------------------
    def _rollout(self) -> dict:
        p, n = self.cfg.ppo, self.env.num_envs
        obs_b = torch.zeros(p.horizon, n, self.obs.shape[1])
        act_b, logp_b = torch.zeros(p.horizon, n, 69), torch.zeros(p.horizon, n)
        val_b, rew_b, done_b = torch.zeros(p.horizon, n), torch.zeros(p.horizon, n), torch.zeros(p.horizon, n)
        terms: dict[str, float] = {}
        reasons = np.zeros(len(Termination))
        ep_lens: list[int] = []
        timeouts: list[tuple[int, np.ndarray, torch.Tensor]] = []
        for t in range(p.horizon):
            t0 = time.perf_counter()
            obs = torch.from_numpy(self.obs)
            with torch.no_grad():
                dist = self.model.distribution(obs)
                action = dist.sample()
                logp = dist.log_prob(action).sum(-1)
            t1 = time.perf_counter()
            res = self.env.step(action.numpy())
            t2 = time.perf_counter()
            reward = torch.from_numpy(res.rewards["total"]).float()
            if res.truncated.any():  # time-outs keep their continuation value, added below
                idx = np.flatnonzero(res.truncated)
                timeouts.append((t, idx, torch.from_numpy(res.final_obs[idx])))
            done = res.terminated | res.truncated
            obs_b[t], act_b[t], logp_b[t], rew_b[t] = obs, action, logp, reward
            done_b[t] = torch.from_numpy(done.astype(np.float32))
            for k, v in res.rewards.items():
                terms[k] = terms.get(k, 0.0) + float(v.mean()) / p.horizon
            reasons += np.bincount(res.reason, minlength=len(Termination))
            ep_lens += list(self.env_steps_before_reset[done])
            self.env_steps_before_reset = np.where(done, 0, self.env_steps_before_reset + 1)
            self.obs = res.obs
            self.timing["inference"] += t1 - t0 + time.perf_counter() - t2
            self.timing["simulation"] += t2 - t1
        t3 = time.perf_counter()
        with torch.no_grad():  # values in one large batch: cheaper per sample than step by step
            val_b = self.model.value(obs_b.reshape(-1, obs_b.shape[-1])).reshape(p.horizon, n)
            last_value = self.model.value(torch.from_numpy(self.obs))
            for t, idx, final in timeouts:
                rew_b[t, idx] += p.gamma * self.model.value(final)
        self.timing["inference"] += time.perf_counter() - t3
        adv, ret = gae(rew_b, val_b, done_b, last_value, p.gamma, p.lam)
        return {"obs": obs_b, "act": act_b, "logp": logp_b, "val": val_b, "adv": adv, "ret": ret,
                "terms": terms, "reasons": reasons, "ep_lens": ep_lens}  # fmt: skip

    def _update_policy(self, batch: dict) -> dict[str, float]:
        p = self.cfg.ppo
        obs = batch["obs"].reshape(-1, batch["obs"].shape[-1])
        act, logp_old = batch["act"].reshape(-1, 69), batch["logp"].reshape(-1)
        val_old, adv, ret = batch["val"].reshape(-1), batch["adv"].reshape(-1), batch["ret"].reshape(-1)
        if p.value_norm:  # the critic learns in normalised units; statistics from this batch's returns
            self.model.critic_norm.update(ret[:, None])
            val_old, ret = self.model.normalize_value(val_old), self.model.normalize_value(ret)
            value_fn = self.model.value_normalized
        else:
            value_fn = self.model.value
        # how much of the return's variance the value function explained when the rollout was taken
        explained = float(1.0 - torch.var(ret - val_old) / torch.clamp(torch.var(ret), min=1e-8))
        warmup = self.progress.critic_warmup_left > 0
        if warmup:
            lr = p.critic_warmup_lr
        elif p.kl_target > 0:
            lr = p.lr if self.progress.lr is None else self.progress.lr
        else:
            frac = min(self.progress.samples / max(self.cfg.max_samples, 1), 1.0)
            lr = p.lr + (p.lr_final - p.lr) * frac
        for g in self.opt.param_groups:
            g["lr"] = lr * g.get("lr_scale", 1.0)
        stats = ppo_epochs(self.model, self.opt, (obs, act, logp_old, val_old, adv, ret), value_fn, p, self.rng,
                           warmup, self.cfg.env.with_prior, len(self.cfg.env.ref_preview))  # fmt: skip
        stats["loss/explained_variance"] = explained
        stats["loss/lr"] = lr
        stats["loss/critic_warmup"] = float(warmup)
        if warmup:
            self.progress.critic_warmup_left -= 1
        else:
            self._update_ema()
            if p.kl_target > 0:
                self._adapt_lr(lr, stats["loss/update_kl"])
        return stats

    def _update_ema(self) -> None:
        """Move the weight average toward the current weights (parameters); copy the buffers."""
        if self.ema is None:
            return
        d = self.cfg.ppo.ema_decay
        with torch.no_grad():
            for avg, cur in zip(self.ema.parameters(), self.model.parameters(), strict=True):
                avg.mul_(d).add_(cur, alpha=1.0 - d)
            for avg, cur in zip(self.ema.buffers(), self.model.buffers(), strict=True):
                avg.copy_(cur)

    @property
    def acting_model(self) -> ActorCritic:
        """The weights the periodic check scores and ``export_policy`` writes (the average if kept)."""
        return self.ema if self.ema is not None else self.model

    def _adapt_lr(self, lr: float, kl: float) -> float:
        """The next iteration's learning rate after an update that moved the policy by ``kl``."""
        p = self.cfg.ppo
        if kl > 2.0 * p.kl_target:
            lr = max(lr / 1.5, p.lr_min)
        elif kl < 0.5 * p.kl_target:
            lr = min(lr * 1.5, p.lr_max)
        self.progress.lr = lr
        return lr

    def iterate(self) -> dict:
        """One rollout + update; returns the logged scalars."""
        t0 = time.perf_counter()
        batch = self._rollout()
        self.model.norm.update(batch["obs"].reshape(-1, batch["obs"].shape[-1]))
        t1 = time.perf_counter()
        stats = self.style.update(self.rng) if self.style is not None else {}
        stats |= self._update_policy(batch)
        self.timing["update"] += time.perf_counter() - t1
        n = batch["obs"].shape[0] * batch["obs"].shape[1]
        self.progress.samples += n
        self.progress.iterations += 1
        dt = time.perf_counter() - t0
        self.progress.wall_s += dt
        stats |= {f"reward/{k}": v for k, v in batch["terms"].items()}
        for r in Termination:
            stats[f"termination/{r.name.lower()}"] = float(batch["reasons"][r])
        stats["episode/length"] = float(np.mean(batch["ep_lens"])) if batch["ep_lens"] else float("nan")
        stats["perf/samples_per_s"] = n / dt
        self._assist_curriculum(float(batch["reasons"][self._assist_kinds].sum()) / n)
        stats["curriculum/assist"] = self.progress.assist
        stats["curriculum/failures_per_1k"] = 1000 * self.progress.failure_rate
        stats["policy/std"] = float(self.model.log_std.exp().mean().detach())
        return stats

    def evaluate(self, steps: int, starts: np.ndarray, assist: float | None = None) -> dict[str, float]:
        """Deterministic rollouts from fixed pool frames in a separate environment.

        No pushes and no hard-negative resets; an environment that ended stays out of the score.

        Args:
            steps: control steps per rollout.
            starts: pool frame of each rollout (one environment each).
            assist: virtual-assistant scale (default: the curriculum's current one; 0 = unassisted).

        Returns:
            ``survival_steps`` (mean steps before the first termination or time-out), ``jpos`` (mean
            imitation reward while alive) and ``imitation_return`` (``jpos`` summed while alive).
        """
        # the check scores the policy, not the training perturbations (pushes)
        cfg = replace(self.cfg.env, num_envs=len(starts), push_rate=0.0)
        env = PedestrianEnv(cfg, pool=self.env.pool, terrain=self.env.terrain)
        env.assist_scale = self.progress.assist if assist is None else float(assist)
        obs = env.reset(frames=starts)
        alive = np.ones(len(starts), dtype=bool)
        survived = np.zeros(len(starts))
        jpos = []
        for _ in range(steps):
            with torch.no_grad():
                act = self.acting_model.act(torch.from_numpy(obs.astype(np.float32)), deterministic=True).numpy()
            r = env.step(act)
            alive &= ~(r.terminated | r.truncated)
            survived += alive
            jpos.append(np.where(alive, r.rewards["jpos"], np.nan))
            obs = r.obs
        jpos = np.array(jpos)
        return {"survival_steps": float(survived.mean()),
                "jpos": float(np.nanmean(jpos)) if np.isfinite(jpos).any() else float("nan"),
                "imitation_return": float(np.nansum(jpos, axis=0).mean())}  # fmt: skip

    def eval_starts(self, count: int, steps: int) -> np.ndarray:
        """The periodic check's start frames in this run's pool (``eval_starts``)."""
        return eval_starts(self.env.pool, count, steps)

    def _periodic_eval(self) -> dict[str, float]:
        """Survival with the current assist and unassisted (``TrainConfig.eval_every`` iterations)."""
        c = self.cfg
        starts = self.eval_starts(c.eval_envs, c.eval_steps)
        out = {}
        for name, assist in (("assisted", None), ("unassisted", 0.0)):
            if name == "assisted" and self.progress.assist <= 0.0:
                continue
            for k, v in self.evaluate(c.eval_steps, starts, assist).items():
                out[f"eval/{name}_{k}"] = v
        return out

    BEST_POLICY = "best_policy.safetensors"

    def _keep_best(self, entry: dict) -> None:
        """Export the policy as ``best_policy.safetensors`` when its unassisted survival is the best yet.

        PPO's deterministic score wanders between checks (``training/lab/LOG.md``, 2026-12-15), so the
        last policy of a run is not necessarily its best.
        """
        best = self.progress.best_eval
        score = entry.get("unassisted_survival_steps")
        if score is None or (best is not None and score <= best["unassisted_survival_steps"]):
            return
        self.export_policy(self.out / self.BEST_POLICY)
        self.progress.best_eval = dict(entry)

    def _assist_curriculum(self, failures_per_sample: float) -> None:
        """Lower the virtual assistant while episodes last (Yu et al. 2018), raise it if they collapse.

        ``failure_rate`` is an exponential average of failures per sample (≈ 1 / episode length);
        below ``1 / assist_target_steps`` the assist shrinks by ``assist_decay`` per iteration, above
        three times that it grows back by a tenth of that (never above the configured start).
        """
        p = self.cfg.ppo
        prog = self.progress
        prog.failure_rate = 0.9 * prog.failure_rate + 0.1 * failures_per_sample
        if prog.assist <= 0.0:
            return
        target = 1.0 / max(p.assist_target_steps, 1)
        if prog.failure_rate < target:
            prog.assist *= 1.0 - p.assist_decay
            if prog.assist < p.assist_floor:
                prog.assist = 0.0
        elif prog.failure_rate > 3 * target:
            prog.assist = min(self.cfg.env.assist, prog.assist * (1.0 + 0.1 * p.assist_decay))
        self.env.assist_scale = prog.assist

    # -- checkpoints ------------------------------------------------------------------------------
    def _modules(self) -> dict[str, torch.nn.Module]:
        return ({"model": self.model} | ({"disc": self.disc} if self.disc is not None else {})
                | ({"ema": self.ema} if self.ema is not None else {}))  # fmt: skip

    def _optimizers(self) -> dict[str, torch.optim.Optimizer]:
        return {"opt": self.opt} | ({"disc_opt": self.disc_opt} if self.disc_opt is not None else {})

    def save(self) -> Path:
        """Write a resumable checkpoint and the training record into ``out``."""
        env_state = self.env.get_state()
        extra = {
            "progress": self.progress.__dict__, "config": to_dict(self.cfg), "git_revision": checkpoint.git_revision(),
            "rng": {"trainer": self.rng.bit_generator.state, "env": self.env.rng.bit_generator.state,
                    "replay": self.replay.rng.bit_generator.state if self.replay else None},
            "replay": {"size": self.replay.size, "head": self.replay.head} if self.replay else None,
        }  # fmt: skip
        state_dir = self.out / "state"
        state_dir.mkdir(parents=True, exist_ok=True)
        replay = {"replay": self.replay.data[: self.replay.size]} if self.replay else {}
        np.savez(state_dir / "env_state.npz", obs=self.obs, steps_before_reset=self.env_steps_before_reset,
                 **env_state, **replay)
        path = checkpoint.save(self.out, self._modules(), self._optimizers(), extra)
        record = {"config": to_dict(self.cfg), "git_revision": extra["git_revision"], **self.progress.__dict__}
        (self.out / "training_record.json").write_text(json.dumps(record, indent=1, default=str))
        return path

    def resume(self) -> None:
        """Restore everything ``save`` wrote."""
        meta = checkpoint.load(self.out, self._modules(), self._optimizers(), optional_modules=("ema",))
        if "ema" in meta["missing_modules"]:  # a run resumed with ema_decay newly set: the average starts here
            self.ema.load_state_dict(self.model.state_dict())
        prog = meta["progress"]
        self.progress = Progress(**prog)
        self.env.assist_scale = self.progress.assist
        self.rng.bit_generator.state = meta["rng"]["trainer"]
        self.env.rng.bit_generator.state = meta["rng"]["env"]
        with np.load(self.out / "state" / "env_state.npz", allow_pickle=False) as z:
            state = {k: z[k] for k in z.files}
        self.obs = state.pop("obs")
        self.env_steps_before_reset = state.pop("steps_before_reset")
        replay = state.pop("replay", None)
        state.pop("exploration_noise", None)  # runs with the deleted ppo.noise_corr saved it
        # the pool's frame count (older checkpoints: the length of their per-frame failure counts)
        saved = int(state["envpool_frames"]) if "envpool_frames" in state else len(state.get("envfail_count", ()))
        frames = int(self.env.pool.starts[-1])
        if saved == frames:
            self.env.set_state(state)
        else:  # the pool is planned differently now (the planner or the pool's settings changed): start afresh
            log.warning("the reference pool differs from the checkpoint's (%d frames, was %d): every episode "
                        "restarts", frames, saved)  # fmt: skip
            self.obs = self.env.reset()
            self.env_steps_before_reset = np.zeros_like(self.env_steps_before_reset)
        if self.replay is not None and replay is not None:
            self.replay.data[: len(replay)] = replay
            self.replay.size, self.replay.head = meta["replay"]["size"], meta["replay"]["head"]
            self.replay.rng.bit_generator.state = meta["rng"]["replay"]

    def init_from(self, source: Path, keep_assist: bool = False) -> dict:
        """Warm start from another run's checkpoint directory or from a policy file; returns its metadata.

        From a run directory: the networks (with their normalisers) and the assist level (unless
        ``keep_assist``: then the config's ``env.assist`` stays, e.g. to fine-tune an unassisted
        policy with an assist). From a policy file (``policy.safetensors``, e.g. the one committed
        under ``training/runs/``, when the run's git-ignored checkpoint is gone): the actor, its log
        std and the observation normaliser; the critic starts fresh and the first
        ``ppo.critic_warmup`` iterations train only it. Optimisers and counters start fresh either
        way.

        Raises:
            ValueError: a policy file whose networks or action settings differ from this config's
                (``policy.PolicyError`` for a missing or unreadable one).
        """
        source = Path(source)
        if source.is_file():
            meta = self._init_from_policy(source)
        else:
            modules = {k: v for k, v in self._modules().items() if k != "ema"}
            meta = checkpoint.load(source, modules)
            self.progress.init_from = {"run": str(source), "samples": int(meta["progress"]["samples"])}
        if self.ema is not None:  # the average starts at the warm start's weights
            self.ema.load_state_dict(self.model.state_dict())
        if not keep_assist:
            self.progress.assist = float(meta["progress"].get("assist", self.progress.assist))
        self.env.assist_scale = self.progress.assist
        return meta

    def _init_from_policy(self, path: Path) -> dict:
        meta = warm_start.actor_from_policy(self.model, self.cfg, path, self.obs)
        self.progress.critic_warmup_left = int(self.cfg.ppo.critic_warmup)
        self.progress.init_from = {"policy": str(path), "samples": meta["progress"]["samples"]}
        return meta

    def export_policy(self, path: Path) -> Path:
        """The shipped policy file (``policy.save_policy``) of the current model."""
        cfg = override(self.cfg, "env.assist", self.progress.assist)  # the assist the policy was trained to
        return save_policy(self.acting_model.state_dict(), to_dict(cfg), self.progress.samples, path,
                           checkpoint.git_revision())  # fmt: skip

    # -- the loop -------------------------------------------------------------------------------
    def train(self, max_samples: int | None = None, progress_print=print) -> dict:
        """Train until ``max_samples`` (default: the config's); returns the JSON summary."""
        from torch.utils.tensorboard import SummaryWriter

        target = max_samples or self.cfg.max_samples
        writer = SummaryWriter(str(self.out / "tb"))
        old = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        last_ckpt = time.perf_counter()
        start_samples, t_start = self.progress.samples, time.perf_counter()
        path = None
        try:
            while self.progress.samples < target and not self._stop:
                stats = self.iterate()
                if self.cfg.eval_every and self.progress.iterations % self.cfg.eval_every == 0:
                    evals = self._periodic_eval()
                    stats |= evals
                    self.progress.evals.append({"samples": self.progress.samples, "assist": self.progress.assist,
                                                **{k.removeprefix("eval/"): round(v, 4) for k, v in evals.items()}})
                    progress_print(f"eval at {self.progress.samples} samples: "
                                   + ", ".join(f"{k.removeprefix('eval/')} {v:.3g}" for k, v in evals.items()))
                    self._keep_best(self.progress.evals[-1])
                for k, v in stats.items():
                    writer.add_scalar(k, v, self.progress.samples)
                self.progress.history.append({"samples": self.progress.samples,
                                              "reward": stats["reward/total"],
                                              "episode_length": stats["episode/length"]})  # fmt: skip
                if self.progress.iterations % self.cfg.log_every == 0:
                    rate = (self.progress.samples - start_samples) / (time.perf_counter() - t_start)
                    eta = (target - self.progress.samples) / max(rate, 1e-9)
                    progress_print(f"it {self.progress.iterations} samples {self.progress.samples} "
                                   f"{rate:.0f}/s eta {eta / 60:.1f} min reward {stats['reward/total']:.3f} "
                                   f"ep_len {stats['episode/length']:.1f}")  # fmt: skip
                if time.perf_counter() - last_ckpt > 60 * self.cfg.checkpoint_minutes:
                    path = self.save()
                    last_ckpt = time.perf_counter()
            path = self.save()
        finally:
            for s, h in old.items():
                signal.signal(s, h)
            writer.close()
        wall = time.perf_counter() - t_start
        done = self.progress.samples - start_samples
        return {"samples": self.progress.samples, "samples_per_s": round(done / max(wall, 1e-9), 1),
                "checkpoint": str(path), "iterations": self.progress.iterations, "wall_s": round(wall, 1),
                "interrupted": self._stop,
                "split_s": {k: round(v, 2) for k, v in self.timing.items()}}  # fmt: skip

    def _on_signal(self, signum, frame) -> None:
        self._stop = True
