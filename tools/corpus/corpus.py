#!/usr/bin/env python3
"""incflat corpus runner (`make corpus`): the whole pipeline on every shared mesh.

For every mesh of ../shared/meshes/index.json (all folders, dirty/ included;
large/ only with --with-large) it runs

    make run MESH=<mesh> OUT=out/corpus/runs

(the Makefile is the source of truth for the stage command lines) under a
timeout, classifies the outcome, checks that a failing stage left no partial
artifact behind, and for successes reads the PARM summary
(`incflat-inspect --json param.art`) and the independent evaluator's verdict
(`evalparam.py param.obj --input IN.obj --json`). It writes
out/corpus/CORPUS.md and out/corpus/corpus.json (rewritten after every mesh, so
an interrupted run still leaves a report).

Outcomes (strict):
  ok                            exit 0, every output present, no NaN anywhere
  invalid input (typed error)   a stage exited 2 with an error message
  numerical failure             a stage exited 3 (with a message)
  I/O/internal error            a stage exited 1 (listed as a bug: internal errors should not happen on readable files)
  CRASH                         exit 101, "panicked at" in the output, a signal (or shell exit >= 128), or any other exit code
  TIMEOUT                       the run exceeded --timeout (the whole process group is killed)
  BAD OUTPUT                    exit 0 but an output is missing or contains NaN / inf, or the evaluator rejects param.obj
Bugs (listed at the top of CORPUS.md): CRASH, TIMEOUT, BAD OUTPUT, I/O/internal
error, an error exit without a message, and any partial output left behind by a
failed stage.

Infrastructure trouble (another engineer rebuilding the binaries during the
run: "cannot decode the payload", a failed `cargo build`, a binary missing for a
moment) is retried (--retries, default 2) and recorded in the row.

    python3 tools/corpus/corpus.py                    # everything but large/ (~5-10 min)
    python3 tools/corpus/corpus.py --with-large       # + igea_268k
    python3 tools/corpus/corpus.py --small            # small/ and dirty/ only (CI)
    python3 tools/corpus/corpus.py --only fan3,torus_4k --timeout 60

Python 3 standard library only (the evaluator, a separate process, needs numpy
and scipy). Runs one mesh at a time.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common  # noqa: E402
from common import REPO  # noqa: E402

DEFAULT_MESHES = common.SHARED / "meshes"
DEFAULT_EVAL = common.SHARED / "eval" / "evalparam.py"
DEFAULT_BIN = "target/release"  # the Makefile's BIN (PROFILE=release)
SMALL_FOLDERS = ("small", "dirty")
LARGE_FOLDERS = ("large",)

# Stages in pipeline order: id, the make target's file (relative to the mesh's
# folder), the files the stage writes.
STAGES = [
    ("mesh-io import", "mesh.art", ["mesh.art"]),
    ("discrete-geometry", "geometry.art", ["geometry.art"]),
    ("cone-flatten", "candidates.art", ["candidates.art", "candidates.stats.json"]),
    ("cone-round", "cones.art", ["cones.art"]),
    ("cross-field", "field.art", ["field.art"]),
    ("arap-global", "param.art", ["param.art"]),
    ("mesh-io export obj", "param.obj", ["param.obj"]),
    ("mesh-io export glb", "param.glb", ["param.glb"]),
    ("incflat-report", "report/index.html", ["report/"]),
]
STAGE_BY_TARGET = {t: s for s, t, _ in STAGES}
STAGE_OUTPUTS = {s: outs for s, _, outs in STAGES}
STAGE_ORDER = [s for s, _, _ in STAGES]
REQUIRED_OK = ["mesh.art", "geometry.art", "candidates.art", "candidates.stats.json", "cones.art", "field.art",
               "param.art", "param.obj", "param.glb", "report/index.html"]

OK = "ok"
TYPED = "invalid input (typed error)"
NUMERIC = "numerical failure"
INTERNAL = "I/O/internal error"
CRASH = "CRASH"
TIMEOUT = "TIMEOUT"
BAD = "BAD OUTPUT"
INFRA = "INFRA"  # only if retries ran out: build failed, binaries swapped mid-run
OUTCOME_ORDER = [OK, TYPED, NUMERIC, INTERNAL, CRASH, TIMEOUT, BAD, INFRA]

MAKE_ERR = re.compile(r"^make(?:\[\d+\])?: \*\*\* \[(?:(?:[^\]]*?):\d+: )?(?P<target>[^\]]+)\] (?P<what>.+)$")
MAKE_DELETING = re.compile(r"^make(?:\[\d+\])?: \*\*\* Deleting file '(?P<file>[^']+)'")
# Output that means the binaries changed under the run (another engineer rebuilding), not a mesh problem.
INFRA_PATTERNS = ["cannot decode the payload", "Text file busy"]


def stage_of_command(line: str, bin_prefix: str):
    """The stage id of an echoed recipe line, or None."""
    s = line.strip()
    if not s.startswith(bin_prefix):
        return None
    toks = s.split()
    name = os.path.basename(toks[0])
    if name == "mesh-io":
        sub = toks[1] if len(toks) > 1 else ""
        if sub == "export":
            return "mesh-io export glb" if "--glb" in toks else "mesh-io export obj"
        return "mesh-io import"
    if name == "cone-round":
        return "cone-round"
    return name


def _no_core():
    """No core files in the repository when a stage crashes."""
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))


def run_streamed(cmd, cwd, timeout):
    """Run cmd in its own process group; returns (rc, [(t, line)], timed_out, wall)."""
    t0 = time.monotonic()
    # Under `make corpus` the parent's MAKEFLAGS (-s, -n, -j, variable overrides) would reach the inner
    # `make run`; the stage parsing needs the echoed recipes, so the inner make starts clean (common.start).
    proc = common.start(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, preexec_fn=_no_core)
    lines = []

    def reader():
        for raw in proc.stdout:
            lines.append((time.monotonic() - t0, raw.decode("utf-8", "replace").rstrip("\n")))

    th = threading.Thread(target=reader, daemon=True)
    th.start()
    timed_out = common.wait_or_kill(proc, timeout)
    th.join(timeout=30)
    return proc.returncode, lines, timed_out, time.monotonic() - t0


def list_files(d: Path):
    if not d.is_dir():
        return []
    return sorted(str(p.relative_to(d)) + ("/" if p.is_dir() else "") for p in d.rglob("*"))


def allowed(rel: str, outputs):
    for o in outputs:
        if o.endswith("/"):
            if rel == o or rel.startswith(o):
                return True
        elif rel == o:
            return True
    return False


def first_error_line(text_lines):
    """The first line that names the error: a panic, `error:`, else the first non-empty line."""
    for i, l in enumerate(text_lines):
        if "panicked at" in l:
            nxt = text_lines[i + 1].strip() if i + 1 < len(text_lines) else ""
            return (l.strip() + (" " + nxt if nxt else "")).strip()
    for l in text_lines:
        if re.match(r"^\s*(error|Error|ERROR)\b", l):
            return l.strip()
    for l in text_lines:
        if l.strip():
            return l.strip()
    return ""


def nonfinite_leaves(x, path=""):
    """Paths of None / NaN / inf leaves under x (serde_json and the evaluator write NaN as null)."""
    out = []
    if isinstance(x, dict):
        for k, v in x.items():
            out += nonfinite_leaves(v, f"{path}.{k}" if path else k)
    elif isinstance(x, list):
        for i, v in enumerate(x):
            out += nonfinite_leaves(v, f"{path}[{i}]")
    elif x is None or (isinstance(x, float) and not math.isfinite(x)):
        out.append(path)
    return out


def obj_nonfinite(path: Path):
    """(count, first line number) of v/vt lines with a non-finite or unparsable number."""
    bad, first = 0, None
    with open(path, "rb") as f:
        for n, raw in enumerate(f, 1):
            if not (raw.startswith(b"v ") or raw.startswith(b"vt ")):
                continue
            for tok in raw.split()[1:]:
                try:
                    ok = math.isfinite(float(tok))
                except ValueError:
                    ok = False
                if not ok:
                    bad += 1
                    first = first or n
                    break
    return bad, first


def eval_input(mesh: Path, scratch: Path):
    """An OBJ the evaluator can read for --input (the mesh itself when it is OBJ), or None
    (glTF, or a conversion failure: then no --input check)."""
    return common.obj_for_evaluator(mesh, scratch / (mesh.stem + ".input.obj"))[0]


# --- one mesh --------------------------------------------------------------------------------------------------

def analyse_make(lines, rc, timed_out, bin_prefix):
    """Split make's merged output into stages; find the failing stage and its exit code."""
    stages = []  # [stage, t_start, [lines]]
    build = None  # [t_start, t_end]
    pre = []
    make_err = None
    deleted = []
    continued = False  # the previous echoed recipe line ended in a backslash
    for t, l in lines:
        if continued:
            continued = l.rstrip().endswith("\\")
            continue
        m = MAKE_ERR.match(l)
        if m:
            make_err = (m.group("target"), m.group("what"))
            continue
        m = MAKE_DELETING.match(l)
        if m:
            deleted.append(m.group("file"))
            continue
        st = stage_of_command(l, bin_prefix)
        if st is not None:
            if build is not None and build[1] is None:
                build[1] = t
            stages.append([st, t, []])
            continued = l.rstrip().endswith("\\")
            continue
        if l.startswith("cargo build") or l.startswith("cargo "):
            build = [t, None]
            continue
        if stages:
            stages[-1][2].append(l)
        else:
            pre.append(l)
    return stages, build, pre, make_err, deleted


def classify(res, stages, pre, make_err, rc, timed_out, all_text):
    """Fill res['outcome'], failing stage, exit code, error line. Returns True if it should be retried."""
    panic = "panicked at" in all_text
    infra = [p for p in INFRA_PATTERNS if p in all_text]
    res["panic"] = panic
    if timed_out:
        res["outcome"] = TIMEOUT
        res["failed_stage"] = stages[-1][0] if stages else "build"
        res["exit_code"] = None
        res["error"] = f"no result after {res['timeout_s']:.0f} s (killed)"
        return False
    if rc == 0:
        return False  # outputs are checked by the caller
    if make_err is None:
        res["outcome"] = INFRA
        res["failed_stage"] = "make"
        res["exit_code"] = rc
        res["error"] = first_error_line(pre + [l for s in stages for l in s[2]]) or f"make exited {rc}"
        return True
    target, what = make_err
    if target == "build" or (not stages and "cargo" in all_text):
        res["outcome"] = INFRA
        res["failed_stage"] = "build"
        res["exit_code"] = None
        res["error"] = first_error_line(pre) or what
        return True
    rel = target
    d = res["_dir"]
    if rel.startswith(d + "/"):
        rel = rel[len(d) + 1:]
    stage = STAGE_BY_TARGET.get(rel, stages[-1][0] if stages else rel)
    res["failed_stage"] = stage
    out_lines = stages[-1][2] if stages and stages[-1][0] == stage else []
    res["stage_output"] = out_lines[-40:]
    m = re.match(r"^Error (\d+)", what)
    code = int(m.group(1)) if m else None
    res["exit_code"] = code
    msg = first_error_line(out_lines)
    res["error"] = msg
    if code is None:
        # make names the signal instead of an exit code ("Segmentation fault (core dumped)", "Killed", ...)
        res["signal"] = what
        res["exit_code"] = f"signal: {what}"
        res["outcome"] = CRASH
        res["error"] = (msg + " | " if msg else "") + f"killed by signal: {what}"
        return False
    if code in (126, 127):
        res["outcome"] = INFRA
        res["error"] = msg or f"exit {code} (binary missing or not executable)"
        return True
    if infra:
        res["outcome"] = INFRA
        res["infra"] = infra
        return True
    if panic or code == 101:
        res["outcome"] = CRASH
    elif code >= 128:
        res["outcome"] = CRASH
        res["signal"] = f"shell exit {code} (signal {code - 128})"
    elif code == 2:
        res["outcome"] = TYPED
        if not msg:
            res.setdefault("bugs", []).append("exit 2 without an error message")
    elif code == 3:
        res["outcome"] = NUMERIC
        if not msg:
            res.setdefault("bugs", []).append("exit 3 without an error message")
    elif code == 1:
        res["outcome"] = INTERNAL
        res.setdefault("bugs", []).append("I/O/internal error (exit 1)")
    else:
        res["outcome"] = CRASH
        res.setdefault("bugs", []).append(f"unexpected exit code {code}")
    return False


def check_partial(res, dir_path: Path, stages, deleted):
    """On failure: every file left must belong to a stage that completed; the failing stage wrote nothing."""
    failed = res.get("failed_stage")
    done = [s[0] for s in stages if s[0] != failed]
    if res["outcome"] == TIMEOUT and stages:
        done = [s[0] for s in stages[:-1]]
    ok_outputs = [o for s in done for o in STAGE_OUTPUTS.get(s, [])]
    files = list_files(dir_path)
    leftover = [f for f in files if not f.endswith("/") and not allowed(f, ok_outputs)]
    missing = [o for o in ok_outputs if not o.endswith("/") and not (dir_path / o).exists()]
    res["files_left"] = files
    res["partial_output"] = leftover
    res["make_deleted"] = deleted
    if missing:
        res["missing_from_completed_stages"] = missing
    if leftover:
        res.setdefault("bugs", []).append("partial output left behind: " + ", ".join(leftover))


def run_eval(evaluator: Path, obj: Path, inp, timeout):
    cmd = ["python3", str(evaluator), str(obj)]
    if inp is not None:
        cmd += ["--input", str(inp)]
    cmd.append("--json")
    t0 = time.monotonic()
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"rc": None, "error": f"evaluator timed out after {timeout:.0f} s"}, time.monotonic() - t0
    out = {"rc": r.returncode}
    try:
        out["json"] = json.loads(r.stdout) if r.stdout.strip() else None
    except json.JSONDecodeError:
        out["json"] = None
    if r.returncode != 0:
        out["error"] = first_error_line(r.stderr.splitlines()) or (out["json"] or {}).get("error", "")
    return out, time.monotonic() - t0


def summarize_eval(d):
    """The evaluator verdict: seamless, cones, flipped, NaN leaves."""
    dist = d.get("distortion", {}).get("raw", {})
    iso = dist.get("isometric", {})
    seams = d.get("seams", {})
    cones = d.get("cones", {})
    hist = cones.get("cone_k_histogram") or {}
    # Fields that are null by design are not NaN: genus of a non-manifold mesh, seam statistics without seams.
    nan_paths = [p for p in nonfinite_leaves({"distortion": d.get("distortion"), "cones": {
        k: v for k, v in cones.items() if k in ("cones", "cone_deviation_max", "regular_deviation_max",
                                                 "gauss_bonnet_residual")}})]
    if seams.get("seam_edges", 0):
        nan_paths += ["seams." + p for p in nonfinite_leaves({k: seams.get(k) for k in (
            "angle_deviation_max", "length_ratio_deviation_max")})]
    return {
        "seamless": seams.get("seamless"),
        "seam_edges": seams.get("seam_edges"),
        "angle_deviation_max": seams.get("angle_deviation_max"),
        "length_ratio_deviation_max": seams.get("length_ratio_deviation_max"),
        "translation_deviation_max_rel": (seams.get("chains") or {}).get("translation_deviation_max_rel"),
        "cones": cones.get("cones"),
        "cone_k_histogram": hist,
        # Interior vertices whose UV angle sum is 4 pi, 6 pi, ... (k = 8, 12, ...): the fan wraps around
        # more than once (a branch point) without any flipped triangle.
        "branch_points": sum(v for k, v in hist.items() if int(k) % 4 == 0 and int(k) != 4),
        "gauss_bonnet_residual": cones.get("gauss_bonnet_residual"),
        "flipped": dist.get("flipped"),
        "degenerate": dist.get("degenerate"),
        "mean_distortion": iso.get("mean"),
        "nan": nan_paths,
        "warnings": d.get("warnings", [])[:5],
    }


def check_success(res, dir_path: Path, mesh: Path, args, scratch: Path):
    missing = [f for f in REQUIRED_OK if not (dir_path / f).is_file()]
    problems = []
    if missing:
        problems.append("missing outputs: " + ", ".join(missing))
    tmp_left = [f for f in list_files(dir_path) if f.endswith(".tmp")]
    if tmp_left:
        res.setdefault("bugs", []).append("temporary files left behind: " + ", ".join(tmp_left))
    if (dir_path / "param.art").is_file():
        doc, err = common.inspect_json(args.inspect, dir_path / "param.art")
        if err:
            problems.append(err)
        else:
            s = doc.get("summary", {})
            res["param"] = {
                "cones": s.get("seams", {}).get("cones"),
                "folded_cones": s.get("seams", {}).get("folded_cones"),
                "seam_edges": s.get("seams", {}).get("edges"),
                "max_residual": s.get("seams", {}).get("max_residual"),
                "max_cone_angle_error": s.get("seams", {}).get("max_cone_angle_error"),
                "distortion": s.get("distortion"),
                "arap": s.get("arap"),
                "faces": s.get("faces"),
                "diagnostics": doc.get("provenance", {}).get("diagnostics", []),
            }
            nan = nonfinite_leaves({k: s.get(k) for k in ("distortion", "seams", "arap")})
            if nan:
                problems.append("NaN in param.art summary: " + ", ".join(nan))
    if (dir_path / "param.obj").is_file():
        bad, first = obj_nonfinite(dir_path / "param.obj")
        if bad:
            problems.append(f"param.obj: {bad} v/vt lines with non-finite numbers (first at line {first})")
        inp = eval_input(mesh, scratch)
        ev, t = run_eval(args.evaluator, dir_path / "param.obj", inp, args.timeout)
        verdict = {"input_check": inp is not None, "time_s": round(t, 2)}
        if ev["rc"] == 3 and inp is not None:
            # The import cleaned the mesh (dropped vertices, faces or fixed orientation): rerun without --input.
            verdict["input_mismatch"] = ev.get("error", "")
            ev, t2 = run_eval(args.evaluator, dir_path / "param.obj", None, args.timeout)
            verdict["input_check"] = False
            verdict["time_s"] = round(t + t2, 2)
        verdict["rc"] = ev["rc"]
        if ev["rc"] == 0 and ev.get("json"):
            verdict.update(summarize_eval(ev["json"]))
            if verdict["nan"]:
                problems.append("evaluator: NaN in " + ", ".join(verdict["nan"][:5]))
        else:
            verdict["error"] = ev.get("error", "")
            problems.append(f"evaluator rejected param.obj (exit {ev['rc']}): {verdict['error']}")
        res["eval"] = verdict
    if problems:
        res["outcome"] = BAD
        res["failed_stage"] = res.get("failed_stage") or "(outputs)"
        res["error"] = "; ".join(problems)
        res.setdefault("bugs", []).append("bad output: " + "; ".join(problems))
    else:
        res["outcome"] = OK


def import_findings(stages):
    for s in stages:
        if s[0] == "mesh-io import":
            return [l.strip() for l in s[2] if l.strip()][:12]
    return []


def run_mesh(m, args, scratch: Path):
    name, folder = m["name"], m["folder"]
    mesh = args.meshes / m["file"]
    out_rel = args.runs
    dir_path = REPO / out_rel / mesh.stem if not Path(out_rel).is_absolute() else Path(out_rel) / mesh.stem
    dir_str = f"{out_rel}/{mesh.stem}"
    attempts = []
    for attempt in range(args.retries + 1):
        if not args.keep and dir_path.exists():
            shutil.rmtree(dir_path)
        cmd = [args.make, "--no-silent", *args.make_extra, "run", f"MESH={mesh}", f"OUT={out_rel}"]
        rc, lines, timed_out, wall = run_streamed(cmd, REPO, args.timeout)
        stages, build, pre, make_err, deleted = analyse_make(lines, rc, timed_out, args.bin_prefix)
        all_text = "\n".join(l for _, l in lines)
        res = {"mesh": name, "folder": folder, "file": m["file"], "F": m.get("F"), "V": m.get("V"),
               "command": " ".join(cmd), "rc": rc, "timeout_s": args.timeout, "_dir": dir_str,
               "outcome": None, "failed_stage": None, "exit_code": None, "error": "", "attempt": attempt + 1}
        retry = classify(res, stages, pre, make_err, rc, timed_out, all_text)
        build_s = 0.0
        if build is not None:
            build_s = (build[1] if build[1] is not None else wall) - build[0]
        times = {}
        for i, s in enumerate(stages):
            end = stages[i + 1][1] if i + 1 < len(stages) else wall
            times[s[0]] = round(end - s[1], 3)
        res["wall_s"] = round(wall, 2)
        res["build_s"] = round(build_s, 2)
        res["pipeline_s"] = round(wall - build_s, 2)
        res["stage_s"] = times
        res["stages_run"] = [s[0] for s in stages]
        res["import"] = import_findings(stages)
        if res["outcome"] is None:  # make succeeded
            check_success(res, dir_path, mesh, args, scratch)
        else:
            check_partial(res, dir_path, stages, deleted)
        if retry and attempt < args.retries:
            attempts.append({"outcome": res["outcome"], "stage": res["failed_stage"], "error": res["error"]})
            print(f"corpus:   {name}: {res['outcome']} ({res['failed_stage']}: {res['error']}); retrying in 20 s",
                  flush=True)
            time.sleep(20)
            continue
        break
    if attempts:
        res["retried"] = attempts
    if res["outcome"] == INFRA:
        res.setdefault("bugs", []).append("infrastructure failure after retries: " + res["error"])
    res.pop("_dir", None)
    return res


# --- report ----------------------------------------------------------------------------------------------------

def fmt(x, nd=4):
    return common.fmt(x, nd, nonfinite="NaN")


def md_escape(s: str, limit=220):
    return common.cell(s, limit)


def is_bug(r):
    return r["outcome"] in (CRASH, TIMEOUT, BAD, INTERNAL, INFRA) or bool(r.get("bugs"))


def quality_flags(r):
    flags = []
    if r["outcome"] != OK:
        return flags
    ev, p = r.get("eval", {}), r.get("param", {})
    if ev.get("seamless") is False:
        flags.append("evaluator: not seamless (angle dev %s, length ratio dev %s, translation dev rel %s)" % (
            fmt(ev.get("angle_deviation_max")), fmt(ev.get("length_ratio_deviation_max")),
            fmt(ev.get("translation_deviation_max_rel"))))
    fl = (p.get("distortion") or {}).get("flipped")
    if fl:
        flags.append(f"{fl} flipped triangles")
    if p.get("folded_cones"):
        flags.append(f"{p['folded_cones']} folded cones")
    if ev.get("branch_points"):
        flags.append(f"{ev['branch_points']} branch points (interior vertices with UV angle sum 4 pi, "
                     "evaluator k = 8; not cones of cones.art)")
    if ev.get("cones") is not None and p.get("cones") is not None and ev["cones"] != p["cones"]:
        flags.append(f"cone count disagrees: param.art {p['cones']}, evaluator {ev['cones']}")
    if ev.get("flipped") is not None and fl is not None and ev["flipped"] != fl:
        flags.append(f"flip count disagrees: param.art {fl}, evaluator {ev['flipped']}")
    if ev.get("input_mismatch"):
        flags.append("param.obj does not keep the input's vertices/faces (import cleaned the mesh): "
                     + md_escape(ev["input_mismatch"], 160))
    return flags


def git_state():
    """HEAD and how many tracked files are modified (read-only git commands; None without git)."""
    g = common.git_state()
    return {"head": g["head"], "modified_files": g["modified_files"]}


def write_reports(rows, args, started, finished, complete):
    args.out.mkdir(parents=True, exist_ok=True)
    counts = {o: 0 for o in OUTCOME_ORDER}
    for r in rows:
        counts[r["outcome"]] = counts.get(r["outcome"], 0) + 1
    doc = {
        "generated_by": "tools/corpus/corpus.py",
        "started": started, "finished": finished, "complete": complete,
        "meshes_dir": str(args.meshes), "timeout_s": args.timeout, "git": args.git,
        "selection": {"only": args.only, "small": args.small, "with_large": args.with_large},
        "counts": {k: v for k, v in counts.items() if v},
        "bugs": [{"mesh": r["mesh"], "outcome": r["outcome"], "stage": r.get("failed_stage"),
                  "exit_code": r.get("exit_code"), "error": r.get("error"), "bugs": r.get("bugs", [])}
                 for r in rows if is_bug(r)],
        "rows": rows,
    }
    (args.out / "corpus.json").write_text(json.dumps(doc, indent=1, default=str) + "\n")

    L = []
    L.append("# incflat corpus run")
    L.append("")
    L.append(f"`make run` on every selected mesh of `{args.meshes}` (tools/corpus/corpus.py; "
             f"timeout {args.timeout:.0f} s per mesh; started {started}, finished {finished or '(running)'}"
             f"{'' if complete else '; INCOMPLETE'}). Artifacts in `{args.runs}/<mesh>/`, rows also in `corpus.json`. "
             f"Code: HEAD {args.git.get('head')}, {args.git.get('modified_files')} modified tracked file(s).")
    rebuilt = [r["mesh"] for r in rows if r.get("build_s", 0) > 2.0]
    if rebuilt:
        L.append("")
        L.append("The binaries were rebuilt (`cargo build` in `make run` took > 2 s) before: " + ", ".join(rebuilt)
                 + "; rows before and after may come from different code.")
    L.append("")
    L.append("## Summary")
    L.append("")
    L.append(f"{len(rows)} meshes: " + ", ".join(f"**{v}** {k}" for k, v in counts.items() if v) + ".")
    L.append("")
    bugs = [r for r in rows if is_bug(r)]
    L.append(f"### Bugs ({len(bugs)}): CRASH, TIMEOUT, BAD OUTPUT, internal errors, untyped errors, partial output")
    L.append("")
    if not bugs:
        L.append("None.")
    for r in bugs:
        what = "; ".join(r.get("bugs", [])) or r["outcome"]
        L.append(f"- **{r['mesh']}** ({r['folder']}, {r['F']} F): {r['outcome']} in `{r.get('failed_stage')}`"
                 f"{'' if r.get('exit_code') is None else ' (exit %s)' % r['exit_code']}: "
                 f"{md_escape(r.get('error'), 300)}{'' if what == r['outcome'] else ' — ' + md_escape(what, 300)}")
    L.append("")
    flagged = [(r, quality_flags(r)) for r in rows]
    flagged = [(r, f) for r, f in flagged if f]
    L.append(f"### Quality flags on successful runs ({len(flagged)})")
    L.append("")
    if not flagged:
        L.append("None.")
    for r, f in flagged:
        L.append(f"- **{r['mesh']}**: " + "; ".join(f))
    L.append("")
    fails = [r for r in rows if r["outcome"] not in (OK,)]
    L.append(f"### Failures ({len(fails)}): stage, exit code, first error line")
    L.append("")
    for r in fails:
        L.append(f"- **{r['mesh']}** ({r['folder']}): {r['outcome']}, `{r.get('failed_stage')}`, exit "
                 f"{fmt(r.get('exit_code'))}: {md_escape(r.get('error'), 400)}")
    L.append("")
    L.append("## All meshes")
    L.append("")
    L.append("Cones, mean distortion, flipped, folded cones and ARAP from `incflat-inspect --json param.art`; "
             "seamless/NaN/eval cones from `evalparam.py param.obj --input IN.obj --json` (`*`: without `--input`, "
             "the import changed the mesh); time: wall time of `make run` without the `cargo build` check.")
    L.append("")
    L.append("| mesh | folder | F | outcome | stage (exit) | error | cones | mean dist. | flipped | folded cones "
             "| ARAP it. (conv.) | seamless | NaN | eval cones | time (s) |")
    L.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        p, ev = r.get("param") or {}, r.get("eval") or {}
        dist = p.get("distortion") or {}
        arap = p.get("arap") or {}
        if r["outcome"] == OK or p:
            arap_s = f"{fmt(arap.get('iterations'))} ({fmt(arap.get('converged'))})" if arap else "–"
            seam = fmt(ev.get("seamless")) + ("*" if ev and not ev.get("input_check") else "")
            nan = ("yes" if ev.get("nan") else "no") if "nan" in ev else "–"
            stage = "–"
        else:
            arap_s = seam = nan = "–"
            stage = f"{r.get('failed_stage')} ({fmt(r.get('exit_code'))})"
        L.append("| " + " | ".join([
            r["mesh"], r["folder"], fmt(r["F"]), r["outcome"] + (" (partial!)" if r.get("partial_output") else ""),
            stage, md_escape(r.get("error") if r["outcome"] != OK else "", 140),
            fmt(p.get("cones")), fmt(dist.get("mean")), fmt(dist.get("flipped")), fmt(p.get("folded_cones")),
            arap_s, seam, nan, fmt(ev.get("cones")), fmt(r.get("pipeline_s"), 3),
        ]) + " |")
    L.append("")
    (args.out / "CORPUS.md").write_text("\n".join(L))


def select(index: dict, args):
    """The meshes to run (index.json entries), from common.load_index's {name: entry}."""
    meshes = list(index.values())
    if args.only:
        want = [w.strip() for w in args.only.split(",") if w.strip()]
        by = {m["name"]: m for m in meshes}
        by.update({m["file"]: m for m in meshes})
        unknown = [w for w in want if w not in by and not any(m["folder"] == w for m in meshes)]
        if unknown:
            sys.exit(f"corpus: unknown mesh(es) for --only: {', '.join(unknown)}")
        sel = []
        for w in want:
            for m in ([by[w]] if w in by else [m for m in meshes if m["folder"] == w]):
                if m not in sel:
                    sel.append(m)
        return sel
    sel = []
    for m in meshes:
        if m["folder"] in LARGE_FOLDERS:
            if args.with_large:
                sel.append(m)
            continue
        if args.small and m["folder"] not in SMALL_FOLDERS:
            continue
        sel.append(m)
    return sel


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--meshes", type=Path, default=DEFAULT_MESHES, help="folder with index.json (default %(default)s)")
    ap.add_argument("--evaluator", type=Path, default=DEFAULT_EVAL, help="evalparam.py (default %(default)s)")
    ap.add_argument("--out", type=Path, default=REPO / "out" / "corpus", help="where CORPUS.md and corpus.json go")
    ap.add_argument("--runs", default="out/corpus/runs", help="OUT= for make run (relative to the repository)")
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds per mesh (default %(default)s)")
    ap.add_argument("--only", default="", help="comma-separated mesh names (or folders); overrides the other selections")
    ap.add_argument("--small", action="store_true", help="small/ and dirty/ only (fast, for CI)")
    ap.add_argument("--with-large", action="store_true", help="include large/ (igea_268k, ~40 s)")
    ap.add_argument("--retries", type=int, default=2, help="reruns of a mesh on infrastructure trouble")
    ap.add_argument("--keep", action="store_true", help="do not delete a mesh's previous artifacts first")
    ap.add_argument("--make", default="make")
    ap.add_argument("--bin", default=os.environ.get("INCFLAT_BIN") or DEFAULT_BIN,
                    help="the stage binaries (for make, incflat-inspect and echo parsing); another folder than "
                         f"{DEFAULT_BIN} is taken as prebuilt: make runs with `-o build BIN=<dir>` and builds "
                         "nothing (default: $INCFLAT_BIN, else %(default)s)")
    args = ap.parse_args()
    args.bin = args.bin.rstrip("/") or "/"
    args.make_extra = common.prebuilt_make_args(args.bin) if args.bin != DEFAULT_BIN else []
    args.bin_prefix = args.bin.rstrip("/") + "/"
    args.inspect = (REPO / args.bin / "incflat-inspect") if not Path(args.bin).is_absolute() else Path(args.bin) / "incflat-inspect"
    if not args.out.is_absolute():
        args.out = REPO / args.out
    if not (args.meshes / "index.json").is_file():
        print(f"corpus: {args.meshes / 'index.json'} not found; nothing to run", flush=True)
        return 0
    sel = select(common.load_index(args.meshes), args)
    print(f"corpus: {len(sel)} meshes, timeout {args.timeout:.0f} s each", flush=True)

    # Build once up front, so that the first mesh's time is not a compile (make run checks again, cheaply).
    b = subprocess.run([args.make, "-s", *args.make_extra, "build"], cwd=REPO, capture_output=True, text=True,
                       env=common.child_env())
    if b.returncode != 0:
        print(f"corpus: make build failed:\n{b.stdout}{b.stderr}", file=sys.stderr)
        return 1

    args.git = git_state()
    started = _dt.datetime.now().isoformat(timespec="seconds")
    rows = []
    scratch = Path(tempfile.mkdtemp(prefix="incflat-corpus-"))
    try:
        for i, m in enumerate(sel, 1):
            print(f"corpus: [{i}/{len(sel)}] {m['folder']}/{m['name']} ({m.get('F')} F) ...", flush=True)
            r = run_mesh(m, args, scratch)
            rows.append(r)
            extra = ""
            if r["outcome"] == OK:
                p, ev = r.get("param", {}), r.get("eval", {})
                extra = (f"cones {p.get('cones')}, mean {fmt((p.get('distortion') or {}).get('mean'))}, flipped "
                         f"{(p.get('distortion') or {}).get('flipped')}, seamless {fmt(ev.get('seamless'))}")
            else:
                extra = f"{r.get('failed_stage')} exit {r.get('exit_code')}: {r.get('error')}"
            print(f"corpus:   {r['outcome']} in {r['pipeline_s']:.1f} s; {extra}"
                  + ("  [BUG: " + "; ".join(r.get("bugs", [])) + "]" if r.get("bugs") else ""), flush=True)
            write_reports(rows, args, started, None, False)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    finished = _dt.datetime.now().isoformat(timespec="seconds")
    write_reports(rows, args, started, finished, True)
    n_bugs = sum(1 for r in rows if is_bug(r))
    print(f"corpus: wrote {args.out / 'CORPUS.md'} and corpus.json; {n_bugs} bug row(s)", flush=True)
    # Crashes, timeouts, bad or partial outputs fail the run (CI).
    return 1 if n_bugs else 0


if __name__ == "__main__":
    sys.exit(main())
