"""Episodes driven by the network running in Lava: the closed loop of a netx export.

    python tools/consumers/closed_loop.py MODEL [--episodes 20] [--scenario circle_crossing]
        [--lava .consumers/lava/bin/python]

sinrl (this environment) runs the crowd, the observation, the host's encoding
(:func:`sinrl.export.netx.host_input`) and the readout (:func:`sinrl.export.netx.decode`); the
chip layers run in Lava's fixed-point CPU simulation in a bridge process of the Lava
environment (``lava_bridge.py``, one copy of the network per environment, over a pipe). Each
step every environment's observation goes through the host, the chip and the readout, and
its action mean drives the robot. The same episodes (same evaluation seeds) run again with
the file's numpy reference (:func:`sinrl.export.netx.run_netx`) in place of Lava; the script
prints both metrics and whether every episode's outcome, length and path agree, and exits 1
where they do not. The numpy reference equals the policy's own evaluation path bit for bit
(``tests/export/test_netx.py``), so agreement here means the Lava-driven robot is the policy.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from npy_pipe import receive, send

from sinrl import load_policy
from sinrl.eval.evaluate import evaluate
from sinrl.export import export_netx, load_netx, run_netx
from sinrl.export.netx import decode, event_counts, from_chip, host_input, to_chip
from sinrl.sim import SimConfig

ROOT = Path(__file__).resolve().parents[2]


class NetxPolicy:
    """The netx file's numpy reference as a policy: ``predict(obs)`` -> action means."""

    acts_on = "observation"

    def __init__(self, net, observation_config, action_config=None) -> None:
        self.net, self.observation_config = net, observation_config
        self.action_config = action_config  # a residual's base drives beside the network
        self.events: list[np.ndarray] = []

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        means, events = run_netx(self.net, obs)
        self.events.append(events)
        return means, None


class LavaPolicy(NetxPolicy):
    """The same, with the chip layers run by the Lava bridge process."""

    def __init__(self, net, observation_config, action_config, path: Path, copies: int,
                 lava: str) -> None:
        super().__init__(net, observation_config, action_config)
        self.copies = copies
        self.log = path.with_suffix(".bridge.log")
        self.steps = observation_config.max_humans + int(net.meta["delay"]) + len(
            net.layers) + 2
        self.bridge = subprocess.Popen(
            [lava, str(ROOT / "tools/consumers/lava_bridge.py"), str(path), str(copies),
             str(self.steps)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=open(self.log, "w"))  # noqa: SIM115

    def chip(self, stream: np.ndarray) -> list[np.ndarray]:
        """Every chip layer's output ``(B, STEPS, F)`` for the host's stream ``(B, T, F)``."""
        b = len(stream)
        padded = np.zeros((self.copies, *stream.shape[1:]), np.int64)
        padded[:b] = stream
        try:
            send(self.bridge.stdin, padded)
            return [receive(self.bridge.stdout)[:b]
                    for _ in self.net.layers[self.net.host_layers:]]
        except (ValueError, BrokenPipeError) as err:
            log = self.log.read_text().splitlines()[-8:]
            raise RuntimeError("the Lava bridge stopped:\n" + "\n".join(log)) from err

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        net = self.net
        host, n_valid, processed = host_input(net, obs)
        outputs = from_chip(net, self.chip(to_chip(net, host[-1])), host[0].shape[0])
        means, values = decode(net, outputs[-1], n_valid)
        self.events.append(event_counts([*host, *outputs, values], processed))
        return means, None

    def close(self) -> None:
        self.bridge.stdin.close()
        self.bridge.wait(timeout=60)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--scenario", default="circle_crossing")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--n-envs", type=int, default=10)
    parser.add_argument("--lava", default=str(ROOT / ".consumers/lava/bin/python"))
    args = parser.parse_args()
    policy = load_policy(args.model)
    with tempfile.TemporaryDirectory() as tmp:  # the export and the bridge's log
        return run(policy, Path(tmp) / "policy.net", args)


def run(policy, path: Path, args: argparse.Namespace) -> int:
    """Both runs of the loop and their comparison (see the module docstring)."""
    export_netx(policy, path, force=True)
    net = load_netx(path)
    sim = SimConfig(scenario=args.scenario)
    runs = {}
    seen, action = policy.observation_config, getattr(policy, "action_config", None)
    for name, make in (("numpy", lambda: NetxPolicy(net, seen, action)),
                       ("lava", lambda: LavaPolicy(net, seen, action, path, args.n_envs,
                                                   args.lava))):
        driver, start = make(), time.time()
        metrics, episodes = evaluate(driver, sim, args.episodes, args.seed, args.n_envs)
        if isinstance(driver, LavaPolicy):
            driver.close()
        runs[name] = (metrics, episodes, np.concatenate(driver.events))
        print(f"{name}: goal {metrics['goal_rate']:.1f} %, collisions "
              f"{metrics['collision_rate']:.1f} %, DR {metrics['dr_success_mean']:.3f}, "
              f"{time.time() - start:.0f} s")
    (_, a, ev_a), (_, b, ev_b) = runs["numpy"], runs["lava"]
    same = (np.array_equal(a.outcome, b.outcome) and np.array_equal(a.length, b.length)
            and np.array_equal(np.nan_to_num(a.robot_pos), np.nan_to_num(b.robot_pos)))
    events = np.abs(ev_a.sum(0) - ev_b.sum(0)) / np.maximum(ev_a.sum(0), 1)
    print(f"closed loop {policy.spec['algo']} on {args.scenario}: {args.episodes} episodes, "
          f"{len(ev_a)} inferences; outcomes, lengths and paths "
          f"{'identical' if same else 'DIFFER'}; event counts within "
          f"{100 * events.max():.3f} %")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
