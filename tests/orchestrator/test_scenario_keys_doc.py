"""docs/scenario_keys.md carries the schema's key table as generated (issue 20: the key table
is generated from the schema, a test keeps them equal), and renamed keys still work."""
import re
from pathlib import Path

from orchestrator.scenario.file import load
from orchestrator.scenario.schema import RENAMED, key_table, schema

DOC = Path(__file__).resolve().parents[2] / "docs" / "scenario_keys.md"


def test_the_documented_key_table_is_the_schemas():
    text = DOC.read_text(encoding="utf-8")
    found = re.search(r"<!-- keys: generated -->\n(.*?)<!-- /keys -->", text, re.S)
    assert found, "the generated table's markers are missing"
    assert found.group(1) == key_table(), \
        "docs/scenario_keys.md is out of date: python -m orchestrator.scenario.schema"
    assert all(f"| `{key}` |" in found.group(1) for key in schema()), "every key has a row"


def test_an_old_key_runs_under_its_new_name_with_a_notice(tmp_path, capsys):
    """``[thermal] delta_T`` and ``--set heat.core_conductance`` are read as ``delta_T.value``
    and ``heat_balance.core_conductance``, each with one line naming the new key."""
    path = tmp_path / "old.toml"
    path.write_text('[scenario]\nkind = "equilibrium"\n[thermal]\ndelta_T = -5.0\n',
                    encoding="utf-8")
    scenario = load(path)
    assert scenario.values["delta_T.value"] == -5.0 and "thermal.delta_T" not in scenario.values
    assert scenario.physics().delta_T == -5.0
    err = capsys.readouterr().err
    assert "thermal.delta_T is now delta_T.value" in err, err
    assert set(RENAMED.values()) <= set(schema()), "every new name is a key"
    assert not set(RENAMED) & set(schema()), "no old name is still a key of its own"
