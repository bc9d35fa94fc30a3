"""Small pymavlink helpers shared by the PacFlyer ground scripts and the end-to-end tests.

Everything here talks to the vehicle the way a ground station does (ArduPilot conventions):
the vehicle identifies as MAV_AUTOPILOT_ARDUPILOTMEGA with ArduPlane mode numbers, mission
item 0 is home, parameters are named at most 16 characters.

Connection strings are pymavlink's: ``udpin:0.0.0.0:14550`` (the SITL sends there),
``tcp:127.0.0.1:5760``.
"""

import json
import math
import os
import time

# MAVLink 2 on the wire (mission_type, extension fields); must be set before the import.
os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil, mavwp  # noqa: E402

mavlink = mavutil.mavlink

#: Our ground-station ids (MAV_COMP_ID_MISSIONPLANNER is what MAVProxy uses too).
GCS_SYSID = 255
GCS_COMPID = 190

MAV_RESULT = {v.name[len("MAV_RESULT_"):]: k for k, v in mavlink.enums["MAV_RESULT"].items()
              if v.name.startswith("MAV_RESULT_")}
MAV_MISSION_RESULT = {k: v.name for k, v in mavlink.enums["MAV_MISSION_RESULT"].items()}


class GcsError(RuntimeError):
    """The vehicle did not answer, or refused."""


def connect(url, timeout=30.0, sysid=1, source_system=GCS_SYSID, signing_key=None):
    """Open ``url`` and wait for the autopilot's HEARTBEAT (component 1 of ``sysid``).
    With ``signing_key`` (32 bytes) every frame sent is MAVLink 2 signed with it."""
    m = mavutil.mavlink_connection(url, source_system=source_system,
                                   source_component=GCS_COMPID, autoreconnect=True)
    if signing_key is not None:
        m.setup_signing(signing_key, sign_outgoing=True)
    deadline = time.time() + timeout
    while time.time() < deadline:
        hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        # pymavlink's wait_heartbeat would accept our own echo or a GCS; insist on the vehicle.
        if hb and hb.get_srcSystem() == sysid and hb.get_srcComponent() == 1 \
                and hb.type != mavlink.MAV_TYPE_GCS:
            m.target_system, m.target_component = sysid, 1
            return m
        if hb is None:
            send_heartbeat(m)  # a TCP link stays silent until the vehicle hears from us
    raise GcsError(f"no HEARTBEAT from system {sysid} on {url} within {timeout} s")


def send_heartbeat(m):
    m.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)


def wait_msg(m, types, timeout=10.0, cond=None, heartbeat=True):
    """Next message of ``types`` (str or list) from the vehicle for which ``cond(msg)`` holds.

    Sends our HEARTBEAT once a second meanwhile (ground stations do; the vehicle's GCS
    failsafe counts on it)."""
    deadline = time.time() + timeout
    last_hb = 0.0
    while True:
        left = deadline - time.time()
        if left <= 0:
            raise GcsError(f"timeout waiting for {types}")
        if heartbeat and time.time() - last_hb > 1.0:
            send_heartbeat(m)
            last_hb = time.time()
        msg = m.recv_match(type=types, blocking=True, timeout=min(left, 0.5))
        if msg is None or msg.get_srcSystem() != m.target_system:
            continue
        if cond is None or cond(msg):
            return msg


def request_streams(m, rate_hz=4):
    """All REQUEST_DATA_STREAM groups at ``rate_hz`` (what MAVProxy does on connect)."""
    m.mav.request_data_stream_send(m.target_system, m.target_component,
                                   mavlink.MAV_DATA_STREAM_ALL, rate_hz, 1)


def set_message_interval(m, msg_id, rate_hz):
    return command(m, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                   [msg_id, 1e6 / rate_hz if rate_hz > 0 else -1])


def command(m, cmd, params=(), timeout=5.0, retries=3):
    """COMMAND_LONG; returns the COMMAND_ACK result (resent when no ACK comes)."""
    p = list(params) + [0.0] * (7 - len(params))
    for _ in range(retries):
        m.mav.command_long_send(m.target_system, m.target_component, cmd, 0, *p)
        try:
            ack = wait_msg(m, "COMMAND_ACK", timeout / retries, cond=lambda a: a.command == cmd)
            return ack.result
        except GcsError:
            continue
    raise GcsError(f"no COMMAND_ACK for command {cmd}")


def mode_number(m, name):
    mapping = m.mode_mapping()
    if not mapping or name not in mapping:
        raise GcsError(f"mode {name} unknown for vehicle type {m.mav_type}: {mapping}")
    return mapping[name]


def mode_name(m):
    """The current mode as the ground station names it (pymavlink's ArduPlane table)."""
    return m.flightmode


def set_mode(m, name, timeout=60.0):
    """DO_SET_MODE ``name`` and wait for the HEARTBEAT to show it. A mode that needs a
    position estimate is refused (FAILED) until the estimator has one: retried until
    ``timeout``; DENIED / UNSUPPORTED end it at once."""
    num = mode_number(m, name)
    deadline = time.time() + timeout
    while True:
        r = command(m, mavlink.MAV_CMD_DO_SET_MODE,
                    [mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, num])
        if r == mavlink.MAV_RESULT_ACCEPTED:
            break
        if r not in (mavlink.MAV_RESULT_FAILED, mavlink.MAV_RESULT_TEMPORARILY_REJECTED) \
                or time.time() > deadline:
            raise GcsError(f"mode {name} refused: result {r}")
        time.sleep(0.5)
    wait_msg(m, "HEARTBEAT", 10, cond=lambda h: h.custom_mode == num)


def set_mode_where(m, name, timeout=10.0):
    """DO_SET_MODE ``name`` once; returns the GLOBAL_POSITION_INT the vehicle streamed last
    before its accepting COMMAND_ACK: where the mode began, to within one stream period, however
    far this ground station lags behind the vehicle (at ``--speedup 50`` a message read late
    from the socket's backlog is seconds of flight old)."""
    num = mode_number(m, name)
    m.mav.command_long_send(m.target_system, m.target_component, mavlink.MAV_CMD_DO_SET_MODE,
                            0, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, num, 0, 0, 0, 0, 0)
    # The last one read already, unless a backlog of later ones precedes the ACK.
    where = m.messages.get("GLOBAL_POSITION_INT")
    while True:
        msg = wait_msg(m, ["GLOBAL_POSITION_INT", "COMMAND_ACK"], timeout)
        if msg.get_type() == "GLOBAL_POSITION_INT":
            where = msg
        elif msg.command == mavlink.MAV_CMD_DO_SET_MODE:
            if msg.result != mavlink.MAV_RESULT_ACCEPTED:
                raise GcsError(f"mode {name} refused: result {msg.result}")
            if where is None:
                raise GcsError("no GLOBAL_POSITION_INT streamed before the mode's ACK")
            wait_msg(m, "HEARTBEAT", 10, cond=lambda h: h.custom_mode == num)
            return where


def vtol_takeoff(m, alt_m):
    """MAV_CMD_NAV_VTOL_TAKEOFF to ``alt_m`` above home, climbing where the vehicle stands
    (latitude, longitude and yaw NaN); the COMMAND_ACK result."""
    return command(m, mavlink.MAV_CMD_NAV_VTOL_TAKEOFF,
                   [0, 0, 0, math.nan, math.nan, math.nan, alt_m])


def guided_vtol_takeoff(m, alt_m, attempts=3):
    """GUIDED, arm, and MAV_CMD_NAV_VTOL_TAKEOFF to ``alt_m``, which must be accepted (the
    climb has begun when this returns).

    DISARM_DELAY (10 s) disarms an idle vehicle on the ground, which at ``--speedup 50`` is
    0.2 s of wall time: a ground station slowed by a loaded machine can send the take-off
    after it, and the take-off is then refused because the vehicle is disarmed. As a pilot
    would, this arms again and repeats; a refusal while still armed is an error at once."""
    set_mode(m, "GUIDED")
    for _ in range(attempts):
        arm(m)
        r = vtol_takeoff(m, alt_m)
        if r == mavlink.MAV_RESULT_ACCEPTED or is_armed(wait_msg(m, "HEARTBEAT", 5)):
            break
    assert r == mavlink.MAV_RESULT_ACCEPTED, r


def messages_over(m, msg_type, secs, timeout=10.0):
    """The ``msg_type`` messages for ``secs`` of vehicle time (their ``time_boot_ms``), from
    the next one on."""
    out = []
    first = wait_msg(m, msg_type, timeout)
    while True:
        msg = wait_msg(m, msg_type, timeout)
        out.append(msg)
        if (msg.time_boot_ms - first.time_boot_ms) / 1000.0 >= secs:
            return out


def is_armed(hb):
    return bool(hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)


def arm(m, timeout=120.0, force=False):
    """ARM_DISARM until accepted (pre-arm checks may need the estimator to settle).
    Returns the PreArm texts seen on the way."""
    texts = []
    deadline = time.time() + timeout
    while time.time() < deadline:
        r = command(m, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, [1, 21196 if force else 0])
        if r == mavlink.MAV_RESULT_ACCEPTED:
            wait_msg(m, "HEARTBEAT", 5, cond=is_armed)
            return texts
        t = m.recv_match(type="STATUSTEXT", blocking=True, timeout=1.0)
        if t is not None:
            texts.append(t.text)
    raise GcsError(f"arming refused for {timeout} s: {texts[-5:]}")


def disarm(m, force=False):
    return command(m, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, [0, 21196 if force else 0])


# ---- parameters ---------------------------------------------------------------------------

def param_list(m, timeout=30.0):
    """PARAM_REQUEST_LIST; returns {name: value} once every index arrived (re-requests the
    missing ones by index, as MAVProxy does)."""
    m.mav.param_request_list_send(m.target_system, m.target_component)
    values, count = {}, None
    seen = set()
    deadline = time.time() + timeout
    last_new = time.time()
    while time.time() < deadline:
        msg = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if msg is not None and msg.get_srcSystem() == m.target_system:
            count = msg.param_count
            if msg.param_index not in seen:
                last_new = time.time()
            seen.add(msg.param_index)
            values[msg.param_id] = msg.param_value
        if count is not None and len(seen) >= count:
            return values
        if count is not None and time.time() - last_new > 1.0:
            for i in range(count):
                if i not in seen:
                    m.mav.param_request_read_send(m.target_system, m.target_component, b"", i)
            last_new = time.time()
    raise GcsError(f"parameter list incomplete: {len(seen)} of {count}")


def param_get(m, name, timeout=5.0):
    for _ in range(3):
        m.mav.param_request_read_send(m.target_system, m.target_component, name.encode(), -1)
        try:
            return wait_msg(m, "PARAM_VALUE", timeout / 3, cond=lambda p: p.param_id == name).param_value
        except GcsError:
            continue
    raise GcsError(f"no PARAM_VALUE for {name}")


def param_set(m, name, value, timeout=5.0):
    """PARAM_SET; returns the value the vehicle reports back (unchanged if it refused)."""
    for _ in range(3):
        m.mav.param_set_send(m.target_system, m.target_component, name.encode(), float(value),
                             mavlink.MAV_PARAM_TYPE_REAL32)
        try:
            return wait_msg(m, "PARAM_VALUE", timeout / 3, cond=lambda p: p.param_id == name).param_value
        except GcsError:
            continue
    raise GcsError(f"no PARAM_VALUE after setting {name}")


def read_parm_file(path):
    """``NAME VALUE`` per line (MAVProxy / Mission Planner .parm; ``#`` comments, commas ok)."""
    out = {}
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            parts = line.replace(",", " ").split()
            if len(parts) < 2:
                raise ValueError(f"{path}:{n}: expected NAME VALUE")
            out[parts[0]] = float(parts[1])
    return out


def write_parm_file(path, values):
    with open(path, "w") as f:
        for name in sorted(values):
            f.write(f"{name:<16} {values[name]:.9g}\n")


# ---- missions -----------------------------------------------------------------------------

GLOBAL_FRAMES = {0, 3, 5, 6, 10, 11}


class Item:
    """One MISSION_ITEM_INT (x/y in 1e-7 deg for global frames)."""
    FIELDS = ("seq", "frame", "command", "current", "autocontinue",
              "param1", "param2", "param3", "param4", "x", "y", "z")

    def __init__(self, **kw):
        for k in self.FIELDS:
            setattr(self, k, kw[k])

    def key(self):
        """Comparable tuple; NaN params compare equal to NaN."""
        def norm(v):
            return "nan" if isinstance(v, float) and math.isnan(v) else round(float(v), 4)
        return tuple(norm(getattr(self, k)) if k.startswith("param") or k == "z"
                     else int(getattr(self, k)) for k in self.FIELDS if k != "current")

    def __repr__(self):
        return "Item(" + ", ".join(f"{k}={getattr(self, k)}" for k in self.FIELDS) + ")"


def _xy(frame, v):
    if frame in GLOBAL_FRAMES:
        return int(round(v * 1e7))
    return int(round(v)) if frame == 2 else int(round(v * 1e4))


def load_mission(path):
    """Items (item 0 = home) from a ``QGC WPL 110`` file or a QGroundControl ``.plan``."""
    with open(path) as f:
        text = f.read()
    if text.lstrip().startswith("{"):
        return _load_plan(json.loads(text))
    loader = mavwp.MAVWPLoader()
    loader.load(path)
    items = []
    for i in range(loader.count()):
        w = loader.wp(i)
        items.append(Item(seq=i, frame=w.frame, command=w.command, current=w.current,
                          autocontinue=w.autocontinue, param1=w.param1, param2=w.param2,
                          param3=w.param3, param4=w.param4, x=_xy(w.frame, w.x),
                          y=_xy(w.frame, w.y), z=w.z))
    return items


def _load_plan(plan):
    mission = plan["mission"]
    lat, lon, alt = mission["plannedHomePosition"]
    items = [Item(seq=0, frame=0, command=16, current=0, autocontinue=1, param1=0.0,
                  param2=0.0, param3=0.0, param4=0.0, x=_xy(0, lat), y=_xy(0, lon), z=alt)]
    jump = {}
    for it in mission["items"]:
        if it.get("type") != "SimpleItem":
            raise ValueError(f"unsupported plan item type {it.get('type')}")
        p = [float("nan") if v is None else float(v) for v in it["params"]]
        jump[it.get("doJumpId")] = len(items)
        items.append(Item(seq=len(items), frame=it["frame"], command=it["command"], current=0,
                          autocontinue=int(it.get("autoContinue", True)), param1=p[0],
                          param2=p[1], param3=p[2], param4=p[3], x=_xy(it["frame"], p[4]),
                          y=_xy(it["frame"], p[5]), z=p[6]))
    for it in items:
        if it.command == mavlink.MAV_CMD_DO_JUMP:
            it.param1 = float(jump[int(it.param1)])
    return items


def _list_item(seq, command, frame, lat, lon, z=0.0, param1=0.0):
    return Item(seq=seq, frame=frame, command=command, current=0, autocontinue=1,
                param1=float(param1), param2=0.0, param3=0.0, param4=0.0,
                x=_xy(frame, lat), y=_xy(frame, lon), z=float(z))


def load_plan_fence(path):
    """The fence items (MAV_MISSION_TYPE_FENCE) of a QGroundControl ``.plan``'s "geoFence":
    each polygon as its vertices (param1 = vertex count), each circle, then the breach return
    point, as QGroundControl uploads them. Empty when the plan has no fence."""
    with open(path) as f:
        fence = json.load(f).get("geoFence", {})
    items = []
    frame = mavlink.MAV_FRAME_GLOBAL
    for poly in fence.get("polygons", []):
        cmd = (mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION if poly.get("inclusion", True)
               else mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
        vertices = poly["polygon"]
        for lat, lon in vertices:
            items.append(_list_item(len(items), cmd, frame, lat, lon, param1=len(vertices)))
    for c in fence.get("circles", []):
        cmd = (mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION if c.get("inclusion", True)
               else mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION)
        lat, lon = c["circle"]["center"]
        items.append(_list_item(len(items), cmd, frame, lat, lon, param1=c["circle"]["radius"]))
    ret = fence.get("breachReturn")
    if ret:
        items.append(_list_item(len(items), mavlink.MAV_CMD_NAV_FENCE_RETURN_POINT, frame,
                                ret[0], ret[1], z=ret[2] if len(ret) > 2 else 0.0))
    return items


def load_plan_rally(path):
    """The rally points (MAV_MISSION_TYPE_RALLY) of a ``.plan``'s "rallyPoints" (lat, lon,
    altitude above home, as QGroundControl writes them)."""
    with open(path) as f:
        points = json.load(f).get("rallyPoints", {}).get("points", [])
    frame = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
    return [_list_item(i, mavlink.MAV_CMD_NAV_RALLY_POINT, frame, lat, lon, z=alt)
            for i, (lat, lon, alt) in enumerate(points)]


def mission_upload(m, items, timeout=30.0, mission_type=0):
    """MISSION_COUNT, answer each MISSION_REQUEST_INT / MISSION_REQUEST, return the ACK
    type (MAV_MISSION_ACCEPTED = 0). ``mission_type``: MAV_MISSION_TYPE (1 fence, 2 rally)."""
    m.mav.mission_count_send(m.target_system, m.target_component, len(items), mission_type)
    deadline = time.time() + timeout
    kinds = ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"]
    while time.time() < deadline:
        msg = wait_msg(m, kinds, deadline - time.time(),
                       cond=lambda r: r.mission_type == mission_type)
        if msg.get_type() == "MISSION_ACK":
            return msg.type
        it = items[msg.seq]
        m.mav.mission_item_int_send(m.target_system, m.target_component, it.seq, it.frame,
                                    it.command, it.current, it.autocontinue, it.param1,
                                    it.param2, it.param3, it.param4, it.x, it.y, it.z,
                                    mission_type)
    raise GcsError("mission upload: no MISSION_ACK")


def mission_download(m, timeout=30.0, count_timeout=5.0, mission_type=0, item_timeout=1.0):
    """MISSION_REQUEST_LIST, then every item by MISSION_REQUEST_INT; each request is sent
    again after ``item_timeout`` s without its answer, as ground stations do on a lossy link.
    ``count_timeout``: how long to wait for the MISSION_COUNT (longer for a vehicle that runs
    slower than real time, such as the board simulator). ``mission_type`` as for upload."""
    count_deadline = time.time() + count_timeout
    while True:
        m.mav.mission_request_list_send(m.target_system, m.target_component, mission_type)
        left = count_deadline - time.time()
        try:
            count = wait_msg(m, "MISSION_COUNT", max(min(item_timeout, left), 0.01),
                             cond=lambda c: c.mission_type == mission_type).count
            break
        except GcsError:
            if time.time() >= count_deadline:
                raise GcsError(f"no MISSION_COUNT in {count_timeout} s") from None
    items = []
    deadline = time.time() + timeout
    for seq in range(count):
        while True:
            if time.time() > deadline:
                raise GcsError(f"mission download stuck at item {seq}")
            m.mav.mission_request_int_send(m.target_system, m.target_component, seq,
                                           mission_type)
            try:
                w = wait_msg(m, "MISSION_ITEM_INT", item_timeout,
                             cond=lambda w: w.seq == seq and w.mission_type == mission_type)
                break
            except GcsError:
                continue
        items.append(Item(seq=w.seq, frame=w.frame, command=w.command, current=w.current,
                          autocontinue=w.autocontinue, param1=w.param1, param2=w.param2,
                          param3=w.param3, param4=w.param4, x=w.x, y=w.y, z=w.z))
    m.mav.mission_ack_send(m.target_system, m.target_component, mavlink.MAV_MISSION_ACCEPTED,
                           mission_type)
    return items


def mission_clear(m, mission_type=0):
    m.mav.mission_clear_all_send(m.target_system, m.target_component, mission_type)
    return wait_msg(m, "MISSION_ACK", 5, cond=lambda a: a.mission_type == mission_type).type


def distance_m(lat1_e7, lon1_e7, lat2_e7, lon2_e7):
    """Flat-earth horizontal distance between two points in 1e-7 degrees."""
    k = 6371000.0 * math.pi / 180.0 * 1e-7
    dn = (lat2_e7 - lat1_e7) * k
    de = (lon2_e7 - lon1_e7) * k * math.cos(math.radians(lat1_e7 * 1e-7))
    return math.hypot(dn, de)
