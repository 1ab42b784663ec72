"""Tests of tools/common.py (`make tools-test`; standard library unittest).

    python3 -m unittest discover -s tools/tests          # binaries of target/release (make builds them)
    INCFLAT_BIN=/path/to/bins python3 -m unittest discover -s tools/tests   # prebuilt, no cargo

The pipeline tests run `make run` on fixtures/meshes/cube.obj (and on the shared
genus/eight.obj with config/arap-global-unguarded.toml, which folds cones, when
the shared meshes are there) and check that arap-global's real summary line
parses, field by field, to what `incflat-inspect --json param.art` says.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common  # noqa: E402

BIN = os.environ.get("INCFLAT_BIN") or None
BIN_DIR = Path(BIN).resolve() if BIN else common.REPO / "target" / "release"


def make_run(mesh: Path, out: Path, *extra: str, env: dict | None = None) -> str:
    """`make run` (with -o build BIN=$INCFLAT_BIN when set) with `env` added to
    the child environment: make's merged stdout and stderr."""
    r = subprocess.run(["make", "--no-print-directory", *common.prebuilt_make_args(BIN), "run", f"MESH={mesh}",
                        f"OUT={out}", *extra], cwd=common.REPO, capture_output=True, text=True,
                       env=common.child_env(**(env or {})), timeout=600)
    if r.returncode != 0:
        raise AssertionError(f"make run MESH={mesh} failed (exit {r.returncode}):\n{r.stdout}\n{r.stderr}")
    return r.stdout + "\n" + r.stderr


class ArapSummaryOnRealOutput(unittest.TestCase):
    """The parser against arap-global's current summary line (the folded-cones column of `make compare`)."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = Path(tempfile.mkdtemp(prefix="incflat-tools-test-"))

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def check_run(self, mesh: Path, param_dir: str, *extra: str) -> dict:
        log = make_run(mesh, self.tmp, *extra)
        parsed = common.parse_arap_summary(log)
        self.assertIsNotNone(parsed, f"no arap-global summary line in make's output:\n{log}")
        self.assertEqual(common.missing_arap_fields(parsed), [],
                         f"fields not found in arap-global's summary line: {parsed['line']}")
        doc, err = common.inspect_json(BIN_DIR / "incflat-inspect", self.tmp / param_dir / "param.art")
        self.assertIsNone(err)
        s = doc["summary"]
        # Counts: exact. The folded-cones count is the field the compare table shows.
        self.assertEqual(parsed["folded_cones"], s["seams"]["folded_cones"])
        self.assertEqual(parsed["branch_points"], s["seams"]["branch_points"])
        self.assertEqual(parsed["cones"], s["seams"]["cones"])
        self.assertEqual(parsed["seam_edges"], s["seams"]["edges"])
        self.assertEqual(parsed["flipped"], s["distortion"]["flipped"])
        self.assertEqual(parsed["iterations"], s["arap"]["iterations"])
        self.assertEqual(parsed["converged"], s["arap"]["converged"])
        # Rounded numbers: within the line's rounding.
        self.assertAlmostEqual(parsed["mean"], s["distortion"]["mean"], delta=6e-5)
        self.assertAlmostEqual(parsed["area_weighted"], s["distortion"]["area_weighted"], delta=6e-5)
        self.assertAlmostEqual(parsed["max"], s["distortion"]["max"], delta=6e-4)
        self.assertAlmostEqual(parsed["below_0_2"], s["distortion"]["below_0_2"], delta=6e-4)
        self.assertTrue(math.isclose(parsed["energy"], s["arap"]["energy"], rel_tol=1e-5, abs_tol=1e-30))
        # The fallback PARM summary bench uses when incflat-inspect fails has the same fields.
        fb = common.parm_summary_from_stderr(log)
        self.assertIsNotNone(fb)
        for part, fields in fb.items():
            if isinstance(fields, dict):
                for k, v in fields.items():
                    self.assertIn(k, s[part], f"{part}.{k} is not a PARM summary field")
                    self.assertIsNotNone(v, f"{part}.{k} missing from the fallback")
        return parsed

    def test_cube(self):
        p = self.check_run(common.REPO / "fixtures" / "meshes" / "cube.obj", "cube")
        self.assertEqual(p["cones"], 8)

    @unittest.skipUnless(common.shared_dir() and (common.SHARED / "meshes" / "genus" / "eight.obj").is_file(),
                         "shared meshes not found")
    def test_folded_cones_unguarded(self):
        """config/arap-global-unguarded.toml folds cones on eight: a nonzero count that must come through."""
        p = self.check_run(common.SHARED / "meshes" / "genus" / "eight.obj", "eight-arap-global-unguarded",
                           "ARAP_CONFIG=config/arap-global-unguarded.toml")
        self.assertGreater(p["folded_cones"], 0)


LINE = ("arap-global: 85 iterations (converged, within 1% of the final energy after 1), energy 2.564017e-2; "
        "distortion mean 0.1263, area-weighted 0.1262, max 1.415, 90.9% below 0.2, 0 flipped, 2 cones folded, "
        "2 branch points, min det J 4.48e-2; 20 cones, 513 seam edges, seam residual 1.8e-16")


class WeldRunsGetTheirOwnFolder(unittest.TestCase):
    """`make run WELD=1` after a plain run of the same mesh (and the other way
    round) must not reuse the other's mesh.art: welding changes the mesh, so
    the welded run lives in `<name>-weld/`."""

    def test_plain_then_weld_then_plain(self):
        mesh = common.REPO / "fixtures" / "meshes" / "dirty" / "duplicate_positions.obj"
        with tempfile.TemporaryDirectory(prefix="incflat-weld-test-") as tmp:
            out = Path(tmp)
            make_run(mesh, out)
            plain = out / "duplicate_positions" / "mesh.art"
            before = plain.read_bytes()
            make_run(mesh, out, "WELD=1")
            welded = out / "duplicate_positions-weld" / "mesh.art"
            self.assertTrue(welded.is_file(), "WELD=1 wrote no mesh.art in duplicate_positions-weld/")
            self.assertNotEqual(welded.read_bytes(), before, "the welded mesh should differ from the plain one")
            self.assertEqual(plain.read_bytes(), before, "WELD=1 overwrote the plain run's mesh.art")
            self.assertTrue((out / "duplicate_positions-weld" / "param.obj").is_file())
            # A plain run again has no stage to redo (its folder was never touched);
            # `-o build` so that make's always-run build step does not mark every
            # binary, and so every artifact, as stale.
            r = subprocess.run(["make", "--no-print-directory", "-n", *common.prebuilt_make_args(BIN_DIR), "run",
                                f"MESH={mesh}", f"OUT={out}"], cwd=common.REPO, capture_output=True, text=True,
                               env=common.child_env(), timeout=600)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertNotIn("mesh-io import", r.stdout, f"make -n run would redo the import:\n{r.stdout}")
            self.assertNotIn("arap-global", r.stdout, f"make -n run would redo arap-global:\n{r.stdout}")


class ThreadCountDoesNotChangeOutputs(unittest.TestCase):
    """`make run` on the default mesh with INCFLAT_THREADS=1 and =2 (threads
    come only from incflat_stage::par: the report's pictures) writes the same
    bytes in every file, timings in candidates.stats.json aside."""

    def test_one_and_two_threads(self):
        mesh = common.REPO / "fixtures" / "meshes" / "genus2_blob.obj"
        with tempfile.TemporaryDirectory(prefix="incflat-threads-test-") as tmp:
            outs = {}
            for t in ("1", "2"):
                out = Path(tmp) / f"t{t}"
                make_run(mesh, out, env={"INCFLAT_THREADS": t})
                outs[t] = out / "genus2_blob"
            files = sorted(p.relative_to(outs["1"]) for p in outs["1"].rglob("*") if p.is_file())
            self.assertIn(Path("report/index.html"), files)
            self.assertGreaterEqual(len([f for f in files if f.suffix == ".png"]), 9)
            self.assertEqual(files, sorted(p.relative_to(outs["2"]) for p in outs["2"].rglob("*") if p.is_file()))
            for f in files:
                a, b = (outs["1"] / f).read_bytes(), (outs["2"] / f).read_bytes()
                if f.name == "candidates.stats.json":
                    self.assertEqual(common.without_timings(json.loads(a)), common.without_timings(json.loads(b)), str(f))
                else:
                    self.assertEqual(a, b, f"{f} differs between 1 and 2 threads")


class ArapSummaryParser(unittest.TestCase):
    def test_fields(self):
        p = common.parse_arap_summary("cross-field: 1 seam edges\n" + LINE + "\nmesh-io: wrote x\n")
        self.assertEqual(p["line"], LINE)
        self.assertEqual((p["iterations"], p["converged"], p["to_1pct"]), (85, True, 1))
        self.assertEqual((p["flipped"], p["folded_cones"], p["branch_points"]), (0, 2, 2))
        self.assertEqual((p["cones"], p["seam_edges"]), (20, 513))
        self.assertAlmostEqual(p["energy"], 2.564017e-2)
        self.assertAlmostEqual(p["below_0_2"], 0.909)
        self.assertAlmostEqual(p["area_weighted"], 0.1262)
        self.assertAlmostEqual(p["min_det"], 4.48e-2)
        self.assertEqual(common.missing_arap_fields(p), [])

    def test_last_line_wins_and_variants(self):
        other = LINE.replace("85 iterations (converged", "7 iterations (not converged").replace(
            "2 cones folded", "1 cone folded").replace("mean 0.1263", "mean NaN")
        p = common.parse_arap_summary(LINE + "\n" + other)
        self.assertEqual((p["iterations"], p["converged"], p["folded_cones"]), (7, False, 1))
        self.assertTrue(math.isnan(p["mean"]))

    def test_missing_line_or_field_is_none_not_zero(self):
        self.assertIsNone(common.parse_arap_summary("cross-field: 29 seam edges\n"))
        self.assertEqual(common.missing_arap_fields(None), list(common.ARAP_FIELDS))
        # The format before branch points: "N flipped (M cones folded);" -- the old compare regex's target.
        old = ("arap-global: 3 iterations (converged, within 1% of the final energy after 1), energy 1e-3; "
               "distortion mean 0.1, area-weighted 0.1, max 0.2, 90.0% below 0.2, 0 flipped (2 cones folded); "
               "8 cones, 29 seam edges, seam residual 1e-16")
        p = common.parse_arap_summary(old)
        self.assertEqual(p["folded_cones"], 2)
        self.assertIsNone(p["branch_points"])
        self.assertEqual(common.missing_arap_fields(p), ["branch_points", "min_det"])
        # A line without the count: None, never 0.
        p = common.parse_arap_summary(LINE.replace("2 cones folded, ", ""))
        self.assertIsNone(p["folded_cones"])
        self.assertIn("folded_cones", common.missing_arap_fields(p))

    def test_fallback_summary(self):
        fb = common.parm_summary_from_stderr(LINE)
        self.assertEqual(fb["seams"], {"cones": 20, "edges": 513, "max_residual": 1.8e-16, "folded_cones": 2,
                                       "branch_points": 2})
        self.assertEqual(fb["arap"], {"iterations": 85, "converged": True, "energy": 2.564017e-2})
        self.assertIsNone(common.parm_summary_from_stderr("arap-global: failed\n"))
        self.assertIsNone(common.parm_summary_from_stderr(""))


class MeshConversion(unittest.TestCase):
    def setUp(self):
        self.tmp = Path(tempfile.mkdtemp(prefix="incflat-tools-test-"))

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def convert(self, name: str, data: bytes):
        src = self.tmp / name
        src.write_bytes(data)
        dst = self.tmp / (name + ".obj")
        path, err = common.obj_for_evaluator(src, dst)
        if err is not None:
            return None, err
        self.assertEqual(path, dst)
        lines = [ln for ln in dst.read_text().splitlines() if not ln.startswith("#")]
        return ([ln[2:] for ln in lines if ln.startswith("v ")], [ln[2:] for ln in lines if ln.startswith("f ")]), None

    def ok(self, name: str, data: bytes):
        out, err = self.convert(name, data)
        self.assertIsNone(err)
        return out

    def bad(self, name: str, data: bytes, word: str):
        out, err = self.convert(name, data)
        self.assertIsNone(out)
        self.assertIn(word, err)

    QUAD = b"0 0 0\n1 0 0\n1 1 0\n0 1 0\n"

    def test_off_plain_and_order(self):
        v, f = self.ok("a.off", b"OFF\n4 2 0\n" + self.QUAD + b"3 0 1 2\n3 0 2 3\n")
        self.assertEqual(v, ["0 0 0", "1 0 0", "1 1 0", "0 1 0"])
        self.assertEqual(f, ["1 2 3", "1 3 4"])

    def test_off_comments_blank_lines_crlf_counts_on_header_line(self):
        data = (b"# leading comment\r\n\r\nOFF 4 1 4 # counts here\r\n\n0 0 0 # c\r\n1 0 0\r\n  \r\n"
                b"1 1 0\r\n0 1 0\r\n# before the faces\r\n4 0 1 2 3\r\n")
        v, f = self.ok("b.off", data)
        self.assertEqual(len(v), 4)
        self.assertEqual(f, ["1 2 3", "1 3 4"])  # the quad, fan-triangulated from its first corner

    def test_off_no_header_and_coordinates_as_written(self):
        v, f = self.ok("c.off", b"3 1\n1e-3 -2.50 +0\n1 0 0\n0 1 0\n3 2 1 0\n")
        self.assertEqual(v[0], "1e-3 -2.50 +0")
        self.assertEqual(f, ["3 2 1"])

    def test_off_variants_with_colours_and_normals(self):
        v, f = self.ok("d.off", b"COFF\n3 1 3\n0 0 0 255 0 0 255\n1 0 0 1 2 3 4\n0 1 0 1 1 1 1\n3 0 1 2 9 9 9\n")
        self.assertEqual((v, f), (["0 0 0", "1 0 0", "0 1 0"], ["1 2 3"]))
        v, f = self.ok("e.off", b"STNOFF\n3 1 0\n0 0 0 0 0 1 0.5 0.5\n1 0 0 0 0 1 0 0\n0 1 0 0 0 1 1 1\n3 0 1 2\n")
        self.assertEqual(f, ["1 2 3"])
        v, f = self.ok("f.off", b"OFF\n5 1 0\n0 0 0\n1 0 0\n2 1 0\n1 2 0\n0 1 0\n5 0 1 2 3 4\n")
        self.assertEqual(f, ["1 2 3", "1 3 4", "1 4 5"])

    def test_off_refused(self):
        self.bad("g.off", b"4OFF\n3 1 0\n", "not supported")
        self.bad("h.off", b"nOFF\n3\n3 1 0\n", "not supported")
        self.bad("i.off", b"OFF BINARY\n", "binary")
        self.bad("j.off", b"PLY\n3 1 0\n", "header")
        self.bad("k.off", b"OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "1 of 2 faces")
        self.bad("l.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1\n3 0 1 2\n", "line 5")
        self.bad("m.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "out of range")
        self.bad("n.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "at least 3")
        self.bad("o.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", "only 3 indices")
        self.bad("p.off", b"OFF\n3 1 0\n0 0 x\n1 0 0\n0 1 0\n3 0 1 2\n", "invalid number")
        self.bad("q.off", b"", "empty")

    PLY_HEAD = (b"ply\r\nformat %s 1.0\r\ncomment made by hand\r\nobj_info x\r\nelement vertex 4\r\n"
                b"property float x\r\nproperty float y\r\nproperty float z\r\nproperty uchar red\r\n"
                b"element material 0\r\nelement face 2\r\nproperty uchar flags\r\n"
                b"property list uchar int vertex_indices\r\nproperty list uchar float texcoord\r\nend_header\r\n")

    def test_ply_ascii(self):
        # two vertices on one line (the ASCII body is a token stream), a property-less element, extra lists
        body = b"0 0 0 1\n1 0 0 2\n1 1 0 3 0 1 0 4\n0 3 0 1 2 0\n0 4 0 1 2 3 2 0.5 0.5\n"
        v, f = self.ok("a.ply", self.PLY_HEAD % b"ascii" + body)
        self.assertEqual(v, ["0 0 0", "1 0 0", "1 1 0", "0 1 0"])
        self.assertEqual(f, ["1 2 3", "1 2 3", "1 3 4"])

    def test_ply_binary_both_orders_and_vertex_index_name(self):
        for fmt_, bo in ((b"binary_little_endian", "<"), (b"binary_big_endian", ">")):
            head = (self.PLY_HEAD % fmt_).replace(b"vertex_indices", b"vertex_index")
            # The first data byte is \n (a float whose first byte is 0x0a): data starts right after end_header.
            pts = [(struct.unpack(bo + "f", b"\x0a\x00\x00\x00")[0], 0.0, 0.0),
                   (1.0, 0.0, 0.0), (1.0, 1.0, 0.0), (0.0, 1.0, 0.1)]
            body = b"".join(struct.pack(bo + "fffB", *p, 7) for p in pts)
            body += struct.pack(bo + "BB3i", 0, 3, 0, 1, 2) + struct.pack(bo + "B", 0)
            body += struct.pack(bo + "BB4i", 0, 4, 0, 1, 2, 3) + struct.pack(bo + "B2f", 2, 0.5, 0.5)
            v, f = self.ok(f"b{bo == '>'}.ply", head + body)
            self.assertEqual(float(v[0].split()[0]), pts[0][0])
            self.assertEqual(v[3], "0.0 1.0 " + repr(float(struct.unpack("f", struct.pack("f", 0.1))[0])))
            self.assertEqual(f, ["1 2 3", "1 2 3", "1 3 4"])

    def test_ply_refused(self):
        self.bad("c.ply", b"plyx\n", "not a PLY")
        self.bad("d.ply", b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "end_header")
        self.bad("e.ply", self.PLY_HEAD % b"ascii" + b"0 0 0 1\n", "file ends early")
        self.bad("f.ply", (self.PLY_HEAD % b"ascii").replace(b"comment", b"bogus"), "keyword")
        head = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n" \
               b"element face 1\nproperty list uchar int vertex_indices\nend_header\n"
        self.bad("g.ply", head + b"0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n", "out of range")
        self.bad("h.ply", head + b"0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "at least 3")
        self.bad("i.ply", head.replace(b"1.0", b"2.0"), "version")

    def test_obj_and_gltf(self):
        src = self.tmp / "m.OBJ"
        src.write_text("v 0 0 0\n")
        self.assertEqual(common.obj_for_evaluator(src, self.tmp / "x.obj"), (src, None))
        path, err = common.obj_for_evaluator(self.tmp / "m.glb", self.tmp / "y.obj")
        self.assertIsNone(path)
        self.assertIn("no converter", err)


class Helpers(unittest.TestCase):
    def test_child_env(self):
        saved = os.environ.get("MAKEFLAGS")
        os.environ["MAKEFLAGS"] = "-s -- MESH=x"
        try:
            env = common.child_env(FOO="1")
        finally:
            if saved is None:
                del os.environ["MAKEFLAGS"]
            else:
                os.environ["MAKEFLAGS"] = saved
        self.assertNotIn("MAKEFLAGS", env)
        self.assertEqual(env["FOO"], "1")
        self.assertEqual(common.prebuilt_make_args(None), [])
        self.assertEqual(common.prebuilt_make_args("/b"), ["-o", "build", "BIN=/b"])

    def test_fmt_cell_median(self):
        self.assertEqual(common.fmt(None), "–")
        self.assertEqual(common.fmt(True), "yes")
        self.assertEqual(common.fmt(3), "3")
        self.assertEqual(common.fmt(0.123456), "0.1235")
        self.assertEqual(common.fmt(float("nan"), nonfinite="NaN"), "NaN")
        self.assertEqual(common.fmt(float("inf")), "inf")
        self.assertEqual(common.fmt(1.5e-4, sci_outside=(1e-3, 1e5)), "1.5e-04")
        self.assertEqual(common.fmt(0.0, sci_outside=(1e-3, 1e5)), "0")
        self.assertEqual(common.fmt(123456.0, sci_outside=(1e-3, 1e5)), "1.2e+05")
        self.assertEqual(common.cell("a|b\nc"), "a\\|b c")
        self.assertEqual(common.cell("abcdef", 4), "abc…")
        self.assertEqual(common.cell(None), "")
        self.assertEqual(common.median([None, 3, 1, 2]), 2)
        self.assertIsNone(common.median([None]))

    def test_wait_or_kill(self):
        p = common.start([sys.executable, "-c", "import time; time.sleep(30)"])
        self.assertTrue(common.wait_or_kill(p, 0.2))
        self.assertIsNotNone(p.returncode)
        p = common.start([sys.executable, "-c", "pass"])
        self.assertFalse(common.wait_or_kill(p, 30))
        self.assertEqual(p.returncode, 0)

    def test_index_and_git(self):
        d = Path(tempfile.mkdtemp(prefix="incflat-tools-test-"))
        try:
            (d / "index.json").write_text('{"meshes": [{"name": "a", "folder": "small"}, {"name": "igea_268k", '
                                          '"folder": "large"}, {"name": "b", "folder": "dirty"}]}')
            idx = common.load_index(d)
            self.assertEqual(list(idx), ["a", "igea_268k", "b"])
            self.assertEqual(common.clean_meshes(idx), ["a"])
            self.assertEqual(common.clean_meshes(idx, with_big=True), ["a", "igea_268k"])
        finally:
            shutil.rmtree(d, ignore_errors=True)
        g = common.git_state()
        self.assertEqual(set(g), {"head", "modified_files", "dirty", "git"})


if __name__ == "__main__":
    unittest.main()
