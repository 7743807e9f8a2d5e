"""Prioritized replay: sum-tree sampling, IS weights, priorities, state storage, checkpoints."""

import numpy as np
import pytest
import torch
from scipy.stats import chisquare

from explore.decision.replay import PrioritizedReplay, SumTree

torch.set_num_threads(1)
SHAPE = (2, 3, 3)


def state(k: int) -> np.ndarray:
    return np.full(SHAPE, k % 256, np.uint8)


def filled(n: int, capacity: int, alpha: float = 1.0, eps: float = 0.0, **kw) -> PrioritizedReplay:
    rb = PrioritizedReplay(capacity, SHAPE, alpha=alpha, eps=eps, seed=0, **kw)
    for i in range(n):
        rb.add(state(i), i, float(i), state(i + 1), terminated=False)
    return rb


def test_sum_tree_matches_brute_force_prefix_search():
    rng = np.random.default_rng(1)
    tree = SumTree(1000)  # 16 blocks, the last one partly padding
    p = rng.random(1000) * (rng.random(1000) < 0.7)  # 30% zero priorities
    tree.set(np.arange(1000), p)
    prefix = np.cumsum(p)
    for _ in range(200):
        u = rng.random(32)
        expected = np.searchsorted(prefix, (np.arange(32) + u) * prefix[-1] / 32, side="right")
        idx, pri, p_min = tree.sample(u.copy())
        assert (idx == expected).all()
        assert (pri > 0).all() and (pri == p[idx]).all() and p_min == pri.min()


def test_sum_tree_never_returns_an_empty_leaf_at_the_total():
    tree = SumTree(200)
    tree.set(np.arange(10), 1.0)  # only the first 10 leaves hold priority
    idx, _, _ = tree.sample(np.full(4, np.nextafter(1.0, 0.0)))  # targets at the very top
    assert (idx < 10).all()


def test_sampling_frequencies_match_priorities_chi_square():
    p = np.arange(1.0, 11.0)  # alpha 1, eps 0: priority = |delta|
    rb = filled(10, 10)
    rb.update_priorities(np.arange(10), p)
    counts = np.zeros(10)
    for _ in range(2000):
        counts += np.bincount(rb.sample(32, beta=0.4).indices, minlength=10)
    expected = counts.sum() * p / p.sum()
    assert chisquare(counts, expected).pvalue > 0.01


def test_is_weights_are_n_p_to_minus_beta_normalised_by_the_batch_max():
    rb = filled(4, 4)
    p = np.array([1.0, 2.0, 4.0, 8.0])
    rb.update_priorities(np.arange(4), p)
    batch = rb.sample(4, beta=0.5)
    probs = p[batch.indices] / p.sum()
    w = (4 * probs) ** -0.5
    np.testing.assert_allclose(batch.weights, w / w.max(), rtol=1e-6)
    # A stratified batch of 4 over [1, 2, 4, 8] (total 15) draws leaf 3 at least once and
    # leaf 0 only in the first stratum [0, 3.75): e.g. leaves {0, 3} give weights 1 and 1/sqrt 8.
    assert batch.weights.max() == 1.0


def test_priority_is_abs_td_plus_eps_to_the_alpha():
    rb = filled(3, 3, alpha=0.6, eps=1e-4)
    rb.update_priorities(np.array([0, 1, 2]), np.array([-2.0, 0.0, 0.5]))
    np.testing.assert_allclose(rb.priorities(), (np.array([2.0, 0.0, 0.5]) + 1e-4) ** 0.6)


def test_new_transitions_enter_at_the_max_priority():
    rb = filled(3, 10)
    np.testing.assert_array_equal(rb.priorities()[:3], 1.0)  # p_1 = 1 (table 3.1)
    rb.update_priorities(np.array([0, 1]), np.array([5.0, 0.1]))
    rb.add(state(9), 0, 0.0, state(10), terminated=False)
    assert rb.priorities()[3] == 5.0
    rb.update_priorities(np.array([0]), np.array([0.2]))  # the max is the largest ever seen
    rb.add(state(11), 0, 0.0, state(12), terminated=False)
    assert rb.priorities()[4] == 5.0


def test_consecutive_transitions_share_a_state_and_sample_back_exactly():
    rb = PrioritizedReplay(10, SHAPE, 1.0, 0.0, seed=0)
    rb.add(state(0), 0, 0.0, state(1), terminated=False)
    rb.add(state(1), 1, 1.0, state(2), terminated=True)  # s == previous s': stored once
    rb.add(state(7), 2, 2.0, state(8), terminated=False, truncated=True)  # new episode
    rb.add(state(8), 3, 3.0, state(9), terminated=False)  # after truncation: not shared
    np.testing.assert_array_equal(rb.slot[:4], [0, 1, 3, 5])  # s' at slot + 1
    for _ in range(20):
        b = rb.sample(4, beta=1.0)
        first = {0: 0, 1: 1, 2: 7, 3: 8}
        for k, i in enumerate(b.indices):
            np.testing.assert_array_equal(b.states[k], state(first[i]))
            np.testing.assert_array_equal(b.next_states[k], state(first[i] + 1))
            assert b.actions[k] == i and b.rewards[k] == float(i)
            assert b.terminated[k] == (1.0 if i == 1 else 0.0)


@pytest.mark.parametrize("state_capacity", [None, 7])
def test_the_oldest_transitions_are_evicted_and_live_ones_stay_intact(state_capacity):
    rb = PrioritizedReplay(4, SHAPE, 1.0, 0.0, seed=0, state_capacity=state_capacity)
    for i in range(23):  # episodes of 3 steps, so states are shared and not
        start = 10 * (i // 3) + i % 3
        rb.add(state(start), i, float(i), state(start + 1), terminated=i % 3 == 2)
    live = rb.priorities() > 0
    assert len(rb) == live.sum() and 1 <= len(rb) <= 4
    assert set(rb.actions[live]) <= set(range(19, 23))  # only the newest survive
    for _ in range(20):
        b = rb.sample(8, beta=1.0)
        for k in range(len(b.indices)):
            a = int(b.actions[k])
            start = 10 * (a // 3) + a % 3
            np.testing.assert_array_equal(b.states[k], state(start))
            np.testing.assert_array_equal(b.next_states[k], state(start + 1))


def test_state_dict_round_trip_continues_identically():
    rb = filled(50, 64, alpha=0.6, eps=1e-4)
    rb.update_priorities(np.arange(10), np.linspace(0, 3, 10))
    copy = PrioritizedReplay(64, SHAPE, 0.6, 1e-4, seed=123)
    copy.load_state_dict(rb.state_dict())
    for _ in range(5):
        a, b = rb.sample(16, 0.5), copy.sample(16, 0.5)
        np.testing.assert_array_equal(a.indices, b.indices)
        np.testing.assert_array_equal(a.states, b.states)
        np.testing.assert_array_equal(a.weights, b.weights)
    rb.add(state(1), 0, 0.0, state(2), False)
    copy.add(state(1), 0, 0.0, state(2), False)
    np.testing.assert_array_equal(rb.slot, copy.slot)


def test_a_buffer_saved_before_the_discount_exponent_loads_with_one_decision_per_step():
    rb = PrioritizedReplay(8, SHAPE, alpha=1.0, eps=0.0, seed=0)
    for i in range(4):
        rb.add(state(i), i, float(i), state(i + 1), terminated=False, discount_steps=2.5)
    old = rb.state_dict()
    old["record"] = old["record"][:, :4].clone()  # the 4-column rows of older checkpoints
    copy = PrioritizedReplay(8, SHAPE, alpha=1.0, eps=0.0, seed=0)
    copy.load_state_dict(old)
    np.testing.assert_array_equal(copy.sample(4, 1.0).discount_steps, np.ones(4))
    np.testing.assert_array_equal(rb.sample(4, 1.0).discount_steps, np.full(4, 2.5))
