"""body.json follows its JSON Schema (o3dbody/io/body.schema.json) on the
output of every bundled body and the demo scan, written as `o3dbody run`
writes it; the schema rejects what the contract forbids."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import jsonschema
import pytest

from o3dbody import process, write_bundle
from o3dbody.io.schema import SCHEMA_FILE, load_schema, validate

from .conftest import body_paths

ROOT = Path(__file__).resolve().parent.parent
INPUTS = body_paths() + [ROOT / "data" / "demo" / "scan.ply"]


def test_schema_is_valid_draft_2020_12():
    jsonschema.Draft202012Validator.check_schema(load_schema())
    assert SCHEMA_FILE.is_file()


@pytest.fixture(scope="module")
def demo_doc(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    body = write_bundle(process(INPUTS[-1]), out, input_path=str(INPUTS[-1]))
    return json.loads(body.read_text())


@pytest.mark.parametrize("path", INPUTS, ids=lambda p: p.stem)
def test_every_bundled_output_is_valid(path, tmp_path):
    body = write_bundle(process(path), tmp_path, input_path=str(path))
    doc = json.loads(body.read_text())
    jsonschema.Draft202012Validator(load_schema()).validate(doc)
    validate(doc)
    for role, name in doc["files"].items():
        assert (tmp_path / name).is_file(), role


@pytest.mark.parametrize("change, where", [
    (lambda d: d.update(units="inch"), "units"),
    (lambda d: d["landmarks"]["neck"].update({"class": "IV"}), "landmarks/neck/class"),
    (lambda d: d["landmarks"]["crotch"].update(confidence=1.5), "landmarks/crotch/confidence"),
    (lambda d: d["joints"].update(knee_left=[1.0, 2.0]), "joints/knee_left"),
    (lambda d: d["bones"].append(["pelvis"]), "bones/"),
    (lambda d: d["measurements"].pop("stature"), "measurements"),
    (lambda d: d["frame"].pop("left"), "frame"),
    (lambda d: d.update(schema="o3dbody.body/2"), "schema"),
    (lambda d: d["sweep"].update(resolution=30), "sweep/resolution"),
])
def test_schema_rejects_what_the_contract_forbids(demo_doc, change, where):
    d = copy.deepcopy(demo_doc)
    change(d)
    with pytest.raises(ValueError, match=f"at {where}"):
        validate(d)


def test_extra_keys_are_allowed(demo_doc):
    d = copy.deepcopy(demo_doc)
    d["landmarks"]["nose_tip"] = {"position": [0.0, 0.0, 0.0], "class": "III", "confidence": 0.5}
    d["new_section"] = {"anything": 1}
    validate(d)
