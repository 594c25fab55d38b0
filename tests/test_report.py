"""The compare summary's lines on the paper's known gaps (analysis.report)."""

from aardock.analysis.report import known_gaps
from aardock.io.scenario import load_scenario

METRICS = {"bhosm": {"itae_vk": 120.0}, "flc": {"itae_vk": 90.0}}


def test_this_runs_itae_ratios_are_given_only_over_the_papers_window():
    scn = load_scenario("case1-light")
    assert any("(here: BHOSM" in ln for ln in known_gaps(scn, METRICS))
    short = scn.with_updates(timing={"duration_s": 40.0})
    assert not any("here:" in ln for ln in known_gaps(short, METRICS))
