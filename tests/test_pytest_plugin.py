"""ronde's pytest plugin on scenario files in a fresh folder, as a user's project has them:
one test per robot task and seed (and one of a robot's expected contacts), `-k` by file,
task and seed, a wrong expectation failing with both verdicts and the detail, each seed
flown once, a broken file a collection error naming file and line."""

from __future__ import annotations

import pytest

DOCK = """\
name: holding at the dock
robots:
  - name: r1
    start: dock
    mission: |
      be at dock during +0s-+1s
      be at dock during +1s-+2s
    expect: {t2: failure}   # wrong: the robot stays there
    contacts: 0
seeds: [0, 1]
"""
LATE = """\
name: too late for office-4
robots:
  - name: r1
    start: corridor-1
    mission: be at office-4 during 00:00:20-00:00:50
expect_infeasible: true
"""
BROKEN = """\
name: broken
robots:
  - name: r1
    start: nowhere
   mission: be at dock during +0s-+1s
"""
MISTAKES = """\
name: mistakes
robots:
  - name: r1
    start: nowhere
    mission: be at dok during +0s-+1s
"""


def collected(pytester: pytest.Pytester, *args: str) -> list[str]:
    """The node ids of the tests `pytest --collect-only ARGS` collects."""
    done = pytester.runpytest("--collect-only", "-q", *args)
    return [line for line in done.outlines if "::" in line]


def test_a_scenario_file_is_one_test_per_robot_task_and_seed(pytester: pytest.Pytester) -> None:
    pytester.makefile(".scenario.yaml", dock=DOCK, late=LATE)
    assert collected(pytester) == [
        "dock.scenario.yaml::r1-t1[seed0]",
        "dock.scenario.yaml::r1-t2[seed0]",
        "dock.scenario.yaml::r1-contacts[seed0]",
        "dock.scenario.yaml::r1-t1[seed1]",
        "dock.scenario.yaml::r1-t2[seed1]",
        "dock.scenario.yaml::r1-contacts[seed1]",
        "late.scenario.yaml::infeasible[seed0]",
    ]
    assert collected(pytester, "-m", "not processes") == []  # they start processes


def test_k_selects_by_file_task_and_seed(pytester: pytest.Pytester) -> None:
    pytester.makefile(".scenario.yaml", dock=DOCK, late=LATE)
    assert len(collected(pytester, "-k", "dock")) == 6
    assert collected(pytester, "-k", "late") == ["late.scenario.yaml::infeasible[seed0]"]
    assert collected(pytester, "-k", "r1-t2") == [
        "dock.scenario.yaml::r1-t2[seed0]",
        "dock.scenario.yaml::r1-t2[seed1]",
    ]
    assert collected(pytester, "-k", "t1 and seed1") == ["dock.scenario.yaml::r1-t1[seed1]"]


def test_a_broken_scenario_file_is_a_collection_error_naming_file_and_line(
    pytester: pytest.Pytester,
) -> None:
    pytester.makefile(".scenario.yaml", broken=BROKEN, mistakes=MISTAKES)
    done = pytester.runpytest()
    done.assert_outcomes(errors=2)
    lines = done.outlines
    assert (
        "broken.scenario.yaml:5:4: bad indent: 'mission' (3 spaces) breaks the block of the"
        " 'robots' item on line 3, whose keys are indented 4 spaces"
    ) in lines
    starts = [
        "mistakes.scenario.yaml:4:12: robots[0].start: unknown place 'nowhere' in lifia-lab",
        "mistakes.scenario.yaml:5:20: robots[0].mission: unknown place 'dok'",
    ]
    assert all(any(line.startswith(start) for line in lines) for start in starts), lines
    assert "Traceback" not in done.stdout.str()


@pytest.mark.processes
@pytest.mark.timeout(900)
def test_a_wrong_expectation_fails_with_its_verdicts_and_detail_each_seed_flown_once(
    pytester: pytest.Pytester,
) -> None:
    pytester.makefile(".scenario.yaml", dock=DOCK, late=LATE)
    done = pytester.runpytest_subprocess("-p", "no:cacheprovider", timeout=800)
    done.assert_outcomes(passed=5, failed=2)
    done.stdout.fnmatch_lines(
        [
            "r1 t2 (be at dock during +1s-+2s), seed 0: expected failure, got success",
            "  inside dock all window, at most 0.0* m from its centre",
            f"  the run's files: {pytester.path}/out/scenarios/dock/seed-0",
            "r1 t2 (be at dock during +1s-+2s), seed 1: expected failure, got success",
        ]
    )
    # six tests of two seeds: two runs (the infeasible scenario never flies)
    done.stdout.fnmatch_lines([f"ronde: 2 scenario run(s) flown, files in {pytester.path}/*"])
    for seed in (0, 1):
        assert (
            pytester.path / "out" / "scenarios" / "dock" / f"seed-{seed}" / "report.json"
        ).is_file()
