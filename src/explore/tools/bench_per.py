"""Prioritized replay speed: ours (explore.decision.replay) against cpprb, in the same run.

    bench_per(quick) -> {"ops_per_s", "cpprb_ops_per_s", "speedup"}

Both buffers hold 100000 transitions of (3, 64, 64) uint8 states, filled with the same
trajectory (s' of one transition is s of the next), and alternate rounds of ops, one op being
a stratified proportional sample of 32 with IS weights (beta 0.4) plus the priority update of
those 32. cpprb runs in its compact mode (next_of=("obs",), each state stored once, as ours);
its default obs + next_obs layout measured the same speed. The best round of each counts (the
least disturbed by other work on the machine). Both are bound by copying the 32 (s, s') pairs,
768 KiB, out of a 1.2 GB store: ours gathers them as one row gather of adjacent slots.
"""

from __future__ import annotations

import time
from importlib.metadata import version

import numpy as np

from explore.decision.replay import PrioritizedReplay

CAPACITY = 100_000
BATCH = 32
STATE_SHAPE = (3, 64, 64)
ALPHA, BETA, EPS = 0.6, 0.4, 1e-4


def _rate(op, n_ops: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n_ops):
        op()
    return n_ops / (time.perf_counter() - t0)


def bench_per(quick: bool) -> dict[str, float]:
    """Sample + priority update per second for ours and cpprb; prints one line."""
    import cpprb

    rng = np.random.default_rng(0)
    pool = rng.integers(0, 256, (257, *STATE_SHAPE), dtype=np.uint8)  # 256 states + wrap

    ours = PrioritizedReplay(CAPACITY, STATE_SHAPE, ALPHA, EPS, seed=0)
    for i in range(CAPACITY):
        ours.add(pool[i % 256], i % 7, 0.0, pool[i % 256 + 1], terminated=False)

    theirs = cpprb.PrioritizedReplayBuffer(
        CAPACITY,
        {"obs": {"shape": STATE_SHAPE, "dtype": np.uint8}, "act": {}, "rew": {}, "done": {}},
        next_of=("obs",),
        alpha=ALPHA,
        eps=EPS,
    )
    n = 256
    for _ in range(CAPACITY // n):
        acts = np.zeros(n)
        theirs.add(obs=pool[:n], act=acts, rew=acts, next_obs=pool[1 : n + 1], done=acts)

    td = rng.standard_normal((64, BATCH))  # fixed TD errors, cycled, same for both
    k = [0]

    def op_ours() -> None:
        batch = ours.sample(BATCH, BETA)
        k[0] += 1
        ours.update_priorities(batch.indices, td[k[0] & 63])

    def op_cpprb() -> None:
        batch = theirs.sample(BATCH, beta=BETA)
        k[0] += 1
        theirs.update_priorities(batch["indexes"], np.abs(td[k[0] & 63]) + EPS)

    rounds, n_ops = (3, 200) if quick else (7, 1000)
    _rate(op_ours, 50), _rate(op_cpprb, 50)  # warm up caches and page tables
    best_ours = best_cpprb = 0.0
    for _ in range(rounds):
        best_ours = max(best_ours, _rate(op_ours, n_ops))
        best_cpprb = max(best_cpprb, _rate(op_cpprb, n_ops))
    result = {
        "ops_per_s": best_ours,
        "cpprb_ops_per_s": best_cpprb,
        "speedup": best_ours / best_cpprb,
    }
    print(
        f"per: ours {best_ours:,.0f} ops/s, cpprb {version('cpprb')} {best_cpprb:,.0f} ops/s, "
        f"speedup {result['speedup']:.2f} (capacity {CAPACITY}, batch {BATCH}, "
        f"{STATE_SHAPE} uint8, sample + update, best of {rounds} x {n_ops})"
    )
    return result


if __name__ == "__main__":
    bench_per(quick=False)
