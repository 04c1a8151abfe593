"""JSON Schema validation of dogctl's outputs against schemas/*.json (Debian python3-jsonschema)."""

import json
import os

import jsonschema

SCHEMA_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "schemas")


def load_schema(name):
    with open(os.path.join(SCHEMA_DIR, name), encoding="utf-8") as f:
        schema = json.load(f)
    jsonschema.validators.validator_for(schema).check_schema(schema)
    return schema


def validate_file(path, schema_name):
    """Loads the JSON at `path`, validates it against schemas/`schema_name` (every error is
    reported with its JSON path) and returns the document."""
    with open(path, encoding="utf-8") as f:
        document = json.load(f)
    schema = load_schema(schema_name)
    validator = jsonschema.validators.validator_for(schema)(schema)
    errors = sorted(validator.iter_errors(document), key=lambda e: list(e.absolute_path))
    if errors:
        lines = [f"  {'/'.join(map(str, e.absolute_path)) or '<root>'}: {e.message}"
                 for e in errors[:20]]
        raise AssertionError(f"{path} does not match {schema_name}:\n" + "\n".join(lines))
    return document


def assert_rejected(document, schema_name, what):
    """The schema must reject `document` (keeps the schemas from accepting anything)."""
    schema = load_schema(schema_name)
    validator = jsonschema.validators.validator_for(schema)(schema)
    if validator.is_valid(document):
        raise AssertionError(f"{schema_name} accepted {what}")
