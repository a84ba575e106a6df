import pytest

from drivers.yamlsource import ConfigError, load, loads


def test_locations_of_keys_and_items():
    data, where = loads("a: 1\nb:\n  c: [1, 2]\n  d:\n    - x\n    - y\n", "f.yaml")
    assert data == {"a": 1, "b": {"c": [1, 2], "d": ["x", "y"]}}
    assert where.where(("b", "c")) == (3, 3)
    assert where.where(("b", "d", 1)) == (6, 7)
    # an unknown path falls back to its nearest known ancestor
    assert where.where(("b", "d", 7, "z")) == (4, 3)
    assert str(where.problem(("b", "d"), "bad")) == "f.yaml:4:3: b.d: bad"
    assert str(where.problem(("b", "c", 0), "bad")) == "f.yaml:3:7: b.c[0]: bad"


def test_duplicate_keys_are_reported_each():
    with pytest.raises(ConfigError) as e:
        loads("a: 1\nb: 2\na: 3\nb: 4\n", "g.yaml")
    assert str(e.value).splitlines() == ["g.yaml:3:1: a: duplicate key", "g.yaml:4:1: b: duplicate key"]


def test_malformed_yaml_reports_parser_line():
    with pytest.raises(ConfigError, match=r"^h.yaml:3:\d+: malformed YAML"):
        loads("a: 1\nb: [1,\nc: }\n", "h.yaml")


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="nope.yaml: no such file"):
        load(tmp_path / "nope.yaml")


def test_empty_document():
    assert loads("", "e.yaml")[0] is None
