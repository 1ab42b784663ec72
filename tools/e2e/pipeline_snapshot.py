#!/usr/bin/env python3
"""End-to-end snapshot of the whole make pipeline (`make e2e`).

Runs `make run` on a few small fixtures into a scratch folder, summarizes every
artifact with `incflat-inspect --json` (kind, schema, producer, config and the
payload summary; checksums and digests are left out, and floats are rounded to
6 significant digits with values below 1e-9 written as 0, so that round-off
differences between CPUs do not matter), and compares the text with the
committed snapshot in tests/snapshots/pipeline/<mesh>.txt. Also checks the report
pictures, that a second run gives byte-identical outputs, and that the report
refuses mismatched artifacts.

    tools/e2e/pipeline_snapshot.py            # compare (exit 1 on a difference)
    tools/e2e/pipeline_snapshot.py --update   # rewrite the snapshots
"""
from __future__ import annotations

import argparse
import difflib
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
MESHES = ["cube", "torus", "annulus"]
ARTIFACTS = ["mesh", "geometry", "candidates", "cones", "field", "param"]


def norm(x):
    if isinstance(x, float):
        return 0 if abs(x) < 1e-9 else float(f"{x:.6g}")
    if isinstance(x, dict):
        return {k: norm(v) for k, v in x.items()}
    if isinstance(x, list):
        return [norm(v) for v in x]
    return x


def summarize(inspect: Path, art: Path) -> str:
    out = subprocess.run([str(inspect), "--json", str(art)], check=True, capture_output=True, text=True).stdout
    d = json.loads(out)
    h, p = d["header"], d["provenance"]
    doc = {
        "kind": h["kind"],
        "schema": h["schema_version"],
        "producer": p["producer"],
        "config": norm(p["config"]),
        "diagnostics": p["diagnostics"],
        "summary": norm(d["summary"]),
    }
    return json.dumps(doc, indent=1, sort_keys=True)


REPORT_FILES = ["checker_front.png", "checker_side.png", "checker_oblique.png", "distortion_front.png",
                "distortion_side.png", "distortion_oblique.png", "uv.png", "histogram.png", "history.png"]


def png_size(path: Path):
    """(width, height) of a PNG, or None if the file is not one."""
    b = path.read_bytes()[:24]
    if len(b) < 24 or b[:8] != b"\x89PNG\r\n\x1a\n" or b[12:16] != b"IHDR":
        return None
    return struct.unpack(">II", b[16:24])


def check_report(d: Path) -> str:
    """The report's pictures: every file a PNG, embedded in index.html."""
    rep = d / "report"
    html = (rep / "index.html").read_text() if (rep / "index.html").is_file() else ""
    lines = []
    for f in REPORT_FILES:
        size = png_size(rep / f) if (rep / f).is_file() else None
        embedded = html.count("data:image/png;base64,") >= len(REPORT_FILES) and f in html
        lines.append(f"{f}: {'%dx%d' % size if size else 'MISSING'}{'' if embedded else ' (not in index.html)'}")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--update", action="store_true")
    ap.add_argument("--make", default="make")
    args = ap.parse_args()
    snap_dir = REPO / "tests" / "snapshots" / "pipeline"
    snap_dir.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="incflat-e2e-"))
    failed = []
    try:
        for m in MESHES:
            mesh = f"fixtures/meshes/{m}.obj"
            r = subprocess.run([args.make, "-s", "run", f"MESH={mesh}", f"OUT={work}"], cwd=REPO,
                               capture_output=True, text=True)
            if r.returncode != 0:
                print(f"e2e: make run MESH={mesh} failed:\n{r.stdout}{r.stderr}", file=sys.stderr)
                failed.append(m)
                continue
            d = work / m
            for f in ["param.obj", "param.glb"]:
                if not (d / f).is_file():
                    print(f"e2e: {m}: {f} missing", file=sys.stderr)
                    failed.append(m)
            text = f"# make run MESH={mesh}: artifact summaries (tools/e2e/pipeline_snapshot.py)\n"
            for a in ARTIFACTS:
                text += f"\n## {a}.art\n" + summarize(REPO / "target" / "release" / "incflat-inspect", d / f"{a}.art") + "\n"
            text += "\n## report\n" + check_report(d) + "\n"
            snap = snap_dir / f"{m}.txt"
            if args.update or not snap.exists():
                snap.write_text(text)
                print(f"e2e: wrote {snap.relative_to(REPO)}")
            elif snap.read_text() != text:
                diff = difflib.unified_diff(snap.read_text().splitlines(), text.splitlines(),
                                            str(snap.relative_to(REPO)), "now", lineterm="")
                print("\n".join(diff), file=sys.stderr)
                failed.append(m)
            else:
                print(f"e2e: {m}: matches {snap.relative_to(REPO)}")
        # Determinism: a second run of the first mesh (with another thread-count
        # setting) gives byte-identical artifacts, OBJ and GLB.
        m0 = MESHES[0]
        again = work / "again"
        env = dict(os.environ, RAYON_NUM_THREADS="1")
        r = subprocess.run([args.make, "-s", "run", f"MESH=fixtures/meshes/{m0}.obj", f"OUT={again}"], cwd=REPO,
                           capture_output=True, text=True, env=env)
        names = [f"{a}.art" for a in ARTIFACTS] + ["param.obj", "param.glb"]
        differ = [n for n in names if r.returncode != 0 or not (again / m0 / n).is_file()
                  or (again / m0 / n).read_bytes() != (work / m0 / n).read_bytes()]
        if differ:
            print(f"e2e: rerun of {m0} differs in {differ} (exit {r.returncode}) {r.stderr}", file=sys.stderr)
            failed.append("determinism")
        else:
            print(f"e2e: {m0}: a second run gives byte-identical {', '.join(names)}")
        # A report of mismatched artifacts is refused (exit 2) without output.
        if (work / "cube" / "mesh.art").is_file() and (work / "torus" / "param.art").is_file():
            bad = work / "bad-report"
            r = subprocess.run([str(REPO / "target" / "release" / "incflat-report"), "--mesh", str(work / "cube" / "mesh.art"),
                                "--cones", str(work / "cube" / "cones.art"), "--param", str(work / "torus" / "param.art"),
                                "--out-dir", str(bad)], capture_output=True, text=True)
            if r.returncode != 2 or "mismatch" not in r.stderr or (bad / "index.html").exists():
                print(f"e2e: incflat-report accepted mismatched artifacts (exit {r.returncode}): {r.stderr}", file=sys.stderr)
                failed.append("report-mismatch")
            else:
                print("e2e: incflat-report rejects mismatched artifacts")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if failed:
        print(f"e2e: FAILED for {', '.join(failed)} (rerun with --update if the change is intended)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
