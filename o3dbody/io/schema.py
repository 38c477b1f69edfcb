"""The body.json schema (``o3dbody.body/1``) as a JSON Schema file shipped
with the package, and a validator (needs the ``jsonschema`` package, which
the library does not require)."""

from __future__ import annotations

import json
from pathlib import Path

__all__ = ["SCHEMA_FILE", "load_schema", "validate"]

#: The JSON Schema (draft 2020-12) of body.json.
SCHEMA_FILE = Path(__file__).with_name("body.schema.json")


def load_schema() -> dict:
    """The schema as a dict."""
    return json.loads(SCHEMA_FILE.read_text())


def validate(doc: dict) -> None:
    """Check a body.json document against the schema.

    Raises
    ------
    ValueError
        The first violation, with its path in the document.
    ImportError
        ``jsonschema`` is not installed (``pip install jsonschema``).
    """
    import jsonschema

    validator = jsonschema.Draft202012Validator(load_schema())
    errors = sorted(validator.iter_errors(doc), key=lambda e: list(e.absolute_path))
    if errors:
        e = errors[0]
        where = "/".join(str(p) for p in e.absolute_path) or "(top)"
        raise ValueError(f"body.json does not follow schema o3dbody.body/1 at {where}: "
                         f"{e.message}")
