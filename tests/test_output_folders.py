"""One rule for where every command writes: an output folder that exists and is not empty is refused (one line naming
the folder and both fixes, --force and another --out; exit 2, nothing written), an existing empty one is used, and
every command ends by printing what it wrote and where. A single output file (`mjilc bench --out`, `mjilc
crosscheck --figure`) follows the same rule: an existing one only with --force."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import pytest

from mjilc.cli import main
from mjilc.errors import ConfigError
from mjilc.io.outputs import check_existing_file, free_sibling, not_empty_message

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "mjilc" / "data" / "bam-xl330"
LOGS = sorted(str(p) for p in (DATA / "processed").glob("*.json"))[:2]


def _args(name: str, tmp: Path) -> list[str]:
    """A short, real invocation of each command that writes into a folder (its --out is appended)."""
    (tmp / "s.toml").write_text(textwrap.dedent("""\
        [experiment]
        name = "tiny"
        iterations = 2
        [plant]
        kind = "analytic"
        [[approach]]
        name = "I"
        kind = "conventional"
        [sweep]
        seed_count = 2
        """))
    return {
        "run": ["run", str(ROOT / "examples" / "paper.toml"), "--plant", "analytic", "--iterations", "2"],
        "paper": ["paper", "--plant", "analytic", "--iterations", "2"],
        "sweep": ["sweep", str(tmp / "s.toml"), "--workers", "1"],
        "analyze": ["analyze"],
        "transfer": ["transfer", "--plant", "analytic", "--iterations", "2"],
        "replay": ["replay", str(DATA / "bam-params" / "m1.json"), LOGS[0]],
        "identify": ["identify", *LOGS, "--model", "m1", "--validate-kp", "none"],
    }[name]


FOLDER_COMMANDS = ["run", "paper", "sweep", "analyze", "transfer", "replay", "identify"]


@pytest.mark.parametrize("name", FOLDER_COMMANDS)
def test_a_non_empty_folder_is_refused_with_both_fixes(tmp_path, capsys, name):
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("a user's file")
    assert main([*_args(name, tmp_path), "--out", str(out)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    said = lines[0]
    assert said.startswith("mjilc: error: output folder ") and repr(str(out)) in said, said
    assert "pass --force to overwrite" in said and "choose another --out" in said, said
    assert f"--out {out}-2 is free" in said and "'mine.txt'" in said, said
    assert [p.name for p in out.iterdir()] == ["mine.txt"] and (out / "mine.txt").read_text() == "a user's file"
    assert not (tmp_path / "out-2").exists()


@pytest.mark.parametrize("name", FOLDER_COMMANDS)
def test_an_empty_folder_is_used_and_the_command_says_where_it_wrote(tmp_path, capsys, name):
    out = tmp_path / "out"
    out.mkdir()
    assert main([*_args(name, tmp_path), "--out", str(out)]) == 0
    stdout = capsys.readouterr().out.strip().splitlines()
    last = stdout[-1]
    assert last.startswith("wrote ") and str(out) in last, last
    written = sorted(p.name for p in out.iterdir())
    assert written, "nothing written"
    for path in out.iterdir():  # every file the command wrote is named in its last line
        if path.suffix in (".json", ".csv", ".toml", ".rrd") or name in ("run", "paper", "sweep"):
            assert path.name in last or str(path) in last, (path.name, last)


def test_run_into_a_full_results_paper_names_the_exact_fix(tmp_path, capsys, monkeypatch):
    """The first example after `mjilc paper`: both write results/paper."""
    monkeypatch.chdir(tmp_path)
    assert main(["paper", "--plant", "analytic", "--iterations", "2", "--quiet"]) == 0
    assert main(["run", str(ROOT / "examples" / "paper.toml"), "--plant", "analytic", "--iterations", "2"]) == 2
    said = capsys.readouterr().err.strip()
    assert said.startswith("mjilc: error: output folder 'results/paper' is not empty; choose another --out or pass "
                           "--force to overwrite its files (it holds "), said
    assert said.endswith("; --out results/paper-2 is free)"), said
    # both fixes work as said
    assert main(["run", str(ROOT / "examples" / "paper.toml"), "--plant", "analytic", "--iterations", "2",
                 "--out", "results/paper-2", "--quiet"]) == 0
    assert main(["run", str(ROOT / "examples" / "paper.toml"), "--plant", "analytic", "--iterations", "2",
                 "--force", "--quiet"]) == 0
    summary = json.loads((tmp_path / "results" / "paper" / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["config"]["experiment"]["name"] == "paper"


def test_the_messages_helpers(tmp_path):
    folder = tmp_path / "r"
    assert free_sibling(folder) == tmp_path / "r-2"
    (tmp_path / "r-2").mkdir()
    (tmp_path / "r-3").write_text("")
    assert free_sibling(folder) == tmp_path / "r-4"  # a file of that name is taken too
    msg = not_empty_message(folder, [folder / "b.csv", folder / "a.png"])
    assert "(it holds 2 entries, e.g. 'a.png'; --out " in msg and msg.endswith("r-4 is free)")


def test_an_existing_bench_file_is_refused_unless_forced(tmp_path, capsys):
    target = tmp_path / "bench.json"
    target.write_text('{"old": 1}')
    assert main(["bench", "--quick", "--out", str(target)]) == 2
    said = capsys.readouterr().err.strip()
    assert said == (f"mjilc: error: --out {str(target)!r} exists; pass --force to overwrite it, or choose another "
                    f"--out, e.g. --out {tmp_path / 'bench-2.json'}"), said
    assert json.loads(target.read_text()) == {"old": 1}
    with pytest.raises(ConfigError, match="exists; pass --force"):
        check_existing_file(target)
    check_existing_file(target, force=True)  # what `mjilc bench --force` checks
    check_existing_file(tmp_path / "new.json")  # a new name is fine without it


def test_crosscheck_figure_is_an_output_file(tmp_path, capsys):
    figure = tmp_path / "lugre.png"
    figure.write_bytes(b"old")
    assert main(["crosscheck", "--figure", str(figure)]) == 2
    assert "exists; pass --force to overwrite it" in capsys.readouterr().err
    assert figure.read_bytes() == b"old"
    assert main(["crosscheck", "--figure", str(tmp_path)]) == 2  # a folder is not a figure file
    assert "is a folder" in capsys.readouterr().err
    assert main(["crosscheck", "--robot", "xl330", "--figure", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--figure is the single joint's LuGre figure; 'xl330' draws none" in err[0], err
    assert not (tmp_path / "x.png").exists()


def test_crosscheck_says_where_it_wrote_its_figure(tmp_path, capsys):
    figure = tmp_path / "lugre.png"
    assert main(["crosscheck", "--figure", str(figure)]) == 0
    assert capsys.readouterr().out.strip().splitlines()[-1] == f"wrote {figure}"
    with open(figure, "rb") as fh:
        assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
    assert main(["crosscheck", "--figure", str(figure), "--force"]) == 0  # an existing figure, with --force
    assert capsys.readouterr().out.strip().splitlines()[-1] == f"wrote {figure}"
