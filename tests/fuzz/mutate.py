"""Mutations of the shipped diagrams, creatures and experiments (issue 12 item 8), shared by
the Hypothesis test (tests/fuzz/test_fuzz.py) and the campaign (tests/fuzz/campaign.py).

:func:`workspace` copies the shipped files into a folder, so that a mutant written beside
its original resolves ``extends:``, ``creature:`` and ``base:`` as the original does;
:func:`mutant` writes one mutated file there and returns the command line that checks it.
Each mutation takes a ``random.Random``, so a campaign is reproducible from its seed.
"""
from __future__ import annotations

import re
import shutil
from pathlib import Path

from gaitflow.diagrams import shipped

LOCATED_ERROR = re.compile(r"^[^:]+(:\d+:\d+)?: error: ")
SPECIAL_NUMBERS = [".nan", ".inf", "-.inf", "1e400", "-1e400", "-1", "0", "-0.0", "1e300", "1e-30", "1e-300",
                   "9" * 5000, "0x" + "f" * 2000, "1e8", "-1e8", "2**64", "'${w}**9**9**9'", "'10**10**10'",
                   "'ones(2*10**8)'", "'" + "-" * 3000 + "1'", "'" + "+".join(["1"] * 2000) + "'"]
WRONG_SHAPES = ["[]", "{}", "[1, 2, 3]", "{a: 1}", "null", "~", "''", "x", "'\\0'", "[[[[1]]]]", "{1: 2}", "true",
                "[.nan, .inf]", "{kind: rough, resolution: .inf}", "{kind: uniform, mu: -1}", "/dev/zero",
                "/etc/passwd", "../../../../etc/passwd", "a" * 300 + ".yaml", "dog_walk"]
JUNK = ["\x00", "\x1b", "\uffff", "\ufeff", "\t", "\r", "{", "}", "[", "]", ":", ": ", "- ", "&a ", "*a", "*b",
        "<<: *a\n", "!!python/object/apply:os.system ['true'] ", "!custom ", "!!bool maybe", "!!float abc",
        "!!binary x", "!!set {a}", "%YAML 1.1\n", "---\n", "...\n", "? ", "|\n", ">\n", "#", "'", '"', "${",
        "${w}", "}}", "\u202e", "\U0001F600"]
TAGGED = ["!!python/name:os.system", "!!map", "!!seq", "!!str", "!!int", "!!float", "!!omap", "!foo"]


def workspace(root: Path) -> Path:
    """A copy of the shipped files under ``root`` (the diagrams' own layout)."""
    dest = root / "diagrams"
    if not dest.exists():
        shutil.copytree(shipped.ROOT, dest, ignore=shutil.ignore_patterns("*.py", "__pycache__", "model"))
    return dest


def originals(ws: Path) -> list[tuple[str, Path]]:
    """(kind, path) of every shipped file in the workspace."""
    out = [("diagram", p) for p in sorted(ws.glob("*.yaml")) + sorted((ws / "teaching").glob("*.yaml"))]
    out += [("creature", p) for p in sorted((ws / "creatures").glob("*.yaml"))]
    out += [("experiment", p) for p in sorted((ws / "experiments").glob("*.yaml"))]
    return [(k, p) for k, p in out if not p.name.startswith("_fuzz")]


# ---- the mutations ------------------------------------------------------------------------------
def _byte_flip(rng, data: bytes) -> bytes:
    i = rng.randrange(len(data))
    return data[:i] + bytes([rng.randrange(256)]) + data[i + 1:]


def _insert_junk(rng, data: bytes) -> bytes:
    i = rng.randrange(len(data) + 1)
    return data[:i] + rng.choice(JUNK).encode("utf-8", "surrogatepass") + data[i:]


_NUMBER = re.compile(rb"(?<![\w.])-?\d+(\.\d*)?([eE][-+]?\d+)?(?![\w.])")
_VALUE = re.compile(rb"(?<=: )[^\n,{}\[\]#]+")


def _special_number(rng, data: bytes) -> bytes:
    hits = list(_NUMBER.finditer(data))
    if not hits:
        return _insert_junk(rng, data)
    m = rng.choice(hits)
    return data[:m.start()] + rng.choice(SPECIAL_NUMBERS).encode() + data[m.end():]


def _wrong_shape(rng, data: bytes) -> bytes:
    hits = list(_VALUE.finditer(data))
    if not hits:
        return _insert_junk(rng, data)
    m = rng.choice(hits)
    new = rng.choice(WRONG_SHAPES + SPECIAL_NUMBERS)
    return data[:m.start()] + new.encode() + data[m.end():]


def _lines(rng, data: bytes) -> bytes:
    lines = data.split(b"\n")
    i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
    what = rng.randrange(4)
    if what == 0:
        del lines[i]
    elif what == 1:
        lines.insert(j, lines[i])
    elif what == 2:
        lines[i], lines[j] = lines[j], lines[i]
    else:   # indent or dedent a line
        lines[i] = lines[i][2:] if lines[i].startswith(b"  ") and rng.random() < 0.5 else b"  " + lines[i]
    return b"\n".join(lines)


def _anchors(rng, data: bytes) -> bytes:
    hits = list(_VALUE.finditer(data))
    if len(hits) < 2:
        return _insert_junk(rng, data)
    a, b = sorted(rng.sample(hits, 2), key=lambda m: m.start())
    kind = rng.randrange(4)
    if kind == 0:     # an anchor and a later alias
        new = b"*x" if rng.random() < 0.8 else b"*nope"
        return data[:a.start()] + b"&x " + data[a.start():b.start()] + new + data[b.end():]
    if kind == 1:     # a merge key
        return data[:a.start()] + b"&x " + data[a.start():] + b"\n<<: *x\n"
    if kind == 2:     # a recursive alias
        return data[:a.start()] + b"&x [*x]" + data[a.end():]
    n = rng.randrange(2, 9)   # an alias bomb
    bomb = b"&b0 [" + b", ".join([b"lol"] * n) + b"]"
    extra = b"".join(b"\nbomb%d: &b%d [" % (k, k) + b", ".join([b"*b%d" % (k - 1)] * n) + b"]" for k in range(1, 9))
    return data[:a.start()] + bomb + data[a.end():] + extra + b"\n"


def _tags(rng, data: bytes) -> bytes:
    hits = list(_VALUE.finditer(data))
    if not hits:
        return _insert_junk(rng, data)
    m = rng.choice(hits)
    return data[:m.start()] + rng.choice(TAGGED).encode() + b" " + data[m.start():]


def _nesting(rng, data: bytes) -> bytes:
    n = rng.choice([50, 99, 101, 1000, 5000])
    deep = (b"[" * n + b"]" * n) if rng.random() < 0.5 else (b"{a: " * n + b"1" + b"}" * n)
    return data + b"\nmeta_deep: " + deep + b"\n"


MUTATIONS = [_byte_flip, _insert_junk, _special_number, _special_number, _wrong_shape, _wrong_shape, _lines,
             _anchors, _tags, _nesting]
WHOLE = [b"", b"# only a comment\n", b"\xff\xfe" + "name: x\n".encode("utf-16-le"), b"[]\n", b"x\n", b"- 1\n",
         b"\x00" * 64, b"---\n---\n", b"name: x\n---\nname: y\n"]


def mutate(rng, data: bytes) -> bytes:
    """One to four stacked mutations (or, now and then, a whole special file)."""
    if rng.random() < 0.03:
        return rng.choice(WHOLE)
    for _ in range(rng.choice([1, 1, 1, 2, 2, 3, 4])):
        data = rng.choice(MUTATIONS)(rng, data or b"\n")
    return data


def mutant(rng, ws: Path, index: int = 0) -> tuple[list[str], Path, bytes]:
    """Write one mutant of a shipped file into the workspace; return the command line that
    checks it, its path and its bytes."""
    kind, original = rng.choice(originals(ws))
    data = mutate(rng, original.read_bytes())
    if kind == "creature":
        path = original.parent / f"_fuzz{index}.yaml"
        path.write_bytes(data)
        diagram = ws / f"_fuzz{index}_c.yaml"
        diagram.write_text(f"extends: dog_walk.yaml\ncreature: creatures/{path.name}\n")
        return ["validate", str(diagram)], path, data
    path = original.parent / f"_fuzz{index}.yaml"
    path.write_bytes(data)
    if kind == "experiment":
        return ["sweep", str(path), "--dry-run", "--quiet", "--out", str(ws.parent / f"_sweep{index}")], path, data
    return ["validate", str(path)], path, data


def problems(code, stderr: str) -> list[str]:
    """What breaks the promise in one outcome: an exit other than 0 or 2, a traceback, an
    error line without a location."""
    out = []
    if code not in (0, 2):
        out.append(f"exit {code}")
    if "Traceback" in stderr:
        out.append("traceback")
    for line in stderr.splitlines():
        if "error:" in line and not line.startswith("  ") and not LOCATED_ERROR.match(line):
            out.append(f"error without a location: {line[:200]}")
    return out
