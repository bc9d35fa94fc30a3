"""The unchanged release firmware flies a whole mission on the simulated APM 2.5 (every driver
and interrupt running, the plant attached): `firmware/boardsim-budgets.py`, which flies
gcs-scripts/missions/hover-box.plan with `pacflyer-boardsim --mission` and measures the CPU,
SRAM and flash budgets. One flight (about 75 simulated seconds, some minutes of wall time)
serves every test here.

Run: python3 -m pytest firmware/tests/test_boardsim_mission.py (needs libsimavr-dev:
tests/setup.sh).

The VTOL survey (gcs-scripts/missions/vtol-survey.plan: transition, four cruise legs, back
transition, landing; about 200 simulated seconds, 10-15 wall minutes) is flown only with
PACFLYER_BOARDSIM_SURVEY=1 (not in CI's default run, whose time is limited).
"""
import os
import re
import subprocess
import sys

import pytest
from conftest import FIRMWARE, needs_simavr, require_fit

pytestmark = needs_simavr

# The budgets table: "name  measured  limit  ok|OVER BUDGET".
ROW_RE = re.compile(r"^(?P<name>\S.*?)\s{2,}(?P<got>\S.*?)\s{2,}(?P<limit><=.*?|reported only)\s+(?P<verdict>ok|OVER BUDGET)$")
SUMMARY_RE = re.compile(r"mission (?P<result>\w+); simulated (?P<sim>[\d.]+) s .*items reached (?P<got>\d+)/(?P<of>\d+); "
                        r"max altitude (?P<alt>[\d.]+) m")


MISSIONS = FIRMWARE.parent / "gcs-scripts" / "missions"


def budgets_flight(boardsim_exe, firmware_elf, mission):
    """The output of one budgets flight of `mission`, and its table as name -> (measured,
    within budget)."""
    require_fit(firmware_elf)
    proc = subprocess.run(
        [sys.executable, str(FIRMWARE / "boardsim-budgets.py"), "--boardsim", str(boardsim_exe),
         "--elf", str(firmware_elf), "--mission", str(MISSIONS / mission)],
        capture_output=True, text=True, timeout=3000,
    )
    out = proc.stdout + proc.stderr
    table = {}
    for line in proc.stdout.splitlines():
        m = ROW_RE.match(line.strip())
        if m:
            table[m["name"]] = (m["got"], m["verdict"] == "ok")
    print(out)
    return out, table


def mission_succeeded(out, items):
    """The flight's summary line, checked: the mission a SUCCESS with all `items` reached."""
    m = SUMMARY_RE.search(out)
    assert m is not None, out[-4000:]
    assert m["result"] == "SUCCESS", out[-4000:]
    assert m["got"] == m["of"] == str(items), m.group(0)
    return m


def within_budget(table, row):
    """The budgets table has `row`, and it is within its budget."""
    assert row in table, table
    assert table[row][1], f"{row}: {table[row][0]}"


@pytest.fixture(scope="module")
def hover_box_flight(boardsim_exe, firmware_elf):  # noqa: F811 (fixture argument)
    return budgets_flight(boardsim_exe, firmware_elf, "hover-box.plan")


@pytest.fixture(scope="module")
def survey_flight(boardsim_exe, firmware_elf):  # noqa: F811 (fixture argument)
    if os.environ.get("PACFLYER_BOARDSIM_SURVEY") != "1":
        pytest.skip("the VTOL survey takes 10-15 wall minutes: PACFLYER_BOARDSIM_SURVEY=1 flies it")
    return budgets_flight(boardsim_exe, firmware_elf, "vtol-survey.plan")


def test_hover_box_mission_flies_to_the_landing_on_the_board(hover_box_flight):
    out, _ = hover_box_flight
    m = mission_succeeded(out, 7)
    # The plan flies its box at 20 m above home.
    assert abs(float(m["alt"]) - 20.0) <= 1.0, m.group(0)
    # On the plant's truth, as the SITL's summary (test_sitl_process.py): the height at each
    # item reached and the landing against the land item's point.
    alt_err = re.search(r"max altitude error (\d+\.\d) m at the items reached", out)
    assert alt_err and float(alt_err.group(1)) <= 1.0, m.group(0)
    landing = re.search(r"landing error (\d+\.\d) m", out)
    assert landing and float(landing.group(1)) <= 3.0, m.group(0)
    assert "the firmware STOPPED" not in out
    assert re.search(r"bus faults: MS5611 commands while converting 0, MS5611 empty ADC reads 0, "
                     r"SPI bytes with both chips selected 0", out), out[-2000:]


def test_memory_budgets_with_every_driver(hover_box_flight):
    _, table = hover_box_flight
    for row in ("SRAM static + worst stack", "flash"):
        within_budget(table, row)


def test_cpu_load_in_flight_is_within_budget(hover_box_flight):
    """Average load while armed (awake cycles / all, interrupts included) <= 60 %."""
    _, table = hover_box_flight
    within_budget(table, "average load (armed)")


def test_worst_main_loop_step_in_flight(hover_box_flight):
    """The longest awake run while armed (main loop and interrupts, no sleep between) <= 8 ms,
    80 % of the 10 ms fast period."""
    _, table = hover_box_flight
    within_budget(table, "worst main-loop step (armed)")


def test_vtol_survey_flies_to_the_landing_on_the_board(survey_flight):
    """Transition, the cruise legs, the back transition and the landing: all 8 items (before
    the held GPS fix had a hold limit, the transition's longer fast step left it no room, it was
    never fused and the board landed at "Position lost")."""
    out, _ = survey_flight
    m = mission_succeeded(out, 8)
    assert abs(float(m["alt"]) - 50.0) <= 3.0, m.group(0)
    assert "the firmware STOPPED" not in out


def test_vtol_survey_cpu_load_is_within_budget(survey_flight):
    _, table = survey_flight
    within_budget(table, "average load (armed)")


@pytest.mark.xfail(strict=True, reason="the fixed-wing outer control half (3.9-4.5 ms) after a fast "
                   "step does not fit the 8 ms: firmware/README.md, 'The VTOL survey's budgets'")
def test_vtol_survey_worst_main_loop_step(survey_flight):
    _, table = survey_flight
    within_budget(table, "worst main-loop step (armed)")
