"""The Snakemake workflow (workflow/Snakefile) against `make run` (standard library unittest).

    python3 -m unittest discover -s tools/tests          # binaries of target/release (make build)
    INCFLAT_BIN=/path/to/bins python3 -m unittest discover -s tools/tests

Runs `snakemake --cores 2 -s workflow/Snakefile --configfile workflow/config.yaml`
(the three fixtures of workflow/config.yaml) into a scratch folder, then
`make run MESH=... OUT=<another>` (with the same prebuilt binaries, no cargo) on
the same meshes, and checks that every file make writes is byte-identical
(candidates.stats.json up to its timings, which differ between any two runs),
that the workflow's <out>/stats.tsv has one row per mesh with the right counts,
and that a second snakemake has nothing to do.

snakemake: $SNAKEMAKE, else `snakemake` on PATH (`pip install snakemake`); when
there is none the test fails, unless INCFLAT_ALLOW_NO_SNAKEMAKE=1 (then it skips).
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "workflow" / "scripts"))
import common  # noqa: E402
import stats  # noqa: E402  (workflow/scripts/stats.py)

BIN = os.environ.get("INCFLAT_BIN") or None
BIN_DIR = Path(BIN).resolve() if BIN else common.REPO / "target" / "release"
# workflow/config.yaml's meshes, and what each must give.
MESHES = {"torus": "fixtures/meshes/torus.obj", "cube": "fixtures/meshes/cube.obj",
          "annulus": "fixtures/meshes/annulus.obj"}
FACES = {"torus": 576, "cube": 192, "annulus": 256}
ARTIFACTS = ["mesh.art", "geometry.art", "candidates.art", "cones.art", "field.art", "param.art", "param.obj",
             "param.glb", "repair.json"]


def find_snakemake() -> str | None:
    exe = os.environ.get("SNAKEMAKE") or shutil.which("snakemake")
    return exe if exe and (shutil.which(exe) or Path(exe).is_file()) else None


def run(argv, what: str, timeout: float = 600) -> str:
    r = subprocess.run([str(a) for a in argv], cwd=common.REPO, capture_output=True, text=True,
                       env=common.child_env(), timeout=timeout, stdin=subprocess.DEVNULL)
    out = r.stdout + "\n" + r.stderr
    if r.returncode != 0:
        raise AssertionError(f"{what} failed (exit {r.returncode}):\n{out[-6000:]}")
    return out


class WorkflowMatchesMakeRun(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.snakemake = find_snakemake()
        if cls.snakemake is None:
            if os.environ.get("INCFLAT_ALLOW_NO_SNAKEMAKE") == "1":
                raise unittest.SkipTest("snakemake not found (INCFLAT_ALLOW_NO_SNAKEMAKE=1)")
            raise AssertionError("snakemake not found: `pip install snakemake`, or SNAKEMAKE=/path/to/snakemake "
                                 "(INCFLAT_ALLOW_NO_SNAKEMAKE=1 skips this test)")
        if not (BIN_DIR / "incflat-inspect").is_file():
            raise AssertionError(f"no stage binaries in {BIN_DIR}: `make build` first (or set INCFLAT_BIN)")
        cls.tmp = Path(tempfile.mkdtemp(prefix="incflat-workflow-test-"))
        cls.sm_out, cls.mk_out = cls.tmp / "snakemake", cls.tmp / "make"
        cls.base = [cls.snakemake, "--cores", "2", "-s", "workflow/Snakefile", "--configfile", "workflow/config.yaml",
                    "--config", f"out={cls.sm_out}", f"bin={BIN_DIR}"]
        try:
            run(cls.base, "snakemake")
            for name, mesh in MESHES.items():
                run(["make", "--no-print-directory", *common.prebuilt_make_args(BIN_DIR), "run", f"MESH={mesh}",
                     f"OUT={cls.mk_out}"], f"make run MESH={mesh}")
        except BaseException:
            shutil.rmtree(cls.tmp, ignore_errors=True)
            raise

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_artifacts_byte_identical(self):
        for name in MESHES:
            for art in ARTIFACTS + ["report/index.html"]:
                with self.subTest(mesh=name, artifact=art):
                    a, b = self.sm_out / name / art, self.mk_out / name / art
                    self.assertTrue(a.is_file(), f"the workflow wrote no {a}")
                    self.assertTrue(a.read_bytes() == b.read_bytes(), f"{a} differs from make run's {b}")
            with self.subTest(mesh=name, artifact="candidates.stats.json"):
                a, b = (json.loads((o / name / "candidates.stats.json").read_text()) for o in (self.sm_out, self.mk_out))
                self.assertEqual(common.without_timings(a), common.without_timings(b))

    def test_readme_documents_the_command_tested_here(self):
        readme = (common.REPO / "README.md").read_text()
        documented = " ".join(str(a) for a in self.base[1:7])
        self.assertIn(f"snakemake {documented}", readme)
        self.assertEqual(documented, "--cores 2 -s workflow/Snakefile --configfile workflow/config.yaml")

    def test_same_files_as_make_run(self):
        for name in MESHES:
            files = [sorted(str(p.relative_to(o / name)) for p in (o / name).rglob("*")) for o in (self.sm_out,
                                                                                                   self.mk_out)]
            self.assertEqual(files[0], files[1], f"{name}: the workflow's files differ from make run's")

    def test_stats_table(self):
        rows = stats.read_stats(self.sm_out / "stats.tsv")
        self.assertEqual([r["name"] for r in rows], list(MESHES))
        for r in rows:
            name = r["name"]
            with self.subTest(mesh=name):
                self.assertEqual(r["status"], "ok")
                self.assertEqual(r["mesh"], MESHES[name])
                self.assertEqual(int(r["n_faces"]), FACES[name])
                # Every number as incflat-inspect reads make run's own artifacts.
                m, err = common.inspect_json(BIN_DIR / "incflat-inspect", self.mk_out / name / "mesh.art")
                self.assertIsNone(err)
                p, err = common.inspect_json(BIN_DIR / "incflat-inspect", self.mk_out / name / "param.art")
                self.assertIsNone(err)
                self.assertEqual(int(r["n_vertices"]), m["summary"]["vertices"])
                s = p["summary"]
                self.assertEqual(int(r["cones"]), s["seams"]["cones"])
                self.assertEqual(int(r["seam_edges"]), s["seams"]["edges"])
                self.assertEqual(int(r["flipped"]), s["distortion"]["flipped"])
                self.assertAlmostEqual(float(r["mean_distortion"]), s["distortion"]["mean"],
                                       delta=1e-5 * max(1.0, abs(s["distortion"]["mean"])))
                self.assertAlmostEqual(float(r["max_distortion"]), s["distortion"]["max"],
                                       delta=1e-5 * max(1.0, abs(s["distortion"]["max"])))
                self.assertGreaterEqual(float(r["time_s"]), 0.0)
                self.assertGreaterEqual(float(r["report_s"]), 0.0)
        cones = {r["name"]: int(r["cones"]) for r in rows}
        self.assertEqual(cones["cube"], 8)      # the 8 corners, k = 1 each
        self.assertGreater(cones["torus"], 0)
        self.assertEqual(cones["annulus"], 0)   # flat interior

    def test_second_run_has_nothing_to_do(self):
        out = run([*self.base, "-n"], "snakemake -n")
        self.assertIn("Nothing to be done", out)


class StatsTableOfAFailedRun(unittest.TestCase):
    """A mesh whose import failed: a row with NA values and the stage's error, not a crash."""

    def test_failed_import(self):
        d = Path(tempfile.mkdtemp(prefix="incflat-workflow-test-"))
        try:
            (d / "logs" / "bad").mkdir(parents=True)
            (d / "logs" / "bad" / "mesh-import.log").write_text("error: validating `bad.obj`: face 0 is broken\n")
            rows = stats.write_stats(d, {"bad": "bad.obj"}, BIN_DIR / "incflat-inspect", d / "stats.partial.tsv")
            self.assertEqual(len(rows), 1)
            back = stats.read_stats(d / "stats.partial.tsv")
            self.assertEqual(back[0]["name"], "bad")
            self.assertEqual(back[0]["n_faces"], "NA")
            self.assertEqual(back[0]["time_s"], "NA")
            self.assertIn("incomplete: no mesh.art", back[0]["status"])
            self.assertIn("mesh-import failed: error: validating", back[0]["status"])
        finally:
            shutil.rmtree(d, ignore_errors=True)


if __name__ == "__main__":
    unittest.main()
