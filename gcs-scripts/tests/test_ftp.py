"""MAVLink FTP against the real SITL: MAVProxy's parameter download (its default fetch tries
FTP first, `@PARAM/param.pck?withdefaults=1`) completes by FTP without "FTP: request timed
out", with the values the parameter protocol gives; pymavlink's FTP client lists `@PARAM`,
reads `param.pck` with its own read size (80 bytes, so the padding differs from MAVProxy's 239)
and gets a file that decodes to those values and whose CRC32 is the one the vehicle reports."""

import struct

import pytest

import gcslib
from clients import mavproxy


def _decode(data):
    from MAVProxy.modules.lib import param_ftp

    pdata = param_ftp.ftp_param_decode(data)
    assert pdata is not None, "MAVProxy's param_ftp could not decode the file"
    return {n.decode(): v for (n, v, _t) in pdata.params}, pdata.defaults


@pytest.mark.timeout(60)
def test_mavproxy_fetches_the_parameters_by_ftp(sitl, tmp_path):
    m = gcslib.connect(f"udpin:127.0.0.1:{sitl.udp}")
    gcslib.param_set(m, "WP_LOITER_RAD", 77.5)
    by_protocol = gcslib.param_list(m)
    parm = tmp_path / "ftp.parm"
    with mavproxy(sitl.tcp, tmp_path, "param,ftp") as (child, log):
        child.expect(r"Received (\d+) parameters \(ftp\)", timeout=20)
        assert int(child.match.group(1)) == len(by_protocol)
        child.sendline(f"param save {parm}")
        child.expect(r"Saved \d+ parameters to")
        text = "".join(log)
    assert "FTP: request timed out" not in text, text[-2000:]
    got = gcslib.read_parm_file(parm)
    assert set(got) == set(by_protocol)
    for name, v in by_protocol.items():
        assert got[name] == pytest.approx(v, rel=1e-6, abs=1e-6), name
    assert got["WP_LOITER_RAD"] == 77.5


@pytest.mark.timeout(60)
def test_pymavlink_ftp_lists_reads_and_checks_the_parameter_file(sitl, tmp_path):
    from pymavlink import mavftp

    m = gcslib.connect(f"tcp:127.0.0.1:{sitl.tcp}")
    by_protocol = gcslib.param_list(m)
    ftp = mavftp.MAVFTP(m, m.target_system, m.target_component)

    ret = ftp.cmd_list(["@PARAM"])  # waits for the replies itself
    assert ret.error_code == 0, ret
    entries = {e.name: e for e in ftp.list_result}
    assert set(entries) == {"param.pck"}, entries

    local = tmp_path / "param.pck"
    ftp.cmd_get(["@PARAM/param.pck?withdefaults=1", str(local)])
    ret = ftp.process_ftp_reply("OpenFileRO", timeout=10)
    assert ret.error_code == 0, ret
    data = local.read_bytes()
    magic, num, total = struct.unpack("<HHH", data[:6])
    assert (magic, num, total) == (0x671C, len(by_protocol), len(by_protocol))
    values, defaults = _decode(data)
    assert set(values) == set(by_protocol)
    for name, v in by_protocol.items():
        assert values[name] == pytest.approx(v, rel=1e-6, abs=1e-6), name
    assert defaults is not None and len(defaults) == len(by_protocol)

    # The file without defaults, as listed: its size is the listing's (239-byte reads).
    plain = tmp_path / "plain.pck"
    ftp.ftp_settings.burst_read_size = 239
    ftp.cmd_get(["@PARAM/param.pck", str(plain)])
    assert ftp.process_ftp_reply("OpenFileRO", timeout=10).error_code == 0
    assert plain.stat().st_size == entries["param.pck"].size_b
    # CalcFileCRC32 (sent by hand: pymavlink's client does not return the value): ArduPilot's
    # crc_crc32 over the bytes, MAVProxy's local_file_crc form.
    import zlib

    want = zlib.crc32(plain.read_bytes(), 0xFFFFFFFF) ^ 0xFFFFFFFF
    name = b"@PARAM/param.pck"
    payload = struct.pack("<HBBBBBBI", 40, 9, 14, len(name), 0, 0, 0, 0) + name
    m.mav.file_transfer_protocol_send(0, m.target_system, m.target_component,
                                      list(payload.ljust(251, b"\0")))
    reply = gcslib.wait_msg(m, "FILE_TRANSFER_PROTOCOL", 5,
                            cond=lambda r: bytes(r.payload[:6])[5] == 14)
    seq, session, opcode, size = struct.unpack("<HBBB", bytes(reply.payload[:5]))
    assert (seq, session, opcode, size) == (41, 9, 128, 4)
    assert struct.unpack("<I", bytes(reply.payload[12:16]))[0] == want
