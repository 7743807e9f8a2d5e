"""evaluate on the real core backend: the JSON shape of the issue, per world and overall, and the
Markdown laid out like thesis tables 4.1-4.3."""

import json

from explore.tools import evaluate


def test_frontier_on_simple_writes_the_tables(tmp_path) -> None:
    out_json, out_md = tmp_path / "out.json", tmp_path / "out.md"
    rc = evaluate.main(
        [
            "--worlds",
            "simple",
            "--policy",
            "frontier",
            "--episodes",
            "2",
            "--seed",
            "0",
            "--json",
            str(out_json),
            "--markdown",
            str(out_md),
            "--quiet",
        ]
    )
    assert rc == 0
    doc = json.loads(out_json.read_text())
    w = doc["per_world"]["simple"]
    for key in ("exploration_rate", "path_cost", "efficiency"):
        assert set(w[key]) == {"mean", "var"}
    assert w["episodes"] == 2 and 0.0 <= w["success_rate"] <= 1.0
    assert doc["overall"]["episodes"] == 2
    assert 0.5 < w["exploration_rate"]["mean"] <= 1.0
    text = out_md.read_text()
    assert "Table 4.1 simple training map" in text and "boundary based (thesis)" in text


def test_bad_arguments_are_refused_clearly(capsys) -> None:
    assert evaluate.main(["--worlds", "no_such_world", "--quiet"]) == 2
    assert "no world" in capsys.readouterr().err
    missing = ["--worlds", "simple", "--policy", "d3qn", "--checkpoint", "no_such.pt", "--quiet"]
    assert evaluate.main(missing) == 2
    assert "no_such.pt" in capsys.readouterr().err


def test_compare_puts_policies_beside_the_thesis_rows(tmp_path, capsys) -> None:
    def result(policy: str, rho: float, s: float, eta: float, checkpoint: str = "") -> dict:
        stat = lambda v: {"mean": v, "var": 0.0}  # noqa: E731
        world = {
            "exploration_rate": stat(rho),
            "path_cost": stat(s),
            "efficiency": stat(eta),
            "success_rate": 1.0,
        }
        return {"policy": policy, "checkpoint": checkpoint, "per_world": {"complex": world}}

    paths = []
    for name, r in (
        ("f", result("frontier", 0.90, 20.0, 1.0)),
        ("d", result("d3qn", 0.95, 16.0, 1.3, "models/qmap_x.pt")),
    ):
        paths.append(tmp_path / f"{name}.json")
        paths[-1].write_text(json.dumps(r))
    out = tmp_path / "cmp.md"
    assert evaluate.main(["--compare", *map(str, paths), "--markdown", str(out)]) == 0
    text = out.read_text()
    # Thesis 4.2: D3QN S / boundary S = 16.419 / 14.813 = 1.11, eta 1124.39 / 926.98 = 1.21.
    assert "| qmap_x | complex | 0.950 (0.0000) | 16.00 (0.00) | 0.80 | 1.300 | 1.30 |" in text
    assert "rho yes S yes eta yes" in text
    assert "| frontier | complex | 0.900 (0.0000) | 20.00 (0.00) | 1.00 | 1.000 | 1.00 |" in text
    assert "rho no S yes eta no" in text
    assert "| D3QN PER (thesis) | | 0.909 (0.061) | 16.419 | 1.11 | 1124.39 | 1.21 | | |" in text
    assert "Table 4.1" not in text  # no simple results given


def test_d3qn_without_a_checkpoint_is_the_shipped_generalist() -> None:
    from explore import config
    from explore.decision import load_agent_config

    assert config.SHIPPED_POLICY.exists(), "models/qmap_generalist.pt is part of the repository"
    policy = evaluate.make_policy("d3qn", 0, None, load_agent_config())
    assert policy.agent.cfg.network == "qmap"
    assert policy.agent.cfg.actions.mask_invalid  # trained among valid goals, acts so


def test_explicit_settings_win_over_the_checkpoint_and_episodes_use_the_agents_config() -> None:
    from explore.decision import load_agent_config

    host = load_agent_config()
    own = evaluate.make_policy("d3qn", 0, None, host)
    window = {"state.window_size_m": [64.0, 64.0], "state.input_size_px": 320}
    policy = evaluate.make_policy("d3qn", 0, None, host, window)
    assert policy.agent.cfg.state.input_size_px == 320
    assert own.agent.cfg.state.input_size_px != 320  # without the setting: the checkpoint's
    assert evaluate.episode_config(policy, host) is policy.agent.cfg
    assert evaluate.episode_config(evaluate.make_policy("frontier", 0, None, host), host) is host
