"""Rewards (thesis 3.3.3, eq. 3.5-3.12) and the metrics of thesis 4.3.2.

Map entropy (eq. 3.5-3.6, with p = value / 100 for known cells and 0.5 for unknown, as
DESIGN.md fixes it) is summed over cells and multiplied by the cell area, in nat m^2, so its
value does not depend on the SLAM resolution. The per-cell term is the Shannon entropy of the
cell, -p ln p - (1-p) ln(1-p), by default (reward.cell_entropy: shannon), or the thesis's
literal -p ln p (thesis).

Entropy reduction is computed as the information gained, the sum over known cells of
h(0.5) - h(p): for two grids of the same area it equals H(before) - H(after) exactly, and it
stays right when the SLAM grid grows between the two (new unknown cells add nothing).

Rewards: entropy, eq. 3.8: r = alpha (dH - beta S); known points, eq. 3.9:
r = dp T^2 / (gamma pi R^2 + 2 pi R S); S = k1 L + k2 R_turn (eq. 3.7). Heuristics: -1 for a
target in unknown or in an obstacle (eq. 3.10), for a navigation failure, a collision or not
moving (eq. 3.11); +1 when rho exceeds the completion ratio (eq. 3.12). `step_reward` applies
them in this order: invalid target, completion (a map finished on a failing move still counts
as finished), navigation failure or collision, not moving, else the selected reward. The step
limit truncates (time limit, bootstrapped); every other end terminates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from explore.decision.config import AgentConfig


class Outcome(StrEnum):
    MOVED = "moved"  # an ordinary step
    TARGET_UNKNOWN = "target_unknown"  # eq. 3.10
    TARGET_OBSTACLE = "target_obstacle"  # eq. 3.10
    NAV_FAILED = "nav_failed"  # eq. 3.11
    COLLISION = "collision"  # eq. 3.11
    NOT_MOVING = "not_moving"  # eq. 3.11
    COMPLETED = "completed"  # eq. 3.12


FAILURES = {
    Outcome.TARGET_UNKNOWN,
    Outcome.TARGET_OBSTACLE,
    Outcome.NAV_FAILED,
    Outcome.COLLISION,
    Outcome.NOT_MOVING,
}


def cell_entropy(p: np.ndarray, form: str = "shannon") -> np.ndarray:
    """Entropy of cells with occupancy probability p [nat]; 0 ln 0 = 0."""
    p = np.asarray(p, np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = -np.where(p > 0, p * np.log(p), 0.0)
        if form == "shannon":
            h -= np.where(p < 1, (1 - p) * np.log(1 - p), 0.0)
        elif form != "thesis":
            raise ValueError(f"reward.cell_entropy: unknown form '{form}' (shannon, thesis)")
    return h


def _probabilities(grid: np.ndarray) -> np.ndarray:
    return np.where(grid < 0, 0.5, grid.astype(np.float64) / 100.0)


def map_entropy(grid: np.ndarray, resolution_m: float, form: str = "shannon") -> float:
    """H(m) of eq. 3.5 over the grid's cells, times the cell area [nat m^2]."""
    return float(cell_entropy(_probabilities(grid), form).sum() * resolution_m**2)


def map_information(grid: np.ndarray, resolution_m: float, form: str = "shannon") -> float:
    """Entropy removed from an all-unknown map of any area holding the grid [nat m^2]."""
    known = grid >= 0
    h0 = float(cell_entropy(np.array(0.5), form))
    gained = h0 * known.sum() - cell_entropy(grid[known] / 100.0, form).sum()
    return float(gained * resolution_m**2)


def entropy_reduction(
    before: np.ndarray, after: np.ndarray, resolution_m: float, form: str = "shannon"
) -> float:
    """H(before) - H(after) over a common area [nat m^2]; the grids may differ in extent."""
    return map_information(after, resolution_m, form) - map_information(before, resolution_m, form)


def known_cells(grid: np.ndarray) -> int:
    """p of eq. 3.9: cells that are not unknown."""
    return int(np.count_nonzero(grid >= 0))


def free_cells(grid: np.ndarray, occupied_threshold: int) -> int:
    return int(np.count_nonzero((grid >= 0) & (grid < occupied_threshold)))


def path_cost(cfg: AgentConfig, length_m: float, rotation_rad: float) -> float:
    """S = k1 L + k2 R (eq. 3.7); rotation is the total absolute angle turned."""
    return cfg.reward.k1 * length_m + cfg.reward.k2 * abs(rotation_rad)


def entropy_reward(cfg: AgentConfig, d_entropy: float, cost: float) -> float:
    """r = alpha (H(m_{t-1}) - H(m_t) - beta S), eq. 3.8."""
    r = cfg.reward
    return r.entropy_alpha * (d_entropy - r.entropy_beta * cost)


def known_points_reward(cfg: AgentConfig, d_known: int, resolution_m: float, cost: float) -> float:
    """r = (p_t - p_{t-1}) T^2 / (gamma pi R^2 + 2 pi R S), eq. 3.9."""
    r = cfg.reward
    radius = r.lidar_range_m
    return (
        d_known
        * resolution_m**2
        / (r.known_points_gamma * math.pi * radius**2 + 2 * math.pi * radius * cost)
    )


def exploration_rate(
    grid: np.ndarray, resolution_m: float, truth_free_area_m2: float, occupied_threshold: int
) -> float:
    """rho = known free area / ground-truth free area, at most 1 (SLAM can overshoot)."""
    if truth_free_area_m2 <= 0:
        raise ValueError("ground-truth free area must be positive")
    area = free_cells(grid, occupied_threshold) * resolution_m**2
    return min(1.0, area / truth_free_area_m2)


def efficiency(total_entropy_reduction: float, total_path_cost: float) -> float:
    """eta = entropy reduction / path cost (eq. 4.2); 0 when the robot did not move."""
    return total_entropy_reduction / total_path_cost if total_path_cost > 0 else 0.0


@dataclass
class StepResult:
    reward: float
    terminated: bool  # the episode ended by the agent's doing: no bootstrap
    truncated: bool  # the step limit: bootstrap from s'
    outcome: Outcome
    entropy_reduction: float  # [nat m^2]
    known_gain: int  # cells
    path_cost: float  # S of this step
    length_m: float = 0.0  # distance driven in this step [m]


def step_reward(
    cfg: AgentConfig,
    before: np.ndarray,
    after: np.ndarray,
    resolution_m: float,
    *,
    target: str,
    nav: str,
    length_m: float,
    rotation_rad: float,
    rho: float | None,
    completion_ratio: float,
    step: int,
    step_limit: int,
) -> StepResult:
    """The reward and episode end of one decision (see the module docstring for the order).

    target: "valid", "unknown" or "obstacle" (ActionSpace.classify before navigating; for an
    invalid target the robot is not sent and before is after). nav: "succeeded", "failed" or
    "collision". length_m, rotation_rad: path travelled and total angle turned. rho: the
    exploration rate after the step, None without ground truth (deployment: never completes).
    step: 0-based index of this decision in its episode; step + 1 >= step_limit truncates.
    """
    rc = cfg.reward
    d_h = entropy_reduction(before, after, resolution_m, rc.cell_entropy)
    d_known = known_cells(after) - known_cells(before)
    cost = path_cost(cfg, length_m, rotation_rad)
    if target == "unknown":
        outcome = Outcome.TARGET_UNKNOWN
    elif target == "obstacle":
        outcome = Outcome.TARGET_OBSTACLE
    elif target != "valid":
        raise ValueError(f"target must be valid, unknown or obstacle, not '{target}'")
    elif rho is not None and rho > completion_ratio:
        outcome = Outcome.COMPLETED
    elif nav == "failed":
        outcome = Outcome.NAV_FAILED
    elif nav == "collision":
        outcome = Outcome.COLLISION
    elif nav != "succeeded":
        raise ValueError(f"nav must be succeeded, failed or collision, not '{nav}'")
    elif length_m < rc.min_motion_m:
        outcome = Outcome.NOT_MOVING
    else:
        outcome = Outcome.MOVED

    if outcome in FAILURES:
        reward, terminated = rc.failure_reward, rc.end_on_failure
    elif outcome is Outcome.COMPLETED:
        reward, terminated = rc.completion_reward, True
    elif rc.kind == "entropy":
        reward, terminated = entropy_reward(cfg, d_h, cost), False
    elif rc.kind == "known_points":
        reward, terminated = known_points_reward(cfg, d_known, resolution_m, cost), False
    else:
        raise ValueError(f"reward.kind: unknown '{rc.kind}' (entropy, known_points)")
    truncated = not terminated and step + 1 >= step_limit
    return StepResult(float(reward), terminated, truncated, outcome, d_h, d_known, cost, length_m)
