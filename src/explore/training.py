"""The training loop (thesis table 3.1, figure 4.10), the same for every backend.

    run = Run(RunOptions(run_dir=Path("runs/simple"), steps=10000), cfg, backend)
    run.run()          # until `steps` decisions (train) or `episodes` episodes (eval, deploy)

Modes: train (epsilon-greedy, store, learn), eval (greedy, no learning), deploy (greedy, no
learning, no ground truth: done by the map alone, explore.deploy.MapCompletion; the map is
saved in map_server format after every decision; optionally back to the start pose at the end).

The run folder holds:
  config.json           the agent configuration and run options
  episodes.jsonl        a line per episode: episode, steps, outcome, rho, path length, rotation,
                        S, eta, return, epsilon, loss, wall and sim time
  checkpoint.pt/.json   every `checkpoint_every` episodes and at shutdown
  tb/                   TensorBoard scalars (episode/*, learn/*), x axis = decisions
  episodes/NNNNNN.png   the final map with trajectory and goals every `render_every` episodes
  map.pgm/.yaml/.png    deploy: the map so far (map_server format), rewritten every decision
  map_final.png         deploy: the final map with trajectory and goals

Resume (`resume=True`) loads run_dir/checkpoint.pt (everything the agent needs to continue:
networks, optimiser, replay, counters, RNG states), drops episode lines written after it (a
crash between checkpoints), and continues with the next episode at the saved step count. A
checkpoint that does not load or does not match is refused and left as it is.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from dataclasses import asdict, dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from explore.decision import (
    AgentConfig,
    CheckpointError,
    D3QNAgent,
    StepResult,
    differences,
    load_checkpoint,
    save_checkpoint,
    state_shape,
)
from explore.deploy import CompletionOptions, MapCompletion
from explore.exploration import Backend, Episode, n_actions
from explore.map_io import save_map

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
    init_from: Path | None = None  # train, new run: start from this checkpoint's weights
    checkpoint_every: int = 50  # episodes between checkpoints (and one at the end)
    render_every: int = 50  # episodes between PNGs of the final map; 0 = never
    seed: int = 0
    tensorboard: bool = True
    progress: bool = True  # one line per episode on the console
    wall_time_s: float = 0.0  # stop (with a checkpoint) after this much wall time; 0 = none [s]
    return_to_start: bool = False  # deploy: drive back to the episode's start pose when done
    completion: CompletionOptions = field(default_factory=CompletionOptions)  # deploy
    # What the host built its backends from (backend, worlds, start mode, the options it
    # resolved), as plain JSON values; recorded in config.json,
    # and a resume refuses a run recorded with different ones. Empty: not recorded or checked.
    environment: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, not '{self.mode}'")
        self.run_dir = Path(self.run_dir)


@dataclass
class _Slot:
    """One backend's episode in progress."""

    episode: Episode
    state: np.ndarray | None = None
    losses: list[float] = field(default_factory=list)
    wall0: float = 0.0


class Run:
    """A training or evaluation run of one agent on one or more backends (see run())."""

    def __init__(
        self,
        options: RunOptions,
        cfg: AgentConfig,
        backends: Backend | Sequence[Backend],
        policy: Any = None,
    ) -> None:
        """policy: a baseline of explore.policies (goal/feedback/reset) that acts instead of
        the agent (eval and deploy only, one backend); None: the D3QN agent."""
        self.opt = options
        self.cfg = cfg
        if not isinstance(backends, (list, tuple)):
            backends = [backends]
        if policy is not None and (options.mode == "train" or len(backends) != 1):
            raise ValueError("a baseline policy runs in eval or deploy mode on one backend")
        self.policy = policy
        self.slots = [_Slot(Episode(cfg, b)) for b in backends]
        self.started = 0  # episodes started by this process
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
            if options.init_from is not None:
                load_checkpoint(options.init_from, self.agent, resume=False, weights_only=True)
        elif options.checkpoint is not None:
            load_checkpoint(options.checkpoint, self.agent, resume=False)
        if options.mode != "train" and self.log_path.exists():
            # A restarted eval or deploy process (a respawned node) numbers on.
            self.episode = sum(1 for line in self.log_path.read_text().splitlines() if line.strip())
        self.completion = MapCompletion(options.completion) if options.mode == "deploy" else None
        (self.run_dir / "config.json").write_text(
            json.dumps({"agent": cfg.to_dict(), "run": _plain(asdict(options))}, indent=2) + "\n"
        )
        # Hooks for a host (the ROS node publishes through them): called after each decision
        # with (run, episode, state, action, info) and after each episode with its record.
        self.on_decision: Callable[..., None] | None = None
        self.on_episode: Callable[[dict[str, Any]], None] | None = None
        self.writer = None
        if options.tensorboard:
            from torch.utils.tensorboard import SummaryWriter

            self.writer = SummaryWriter(str(self.run_dir / "tb"), purge_step=self.agent.steps)

    def _resume(self) -> None:
        if not self.ckpt_path.exists():
            raise CheckpointError(f"{self.ckpt_path}: no checkpoint to resume from")
        self._check_environment()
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

    def _check_environment(self) -> None:
        """A resumed run must learn in the environment it learnt in so far: the agent's
        configuration is checked with the checkpoint, the backends' here (config.json). A host
        that records none keeps the run's record, so a later resume is still checked."""
        saved_path = self.run_dir / "config.json"
        if not saved_path.exists():
            return
        try:
            saved = json.loads(saved_path.read_text())["run"].get("environment") or {}
        except (ValueError, KeyError, TypeError, AttributeError) as e:
            raise CheckpointError(f"{saved_path}: unreadable ({e})") from e
        if not self.opt.environment:
            self.opt.environment = saved
            return
        current = json.loads(json.dumps(_plain(self.opt.environment)))
        # Fields the code gained since the run was recorded are not differences of the run.
        diffs = differences(saved, _restricted(current, saved)) if saved else []
        if diffs:
            raise CheckpointError(
                f"{self.run_dir} was trained in another environment than this resume would"
                f" continue it in: {'; '.join(diffs)}. Resume with the same backend, worlds,"
                " --nav_set and config files, or start a new run_dir with --init_from"
                f" {self.ckpt_path}"
            )

    @property
    def training(self) -> bool:
        return self.opt.mode == "train"

    def run(self) -> dict[str, Any] | None:
        """Episodes until done; a checkpoint at the end and on interruption. The last record.

        Each backend runs its own episode; its decisions (the backend's navigation, and the
        state encoding) run on a worker thread while this thread picks actions and learns, so
        several backends step in parallel with the learner. With one backend it is the plain
        sequential loop of thesis table 3.1.
        """
        self.last_record = None
        self.run_start_s = time.monotonic()
        try:
            with ThreadPoolExecutor(max_workers=len(self.slots)) as pool:
                self._pool, self._pending = pool, {}
                for slot in self.slots:
                    if self._can_start():
                        self._submit(slot, None)
                while self._pending:
                    done, _ = wait(self._pending, return_when=FIRST_COMPLETED)
                    for future in done:
                        self._on_done(*self._pending.pop(future), future.result())
        except Interrupted:
            print("interrupted: saving the checkpoint" if self.training else "interrupted")
        finally:
            if self.training:
                self.save()
            if self.completion is not None:
                for slot in self.slots:
                    self.save_map(slot.episode)
            if self.writer is not None:
                self.writer.close()
        return self.last_record

    def _in_flight(self) -> int:
        return sum(1 for _, action in self._pending.values() if action is not None)

    def _can_decide(self) -> bool:
        if self.opt.wall_time_s and time.monotonic() - self.run_start_s > self.opt.wall_time_s:
            return False  # the recipe's budget: stop here, checkpoint, resume later
        return not self.training or self.agent.steps + self._in_flight() < self.opt.steps

    def _can_start(self) -> bool:
        limit = self.opt.episodes or (0 if self.training else 1)
        return self._can_decide() and not (limit and self.started >= limit)

    def _submit(self, slot: _Slot, action: int | None) -> None:
        """Start slot's next episode (action None) or its next decision on a worker thread."""
        if action is None:
            self.started += 1
            slot.wall0, slot.losses = time.monotonic(), []
            if self.policy is not None:
                self.policy.reset()
            fn = slot.episode.start
        elif isinstance(action, tuple):  # a baseline's goal (x, y, yaw)
            fn = partial(slot.episode.step_to, action)
        else:
            fn = partial(slot.episode.step, action)
        self._pending[self._pool.submit(fn)] = (slot, action)

    def _act(self, slot: _Slot) -> int | tuple | None:
        """The agent's action index, or a baseline's goal (None: the baseline is done)."""
        if self.policy is not None:
            return self.policy.goal(slot.episode)
        # Deployed, a decision is never spent on a goal in a wall or beyond the map; acting
        # greedily, never on a spent goal (see ActionConfig.spent_gain_nat_m2).
        valid_only = self.cfg.actions.mask_invalid or self.opt.mode == "deploy"
        exploring = self.training and not valid_only  # epsilon-greedy over every action
        mask = None if exploring else slot.episode.acting_mask(valid_only)
        bias = None if exploring else slot.episode.acting_bias(self.cfg.actions.distance_cost_per_m)
        return self.agent.act(slot.state, mask, greedy=not self.training, bias=bias)

    def _decide(self, slot: _Slot) -> None:
        action = self._act(slot)
        if action is not None:
            self._submit(slot, action)
            return
        self.last_record = self._finish_episode(slot, None, slot.episode.metrics(), False)
        if self._can_start():
            self._submit(slot, None)

    def _on_done(self, slot: _Slot, action: int | tuple | None, out: Any) -> None:
        if action is None:  # a new episode's first state
            slot.state = out
            if self.completion is not None:
                self.completion.reset()
                self.save_map(slot.episode)
                done = self.completion.update(slot.episode)
                if done is not None:
                    self.last_record = self._finish_episode(
                        slot, None, slot.episode.metrics(), False, outcome=done
                    )
                    if self._can_start():
                        self._submit(slot, None)
                    return
            self._decide(slot)
            return
        next_state, result, info = out
        self.decisions += 1
        if self.policy is not None:
            self.policy.feedback(action, info)
        if self.on_decision is not None:
            self.on_decision(self, slot.episode, slot.state, action, info)
        if self.training:
            self.agent.store(
                slot.state,
                action,
                result.reward,
                next_state,
                result.terminated,
                result.truncated,
                result.length_m,
            )
            stats = self.agent.learn()
            if stats is not None:
                slot.losses.append(stats["loss"])
                self._scalars("learn", stats, self.agent.steps)
        slot.state = next_state
        ended = result.terminated or result.truncated
        done = None
        if self.completion is not None:
            # A robot explores on after a failed goal or a bump (the training episode's
            # failure rules); the map says when it is done, or the step limit.
            ended = result.truncated
            self.save_map(slot.episode)
            done = "step_limit" if ended else self.completion.update(slot.episode, info)
        if not ended and done is None and self._can_decide():
            self._decide(slot)
            return
        self.last_record = self._finish_episode(
            slot, result, info, stopped=not ended and done is None, outcome=done
        )
        if self.training and self.episode % self.opt.checkpoint_every == 0:
            self.save()
        if self._can_start():
            self._submit(slot, None)

    def save(self) -> Path:
        return save_checkpoint(self.ckpt_path, self.agent, {"episode": self.episode})

    def save_map(self, ep: Episode) -> None:
        """Deploy: the episode's map so far as run_dir/map.pgm, .yaml and .png."""
        if ep.obs is not None:
            save_map(ep.obs.map, self.run_dir / "map")

    def _finish_episode(
        self,
        slot: _Slot,
        result: StepResult | None,
        info: dict[str, Any],
        stopped: bool,
        outcome: str | None = None,
    ) -> dict[str, Any]:
        """Log an ended episode. result None: the baseline policy had nothing left to do.
        outcome: why a deployed episode is done (explore.deploy), if it is."""
        ep = slot.episode
        self.episode += 1
        if outcome is not None:
            terminated, truncated = True, False
        elif result is None:
            outcome, terminated, truncated = "policy_done", True, False
        else:
            outcome = "stopped" if stopped else str(result.outcome)
            terminated, truncated = result.terminated, result.truncated
        returned = None
        if self.opt.mode == "deploy":
            self.render(ep, self.run_dir / "map_final.png")
            if self.opt.return_to_start and not stopped:
                nav, _ = ep.backend.navigate(ep.start_pose)
                returned = nav.status
        record = {
            "episode": self.episode,
            "steps": ep.t,
            "decisions": self.agent.steps if self.training else self.decisions,
            "outcome": outcome,
            "terminated": terminated,
            "truncated": truncated,
            "rho": info["rho"],
            "path_length_m": info["path_length_m"],
            "rotation_rad": info["rotation_rad"],
            "path_cost": info["path_cost"],
            "entropy_reduction": info["entropy_reduction"],
            "efficiency": info["efficiency"],
            "return": ep.ret,
            "epsilon": self.agent.epsilon if self.training else 0.0,
            "loss": float(np.mean(slot.losses)) if slot.losses else None,
            "wall_time_s": time.monotonic() - slot.wall0,
            "sim_time_s": info["sim_time_s"],
            "clock_s": ep.obs.sim_time_s,  # backend clock at the end (sim time) [s]
            "unix_s": time.time(),
            "collision": info.get("collision", False),
            "world": ep.backend.world_name,
            "mode": self.opt.mode,
        }
        if returned is not None:
            record["returned_to_start"] = returned
        with open(self.log_path, "a") as f:
            f.write(json.dumps(record) + "\n")
        scalars = ("return", "rho", "path_cost", "efficiency", "steps", "epsilon")
        self._scalars(
            "episode",
            {k: record[k] for k in scalars},
            self.agent.steps if self.training else self.episode,
        )
        if self.opt.render_every and self.episode % self.opt.render_every == 0:
            self.render(ep, self.run_dir / "episodes" / f"{self.episode:06d}.png")
        if self.on_episode is not None:
            self.on_episode(record)
        if self.opt.progress:
            print(_progress_line(record, self.opt), flush=True)
        return record

    def render(self, ep: Episode, path: Path) -> None:
        from explore.render import render_episode

        render_episode(
            path,
            ep.obs.map,
            ep.trajectory,
            ep.goals,
            title=f"episode {self.episode}",
        )

    def _scalars(self, prefix: str, values: dict[str, Any], step: int) -> None:
        if self.writer is None:
            return
        for k, v in values.items():
            if isinstance(v, (int, float)) and math.isfinite(v):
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


def _restricted(current: Any, saved: Any) -> Any:
    """current with only the mapping keys that saved has (recursively)."""
    if isinstance(current, dict) and isinstance(saved, dict):
        return {k: _restricted(v, saved[k]) for k, v in current.items() if k in saved}
    return current


def _plain(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, Path):
        return str(v)
    return v
