"""The command line as an input channel: generated argument lists for every subcommand.

``cli_args`` parses each list with the real parser (``pacer_plus_core.cli.build_parser``): accepted
lists must give finite, in-range numbers and valid choices; rejected ones must end in argparse's
one error line, which names the flag. ``cli_run`` runs the cheap subcommands end to end
(``humanoid``, ``plan``, ``motion``, ``bag repair``) through ``pacer_plus_core.cli.main``, as a user's
shell would: exit 0, or exit 2 with one ``pacer-plus CMD: error: ...`` line per problem; a traceback is
a crash. Commands run in the channel's work folder, so every output lands there.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math
from pathlib import Path

import numpy as np

from pacer_plus_core.cli import build_parser, main
from pacer_plus_core.cli.args import Number

HOSTILE_TEXT = ("nan", "inf", "-inf", "1e400", "-1", "0", "", "abc", "1,2", "0x10", " 5", "-0", "1e-320",
                "9" * 40, "\x00", "é", "--json", "3.5", "1_000")  # fmt: skip
PLAUSIBLE_TEXT = ("0,0;8,0;8,6", "0,0;3,0", "0,0", "nan,0;1,1", "0,0;1e9,0", "wave_right", "a person waving",
                  "upper", "right_arm", "R_Arm,Head", "male", "female", "curb", "flat", "default", "none", "1,2",
                  "0,0,0", "0,10", "walk", "x=1", "ppo.lr=1e-4", "cpu", "standard", "street")  # fmt: skip
CHEAP = ("humanoid", "plan", "motion list", "motion from-text", "motion import", "bag repair")
"""The subcommands that ``cli_run`` executes (each well under ``CLI_RUN_HANG_S`` once warm)."""


CLI_RUN_HANG_S = 30.0
"""A command that takes longer counts as a hang (a plan with a rendered PNG takes seconds here)."""


class CliRejectedError(ValueError):
    """An argument list the command rejected; the message is its error lines."""


def _leaves(parser: argparse.ArgumentParser, prefix: tuple[str, ...] = ()) -> dict[str, argparse.ArgumentParser]:
    """Every runnable subcommand (``"bench env"``, ``"plan"``) and its parser."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        return {" ".join(prefix): parser}
    out = {}
    for name, sp in subs[0].choices.items():
        out.update(_leaves(sp, (*prefix, name)))
    return out


def _value(action: argparse.Action, rng: np.random.Generator, work: Path) -> str:
    """A value for ``action``: mostly one it should accept, sometimes a hostile one."""
    if rng.random() < 0.3:
        return str(rng.choice(HOSTILE_TEXT))
    if action.choices:
        return str(rng.choice(list(action.choices)))
    if isinstance(action.type, Number):
        t = action.type
        lo = t.lo if t.lo is not None else -1e3
        hi = t.hi if t.hi is not None else lo + 1e3
        hi = min(hi, lo + 50.0) if rng.random() < 0.8 else hi  # mostly small values: the runs stay cheap
        v = float(rng.choice([lo, hi, rng.uniform(lo, hi)]))
        return str(round(v)) if t.integer else repr(v)
    if action.type is Path:
        return str(rng.choice([str(work / f"out{rng.integers(9)}{rng.choice(['.xml', '.png', '.npz', '', '.mcap'])}"),
                               str(work / "garbage.bin"), str(work), "/nonexistent/x", ""]))  # fmt: skip
    return str(rng.choice(PLAUSIBLE_TEXT))


def _argv(leaf: str, parser: argparse.ArgumentParser, rng: np.random.Generator, work: Path) -> list[str]:
    argv = leaf.split()
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        if not action.option_strings:  # a positional
            if rng.random() < 0.9:
                argv.append(_value(action, rng, work))
            continue
        if rng.random() > (0.8 if action.required else 0.3):
            continue
        argv.append(str(rng.choice(action.option_strings)))
        if action.nargs != 0 and rng.random() < 0.97:  # sometimes a flag without its value
            argv.append(_value(action, rng, work))
    if rng.random() < 0.05:
        argv.insert(int(rng.integers(1, len(argv) + 1)), str(rng.choice(["--bogus", "stray", "-x", "--"])))
    return argv


def _error_lines(text: str) -> list[str]:
    """The lines after argparse's usage block (the error itself)."""
    lines = text.strip().splitlines()
    start = next((i for i, ln in enumerate(lines) if ln.startswith("pacer-plus") and "error:" in ln), None)
    return lines[start:] if start is not None else lines


def _check_rejection(err: str) -> None:
    lines = _error_lines(err)
    if not lines or any("Traceback" in ln for ln in lines) or not lines[0].startswith("pacer-plus"):
        raise RuntimeError(f"no one-line error: {err[-300:]!r}")
    raise CliRejectedError("\n".join(lines))


def _valid_namespace(parser: argparse.ArgumentParser, ns: argparse.Namespace) -> bool:
    """Every number finite and in its flag's range, every choice one of its choices."""
    for action in parser._actions:
        value = getattr(ns, action.dest, None)
        if value is None or value is action.default:
            continue
        if isinstance(action.type, Number):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and action.type.accepts(value)):
                return False
        elif (action.type in (float, int) and not math.isfinite(value)) or (action.choices and value not in
                                                                              action.choices):  # fmt: skip
            return False
    return True


def cli_channels(work: Path) -> list[tuple]:
    """``(name, make, parse, errors, valid[, share, hang_s])`` of the ``cli_args`` and ``cli_run`` channels."""
    parser = build_parser()
    leaves = _leaves(parser)
    names = sorted(leaves)
    work.mkdir(parents=True, exist_ok=True)
    (work / "garbage.bin").write_bytes(bytes(range(256)) * 4)

    def make_any(rng):
        leaf = str(rng.choice(names))
        return leaf, _argv(leaf, leaves[leaf], rng, work)

    def parse_args(x):
        leaf, argv = x
        err = io.StringIO()
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                ns = parser.parse_args(argv)
        except SystemExit as exc:
            if exc.code == 0:  # --help and the like: accepted
                return leaf, None
            _check_rejection(err.getvalue())
        return leaf, ns

    def valid_args(v):
        leaf, ns = v
        return ns is None or _valid_namespace(leaves[leaf], ns)

    def make_cheap(rng):
        leaf = str(rng.choice(CHEAP))
        argv = _argv(leaf, leaves[leaf], rng, work)
        return leaf, [a for a in argv if a != "--png" or rng.random() < 0.1]  # renders are seconds each

    def run(x):
        leaf, argv = x
        err = io.StringIO()
        try:  # in the work folder: relative output paths ('0', 'nan.npz') land there
            with contextlib.chdir(work), contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                rc = main(argv)
        except SystemExit as exc:
            rc = exc.code
        if rc not in (0, None):
            _check_rejection(err.getvalue())
        return leaf, rc

    return [("cli_args", make_any, parse_args, (CliRejectedError,), valid_args),
            ("cli_run", make_cheap, run, (CliRejectedError,), lambda v: v[1] in (0, None), 0.1,
             CLI_RUN_HANG_S)]  # fmt: skip
