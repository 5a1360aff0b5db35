#!/usr/bin/python3
"""Tests of scripts/outline-quality on two small synthetic features files
whose answers are known, and of its errors.

    test_outline_quality.py SOURCE_DIR

Reference: a silhouette, a crease and a curvature line along x (0 to 10) at
y = 0, 5 and 10, every 0.1 (the curvature line every 1, its last six points
hidden). Run: part of the silhouette (x 0 to 6, 0.02 off, sampled every 1,
so that only the distance to its segments finds the reference points between
its points), a stray silhouette, the crease as a two-point line, the
curvature line, a curvature line over the reference's crease (another kind:
it must not match), a crease ending on the silhouette (a T-junction: not a
loose end) and a hidden circle whose last point meets its first (not loose
unless --steps reaches around it). With --eps 0.05 every number is exact.
"""

import json
import math
import pathlib
import subprocess
import sys
import tempfile
import unittest

SOURCE = pathlib.Path(sys.argv.pop(1) if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parents[2])
TOOL = SOURCE / "scripts" / "outline-quality"


def line(kind, points, visible=None, closed=False, stage="traced"):
    return {"kind": kind, "stage": stage, "closed": closed, "points": [list(p) for p in points],
            "visible": visible if visible is not None else [True] * len(points)}


def along_x(y, x0, x1, count, z=0.0):
    return [(x0 + (x1 - x0) * i / (count - 1), y, z) for i in range(count)]


def document(lines):
    for i, l in enumerate(lines):
        l["id"] = i
    return {"format": "smarticles-features/1", "model": "synthetic", "camera": {}, "lines": lines,
            "strokes": [], "stats": {"field_evals": 1}}


REFERENCE = document([
    line("silhouette", along_x(20, 0, 10, 11), stage="rough"),  # rough lines are not measured
    line("silhouette", [(i / 10, 0, 0) for i in range(101)]),
    line("crease", [(i / 10, 5, 0) for i in range(101)]),
    line("curvature", along_x(10, 0, 10, 11), visible=[True] * 5 + [False] * 6),
])

CIRCLE = [(20 + math.cos(2 * math.pi * i / 40), 20 + math.sin(2 * math.pi * i / 40), 0) for i in range(41)]
RUN = document([
    line("silhouette", along_x(0.02, 0, 6, 7)),
    line("silhouette", along_x(3, 8, 9, 3), visible=[True, True, False]),
    line("crease", along_x(5, 0, 10, 2)),
    line("curvature", along_x(10, 0, 10, 11)),
    line("curvature", along_x(5, 0, 10, 3)),
    line("crease", [(3, 2, 0), (3, 1.02, 0), (3, 0.04, 0)]),
    line("silhouette", CIRCLE, visible=[False] * 41),
])


class OutlineQuality(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.dir = pathlib.Path(cls.tmp.name)
        cls.run_file = cls.dir / "run.json"
        cls.ref_file = cls.dir / "reference.json"
        cls.run_file.write_text(json.dumps(RUN))
        cls.ref_file.write_text(json.dumps(REFERENCE))

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def tool(self, *args):
        return subprocess.run([sys.executable, str(TOOL), *map(str, args)], capture_output=True, text=True)

    def measured(self, *extra):
        r = self.tool(self.run_file, self.ref_file, "--json", *extra)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(r.stderr, "")
        return json.loads(r.stdout)

    def test_coverage_and_precision_per_kind(self):
        q = self.measured("--eps", "0.05")
        self.assertEqual(q["eps"], 0.05)
        k = q["kinds"]
        # Silhouette: 61 of the reference's 101 points (x 0 to 6) lie on the
        # run's segments; 7 of the run's 9 visible points lie on the reference.
        self.assertEqual((k["silhouette"]["reference_points"], k["silhouette"]["run_points"]), (101, 9))
        self.assertAlmostEqual(k["silhouette"]["coverage"], 61 / 101, places=12)
        self.assertAlmostEqual(k["silhouette"]["precision"], 7 / 9, places=12)
        # Crease: the two-point line covers all 101; the T-junction's 3 points are off it.
        self.assertEqual((k["crease"]["reference_points"], k["crease"]["run_points"]), (101, 5))
        self.assertAlmostEqual(k["crease"]["coverage"], 1.0, places=12)
        self.assertAlmostEqual(k["crease"]["precision"], 2 / 5, places=12)
        # Curvature: only the 5 visible reference points count, all covered;
        # of the run's 14, the 5 over the visible reference part match, and
        # the 3 over the reference's crease do not (another kind).
        self.assertEqual((k["curvature"]["reference_points"], k["curvature"]["run_points"]), (5, 14))
        self.assertAlmostEqual(k["curvature"]["coverage"], 1.0, places=12)
        self.assertAlmostEqual(k["curvature"]["precision"], 5 / 14, places=12)
        o = q["outline"]  # silhouettes and creases
        self.assertEqual((o["reference_points"], o["run_points"]), (202, 14))
        self.assertAlmostEqual(o["coverage"], (61 + 101) / 202, places=12)
        self.assertAlmostEqual(o["precision"], (7 + 2) / 14, places=12)
        o = q["overall"]
        self.assertEqual((o["reference_points"], o["run_points"]), (207, 28))
        self.assertAlmostEqual(o["coverage"], (61 + 101 + 5) / 207, places=12)
        self.assertAlmostEqual(o["precision"], (7 + 2 + 5) / 28, places=12)

    def test_loose_ends_and_points_per_line(self):
        q = self.measured("--eps", "0.05")
        run, ref = q["run"], q["reference"]
        # Loose: both ends of the partial silhouette, of the stray one and of
        # the curvature line along y = 10, and the T-junction's free end; not
        # the crease and curvature lines that end on each other, the
        # T-junction's end on the silhouette, or the circle's ends.
        self.assertEqual(run["loose_ends"], 7)
        self.assertAlmostEqual(run["loose_ends_per_line"], 1.0, places=12)
        self.assertEqual(run["loose_ends_visible"], 6)  # the stray silhouette's last point is hidden
        self.assertEqual(run["points_per_line"],
                         {"lines": 7, "min": 2, "median": 3, "mean": 10.0, "max": 41, "shorter_than_3": 1})
        self.assertEqual(ref["loose_ends"], 6)
        self.assertAlmostEqual(ref["loose_ends_per_line"], 2.0, places=12)
        self.assertEqual(ref["loose_ends_visible"], 5)
        self.assertEqual(ref["points_per_line"]["lines"], 3)  # the rough line is not counted
        # The outline alone: the two-point crease no longer ends on the
        # curvature line along y = 5 (another kind), the curvature lines'
        # ends are not counted.
        self.assertEqual((run["outline_lines"], run["outline_loose_ends"], run["outline_loose_ends_visible"]), (5, 7, 6))
        self.assertAlmostEqual(run["outline_loose_ends_per_line"], 7 / 5, places=12)
        self.assertEqual((ref["outline_lines"], ref["outline_loose_ends"], ref["outline_loose_ends_visible"]), (2, 4, 4))

    def test_own_line_ends_count_beyond_steps(self):
        # With --steps 40 the circle's end no longer sees its own far end.
        q = self.measured("--eps", "0.05", "--steps", "40")
        self.assertEqual(q["run"]["loose_ends"], 9)
        self.assertEqual(q["run"]["loose_ends_visible"], 6)

    def test_points_just_inside_and_outside_eps(self):
        # 200 reference points 0.95 ε from a run segment and 100 at 1.05 ε,
        # in every direction round it: exactly the first 200 are covered,
        # whichever cells of the grid they fall in.
        import random
        rng = random.Random(5)
        eps = 0.05
        pts = []
        for i in range(300):
            x = rng.uniform(-0.5, 1.5)
            r = (0.95 if i < 200 else 1.05) * eps
            if 0 <= x <= 1:
                a = rng.uniform(0, 2 * math.pi)
                pts.append((x, r * math.cos(a), r * math.sin(a)))
            else:  # beyond an end: on the sphere round it
                end = 0.0 if x < 0 else 1.0
                u = [rng.gauss(0, 1) for _ in range(3)]
                n = math.sqrt(sum(c * c for c in u))
                d = [c / n for c in u]
                d[0] = abs(d[0]) * (-1 if end == 0 else 1)
                pts.append((end + r * d[0], r * d[1], r * d[2]))
        ref = self.dir / "sphere_ref.json"
        run = self.dir / "sphere_run.json"
        ref.write_text(json.dumps(document([line("silhouette", pts)])))
        run.write_text(json.dumps(document([line("silhouette", [(0, 0, 0), (1, 0, 0)])])))
        r = self.tool(run, ref, "--json", "--eps", eps)
        self.assertEqual(r.returncode, 0, r.stderr)
        q = json.loads(r.stdout)
        self.assertEqual(q["kinds"]["silhouette"]["reference_points"], 300)
        self.assertAlmostEqual(q["kinds"]["silhouette"]["coverage"], 200 / 300, places=12)

    def test_default_eps_is_half_a_percent_of_the_reference_diagonal(self):
        q = self.measured()
        self.assertAlmostEqual(q["eps"], 0.005 * math.sqrt(200), places=12)

    def test_text_report(self):
        r = self.tool(self.run_file, self.ref_file, "--eps", "0.05")
        self.assertEqual(r.returncode, 0, r.stderr)
        lines = r.stdout.splitlines()
        self.assertIn("eps: 0.05", lines)
        self.assertIn("silhouette         101          9    0.6040    0.7778", lines)
        self.assertIn("outline            202         14    0.8020    0.6429", lines)
        self.assertIn("overall            207         28    0.8068    0.5000", lines)
        self.assertTrue(any(l.startswith("run: 7 traced lines, loose ends 7 (1.0000 per line; 6 visible)")
                            for l in lines), r.stdout)

    def test_a_file_compared_with_itself(self):
        r = self.tool(self.ref_file, self.ref_file, "--json")
        q = json.loads(r.stdout)
        self.assertEqual(q["overall"]["coverage"], 1.0)
        self.assertEqual(q["overall"]["precision"], 1.0)

    def bad(self, doc_or_text, expected):
        path = self.dir / "bad.json"
        path.write_text(doc_or_text if isinstance(doc_or_text, str) else json.dumps(doc_or_text))
        r = self.tool(path, self.ref_file)
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertEqual(r.stdout, "")
        self.assertEqual(len(r.stderr.splitlines()), 1, r.stderr)
        self.assertEqual(r.stderr.strip(), f"outline-quality: {path}: {expected}")

    def test_bad_input_is_one_line_with_the_json_path(self):
        doc = json.loads(json.dumps(RUN))
        doc["lines"][1]["points"][2] = [0, 0]
        self.bad(doc, "lines[1].points[2]: expected an array of 3 numbers, got [0, 0]")
        doc = json.loads(json.dumps(RUN))
        doc["lines"][0]["visible"].pop()
        self.bad(doc, "lines[0].visible: expected an array of 7 booleans, one per point")
        doc = json.loads(json.dumps(RUN))
        doc["lines"][3]["stage"] = "final"
        self.bad(doc, 'lines[3].stage: expected "rough" or "traced", got "final"')
        doc = json.loads(json.dumps(RUN))
        doc["format"] = "other/2"
        self.bad(doc, 'format: expected "smarticles-features/1", got "other/2"')
        self.bad('{"format": ', "line 1 column 12: expected JSON: Expecting value")
        missing = self.dir / "missing.json"
        r = self.tool(missing, self.ref_file)
        self.assertEqual(r.returncode, 2)
        self.assertEqual(r.stderr.strip(), f"outline-quality: {missing}: cannot read: No such file or directory")

    def test_bad_options(self):
        r = self.tool(self.run_file, self.ref_file, "--eps", "-1")
        self.assertEqual((r.returncode, r.stderr.strip()),
                         (2, "outline-quality: --eps: expected a positive number, got -1.0"))


if __name__ == "__main__":
    unittest.main(verbosity=2)
