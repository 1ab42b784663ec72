#!/usr/bin/env python3
"""SHA-256 of every file `make run` writes, for checking that a refactor changes no numbers.

Runs `make run` (the seamless pipeline, report included) on the three e2e
fixtures and on the shared paper meshes fandisk and elephant, into a scratch
folder, and prints one line `<sha256>  <mesh>/<file>` per artifact and export
(mesh.art ... param.art, param.obj, param.glb). The report's pictures are left
out (they are checked by the e2e snapshot, and a change to the report tool is
not a change of the pipeline's numbers).

    tools/e2e/artifact_digests.py --write before.txt    # record
    tools/e2e/artifact_digests.py --check before.txt    # exit 1 on any difference

`make digests` records into out/digests.txt; `make digests-check
DIGESTS=file` compares against a recorded file.
"""
from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from common import REPO, child_env, shared_dir  # noqa: E402

FILES = ["mesh.art", "geometry.art", "candidates.art", "cones.art", "field.art", "param.art", "param.obj", "param.glb"]


def meshes() -> list[Path]:
    out = [REPO / "fixtures" / "meshes" / f"{m}.obj" for m in ("cube", "torus", "annulus")]
    shared = shared_dir()
    if shared is not None:
        out += [shared / "meshes" / "paper" / "fandisk.obj", shared / "meshes" / "paper" / "elephant.obj"]
    return out


def digests(make: str, extra: list[str]) -> list[str]:
    work = Path(tempfile.mkdtemp(prefix="incflat-digests-"))
    lines = []
    try:
        for mesh in meshes():
            r = subprocess.run([make, "-s", "run", f"MESH={mesh}", f"OUT={work}", *extra], cwd=REPO,
                               capture_output=True, text=True, env=child_env())
            if r.returncode != 0:
                raise SystemExit(f"digests: make run MESH={mesh} failed (exit {r.returncode}):\n{r.stderr}")
            for f in FILES:
                p = work / mesh.stem / f
                h = hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "MISSING"
                lines.append(f"{h}  {mesh.stem}/{f}")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return lines


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", type=Path, help="record the digests in this file")
    g.add_argument("--check", type=Path, help="compare with the digests recorded in this file")
    ap.add_argument("--make", default=os.environ.get("MAKE", "make"))
    ap.add_argument("make_args", nargs="*", help="extra make variables, e.g. PROFILE=release")
    args = ap.parse_args()
    now = digests(args.make, args.make_args)
    if args.write:
        args.write.parent.mkdir(parents=True, exist_ok=True)
        args.write.write_text("\n".join(now) + "\n")
        print(f"digests: {len(now)} files recorded in {args.write}")
        return 0
    before = args.check.read_text().splitlines()
    if before == now:
        print(f"digests: all {len(now)} files byte-identical to {args.check}")
        return 0
    old = {line.split("  ", 1)[1]: line.split("  ", 1)[0] for line in before if "  " in line}
    for line in now:
        h, name = line.split("  ", 1)
        if old.get(name) != h:
            print(f"digests: {name} differs ({old.get(name, 'absent')} -> {h})", file=sys.stderr)
    missing = sorted(set(old) - {line.split('  ', 1)[1] for line in now})
    for name in missing:
        print(f"digests: {name} no longer written", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
