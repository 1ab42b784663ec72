#!/usr/bin/env python3
"""The integer-grid benchmark (`make bench-grid`; `make bench` runs it after
bench.py): section (k) of BENCHMARKS.md.

For each mesh (default fandisk, elephant, kitten from ../shared/meshes) it runs
`make grid` at the default density N and at N/4 and N/16 quads, and records,
for each density: the cones before and after the collapse, the requested and
achieved quad counts, the attempts, the mean distortion of the integer-grid
map beside that of the seamless map it was made from (the same collapsed
cones), and the independent evaluator's `--quantized` verdict (integral
translations and cone UVs, seamless, flipped and degenerate UV triangles).
At every density it also extracts the quad mesh (`make quads`) and scores it
with `evalquad.py` (libigl is installed with pip when missing): quads,
irregular vertices against the cones, inverted quad corners, quads facing
against the input, scaled Jacobian, Hausdorff distance, the per-quad
distortion (Fig. 11) and the quad-extract stage's own time (median of 3).

Then, at the default density, it times the integer-grid stage against
arap-global on the same (collapsed) cones, the stage that made its input: the
two command lines of the Makefile run in turn, A B A B ..., `--runs` times
each after one warm-up, wall time of the whole process; it prints the medians
and the median of the pair-by-pair ratios (the machine is shared and its speed
drifts: only ratios of neighbouring runs are comparable).

The section is spliced into --out between its markers (replacing an older
one; appended when there is none), so the rest of BENCHMARKS.md, which bench.py
writes, is kept. Python standard library; the evaluator needs numpy and scipy
(installed with pip when missing).

    python3 tools/bench/grid_bench.py --bin target/release --out BENCHMARKS.md
    python3 tools/bench/grid_bench.py --meshes fandisk --runs 3 --out /tmp/B.md
"""
from __future__ import annotations

import argparse
import json
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common  # noqa: E402
from common import REPO, child_env, ensure_libigl, ensure_python_packages, inspect_json, prebuilt_make_args  # noqa: E402

BEGIN = "<!-- section k: tools/bench/grid_bench.py -->"
END = "<!-- end of section k -->"
DEFAULT_MESHES = ["fandisk", "elephant", "kitten"]
DIVISORS = [1, 4, 16]


def log(msg: str) -> None:
    print(f"grid-bench: {msg}", file=sys.stderr, flush=True)


def mesh_path(shared: Path, name: str) -> Path | None:
    idx = common.load_index(shared / "meshes")
    m = idx.get(name)
    if m is None:
        return None
    p = shared / "meshes" / m["file"] if "file" in m else None
    return p if p is not None and p.is_file() else None


def make_grid(bin_dir: Path, mesh: Path, out: Path, grid_args: str) -> tuple[bool, str]:
    argv = ["make", "-s", *prebuilt_make_args(bin_dir), "grid", "quads", f"MESH={mesh}", f"OUT={out}"]
    if grid_args:
        argv.append(f"GRID_ARGS={grid_args}")
    r = subprocess.run(argv, cwd=REPO, capture_output=True, text=True, env=child_env())
    return r.returncode == 0, common.first_error(r.stderr) if r.returncode else ""


def evaluate(evaluator: Path, obj: Path, mesh: Path) -> dict | None:
    r = subprocess.run([sys.executable, str(evaluator), str(obj), "--input", str(mesh), "--json", "--quantized",
                        "--seam-tol", "1e-9"], capture_output=True, text=True)
    if r.returncode != 0:
        return None
    try:
        return json.loads(r.stdout)
    except ValueError:
        return None


def cones_of(inspect: Path, art: Path) -> int | None:
    doc, _ = inspect_json(inspect, art)
    if doc is None:
        return None
    c = doc["summary"].get("cones")
    return c.get("count") if isinstance(c, dict) else None


def one_density(bin_dir: Path, evaluator: Path, name: str, mesh: Path, work: Path, quads: float | None) -> dict:
    grid_args = "" if quads is None else f"--quads {quads:.0f}"
    row = {"mesh": name, "grid_args": grid_args or "(default)"}
    ok, err = make_grid(bin_dir, mesh, work, grid_args)
    d = work / mesh.stem
    gdir = d if quads is None else d / f"grid-quads-{quads:.0f}"
    if not ok:
        row["error"] = err
        return row
    inspect = bin_dir / "incflat-inspect"
    doc, err = inspect_json(inspect, gdir / "grid.art")
    if doc is None:
        row["error"] = err
        return row
    s = doc["summary"]
    row.update(requested=s["grid"]["requested_quads"], achieved=s["grid"]["achieved_quads"],
               attempts=s["grid"]["attempts"], warnings=len(s["grid"]["warnings"]),
               mean=s["distortion"]["mean"], seamless=s["distortion"]["seamless_mean"],
               cones_before=cones_of(inspect, d / "cones.art"), cones_after=s["grid"]["cones"])
    ev = evaluate(evaluator, gdir / "grid.obj", mesh)
    if ev is None:
        row["eval"] = "evaluator failed"
    else:
        q, raw = ev["quantized"], ev["distortion"]["raw"]
        bad = [k for k, v in (("not integral", q["integral"] is True), ("not seamless", ev["seams"]["seamless"] is True),
                              (f"{raw['flipped']} flipped", raw["flipped"] == 0),
                              (f"{raw['degenerate']} degenerate", raw["degenerate"] == 0)) if not v]
        row["eval"] = "valid" if not bad else ", ".join(bad)
    row["dir"], row["gdir"] = str(d), str(gdir)
    row["quads"] = quad_row(bin_dir, evaluator.parent / "evalquad.py", d, gdir, mesh)
    return row


def quad_row(bin_dir: Path, evalquad: Path, d: Path, gdir: Path, mesh: Path) -> dict:
    """evalquad.py on quads.obj, the QUAD summary and quad-extract's time."""
    doc, err = inspect_json(bin_dir / "incflat-inspect", gdir / "quads.art")
    if doc is None:
        return {"error": err}
    s = doc["summary"]
    argv = [str(bin_dir / "quad-extract"), "--mesh", str(d / "mesh.art"), "--grid", str(gdir / "grid.art"),
            "--output", str(gdir / "quads-timing.art")]
    ts = [t for t in (timed(argv) for _ in range(3)) if t is not None]
    r = subprocess.run([sys.executable, str(evalquad), str(gdir / "quads.obj"), "--input", str(mesh), "--json"],
                       capture_output=True, text=True)
    if r.returncode != 0:
        return {"error": "evalquad failed"}
    e = json.loads(r.stdout)
    return {"quads": s["quads"], "irregular": e["irregular"]["interior"], "cones": s["irregular"]["count"],
            "pure": e["counts"]["quad_fraction"] == 1 and e["topology_matches_input"] is True,
            "inverted": e["quad_shape"]["inverted_corners"], "sj_min": e["quad_shape"]["scaled_jacobian_min"],
            "against": e.get("orientation", {}).get("against_input"),
            "hausdorff": e.get("fidelity", {}).get("hausdorff"),
            "mean": s["distortion"]["mean"], "p95": s["distortion"]["p95"],
            "time": statistics.median(ts) if ts else None}


def timed(argv: list[str]) -> float | None:
    t = time.perf_counter()
    r = subprocess.run(argv, capture_output=True, env=child_env(), stdin=subprocess.DEVNULL)
    return time.perf_counter() - t if r.returncode == 0 else None


def time_pair(bin_dir: Path, d: Path, runs: int, scratch: Path) -> dict:
    """integer-grid (A) against arap-global (B) on the default density's grid chain, alternating."""
    grid = [str(bin_dir / "integer-grid"), "--mesh", str(d / "mesh.art"), "--cones", str(d / "grid-cones.art"),
            "--field", str(d / "grid-field.art"), "--param", str(d / "grid-param.art"),
            "--config", str(REPO / "config" / "integer-grid.toml"), "--output", str(scratch / "grid.art")]
    arap = [str(bin_dir / "arap-global"), "--mesh", str(d / "mesh.art"), "--cones", str(d / "grid-cones.art"),
            "--field", str(d / "grid-field.art"), "--config", str(REPO / "config" / "arap-global.toml"),
            "--output", str(scratch / "param.art")]
    timed(grid), timed(arap)  # warm-up
    a, b = [], []
    for _ in range(runs):
        ta, tb = timed(grid), timed(arap)
        if ta is None or tb is None:
            return {"error": "a timed run failed"}
        a.append(ta)
        b.append(tb)
    return {"grid": statistics.median(a), "arap": statistics.median(b),
            "ratio": statistics.median(x / y for x, y in zip(a, b)),
            "ratio_min": min(x / y for x, y in zip(a, b)), "ratio_max": max(x / y for x, y in zip(a, b)),
            "runs": runs}


def section(rows: list[dict], times: dict, runs: int) -> str:
    out = [BEGIN, "## (k) Integer-grid maps and quad meshes (`make grid`, `make quads`)", ""]
    out.append(f"Run {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} on {platform.node() or 'this host'} "
               f"({platform.machine()}, the machine of the run above), `python3 tools/bench/grid_bench.py`. "
               "Default density: `max(4000, 400 per cone)` quads; then 4 and 16 times fewer. Cones: before and "
               "after `cone-round collapse` (pairs closer than two grid edges cancel). Distortion: mean "
               "`min_R ||J - R||` of the integer-grid map and of the seamless map of the same collapsed cones. "
               "Verdict: the independent evaluator's `--quantized` check (integral translations and cone UVs, "
               "seamless, no flipped or degenerate UV triangle).")
    out += ["", "| mesh | density | cones | quads requested | achieved | attempts | grid distortion | seamless "
            "| ratio | evaluator |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "error" in r:
            out.append(f"| {r['mesh']} | {r['grid_args']} | – | – | – | – | – | – | – | failed: {r['error']} |")
            continue
        ratio = r["mean"] / r["seamless"] if r["seamless"] > 0 else float("nan")
        out.append(f"| {r['mesh']} | {r['grid_args']} | {r['cones_before']} → {r['cones_after']} | "
                   f"{r['requested']:.0f} | {r['achieved']:.0f} | {r['attempts']} | {r['mean']:.4f} | "
                   f"{r['seamless']:.4f} | {ratio:.3f} | {r['eval']} |")
    out += ["", coarse_reading(rows)]
    out += ["", "Quad meshes of those maps (`make quads`), scored by `evalquad.py`: pure quad with the input's "
            "topology; irregular vertices (evalquad) against the cones (the QUAD artifact); inverted quad corners "
            "and quads facing against the input (3D shape); scaled Jacobian minimum; Hausdorff distance (bounding-box "
            "diagonals); per-quad distortion mean / 95th percentile; quad-extract's own wall time (median of 3).",
            "", "| mesh | density | quads | pure, topology | irregular / cones | inverted corners | against input | "
            "SJ min | Hausdorff | distortion mean / p95 | quad-extract (s) |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        q = r.get("quads")
        if not q:
            continue
        if "error" in q:
            out.append(f"| {r['mesh']} | {r['grid_args']} | failed: {q['error']} |" + " |" * 8)
            continue
        hd = f"{q['hausdorff']:.2e}" if q["hausdorff"] is not None else "–"
        t = f"{q['time']:.3f}" if q["time"] is not None else "–"
        out.append(f"| {r['mesh']} | {r['grid_args']} | {q['quads']} | {'yes' if q['pure'] else 'NO'} | "
                   f"{q['irregular']} / {q['cones']} | {q['inverted']} | {q['against']} | {q['sj_min']:.3f} | {hd} | "
                   f"{q['mean']:.4f} / {q['p95']:.4f} | {t} |")
    out += ["", f"Time at the default density, integer-grid (A) against arap-global (B) on the same collapsed "
            f"cones (the stage that made its input), whole processes, wall seconds, {runs} runs each after a "
            "warm-up, in turn A B A B; ratio: the median of the pair-by-pair A/B (min to max).", "",
            "| mesh | integer-grid (s) | arap-global (s) | A/B median | A/B min – max |", "|---|---|---|---|---|"]
    for name, t in times.items():
        if "error" in t:
            out.append(f"| {name} | – | – | – | {t['error']} |")
        else:
            out.append(f"| {name} | {t['grid']:.2f} | {t['arap']:.2f} | {t['ratio']:.2f} | "
                       f"{t['ratio_min']:.2f} – {t['ratio_max']:.2f} |")
    out += ["", END]
    return "\n".join(out) + "\n"


def coarse_reading(rows: list[dict]) -> str:
    """What the density sweep says about coarse rounding (the paper's open problem), from the rows."""
    by = {}
    for r in rows:
        if "error" not in r and r.get("seamless"):
            by.setdefault(r["mesh"], []).append(r["mean"] / r["seamless"])
    if not by:
        return ""
    parts = [f"{m} {' → '.join(f'{x:.2f}' for x in v)}" for m, v in by.items()]
    return ("Coarse rounding (grid distortion over the seamless map's, default → N/4 → N/16): " + "; ".join(parts)
            + ". The greedy rounding moves every translation and cone by at most half a grid edge; that costs "
            "little while a grid edge is small against the distances between cones, and more as the grid "
            "coarsens: at N/16 a half-edge move is a sizable fraction of the feature sizes and cone spacing, "
            "and cone pairs that the collapse cancels (the cones column) change the seamless map itself. "
            "T-mesh quantization (QGP, Bi-MDF) chooses the integers jointly instead, which is where it pays off.")


def splice(path: Path, text: str) -> None:
    old = path.read_text() if path.is_file() else ""
    if BEGIN in old and END in old:
        head, rest = old.split(BEGIN, 1)
        tail = rest.split(END, 1)[1].lstrip("\n")
        new = head + text + ("\n" + tail if tail else "")
    else:
        new = old.rstrip("\n") + ("\n\n" if old else "") + text
    path.write_text(new)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default=str(REPO / "target" / "release"), help="prebuilt stage binaries")
    ap.add_argument("--out", default=str(REPO / "BENCHMARKS.md"), help="file to splice section (k) into")
    ap.add_argument("--meshes", default=",".join(DEFAULT_MESHES), help="shared mesh names, comma-separated")
    ap.add_argument("--runs", type=int, default=5, help="timed runs of each stage")
    ap.add_argument("--keep", help="keep the outputs in this folder (default: a scratch folder, removed)")
    args = ap.parse_args()
    shared = common.shared_dir()
    if shared is None:
        log("../shared/meshes not found")
        return 2
    evaluator = shared / "eval" / "evalparam.py"
    try:
        ensure_python_packages(sys.executable, ["numpy", "scipy"], log=log)
    except RuntimeError as e:
        log(str(e))
        return 1
    ensure_libigl(sys.executable, log=log)
    bin_dir = Path(args.bin).resolve()
    work = Path(args.keep).resolve() if args.keep else Path(tempfile.mkdtemp(prefix="incflat-grid-bench-"))
    rows, times = [], {}
    try:
        for name in [m for m in args.meshes.split(",") if m]:
            mesh = mesh_path(shared, name)
            if mesh is None:
                rows.append({"mesh": name, "grid_args": "–", "error": "not among the shared meshes"})
                continue
            log(f"{name}: default density")
            base = one_density(bin_dir, evaluator, name, mesh, work, None)
            rows.append(base)
            if "error" in base:
                continue
            log(f"{name}: timing integer-grid against arap-global")
            scratch = work / "timing"
            scratch.mkdir(exist_ok=True)
            times[name] = time_pair(bin_dir, Path(base["gdir"]), args.runs, scratch)
            for div in DIVISORS[1:]:
                q = round(base["requested"] / div)
                log(f"{name}: --quads {q}")
                rows.append(one_density(bin_dir, evaluator, name, mesh, work, q))
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    text = section(rows, times, args.runs)
    splice(Path(args.out), text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
