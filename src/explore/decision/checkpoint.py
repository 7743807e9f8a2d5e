"""Checkpoints: a torch file of the agent's state_dict plus a JSON sidecar of metadata.

    save_checkpoint(path, agent, extra)  -> path (e.g. run/checkpoint.pt, and run/checkpoint.json)
    load_checkpoint(path, agent)         -> the metadata; the agent continues exactly
    save_policy(path, agent, extra)      -> path: the online network only (kind "policy"), for
                                            evaluating and deploying; it cannot resume training

Writing is atomic and checked: the file goes to a temporary name in the same folder, is
flushed to disk, read back with weights_only=True, and only then renamed over the old one, so
a crash or a bad write never replaces a good checkpoint. The metadata is inside the torch file
too (the sidecar is for people and tools; a crash between the two renames leaves it stale).
Loading uses weights_only=True and refuses, with CheckpointError naming the file, a file it
cannot read and one made for another network, action count, input shape or configuration.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, BinaryIO

import torch

from explore.decision.agent import D3QNAgent

FORMAT = 1


class CheckpointError(ValueError):
    pass


def metadata(agent: D3QNAgent) -> dict[str, Any]:
    return {
        "format": FORMAT,
        "network": agent.cfg.network,
        "n_actions": agent.n_actions,
        "in_shape": list(agent.in_shape),
        "config": agent.cfg.to_dict(),
        "seed": agent.seed,
        "steps": agent.steps,
        "learn_steps": agent.learn_steps,
    }


def _write_atomic(path: Path, write: Callable[[BinaryIO], Any], check: Callable | None) -> None:
    """write(f) to a temporary file beside path, fsync, check(tmp), then rename over path."""
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        with open(tmp, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        if check is not None:
            check(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _check_readable(tmp: Path) -> None:
    try:
        torch.load(tmp, weights_only=True)
    except Exception as e:
        raise CheckpointError(f"{tmp}: written checkpoint does not read back ({e})") from e


def save_checkpoint(
    path: Path | str, agent: D3QNAgent, extra: dict[str, Any] | None = None
) -> Path:
    """Write path (torch) and path.with_suffix('.json'); extra goes into the metadata."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = metadata(agent) | {"saved_unix_s": time.time()} | (extra or {})
    payload = {"meta": json.dumps(meta), "agent": agent.state_dict()}
    _write_atomic(path, lambda f: torch.save(payload, f), _check_readable)
    text = (json.dumps(meta, indent=2) + "\n").encode()
    _write_atomic(path.with_suffix(".json"), lambda f: f.write(text), None)
    return path


def save_policy(path: Path | str, agent: D3QNAgent, extra: dict[str, Any] | None = None) -> Path:
    """Like save_checkpoint with the online network's weights only (no target, optimiser,
    replay or RNG states): a fraction of the size, loadable with resume=False."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = metadata(agent) | {"kind": "policy", "saved_unix_s": time.time()} | (extra or {})
    payload = {"meta": json.dumps(meta), "agent": {"online": agent.online.state_dict()}}
    _write_atomic(path, lambda f: torch.save(payload, f), _check_readable)
    text = (json.dumps(meta, indent=2) + "\n").encode()
    _write_atomic(path.with_suffix(".json"), lambda f: f.write(text), None)
    return path


def checkpoint_overrides(path: Path | str) -> dict[str, Any]:
    """What a host takes from a checkpoint to act with it, as load_agent_config overrides
    (explicit settings of the host go on top): its network; whether it acts only among valid
    (or frontier) actions, since a model trained with masks never learnt the value of the
    others; and for a size-free network the window it learnt with, which must hold the whole
    building from the start (a host may set a larger one at the same metres per pixel).
    CheckpointError if unreadable."""
    try:
        meta = json.loads(torch.load(Path(path), weights_only=True)["meta"])
        saved = meta.get("config") or {}
        actions = saved.get("actions") or {}
        out: dict[str, Any] = {
            "network": str(meta["network"]),
            "actions.mask_invalid": bool(actions.get("mask_invalid", False)),
        }
        # A model that only ever chose frontier targets must keep to them (one that learnt on
        # every target may be run either way), and how its targets are narrowed and ranked
        # comes with it where the checkpoint sets it: a shipped model carries the acting it was
        # evaluated with. Spent goals stay the host's rule.
        for key in ACTING_KEYS:
            if key not in ("mask_invalid", "spent_gain_nat_m2") and actions.get(key):
                out[f"actions.{key}"] = actions[key]
        state = saved.get("state") or {}
        if size_agnostic(out["network"]) and "window_size_m" in state:
            out["state.window_size_m"] = list(state["window_size_m"])
            out["state.input_size_px"] = int(state["input_size_px"])
        return out
    except Exception as e:
        raise CheckpointError(f"{path}: not a readable checkpoint ({type(e).__name__}: {e})") from e


def differences(saved: Any, current: Any, prefix: str = "") -> list[str]:
    """Where two nested mappings differ, one 'dotted.key: saved X, now Y' per leaf."""
    if isinstance(saved, dict) and isinstance(current, dict):
        out = []
        for k in sorted(set(saved) | set(current), key=str):
            out += differences(saved.get(k), current.get(k), f"{prefix}{k}.")
        return out
    return [] if saved == current else [f"{prefix[:-1]}: saved {saved!r}, now {current!r}"]


# What the network's input and output mean: a checkpoint is usable only where these match.
MODEL_CONFIG_KEYS = ("network", "grid", "state", "actions")
# Keys of `actions` that say how a host acts on the Q-values, not what they mean.
ACTING_KEYS = (
    "mask_invalid",
    "spent_gain_nat_m2",
    "frontier_targets_only",
    "frontier_min_size_m",
    "frontier_targets_known",
    "distance_cost_per_m",
    "failed_goal_radius_m",
)
# Keys of `state` that say where the host puts the window, not what a pixel means.
STATE_ACTING_KEYS = ("window_follows_robot",)


def size_agnostic(network: str) -> bool:
    """True for networks whose weights run on any input size (qmap)."""
    from explore.decision.networks import NETWORKS

    return bool(getattr(NETWORKS.get(network), "size_agnostic", False))


def _model_config(cfg: dict[str, Any]) -> dict[str, Any]:
    out = {k: cfg.get(k) for k in MODEL_CONFIG_KEYS}
    if isinstance(out.get("actions"), dict):
        out["actions"] = {k: v for k, v in out["actions"].items() if k not in ACTING_KEYS}
    state = out.get("state")
    if isinstance(state, dict):
        state = {k: v for k, v in state.items() if k not in STATE_ACTING_KEYS}
        out["state"] = state
    if size_agnostic(str(out.get("network"))) and isinstance(state, dict):
        # What the weights learnt is the metric scale of a pixel, not the window's size.
        state = dict(state)
        px, (w, h) = state.pop("input_size_px", None), state.pop("window_size_m", (None, None))
        state["m_per_px"] = [round(w / px, 9), round(h / px, 9)] if px and w and h else None
        out["state"] = state
    return out


def _with_defaults(cfg: dict[str, Any]) -> dict[str, Any]:
    """A saved configuration as this version reads it: fields added since take their defaults
    (a key it no longer knows is left for the comparison to report)."""
    from explore.decision.config import AgentConfig

    try:
        return AgentConfig.from_dict(cfg).to_dict()
    except ValueError:
        return cfg


def _shape_keys(network: str) -> tuple[str, ...]:
    """Metadata that must match besides the model config: sizes only where the weights fix them."""
    return ("network",) if size_agnostic(network) else ("network", "n_actions", "in_shape")


def load_checkpoint(
    path: Path | str, agent: D3QNAgent, resume: bool = True, weights_only: bool = False
) -> dict[str, Any]:
    """Restore agent from path; CheckpointError (naming the file) if unreadable or mismatched.

    resume=True (continuing training) requires the whole configuration to match; False
    (evaluating, deploying) only what fixes the model's input and output (MODEL_CONFIG_KEYS),
    so a trained agent can be scored under other rewards and episode rules. weights_only
    (with resume=False): only the online network, copied into the target too, so a new run
    starts from trained weights with its own replay, counters and RNG (a warm start)."""
    if weights_only and resume:
        raise ValueError("weights_only loads a warm start, not a run to resume")
    path = Path(path)
    try:
        payload = torch.load(path, weights_only=True)
        meta = json.loads(payload["meta"])
        state = payload["agent"]
    except Exception as e:  # any failure to read means the file is not a usable checkpoint
        raise CheckpointError(f"{path}: not a readable checkpoint ({type(e).__name__}: {e})") from e
    if meta.get("format") != FORMAT:
        raise CheckpointError(f"{path}: checkpoint format {meta.get('format')}, expected {FORMAT}")
    policy_only = meta.get("kind") == "policy"
    if policy_only and resume:
        raise CheckpointError(f"{path}: a policy checkpoint (weights only) cannot resume training")
    now = metadata(agent)
    saved_cfg, now_cfg = _with_defaults(meta.get("config") or {}), now["config"]
    if not resume:
        saved_cfg = _model_config(saved_cfg)
        now_cfg = _model_config(now_cfg)
    keys = ("network", "n_actions", "in_shape") if resume else _shape_keys(str(now["network"]))
    diffs = differences(
        {k: meta.get(k) for k in keys} | {"config": saved_cfg},
        {k: now[k] for k in keys} | {"config": now_cfg},
    )
    if diffs:
        raise CheckpointError(f"{path}: checkpoint does not match this agent: " + "; ".join(diffs))
    try:
        # A size-agnostic network on another input size: its weights, not replay of other shapes.
        resized = list(meta.get("in_shape") or []) != list(now["in_shape"])
        if policy_only or weights_only or resized:
            agent.online.load_state_dict(state["online"])
            agent.target.load_state_dict(state["online"])
        else:
            agent.load_state_dict(state)
    except Exception as e:
        raise CheckpointError(f"{path}: checkpoint state does not load ({e})") from e
    return meta
