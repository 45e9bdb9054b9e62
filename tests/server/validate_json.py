#!/usr/bin/env python3
"""validate_json.py SCHEMA_DIR NAME FILE: validates FILE against proto/schemas/NAME.schema.json
(cross-file $refs resolved inside SCHEMA_DIR). Exit 0 valid, 1 invalid, 77 jsonschema missing.

Works with jsonschema >= 4.18 (refs through the `referencing` package) and with Debian 12's
python3-jsonschema 4.10 (scripts/install-deps.sh), which predates `referencing` and resolves
refs through RefResolver with a store of the schemas by $id."""
import json
import pathlib
import sys

try:
    import jsonschema
except ImportError:
    sys.exit(77)

schema_dir, name, path = pathlib.Path(sys.argv[1]), sys.argv[2], sys.argv[3]
docs = [json.loads(f.read_text()) for f in sorted(schema_dir.glob("*.schema.json"))]
schema = json.loads((schema_dir / f"{name}.schema.json").read_text())
try:
    from referencing import Registry, Resource
except ImportError:  # jsonschema < 4.18
    resolver = jsonschema.RefResolver.from_schema(schema, store={d["$id"]: d for d in docs})
    validator = jsonschema.Draft202012Validator(schema, resolver=resolver)
else:
    registry = Registry().with_resources((d["$id"], Resource.from_contents(d)) for d in docs)
    validator = jsonschema.Draft202012Validator(schema, registry=registry)
errors = sorted(validator.iter_errors(json.loads(pathlib.Path(path).read_text())), key=str)
for e in errors[:5]:
    print(f"{path}: {'/'.join(map(str, e.absolute_path))}: {e.message}", file=sys.stderr)
sys.exit(1 if errors else 0)
