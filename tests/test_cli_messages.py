"""The CLI says only what it can do: every option a message suggests exists.

The first test reads every string literal in src/bayesjump (messages, help texts,
docstrings), finds each ``--option`` in it (leaving out the options of scripts, e.g.
``benchmarks/bench_fit.py --chain-method``) and checks it against the argparse parsers of
all subcommands; where the literal also names a value (``--tracker face``) and the
option has fixed choices, the value must be one of them.
"""

from __future__ import annotations

import ast
import json
import re
from pathlib import Path

import pytest

from bayesjump.cli._main import build_parser, main

SRC = Path(__file__).resolve().parents[1] / "src" / "bayesjump"
# An option, and the word after it; not a flag of another program (``--xla_cpu_...``).
OPTION = re.compile(r"(?<![\w-])(--[a-z][a-z0-9-]*)(?![\w])(?:[ =]([a-z][a-z0-9_]*))?")
# ``benchmarks/bench_fit.py --chain-method``, ``./dev setup --pose``, ``pip install --no-deps``:
# options of a script or another program, not of the CLI.
SCRIPT_BEFORE = re.compile(r"(?:\S+\.py|\./dev|\bpip)(?: +[^\s.;,()`]+)* *$")


def _subparsers(parser):
    import argparse

    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices
    return {}


def _options():
    """option string -> set of allowed values (None: any value), over all commands."""
    parser = build_parser()
    known: dict[str, set | None] = {}
    for p in [parser, *_subparsers(parser).values()]:
        for action in p._actions:
            for opt in action.option_strings:
                if action.choices is None:
                    known[opt] = None
                elif known.get(opt, set()) is not None:
                    known[opt] = known.get(opt, set()) | set(action.choices)
    return known


def _literals(path: Path):
    tree = ast.parse(path.read_text())
    # ``ap.add_argument("--cell", ...)`` defines an option of some parser (a script's,
    # where it is not the CLI's); it suggests nothing
    defined = {
        id(a)
        for node in ast.walk(tree)
        if isinstance(node, ast.Call)
        and isinstance(node.func, ast.Attribute)
        and node.func.attr == "add_argument"
        for a in node.args
    }
    for node in ast.walk(tree):
        if id(node) in defined:
            continue
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            yield node.lineno, node.value
        elif isinstance(node, ast.JoinedStr):  # the literal parts of an f-string, joined
            text = "".join(v.value if isinstance(v, ast.Constant) else "\x00" for v in node.values)
            yield node.lineno, text


def test_every_suggested_option_exists():
    known = _options()
    bad = []
    n = 0
    for path in sorted(SRC.rglob("*.py")):
        for lineno, text in _literals(path):
            for m in OPTION.finditer(text):
                opt, value = m.groups()
                if SCRIPT_BEFORE.search(text[: m.start()]):
                    continue
                n += 1
                where = f"{path.relative_to(SRC)}:{lineno}"
                if opt not in known:
                    bad.append(f"{where}: {opt} is not an option of any command")
                elif value and known[opt] is not None and value not in known[opt]:
                    bad.append(f"{where}: {opt} {value}: {value!r} is not one of {known[opt]}")
    assert n > 50  # the scan sees the CLI's own help texts
    assert not bad, "\n".join(bad)


def test_fit_takes_the_tracking_options_its_messages_suggest(tmp_path):
    args = build_parser().parse_args(
        ["fit", "clip.mp4", "-o", str(tmp_path), "--tracker", "face", "--marker-id", "3"]
    )
    assert args.tracker == "face" and args.marker_id == 3
    args = build_parser().parse_args(["fit", "x.csv", "-o", "o", "--target-accept", "0.99"])
    assert args.target_accept == 0.99


def test_divergence_advice_names_the_option():
    from bayesjump.cli.fit import cli_words

    msg = "3 divergent transitions: ...; refit with a higher target_accept or check the jumps"
    assert "higher --target-accept" in cli_words(msg)


def test_bare_command_prints_help_and_fails(capsys):
    assert main([]) == 2
    err = capsys.readouterr().err
    assert "usage: bayesjump" in err and "analyze" in err


def test_simulate_no_progress_and_the_hidden_old_spelling(capsys):
    parser = build_parser()
    assert parser.parse_args(["simulate", "-o", "x", "--no-progress"]).no_progress
    assert parser.parse_args(["simulate", "-o", "x", "--quiet"]).no_progress
    with pytest.raises(SystemExit):
        parser.parse_args(["simulate", "--help"])
    text = capsys.readouterr().out
    assert "--no-progress" in text and "--quiet" not in text


def test_fit_help_states_measured_times(capsys):
    with pytest.raises(SystemExit):
        build_parser().parse_args(["fit", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "10-60" not in text and "105-180 s" in text


def test_aruco_message_reads_as_english():
    import numpy as np

    from bayesjump.track.aruco import ArucoTracker

    msg = ArucoTracker().not_found_message(3, [np.zeros((64, 64, 3), np.uint8)])
    assert msg.startswith("no ArUco marker of dictionary") and "no any" not in msg


def test_agree_json_records_scale_and_unit(tmp_path):
    table = tmp_path / "t.csv"
    table.write_text("a,b\n0.30,0.29\n0.41,0.40\n0.25,0.27\n0.33,0.31\n0.38,0.38\n")
    out = tmp_path / "a.json"
    argv = ["agree", str(table), "--method-a", "a", "--method-b", "b", "-o", str(out)]
    assert main([*argv, "--no-plot", "--scale", "100", "--unit", "cm"]) == 0
    res = json.loads(out.read_text())
    assert res["scale"] == 100.0 and res["unit"] == "cm"
    # by hand: differences 1, 1, -2, 2, 0 cm -> bias 0.4 cm (table in metres: 0.004)
    assert res["bias"] == pytest.approx(0.004, abs=1e-12)
    assert res["in_unit"]["bias"] == pytest.approx(0.4, abs=1e-9)
    assert res["in_unit"]["loa_low"] == pytest.approx(100 * res["loa_low"], rel=1e-12)
