"""Progress on stderr (a bar per stage, quiet off a terminal) and whole first help lines."""

import inspect

import pytest
from click.testing import CliRunner

from smcid import _clikit as cli
from smcid.cli import main


@pytest.fixture
def terminal(monkeypatch):
    """Make the CLI believe stderr is a terminal (CliRunner's is not)."""
    monkeypatch.setattr(cli, "_stderr_is_terminal", lambda: True)


def _stage_lines(stderr):
    """The stage labels a progress bar printed (off a real tty click prints each label once)."""
    return [
        line for line in stderr.splitlines() if line in ("simulations", "Monte Carlo", "figures")
    ]


def test_validate_shows_a_bar_per_stage_on_a_terminal(terminal, scara_files, tmp_path):
    args = ["validate", str(scara_files.gains), "--controllers", "pd,smc", "--payload", "8"]
    result = CliRunner().invoke(main, [*args, "--monte-carlo", "2", "-o", str(tmp_path / "v")])
    assert result.exit_code == 0, result.stderr
    assert _stage_lines(result.stderr) == ["simulations", "Monte Carlo", "figures"]


def test_validate_is_quiet_off_a_terminal(scara_files, tmp_path):
    args = ["validate", str(scara_files.gains), "--controllers", "pd", "--payload", "8"]
    result = CliRunner().invoke(main, [*args, "-o", str(tmp_path / "v")])
    assert result.exit_code == 0, result.stderr
    assert result.stderr == ""


def test_design_report_shows_simulation_and_figure_bars(terminal, scara_files, tmp_path):
    report = tmp_path / "report.html"
    args = ["design", str(scara_files.model), "-o", str(tmp_path / "g.json")]
    result = CliRunner().invoke(main, [*args, "--report", str(report)])
    assert result.exit_code == 0, result.stderr
    assert _stage_lines(result.stderr) == ["simulations", "figures"]
    assert result.stderr.splitlines()[-1] == f"Report: {report} and report.md"


def test_the_stage_progress_closes_one_bar_before_the_next(terminal, monkeypatch):
    calls = []

    class Bar:
        def __init__(self, label):
            self.label, self.pos = label, 0

        def __enter__(self):
            calls.append(("open", self.label))

        def __exit__(self, *exc):
            calls.append(("close", self.label))

        def update(self, n):
            self.pos += n
            calls.append(("at", self.label, self.pos))

    monkeypatch.setattr(cli.click, "progressbar", lambda length, label, file: Bar(label))
    with cli.StageProgress() as progress:
        progress("a", 1, 2)
        progress("a", 2, 2)
        progress("b", 1, 1)
    assert calls == [
        ("open", "a"),
        ("at", "a", 1),
        ("at", "a", 2),
        ("close", "a"),
        ("open", "b"),
        ("at", "b", 1),
        ("close", "b"),
    ]


def test_every_command_help_line_reads_whole():
    listing = CliRunner().invoke(main, ["--help"]).output
    rows = listing.split("Commands:\n", 1)[1].splitlines()
    shown = {row.split()[0]: row.split(None, 1)[1] for row in rows if row.strip()}
    assert set(shown) == set(main.commands)
    for name, command in main.commands.items():
        first = inspect.cleandoc(command.help or "").splitlines()[0]
        assert shown[name] == first, name
        assert not first.endswith("...")
