"""D3QN-PER: dueling double DQN with proportional prioritized replay (thesis 3.3.1, table 3.1).

- act: epsilon-greedy over the online net's Q; epsilon falls linearly from epsilon_start to
  epsilon_final over num_training stored steps (eq. 3.13, in closed form). With a mask, only
  valid actions are drawn or argmaxed (an all-false mask is ignored).
- learn: one gradient step on a PER batch. Target (eq. 3.15, Double DQN): the online net picks
  a' = argmax Q(s', a'; theta), the target net evaluates it, y = r + gamma_t (1 - terminated)
  Q(s', a'; theta^-). Only termination stops the bootstrap: a step-limit truncation keeps it,
  since the state after a time limit still has a future. gamma_t = gamma per decision, or with
  learner.discount_length_m > 0 gamma^(1 + L / discount_length_m) for a step that drove L m.
  Loss: IS-weighted squared TD error (eq. 3.15's MSE) or Huber, then gradient-norm clipping,
  new priorities |delta|, and a target copy every update_steps learn steps. beta rises
  linearly from beta_init to 1 (eq. 3.14). The target argmax is not masked (the thesis learns
  low values for invalid actions instead).
- state_dict holds everything needed to continue exactly: both nets, the optimiser, the replay
  buffer, counters (which fix epsilon and beta) and the RNG states (the agent's own and the
  global python, numpy and torch ones).
"""

from __future__ import annotations

import copy
import random
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from explore.decision.config import AgentConfig
from explore.decision.networks import make_network
from explore.decision.replay import PrioritizedReplay


def linear_schedule(start: float, final: float, step: int, n_steps: int) -> float:
    """start + (final - start) min(1, step / n_steps): eq. 3.13 and 3.14 after step steps."""
    if n_steps <= 0:
        return final
    return start + (final - start) * min(1.0, step / n_steps)


def double_dqn_target(
    q_next_online: torch.Tensor,
    q_next_target: torch.Tensor,
    rewards: torch.Tensor,
    terminated: torch.Tensor,
    gamma: float | torch.Tensor,
) -> torch.Tensor:
    """y = r + gamma (1 - terminated) Q_target(s', argmax_a' Q_online(s', a')), eq. 3.15;
    gamma a scalar or one per sample."""
    a_next = q_next_online.argmax(dim=1, keepdim=True)
    q_next = q_next_target.gather(1, a_next).squeeze(1)
    return rewards + gamma * (1.0 - terminated) * q_next


class D3QNAgent:
    """The learner; see the module docstring. States are uint8 arrays of in_shape."""

    def __init__(
        self,
        cfg: AgentConfig,
        n_actions: int,
        in_shape: tuple[int, int, int],
        seed: int | None = None,
    ) -> None:
        self.cfg = cfg
        self.n_actions = n_actions
        self.in_shape = tuple(in_shape)
        self.seed = cfg.seed if seed is None else seed
        lc = cfg.learner
        with torch.random.fork_rng(devices=[]):  # seeded init without touching the global RNG
            torch.manual_seed(self.seed)
            self.online = make_network(cfg.network, self.in_shape, n_actions)
        self.target = copy.deepcopy(self.online).requires_grad_(False)
        self.optimizer = torch.optim.Adam(self.online.parameters(), lr=lc.lr)
        self.replay = PrioritizedReplay(
            lc.replay_size, self.in_shape, lc.per_alpha, lc.per_eps, seed=self.seed + 1
        )
        self.rng = np.random.default_rng(self.seed)
        self.steps = 0  # transitions stored: the clock of epsilon and beta
        self.learn_steps = 0

    @property
    def epsilon(self) -> float:
        lc = self.cfg.learner
        return linear_schedule(lc.epsilon_start, lc.epsilon_final, self.steps, lc.num_training)

    @property
    def beta(self) -> float:
        lc = self.cfg.learner
        return linear_schedule(lc.per_beta_init, 1.0, self.steps, lc.num_training)

    @torch.no_grad()
    def q_values(self, state: np.ndarray) -> np.ndarray:
        """Q(s, .) of the online net, float32 [n_actions]."""
        return self.online(torch.from_numpy(np.ascontiguousarray(state))[None])[0].numpy()

    def act(
        self,
        state: np.ndarray,
        mask: np.ndarray | None = None,
        greedy: bool = False,
        bias: np.ndarray | None = None,
    ) -> int:
        """An action index: epsilon-greedy, or greedy; only where mask is True if given. bias
        (float [n_actions], finite) is added to Q for the greedy choice only (a host's cost
        of reaching each target, see ActionConfig.distance_cost_per_m); learning never sees it."""
        if mask is not None and not mask.any():
            mask = None
        if not greedy and self.rng.random() < self.epsilon:
            if mask is None:
                return int(self.rng.integers(self.n_actions))
            return int(self.rng.choice(np.flatnonzero(mask)))
        q = self.q_values(state)
        if bias is not None:
            q = q + bias
        if mask is not None:
            q = np.where(mask, q, -np.inf)
        return int(np.argmax(q))

    def store(
        self,
        state: np.ndarray,
        action: int,
        reward: float,
        next_state: np.ndarray,
        terminated: bool,
        truncated: bool,
        length_m: float = 0.0,
    ) -> None:
        """Add a transition to the replay buffer (at max priority) and advance the clock.
        length_m: distance the step drove [m], for the semi-MDP discount."""
        self.replay.add(
            state, action, reward, next_state, terminated, truncated, self.discount_steps(length_m)
        )
        self.steps += 1

    def discount_steps(self, length_m: float) -> float:
        """The exponent of gamma for a step that drove length_m: 1 per decision, plus
        length_m / discount_length_m when that is set."""
        ell = self.cfg.learner.discount_length_m
        return 1.0 + max(0.0, length_m) / ell if ell > 0.0 else 1.0

    def learn(self) -> dict[str, float] | None:
        """One gradient step if it is time (learning_starts, learn_every); its figures or None."""
        lc = self.cfg.learner
        if len(self.replay) < max(lc.learning_starts, 1) or self.steps % lc.learn_every:
            return None
        batch = self.replay.sample(lc.batch_size, self.beta)
        s = torch.from_numpy(batch.states)
        s2 = torch.from_numpy(batch.next_states)
        a = torch.from_numpy(batch.actions)
        r = torch.from_numpy(batch.rewards).float()
        term = torch.from_numpy(batch.terminated).float()
        w = torch.from_numpy(batch.weights).float()
        gamma = lc.gamma ** torch.from_numpy(batch.discount_steps).float()

        q = self.online(s).gather(1, a[:, None]).squeeze(1)
        with torch.no_grad():
            y = double_dqn_target(self.online(s2), self.target(s2), r, term, gamma)
        td = y - q
        if lc.loss == "mse":
            per_sample = td.pow(2)
        elif lc.loss == "huber":
            per_sample = F.smooth_l1_loss(q, y, reduction="none")
        else:
            raise ValueError(f"learner.loss: unknown '{lc.loss}' (mse, huber)")
        loss = (w * per_sample).mean()

        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        max_norm = lc.grad_clip_norm if lc.grad_clip_norm > 0 else float("inf")
        grad_norm = torch.nn.utils.clip_grad_norm_(self.online.parameters(), max_norm)
        self.optimizer.step()

        td_abs = td.detach().abs().numpy()
        self.replay.update_priorities(batch.indices, td_abs)
        self.learn_steps += 1
        if self.learn_steps % lc.update_steps == 0:
            self.target.load_state_dict(self.online.state_dict())
        return {
            "loss": loss.item(),
            "td_abs_mean": float(td_abs.mean()),
            "q_mean": float(q.detach().mean()),
            "grad_norm": float(grad_norm),
            "epsilon": self.epsilon,
            "beta": self.beta,
            "learn_steps": self.learn_steps,
        }

    # -- checkpoints: explore.decision.checkpoint writes and checks these ----------------------

    def state_dict(self) -> dict[str, Any]:
        np_state = np.random.get_state(legacy=False)
        np_state["state"]["key"] = np_state["state"]["key"].tolist()  # weights_only: no ndarrays
        return {
            "online": self.online.state_dict(),
            "target": self.target.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "replay": self.replay.state_dict(),
            "steps": self.steps,
            "learn_steps": self.learn_steps,
            "rng": self.rng.bit_generator.state,
            "python_rng": random.getstate(),
            "numpy_rng": np_state,
            "torch_rng": torch.get_rng_state(),
        }

    def load_state_dict(self, d: dict[str, Any]) -> None:
        self.online.load_state_dict(d["online"])
        self.target.load_state_dict(d["target"])
        self.optimizer.load_state_dict(d["optimizer"])
        self.replay.load_state_dict(d["replay"])
        self.steps, self.learn_steps = int(d["steps"]), int(d["learn_steps"])
        self.rng.bit_generator.state = d["rng"]
        random.setstate(d["python_rng"])
        np_state = copy.deepcopy(d["numpy_rng"])
        np_state["state"]["key"] = np.array(np_state["state"]["key"], np.uint32)
        np.random.set_state(np_state)
        torch.set_rng_state(d["torch_rng"])
