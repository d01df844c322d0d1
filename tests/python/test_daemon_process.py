# SPDX-License-Identifier: Apache-2.0
"""Process tests of the real bimprojd (DESIGN.md §7.2): each scenario in _daemon_rig.py runs
with the daemon and an LCM client inside one private network namespace, so no packet can
leave the machine."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import SLOWDOWN

HERE = Path(__file__).resolve().parent

SCENARIOS = [
    "status_bad_input_sigterm",
    "auth",
    "goto_before_alignment_via_cli",
    "resume_goto_dark",
    "refuses_open_key_file",
    "pose_valid_needs_accepted_odometry",
    "lit_only_projecting_then_black_at_once",
    "blank_command_and_sigterm_black_at_once_lcm_camera",
    "pose_jump_without_twist_voids_the_stand",
]


@pytest.mark.parametrize("name", SCENARIOS)
def test_daemon_process(name: str, netns: str, bin_dir: Path, tmp_path: Path) -> None:
    code = (f"import sys; sys.path.insert(0, {str(HERE)!r}); import _daemon_rig as r; "
            f"from pathlib import Path; r.scenario_{name}(Path({str(bin_dir)!r}), Path({str(tmp_path)!r}))")
    env = dict(os.environ)
    r = subprocess.run(["unshare", "--net", "sh", "-c", netns + f"exec {sys.executable} -c \"$0\"", code],
                       capture_output=True, text=True, timeout=120 * SLOWDOWN, env=env)
    assert r.returncode == 0, f"scenario {name} failed:\n{r.stdout}\n{r.stderr}"


def test_safe_state_drives_outputs_dark_and_reports_a_missing_chip(bin_dir: Path, tmp_path: Path) -> None:
    # memq:// is in-process LCM: nothing reaches any network here.
    conf = tmp_path / "c.conf"
    conf.write_text("lcm.url = memq://\ndisplay.width = 8\ndisplay.height = 8\n")
    r = subprocess.run([str(bin_dir / "bimprojd"), "--config", str(conf), "--safe-state"],
                       capture_output=True, text=True, timeout=30 * SLOWDOWN)
    assert r.returncode == 0 and "outputs driven dark" in r.stderr, r.stderr
    conf.write_text("lcm.url = memq://\ngpio.backend = gpiod\ngpio.chip = /dev/bimproj-no-chip\n"
                    "gpio.blank_line = 1\ngpio.interlock_line = 2\n")
    r = subprocess.run([str(bin_dir / "bimprojd"), "--config", str(conf), "--safe-state"],
                       capture_output=True, text=True, timeout=30 * SLOWDOWN)
    assert r.returncode == 4, r.stderr
    assert "gpio: cannot open chip '/dev/bimproj-no-chip'" in r.stderr
    assert "could not drive every output dark" in r.stderr
    # The service itself refuses to start without its GPIO chip (after the key file check).
    keys = tmp_path / "keys"
    keys.write_text("ops " + "ab" * 16 + "\n")
    keys.chmod(0o600)
    conf.write_text(conf.read_text() + f"auth.key_file = {keys}\nstate.dir = {tmp_path}\n")
    r = subprocess.run([str(bin_dir / "bimprojd"), "--config", str(conf)], capture_output=True, text=True, timeout=30 * SLOWDOWN)
    assert r.returncode == 4 and "gpio: cannot open chip" in r.stderr, r.stderr


def test_safe_state_works_when_the_rest_of_the_config_is_broken(bin_dir: Path, tmp_path: Path) -> None:
    """ExecStopPost after a crash: a setting out of range, an unknown key or a garbled line
    elsewhere in the file must not keep --safe-state from driving the outputs dark."""
    conf = tmp_path / "c.conf"
    broken = "align.min_support = 7\nbogus.key = 1\nthis line has no equals sign\n"
    conf.write_text(broken + "lcm.url = memq://\ndisplay.width = 8\ndisplay.height = 8\n")
    r = subprocess.run([str(bin_dir / "bimprojd"), "--config", str(conf), "--check-config"],
                       capture_output=True, text=True, timeout=30 * SLOWDOWN)
    assert r.returncode == 3, r.stderr  # the service itself refuses this file
    r = subprocess.run([str(bin_dir / "bimprojd"), "--config", str(conf), "--safe-state"],
                       capture_output=True, text=True, timeout=30 * SLOWDOWN)
    assert r.returncode == 0 and "outputs driven dark" in r.stderr, r.stderr
    # It did read the GPIO keys among the broken lines: it tries the configured chip.
    conf.write_text(broken + "lcm.url = memq://\ngpio.backend = gpiod\ngpio.chip = /dev/bimproj-no-chip\n"
                    "gpio.blank_line = 1\ngpio.interlock_line = 2\n")
    r = subprocess.run([str(bin_dir / "bimprojd"), "--config", str(conf), "--safe-state"],
                       capture_output=True, text=True, timeout=30 * SLOWDOWN)
    assert r.returncode == 4 and "gpio: cannot open chip '/dev/bimproj-no-chip'" in r.stderr, r.stderr
    # A config it cannot read at all (here a directory): it says so and exits 3 (in a private
    # network namespace: the black frame then goes to the default bus, which is not there).
    r = subprocess.run(["unshare", "--net", str(bin_dir / "bimprojd"), "--config", str(tmp_path), "--safe-state"],
                       capture_output=True, text=True, timeout=30 * SLOWDOWN)
    assert r.returncode == 3 and f"{tmp_path}: not a regular file" in r.stderr, r.stderr


def test_no_egl_is_a_clear_start_error(bin_dir: Path, tmp_path: Path) -> None:
    """Without a usable EGL (here: glvnd pointed at no vendor library) bimprojd refuses to start and
    says so, instead of running with a projector that can never light."""
    (tmp_path / "state").mkdir()
    keys = tmp_path / "keys"
    keys.write_text("ops " + bytes(range(32)).hex() + "\n")
    keys.chmod(0o600)
    conf = tmp_path / "c.conf"  # memq:// is in-process LCM: nothing reaches any network here.
    conf.write_text(f"lcm.url = memq://\ndisplay.width = 8\ndisplay.height = 8\nauth.key_file = {keys}\n"
                    f"state.dir = {tmp_path / 'state'}\n")
    env = dict(os.environ, __EGL_VENDOR_LIBRARY_FILENAMES=str(tmp_path / "no-such-vendor.json"))
    r = subprocess.run([str(bin_dir / "bimprojd"), "--config", str(conf)], capture_output=True, text=True,
                       timeout=20 * SLOWDOWN, env=env)
    assert r.returncode == 4, (r.returncode, r.stderr)
    assert "display: no EGL/OpenGL ES 3 for the layout renderer" in r.stderr, r.stderr


def _start(bin_dir: Path, tmp_path: Path, conf_lines: str) -> subprocess.CompletedProcess[str]:
    (tmp_path / "state").mkdir(exist_ok=True)
    keys = tmp_path / "keys"
    keys.write_text("ops " + bytes(range(32)).hex() + "\n")
    keys.chmod(0o600)
    conf = tmp_path / "c.conf"  # memq:// is in-process LCM: nothing reaches any network here.
    conf.write_text(f"lcm.url = memq://\ndisplay.width = 8\ndisplay.height = 8\nauth.key_file = {keys}\n"
                    f"state.dir = {tmp_path / 'state'}\n" + conf_lines)
    check = subprocess.run([str(bin_dir / "bimprojd"), "--config", str(conf), "--check-config"], capture_output=True,
                           text=True, timeout=20 * SLOWDOWN)
    assert check.returncode == 0, check.stderr  # built in: the configuration is fine, the hardware is not
    return subprocess.run([str(bin_dir / "bimprojd"), "--config", str(conf)], capture_output=True, text=True,
                          timeout=20 * SLOWDOWN)


def test_kms_without_a_drm_node_is_a_clear_start_error(bin_dir: Path, tmp_path: Path) -> None:
    """This machine has no /dev/dri: display.backend = kms refuses to start and says which node is missing;
    a file that is not a DRM node (/dev/null) is named as such."""
    r = _start(bin_dir, tmp_path, "display.backend = kms\ndisplay.device = /dev/dri/bimproj-no-card\n")
    assert r.returncode == 4, (r.returncode, r.stderr)
    assert "error: kms: no DRM device node /dev/dri/bimproj-no-card (No such file or directory)" in r.stderr, r.stderr
    r = _start(bin_dir, tmp_path, "display.backend = kms\ndisplay.device = /dev/null\n")
    assert r.returncode == 4 and "error: kms: /dev/null is not a DRM device node (want /dev/dri/cardN)" in r.stderr, r.stderr


def test_v4l2_without_a_camera_is_a_clear_start_error(bin_dir: Path, tmp_path: Path) -> None:
    r = _start(bin_dir, tmp_path, "camera.backend = v4l2\ncamera.device = /dev/bimproj-no-video\n")
    assert r.returncode == 4, (r.returncode, r.stderr)
    assert "error: camera: v4l2: no device /dev/bimproj-no-video (No such file or directory)" in r.stderr, r.stderr
    r = _start(bin_dir, tmp_path, "camera.backend = v4l2\ncamera.device = /dev/null\n")
    assert r.returncode == 4 and "error: camera: v4l2: /dev/null is not a V4L2 device (VIDIOC_QUERYCAP: " in r.stderr, r.stderr
