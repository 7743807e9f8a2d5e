"""The training loop (thesis table 3.1, figure 4.10), the same for every backend.

    run = Run(RunOptions(run_dir=Path("runs/simple"), steps=10000), cfg, backend)
    run.run()          # until `steps` decisions (train) or `episodes` episodes (eval, deploy)

Modes: train (epsilon-greedy, store, learn), eval (greedy, no learning), deploy (greedy, no
learning, one episode that ends when no valid target is left or the known area stops growing;
`explore.nodes.decision` adds what a robot needs around it).

The run folder holds:
  config.json           the agent configuration and run options
  episodes.jsonl        a line per episode: episode, steps, outcome, rho, path length, rotation,
                        S, eta, return, epsilon, loss, wall and sim time
  checkpoint.pt/.json   every `checkpoint_every` episodes and at shutdown
  tb/                   TensorBoard scalars (episode/*, learn/*), x axis = decisions
  episodes/NNNNNN.png   the final map with trajectory and goals every `render_every` episodes

Resume (`resume=True`) loads run_dir/checkpoint.pt (everything the agent needs to continue:
networks, optimiser, replay, counters, RNG states), drops episode lines written after it (a
crash between checkpoints), and continues with the next episode at the saved step count. A
checkpoint that does not load or does not match is refused and left as it is.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from explore.decision import (
    AgentConfig,
    CheckpointError,
    D3QNAgent,
    load_checkpoint,
    save_checkpoint,
    state_shape,
)
from explore.exploration import Backend, Episode, n_actions

MODES = ("train", "eval", "deploy")


class Interrupted(Exception):
    """The backend was asked to stop (ROS shutdown, SIGINT) in the middle of a decision."""


@dataclass
class RunOptions:
    run_dir: Path
    mode: str = "train"  # train | eval | deploy
    steps: int = 10000  # train: stop after this many decisions in total (all sessions)
    episodes: int = 0  # stop after this many episodes in total; 0 = no limit (eval: 1 if 0)
    resume: bool = False  # continue from run_dir/checkpoint.pt
    checkpoint: Path | None = None  # eval/deploy: the trained agent; train: ignored
    checkpoint_every: int = 50  # episodes between checkpoints (and one at the end)
    render_every: int = 50  # episodes between PNGs of the final map; 0 = never
    seed: int = 0
    tensorboard: bool = True
    progress: bool = True  # one line per episode on the console

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, not '{self.mode}'")
        self.run_dir = Path(self.run_dir)


class Run:
    """A training or evaluation run of one agent on one backend; see the module docstring."""

    def __init__(self, options: RunOptions, cfg: AgentConfig, backend: Backend) -> None:
        self.opt = options
        self.cfg = cfg
        self.episode_runner = Episode(cfg, backend)
        self.agent = D3QNAgent(cfg, n_actions(cfg), state_shape(cfg), seed=options.seed)
        self.episode = 0
        self.decisions = 0  # decisions of this process (eval, deploy); training counts agent.steps
        self.run_dir = options.run_dir
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.ckpt_path = self.run_dir / "checkpoint.pt"
        self.log_path = self.run_dir / "episodes.jsonl"
        if options.mode == "train" and options.resume:
            self._resume()
        elif options.mode == "train":
            if self.ckpt_path.exists() or self.log_path.exists():
                raise FileExistsError(
                    f"{self.run_dir} already holds a run: resume it (resume:=true) or choose "
                    "another run_dir"
                )
        elif options.checkpoint is not None:
            load_checkpoint(options.checkpoint, self.agent)
        (self.run_dir / "config.json").write_text(
            json.dumps({"agent": cfg.to_dict(), "run": _plain(asdict(options))}, indent=2) + "\n"
        )
        # Hooks for a host (the ROS node publishes through them): called after each decision
        # with (run, state, action, info) and after each episode with its record.
        self.on_decision: Callable[..., None] | None = None
        self.on_episode: Callable[[dict[str, Any]], None] | None = None
        self.writer = None
        if options.tensorboard:
            from torch.utils.tensorboard import SummaryWriter

            self.writer = SummaryWriter(str(self.run_dir / "tb"), purge_step=self.agent.steps)

    def _resume(self) -> None:
        if not self.ckpt_path.exists():
            raise CheckpointError(f"{self.ckpt_path}: no checkpoint to resume from")
        meta = load_checkpoint(self.ckpt_path, self.agent)
        self.episode = int(meta.get("episode", 0))
        if self.log_path.exists():  # episodes after the checkpoint were not learned from
            kept = [
                line
                for line in self.log_path.read_text().splitlines()
                if line.strip() and json.loads(line)["episode"] <= self.episode
            ]
            self.log_path.write_text("".join(line + "\n" for line in kept))
        print(f"resumed {self.ckpt_path}: episode {self.episode}, {self.agent.steps} decisions")

    @property
    def training(self) -> bool:
        return self.opt.mode == "train"

    def _done(self) -> bool:
        o = self.opt
        if self.training and self.agent.steps >= o.steps:
            return True
        limit = o.episodes or (0 if self.training else 1)
        return bool(limit) and self.episode >= limit

    def run(self) -> dict[str, Any] | None:
        """Episodes until done; a checkpoint at the end and on interruption. The last record."""
        record = None
        try:
            while not self._done():
                record = self.run_episode()
                if self.training and self.episode % self.opt.checkpoint_every == 0:
                    self.save()
        except Interrupted:
            print("interrupted: saving the checkpoint")
        finally:
            if self.training:
                self.save()
            if self.writer is not None:
                self.writer.close()
        return record

    def save(self) -> Path:
        return save_checkpoint(self.ckpt_path, self.agent, {"episode": self.episode})

    def run_episode(self) -> dict[str, Any]:
        ep = self.episode_runner
        wall0 = time.monotonic()
        state = ep.start()
        losses: list[float] = []
        info: dict[str, Any] = {}
        result = None
        while True:
            mask = ep.valid_mask() if self.cfg.actions.mask_invalid else None
            action = self.agent.act(state, mask, greedy=not self.training)
            next_state, result, info = ep.step(action)
            self.decisions += 1
            if self.on_decision is not None:
                self.on_decision(self, state, action, info)
            if self.training:
                self.agent.store(
                    state, action, result.reward, next_state, result.terminated, result.truncated
                )
                stats = self.agent.learn()
                if stats is not None:
                    losses.append(stats["loss"])
                    self._scalars("learn", stats, self.agent.steps)
            state = next_state
            out_of_steps = self.training and self.agent.steps >= self.opt.steps
            if result.terminated or result.truncated or out_of_steps:
                break
        self.episode += 1
        record = {
            "episode": self.episode,
            "steps": ep.t,
            "decisions": self.agent.steps if self.training else self.decisions,
            "outcome": str(result.outcome) if not out_of_steps or result.terminated else "stopped",
            "terminated": result.terminated,
            "truncated": result.truncated,
            "rho": info["rho"],
            "path_length_m": info["path_length_m"],
            "rotation_rad": info["rotation_rad"],
            "path_cost": info["path_cost"],
            "entropy_reduction": info["entropy_reduction"],
            "efficiency": info["efficiency"],
            "return": ep.ret,
            "epsilon": self.agent.epsilon if self.training else 0.0,
            "loss": float(np.mean(losses)) if losses else None,
            "wall_time_s": time.monotonic() - wall0,
            "sim_time_s": info["sim_time_s"],
            "clock_s": ep.obs.sim_time_s,  # backend clock at the end (sim time) [s]
            "unix_s": time.time(),
            "collision": info["collision"],
            "mode": self.opt.mode,
        }
        with open(self.log_path, "a") as f:
            f.write(json.dumps(record) + "\n")
        self._scalars(
            "episode",
            {
                k: record[k]
                for k in ("return", "rho", "path_cost", "efficiency", "steps", "epsilon")
            },
            self.agent.steps if self.training else self.episode,
        )
        if self.opt.render_every and self.episode % self.opt.render_every == 0:
            self.render(self.run_dir / "episodes" / f"{self.episode:06d}.png")
        if self.on_episode is not None:
            self.on_episode(record)
        if self.opt.progress:
            print(_progress_line(record, self.opt), flush=True)
        return record

    def render(self, path: Path) -> None:
        from explore.render import render_episode

        ep = self.episode_runner
        render_episode(
            path,
            ep.obs.map,
            ep.trajectory,
            ep.goals,
            self.cfg.grid.occupied_threshold,
            title=f"episode {self.episode}",
        )

    def _scalars(self, prefix: str, values: dict[str, Any], step: int) -> None:
        if self.writer is None:
            return
        for k, v in values.items():
            if isinstance(v, (int, float)) and v is not None and math.isfinite(v):
                self.writer.add_scalar(f"{prefix}/{k}", v, step)


def _progress_line(r: dict[str, Any], opt: RunOptions) -> str:
    rho = "  -  " if r["rho"] is None else f"{r['rho']:.3f}"
    loss = "   -   " if r["loss"] is None else f"{r['loss']:.4f}"
    total = f"/{opt.steps}" if opt.mode == "train" else ""
    return (
        f"[{opt.mode}] episode {r['episode']:5d} decisions {r['decisions']:6d}{total} "
        f"steps {r['steps']:3d} return {r['return']:7.3f} rho {rho} S {r['path_cost']:6.2f} "
        f"eps {r['epsilon']:.3f} loss {loss} {r['outcome']:<16s} {r['wall_time_s']:6.1f} s"
    )


def _plain(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, Path):
        return str(v)
    return v
