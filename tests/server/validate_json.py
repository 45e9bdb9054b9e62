#!/usr/bin/env python3
"""validate_json.py SCHEMA_DIR NAME FILE: validates FILE against proto/schemas/NAME.schema.json
(cross-file $refs resolved inside SCHEMA_DIR). Exit 0 valid, 1 invalid, 77 jsonschema missing."""
import json
import pathlib
import sys

try:
    import jsonschema
    from referencing import Registry, Resource
except ImportError:
    sys.exit(77)

schema_dir, name, path = pathlib.Path(sys.argv[1]), sys.argv[2], sys.argv[3]
resources = []
for f in schema_dir.glob("*.schema.json"):
    doc = json.loads(f.read_text())
    resources.append((doc["$id"], Resource.from_contents(doc)))
registry = Registry().with_resources(resources)
schema = json.loads((schema_dir / f"{name}.schema.json").read_text())
validator = jsonschema.Draft202012Validator(schema, registry=registry)
errors = sorted(validator.iter_errors(json.loads(pathlib.Path(path).read_text())), key=str)
for e in errors[:5]:
    print(f"{path}: {'/'.join(map(str, e.absolute_path))}: {e.message}", file=sys.stderr)
sys.exit(1 if errors else 0)
