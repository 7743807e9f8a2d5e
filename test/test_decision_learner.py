"""D3QN learner: dueling head, Double-DQN target, schedules, act, learn, termination."""

import copy

import numpy as np
import pytest
import torch

from explore.decision import AgentConfig, D3QNAgent, double_dqn_target, linear_schedule
from explore.decision.networks import NETWORKS, dueling, make_network

torch.set_num_threads(1)


def small_cfg(**learner) -> AgentConfig:
    cfg = AgentConfig()
    cfg.state.input_size_px = 16
    for k, v in learner.items():
        setattr(cfg.learner, k, v)
    return cfg


def test_dueling_aggregation_is_v_plus_a_minus_mean_a_per_sample():
    v = torch.tensor([[1.0], [10.0]])
    a = torch.tensor([[1.0, 2.0, 3.0], [0.0, 0.0, 6.0]])
    q = dueling(v, a)
    assert torch.equal(q, torch.tensor([[0.0, 1.0, 2.0], [8.0, 8.0, 14.0]]))


def test_double_dqn_target_uses_the_online_argmax_evaluated_by_the_target_net():
    q_online = torch.tensor([[1.0, 5.0, 2.0], [3.0, 0.0, 1.0], [0.0, 0.0, 9.0]])
    q_target = torch.tensor([[7.0, 2.0, 9.0], [4.0, 8.0, 0.0], [1.0, 1.0, 3.0]])
    r = torch.tensor([1.0, -1.0, 0.5])
    terminated = torch.tensor([0.0, 0.0, 1.0])
    y = double_dqn_target(q_online, q_target, r, terminated, gamma=0.9)
    # argmax online: 1, 0, 2 -> target values 2, 4, (terminal); not max target (9, 8).
    torch.testing.assert_close(y, torch.tensor([1.0 + 0.9 * 2.0, -1.0 + 0.9 * 4.0, 0.5]))


def test_epsilon_and_beta_schedules_eq_3_13_and_3_14():
    assert linear_schedule(0.5, 0.05, 0, 10000) == 0.5
    assert linear_schedule(0.5, 0.05, 5000, 10000) == pytest.approx(0.275)
    assert linear_schedule(0.5, 0.05, 10000, 10000) == pytest.approx(0.05)
    assert linear_schedule(0.5, 0.05, 20000, 10000) == pytest.approx(0.05)
    agent = D3QNAgent(small_cfg(num_training=100), n_actions=4, in_shape=(3, 16, 16), seed=0)
    agent.steps = 25
    assert agent.epsilon == pytest.approx(0.5 - 0.45 * 0.25)
    assert agent.beta == pytest.approx(0.4 + 0.6 * 0.25)
    agent.steps = 1000
    assert (agent.epsilon, agent.beta) == (pytest.approx(0.05), pytest.approx(1.0))


@pytest.mark.parametrize("name", sorted(NETWORKS))
def test_networks_map_uint8_states_to_one_q_per_action(name):
    net = make_network(name, (3, 64, 64), 1024)
    q = net(torch.zeros(2, 3, 64, 64, dtype=torch.uint8))
    assert q.shape == (2, 1024)


def test_thesis_cnn_layers_follow_tables_3_2_and_3_3():
    net = make_network("thesis_cnn", (3, 64, 64), 1024)
    convs = [m for m in net.modules() if isinstance(m, torch.nn.Conv2d)]
    assert [(c.in_channels, c.out_channels, c.kernel_size, c.padding) for c in convs] == [
        (3, 32, (5, 5), (2, 2)),
        (32, 64, (5, 5), (2, 2)),
    ]
    fcs = [(m.in_features, m.out_features) for m in net.modules() if isinstance(m, torch.nn.Linear)]
    assert fcs == [(64 * 16 * 16, 512), (512, 256), (256, 1), (256, 1024)]


def test_qmap_runs_on_any_size_and_keeps_advantages_in_place():
    torch.manual_seed(0)
    net = make_network("qmap", (3, 64, 64), 1024)
    assert sum(p.numel() for p in net.parameters()) < 100_000
    # The same weights on a larger window: the action grid follows the input.
    assert net(torch.zeros(1, 3, 96, 128, dtype=torch.uint8)).shape == (1, 48 * 64)
    # Translation equivariance: a blob moved by 2 px (one action cell) moves the advantage map
    # by one cell, where the receptive field (16 cells each way) stays off the zero padding.
    x = torch.zeros(1, 3, 256, 256)
    x[0, :, 120:124, 130:134] = 1.0
    shifted = torch.roll(x, shifts=(2, -2), dims=(2, 3))
    a, b = net.advantage_map(x)[0], net.advantage_map(shifted)[0]
    torch.testing.assert_close(b[41:87, 41:87], a[40:86, 42:88], rtol=1e-5, atol=1e-5)
    with pytest.raises(ValueError, match="not a grid"):
        make_network("qmap", (3, 64, 64), 1000)


def test_unknown_network_is_an_error_naming_the_known_ones():
    with pytest.raises(ValueError, match="thesis_cnn"):
        make_network("vgg", (3, 8, 8), 4)


def test_act_respects_the_mask_and_greedy_takes_the_masked_argmax():
    agent = D3QNAgent(small_cfg(), n_actions=6, in_shape=(3, 16, 16), seed=0)
    s = np.zeros((3, 16, 16), np.uint8)
    mask = np.array([False, True, False, False, True, False])
    assert {agent.act(s, mask) for _ in range(200)} <= {1, 4}
    q = agent.q_values(s)
    assert agent.act(s, mask, greedy=True) == [1, 4][int(q[4] > q[1])]
    assert agent.act(s, greedy=True) == int(np.argmax(q))
    assert agent.act(s, np.zeros(6, bool), greedy=True) == int(np.argmax(q))  # all-false: ignored
    # A host's bias moves the greedy choice, within the mask.
    bias = np.zeros(6)
    bias[[1, 4][int(q[4] <= q[1])]] = 1e3
    assert agent.act(s, mask, greedy=True, bias=bias) == [1, 4][int(q[4] <= q[1])]
    assert agent.act(s, mask, greedy=True, bias=np.full(6, -5.0)) == [1, 4][int(q[4] > q[1])]
    bias[0] = 1e6  # masked out: never chosen
    assert agent.act(s, mask, greedy=True, bias=bias) in (1, 4)


def test_truncation_bootstraps_and_termination_does_not():
    agent = D3QNAgent(small_cfg(), n_actions=4, in_shape=(3, 16, 16), seed=0)
    s = np.zeros((3, 16, 16), np.uint8)
    agent.store(s, 0, 1.0, s + 1, terminated=False, truncated=True)
    agent.store(s + 2, 1, 1.0, s + 3, terminated=True, truncated=False)
    np.testing.assert_array_equal(agent.replay.record[:2, 3].view(np.float64), [0.0, 1.0])


def test_learn_starts_after_learning_starts_and_copies_the_target_every_update_steps():
    agent = D3QNAgent(
        small_cfg(learning_starts=8, batch_size=4, update_steps=3), 4, (3, 16, 16), seed=0
    )
    rng = np.random.default_rng(0)
    results = []
    for t in range(12):
        s = rng.integers(0, 256, (3, 16, 16), dtype=np.uint8)
        agent.store(s, t % 4, float(t % 3) - 1, s, terminated=t % 5 == 4, truncated=False)
        results.append(agent.learn())
    assert results[:7] == [None] * 7 and all(r is not None for r in results[7:])
    assert agent.learn_steps == 5
    online, target = agent.online.state_dict(), agent.target.state_dict()
    # The last copy was at learn step 3; two steps since, so they differ now.
    assert any(not torch.equal(online[k], target[k]) for k in online)
    assert results[-1]["loss"] >= 0 and results[-1]["epsilon"] == agent.epsilon


@pytest.mark.parametrize("loss,ell", [("mse", 0.0), ("huber", 0.0), ("mse", 2.0)])
def test_the_loss_is_the_is_weighted_td_loss_of_the_sampled_batch(loss, ell):
    cfg = small_cfg(learning_starts=4, batch_size=4, loss=loss, discount_length_m=ell)
    agent = D3QNAgent(cfg, 4, (3, 16, 16), 0)
    rng = np.random.default_rng(1)
    for t in range(6):
        s = rng.integers(0, 256, (3, 16, 16), dtype=np.uint8)
        agent.store(s, t % 4, float(t) - 2, s[::-1].copy(), t == 3, False, length_m=float(t))
    agent.replay.update_priorities(np.arange(6), np.arange(6.0))  # unequal IS weights
    online, target = copy.deepcopy(agent.online), copy.deepcopy(agent.target)
    seen = []
    sample = agent.replay.sample
    agent.replay.sample = lambda *a: seen.append(sample(*a)) or seen[-1]
    stats = agent.learn()
    b = seen[0]
    with torch.no_grad():
        s, s2 = torch.from_numpy(b.states), torch.from_numpy(b.next_states)
        q = online(s).gather(1, torch.from_numpy(b.actions)[:, None]).squeeze(1)
        y = double_dqn_target(
            online(s2),
            target(s2),
            torch.from_numpy(b.rewards).float(),
            torch.from_numpy(b.terminated).float(),
            # gamma per decision, or per decision and per ell metres of the step's t metres
            torch.tensor([0.9 ** (1 + (i / ell if ell else 0)) for i in b.indices.tolist()]),
        )
        td = y - q
        per = td**2 if loss == "mse" else torch.where(td.abs() < 1, 0.5 * td**2, td.abs() - 0.5)
        expected = (torch.from_numpy(b.weights).float() * per).mean()
    assert len(set(b.weights.tolist())) > 1
    assert stats["loss"] == pytest.approx(float(expected), rel=1e-5)
    new_p = (np.abs(td.numpy()) + 1e-4) ** 0.6
    np.testing.assert_allclose(agent.replay.priorities()[b.indices], new_p, rtol=1e-5)


def test_double_dqn_target_takes_one_gamma_per_sample():
    q = torch.tensor([[1.0, 2.0], [3.0, 1.0]])
    y = double_dqn_target(q, q, torch.zeros(2), torch.zeros(2), torch.tensor([0.5, 0.25]))
    torch.testing.assert_close(y, torch.tensor([0.5 * 2.0, 0.25 * 3.0]))


def test_the_semi_mdp_discount_counts_metres_driven_and_defaults_to_one_decision():
    s = np.zeros((3, 16, 16), np.uint8)
    per_decision = D3QNAgent(small_cfg(), n_actions=4, in_shape=(3, 16, 16), seed=0)
    per_decision.store(s, 0, 1.0, s + 1, terminated=False, truncated=False, length_m=12.0)
    per_metre = D3QNAgent(small_cfg(discount_length_m=4.0), 4, (3, 16, 16), seed=0)
    per_metre.store(s, 0, 1.0, s + 1, terminated=False, truncated=False, length_m=12.0)
    per_metre.store(s + 1, 0, 1.0, s + 2, terminated=False, truncated=False, length_m=-1.0)
    assert per_decision.replay.record[0, 4].view(np.float64) == 1.0
    # gamma^(1 + 12 / 4): the 12 m step is discounted like one decision plus three 4 m trips.
    np.testing.assert_array_equal(per_metre.replay.record[:2, 4].view(np.float64), [4.0, 1.0])
    batch = per_metre.replay.sample(2, 1.0)
    expected = np.where(batch.indices == 0, 4.0, 1.0)
    np.testing.assert_array_equal(batch.discount_steps, expected)
