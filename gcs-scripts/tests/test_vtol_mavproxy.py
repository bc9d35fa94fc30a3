"""VTOL flight through MAVProxy 1.8.75's own shell (pexpect, as ArduPilot's autotest drives it)
on the SITL's TCP server: the fixed-wing and Q mode names go through MAVProxy's ArduPlane
table both ways (``mode FBWA`` / ``mode RTL`` / ``mode QLOITER`` sent, the prompt decoded back
from the HEARTBEAT), and the transitions show in EXTENDED_SYS_STATE (``status``).

MAVProxy has no VTOL transition command of its own (no ``vtol``/``qtransition`` in 1.8.75's
modules), so the transition is ``long DO_VTOL_TRANSITION 4``, as its users type it.

Paced at 20x real time rather than lockstep-max: DISARM_DELAY (10 s simulated) must not run
out between the ACK of the arming and MAVProxy's next command."""

import pytest

from clients import mavproxy

#: Simulated seconds per wall-clock second (see the module text).
SPEEDUP = "20"


def vtol_state(child):
    """(vtol_state, landed_state) of the last EXTENDED_SYS_STATE, as ``status`` prints it."""
    child.sendline("status EXTENDED_SYS_STATE")
    child.expect(r"EXTENDED_SYS_STATE \{vtol_state : (\d), landed_state : (\d)\}")
    return int(child.match.group(1)), int(child.match.group(2))


def states_become(child, want, wall_s=3.0):
    """Ask ``status`` until (vtol_state, landed_state) is ``want`` (the message the STATUSTEXT
    announced may be a stream period behind); the last answer either way."""
    import time

    deadline = time.time() + wall_s
    got = vtol_state(child)
    while got != want and time.time() < deadline:
        time.sleep(0.1)
        got = vtol_state(child)
    return got


@pytest.mark.timeout(90)
def test_mavproxy_vtol_modes_and_transitions(sitl_factory, tmp_path):
    sitl = sitl_factory(speedup=SPEEDUP).start()
    with mavproxy(sitl.tcp, tmp_path, "mode,cmdlong,arm,misc,rc", timeout=30) as (child, log):
        child.expect(r"QSTABILIZE> ")
        child.expect(r"GPS lock")
        # On the ground, disarmed: the transition is refused with a reason.
        child.sendline("long DO_VTOL_TRANSITION 4")
        child.expect(r"COMMAND_ACK: DO_VTOL_TRANSITION: DENIED")
        child.expect(r"AP: Command refused: not armed")
        # FBWA is a known name and may be selected disarmed, but cannot be armed in.
        child.sendline("mode FBWA")
        child.expect(r"FBWA> ")
        child.sendline("arm throttle")
        child.expect(r"AP: PreArm: Mode not armable")
        child.sendline("mode GUIDED")
        child.expect(r"GUIDED> ")
        child.sendline("arm throttle")
        child.expect(r"COMPONENT_ARM_DISARM: ACCEPTED")
        # Armed on the ground: no fixed-wing mode.
        child.sendline("mode FBWA")
        child.expect(r"COMMAND_ACK: DO_SET_MODE: FAILED")
        child.expect(r"AP: Mode change failed: on ground")
        child.sendline("takeoff 30")
        child.expect(r"COMMAND_ACK: NAV_TAKEOFF: ACCEPTED")
        child.expect(r"AP: Takeoff complete")
        assert states_become(child, (3, 2)) == (3, 2), "MC, in air"

        child.sendline("long DO_VTOL_TRANSITION 4")
        child.expect(r"COMMAND_ACK: DO_VTOL_TRANSITION: ACCEPTED")
        child.expect(r"AP: Transition started")
        child.expect(r"AP: Transition done")
        assert states_become(child, (4, 2)) == (4, 2), "FW, in air"
        # MAVProxy's setspeed is DO_CHANGE_SPEED param1 0: an airspeed, here within limits.
        child.sendline("setspeed 18")
        child.expect(r"COMMAND_ACK: DO_CHANGE_SPEED: ACCEPTED")
        child.sendline("long DO_CHANGE_SPEED 0 99")
        child.expect(r"COMMAND_ACK: DO_CHANGE_SPEED: DENIED")

        child.sendline("mode FBWA")
        child.expect(r"FBWA> ")
        child.sendline("mode RTL")
        child.expect(r"RTL> ")
        assert vtol_state(child)[0] == 4, "RTL from FW flies home in FW"
        # A Q mode chosen in FW: the back transition, then QLOITER holds (the throttle stick
        # centred first, as on ArduPilot: the receiver's idle throttle is low, a descent).
        child.sendline("rc 3 1500")
        child.sendline("mode QLOITER")
        child.expect(r"QLOITER> ")
        child.expect(r"AP: Back transition done")
        assert states_become(child, (3, 2)) == (3, 2), "MC, in air"
        child.sendline("mode QLAND")
        child.expect(r"QLAND> ")
        child.expect(r"AP: Disarming: landed", timeout=60)
        assert states_become(child, (3, 1)) == (3, 1), "MC, on the ground"
        text = "".join(log)
        assert "Unknown mode" not in text and "Transition failed" not in text, text[-2000:]
    assert sitl.proc.poll() is None
