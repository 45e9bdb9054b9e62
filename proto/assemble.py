#!/usr/bin/env python3
"""Builds proto/openapi.json from proto/openapi.src.json and the JSON Schemas in proto/schemas/.

The schemas are the source of truth (tests validate responses against them); they are copied
into components.schemas (Options, Job, Stats, Problem) with their file references rewritten.
  assemble.py          rewrite openapi.json
  assemble.py --check  exit 1 when openapi.json is out of date
"""
import json
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
NAMES = {"options": "Options", "job": "Job", "stats": "Stats", "problem": "Problem"}


def rewrite(node, self_name):
    if isinstance(node, dict):
        out = {}
        for key, value in node.items():
            if key in ("$schema", "$id"):
                continue
            if key == "$ref" and isinstance(value, str):
                if value == "#":
                    value = f"#/components/schemas/{self_name}"
                elif value.endswith(".schema.json"):
                    value = f"#/components/schemas/{NAMES[value.split('.')[0]]}"
            out[key] = rewrite(value, self_name)
        return out
    if isinstance(node, list):
        return [rewrite(v, self_name) for v in node]
    return node


def build():
    doc = json.loads((HERE / "openapi.src.json").read_text())
    for stem, name in NAMES.items():
        schema = json.loads((HERE / "schemas" / f"{stem}.schema.json").read_text())
        doc["components"]["schemas"][name] = rewrite(schema, name)
    return json.dumps(doc, indent=2) + "\n"


def main():
    text = build()
    target = HERE / "openapi.json"
    if "--check" in sys.argv:
        if not target.exists() or target.read_text() != text:
            print("proto/openapi.json is out of date: run proto/assemble.py", file=sys.stderr)
            return 1
        return 0
    target.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
