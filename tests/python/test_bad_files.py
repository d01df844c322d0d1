# SPDX-License-Identifier: Apache-2.0
"""Issue 13: bad files through every command line — one clear line, the documented exit code,
never a traceback, nothing half-written.

The corpus is made here from the generated lab model (always) and from the shared real models
(when ../shared/data/ifc is there): IFC files cut short with a valid trailer, cut mid-entity,
dangling references, a wrong or missing schema, NaN / huge coordinates, zero-area faces,
missing units; planner configs, projector profiles, plan directories, scenarios and daemon
configs that are binary, impossible or malformed. And the plan directory itself: `--out` that is
a file, under a file, read-only, full, or someone else's directory.
"""

from __future__ import annotations

import errno
import hashlib
import os
import re
import shlex
import subprocess
from pathlib import Path
from typing import Any

import pytest
from bimproj.planning.labmodel import LabParams, generate_lab
from bimproj.planning.plan import PlanRequest, plan
from bimproj.planning.plandir import PlanOutputError

EXIT_FAILED, EXIT_USAGE, EXIT_MISSING, EXIT_FORMAT, EXIT_NO_BASE, EXIT_NOT_SERVED = 1, 2, 3, 4, 6, 8
ROOT = Path(__file__).resolve().parents[2]
IS_ROOT = os.geteuid() == 0


@pytest.fixture(scope="module")
def lab(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    d = tmp_path_factory.mktemp("badfiles-lab")
    path = d / "lab.ifc"
    _, truth = generate_lab(path, LabParams())
    cache = d / "cache"
    good = d / "good-plan"
    plan(PlanRequest(path, good, date=truth.params.task_date, cache_dir=cache, png=False))  # fills the cache
    return {"ifc": path, "date": truth.params.task_date.isoformat(), "cache": cache, "plan": good, "dir": d}


def run(bin_dir: Path, prog: str, *args: str, cache: Path | None = None, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    env.pop("BIMPROJ_DEBUG", None)
    if cache is not None:
        env["BIMPROJ_CACHE_DIR"] = str(cache)
    return subprocess.run([str(bin_dir / prog), *args], capture_output=True, text=True, timeout=timeout, env=env)


def one_line(r: subprocess.CompletedProcess[str], code: int, needle: str = "", prefix: str = "bimproj: error: ") -> str:
    lines = r.stderr.strip().splitlines()
    assert r.returncode == code, (r.returncode, code, r.stderr[-1500:])
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr, r.stderr[-1500:]
    assert len(lines) == 1 and lines[0].startswith(prefix), r.stderr[-1500:]
    assert needle in lines[0], (needle, lines[0])
    return lines[0]


def tree(d: Path) -> dict[str, str]:
    """Every file under d with its SHA-256: 'nothing changed' is this staying equal."""
    return {str(p.relative_to(d)): hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "dir"
            for p in sorted(d.rglob("*"))} if d.exists() else {}


# ------------------------------------------------------------------------------------ IFC corpus


def _data_lines(text: str) -> tuple[list[str], int, int]:
    lines = text.splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.strip() == "DATA;")
    j = max(k for k, ln in enumerate(lines) if ln.strip() == "ENDSEC;")
    return lines, i, j


def cut_with_trailer(text: str, fraction: float = 0.5, mid_entity: bool = False) -> str:
    """The file cut after `fraction` of its DATA lines, then given a valid trailer again."""
    lines, i, j = _data_lines(text)
    n = i + 1 + int((j - i - 1) * fraction)
    head = lines[:n]
    if mid_entity:
        head.append(lines[n][: len(lines[n]) // 2])
    return "\n".join(head) + "\nENDSEC;\nEND-ISO-10303-21;\n"


def ifc_corpus(lab_text: str) -> dict[str, tuple[str | bytes, int, str]]:
    """name -> (file content, exit code of `bimproj plan`, text the one line must hold)."""
    t = lab_text
    return {
        "cut-half": (cut_with_trailer(t), EXIT_FORMAT, "referenced entity(ies) not in the file"),
        "cut-mid-entity": (cut_with_trailer(t, 0.6, mid_entity=True), EXIT_FORMAT, "truncated or damaged IFC file"),
        "no-trailer": (t[: len(t) // 2], EXIT_FORMAT, "truncated IFC file (no END-ISO-10303-21; trailer)"),
        "dangling-ref": (t.replace("#40=IFCPRODUCTDEFINITIONSHAPE($,$,(#39));", "#40=IFCPRODUCTDEFINITIONSHAPE($,$,(#99999));"),
                         EXIT_FORMAT, "#99999; referenced by #40 IFCPRODUCTDEFINITIONSHAPE"),
        "defined-twice": (t.replace("#33=IFCAXIS2PLACEMENT2D(#32,$);", "#33=IFCAXIS2PLACEMENT2D(#32,$);\n#33=IFCAXIS2PLACEMENT2D(#32,$);"),
                          EXIT_FORMAT, "defined twice"),
        "unknown-entity": (t.replace("#33=IFCAXIS2PLACEMENT2D(#32,$);", "#33=IFCNOSUCHTHING(#32,$);"), EXIT_FORMAT,
                           "#33 IFCNOSUCHTHING"),
        "wrong-schema": (t.replace("FILE_SCHEMA(('IFC4'))", "FILE_SCHEMA(('IFC2X2_FINAL'))"), EXIT_FORMAT,
                         "unsupported schema 'IFC2X2_FINAL'"),
        "no-schema": (t.replace("FILE_SCHEMA(('IFC4'));\n", ""), EXIT_FORMAT, "cannot parse IFC"),
        "nan-coordinate": (t.replace("#25=IFCCARTESIANPOINT((0.,0.,0.));", "#25=IFCCARTESIANPOINT((NAN,0.,0.));"),
                           EXIT_FORMAT, "NaN or infinite number(s) in #25 IFCCARTESIANPOINT"),
        "inf-coordinate": (t.replace("#25=IFCCARTESIANPOINT((0.,0.,0.));", "#25=IFCCARTESIANPOINT((1.E999,0.,0.));"),
                           EXIT_FORMAT, "NaN or infinite"),
        # 1e300 m crashed the base search in libbimproj (segfault) before issue 13
        "huge-coordinate": (t.replace("#42=IFCCARTESIANPOINT((-0.2,-0.2,0.));", "#42=IFCCARTESIANPOINT((1.E300,-0.2,0.));"),
                            EXIT_FORMAT, "#42 IFCCARTESIANPOINT lies 1e+300 m from the origin"),
        "far-coordinate": (t.replace("#25=IFCCARTESIANPOINT((0.,0.,0.));", "#25=IFCCARTESIANPOINT((1.E12,1.E12,0.));"),
                           EXIT_FORMAT, "beyond 1e+09 m"),
        "no-units": (t.replace(",(#11),#6);", ",(#11),$);"), EXIT_FORMAT, "no length unit"),
        "no-length-unit": (_without_length_unit(t), EXIT_FORMAT, "no length unit"),
        # every rectangle profile flat: no element has a face with area, so nothing has geometry
        "zero-area-faces": (re.sub(r"IFCRECTANGLEPROFILEDEF\(\.AREA\.,\$,(#\d+),([\d.]+),([\d.E+-]+)\)",
                                   r"IFCRECTANGLEPROFILEDEF(.AREA.,$,\1,\2,0.)", t), EXIT_NO_BASE, "has geometry"),
        "nul-byte": (t.encode().replace(b"#33=", b"#3\x003="), EXIT_FORMAT, "truncated or damaged IFC file"),
        "empty": ("", EXIT_FORMAT, "not an IFC file"),
        "binary": (bytes(range(256)) * 8, EXIT_FORMAT, "not an IFC file"),
        "xml": ("<?xml version='1.0'?><ifcXML/>", EXIT_FORMAT, "ifcXML is not supported"),
    }


def _without_length_unit(t: str) -> str:
    """The unit assignment without its LENGTHUNIT (the order of its list varies between runs)."""
    uid = re.search(r"#(\d+)=IFCSIUNIT\(\*,\.LENGTHUNIT\.", t).group(1)  # type: ignore[union-attr]
    return re.sub(r"(IFCUNITASSIGNMENT\(\()([^)]*)", lambda m: m.group(1) + ",".join(
        x for x in m.group(2).split(",") if x != f"#{uid}"), t)


def test_ifc_corpus_through_plan(bin_dir: Path, lab: dict[str, Any], tmp_path: Path) -> None:
    text = lab["ifc"].read_text()
    corpus = ifc_corpus(text)
    for name, (body, code, needle) in corpus.items():
        assert body != text and body != text.encode(), f"{name}: the corpus edit did not apply to the lab model"
        p = tmp_path / f"{name}.ifc"
        (p.write_bytes if isinstance(body, bytes) else p.write_text)(body)  # type: ignore[operator]
        out = tmp_path / f"out-{name}"
        r = run(bin_dir, "bimproj", "plan", str(p), "--date", lab["date"], "--out", str(out),
                "--cache-dir", str(tmp_path / "cache"))
        one_line(r, code, needle)
        if code == EXIT_FORMAT:
            assert not out.exists(), name  # refused before anything is written
    assert not list(tmp_path.glob(".out-*")), "a temporary plan directory was left behind"


def test_truncated_lab_through_tasks_and_sitemap(bin_dir: Path, lab: dict[str, Any], tmp_path: Path) -> None:
    p = tmp_path / "cut.ifc"
    p.write_text(cut_with_trailer(lab["ifc"].read_text()))
    one_line(run(bin_dir, "bimproj", "tasks", str(p)), EXIT_FORMAT, "referenced entity(ies) not in the file")
    out = tmp_path / "x.bpmap"
    one_line(run(bin_dir, "bimproj", "sitemap", "build", str(p), "--out", str(out), "--no-cache"), EXIT_FORMAT,
             "truncated or damaged IFC file")
    assert not out.exists()


@pytest.mark.parametrize("name", ["AC20-FZK-Haus.ifc", "3rooms_Heater_AirTerminal_Table_with_SB.ifc"])
def test_real_models_cut_short_with_a_valid_trailer_are_refused(bin_dir: Path, shared_ifc: Path, tmp_path: Path,
                                                                 name: str) -> None:
    """The probe's case: a real model cut at half of its entities, trailer restored, used to be
    planned from what was left without a word."""
    text = (shared_ifc / name).read_bytes().decode("latin-1")
    p = tmp_path / name
    p.write_bytes(cut_with_trailer(text).encode("latin-1"))
    line = one_line(run(bin_dir, "bimproj", "tasks", str(p)), EXIT_FORMAT, "truncated or damaged IFC file")
    assert "not in the file" in line or "cut, malformed" in line, line
    p.write_bytes(cut_with_trailer(text, 0.7, mid_entity=True).encode("latin-1"))
    one_line(run(bin_dir, "bimproj", "tasks", str(p)), EXIT_FORMAT, "truncated or damaged IFC file")


def test_real_models_are_whole(shared_ifc: Path) -> None:
    """The checks must not refuse a good file: every shared model passes them."""
    import ifcopenshell
    from bimproj.planning.ifccheck import problems
    from bimproj.planning.ifcmodel import open_ifc

    for p in sorted(shared_ifc.glob("*.[iI]fc")):
        f = open_ifc(p)  # raises on any finding
        assert problems(p, ifcopenshell.open(str(p)).wrapped_data.entity_names()) is None
        assert f.by_type("IfcProject")


# ------------------------------------------------------------------------------------ the plan directory


def test_out_that_is_a_file_under_a_file_or_foreign(bin_dir: Path, lab: dict[str, Any], tmp_path: Path) -> None:
    args = ["plan", str(lab["ifc"]), "--date", lab["date"]]
    f = tmp_path / "afile"
    f.write_text("keep me\n")
    one_line(run(bin_dir, "bimproj", *args, "--out", str(f), cache=lab["cache"]), EXIT_FAILED, "exists and is not a directory")
    one_line(run(bin_dir, "bimproj", *args, "--out", str(f / "sub" / "p"), cache=lab["cache"]), EXIT_FAILED,
             f"{f} is a file")
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("my notes\n")
    one_line(run(bin_dir, "bimproj", *args, "--out", str(foreign), cache=lab["cache"]), EXIT_FAILED,
             "not a plan directory (it holds notes.txt)")
    assert f.read_text() == "keep me\n" and (foreign / "notes.txt").read_text() == "my notes\n"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["afile", "mine"]


def test_replanning_replaces_the_whole_directory(bin_dir: Path, lab: dict[str, Any], tmp_path: Path) -> None:
    out = tmp_path / "p"
    args = ["plan", str(lab["ifc"]), "--date", lab["date"], "--out", str(out)]
    assert run(bin_dir, "bimproj", *args, cache=lab["cache"]).returncode == 0
    assert {x.name for x in out.iterdir()} == {"plan.json", "site.bpmap", "plan.png"}
    r = run(bin_dir, "bimproj", *args, "--no-png", cache=lab["cache"])
    assert r.returncode == 0, r.stderr
    # the new directory is what this run wrote: no stale plan.png of the previous plan
    assert {x.name for x in out.iterdir()} == {"plan.json", "site.bpmap"}
    assert [x.name for x in tmp_path.iterdir()] == ["p"], "temporary directory left behind"


def test_a_failure_while_writing_keeps_the_previous_plan(lab: dict[str, Any], tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    """The last file of the directory fails (the disk filled up): the previous plan stays whole."""
    from bimproj.planning import plan as plan_mod

    out = tmp_path / "p"
    req = PlanRequest(lab["ifc"], out, date=dt_date(lab["date"]), cache_dir=lab["cache"])
    plan(req)
    before = tree(out)

    def full(*a: Any, **k: Any) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), "plan.png")

    monkeypatch.setattr(plan_mod, "write_png", full)
    with pytest.raises(PlanOutputError, match="No space left on device"):
        plan(req)
    assert tree(out) == before
    assert [x.name for x in tmp_path.iterdir()] == ["p"]


def dt_date(s: str) -> Any:
    import datetime as dt

    return dt.date.fromisoformat(s)


def _in_mount_ns(script: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["unshare", "--mount", "sh", "-c", script], capture_output=True, text=True, timeout=timeout)


@pytest.fixture()
def mount_ns() -> None:
    if not IS_ROOT:
        pytest.skip("needs root for a private mount namespace (read-only bind mount, small tmpfs)")
    r = _in_mount_ns("mount -t tmpfs none /mnt 2>/dev/null || mount -t tmpfs none /tmp")
    if r.returncode != 0:
        pytest.skip(f"cannot mount in a private mount namespace: {r.stderr.strip()}")


def test_read_only_parent(bin_dir: Path, lab: dict[str, Any], tmp_path: Path) -> None:
    """Root ignores mode bits, so as root the directory is made read-only for real (a read-only
    bind mount in a private mount namespace); otherwise mode 0555 does it."""
    ro = tmp_path / "ro"
    ro.mkdir()
    (ro / "p").mkdir()
    for n in ("plan.json", "site.bpmap"):
        (ro / "p" / n).write_bytes((lab["plan"] / n).read_bytes())
    before = tree(ro)
    cmd = [str(bin_dir / "bimproj"), "plan", str(lab["ifc"]), "--date", lab["date"]]
    env = f"BIMPROJ_CACHE_DIR={shlex.quote(str(lab['cache']))} "
    for out in (ro / "p", ro / "new"):
        line = shlex.join([*cmd, "--out", str(out)])
        if IS_ROOT:
            r = _in_mount_ns(f"mount --bind {ro} {ro} && mount -o remount,ro,bind {ro} && {env}{line}")
            if "mount:" in r.stderr:
                pytest.skip(f"cannot bind-mount read-only here: {r.stderr.strip()}")
        else:
            ro.chmod(0o555)
            try:
                r = subprocess.run(["sh", "-c", env + line], capture_output=True, text=True, timeout=300)
            finally:
                ro.chmod(0o755)
        one_line(r, EXIT_FAILED, f"{ro} is not writable")
    assert tree(ro) == before


def test_full_disk_keeps_the_previous_plan(bin_dir: Path, lab: dict[str, Any], tmp_path: Path, mount_ns: None) -> None:
    """A real ENOSPC: a small tmpfs holds one plan; re-planning into it needs room for a second
    (the new directory is built beside the old one) and fails; the old plan is byte for byte
    what it was and no temporary directory is left."""
    d = tmp_path / "small"
    d.mkdir()
    plan_cmd = shlex.join([str(bin_dir / "bimproj"), "plan", str(lab["ifc"]), "--date", lab["date"], "--out", str(d / "p")])
    env = f"BIMPROJ_CACHE_DIR={shlex.quote(str(lab['cache']))} "
    script = (f"set -e; mount -t tmpfs -o size=4m none {d}; {env}{plan_cmd} > /dev/null; "
              f"sha256sum {d}/p/* > {tmp_path}/before; "
              f"used=$(df -k --output=used {d} | tail -1); mount -o remount,size=$((used + 8))k {d}; "
              f"set +e; {env}{plan_cmd} > /dev/null 2> {tmp_path}/err; echo $? > {tmp_path}/rc; "
              f"sha256sum {d}/p/* > {tmp_path}/after; ls -A {d} > {tmp_path}/ls")
    r = _in_mount_ns(script)
    assert r.returncode == 0, r.stderr
    err = (tmp_path / "err").read_text()
    assert (tmp_path / "rc").read_text().strip() == str(EXIT_FAILED), err
    assert len(err.strip().splitlines()) == 1 and "No space left on device" in err and "Traceback" not in err, err
    assert (tmp_path / "before").read_text() == (tmp_path / "after").read_text()
    assert (tmp_path / "ls").read_text().split() == ["p"]


# ------------------------------------------------------------------------------------ configs and profiles


def config_corpus() -> dict[str, bytes]:
    return {
        "binary.yaml": bytes(range(256)),
        "nul.yaml": b"search:\n  grid_resolution: 0.25\x00\n",
        "impossible-date.yaml": b"search:\n  grid_resolution: 2026-02-30\n",
        "unknown-key.yaml": b"search:\n  grid_resolutoin: 0.25\n",
        "wrong-type.yaml": b"search:\n  grid_resolution: fine\n",
        "nan.yaml": b"search:\n  grid_resolution: .nan\n",
        "not-a-mapping.yaml": b"- 1\n- 2\n",
        "deep.yaml": b"[" * 20000 + b"]" * 20000,
        "bad-yaml.yaml": b"search: [unclosed\n",
        "python-tag.yaml": b"search: !!python/object/apply:os.system ['true']\n",
    }


def test_planner_config_corpus(bin_dir: Path, lab: dict[str, Any], tmp_path: Path) -> None:
    cfgs = config_corpus()
    d = tmp_path / "cfg"
    d.mkdir()
    (d / "a-directory.yaml").mkdir()
    for name, body in cfgs.items():
        (d / name).write_bytes(body)
    for p in sorted(d.iterdir()):
        out = tmp_path / f"out-{p.stem}"
        r = run(bin_dir, "bimproj", "plan", str(lab["ifc"]), "--date", lab["date"], "--out", str(out), "--config", str(p),
                cache=lab["cache"])
        line = one_line(r, EXIT_USAGE)
        assert p.name in line or "planner config: " in line, line  # the file, or the key it sets wrongly
        assert not out.exists(), p.name


def test_render_corpus(bin_dir: Path, lab: dict[str, Any], tmp_path: Path) -> None:
    import json

    good = lab["plan"]
    pose = tmp_path / "pose.json"
    pose.write_text(json.dumps({"T_bim_projector": json.loads((good / "plan.json").read_text())["goals"][0]["T_bim_projector"]}))
    profile = ROOT / "config" / "projector" / "st-1080p.yaml"
    out = tmp_path / "f.png"

    def render(plan_dir: Path, prof: Path = profile, pose_p: Path = pose, out_p: Path = out) -> subprocess.CompletedProcess[str]:
        return run(bin_dir, "bimproj", "render", "--plan", str(plan_dir), "--projector", str(prof), "--pose", str(pose_p),
                   "--out", str(out_p))

    bad_dirs: dict[str, tuple[dict[str, bytes], int, str]] = {
        "no-plan": ({}, EXIT_MISSING, "no plan.json"),
        "binary-plan": ({"plan.json": bytes(range(256))}, 4, "not valid JSON"),
        "truncated-plan": ({"plan.json": (good / "plan.json").read_bytes()[:500]}, 4, "not valid JSON"),
        "not-a-plan": ({"plan.json": b"[1, 2]"}, 4, "not a bimproj plan"),
        "no-site": ({"plan.json": (good / "plan.json").read_bytes()}, EXIT_MISSING, "no site.bpmap"),
    }
    for name, (files, code, needle) in bad_dirs.items():
        d = tmp_path / name
        d.mkdir()
        for fn, body in files.items():
            (d / fn).write_bytes(body)
        one_line(render(d), code, needle)
    for name, body in {**config_corpus(), "flat-wrong.yaml": b"width: -3\n"}.items():
        p = tmp_path / f"prof-{name}"
        p.write_bytes(body)
        one_line(render(good, prof=p), EXIT_USAGE, p.name)
    for name, body in {"binary": bytes(range(256)), "shape": b'{"T_bim_projector": [[1, 2, 3]]}',
                       "nan": b'{"T_bim_projector": [[NaN, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}'}.items():
        p = tmp_path / f"pose-{name}.json"
        p.write_bytes(body)
        one_line(render(good, pose_p=p), EXIT_USAGE, p.name)
    assert not out.exists(), "a refused render wrote its output"
    one_line(render(good, out_p=tmp_path / "no" / "dir" / "f.png"), EXIT_FAILED, "cannot write")
    assert not list(tmp_path.glob("**/.f.png.tmp*"))


# ------------------------------------------------------------------------------------ scenarios, daemon configs


def scenario_corpus(lab_ifc: Path) -> dict[str, bytes]:
    base = (ROOT / "config" / "scenarios" / "lab.yaml").read_text()
    return {
        "binary.yaml": bytes(range(256)),
        "impossible-date.yaml": re.sub(r"(?m)^date:.*$", "date: 2026-02-30", base).encode(),
        "unknown-key.yaml": (base + "\nrobto: {}\n").encode(),
        "nan-seed.yaml": re.sub(r"(?m)^seed:.*$", "seed: .nan", base).encode() if re.search(r"(?m)^seed:", base)
        else (base + "\nseed: .nan\n").encode(),
        "not-a-mapping.yaml": b"- lab\n",
        "deep.yaml": b"[" * 20000 + b"]" * 20000,
        "nul.yaml": base.encode().replace(b"\n", b"\x00\n", 1),
        "missing-model.yaml": re.sub(r"(?m)^model:.*$", "model: /nonexistent/model.ifc", base).encode(),
    }


def test_scenario_corpus_through_sim_check_and_run(bin_dir: Path, lab: dict[str, Any], tmp_path: Path) -> None:
    for name, body in scenario_corpus(lab["ifc"]).items():
        p = tmp_path / name
        p.write_bytes(body)
        one_line(run(bin_dir, "bimproj-sim", "check", str(p), timeout=120), EXIT_USAGE, prefix="bimproj-sim: ")
        out = tmp_path / f"run-{p.stem}"
        one_line(run(bin_dir, "bimproj-sim", "run", str(p), "--out", str(out), timeout=120), EXIT_USAGE,
                 prefix="bimproj-sim: ")
        assert not out.exists(), f"{name}: bimproj-sim run wrote {out} for a scenario it refused"


def test_daemon_config_corpus_through_check_config(bin_dir: Path, tmp_path: Path) -> None:
    good = (ROOT / "config" / "bimprojd.conf").read_bytes()
    corpus = {
        "binary.conf": bytes(range(256)),
        "nul.conf": good.replace(b"\n", b" \x00x\n", 1),
        "duplicate.conf": good + b"\nlcm.url = udpm://239.255.76.67:7667?ttl=0\nlcm.url = udpm://239.255.76.67:7667?ttl=0\n",
        "unknown-key.conf": good + b"\nalign.min_suport = 3\n",
        "no-equals.conf": good + b"\nthis line has no equals sign\n",
        "nan.conf": good + b"\nalign.min_support = nan\n",
        "huge.conf": good + b"\nalign.min_support = 1e308\n",
    }
    (tmp_path / "a-directory.conf").mkdir()
    for name, body in corpus.items():
        (tmp_path / name).write_bytes(body)
    for p in sorted(tmp_path.iterdir()):
        r = run(bin_dir, "bimprojd", "--config", str(p), "--check-config", timeout=60)
        assert r.returncode == 3, (p.name, r.returncode, r.stderr)
        assert "Traceback" not in r.stderr and r.stderr.strip(), (p.name, r.stderr)
        # one line that names the file: the daemon prefixes its journal priority (<3>)
        assert len(r.stderr.strip().splitlines()) == 1, (p.name, r.stderr)
