"""Proportional prioritized experience replay (Schaul et al. 2016; thesis 2.4, 3.3.1, table 3.5).

- Priorities p_i = (|delta_i| + eps_PER)^alpha live in a two-level sum tree: leaf blocks of 64
  priorities under one level of block sums. Sampling draws one target per stratum of the total
  (stratified, as in Schaul et al. appendix B.2.1), finds the block by a prefix sum over the
  block sums and the leaf by a prefix sum inside the block. A binary sum tree needs 17 dependent
  levels for 100k transitions, each a few numpy calls; here it is two, so the tree costs less
  than copying the batch. Every sum is recomputed from the leaves, so nothing drifts.
- New transitions enter at the largest priority seen so far (1 at the start: table 3.1, p_1 = 1).
- IS weights w_i = (N P(i))^-beta / max_j w_j, the max taken over the sampled batch (table 3.1,
  Schaul et al. algorithm 1), which reduces to (p_i / min_batch p)^-beta.
- States are stored once, as uint8, in a ring of state slots: a transition (s, a, r, s') keeps
  only the slot of s, and s' is always the next slot. Consecutive transitions of an episode
  share their state (s' of one is s of the next), so an episode of T steps stores T + 1 states,
  and a batch is one gather of 32 adjacent (s, s') slot pairs. Slot, action, reward, terminated
  and the discount exponent share one int64 row per transition (the last three as float64
  bits): one more gather.

Speed (tools/bench_per.py, 100k transitions of (3, 64, 64)): copying the 32 pairs (768 KiB from
a 1.2 GB store) takes ~90 us of the ~130 us per sample + update, at the machine's memory
bandwidth; the rest is ~25 numpy calls, each costlier once that copy has evicted the caches,
which is why the tree keeps the calls few (and uses numpy, not torch, whose calls suffer more).

`sample` returns views into a batch buffer that the next `sample` overwrites.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

_SHIFT = 6
_BLOCK = 1 << _SHIFT  # leaves per block: ~sqrt(N / batch) for N = 100k, batch 32, balances levels


class SumTree:
    """Sum tree of non-negative priorities, two levels: blocks of 64 leaves and their sums."""

    def __init__(self, capacity: int) -> None:
        self.capacity = capacity
        self.n_blocks = -(-capacity // _BLOCK)
        self.leaves = np.zeros((self.n_blocks, _BLOCK))  # padding leaves stay 0
        self.flat = self.leaves.reshape(-1)
        self.block_sums = np.zeros(self.n_blocks)
        self._prefix = np.zeros(self.n_blocks + 1)  # exclusive prefix of the block sums
        self._rows = np.arange(0)  # scratch arrays of sample(), sized per batch size

    def total(self) -> float:
        return float(self.block_sums.sum())

    def set(self, idx: np.ndarray, priorities: np.ndarray | float) -> None:
        """Set leaves idx (duplicates allowed: the last value is kept) and refresh their blocks."""
        self.flat[idx] = priorities
        blocks = idx >> _SHIFT
        self.block_sums[blocks] = self.leaves[blocks].sum(axis=1)  # duplicates write equal sums

    def set_one(self, i: int, priority: float) -> None:
        self.flat[i] = priority
        b = i >> _SHIFT
        self.block_sums[b] = self.leaves[b].sum()

    def sample(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """Stratified draw: leaf i with prefix(i) <= t_k < prefix(i) + p_i, t_k = (k + u_k) sum / K.

        Returns the leaf indices, their priorities and the smallest; u (K uniforms in [0, 1)) is
        overwritten.
        Each level is one searchsorted over a prefix sum: over the block sums, then over the
        concatenated prefix sums of the K chosen blocks (monotone, so one call serves every
        target once target k is shifted by the sums of the blocks before it).
        """
        k = len(u)
        if len(self._rows) != k:
            self._rows = np.arange(k) * _BLOCK
            self._rows_last = self._rows + (_BLOCK - 1)
            self._strata = np.arange(float(k))
            self._offsets = np.zeros(k)
        prefix = self._prefix
        self.block_sums.cumsum(out=prefix[1:])  # prefix[0] stays 0
        total = float(prefix[-1])
        u += self._strata
        u *= total * (1.0 - 1e-15) / k  # below the total even after rounding (no clamp call)
        b = prefix.searchsorted(u, "right")  # prefix[b] <= u < prefix[b + 1]: block b not empty
        b -= 1
        u -= prefix[b]
        g = self.leaves[b].cumsum()  # flattened: the K blocks back to back
        self._offsets[1:] = g[_BLOCK - 1 : -1 : _BLOCK]
        u += self._offsets
        j = g.searchsorted(u, "right")
        np.minimum(j, self._rows_last, out=j)  # stay inside block k
        j -= self._rows
        b *= _BLOCK
        j += b
        p = self.flat[j]
        p_min = p.min()
        if p_min <= 0.0:  # rounding at a block edge landed on an empty leaf: take the nearest
            positive = np.flatnonzero(self.flat > 0.0)
            if positive.size == 0:
                raise ValueError("every priority is zero (eps_PER must be > 0)")
            for i in np.flatnonzero(p <= 0.0):
                j[i] = positive[np.argmin(np.abs(positive - j[i]))]
            p = self.flat[j]
            p_min = p.min()
        return j, p, float(p_min)


# Per transition: slot, action, reward, terminated, discount exponent.
RECORD_COLUMNS = 5


@dataclass
class Batch:
    """A sampled mini-batch. Arrays are views into the buffer: the next sample overwrites them."""

    indices: np.ndarray  # [B] int64, transition indices for update_priorities
    states: np.ndarray  # [B, *state_shape] uint8
    next_states: np.ndarray  # [B, *state_shape] uint8
    actions: np.ndarray  # [B] int64
    rewards: np.ndarray  # [B] float64
    terminated: np.ndarray  # [B] float64, 1 where s' is terminal (no bootstrap)
    discount_steps: np.ndarray  # [B] float64, the exponent of gamma for the step
    weights: np.ndarray  # [B] float64, IS weights, max 1


class PrioritizedReplay:
    """Proportional PER over uint8 states; see the module docstring.

    capacity: transitions kept (table 3.4 replay_size). state_capacity: state slots, by default
    2 * capacity + 2, enough for every transition to own two states (slots are touched, and so
    resident, only as they are used). A smaller value bounds memory: the oldest transitions are
    then dropped when their slots are reused, so fewer than capacity may be live.
    """

    def __init__(
        self,
        capacity: int,
        state_shape: tuple[int, ...],
        alpha: float,
        eps: float,
        seed: int,
        state_capacity: int | None = None,
    ) -> None:
        if capacity < 1:
            raise ValueError("capacity must be >= 1")
        self.capacity = capacity
        self.state_shape = tuple(state_shape)
        self.alpha = alpha
        self.eps = eps
        self.state_capacity = state_capacity or 2 * capacity + 2
        if self.state_capacity < 3:
            raise ValueError("state_capacity must be >= 3")
        self.rng = np.random.default_rng(seed)
        self.tree = SumTree(capacity)
        self.max_priority = 1.0
        # States: np.zeros maps untouched pages lazily, so a large ring costs only what is used.
        self.states = np.zeros((self.state_capacity, *self.state_shape), np.uint8)
        self._rows = self.states.reshape(self.state_capacity, -1)  # one state per row
        self._out = np.zeros((0, self._rows.shape[1]), np.uint8)  # batch buffer, reused
        self._pair = np.array([0, 1])
        # One row per transition, one gather per batch: state slot of s (s' is slot + 1),
        # action, and the float64 bits of reward, terminated and the discount exponent.
        self.record = np.zeros((capacity, RECORD_COLUMNS), np.int64)
        self._record_f = self.record.view(np.float64)
        self.slot = self.record[:, 0]
        self.actions = self.record[:, 1]
        self._next = 0  # transition index written next
        self._size = 0  # live transitions, the oldest at (_next - _size) % capacity
        self._head = 0  # state slot written next
        self._high = 0  # state slots ever written (for state_dict)
        self._open: int | None = None  # slot of the last s' while its episode goes on

    def __len__(self) -> int:
        return self._size

    # -- storing -------------------------------------------------------------------------------

    def _evict_oldest(self) -> None:
        oldest = (self._next - self._size) % self.capacity
        self.tree.set_one(oldest, 0.0)
        self._size -= 1

    def _claim(self, slot: int) -> None:
        """Drop live transitions whose states occupy slot (only the oldest ones can)."""
        while self._size > 0:
            s0 = self.slot[(self._next - self._size) % self.capacity]
            if slot not in (s0, s0 + 1):
                return
            self._evict_oldest()

    def add(
        self,
        state: np.ndarray,
        action: int,
        reward: float,
        next_state: np.ndarray,
        terminated: bool,
        truncated: bool = False,
        discount_steps: float = 1.0,
    ) -> int:
        """Store a transition at the current max priority; returns its index. discount_steps:
        the exponent of gamma from s to s' (1 = one decision)."""
        if self._size == self.capacity:
            self._evict_oldest()
        q = self._open
        if q is not None and q + 1 < self.state_capacity and np.array_equal(self.states[q], state):
            s_slot = q  # s is the previous s': stored already
        else:
            s_slot = self._head if self._head + 1 < self.state_capacity else 0
            self._claim(s_slot)
            self.states[s_slot] = state
        self._claim(s_slot + 1)
        self.states[s_slot + 1] = next_state
        self._head = s_slot + 2
        self._high = max(self._high, self._head)
        self._open = None if (terminated or truncated) else s_slot + 1

        i = self._next
        self.record[i, :2] = (s_slot, action)
        self._record_f[i, 2:] = (reward, float(terminated), discount_steps)
        self.tree.set_one(i, self.max_priority)
        self._next = (i + 1) % self.capacity
        self._size += 1
        return i

    # -- sampling ------------------------------------------------------------------------------

    def sample(self, batch_size: int, beta: float) -> Batch:
        """A stratified proportional sample with IS weights for this beta."""
        if self._size == 0:
            raise ValueError("sample from an empty replay buffer")
        idx, p, p_min = self.tree.sample(self.rng.random(batch_size))
        p /= p_min
        p **= -beta
        rec = self.record[idx]
        recf = rec.view(np.float64)
        if len(self._out) != 2 * batch_size:
            self._out = np.zeros((2 * batch_size, self._rows.shape[1]), np.uint8)
        # Rows s, s' of each transition, adjacent, into the reused buffer: 10% faster than a
        # fancy-index copy into fresh memory. mode="clip" because "raise" copies out first.
        slots = (rec[:, :1] + self._pair).ravel()
        np.take(self._rows, slots, axis=0, out=self._out, mode="clip")
        pairs = self._out.reshape(batch_size, 2, *self.state_shape)
        return Batch(
            indices=idx,
            states=pairs[:, 0],
            next_states=pairs[:, 1],
            actions=rec[:, 1],
            rewards=recf[:, 2],
            terminated=recf[:, 3],
            discount_steps=recf[:, 4],
            weights=p,
        )

    def update_priorities(self, indices: np.ndarray, td_errors: np.ndarray) -> None:
        """p_i = (|delta_i| + eps_PER)^alpha for the sampled transitions."""
        p = np.abs(td_errors, dtype=np.float64)
        p += self.eps
        p **= self.alpha
        self.tree.set(indices, p)
        m = p.max()
        if m > self.max_priority:
            self.max_priority = float(m)

    def priorities(self) -> np.ndarray:
        """Stored priorities of all transition indices (0 where none is live)."""
        return self.tree.flat[: self.capacity].copy()

    # -- checkpoints ---------------------------------------------------------------------------

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly, as tensors and plain values (weights_only)."""
        return {
            "capacity": self.capacity,
            "state_capacity": self.state_capacity,
            "state_shape": list(self.state_shape),
            "states": torch.from_numpy(self.states[: self._high].copy()),
            "record": torch.from_numpy(self.record.copy()),
            "priorities": torch.from_numpy(self.priorities()),
            "max_priority": self.max_priority,
            "next": self._next,
            "size": self._size,
            "head": self._head,
            "high": self._high,
            "open": -1 if self._open is None else self._open,
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, d: dict[str, Any]) -> None:
        shape = (self.capacity, self.state_capacity, list(self.state_shape))
        if (d["capacity"], d["state_capacity"], list(d["state_shape"])) != shape:
            raise ValueError(
                f"replay buffer mismatch: saved capacity/state slots/shape "
                f"{d['capacity']}/{d['state_capacity']}/{d['state_shape']}, expected "
                f"{shape[0]}/{shape[1]}/{shape[2]}"
            )
        self.states[: d["high"]] = d["states"].numpy()
        record = d["record"].numpy()
        self.record[:, : record.shape[1]] = record
        if record.shape[1] < RECORD_COLUMNS:  # saved before the discount exponent: 1 decision
            self._record_f[:, 4] = 1.0
        self.tree.set(np.arange(self.capacity), d["priorities"].numpy())
        self.max_priority = float(d["max_priority"])
        self._next, self._size = int(d["next"]), int(d["size"])
        self._head, self._high = int(d["head"]), int(d["high"])
        self._open = None if d["open"] < 0 else int(d["open"])
        self.rng.bit_generator.state = d["rng"]
