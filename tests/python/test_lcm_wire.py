# SPDX-License-Identifier: Apache-2.0
"""The wire contract: every LCM type round-trips between C++ (Debian LCM) and Python (PyPI lcm),
and the PyPI runtime decodes what the C++ library sends over real UDP multicast."""

from __future__ import annotations

import struct
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from bimproj import msgs

SELFTEST_TYPES = [
    "pose3d_t", "lidar_scan_t", "odometry_t", "surface_t", "mesh_t", "site_map_t", "mark_t",
    "outline_t", "layout_item_t", "goal_t", "plan_t", "nav_goal_t", "command_t", "status_t",
    "projector_frame_t", "camera_frame_t", "alignment_t", "map_plane_t", "plane_match_t", "plane_opening_t",
    "relocalization_t", "surface_residual_t", "command_ack_t", "run_summary_t", "run_goal_t",
    "layout_check_t", "layout_check_item_t", "coverage_t", "zone_region_t",
]


def test_every_lcm_file_has_a_python_class_and_selftest_sample() -> None:
    lcm_dir = Path(__file__).resolve().parents[2] / "lcmtypes"
    names = sorted(p.stem for p in lcm_dir.glob("*.lcm"))
    assert names == sorted(msgs.TYPES)
    assert sorted(SELFTEST_TYPES) == names


def test_channels_are_generated_from_one_list() -> None:
    assert msgs.channels.LIDAR_SCAN == "BIMPROJ_LIDAR_SCAN"
    assert msgs.channels.TYPES["BIMPROJ_STATUS"] == "status_t"
    assert set(msgs.channels.TYPES.values()) <= set(msgs.TYPES)


def test_cpp_to_python_to_cpp_byte_identical(tmp_path: Path, bin_dir: Path) -> None:
    cpp, py, back = tmp_path / "cpp", tmp_path / "py", tmp_path / "back"
    for d in (cpp, py, back):
        d.mkdir()
    subprocess.run([str(bin_dir / "bimproj-lcm-selftest"), "encode", str(cpp)], check=True)
    for name in SELFTEST_TYPES:
        data = (cpp / f"{name}.bin").read_bytes()
        msg = msgs.TYPES[name].decode(data)
        again = msg.encode()
        assert again == data, f"{name}: Python re-encoding differs from C++ encoding"
        (py / f"{name}.bin").write_bytes(again)
    # Spot-check decoded values, so that "identical bytes" cannot hide a shared misreading.
    scan = msgs.TYPES["lidar_scan_t"].decode((cpp / "lidar_scan_t.bin").read_bytes())
    assert scan.seq == 42 and scan.sensor == "os1-32"
    assert tuple(scan.points[1]) == (-1.5, 0.25, 9.75)
    assert list(scan.ring) == [0, 15, 31] and list(scan.time_offset_us) == [0, 50000, 99999]
    plan = msgs.TYPES["plan_t"].decode((cpp / "plan_t.bin").read_bytes())
    assert plan.items[0].marks[1].text == "Socket A \u00e9"
    assert plan.goals[0].item_guids == ["socket-1", "grille-1"]
    assert (plan.goals[0].storey_guid, plan.goals[0].floor_z) == ("273g3wqLzDtfYIl7qqkgcO", 2.7)
    assert plan.goals[0].pitch == -0.25
    nav = msgs.TYPES["nav_goal_t"].decode((cpp / "nav_goal_t.bin").read_bytes())
    assert (nav.yaw_tolerance, nav.pitch_tolerance) == (0.05, 0.0125)
    status = msgs.TYPES["status_t"].decode((cpp / "status_t.bin").read_bytes())
    assert status.state == msgs.TYPES["status_t"].STATE_PROJECTING and status.planes_matched == 18
    al = msgs.TYPES["alignment_t"].decode((cpp / "alignment_t.bin").read_bytes())
    assert al.outcome == al.OUTCOME_AMBIGUOUS and al.planes[0].openings[0].width == 0.9
    assert al.matches[0].surface_guid == "2O2Fr$t4X7Zf8NOew3FLOH" and al.planes[1].num_hull == 0
    assert status.check_worst_error_mm == 1.25
    assert status.scans_shed == 77
    assert status.coverage.walls == 1 and status.coverage.walls_wanted == 3 and status.coverage.missing.startswith("1 of 3")
    assert al.coverage.ready == 1 and al.zone.startswith("plan zone") and al.zone_discarded == 12
    assert plan.zone_margin == 1.0 and plan.zone[0].name == "Room 1" and [list(v) for v in plan.zone[0].xy][2] == [7.0, 6.0]
    lc = msgs.TYPES["layout_check_t"].decode((cpp / "layout_check_t.bin").read_bytes())
    assert lc.items[0].guid == "socket-1" and lc.items[0].outcome == lc.items[0].OUTCOME_FAILED
    assert lc.items[2].reason.startswith("light found") and list(lc.unconstrained[0]) == [0, 0, 1, 0, 0, 0]
    assert msgs.channels.TYPES["BIMPROJ_LAYOUT_CHECK"] == "layout_check_t"
    cmd = msgs.TYPES["command_t"].decode((cpp / "command_t.bin").read_bytes())
    assert cmd.nonce == -1234567890123 and len(cmd.mac) == 32
    subprocess.run([str(bin_dir / "bimproj-lcm-selftest"), "reencode", str(py), str(back)], check=True)
    for name in SELFTEST_TYPES:
        assert (back / f"{name}.bin").read_bytes() == (cpp / f"{name}.bin").read_bytes(), name


def test_python_built_messages_decode_in_cpp(tmp_path: Path, bin_dir: Path) -> None:
    m = msgs.TYPES
    scan = m["lidar_scan_t"]()
    scan.utime, scan.seq, scan.frame, scan.sensor = 5, 6, "lidar", "os1-64"
    scan.num_points, scan.points = 2, [(0.5, 1.5, 2.5), (3.0, 4.0, 5.0)]
    odo = m["odometry_t"]()
    odo.utime, odo.frame, odo.child_frame = 7, "map", "base"
    odo.pose.orientation = [1.0, 0.0, 0.0, 0.0]
    site = m["site_map_t"]()
    s = m["surface_t"]()
    s.guid, s.ifc_class, s.label, s.normal, s.offset = "G", "IfcSlab", s.LABEL_FLOOR, [0.0, 0.0, 1.0], 0.0
    s.num_vertices, s.vertices, s.num_rings, s.ring_start = 3, [(0, 0, 0), (1, 0, 0), (0, 1, 0)], 1, [0]
    site.num_surfaces, site.surfaces = 1, [s]
    built = {"lidar_scan_t": scan, "odometry_t": odo, "site_map_t": site}
    inp, out = tmp_path / "in", tmp_path / "out"
    inp.mkdir()
    out.mkdir()
    # reencode wants every type: fill the rest with default-constructed messages
    for name in SELFTEST_TYPES:
        msg = built.get(name) or m[name]()
        if hasattr(msg, "data"):
            msg.data = b""  # lcm-gen 1.3.1 defaults byte arrays to "" (str), which Python 3 cannot encode
        (inp / f"{name}.bin").write_bytes(msg.encode())
    subprocess.run([str(bin_dir / "bimproj-lcm-selftest"), "reencode", str(inp), str(out)], check=True)
    for name in SELFTEST_TYPES:
        assert (out / f"{name}.bin").read_bytes() == (inp / f"{name}.bin").read_bytes(), name


def test_truncated_message_is_rejected_by_cpp(tmp_path: Path, bin_dir: Path) -> None:
    cpp = tmp_path / "cpp"
    cpp.mkdir()
    subprocess.run([str(bin_dir / "bimproj-lcm-selftest"), "encode", str(cpp)], check=True)
    data = (cpp / "lidar_scan_t.bin").read_bytes()
    (cpp / "lidar_scan_t.bin").write_bytes(data[:-5])
    out = tmp_path / "out"
    out.mkdir()
    r = subprocess.run([str(bin_dir / "bimproj-lcm-selftest"), "reencode", str(cpp), str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 1 and "decode failed: lidar_scan_t" in r.stderr
    with pytest.raises(struct.error):
        msgs.TYPES["lidar_scan_t"].decode(data[:-5])


RECEIVER = textwrap.dedent(
    """
    import select, sys, time, lcm
    from bimproj import msgs
    url, expected = sys.argv[1], sys.argv[2].split(",")
    lc = lcm.LCM(url)
    got = {}
    def handler(channel, data):
        name = channel[len("SELFTEST_"):]
        got[name] = msgs.TYPES[name].decode(data)
    lc.subscribe("SELFTEST_.*", handler)
    print("ready", flush=True)
    deadline = time.time() + 20
    while time.time() < deadline and set(got) != set(expected):
        r, _, _ = select.select([lc.fileno()], [], [], 0.2)
        if r:
            lc.handle()
    missing = sorted(set(expected) - set(got))
    if missing:
        print("missing: " + ",".join(missing), file=sys.stderr)
        sys.exit(1)
    assert got["lidar_scan_t"].points[2][0] == 1000.0
    assert got["site_map_t"].surfaces[1].guid == "3vB2YO$MX4xv5uCqZZG05x"
    print("received %d types" % len(got), flush=True)
    """
)


def test_pypi_lcm_decodes_what_debian_lcm_cpp_sends(tmp_path: Path, bin_dir: Path, netns: str) -> None:
    script = tmp_path / "recv.py"
    script.write_text(RECEIVER)
    url = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
    # Receiver first, then the C++ sender publishes every type several times (UDP may drop).
    cmd = (
        netns
        + f"{sys.executable} {script} '{url}' {','.join(SELFTEST_TYPES)} & rpid=$!; sleep 1; "
        + f"{bin_dir / 'bimproj-lcm-selftest'} publish '{url}' 20; wait $rpid"
    )
    r = subprocess.run(["unshare", "--net", "sh", "-c", cmd], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"received {len(SELFTEST_TYPES)} types" in r.stdout
