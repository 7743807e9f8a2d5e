"""The scripted teleop's command parser."""

from __future__ import annotations

import pytest

from explore.tools.teleop import Segment, parse_script


def test_parses_segments() -> None:
    assert parse_script("0.5,0,0,2; 0,0,1.5,1;") == [
        Segment(0.5, 0.0, 0.0, 2.0),
        Segment(0.0, 0.0, 1.5, 1.0),
    ]


@pytest.mark.parametrize("bad", ["1,2,3", "a,b,c,d", "0,0,0,-1"])
def test_rejects_bad_segments(bad: str) -> None:
    with pytest.raises(ValueError):
        parse_script(bad)
