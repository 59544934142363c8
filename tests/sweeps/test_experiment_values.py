"""Seeds and plot files of an experiment are checked when it is loaded (issue 12, item 4):
``seeds: [-1, -2]`` used to pass the check and fail every run twice; a plot ``file:`` with an
unknown extension failed after every run had finished."""
from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from gaitflow.blocks.framework.errors import GaitflowError
from gaitflow.sweeps import load_experiment

SECOND_ORDER = Path(__file__).resolve().parents[2] / "diagrams" / "teaching" / "second_order.yaml"


def experiment(tmp_path: Path, extra: str, base: Path = SECOND_ORDER) -> Path:
    path = tmp_path / "exp.yaml"
    path.write_text(textwrap.dedent(f"""\
        name: e
        base: {base}
        duration: 0.5
        axes:
          u: [0.5, 0.7]
        metrics:
          - {{overshoot: step_response.overshoot_pct}}
    """) + textwrap.dedent(extra))
    return path


def error(path: Path) -> GaitflowError:
    with pytest.raises(GaitflowError) as info:
        load_experiment(path, check=False)
    return info.value


def line_col(path: Path, needle: str) -> str:
    text = path.read_text()
    i = text.index(needle)
    return f"{path}:{text.count(chr(10), 0, i) + 1}:{i - text.rfind(chr(10), 0, i)}"


@pytest.mark.parametrize("seeds, needle, message", [
    ("seeds: [-1, -2]\n", "-1", "seeds: a seed is between 0 and 2**63 - 1, got -1"),
    ("seeds: [0, 1e400]\n", "1e400", "seeds: expected a whole number, got inf"),
    ("seeds: [0, 9223372036854775808]\n", "9223372036854775808",
     "seeds: a seed is between 0 and 2**63 - 1, got 9223372036854775808"),
    ("seeds: {count: 3, start: -5}\n", "-5", "seeds: start: a seed is between 0 and 2**63 - 1, got -5"),
    ("seeds: {count: 2, start: 9223372036854775807}\n", "2,",
     "seeds: the last seed (start + count - 1): a seed is between 0 and 2**63 - 1, got 9223372036854775808"),
])
def test_seeds_out_of_range(tmp_path, seeds, needle, message):
    path = experiment(tmp_path, seeds)
    e = error(path)
    assert e.message == message
    assert str(e.loc) == line_col(path, needle)


def test_the_base_diagrams_seed_is_checked_too(tmp_path):
    base = tmp_path / "base.yaml"
    base.write_text(SECOND_ORDER.read_text().replace("seed: 0}", "seed: .inf}"))
    e = error(experiment(tmp_path, "", base))
    assert e.message == "the base diagram's seed: expected a whole number, got inf"
    assert str(e.loc) == line_col(base, ".inf")


def test_good_seeds(tmp_path):
    assert load_experiment(experiment(tmp_path, "seeds: {count: 3, start: 4}\n"), check=False).seeds == [4, 5, 6]
    assert load_experiment(experiment(tmp_path, ""), check=False).seeds == [0]


@pytest.mark.parametrize("file", ["plot.txt", "plot", "plot.png.exe", "[a]"])
def test_a_plot_file_of_an_unknown_kind_is_refused_before_the_sweep(tmp_path, file):
    path = experiment(tmp_path, f"plots:\n  - {{line: overshoot, x: u, file: {file}}}\n")
    e = error(path)
    assert e.message.startswith("plots: file: ") and e.message.endswith("is not a .png, .pdf, .svg file")
    assert str(e.loc) == line_col(path, file + "}")
    assert e.hint == "e.g. file: line_overshoot_u.png"


@pytest.mark.parametrize("file", ["plot.png", "plot.PDF", "sub/plot.svg"])
def test_plot_files_matplotlib_writes(tmp_path, file):
    exp = load_experiment(experiment(tmp_path, f"plots:\n  - {{line: overshoot, x: u, file: {file}}}\n"), check=False)
    assert exp.plots[0]["file"] == file
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    assert Path(file).suffix.lower().lstrip(".") in plt.figure().canvas.get_supported_filetypes()


@pytest.mark.parametrize("plot, needle", [("{heatmap: {a: 1}, x: u, y: u}", "{a: 1}"),
                                          ("{line: [overshoot, [1]], x: u}", "[overshoot")])
def test_a_plotted_metric_that_is_not_a_name_is_a_located_error(tmp_path, plot, needle):
    """Found by the fuzz campaign: a mapping as the plotted metric was a TypeError
    (unhashable) in the check."""
    path = experiment(tmp_path, f"plots:\n  - {plot}\n")
    e = error(path)
    assert e.message.startswith("plots: ") and e.message.endswith("is not a metric of this experiment")
    assert str(e.loc) == line_col(path, needle)
