"""Checkpoints: round trip, exact resume, refusal of corrupt or mismatched files, atomicity."""

import json

import numpy as np
import pytest
import torch

from explore.decision import (
    AgentConfig,
    CheckpointError,
    D3QNAgent,
    checkpoint_overrides,
    load_checkpoint,
    save_checkpoint,
    save_policy,
)
from explore.decision import checkpoint as ckpt

torch.set_num_threads(1)
SHAPE = (3, 16, 16)


def cfg() -> AgentConfig:
    c = AgentConfig()
    c.state.input_size_px = 16
    c.learner.learning_starts = 8
    c.learner.batch_size = 8
    c.learner.update_steps = 5
    return c


def trained(seed: int = 3, steps: int = 20) -> tuple[D3QNAgent, np.random.Generator]:
    agent = D3QNAgent(cfg(), 5, SHAPE, seed=seed)
    env = np.random.default_rng(seed)
    s = env.integers(0, 256, SHAPE, dtype=np.uint8)
    for t in range(steps):
        a = agent.act(s)
        s2 = env.integers(0, 256, SHAPE, dtype=np.uint8)
        agent.store(s, a, float(env.normal()), s2, terminated=t % 7 == 6, truncated=False)
        agent.learn()
        s = s2
    return agent, env


def continue_run(agent: D3QNAgent, env: np.random.Generator, steps: int = 6) -> list:
    out = []
    s = env.integers(0, 256, SHAPE, dtype=np.uint8)
    for _ in range(steps):
        a = agent.act(s)
        s2 = env.integers(0, 256, SHAPE, dtype=np.uint8)
        agent.store(s, a, 0.5, s2, terminated=False, truncated=False)
        out.append((a, agent.learn()["loss"], float(np.random.random()), float(torch.rand(1))))
        s = s2
    return out


def test_resume_continues_exactly(tmp_path):
    agent, env = trained()
    path = save_checkpoint(tmp_path / "checkpoint.pt", agent, {"episode": 4})
    env_state = env.bit_generator.state
    expected = continue_run(agent, env)

    resumed = D3QNAgent(cfg(), 5, SHAPE, seed=99)  # a different seed: the checkpoint wins
    meta = load_checkpoint(path, resumed)
    assert meta["episode"] == 4 and meta["steps"] == 20
    assert json.loads((tmp_path / "checkpoint.json").read_text())["steps"] == 20
    env.bit_generator.state = env_state
    assert continue_run(resumed, env) == expected


@pytest.mark.parametrize("damage", ["garbage", "truncated", "empty"])
def test_a_corrupt_checkpoint_is_refused_naming_the_file(tmp_path, damage):
    agent, _ = trained(steps=10)
    path = save_checkpoint(tmp_path / "c.pt", agent)
    data = path.read_bytes()
    path.write_bytes(
        {"garbage": b"not a checkpoint", "truncated": data[: len(data) // 2]}.get(damage, b"")
    )
    with pytest.raises(CheckpointError, match=str(path)):
        load_checkpoint(path, D3QNAgent(cfg(), 5, SHAPE))


def test_a_mismatched_checkpoint_is_refused_with_the_differences(tmp_path):
    agent, _ = trained(steps=10)
    path = save_checkpoint(tmp_path / "c.pt", agent)
    with pytest.raises(CheckpointError, match="n_actions: saved 5, now 6"):
        load_checkpoint(path, D3QNAgent(cfg(), 6, SHAPE))
    other = cfg()
    other.network = "resnet"
    with pytest.raises(CheckpointError, match="network: saved 'thesis_cnn', now 'resnet'"):
        load_checkpoint(path, D3QNAgent(other, 5, SHAPE))
    other = cfg()
    other.learner.gamma = 0.99
    with pytest.raises(CheckpointError, match=r"config.learner.gamma: saved 0.9, now 0.99"):
        load_checkpoint(path, D3QNAgent(other, 5, SHAPE))


def test_a_checkpoint_from_before_a_config_field_existed_reads_it_as_its_default(tmp_path):
    agent, _ = trained(steps=10)
    path = save_checkpoint(tmp_path / "c.pt", agent)
    payload = torch.load(path, weights_only=True)
    meta = json.loads(payload["meta"])
    del meta["config"]["actions"]["spent_gain_nat_m2"]  # saved by an older version
    payload["meta"] = json.dumps(meta)
    torch.save(payload, path)
    load_checkpoint(path, D3QNAgent(cfg(), 5, SHAPE))  # read as the default (0.1): resumes
    other = cfg()
    other.actions.spent_gain_nat_m2 = 0.0
    with pytest.raises(CheckpointError, match=r"spent_gain_nat_m2: saved 0.1, now 0.0"):
        load_checkpoint(path, D3QNAgent(other, 5, SHAPE))
    load_checkpoint(path, D3QNAgent(other, 5, SHAPE), resume=False)  # how it acts: any


def test_a_failed_save_leaves_the_good_checkpoint_in_place(tmp_path, monkeypatch):
    agent, _ = trained(steps=10)
    path = save_checkpoint(tmp_path / "c.pt", agent)
    good = path.read_bytes()

    def broken_save(obj, f):
        f.write(b"half a checkpoint")
        raise OSError("disk full")

    monkeypatch.setattr(ckpt.torch, "save", broken_save)
    with pytest.raises(OSError, match="disk full"):
        save_checkpoint(path, agent)
    assert path.read_bytes() == good
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.json", "c.pt"]  # no temp left

    monkeypatch.setattr(ckpt.torch, "save", lambda obj, f: f.write(b"unreadable"))
    with pytest.raises(CheckpointError, match="does not read back"):
        save_checkpoint(path, agent)
    assert path.read_bytes() == good


def test_evaluation_needs_only_the_model_config_to_match(tmp_path):
    agent, _ = trained()
    path = save_checkpoint(tmp_path / "c.pt", agent)
    other = cfg()
    other.reward.end_on_failure = False  # episode rules differ: fine for evaluation
    other.learner.lr = 0.5
    evaluator = D3QNAgent(other, 5, SHAPE, seed=9)
    load_checkpoint(path, evaluator, resume=False)
    for k, v in agent.online.state_dict().items():
        assert torch.equal(evaluator.online.state_dict()[k], v)
    with pytest.raises(CheckpointError, match="end_on_failure"):
        load_checkpoint(path, D3QNAgent(other, 5, SHAPE, seed=9))  # resuming: all must match
    moved = cfg()
    moved.actions.spacing_m = 0.8  # the output means other goal points: refused
    with pytest.raises(CheckpointError, match="spacing_m"):
        load_checkpoint(path, D3QNAgent(moved, 5, SHAPE, seed=9), resume=False)


def test_a_policy_checkpoint_holds_the_network_only_and_cannot_resume(tmp_path):
    agent, _ = trained()
    full = save_checkpoint(tmp_path / "full.pt", agent)
    policy = save_policy(tmp_path / "policy.pt", agent)
    assert policy.stat().st_size < full.stat().st_size / 2  # no replay, optimiser, target
    assert json.loads(policy.with_suffix(".json").read_text())["kind"] == "policy"
    evaluator = D3QNAgent(cfg(), 5, SHAPE, seed=9)
    load_checkpoint(policy, evaluator, resume=False)
    s = np.zeros(SHAPE, np.uint8)
    np.testing.assert_array_equal(evaluator.q_values(s), agent.q_values(s))
    with pytest.raises(CheckpointError, match="cannot resume"):
        load_checkpoint(policy, D3QNAgent(cfg(), 5, SHAPE, seed=9))


def test_a_warm_start_takes_the_weights_and_nothing_else(tmp_path):
    agent, _ = trained()
    path = save_checkpoint(tmp_path / "full.pt", agent)
    fresh = D3QNAgent(cfg(), 5, SHAPE, seed=9)
    load_checkpoint(path, fresh, resume=False, weights_only=True)
    for k, v in agent.online.state_dict().items():
        assert torch.equal(fresh.online.state_dict()[k], v)
        assert torch.equal(fresh.target.state_dict()[k], v)  # both nets start from it
    assert fresh.steps == 0 and fresh.learn_steps == 0 and len(fresh.replay) == 0
    assert fresh.epsilon == fresh.cfg.learner.epsilon_start
    with pytest.raises(ValueError, match="warm start"):
        load_checkpoint(path, fresh, resume=True, weights_only=True)


def test_a_host_acts_with_the_checkpoints_network_and_masking(tmp_path):
    masked = cfg()
    masked.actions.mask_invalid = True
    agent = D3QNAgent(masked, 5, SHAPE)
    path = save_policy(tmp_path / "p.pt", agent)
    own = checkpoint_overrides(path)
    assert own == {"network": masked.network, "actions.mask_invalid": True}
    # A host whose agent.yaml does not mask still loads it (masking is not the model's meaning).
    load_checkpoint(path, D3QNAgent(cfg(), 5, SHAPE), resume=False)


def test_an_agent_policy_masks_by_its_own_config_not_the_hosts():
    from types import SimpleNamespace

    from explore.policies import AgentPolicy

    masked = cfg()
    masked.actions.mask_invalid = True
    only = np.zeros(5, bool)
    only[3] = True
    host = cfg()  # the evaluation's agent.yaml: no masks
    episode = SimpleNamespace(
        cfg=host,
        acting_mask=lambda valid_only: only if valid_only else np.ones(5, bool),
        acting_bias=lambda cost_per_m: None,
        state=lambda: np.zeros(SHAPE, np.uint8),
        actions=SimpleNamespace(goal=lambda i, pose: (float(i), 0.0, 0.0)),
        obs=SimpleNamespace(pose=(0.0, 0.0, 0.0)),
    )
    for seed in range(5):  # whatever the untrained network prefers
        assert AgentPolicy(D3QNAgent(masked, 5, SHAPE, seed=seed)).goal(episode)[0] == 3.0


def test_a_size_agnostic_network_evaluates_on_any_window_at_its_pixel_scale(tmp_path):
    small = cfg()
    small.network = "qmap"
    agent = D3QNAgent(small, 64, SHAPE, seed=1)  # 16 x 16 px over 12.8 m: 8 x 8 actions
    path = save_checkpoint(tmp_path / "q.pt", agent)
    big = cfg()
    big.network = "qmap"
    big.state.input_size_px = 32
    big.state.window_size_m = [25.6, 25.6]  # twice the window at the same 0.8 m per pixel
    evaluator = D3QNAgent(big, 256, (3, 32, 32), seed=2)
    load_checkpoint(path, evaluator, resume=False)
    for k, v in agent.online.state_dict().items():
        assert torch.equal(evaluator.online.state_dict()[k], v)
    with pytest.raises(CheckpointError, match="n_actions"):
        load_checkpoint(path, D3QNAgent(big, 256, (3, 32, 32), seed=2))  # resuming: sizes too
    finer = cfg()
    finer.network = "qmap"
    finer.state.input_size_px = 32  # same window, half the pixel size: other features
    with pytest.raises(CheckpointError, match="m_per_px: saved \\[0.8, 0.8\\], now \\[0.4, 0.4\\]"):
        load_checkpoint(path, D3QNAgent(finer, 256, (3, 32, 32), seed=2), resume=False)


def test_a_size_free_checkpoint_brings_its_window_and_frontier_targets(tmp_path):
    trained_cfg = cfg()
    trained_cfg.network = "qmap"
    trained_cfg.state.input_size_px = 32
    trained_cfg.state.window_size_m = [25.6, 25.6]
    trained_cfg.actions.mask_invalid = True
    trained_cfg.actions.frontier_targets_only = True
    path = save_policy(tmp_path / "q.pt", D3QNAgent(trained_cfg, 256, (3, 32, 32), seed=1))
    assert checkpoint_overrides(path) == {
        "network": "qmap",
        "actions.mask_invalid": True,
        "actions.frontier_targets_only": True,
        "state.window_size_m": [25.6, 25.6],
        "state.input_size_px": 32,
    }
    # Acting settings written into a checkpoint come with it; off ones stay the host's.
    trained_cfg.actions.frontier_min_size_m = 0.75
    trained_cfg.actions.distance_cost_per_m = 0.01
    path = save_policy(tmp_path / "q2.pt", D3QNAgent(trained_cfg, 256, (3, 32, 32), seed=1))
    overrides = checkpoint_overrides(path)
    assert overrides["actions.frontier_min_size_m"] == 0.75
    assert overrides["actions.distance_cost_per_m"] == 0.01
    assert "actions.frontier_targets_known" not in overrides
