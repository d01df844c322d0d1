# SPDX-License-Identifier: Apache-2.0
"""The lcm-spy types jar (build/java/bimproj-lcmtypes.jar, docs/lcm-spy.md): every channel's type
is in it and decodes. Headless: a real lcm-logger records one message per channel (bare names and a
robot's prefixed names) over LCM in a private network namespace, and tests/java/DecodeLog.java looks
each one up by fingerprint in lcm-spy's own LCMTypeDatabase, started as Debian's lcm-spy starts
(`-cp lcm.jar`, the types jar from $CLASSPATH) — the documented `CLASSPATH=... lcm-spy`."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from conftest import BUILD, ROOT

LCM_JAR = Path("/usr/share/java/lcm.jar")
JAR = BUILD / "java" / "bimproj-lcmtypes.jar"


def publish_every_channel(url: str, robot: str) -> None:
    """Runs in the namespace: one default message of each channel's type, bare and for `robot`,
    a few times over (lcm-logger is already listening)."""
    import time

    import lcm
    from bimproj import msgs

    lc = lcm.LCM(url)
    for _ in range(3):
        for chans in (msgs.channels.for_robot(""), msgs.channels.for_robot(robot)):
            for ch, t in chans.TYPES.items():
                m = msgs.TYPES[t]()
                if getattr(m, "data", None) == "":  # lcm-gen 1.3's default for a byte array
                    m.data = b""
                lc.publish(ch, m.encode())
        time.sleep(0.2)


@pytest.fixture(scope="module")
def java() -> dict[str, str]:
    if not (shutil.which("javac") and shutil.which("java") and LCM_JAR.is_file()):
        pytest.skip("no JDK or no /usr/share/java/lcm.jar (apt-get install default-jdk-headless liblcm-java): "
                    "the optional jar is not built")
    assert JAR.is_file(), f"a JDK and lcm.jar are here, so the build must have made {JAR}"
    return {"javac": shutil.which("javac") or "", "java": shutil.which("java") or ""}


def _decode(java: dict[str, str], classes: Path, log: Path, jar: Path, channels: list[str]) -> subprocess.CompletedProcess[str]:
    # As /usr/bin/lcm-spy runs: lcm.jar on -cp, the user's types from $CLASSPATH.
    return subprocess.run([java["java"], "-cp", f"{LCM_JAR}:{classes}", "DecodeLog", str(log), *channels],
                          capture_output=True, text=True, timeout=120, env=dict(os.environ, CLASSPATH=str(jar)))


def test_types_jar_decodes_every_channel_recorded_by_lcm_logger(java: dict[str, str], netns: str, tmp_path: Path) -> None:
    from bimproj import msgs

    classes = tmp_path / "classes"
    subprocess.run([java["javac"], "-nowarn", "-cp", str(LCM_JAR), "-d", str(classes), str(ROOT / "tests" / "java" / "DecodeLog.java")],
                   check=True, capture_output=True, timeout=300)
    log = tmp_path / "all.lcmlog"
    url = "udpm://239.255.76.67:7667?ttl=0"
    pub = (f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); "
           f"import test_lcm_spy_jar as t; t.publish_every_channel({url!r}, 'R1')")
    sh = (netns + f"lcm-logger -q --lcm-url='{url}' {log} & L=$!; sleep 1; {sys.executable} -c \"$0\"; s=$?; "
          "sleep 0.5; kill -INT $L; wait $L; exit $s")
    r = subprocess.run(["unshare", "--net", "sh", "-c", sh, pub], capture_output=True, text=True, timeout=120, env=dict(os.environ))
    assert r.returncode == 0 and log.is_file(), (r.returncode, r.stderr[-2000:])
    every = list(msgs.channels.TYPES) + list(msgs.channels.for_robot("R1").TYPES)
    d = _decode(java, classes, log, JAR, every)
    assert d.returncode == 0, d.stdout + d.stderr[-2000:]
    ok = [ln for ln in d.stdout.splitlines() if ln.startswith("OK ")]
    assert len(ok) == len(every) == 2 * len(set(msgs.channels.TYPES.values())), d.stdout
    for ln in ok:
        _, ch, cls = ln.split()
        assert cls == "bimproj." + msgs.channels.for_robot("R1" if "/" in ch else "").TYPES[ch], ln

    # The check fails when a type is missing from the jar: the same log against a jar without status_t.
    partial = tmp_path / "partial.jar"
    with zipfile.ZipFile(JAR) as src, zipfile.ZipFile(partial, "w") as dst:
        for item in src.infolist():
            if item.filename != "bimproj/status_t.class":
                dst.writestr(item, src.read(item.filename))
    d = _decode(java, classes, log, partial, every)
    assert d.returncode == 1 and "FAIL BIMPROJ_STATUS: no class in the jar" in d.stdout, d.stdout
    assert "FAIL R1/BIMPROJ_STATUS: no class in the jar" in d.stdout and "OK BIMPROJ_PLAN bimproj.plan_t" in d.stdout


def test_jar_holds_a_class_for_every_lcm_file(java: dict[str, str]) -> None:
    names = {p.stem for p in (ROOT / "lcmtypes").glob("*.lcm")}
    with zipfile.ZipFile(JAR) as z:
        have = {Path(n).stem for n in z.namelist() if n.startswith("bimproj/") and n.endswith(".class")}
    assert names <= have, names - have
