"""Scale-out with Ray: rollout workers (each with its own environments) feeding one learner.

Ray is an optional dependency (``pip install -e '.[ray]'``). On one machine ``run_distributed``
starts a local Ray instance bound to 127.0.0.1; on several machines start a cluster the usual way
(``ray start --head --node-ip-address=<head>`` on one, ``ray start --address=<head>:6379`` on the
others, on a private network) and pass ``address="auto"``. Each iteration the learner broadcasts
its weights, every worker collects ``horizon`` steps of its ``num_envs`` pedestrians with them
(advantages computed locally with the same value function), and the learner runs the usual PPO
and discriminator updates on the concatenated batch.
"""

from __future__ import annotations

import dataclasses
import tempfile
from pathlib import Path

import numpy as np
import torch

from pacer_plus_core.training.config import TrainConfig


class RolloutWorker:
    """Environments and a policy copy; ``collect`` returns one rollout batch as numpy arrays."""

    def __init__(self, cfg: TrainConfig, index: int) -> None:
        from pacer_plus_core.training.runner import Trainer

        env_cfg = dataclasses.replace(cfg.env, seed=cfg.env.seed + 1000 * (index + 1))
        self.trainer = Trainer(dataclasses.replace(cfg, env=env_cfg, seed=cfg.seed + index + 1),
                               Path(tempfile.mkdtemp(prefix="pacer_worker_")))  # fmt: skip

    def collect(self, weights: dict[str, dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
        """Load the learner's weights, run one rollout, return its batch."""
        t = self.trainer
        t.model.load_state_dict({k: torch.from_numpy(v) for k, v in weights["model"].items()})
        if t.disc is not None and "disc" in weights:
            t.disc.load_state_dict({k: torch.from_numpy(v) for k, v in weights["disc"].items()})
        batch = t._rollout()
        out = {k: v.numpy() for k, v in batch.items() if torch.is_tensor(v)}
        out["ep_lens"] = np.array(batch["ep_lens"], dtype=np.float64)
        out["reward_total"] = np.array(batch["terms"].get("total", 0.0))
        if t.disc is not None:
            out["amp_features"] = np.concatenate(t._amp_buffer) if t._amp_buffer else np.zeros((0, 1), np.float32)
            t._amp_buffer.clear()
        return out


def _weights(trainer) -> dict[str, dict[str, np.ndarray]]:
    w = {"model": {k: v.detach().numpy().copy() for k, v in trainer.model.state_dict().items()}}
    if trainer.disc is not None:
        w["disc"] = {k: v.detach().numpy().copy() for k, v in trainer.disc.state_dict().items()}
    return w


def _merge(batches: list[dict[str, np.ndarray]]) -> dict:
    keys = ("obs", "act", "logp", "val", "adv", "ret")
    merged = {k: torch.from_numpy(np.concatenate([b[k] for b in batches], axis=1)) for k in keys}
    merged["ep_lens"] = np.concatenate([b["ep_lens"] for b in batches])
    return merged


def run_distributed(cfg: TrainConfig, out: Path, num_workers: int = 2, iterations: int = 1,
                    address: str | None = None) -> dict:  # fmt: skip
    """Train ``iterations`` with ``num_workers`` Ray rollout workers; returns a summary."""
    import ray

    from pacer_plus_core.training.runner import Trainer

    started = False
    if not ray.is_initialized():
        if address is None:  # a private single-machine instance: loopback only, no dashboard
            ray.init(num_cpus=num_workers + 1, include_dashboard=False, _node_ip_address="127.0.0.1",
                     log_to_driver=False)  # fmt: skip
        else:
            ray.init(address=address)
        started = True
    try:
        learner = Trainer(dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, num_envs=1)), out)
        worker_cls = ray.remote(num_cpus=1)(RolloutWorker)
        workers = [worker_cls.remote(cfg, i) for i in range(num_workers)]
        history = []
        for _ in range(iterations):
            batches = ray.get([w.collect.remote(_weights(learner)) for w in workers])
            batch = _merge(batches)
            learner.model.norm.update(batch["obs"].reshape(-1, batch["obs"].shape[-1]))
            if learner.disc is not None:
                learner._amp_buffer = [b["amp_features"] for b in batches if len(b["amp_features"])]
                learner._update_disc()
            stats = learner._update_policy(batch)
            n = batch["obs"].shape[0] * batch["obs"].shape[1]
            learner.progress.samples += n
            learner.progress.iterations += 1
            history.append({"samples": learner.progress.samples, **stats,
                            "reward": float(np.mean([b["reward_total"] for b in batches]))})  # fmt: skip
        return {"samples": learner.progress.samples, "workers": num_workers, "history": history,
                "checkpoint": str(learner.save())}  # fmt: skip
    finally:
        if started:
            ray.shutdown()
