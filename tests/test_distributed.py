"""Ray scale-out: two local rollout workers feeding the learner (slow: starts a Ray instance)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = r'''
import json, socket, sys
from pathlib import Path
names = [n for _, n in socket.if_nameindex()]
assert names == ["lo"], f"refusing to start Ray: network interfaces {names} besides lo"
from pacer_plus_core.training.config import load_config
from pacer_plus_core.training.distributed import run_distributed
cfg = load_config("cpu", ["env.num_envs=4", "env.pool_plans=2", "env.pool_seconds=12", "ppo.horizon=8",
                          "ppo.minibatch=16", "ppo.disc_batch=16", "ppo.replay_size=256", "ppo.actor_hidden=32,32",
                          "ppo.critic_hidden=32,32", "ppo.disc_hidden=16"])
out = run_distributed(cfg, Path(sys.argv[1]), num_workers=2, iterations=2)
print(json.dumps({"samples": out["samples"], "workers": out["workers"]}))
'''


@pytest.mark.slow
def test_two_ray_workers_on_loopback(tmp_path):
    pytest.importorskip("ray", reason="optional dependency: pip install -e '.[ray]'")
    netns = Path(__file__).resolve().parents[1] / "scripts" / "netns-run"
    proc = subprocess.run([str(netns), sys.executable, "-c", SCRIPT, str(tmp_path)], capture_output=True,
                          text=True, timeout=600)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out == {"samples": 2 * 2 * 4 * 8, "workers": 2}
