#!/usr/bin/env python3
"""make stress: every generated stress mesh through `make run`, verified.

Generates the meshes with `gen-stress` (incflat-testkit: punched holes, genus
20 to 80 closed and punched, a 1:1000 ribbon and cylinder, slivers, offset and
scaled copies, 1000 components, one triangle, a flipped face, duplicated faces,
a Moebius strip), runs each through the seamless pipeline with the prebuilt
binaries, scores param.obj with `evalparam.py --seam-tol 1e-9` (on the
repaired mesh: param.obj itself, since repair may add vertices), and writes
OUT/stress.md and OUT/stress.json. Exit 1 when any mesh crashes, times out,
ends in an unverified map (not seamless, flipped or degenerate UV triangles)
or exits 2, which would blame valid input (every stress mesh has a map), or
when an offset or scaled copy of the reference torus does not give the
reference's cones and distortion.

    python3 tools/stress/stress.py --bin target/release --out out/stress [--ci] [--timeout 600]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common  # noqa: E402

EVALUATOR = common.SHARED / "eval" / "evalparam.py"
BUNNY = common.SHARED / "meshes" / "paper" / "bunny_closed.obj"


def run_case(mesh: Path, out: Path, bin_dir: Path, timeout: float) -> dict:
    """make run on one mesh: outcome, exit code, first error, seconds."""
    log = out / (mesh.stem + ".log")
    t0 = time.monotonic()
    with open(log, "wb") as f:
        proc = common.start(["make", "-s", *common.prebuilt_make_args(bin_dir), "run", f"MESH={mesh}",
                             f"OUT={out / 'runs'}"], stdout=f, stderr=subprocess.STDOUT)
        timed_out = common.wait_or_kill(proc, timeout)
    secs = time.monotonic() - t0
    res = {"seconds": round(secs, 2), "rc": proc.returncode, "log": common.rel(log)}
    if timed_out:
        res["outcome"] = f"timeout after {timeout:.0f} s"
        return res
    if proc.returncode != 0:
        text = log.read_text(errors="replace")
        res["error"] = common.first_error(text)
        res["stage_exit"] = stage_exit(text)
        res["outcome"] = ("rejected as invalid input (exit 2)" if res["stage_exit"] == 2
                          else f"failed (exit {res['stage_exit']})")
        return res
    res["outcome"] = "map"
    return res


def stage_exit(text: str) -> int | None:
    """The failing stage's exit code, from make's `make: *** [...] Error N` line."""
    for line in text.splitlines():
        if line.startswith("make: ***") and "Error " in line:
            try:
                return int(line.rsplit("Error ", 1)[1].split()[0])
            except ValueError:
                return None
    return None


def evaluate(obj: Path, timeout: float) -> dict:
    try:
        r = subprocess.run(["python3", str(EVALUATOR), str(obj), "--json", "--seam-tol", "1e-9"],
                           capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"verified": False, "why": "evaluator timed out"}
    try:
        d = json.loads(r.stdout)
    except json.JSONDecodeError:
        return {"verified": False, "why": common.first_error(r.stderr)}
    raw = d.get("distortion", {}).get("raw", {})
    seams = d.get("seams", {})
    out = {
        "seamless": seams.get("seamless"),
        "seam_error": max(seams.get("angle_deviation_max") or 0.0,
                          (seams.get("chains") or {}).get("translation_deviation_max_rel") or 0.0),
        "flipped": raw.get("flipped"),
        "degenerate": raw.get("degenerate"),
        "distortion": (d.get("distortion", {}).get("rescaled", {}).get("metrics", {})
                       .get("isometric", {}).get("mean")),
        "cones": (d.get("cones") or {}).get("cones"),
    }
    out["verified"] = bool(out["seamless"]) and out["flipped"] == 0 and out["degenerate"] == 0
    if not out["verified"]:
        out["why"] = f"seamless {out['seamless']}, flipped {out['flipped']}, degenerate {out['degenerate']}"
    return out


def fmt(x, digits=4):
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    return str(x)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", type=Path, default=common.REPO / "target" / "release")
    ap.add_argument("--out", type=Path, default=common.REPO / "out" / "stress")
    ap.add_argument("--ci", action="store_true", help="only the small subset that CI runs")
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds per mesh (default %(default)s)")
    ap.add_argument("--only", default="", help="comma-separated case names (stems) to run")
    args = ap.parse_args()
    bin_dir = args.bin.resolve()
    out = args.out.resolve()
    meshes = out / "meshes"
    meshes.mkdir(parents=True, exist_ok=True)
    gen = [str(bin_dir / "gen-stress"), str(meshes)]
    if args.ci:
        gen.append("--ci")
    elif BUNNY.exists():
        gen += ["--bunny", str(BUNNY)]
    subprocess.run(gen, check=True)
    cases = [ln.split("\t") for ln in (meshes / "cases.tsv").read_text().splitlines()[1:] if ln.strip()]
    only = {s for s in args.only.split(",") if s}
    rows = []
    for name, family, _ci in cases:
        mesh = meshes / name
        if only and mesh.stem not in only:
            continue
        res = run_case(mesh, out, bin_dir, args.timeout)
        res.update(name=mesh.stem, family=family)
        if res["outcome"] == "map":
            res.update(evaluate(out / "runs" / mesh.stem / "param.obj", args.timeout))
            doc, _ = common.inspect_json(bin_dir / "incflat-inspect", out / "runs" / mesh.stem / "param.art")
            res["folded_cones"] = ((doc or {}).get("summary") or {}).get("seams", {}).get("folded_cones")
            if not res["verified"]:
                res["outcome"] = "unverified map"
        rows.append(res)
        print(f"stress: {mesh.stem:28} {res['outcome']:26} {res['seconds']:7.2f} s"
              + (f"  ({res.get('error') or res.get('why')})" if res["outcome"] not in ("map",) else ""),
              flush=True)
    # Offset and scaled copies of the reference torus must give its map: the
    # same cones and the same distortion (to 1e-3 relative).
    ref = next((r for r in rows if r["name"] == "reference_torus" and r["outcome"] == "map"), None)
    for r in rows:
        if ref is None or r["outcome"] != "map" or not r["name"].startswith(("offset_", "scale_")):
            continue
        same_cones = r.get("cones") == ref.get("cones")
        d, d0 = r.get("distortion"), ref.get("distortion")
        if not (same_cones and d is not None and d0 is not None and abs(d - d0) <= 1e-3 * abs(d0)):
            r["outcome"] = "differs from reference_torus"
            r["why"] = f"cones {r.get('cones')} vs {ref.get('cones')}, distortion {d} vs {d0}"
    bad = [r for r in rows if r["outcome"] != "map"]
    (out / "stress.json").write_text(json.dumps({"cases": rows, "git": common.git_state()}, indent=1) + "\n")
    lines = ["# Stress families", "",
             f"`make stress{' (CI subset)' if args.ci else ''}`: {len(rows)} meshes, {len(rows) - len(bad)} verified "
             f"maps (`evalparam.py param.obj --json --seam-tol 1e-9`: seamless, 0 flipped, 0 degenerate).", "",
             "Seam error: the larger of the seam angle deviation (radians) and the seam translation deviation "
             "(relative to the UV bounding box).", "",
             "| mesh | family | result | cones | folded cones | mean distortion | flipped | seam error | seconds |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        result = r["outcome"] + (f": {r.get('error') or r.get('why')}" if r["outcome"] != "map" else "")
        lines.append(f"| {r['name']} | {r['family']} | {result} | {fmt(r.get('cones'))} | "
                     f"{fmt(r.get('folded_cones'))} | {fmt(r.get('distortion'))} | "
                     f"{fmt(r.get('flipped'))} | {fmt(r.get('seam_error'), 2)} | {r['seconds']:.2f} |")
    (out / "stress.md").write_text("\n".join(lines) + "\n")
    print(f"stress: {len(rows) - len(bad)}/{len(rows)} verified; table in {common.rel(out / 'stress.md')}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
