"""The config schema describes every key, and the shipped configs validate against it."""

import copy

import jsonschema
import pytest
import yaml

from tests.conftest import REPO

SCHEMA = yaml.safe_load((REPO / "workflow" / "schemas" / "config.schema.yaml").read_text())
CONFIG = yaml.safe_load((REPO / "config" / "config.yaml").read_text())


def _walk(node, path="config"):
    if not isinstance(node, dict):
        return
    for key, sub in node.get("properties", {}).items():
        yield f"{path}.{key}", sub
        yield from _walk(sub, f"{path}.{key}")


@pytest.mark.parametrize("path, node", list(_walk(SCHEMA)), ids=lambda v: v if isinstance(v, str) else "")
def test_every_key_is_described(path, node):
    assert "description" in node or "$ref" in node, f"{path} has no description"


def _merge(base, over):
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


@pytest.mark.parametrize("name", ["test.yaml", "real_belgian_block.yaml"])
def test_shipped_configs_validate(name):
    jsonschema.validate(CONFIG, SCHEMA)
    jsonschema.validate(_merge(CONFIG, yaml.safe_load((REPO / "config" / name).read_text())), SCHEMA)


def test_schema_rejects_bad_values():
    bad = copy.deepcopy(CONFIG)
    bad["road"]["resolutions_mm"] = [-5]
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, SCHEMA)
    bad = copy.deepcopy(CONFIG)
    bad["campaign"]["trailer_block"]["ramp_angle_deg"] = 12
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, SCHEMA)
