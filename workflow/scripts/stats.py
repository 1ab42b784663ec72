#!/usr/bin/env python3
"""The per-mesh table of a workflow run: <out>/stats.tsv (workflow/Snakefile's rule `stats`).

One row per mesh folder <out>/<name>/: the mesh's size (`incflat-inspect --json
mesh.art`), the parametrization's cones, seams, distortion and flips
(`incflat-inspect --json param.art`; arap-global's summary line in its log when
incflat-inspect cannot read param.art), and the stages' wall time and peak memory
(Snakemake's benchmark files <out>/benchmarks/<name>/<stage>.tsv). A missing or
unreadable value is NA, never 0; the status column says why
(ok / incomplete: no X / inspect error: ...).

Standalone, for a run that did not finish (the workflow writes this itself, as
<out>/stats.partial.tsv, when a job fails):

    python3 workflow/scripts/stats.py --out out [--bin target/release] [--output out/stats.partial.tsv]

Python 3 standard library; tools/common.py for incflat-inspect and the log parser.
"""
from __future__ import annotations

import argparse
import csv
import math
import os
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tools"))
import common  # noqa: E402

# Benchmark / log names of the stages, in pipeline order (the report is timed apart).
PIPELINE_STAGES = ["mesh-import", "discrete-geometry", "cone-flatten", "cone-round", "cross-field", "arap-global",
                   "export-obj", "export-glb", "repair-map"]
REPORT_STAGE = "report"
# What `make run` leaves in the folder, in the order the stages write it.
ARTIFACTS = ["mesh.art", "geometry.art", "cones.art", "field.art", "param.art", "param.obj", "param.glb",
             "repair.json"]
REPORT_FILE = "report/index.html"
# Each stage's log and the file it writes (cone-flatten's only without external cones).
STAGE_OUTPUT = [("mesh-import", "mesh.art"), ("discrete-geometry", "geometry.art"), ("cone-flatten", "candidates.art"),
                ("cone-round", "cones.art"), ("cross-field", "field.art"), ("arap-global", "param.art"),
                ("export-obj", "param.obj"), ("export-glb", "param.glb"), ("repair-map", "repair.json"),
                (REPORT_STAGE, REPORT_FILE)]

COLUMNS = ["name", "mesh", "status", "n_vertices", "n_faces", "components", "genus", "cones", "seam_edges",
           "mean_distortion", "area_weighted_distortion", "max_distortion", "flipped", "folded_cones",
           "arap_iterations", "arap_converged", "time_s", "report_s", "max_rss_mb"]


def final_files(report: bool) -> list[str]:
    """The files `make run` ends with (its targets), relative to the mesh folder."""
    return ["param.obj", "param.glb", "repair.json"] + ([REPORT_FILE] if report else [])


def cell(v) -> str:
    if v is None:
        return "NA"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.6g}"
    return " ".join(str(v).split())  # one line, no tabs


def benchmark(path: Path) -> dict | None:
    """The first data row of a Snakemake benchmark file, {column: value}, or None."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f, delimiter="\t"))
    except OSError:
        return None
    return rows[0] if rows else None


def number(x):
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def times(out: Path, name: str) -> dict:
    """time_s (pipeline stages summed), report_s and max_rss_mb (over every stage) from the benchmark files."""
    bdir = out / "benchmarks" / name
    total, rss, report_s, seen = 0.0, None, None, False
    for stage in PIPELINE_STAGES + [REPORT_STAGE]:
        b = benchmark(bdir / f"{stage}.tsv")
        if b is None:
            continue
        s, m = number(b.get("s")), number(b.get("max_rss"))
        if m is not None:
            rss = m if rss is None else max(rss, m)
        if stage == REPORT_STAGE:
            report_s = s
        elif s is not None:
            total, seen = total + s, True
    return {"time_s": total if seen else None, "report_s": report_s, "max_rss_mb": rss}


def row(out: Path, name: str, mesh, inspect: str, report: bool) -> dict:
    d = out / name
    r = dict.fromkeys(COLUMNS)
    r.update(name=name, mesh=mesh)
    notes = []
    expected = ARTIFACTS + ([REPORT_FILE] if report else [])
    missing = [a for a in expected if not (d / a).is_file()]
    if missing:
        notes.append(f"incomplete: no {missing[0]}")
        # The stage that ran (its log is there) but left no output: it failed; its first error line.
        for stage, made in STAGE_OUTPUT:
            log = out / "logs" / name / f"{stage}.log"
            if log.is_file() and not (d / made).is_file():
                notes.append(f"{stage} failed: {common.first_error(common.read_text(log)) or '(empty log)'}")
                break
    if (d / "mesh.art").is_file():
        doc, err = common.inspect_json(inspect, d / "mesh.art")
        if err:
            notes.append(f"inspect error (mesh.art): {err}")
        else:
            s = doc.get("summary", {})
            comps = s.get("components")
            genus = [c.get("genus") for c in comps] if isinstance(comps, list) else []
            r.update(n_vertices=s.get("vertices"), n_faces=s.get("faces"),
                     components=len(comps) if isinstance(comps, list) else None,
                     genus=sum(genus) if genus and all(isinstance(g, int) for g in genus) else None)
            if r["mesh"] is None:
                r["mesh"] = (s.get("source") or {}).get("file")
    if (d / "param.art").is_file():
        doc, err = common.inspect_json(inspect, d / "param.art")
        if err:
            notes.append(f"inspect error (param.art): {err}")
            s = common.parm_summary_from_stderr(common.read_text(out / "logs" / name / "arap-global.log"))
            if s is not None:
                notes.append("param values from arap-global.log")
        else:
            s = doc.get("summary", {})
        if s is not None:
            dist, seams, arap = s.get("distortion") or {}, s.get("seams") or {}, s.get("arap") or {}
            r.update(cones=seams.get("cones"), seam_edges=seams.get("edges"), folded_cones=seams.get("folded_cones"),
                     mean_distortion=dist.get("mean"), area_weighted_distortion=dist.get("area_weighted"),
                     max_distortion=dist.get("max"), flipped=dist.get("flipped"),
                     arap_iterations=arap.get("iterations"), arap_converged=arap.get("converged"))
    r.update(times(out, name))
    r["status"] = "; ".join(notes) if notes else "ok"
    return r


def write_stats(out, meshes: dict, inspect, dest, *, report: bool = True,
                jobs: int = 2) -> list[dict]:
    """Writes the table of the mesh folders `meshes` ({folder name: source path or None}) under
    `out` to `dest` (TSV, atomically); returns the rows. A folder that is not there (a run that
    did not finish) gets a row too, status `incomplete: no mesh.art`."""
    out, dest = Path(out), Path(dest)
    names = list(meshes)
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as ex:
        rows = list(ex.map(lambda n: row(out, n, meshes[n], str(inspect), report), names))
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = dest.with_name(dest.name + ".tmp")
    with open(tmp, "w", newline="") as f:
        f.write("\t".join(COLUMNS) + "\n")
        for r in rows:
            f.write("\t".join(cell(r[c]) for c in COLUMNS) + "\n")
    os.replace(tmp, dest)
    return rows


def read_stats(path) -> list[dict]:
    """The rows of a stats.tsv, as strings."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f, delimiter="\t"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="out", help="the workflow's out folder (default: out)")
    ap.add_argument("--bin", default=str(REPO / "target" / "release"), help="folder with incflat-inspect")
    ap.add_argument("--output", help="the table (default: <out>/stats.partial.tsv)")
    ap.add_argument("--no-report", action="store_true", help="the run had report: false")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    a = ap.parse_args(argv)
    out = Path(a.out)
    # The meshes the workflow ran: a folder with a mesh.art, or logs (a run that failed at import).
    names = {p.parent.name for p in out.glob("*/mesh.art")} | {p.name for p in out.glob("logs/*") if p.is_dir()}
    names = sorted(names - {"logs", "benchmarks"})
    if not names:
        print(f"stats.py: no mesh folders in {out}", file=sys.stderr)
        return 1
    dest = Path(a.output) if a.output else out / "stats.partial.tsv"
    rows = write_stats(out, dict.fromkeys(names), Path(a.bin) / "incflat-inspect", dest, report=not a.no_report,
                       jobs=a.jobs)
    ok = sum(r["status"] == "ok" for r in rows)
    print(f"stats.py: {dest}: {len(rows)} meshes, {ok} ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
