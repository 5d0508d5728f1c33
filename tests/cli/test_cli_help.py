"""Every command's --help ends with a runnable example, and smcid's errors exit through click."""

import pytest
from click.testing import CliRunner

from smcid.cli import main

COMMANDS = sorted(main.commands)


@pytest.mark.parametrize("command", COMMANDS)
def test_help_shows_one_example_of_the_command(command):
    result = CliRunner().invoke(main, [command, "--help"])
    assert result.exit_code == 0
    example = result.output.split("Example:", 1)[1].split()
    assert example[:2] == ["smcid", command]


def test_an_smcid_error_is_one_line_with_exit_code_1(tmp_path):
    bad = tmp_path / "m.json"
    bad.write_text("{}", encoding="utf-8")
    result = CliRunner().invoke(main, ["design", str(bad)])
    assert result.exit_code == 1
    assert result.stderr.count("\n") == 1 and result.stderr.startswith("Error: ")
    assert "Traceback" not in result.output
