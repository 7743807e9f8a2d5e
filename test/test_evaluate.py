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
    assert evaluate.main(["--worlds", "simple", "--policy", "d3qn", "--quiet"]) == 2
