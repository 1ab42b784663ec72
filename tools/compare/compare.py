#!/usr/bin/env python3
"""incflat vs xatlas (and vs incflat on external, mixed-integer cones), scored
by the independent evaluator.

For each selected mesh:

* **incflat**: `make run MESH=<mesh> OUT=<out>/<mesh>/ours` (the Makefile is
  the source of truth), from scratch (the OUT folder is removed first), timed
  as the wall time of `make run`, in two calls: `make <DIR>/param.obj` (the
  parametrization, also reported alone), then `make run` for the rest (GLB,
  HTML report, whatever the Makefile adds).  `make build` runs untimed just
  before, so a cargo rebuild does not land in the timing (if cargo still
  relinks a binary meanwhile -- the workspace may be edited concurrently --
  the run is repeated once); what remains is make's and cargo's no-op check,
  measured once and reported.
* **xatlas**: `/work/shared/eval/baseline_xatlas.py IN.obj OUT.obj --unmirror`
  (default ChartOptions / PackOptions), timed as the wall time of that process
  (Python start-up and OBJ I/O included) and as xatlas alone (`time_param_s`).
  xatlas's packer mirrors some charts (u <-> v swap, jpcy/xatlas #71); the
  baseline reflects them back inside their own bounding boxes, so the flips
  that are scored are xatlas's own, and the number of mirrored charts and
  faces is reported next to them.  `--xatlas-as-packed` also scores the
  output as packed (mirrored charts counted as flipped).
* **incflat on MI cones**: where /work/shared/external-cones has a cone file for
  the mesh (eight.sings, bumpy.sings, aircraft_Th_hat),
  `make run MESH=<mesh file there> CONES=<cone file> OUT=<out>/<mesh>/mi`:
  the paper's MI-ARAP comparison.

Every OBJ is scored with `evalparam.py OUT.obj --input IN.obj --json` (.off and
.ply inputs are converted to OBJ in vertex and face order for --input, by
tools/common.py).  Distortion
is compared after the evaluator's best uniform rescale (`distortion.rescaled`),
because the xatlas UVs are normalized into [0, 1].

Writes <out>/<mesh>.md (one table per mesh), <out>/<mesh>/ (logs, OBJs,
evaluator JSON, result.json) and <out>/SUMMARY.md (+ summary.json).  A failing
step is recorded and the run goes on; the exit status is non-zero only when the
tool itself cannot work (no virtual environment, bad arguments, ...).

The driver is standard-library Python 3; numpy, scipy and xatlas (for the
evaluator and the baseline) go into a virtual environment (default
out/compare-venv), created with `python3 -m venv` and pip on first use.

    python3 tools/compare/compare.py                         # every clean mesh (+ bumpy, aircraft)
    python3 tools/compare/compare.py --meshes "fandisk eight"
    python3 tools/compare/compare.py --with-igea             # also large/igea_268k
    python3 tools/compare/compare.py --xatlas-as-packed      # + xatlas scored as packed (mirrored)
    python3 tools/compare/compare.py --report-only           # rewrite the markdown from summary.json
    python3 tools/compare/compare.py --bin DIR --meshes fandisk   # prebuilt binaries in DIR: no cargo
"""

from __future__ import annotations

import argparse
import datetime as _dt
import hashlib
import json
import math
import os
import platform
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common  # noqa: E402
from common import REPO, cell, rel  # noqa: E402

SHARED = common.SHARED
PIP_PACKAGES = ["numpy", "scipy", "xatlas"]
BIG_MESHES = common.BIG_MESHES      # only with --with-igea (or named in --meshes)
SKIP_FOLDERS = common.DIRTY_FOLDERS  # not clean
# /work/shared/external-cones/README.md: mesh file and cone file there, and the
# corpus mesh that is the same surface (same vertex order), if any.
EXTERNAL = {
    "eight": ("eight.off", "eight.sings", "genus/eight.obj"),
    "bumpy": ("bumpy.off", "bumpy.sings", None),
    "aircraft": ("aircraft.obj", "aircraft_Th_hat", None),
}
# Paper, Table 1: mean triangle distortion of MI-ARAP and of the paper's method,
# for the models that are here at the paper's face count.
PAPER = {"fandisk": (14454, 0.161, 0.0829), "elephant": (49918, 0.197, 0.113)}
RATIO_MIN_D = 1e-3  # ratio statistics skip meshes where either mean d_T is below this
METHODS = ["ours", "xatlas", "xatlas_packed", "mi"]
LABEL = {"ours": "incflat", "xatlas": "xatlas (unmirrored)", "xatlas_packed": "xatlas (as packed)",
         "mi": "incflat on MI cones"}


def log(msg: str) -> None:
    print(f"[compare] {msg}", file=sys.stderr, flush=True)


# --- processes ----------------------------------------------------------------
def run(argv: list[str], log_path: Path, timeout: float, cwd: Path = REPO) -> dict:
    """Runs argv (own process group, without the parent make's flags), stderr
    to log_path, stdout to log_path + .stdout (also returned).  Returns rc
    (None on timeout: the process group is killed), wall seconds, stdout text."""
    log_path.parent.mkdir(parents=True, exist_ok=True)
    out_path = log_path.with_suffix(log_path.suffix + ".stdout")
    with open(log_path, "wb") as err, open(out_path, "wb") as out:
        err.write(("$ " + " ".join(argv) + "\n").encode())
        err.flush()
        t0 = time.perf_counter()
        try:
            p = common.start(argv, cwd=cwd, stdout=out, stderr=err)
        except OSError as e:
            return {"rc": -1, "wall": 0.0, "stdout": "", "error": f"cannot start {argv[0]}: {e}"}
        rc = None if common.wait_or_kill(p, timeout) else p.returncode
        wall = time.perf_counter() - t0
    stdout = out_path.read_text(errors="replace")
    res = {"rc": rc, "wall": wall, "stdout": stdout, "error": None}
    if rc is None:
        res["error"] = f"timed out after {timeout:.0f} s (log: {rel(log_path)})"
    elif rc != 0:
        res["error"] = f"exit {rc}: {last_error(log_path, stdout)} (log: {rel(log_path)})"
    return res


def last_error(log_path: Path, stdout: str = "") -> str:
    """The most telling line of a failed process: the last `error` line, else the last line."""
    lines = [ln.strip() for ln in (log_path.read_text(errors="replace") + "\n" + stdout).splitlines()
             if ln.strip() and not ln.startswith("$ ")]
    for ln in reversed(lines):
        if re.search(r"error|panicked|Traceback|Exception", ln, re.I) and not ln.startswith("make: ***"):
            return ln[:200]
    return lines[-1][:200] if lines else "(no output)"


# --- virtual environment --------------------------------------------------------
def ensure_venv(venv: Path) -> tuple[Path, dict]:
    """venv's python with numpy, scipy and xatlas; creates/installs as needed.
    Raises RuntimeError when that is impossible (the tool cannot work then)."""
    py = common.venv_python(venv, log)
    return py, common.ensure_python_packages(py, PIP_PACKAGES, log)


# --- meshes ---------------------------------------------------------------------
def select(args, index: dict) -> list[dict]:
    """[{name, file (Path|None), clean, meta, ext (mesh, cones, same_as)|None, error}]."""
    ext_dir = Path(args.external_cones)
    clean = common.clean_meshes(index, with_big=args.with_igea)
    names = args.meshes.split() if args.meshes and args.meshes.strip() else \
        clean + ([] if args.no_external else [n for n in EXTERNAL if n not in index])
    out, seen = [], set()
    for n in names:
        item = {"name": n, "file": None, "clean": False, "meta": None, "ext": None, "error": None}
        if n in index:
            m = index[n]
            item.update(file=Path(args.meshes_dir) / m["file"], meta=m,
                        clean=m["folder"] not in SKIP_FOLDERS and n not in BIG_MESHES)
        elif n in EXTERNAL:
            item["file"] = ext_dir / EXTERNAL[n][0]
        elif Path(n).is_file():
            item.update(name=Path(n).stem, file=Path(n).resolve())
        else:
            item["error"] = "unknown mesh: not in index.json, not an external-cones mesh, not a file"
        if item["name"] in seen:
            continue
        seen.add(item["name"])
        if item["name"] in EXTERNAL and not args.no_external:
            mesh, cones, same = EXTERNAL[item["name"]]
            item["ext"] = {"mesh": ext_dir / mesh, "cones": ext_dir / cones, "same_as": same}
        out.append(item)
    return out


# --- the evaluator ----------------------------------------------------------------
def g(d, *keys):
    for k in keys:
        if not isinstance(d, dict):
            return None
        d = d.get(k)
    return d


def evaluate(ctx, obj: Path, input_obj: Path, tag: str, mdir: Path) -> dict:
    js = mdir / f"eval-{tag}.json"
    r = run([str(ctx.py), str(ctx.evaluator), str(obj), "--input", str(input_obj), "--json",
             "--max-list", "50"], mdir / f"eval-{tag}.log", ctx.args.timeout)
    try:
        j = json.loads(r["stdout"])
    except ValueError:
        j = None
    if isinstance(j, dict):
        js.write_text(json.dumps(j, indent=1) + "\n")
    if r["rc"] != 0 or not isinstance(j, dict) or "error" in j:
        msg = j.get("error") if isinstance(j, dict) else None
        kind = j.get("kind") if isinstance(j, dict) else None
        return {"ok": False, "error": f"evaluator: {kind + ': ' if kind else ''}{str(msg)[:200]}" if msg
                else f"evaluator {r['error']}"}
    raw, res = g(j, "distortion", "raw") or {}, g(j, "distortion", "rescaled", "metrics") or {}
    return {
        "ok": True,
        "faces": g(j, "mesh", "faces"),
        "scale": g(j, "distortion", "rescaled", "scale"),
        "raw_mean": g(raw, "isometric", "mean"), "raw_aw": g(raw, "isometric", "area_weighted_mean"),
        "mean": g(res, "isometric", "mean"), "aw": g(res, "isometric", "area_weighted_mean"),
        "median": g(res, "isometric", "median"), "p95": g(res, "isometric", "p95"),
        "max": g(res, "isometric", "max"), "below_0_2": g(res, "isometric", "fraction_below_0_2"),
        "arap": g(res, "isometric", "arap_energy"),
        "conformal_aw": g(res, "conformal", "area_weighted_mean"),
        "area_abs_aw": g(res, "area", "area_weighted_mean_abs"),
        "conformal_max": g(res, "conformal", "max"), "logdet_min": g(res, "area", "min"),
        "flipped": g(raw, "flipped"), "degenerate": g(raw, "degenerate"),
        "flipped_area": g(raw, "flipped_area_fraction"),
        "charts": g(j, "charts", "charts"), "charts_edge": g(j, "charts", "charts_edge_connected"),
        "single_tri_charts": g(j, "charts", "single_triangle_charts"),
        "seam_edges": g(j, "seams", "seam_edges"), "seam_len": g(j, "seams", "seam_length_3d"),
        "seam_len_rel": g(j, "seams", "seam_length_over_sqrt_area"),
        "seamless": g(j, "seams", "seamless"), "seam_tol": g(j, "seams", "seamless_tolerance"),
        "angle_dev": g(j, "seams", "angle_deviation_max"),
        "ratio_dev": g(j, "seams", "length_ratio_deviation_max"),
        "transl_dev": g(j, "seams", "chains", "translation_deviation_max_rel"),
        "cones": g(j, "cones", "cones"), "cone_hist": g(j, "cones", "cone_k_histogram"), "gb": g(j, "cones", "gauss_bonnet_residual"),
        "deg3d": g(j, "mesh", "degenerate_3d_faces"),
        "rotated_faces": g(j, "input_check", "faces_cyclically_rotated"),
        "warnings": [str(w) for w in (j.get("warnings") or [])],
        "eval_s": g(j, "timing_s", "total"),
    }


# --- the three methods --------------------------------------------------------------
def make_argv(ctx, *targets: str) -> list[str]:
    """make with the prebuilt binaries of --bin (`-o build BIN=...`: no cargo) if given."""
    return [ctx.args.make, "--no-print-directory", *common.prebuilt_make_args(ctx.args.bin), *targets]


def make_build(ctx) -> dict:
    return run(make_argv(ctx, "build"), ctx.out / "build.log", ctx.args.build_timeout)


def bin_dir(ctx) -> Path:
    """The folder of the stage binaries that make runs: --bin, else target/<profile>/."""
    return Path(ctx.args.bin).resolve() if ctx.args.bin else REPO / "target" / ctx.args.profile


def bin_state(ctx) -> dict:
    """(mtime, size) of the built executables in the binaries' folder: a change
    means cargo relinked something (the workspace may be edited meanwhile)."""
    d, st = bin_dir(ctx), {}
    if d.is_dir():
        for p in d.iterdir():
            try:
                s = p.stat()
            except OSError:
                continue
            if p.is_file() and os.access(p, os.X_OK) and "." not in p.name:
                st[p.name] = (s.st_mtime_ns, s.st_size)
    return st


def build_id(st: dict) -> str:
    return hashlib.sha1(json.dumps(sorted(st.items())).encode()).hexdigest()[:10]


def run_incflat(ctx, mdir: Path, mesh: Path, input_obj: Path | None, tag: str,
                cones: Path | None = None, input_err: str | None = None) -> dict:
    """`make run MESH=mesh [CONES=cones] OUT=mdir/tag` from scratch, timed; then the evaluator.
    `make build` runs untimed first; if cargo still relinked a binary during the
    timed run (a concurrent edit), the run is repeated once."""
    res = {"ok": False, "error": None, "time": None}
    out_dir = mdir / tag
    argv = make_argv(ctx, "run", f"MESH={mesh}", f"OUT={out_dir}")
    if cones is not None:
        argv.append(f"CONES={cones}")
    # the Makefile's DIR: $(OUT)/$(basename $(notdir $(MESH)))[-$(notdir $(CONES))]
    param_target = out_dir / (Path(mesh).stem + (f"-{Path(cones).name}" if cones is not None else "")) / "param.obj"
    for attempt in range(2):
        b = make_build(ctx)
        if b["rc"] != 0:
            res["error"] = f"make build: {b['error']}"
            return res
        shutil.rmtree(out_dir, ignore_errors=True)
        s0 = bin_state(ctx)
        # from scratch, in two make calls: up to param.obj (the parametrization,
        # timed on its own), then `make run` for the rest (GLB, report, ...)
        r1 = run(argv + [str(param_target)], mdir / f"{tag}.log", ctx.args.timeout)
        if r1["rc"] == 0:
            r = run(argv, mdir / f"{tag}.rest.log", ctx.args.timeout)
            t_param, t_all = r1["wall"], r1["wall"] + r["wall"]
        else:  # the target name did not match the Makefile's, or a stage failed: plain make run
            shutil.rmtree(out_dir, ignore_errors=True)
            r = run(argv, mdir / f"{tag}.rest.log", ctx.args.timeout)
            t_param, t_all = None, r["wall"]
        s1 = bin_state(ctx)
        res.update(time=t_all, time_param=t_param, argv=argv, rebuilt=s0 != s1, build=build_id(s1))
        if r["rc"] != 0 or not res["rebuilt"] or attempt == 1:
            break
        log(f"{mdir.name}: cargo relinked a binary during the timed run (concurrent edit); running again")
    if r["rc"] != 0:
        res["error"] = f"make run: {r['error']}"
        return res
    objs = sorted(out_dir.rglob("param.obj"))
    if len(objs) != 1:
        res["error"] = f"make run: expected one param.obj under {rel(out_dir)}, found {len(objs)}"
        return res
    res["obj"] = str(objs[0])
    # arap-global's summary line (stderr): the pipeline's cone and folded-cone counts.
    s = common.parse_arap_summary(common.read_text(mdir / f"{tag}.log") + "\n"
                                  + common.read_text(mdir / f"{tag}.rest.log"))
    res["summary"] = s["line"] if s else None
    res["pipeline_cones"] = s["cones"] if s else None
    res["folded_cones"] = s["folded_cones"] if s else None  # None: unknown (never a silent 0)
    if s is None:
        res["summary_problem"] = "no arap-global summary line in make's output: cone and folded-cone counts unknown"
    elif s["cones"] is None or s["folded_cones"] is None:
        res["summary_problem"] = ("arap-global's summary line has no " + " and no ".join(
            k for k in ("cones", "folded_cones") if s[k] is None) + " field (format changed?): shown as –")
    if input_obj is None:
        res["error"] = input_err or "no OBJ input for the evaluator"
        return res
    return scored(res, evaluate(ctx, objs[0], input_obj, tag, mdir))


def scored(res: dict, ev: dict) -> dict:
    """res with the evaluator's verdict ev: ok, or the evaluator's error."""
    res["eval"] = ev
    res["ok"] = ev["ok"]
    if not ev["ok"]:
        res["error"] = ev["error"]
    return res


def run_xatlas(ctx, mdir: Path, input_obj: Path | None, packed: bool, input_err: str | None = None) -> dict:
    tag = "xatlas_packed" if packed else "xatlas"
    res = {"ok": False, "error": None, "time": None}
    if input_obj is None:
        res["error"] = input_err or "no OBJ input"
        return res
    obj = mdir / f"{tag}.obj"
    obj.unlink(missing_ok=True)
    argv = [str(ctx.py), str(ctx.baseline), str(input_obj), str(obj)] + ([] if packed else ["--unmirror"])
    r = run(argv, mdir / f"{tag}.log", ctx.args.timeout)
    res["time"], res["argv"] = r["wall"], argv
    try:
        info = json.loads(r["stdout"])
    except ValueError:
        info = None
    if r["rc"] != 0 or not isinstance(info, dict):
        res["error"] = f"baseline_xatlas: {r['error'] or 'no JSON on stdout'}"
        return res
    res["info"] = info
    res["obj"] = str(obj)
    return scored(res, evaluate(ctx, obj, input_obj, tag, mdir))


def do_mesh(ctx, item: dict) -> dict:
    name = item["name"]
    mdir = ctx.out / name
    mdir.mkdir(parents=True, exist_ok=True)
    R = {"name": name, "clean": item["clean"], "file": str(item["file"]) if item["file"] else None,
         "meta": {k: item["meta"].get(k) for k in ("folder", "V", "F", "genus", "boundary_loops")}
         if item["meta"] else None, "error": item["error"], "methods": {}}
    if item["error"]:
        return R
    src = item["file"]
    if not src.exists():
        R["error"] = f"mesh file not found: {src}"
        return R
    inp, inp_err = common.obj_for_evaluator(src, mdir / "input.obj")
    log(f"{name}: incflat")
    R["methods"]["ours"] = run_incflat(ctx, mdir, src, inp, "ours", input_err=inp_err)
    log(f"{name}: xatlas")
    R["methods"]["xatlas"] = run_xatlas(ctx, mdir, inp, False, inp_err)
    if ctx.args.xatlas_as_packed:
        log(f"{name}: xatlas (as packed)")
        R["methods"]["xatlas_packed"] = run_xatlas(ctx, mdir, inp, True, inp_err)
    if item["ext"]:
        e = item["ext"]
        R["mi"] = {"mesh": str(e["mesh"]), "cones": str(e["cones"]), "same_as": e["same_as"]}
        if not e["mesh"].exists() or not e["cones"].exists():
            R["methods"]["mi"] = {"ok": False, "error": f"external cones missing: {e['mesh']} / {e['cones']}"}
        else:
            einp, einp_err = (inp, inp_err) if e["mesh"] == src else \
                common.obj_for_evaluator(e["mesh"], mdir / "mi-input.obj")
            log(f"{name}: incflat on MI cones ({e['cones'].name})")
            R["methods"]["mi"] = run_incflat(ctx, mdir, e["mesh"], einp, "mi", cones=e["cones"],
                                             input_err=einp_err)
    return R


# --- formatting -------------------------------------------------------------------------
def f(x, nd=4):
    """A number for the tables: nd significant digits, scientific below 1e-3 and from 1e5."""
    return common.fmt(x, nd, sci_outside=(1e-3, 1e5))


def ft(x):
    return "–" if x is None else f"{x:.2f}"


def ev_of(R, m):
    r = R["methods"].get(m)
    return r["eval"] if r and r.get("ok") else None


def xatlas_flips_cell(r) -> str:
    ev, info = r.get("eval") or {}, r.get("info") or {}
    fl = f(ev.get("flipped"))
    if info.get("unmirrored"):
        return f"{fl} (mirroring of {info.get('mirrored_charts')} chart(s) / {info.get('mirrored_faces')} faces undone)"
    return f"{fl} (as packed: includes {info.get('mirrored_faces')} faces of {info.get('mirrored_charts')} mirrored chart(s))"


def mesh_md(R, ctx) -> str:
    name = R["name"]
    L = [f"# {name}: incflat vs xatlas", ""]
    meta = R.get("meta") or {}
    if R.get("file"):
        L.append(f"Mesh `{R['file']}`" + (f" ({meta.get('folder')}/, V={meta.get('V')}, F={meta.get('F')}, "
                                            f"genus {meta.get('genus')}, {meta.get('boundary_loops')} boundary loops)"
                                            if meta else "") + ".")
        L.append("")
    if R.get("error"):
        L += [f"**Failed:** {cell(R['error'])}", ""]
        return "\n".join(L) + "\n"
    ms = [m for m in METHODS if m in R["methods"]]
    L.append("| metric | " + " | ".join(LABEL[m] for m in ms) + " |")
    L.append("|---|" + "---|" * len(ms))

    def row(label, fn):
        cells = []
        for m in ms:
            r = R["methods"][m]
            ev = r.get("eval") if r.get("eval") and r["eval"].get("ok") else None
            try:
                cells.append(cell(fn(m, r, ev)) if ev or label.startswith("time") else "–")
            except (TypeError, KeyError):
                cells.append("–")
        L.append(f"| {label} | " + " | ".join(cells) + " |")

    L.append("| status | " + " | ".join("ok" if R["methods"][m].get("ok") else
                                          f"**failed:** {cell(R['methods'][m].get('error'))}" for m in ms) + " |")
    row("d_T mean, rescaled", lambda m, r, e: f(e["mean"]))
    row("d_T area-weighted, rescaled", lambda m, r, e: f(e["aw"]))
    row("d_T median / p95 / max, rescaled", lambda m, r, e: f"{f(e['median'])} / {f(e['p95'])} / {f(e['max'])}")
    row("fraction d_T < 0.2, rescaled", lambda m, r, e: f(e["below_0_2"], 3))
    row("ARAP energy Σ A d² / Σ A, rescaled", lambda m, r, e: f(e["arap"]))
    row("best uniform scale s*", lambda m, r, e: f(e["scale"]))
    row("d_T mean / area-weighted, raw (s = 1)",
        lambda m, r, e: f"{f(e['raw_mean'])} / {f(e['raw_aw'])}" + ("" if m in ("ours", "mi") else " (UVs in [0,1])"))
    row("conformal s1/|s2| area-weighted / max", lambda m, r, e: f"{f(e['conformal_aw'])} / {f(e['conformal_max'])}")
    row("smallest UV/3D area ratio (exp min log det, rescaled)",
        lambda m, r, e: f(math.exp(e["logdet_min"]), 2) if e.get("logdet_min") is not None else "–")
    row("area distortion aw mean abs log det", lambda m, r, e: f(e["area_abs_aw"]))
    row("flipped triangles", lambda m, r, e: xatlas_flips_cell(r) if m.startswith("xatlas") else f(e["flipped"]))
    row("degenerate UV triangles", lambda m, r, e: f(e["degenerate"]))
    row("charts (vt components)", lambda m, r, e: f(e["charts"]) + (
        f" (xatlas: {r['info']['charts']}, {r['info']['faces_outside_charts']} faces outside charts)"
        if m.startswith("xatlas") else ""))
    row("seam edges", lambda m, r, e: f(e["seam_edges"]))
    row("seam length 3D (/ sqrt area)", lambda m, r, e: f"{f(e['seam_len'])} ({f(e['seam_len_rel'], 3)})")
    row("seamless (evaluator, tol)", lambda m, r, e: f"{f(e['seamless'])} ({f(e['seam_tol'], 2)})")
    row("seam max angle dev (rad) / ratio−1 / transl. rel",
        lambda m, r, e: f"{f(e['angle_dev'], 2)} / {f(e['ratio_dev'], 2)} / {f(e['transl_dev'], 2)}")
    row("cones: pipeline (folded) / evaluator", lambda m, r, e: (
        f"{f(r.get('pipeline_cones'))} ({f(r.get('folded_cones'))}) / {f(e['cones'])}" if m in ("ours", "mi") else
        f"– / {f(e['cones'])} (not meaningful: not seamless)"))
    row("evaluator cone k histogram (angle = k π/2)", lambda m, r, e: (
        ", ".join(f"k={k}: {v}" for k, v in sorted((e.get("cone_hist") or {}).items(), key=lambda kv: int(kv[0])))
        if m in ("ours", "mi") else "–"))
    row("Gauss-Bonnet residual", lambda m, r, e: f(e["gb"], 2))
    row("time (s)", lambda m, r, e: (f"{ft(r.get('time'))} (make run, from scratch; "
                                     f"{ft(r.get('time_param'))} to param.obj)" if m in ("ours", "mi") else
                                     f"{ft(r.get('time'))} (process; xatlas alone "
                                     f"{ft((r.get('info') or {}).get('time_param_s'))})"))
    row("evaluator warnings", lambda m, r, e: str(len(e["warnings"])))
    L.append("")
    notes = []
    if name in PAPER:
        pf, dmi, dfin = PAPER[name]
        notes.append(f"Paper, Table 1 ({pf} F): D_MI = {dmi}, D_final = {dfin} (mean triangle distortion).")
    if "mi" in R["methods"] and R.get("mi"):
        mi = R["mi"]
        notes.append(f"MI cones: `make run MESH={mi['mesh']} CONES={mi['cones']}`" +
                     (f" (same surface and vertex order as `{mi['same_as']}`)" if mi.get("same_as") else ""))
    for m in ms:
        r = R["methods"][m]
        if r.get("summary"):
            notes.append(f"{LABEL[m]}: `{r['summary']}`")
        if r.get("summary_problem"):
            notes.append(f"{LABEL[m]}: {r['summary_problem']}")
        if r.get("rebuilt"):
            notes.append(f"{LABEL[m]}: cargo relinked a binary during the timed run (twice); its time includes a build.")
        if r.get("build"):
            notes.append(f"{LABEL[m]}: build {r['build']} (fingerprint of {rel(bin_dir(ctx))}/ executables)")
        for w in (r.get("eval") or {}).get("warnings") or []:
            notes.append(f"{LABEL[m]}: evaluator warning: {w}")
        if r.get("argv"):
            notes.append(f"{LABEL[m]} command: `{' '.join(map(str, r['argv']))}`")
    if notes:
        L += ["Notes:", ""] + [f"* {cell(n)}" for n in notes] + [""]
    L.append("Distortion d_T = min_R ‖J − R‖_F per triangle (evaluator), after its best uniform rescale s* "
             "unless marked raw. xatlas is scored after undoing its packer's chart mirroring "
             "(`baseline_xatlas.py --unmirror`), so its flip count excludes the mirrored charts; their number is "
             "given in the same cell.")
    return "\n".join(L) + "\n"


def ratio(a, b):
    return a / b if a is not None and b not in (None, 0) else None


def summary_md(results: list[dict], ctx, done: bool) -> str:
    now = _dt.datetime.now().strftime("%Y-%m-%d %H:%M")
    L = ["# incflat vs xatlas: summary", ""]
    L.append(f"{now}; {'complete' if done else 'PARTIAL (run in progress or interrupted)'}; "
             f"{len(results)} mesh(es). Repository {ctx.git}. Python packages: "
             + ", ".join(f"{k} {v}" for k, v in ctx.versions.items())
             + f". Machine: {os.cpu_count()} cores, {platform.machine()}; meshes run one after the other.")
    L.append("")
    L.append("Columns: d = isometric distortion d_T = min_R ‖J − R‖_F (evaluator `distortion.rescaled`, i.e. "
             "after the best uniform scale s*), mean over triangles / area-weighted mean; flips = triangles with "
             "det J < 0; folded = incflat's own count of cones whose UV angle sum is off by a multiple of 2π "
             "(arap-global's `folded_cones`: the fan closes at the cone angle − 2π, so a neighbouring vertex "
             "gets 4π instead: a branch point, locally non-injective though no triangle is flipped); "
             "min area = smallest UV area / 3D area of a triangle (rescaled; ≪ 1 means a nearly collapsed UV "
             "triangle, which the flip count does not show); "
             "seamless = evaluator verdict (tolerance 1e-6). xatlas is scored after undoing its packer's "
             "chart mirroring (`baseline_xatlas.py --unmirror`): its flip count EXCLUDES the mirrored charts, whose "
             "number is in the `mirr.` column (charts / faces; as packed, the evaluator counts those faces as "
             "flipped). cones = incflat's cone count (the evaluator's count in parentheses where it differs: each folded "
             "cone adds a vertex of angle 4π, and flipped triangles shift angle sums). "
             "ratio = incflat / xatlas (< 1: incflat has less distortion). "
             f"Times in seconds: incflat = wall time of `make run` from scratch (everything `make run` makes: "
             f"param.obj, param.glb, the HTML report if the Makefile makes one; includes make's and cargo's "
             f"no-op check, {ft(ctx.noop)} s here), with the part up to param.obj in parentheses "
             f"(`make <DIR>/param.obj`, then `make run` for the rest); xatlas = wall time of "
             "`baseline_xatlas.py` (Python start-up, OBJ I/O) with xatlas alone in parentheses.")
    L.append("")
    head = ("| mesh | F | incflat d mean | incflat d aw | flips | folded | min area | seamless | cones | xatlas d mean | xatlas d aw | "
            "flips | mirr. | charts | seamless | ratio mean | ratio aw | t incflat | t xatlas |")
    L += [head, "|---" * head.count(" | ") + "|---|"]
    groups = [("clean", [R for R in results if R["clean"]]), ("other", [R for R in results if not R["clean"]])]
    stats_rows = {}
    for gname, rs in groups:
        if not rs:
            continue
        if gname == "other":
            L.append("| *not in the clean corpus:* |" + " |" * 18)
        for R in rs:
            L.append(summary_row(R))
        stats_rows[gname] = rs
    L.append("")
    rs = stats_rows.get("clean") or []
    if rs:
        L += totals(rs)
    # MI section
    mis = [R for R in results if "mi" in R["methods"]]
    if mis:
        L += ["", "## incflat on MI cones (the paper's MI-ARAP comparison)", "",
              "Our ARAP stage on cones imported from /work/shared/external-cones (Directional's MI-style "
              "cross-field singularities, or ConformalIdealDelaunay target angles), against our own cones on the "
              "same mesh.", "",
              "| mesh | cone file | MI cones | d mean | d aw | flips | folded | seamless | t | incflat cones | "
              "incflat d mean | incflat d aw | ratio mean (incflat / MI) |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for R in mis:
            r, o = R["methods"]["mi"], ev_of(R, "ours")
            cf = Path(R["mi"]["cones"]).name if R.get("mi") else "–"
            if not r.get("ok"):
                L.append(f"| {R['name']} | {cf} | **failed:** {cell(r.get('error'), 120)} |" + " |" * 10)
                continue
            e = r["eval"]
            L.append(f"| {R['name']} | {cf} | {f(r.get('pipeline_cones'))} | {f(e['mean'])} | {f(e['aw'])} | {f(e['flipped'])} | "
                     f"{f(r.get('folded_cones'))} | {f(e['seamless'])} | {ft(r.get('time'))} | {f(R['methods']['ours'].get('pipeline_cones'))} | {f(o and o['mean'])} | "
                     f"{f(o and o['aw'])} | {f(ratio(o and o['mean'], e['mean']), 3)} |")
    # notes
    notes = []
    for R in results:
        if R.get("error"):
            notes.append(f"{R['name']}: failed: {R['error']}")
        for m, r in R["methods"].items():
            if not r.get("ok"):
                notes.append(f"{R['name']}, {LABEL[m]}: failed: {r.get('error')}")
            ev = r.get("eval") or {}
            if ev.get("warnings"):
                notes.append(f"{R['name']}, {LABEL[m]}: {len(ev['warnings'])} evaluator warning(s): "
                             + "; ".join(ev["warnings"][:3]))
            if r.get("summary_problem"):
                notes.append(f"{R['name']}, {LABEL[m]}: {r['summary_problem']}")
            if r.get("rebuilt"):
                notes.append(f"{R['name']}, {LABEL[m]}: cargo relinked a binary inside the timed run twice "
                             "(concurrent edits); its time includes a build.")
            info = r.get("info") or {}
            if info.get("faces_outside_charts"):
                notes.append(f"{R['name']}, {LABEL[m]}: {info['faces_outside_charts']} faces outside every xatlas "
                             "chart (given a UV point: degenerate UV triangles).")
            if ev.get("ok") and m in ("ours", "mi") and (ev.get("flipped") or r.get("folded_cones")):
                notes.append(f"{R['name']}, {LABEL[m]}: {ev['flipped']} flipped triangle(s), "
                             f"{f(r.get('folded_cones'))} folded cone(s); evaluator: {ev.get('cones')} cones "
                             f"(pipeline {r.get('pipeline_cones')})"
                             + (f" — `{r['summary']}`" if r.get("summary") else ""))
    builds = {}
    for R in results:
        for m, r in R["methods"].items():
            if r.get("build"):
                builds.setdefault(r["build"], []).append(f"{R['name']}/{m}")
    if len(builds) > 1:
        notes.insert(0, f"The incflat binaries changed {len(builds) - 1} time(s) during this run (the workspace was "
                        "being edited): rows come from different builds: "
                        + "; ".join(f"build {b}: {v[0]} … {v[-1]} ({len(v)} runs)" for b, v in builds.items()))
    if notes:
        L += ["", "## Notes", ""] + [f"* {cell(n)}" for n in notes]
    L += ["", f"Per-mesh tables: `{rel(ctx.out)}/<mesh>.md`; logs, OBJs and evaluator JSON in "
              f"`{rel(ctx.out)}/<mesh>/`. Tool: `tools/compare/compare.py`."]
    return "\n".join(L) + "\n"


def min_area(e) -> str:
    """The smallest UV area / 3D area over the triangles (after the rescale)."""
    v = e.get("logdet_min")
    return "–" if v is None else f(math.exp(v), 2)


def summary_row(R) -> str:
    name, F = R["name"], (R.get("meta") or {}).get("F")
    if R.get("error"):
        return f"| {name} | {f(F)} | **failed:** {cell(R['error'], 120)} |" + " |" * 16
    o, x = ev_of(R, "ours"), ev_of(R, "xatlas")
    ro, rx = R["methods"].get("ours", {}), R["methods"].get("xatlas", {})
    F = F or (o or x or {}).get("faces")
    if o:
        pc = ro.get("pipeline_cones")
        oc = [f(o["mean"]), f(o["aw"]), f(o["flipped"]), f(ro.get("folded_cones")), min_area(o), f(o["seamless"]),
              f(pc) + ("" if pc == o["cones"] else f" ({f(o['cones'])})")]
    else:
        oc = [f"**failed:** {cell(ro.get('error'), 120)}", "", "", "", "", "", ""]
    if x:
        info = rx.get("info") or {}
        xc = [f(x["mean"]), f(x["aw"]), f(x["flipped"]),
              f"{info.get('mirrored_charts')} / {info.get('mirrored_faces')}", f(info.get("charts")),
              f(x["seamless"])]
    else:
        xc = [f"**failed:** {cell(rx.get('error'), 120)}", "", "", "", "", ""]
    rc = [f(ratio(o and o["mean"], x and x["mean"]), 3), f(ratio(o and o["aw"], x and x["aw"]), 3)]
    tx = rx.get("time")
    tc = [f"{ft(ro.get('time'))} ({ft(ro.get('time_param'))})" + (" rebuilt" if ro.get("rebuilt") else ""),
          f"{ft(tx)} ({ft((rx.get('info') or {}).get('time_param_s'))})" if tx is not None else "–"]
    return f"| {name} | {f(F)} | " + " | ".join(oc + xc + rc + tc) + " |"


def totals(rs) -> list[str]:
    both = [R for R in rs if ev_of(R, "ours") and ev_of(R, "xatlas")]
    L = [f"### Over the clean meshes ({len(rs)} run; incflat ok on {sum(1 for R in rs if ev_of(R, 'ours'))}, "
         f"xatlas ok on {sum(1 for R in rs if ev_of(R, 'xatlas'))}, both on {len(both)})", ""]
    if not both:
        return L + ["No mesh where both were scored."]

    def col(m, k):
        return [ev_of(R, m)[k] for R in both if ev_of(R, m).get(k) is not None]

    med = common.median

    def gmean(xs):
        xs = [v for v in xs if v and v > 0]
        return math.exp(sum(map(math.log, xs)) / len(xs)) if xs else None

    # ratios only where both maps distort measurably (a developable mesh gives 1e-12 / 1e-6)
    tiny = [R["name"] for R in both if min(ev_of(R, "ours")["mean"] or 0, ev_of(R, "xatlas")["mean"] or 0) < RATIO_MIN_D]
    rb = [R for R in both if R["name"] not in tiny]
    rm = [ratio(ev_of(R, "ours")["mean"], ev_of(R, "xatlas")["mean"]) for R in rb]
    ra = [ratio(ev_of(R, "ours")["aw"], ev_of(R, "xatlas")["aw"]) for R in rb]
    rm, ra = [v for v in rm if v is not None], [v for v in ra if v is not None]
    if not rm:
        rm = ra = [float("nan")]
    to = [R["methods"]["ours"]["time"] for R in both]
    tp = [R["methods"]["ours"]["time_param"] for R in both if R["methods"]["ours"].get("time_param") is not None]
    tx = [R["methods"]["xatlas"]["time"] for R in both]
    txa = [R["methods"]["xatlas"]["info"]["time_param_s"] for R in both]
    mirr = sum(R["methods"]["xatlas"]["info"].get("mirrored_charts") or 0 for R in both)
    mirr_f = sum(R["methods"]["xatlas"]["info"].get("mirrored_faces") or 0 for R in both)
    fl_o, fl_x = sum(col("ours", "flipped")), sum(col("xatlas", "flipped"))
    folded = [R["methods"]["ours"].get("folded_cones") for R in both]  # None: the summary line did not say
    folded_unknown = sum(1 for v in folded if v is None)
    L += ["| over the meshes where both ran | incflat | xatlas (unmirrored) |", "|---|---|---|",
          f"| median d mean (rescaled) | {f(med(col('ours', 'mean')))} | {f(med(col('xatlas', 'mean')))} |",
          f"| median d area-weighted (rescaled) | {f(med(col('ours', 'aw')))} | {f(med(col('xatlas', 'aw')))} |",
          f"| median raw d mean (incflat, s = 1) | {f(med(col('ours', 'raw_mean')))} | – |",
          f"| total flipped triangles | {fl_o} (on {sum(1 for v in col('ours', 'flipped') if v)} meshes) | "
          f"{fl_x} (excl. {mirr} mirrored charts / {mirr_f} faces) |",
          f"| total folded cones (incflat's count) | {sum(v for v in folded if v)} "
          f"(on {sum(1 for v in folded if v)} meshes"
          + (f"; unknown on {folded_unknown}" if folded_unknown else "") + ") | – |",
          f"| meshes with a triangle of UV/3D area < 1e-3 | "
          f"{sum(1 for v in col('ours', 'logdet_min') if v < math.log(1e-3))} / {len(both)} | "
          f"{sum(1 for v in col('xatlas', 'logdet_min') if v < math.log(1e-3))} / {len(both)} |",
          f"| seamless | {sum(1 for v in col('ours', 'seamless') if v)} / {len(both)} | "
          f"{sum(1 for v in col('xatlas', 'seamless') if v)} / {len(both)} |",
          f"| median charts | {f(med(col('ours', 'charts')))} | {f(med(col('xatlas', 'charts')))} |",
          f"| median seam length / sqrt(area) | {f(med(col('ours', 'seam_len_rel')), 3)} | "
          f"{f(med(col('xatlas', 'seam_len_rel')), 3)} |",
          f"| total time (s) | {ft(sum(to))} | {ft(sum(tx))} (xatlas alone {ft(sum(txa))}) |",
          f"| total time to param.obj (s) | {ft(sum(tp)) if len(tp) == len(both) else '–'} | |",
          f"| median time (s) | {ft(med(to))} | {ft(med(tx))} (xatlas alone {ft(med(txa))}) |",
          f"| ratio d mean incflat / xatlas: median, geometric mean, range | "
          f"{f(med(rm), 3)}, {f(gmean(rm), 3)}, {f(min(rm), 3)}–{f(max(rm), 3)} | |",
          f"| ratio d aw incflat / xatlas: median, geometric mean, range | "
          f"{f(med(ra), 3)}, {f(gmean(ra), 3)}, {f(min(ra), 3)}–{f(max(ra), 3)} | |",
          f"| meshes where incflat has lower d mean | {sum(1 for v in rm if v < 1)} / {len(rm)} | |"]
    if tiny:
        L += ["", f"Ratios leave out {', '.join(tiny)}: a d mean below {RATIO_MIN_D} on one side (a developable "
                  "surface, flattened almost exactly by both)."]
    return L


# --- main -----------------------------------------------------------------------------
class Ctx:
    pass


def git_state() -> str:
    g_ = common.git_state()
    if not g_["git"]:
        return "(git not available)"
    return f"`{g_['head']}`" + (" with uncommitted changes" if g_["dirty"] else "") if g_["head"] else "(unknown commit)"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--meshes", default=os.environ.get("MESHES", ""),
                    help="space-separated names (index.json names, bumpy, aircraft, or mesh paths); "
                         "default: every clean mesh, plus the external-cones meshes")
    ap.add_argument("--with-igea", action="store_true", help="include large/igea_268k in the default set")
    ap.add_argument("--no-external", action="store_true", help="no 'incflat on MI cones' rows")
    ap.add_argument("--xatlas-as-packed", action="store_true",
                    help="also score xatlas's output as packed (mirrored charts counted as flips)")
    ap.add_argument("--out", default=str(REPO / "out" / "compare"), help="output folder")
    ap.add_argument("--venv", default=str(REPO / "out" / "compare-venv"), help="virtual environment")
    ap.add_argument("--shared", default=str(SHARED), help="the shared folder")
    ap.add_argument("--meshes-dir", default=None, help="default: <shared>/meshes")
    ap.add_argument("--external-cones", default=None, help="default: <shared>/external-cones")
    ap.add_argument("--eval-dir", default=None, help="evalparam.py and baseline_xatlas.py; default <shared>/eval")
    ap.add_argument("--make", default="make")
    ap.add_argument("--profile", default="release", help="the Makefile's PROFILE (for target/<profile>/)")
    ap.add_argument("--bin", default=os.environ.get("INCFLAT_BIN") or None,
                    help="prebuilt stage binaries: make runs them (`make -o build ... BIN=<dir>`) and builds "
                         "nothing (default: $INCFLAT_BIN; unset: make builds target/<profile>/)")
    ap.add_argument("--timeout", type=float, default=1800, help="seconds per step (default 1800)")
    ap.add_argument("--report-only", action="store_true",
                    help="only rewrite the markdown from <out>/summary.json (no runs)")
    ap.add_argument("--build-timeout", type=float, default=1800, help="seconds for `make build`")
    args = ap.parse_args(argv)
    shared = Path(args.shared)
    args.meshes_dir = args.meshes_dir or str(shared / "meshes")
    args.external_cones = args.external_cones or str(shared / "external-cones")
    eval_dir = Path(args.eval_dir or shared / "eval")

    ctx = Ctx()
    ctx.args, ctx.out = args, Path(args.out).resolve()
    ctx.evaluator, ctx.baseline = eval_dir / "evalparam.py", eval_dir / "baseline_xatlas.py"
    for p in (ctx.evaluator, ctx.baseline, Path(args.meshes_dir) / "index.json"):
        if not p.exists():
            print(f"compare: error: {p} not found", file=sys.stderr)
            return 1
    ctx.out.mkdir(parents=True, exist_ok=True)
    if args.report_only:
        try:
            data = json.loads((ctx.out / "summary.json").read_text())
        except (OSError, ValueError) as e:
            print(f"compare: error: --report-only needs {ctx.out / 'summary.json'}: {e}", file=sys.stderr)
            return 1
        meta = data.get("meta", {}) if isinstance(data, dict) else {}
        results = data["results"] if isinstance(data, dict) else data
        ctx.git, ctx.versions, ctx.noop = meta.get("git", "(unknown)"), meta.get("versions", {}), meta.get("noop")
        for R in results:
            (ctx.out / f"{R['name']}.md").write_text(mesh_md(R, ctx))
        (ctx.out / "SUMMARY.md").write_text(summary_md(results, ctx, done=True))
        print(ctx.out / "SUMMARY.md")
        return 0
    try:
        ctx.py, ctx.versions = ensure_venv(Path(args.venv).resolve())
    except RuntimeError as e:
        print(f"compare: error: {e}", file=sys.stderr)
        return 1
    index = common.load_index(Path(args.meshes_dir))
    items = select(args, index)
    ctx.git = git_state()
    log(f"{len(items)} mesh(es): {' '.join(i['name'] for i in items)}")
    log("make build")
    b = make_build(ctx)
    if b["rc"] != 0:
        log(f"make build failed ({b['error']}); every incflat run will fail too")
    nb = make_build(ctx)
    ctx.noop = nb["wall"] if nb["rc"] == 0 else None

    results = []
    for it in items:
        t0 = time.perf_counter()
        try:
            R = do_mesh(ctx, it)
        except Exception as e:  # noqa: BLE001 -- a mesh's failure is recorded, the run goes on
            R = {"name": it["name"], "clean": it["clean"], "file": str(it["file"]), "meta": None,
                 "error": f"compare.py: {type(e).__name__}: {e}", "methods": {}}
        results.append(R)
        (ctx.out / f"{R['name']}.md").write_text(mesh_md(R, ctx))
        (ctx.out / R["name"]).mkdir(parents=True, exist_ok=True)
        (ctx.out / R["name"] / "result.json").write_text(json.dumps(R, indent=1, default=str) + "\n")
        (ctx.out / "SUMMARY.md").write_text(summary_md(results, ctx, done=False))
        st = {m: ("ok" if r.get("ok") else "FAILED") for m, r in R["methods"].items()}
        log(f"{R['name']}: {st or R.get('error')} ({time.perf_counter() - t0:.1f} s)")
    (ctx.out / "SUMMARY.md").write_text(summary_md(results, ctx, done=True))
    (ctx.out / "summary.json").write_text(json.dumps(
        {"meta": {"git": ctx.git, "versions": ctx.versions, "noop": ctx.noop}, "results": results},
        indent=1, default=str) + "\n")
    print(ctx.out / "SUMMARY.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
