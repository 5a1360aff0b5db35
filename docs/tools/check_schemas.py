#!/usr/bin/python3
"""Validates models and features documents against smarticles' JSON Schemas.

    check_schemas.py --models DIR [--features FILE ...] [--loader CMD ...]

Every *.json in DIR must be valid under docs/schema/model.schema.json and
every --features file under docs/schema/features.schema.json (with as many
visibility flags as points on each line). Then a set of bad models, each
breaking one rule of the model format, must all be rejected by the schema
and, with --loader (a command that loads a model file given as its last
argument, e.g. `smarticles info`), by the loader too, with exit status 2 and
the JSON path of the bad value on stderr; the good models must load.

Needs python3-jsonschema (Debian's package); exits 1 on any failure.
"""

import argparse
import copy
import json
import pathlib
import subprocess
import sys
import tempfile

try:
    import jsonschema
except ImportError:
    sys.exit("check_schemas: python3-jsonschema is missing (Debian: apt-get install python3-jsonschema)")

SCHEMA_DIR = pathlib.Path(__file__).resolve().parent.parent / "schema"

# A good model to break: each case changes one value and names the JSON path
# the loader must report (or, where the document has no place for the value,
# the words of its message).
BASE = {
    "name": "base",
    "root": {"op": "union", "children": [
        {"prim": "point", "center": [0, 0, 0], "radius": 2},
        {"op": "transform", "translate": [1, 0, 0], "child":
            {"prim": "circle", "center": [0, 0, 0], "normal": [0, 1, 0], "ring": 1, "radius": 0.5}},
    ]},
    "camera": {"eye": [0, 0, 8], "width": 400, "height": 300},
}


def case(path, value):
    """BASE with the value at a path of keys and indices replaced (None removes it)."""
    doc = copy.deepcopy(BASE)
    node = doc
    for k in path[:-1]:
        node = node[k]
    if value is None:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return doc


BAD = [
    ("negative radius", "root.children[0].radius", case(["root", "children", 0, "radius"], -1)),
    ("missing center", "root.children[0]", case(["root", "children", 0, "center"], None)),
    ("unknown primitive", "root.children[0].prim", case(["root", "children", 0, "prim"], "cube")),
    ("vector of two numbers", "root.children[0].center", case(["root", "children", 0, "center"], [0, 0])),
    ("coordinate beyond 1e6", "root.children[0].center[1]", case(["root", "children", 0, "center"], [0, 2e6, 0])),
    ("radius below 1e-6", "root.children[0].radius", case(["root", "children", 0, "radius"], 1e-7)),
    ("zero weight", "root.children[0].weight", case(["root", "children", 0, "weight"], 0)),
    ("zero normal", "root.children[1].child.normal", case(["root", "children", 1, "child", "normal"], [0, 0, 0])),
    ("empty children", "root.children", case(["root", "children"], [])),
    ("unknown operator", "root.op", case(["root", "op"], "xor")),
    ("warp with children", "root.children[1]",
     case(["root", "children", 1], {"op": "twist", "axis": "y", "rate": 1, "children": [BASE["root"]["children"][0]]})),
    ("bad axis", "root.children[1].axis",
     case(["root", "children", 1], {"op": "bend", "axis": "w", "rate": 0.1, "child": BASE["root"]["children"][0]})),
    ("ricci without n", "root", case(["root"], {"op": "ricci", "children": [BASE["root"]["children"][0]]})),
    ("negative scale", "root.children[1].scale", case(["root", "children", 1, "scale"], -2)),
    ("zero iso", "iso", case(["iso"], 0)),
    ("name not a string", "name", case(["name"], 7)),
    ("missing root", 'missing key "root"', case(["root"], None)),
    ("field of view of 180 degrees", "camera.fov_deg", case(["camera", "fov_deg"], 180)),
    ("width not an integer", "camera.width", case(["camera", "width"], 1.5)),
    ("height over 16384", "camera.height", case(["camera", "height"], 20000)),
    ("orthographic not a boolean", "camera.orthographic", case(["camera", "orthographic"], "yes")),
    ("light without position", "lights[0]", case(["lights"], [{}])),
    ("both prim and op", "root.children[0]", case(["root", "children", 0, "op"], "blend")),
]


def validator(name):
    schema = json.loads((SCHEMA_DIR / name).read_text())
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def errors(v, doc):
    return sorted(v.iter_errors(doc), key=lambda e: list(e.absolute_path))


def describe(e):
    where = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in e.absolute_path).lstrip(".")
    return f"{where or '(document)'}: {e.message[:200]}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--models", required=True, type=pathlib.Path)
    ap.add_argument("--features", nargs="*", default=[], type=pathlib.Path)
    ap.add_argument("--loader", nargs="+", help="command that loads the model file appended to it")
    a = ap.parse_args()

    model_v, features_v = validator("model.schema.json"), validator("features.schema.json")
    failures = 0

    def fail(msg):
        nonlocal failures
        failures += 1
        print(f"FAIL {msg}")

    models = sorted(a.models.glob("*.json"))
    if not models:
        fail(f"no models in {a.models}")
    for m in models:
        errs = errors(model_v, json.loads(m.read_text()))
        if errs:
            fail(f"{m}: " + "; ".join(describe(e) for e in errs[:3]))
        else:
            print(f"ok   {m}: valid model")
        if a.loader:
            r = subprocess.run(a.loader + [str(m)], capture_output=True, text=True)
            if r.returncode != 0:
                fail(f"{m}: the loader refused it (exit status {r.returncode}): {r.stderr.strip()}")

    for f in a.features:
        doc = json.loads(f.read_text())
        errs = errors(features_v, doc)
        for i, line in enumerate(doc.get("lines", [])):
            if len(line.get("points", [])) != len(line.get("visible", [])):
                errs.append(f"lines[{i}]: {len(line['points'])} points but {len(line['visible'])} visibility flags")
        if errs:
            fail(f"{f}: " + "; ".join(e if isinstance(e, str) else describe(e) for e in errs[:3]))
        else:
            print(f"ok   {f}: valid features document with {len(doc['lines'])} lines")

    if model_v.is_valid(BASE):
        print("ok   the base of the bad models is valid")
    else:
        fail("the base of the bad models is not valid: " + "; ".join(describe(e) for e in errors(model_v, BASE)))
    with tempfile.TemporaryDirectory() as tmp:
        if a.loader:
            base = pathlib.Path(tmp) / "base.json"
            base.write_text(json.dumps(BASE))
            r = subprocess.run(a.loader + [str(base)], capture_output=True, text=True)
            if r.returncode != 0:
                fail(f"the loader refused the base of the bad models: {r.stderr.strip()}")
        for what, path, doc in BAD:
            if model_v.is_valid(doc):
                fail(f"{what}: the schema accepted it")
                continue
            note = ""
            if a.loader:
                file = pathlib.Path(tmp) / "bad.json"
                file.write_text(json.dumps(doc))
                r = subprocess.run(a.loader + [str(file)], capture_output=True, text=True)
                marker = path if " " in path else f": {path}: "
                if r.returncode != 2 or marker not in r.stderr:
                    fail(f"{what}: the loader gave exit status {r.returncode} and {r.stderr.strip()!r}, "
                         f"expected 2 and the path {path}")
                    continue
                note = f", and by the loader: {r.stderr.strip().splitlines()[-1]}"
            print(f"ok   {what}: rejected by the schema{note}")

    print(f"check_schemas: {failures} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
