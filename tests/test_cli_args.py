"""The command line generated from the options dataclasses (pipeline.cli_args): every declared
field is an argument whose --help line carries its doc, a value outside the declared domain is
one line naming the option, and the values a command receives are the declared defaults."""

from __future__ import annotations

import dataclasses

import pytest

from configmodel import describe
from pipeline.cli import build_parser, main
from pipeline.commands import COMMANDS, SweepOptions


def _subparser(name: str):
    parser = build_parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return action.choices[name]


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_declared_option_is_an_argument_with_its_doc(name):
    cls = COMMANDS[name][0]
    def flat(text: str) -> str:  # argparse wraps lines, also after a hyphen
        return "".join(text.split())

    help_text = flat(_subparser(name).format_help())
    dests = {a.dest for a in _subparser(name)._actions}
    for info in describe(cls):
        assert info.name in dests
        assert flat(info.doc) in help_text
    assert flat(cls.__doc__) in flat(build_parser().format_help())


def test_the_parsed_defaults_are_the_declared_ones():
    args = build_parser().parse_args(["sweep"])
    for f in dataclasses.fields(SweepOptions):
        assert getattr(args, f.name) == f.default
    args = build_parser().parse_args(["sql", "d", "SELECT 1"])
    assert (args.max_rows, args.timeout) == (200, None)


@pytest.mark.parametrize(("argv", "line"), [
    (["sql", "d", "SELECT 1", "--max-rows", "-1"],
     "error: --max-rows: must be in [0, 1e+06], got -1"),
    (["sql", "d", "SELECT 1", "--timeout", "0"], "error: --timeout: must be > 0, got 0.0"),
    (["sweep", "--runs", "0"], "error: --runs: must be in [1, 10000], got 0"),
    (["run", "c.toml", "--workers", "1025"], "error: --workers: must be in [1, 1024], got 1025"),
])
def test_a_value_outside_its_domain_is_one_line(argv, line, capsys):
    assert main(argv) == 2
    assert capsys.readouterr().err.strip() == line


def test_a_word_for_a_number_is_a_usage_line(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["sql", "d", "SELECT 1", "--timeout", "soon"])
    assert stop.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: python -m pipeline sql: argument --timeout: invalid float")
    assert "\n" not in err
