"""Untrusted diagram files (issue 12): every bad input is a located error, never a
traceback; the reader's work is bounded; a file reference names a regular .yaml file."""
from __future__ import annotations

import os
import re
import time

import pytest

from gaitflow.blocks.framework.errors import GaitflowError
from gaitflow.cli.main import main
from gaitflow.diagrams.model import yamlio
from gaitflow.diagrams.model.loader import find_diagram, load_diagram
from gaitflow.diagrams.model.yamlio import load_text

LOCATED = re.compile(r"^[^:]+:\d+:\d+: error: ")
BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{n}: &{n} [{', '.join(['*' + p] * 9)}]\n" for p, n in zip("abcdefgh", "bcdefghi"))


def located(text: str, **kw) -> GaitflowError:
    with pytest.raises(GaitflowError) as info:
        load_text(text, "f.yaml", **kw)
    assert LOCATED.match(info.value.format()), info.value.format()
    return info.value


@pytest.mark.parametrize("text, line, col, words", [
    ("a: 1\nb: \x00\n", 2, 4, "U+0000"),
    ("a: \x1b\n", 1, 4, "U+001B"),
    ("a: 1\n# \uffff\n", 2, 3, "U+FFFF"),
    ("base: &b {x: 1}\n<<: *b\n", 2, 1, "merge keys"),
    ("a: !!python/object/apply:os.system [echo]\n", 1, 4, "not allowed"),
    ("a: !!python/name:os.system ''\n", 1, 4, "not allowed"),
    ("a: !custom 1\n", 1, 4, "not allowed"),
    ("a: !custom {x: 1}\n", 1, 4, "not allowed on a mapping"),
    ("a: !custom [1]\n", 1, 4, "not allowed on a list"),
    ("a: !!seq {x: 1}\n", 1, 4, "not allowed on a mapping"),
    ("a: !!bool maybe\n", 1, 4, "not a valid bool"),
    ("a: !!float abc\n", 1, 4, "not a valid float"),
    ("a: !!int 1.5\n", 1, 4, "not a valid int"),
    ("a: !!int\nb: 1\n", 1, 4, "not a valid int"),          # found by the campaign: an empty !!int
    ("a: " + "9" * 5000 + "\n", 1, 4, "too long"),
    ("a: 0x" + "f" * 2000 + "\n", 1, 4, "too large"),
    ("a: &a [*a]\n", 1, 8, "contains it"),
    ("a: &a {b: *a}\n", 1, 11, "contains it"),
    ("a: *nope\n", 1, 4, "unknown alias"),
    ("a: " + "[" * 1000 + "]" * 1000 + "\n", 1, 103, "nested too deeply"),
    ("a: " + "{b: " * 1000 + "1" + "}" * 1000 + "\n", 1, 400, "nested too deeply"),
    ("a: 1\n---\nb: 2\n", 3, 1, "second YAML document"),
    ("a: [1, 2\n", 2, 1, "YAML syntax"),
    ("{[1]: 2}\n", 1, 2, "plain scalars"),
])
def test_bad_yaml_is_a_located_error(text, line, col, words):
    e = located(text)
    assert (e.loc.line, e.loc.col) == (line, col)
    assert words in e.message


def test_an_alias_bomb_stops_at_the_node_limit_quickly():
    t0 = time.process_time()
    e = located(BOMB)
    assert "aliases" in e.message and "GAITFLOW_MAX_YAML_NODES" in e.hint
    assert time.process_time() - t0 < 5.0


def test_aliases_still_work_and_each_use_is_its_own_copy():
    data = load_text("a: &a {x: [1, 2]}\nb: *a\n")
    assert data["a"] == data["b"] == {"x": [1, 2]}
    data["b"]["x"].append(3)
    assert data["a"]["x"] == [1, 2]
    assert data["b"].loc("x").line == 1


def test_the_limits_are_settings(monkeypatch):
    monkeypatch.setitem(yamlio.LIMITS, "depth", 3)
    assert load_text("a: [[1]]\n") == {"a": [[1]]}
    e = located("a: [[[1]]]\n")
    assert "GAITFLOW_MAX_YAML_DEPTH" in e.hint


def test_plain_values_resolve_as_before():
    data = load_text("a: 1e-6\nb: 0x1f\nc: yes\nd: ~\ne: .inf\nf: !!str 12\ng: 2020-01-01\nh: '1e3'\n")
    assert data == {"a": 1e-6, "b": 31, "c": True, "d": None, "e": float("inf"), "f": "12",
                    "g": "2020-01-01", "h": "1e3"}


@pytest.mark.parametrize("data, line, col, words", [
    (b"name: x\nbl\xfeocks: {}\n", 2, 3, "invalid UTF-8"),
    ("name: x\n".encode("utf-16"), 1, 1, "UTF-16"),
])
def test_bad_encodings_are_located(tmp_path, capsys, data, line, col, words):
    path = tmp_path / "d.yaml"
    path.write_bytes(data)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{path}:{line}:{col}: error: ") and words in err


def write(tmp_path, text, name="d.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("ref, words", [
    ("/dev/zero", "not a .yaml file"),
    ("/dev/stdin", "not a .yaml file"),
    ("/etc/shadow", "not a .yaml file"),
    ("/etc", "not a .yaml file"),
    ("sub.yaml", "a folder"),
    ("pipe.yaml", "not a regular file"),
    ("zero.yaml", "not a regular file"),
    ("a" * 300 + ".yaml", "too long"),
    ("nope.yaml", "no such file"),
])
@pytest.mark.parametrize("key", ["extends", "creature"])
def test_a_file_reference_is_a_regular_yaml_file(tmp_path, capsys, ref, words, key):
    (tmp_path / "sub.yaml").mkdir()
    os.mkfifo(tmp_path / "pipe.yaml")
    (tmp_path / "zero.yaml").symlink_to("/dev/zero")
    path = write(tmp_path, f"name: x\n{key}: {ref}\nblocks: {{}}\n")
    t0 = time.process_time()
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{path}:2:{len(key) + 3}: error: {key}: "), err
    assert words in err and "root:" not in err
    assert time.process_time() - t0 < 5.0


def test_a_file_over_the_size_limit_is_refused_before_it_is_read(tmp_path, monkeypatch):
    monkeypatch.setitem(yamlio.LIMITS, "file_bytes", 100)
    path = write(tmp_path, "name: x\n" + "# pad\n" * 50)
    with pytest.raises(GaitflowError) as info:
        yamlio.load_file(path)
    assert "too large" in info.value.message and "GAITFLOW_MAX_FILE_BYTES" in info.value.hint


def test_only_a_bare_name_means_a_shipped_diagram(tmp_path, capsys):
    assert find_diagram("dog_trot").name == "dog_trot.yaml"
    for wrong in ("/nonexistent/dir/dog_trot.yaml", str(tmp_path / "dog_trot.yaml"), "dog_trot.yaml"):
        assert main(["validate", wrong]) == 2
        assert "no such diagram file" in capsys.readouterr().err


@pytest.mark.parametrize("arg", ["a" * 300, "a" * 300 + ".yaml", "/dev/stdin", "/dev/zero", "/"])
def test_command_line_paths_are_clean_errors(capsys, arg):
    assert main(["validate", arg]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and re.match(r"^[^:]+(:\d+:\d+)?: error: ", err), err


def test_an_alias_bomb_in_a_diagram_is_a_located_error(tmp_path):
    path = write(tmp_path, "name: x\nblocks: {}\nmeta:\n" + "".join("  " + ln + "\n" for ln in BOMB.splitlines()))
    with pytest.raises(GaitflowError) as info:
        load_diagram(path)
    assert LOCATED.match(info.value.format())


# ---- experiments: a bounded number of runs, a base that is a file or a bare name ------------------
EXPERIMENT = "name: e\nbase: {base}\nmetrics: [fell]\n"


def experiment_error(tmp_path, text, base="second_order") -> GaitflowError:
    from gaitflow.sweeps.experiment import load_experiment
    path = write(tmp_path, EXPERIMENT.format(base=base) + text, "e.yaml")
    t0 = time.process_time()
    with pytest.raises(GaitflowError) as info:
        load_experiment(path, check=False)
    assert time.process_time() - t0 < 5.0
    assert LOCATED.match(info.value.format()), info.value.format()
    return info.value


@pytest.mark.parametrize("text, line, words", [
    ("axes:\n  w: {range: [1, 2], num: 1e8}\n", 5, "num: 100,000,000 is too many"),
    ("axes:\n  w: {range: [1, 2], step: 1e-300}\n", 5, "too many"),
    ("axes:\n  w: {uniform: [1, 2], samples: 1e8}\n", 5, "samples"),
    ("seeds: {count: 1e8}\n", 4, "seeds: count"),
    ("axes:\n" + "".join(f"  a{i}: {{range: [1, 2], num: 1000}}\n" for i in range(4)), 1, "runs"),
    ("axes:\n  w: [9, 2]\nset: {u: '${w}**9**9'}\n", 6, "too large"),
    ("axes:\n  w: [1, 2]\nset: {u: '${w} * sum(ones(2*10**8))'}\n", 6, "GAITFLOW_MAX_ARRAY_SIZE"),
])
def test_an_experiment_expands_to_a_bounded_number_of_runs(tmp_path, text, line, words):
    e = experiment_error(tmp_path, text)
    assert e.loc.line == line, e.format()
    assert words in e.format()


def test_the_run_limit_is_a_setting(tmp_path, monkeypatch):
    from gaitflow.sweeps.experiment import load_experiment
    monkeypatch.setenv("GAITFLOW_MAX_RUNS", "10")
    e = experiment_error(tmp_path, "seeds: {count: 11}\n")
    assert "GAITFLOW_MAX_RUNS" in e.hint
    path = write(tmp_path, EXPERIMENT.format(base="second_order") + "seeds: {count: 10}\n", "ok.yaml")
    assert len(load_experiment(path, check=False).runs()) == 10


@pytest.mark.parametrize("base, words", [
    ("/no/such/place/x/dog_walk.yaml", "no such file"),
    ("dog_walk_nope", "no shipped diagram"),
    ("/dev/zero", "not a .yaml file"),
    ("/etc/shadow", "not a .yaml file"),
])
def test_an_experiment_base_is_a_file_or_a_bare_name(tmp_path, base, words):
    e = experiment_error(tmp_path, "", base=base)
    assert e.loc.line == 2 and words in e.message


def test_a_size_parameter_is_bounded(tmp_path):
    """math.Mux n: 1e8 reached 5.3 GB before it was bounded."""
    from gaitflow.diagrams.model.loader import load_diagram_text
    t0 = time.process_time()
    with pytest.raises(GaitflowError) as info:
        load_diagram_text("blocks:\n  m: {type: math.Mux, params: {n: 1e8}}\n", "d.yaml")
    assert time.process_time() - t0 < 5.0
    assert info.value.loc.line == 2 and "1000" in info.value.format()


@pytest.mark.parametrize("assignment, words", [
    ("k=\x00", "control characters"),
    ("k=!custom 1", "'!custom' is not allowed"),
    ("w=!!python/name:os.system ''", "'!!python/name:os.system' is not allowed"),
])
def test_a_bad_set_value_is_a_command_line_error(capsys, assignment, words):
    assert main(["validate", "second_order", "--set", assignment]) == 2
    err = capsys.readouterr().err
    assert err.startswith("<command line>") and ": error: " in err and words in err, err
