#!/usr/bin/env python3
"""End-to-end snapshot of the whole make pipeline (`make e2e`).

Runs `make run` on a few small fixtures into a scratch folder, summarizes every
artifact with `incflat-inspect --json` (kind, schema, producer, config and the
payload summary; checksums and digests are left out, and floats are rounded to
6 significant digits with values below 1e-9 written as 0, so that round-off
differences between CPUs do not matter), and compares the text with the
committed snapshot in tests/snapshots/pipeline/<mesh>.txt.

    tools/e2e/pipeline_snapshot.py            # compare (exit 1 on a difference)
    tools/e2e/pipeline_snapshot.py --update   # rewrite the snapshots
"""
from __future__ import annotations

import argparse
import difflib
import json
import shutil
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
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if failed:
        print(f"e2e: FAILED for {', '.join(failed)} (rerun with --update if the change is intended)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
