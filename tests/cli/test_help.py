"""Help and options through click's CliRunner: one untruncated line per command, every
value option's default, units and examples, ``sweep --estimate both``, and one spelling
per option with the old ``sim run`` spellings accepted and flagged as deprecated."""

import re

import click
import pytest
from click.testing import CliRunner

from cptlogs import Mission
from cptlogs.cli.main import COMMANDS, cli
from cptlogs.cli.spelling import respell
from cptlogs.export import write_mcap
from cptlogs.replay.sweep import SweepGrid
from tests.conftest import small_mission


def _commands(cmd: click.Command = cli, path: tuple[str, ...] = ()):
    ctx = click.Context(cli)
    yield path, cmd
    if isinstance(cmd, click.Group):
        for name in cmd.list_commands(ctx):
            yield from _commands(cmd.get_command(ctx, name), (*path, name))


ALL = list(_commands())


def _help(path: tuple[str, ...]) -> str:
    res = CliRunner().invoke(cli, [*path, "--help"], terminal_width=100)
    assert res.exit_code == 0, res.output
    return res.output


def test_every_command_is_listed_on_one_whole_line():
    assert len(ALL) > 15  # the walk did reach the groups' sub-commands
    for path, cmd in ALL:
        if isinstance(cmd, click.Group):
            listing = _help(path).split("Commands:")[1].split("Examples:")[0]
            lines = [line for line in listing.splitlines() if line.strip()]
            assert len(lines) == len(cmd.list_commands(click.Context(cli))), path
            assert not [line for line in lines if line.endswith("...")], lines


def test_the_top_level_list_is_the_table_of_one_liners():
    text = _help(())
    for name, (_, line) in COMMANDS.items():
        assert f"{name} " in text and line in text


@pytest.mark.parametrize(("path", "cmd"), ALL, ids=[" ".join(p) or "cptlogs" for p, _ in ALL])
def test_help_ends_with_examples_and_shows_every_default(path, cmd):
    text = _help(path)
    examples = re.split(r"Examples?:", text)
    assert len(examples) == 2 and "cptlogs " in examples[1], path
    for opt in cmd.params:
        if not isinstance(opt, click.Option) or opt.is_flag or opt.hidden or opt.required \
                or (opt.multiple and opt.opts[0] == "--export"):
            continue
        assert opt.show_default or "[default:" in (opt.help or ""), (path, opt.opts)


@pytest.mark.parametrize(("path", "cmd"), ALL, ids=[" ".join(p) or "cptlogs" for p, _ in ALL])
def test_defaults_print_as_a_person_writes_them_and_metavars_say_the_form(path, cmd):
    text = _help(path)
    defaults = re.findall(r"\[default: ([^\]]*)\]", " ".join(text.split()))
    assert not [d for d in defaults if re.search(r"\d\.0\b|\d\.\d*0\b", d)], defaults
    assert not re.search(r"^\s+-[-\w, ]+ TEXT\b", text, re.MULTILINE), text


def test_sweep_ranges_say_their_form():
    text = _help(("sweep",))
    for flag in ("--eps", "--n-dec", "--n-m", "--n-ini", "--lam"):
        assert f"{flag} START:STOP[:STEP]|V1,V2" in text
    assert "--estimate NAME[,NAME]|both" in text and "[default: 10]" in text
    assert "[default: 5]" in _help(("plot", "plume"))


def test_units_and_the_estimate_are_described():
    text = " ".join(_help(("declare",)).split())
    assert "Hit threshold, V" in text
    assert "lambda, s." in text and "diagonal to declare, m." in text
    assert "--estimate [mean|upflow] Declared position: the mean of the n-dec LCDPs" in text
    assert "Hit threshold, V" in _help(("sweep",))


def test_sweep_estimate_both_is_every_estimate():
    assert SweepGrid.parse(estimate="both").estimate == ("mean", "upflow")
    assert SweepGrid.parse(estimate="upflow,mean").estimate == ("upflow", "mean")


def test_sweep_estimate_both_through_the_cli(tmp_path):
    mission = small_mission().write(tmp_path / "m")
    out = tmp_path / "s.parquet"
    res = CliRunner().invoke(cli, ["sweep", str(mission), "--estimate", "both", "--eps", "3,4",
                                   "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert res.output.startswith("4 combinations x 1 mission: 4 rows written")
    assert "mean, upflow, mean,upflow or both" in _help(("sweep",))


OPTIONS = {"--origin", "--mission-id", "--method", "-o"}


def test_respell_rewrites_the_old_spellings_only():
    assert respell(["--origin", "36", "-75", "-o", "m"], OPTIONS) == ["--origin", "36,-75",
                                                                      "-o", "m"]
    assert respell(["--id=x", "--id", "y"], OPTIONS) == ["--mission-id=x", "--mission-id", "y"]
    kept = ["--origin", "36,-75", "in.mcap", "--mission-id", "z", "--identity"]
    assert respell(kept, OPTIONS) == kept
    assert respell(["--origin", "36", "in.mcap"], OPTIONS) == ["--origin", "36", "in.mcap"]
    assert respell(["--declarer", "x", "--declarer=y"], OPTIONS) == ["--method", "x",
                                                                     "--method=y"]


def test_an_old_name_for_an_option_the_command_lacks_is_left_for_click(tmp_path):
    # ingest has no --method: --declarer is not turned into it (no deprecation note
    # pointing at an option that does not exist), click rejects it as it is
    assert respell(["--declarer", "x"], {"--mission-id"}) == ["--declarer", "x"]
    res = CliRunner().invoke(cli, ["ingest", "x.mcap", "-o", str(tmp_path / "m"),
                                   "--declarer", "siz_m"])
    assert res.exit_code == 2 and "No such option '--declarer'" in res.output
    assert "deprecated" not in res.output


@pytest.mark.parametrize("spelling", [["--method", "nope"], ["--declarer", "nope"]])
@pytest.mark.parametrize("command", [["sim", "run"], ["sim", "montecarlo"]])
def test_sim_takes_method_and_the_old_declarer_with_a_warning(tmp_path, command, spelling):
    res = CliRunner().invoke(cli, [*command, *spelling, "-o", str(tmp_path / "m")])
    assert res.exit_code == 2
    assert res.stderr.endswith("unknown declaration method 'nope'; known methods: siz_m, "
                               "upflow_cluster, likelihood (--method)\n")
    old = "--declarer" in spelling
    assert ("cptlogs: warning: --declarer is deprecated: use --method" in res.stderr) == old
    assert "--declarer" not in _help(tuple(command)) and "--method NAME" in _help(tuple(command))


@pytest.mark.parametrize("spelling", [
    ["--origin", "36.5,-75.25", "--mission-id", "dive7"],
    ["--origin", "36.5", "-75.25", "--id", "dive7"],
])
def test_ingest_takes_one_spelling_and_the_old_with_a_warning(tmp_path, spelling):
    log = write_mcap(small_mission(origin=None), tmp_path / "log.mcap")
    out = tmp_path / "m"
    res = CliRunner().invoke(cli, ["ingest", str(log), "-o", str(out), *spelling])
    assert res.exit_code == 0, res.output
    meta = Mission.open(out).meta
    assert meta.mission_id == "dive7" and (meta.origin.lat, meta.origin.lon) == (36.5, -75.25)
    old = "--id" in spelling
    assert ("cptlogs: warning: --id is deprecated: use --mission-id" in res.stderr) == old
    assert ("--origin LAT LON is deprecated: use --origin 36.5,-75.25" in res.stderr) == old


def test_a_bad_origin_is_one_line_naming_the_form(tmp_path):
    res = CliRunner().invoke(cli, ["sim", "run", "-o", str(tmp_path / "m"), "--origin", "north"])
    assert res.exit_code == 2
    assert "cptlogs: error: origin 'north': expected LAT,LON in degrees (--origin)" in res.stderr
