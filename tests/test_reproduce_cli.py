"""``roadmap-stealth reproduce``: the smoke-sized run of every experiment, and bad input."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time

import pytest
from PIL import Image

from roadmap_stealth.cli import main
from roadmap_stealth.experiments import EXPERIMENTS
from roadmap_stealth.experiments.report import read_csv


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    code = main(["reproduce", "all", "--size", "smoke", "-o", str(out), "--no-progress"])
    return code, out


def test_all_experiments_write_figures_tables_and_the_report(smoke_run, capsys):
    code, out = smoke_run
    assert code == 0
    pngs = sorted(out.glob("*.png"))
    csvs = sorted(out.glob("*.csv"))
    assert len(pngs) >= 7 and len(csvs) >= 7
    for png in pngs:
        with Image.open(png) as image:
            assert image.format == "PNG" and image.width > 300 and image.height > 200
    for path in csvs:
        assert read_csv(path), f"{path.name} has no rows"
    report = (out / "REPORT.md").read_text()
    assert report.count("\n## ") == len(EXPERIMENTS)
    for link in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report):
        assert (out / link).is_file(), link
    assert "roadmap-stealth reproduce all --size smoke" in report
    assert report.count("(roadmap_stealth 0.1.0") == len(EXPERIMENTS)  # provenance per section
    assert not list(out.glob(".*.tmp")) and not list(out.glob(".*.png"))


def test_table1_counts_match_enumeration_and_solvers_agree(smoke_run):
    _, out = smoke_run
    rows = read_csv(out / "table1_nodes.csv")
    for T in {r["T"] for r in rows}:
        count = [r for r in rows if r["T"] == T and r["variant"] == "count"]
        enumerated = [r for r in rows if r["T"] == T and r["variant"] == "bruteforce"]
        assert len(count) == 1
        for r in enumerated:
            assert r["nodes"] == count[0]["nodes"]
        values = {round(float(r["value"]), 9) for r in rows
                  if r["T"] == T and r["value"] and r["optimal"] == "True"}
        assert len(values) == 1
        pruned = [int(r["nodes"]) for r in rows if r["T"] == T and r["variant"] == "all-rules"]
        assert max(pruned) < int(count[0]["nodes"])


def test_report_keeps_sections_of_earlier_runs(tmp_path):
    assert main(["reproduce", "mcts-horizon", "--size", "smoke", "-o", str(tmp_path),
                 "--no-progress", "--workers", "1"]) == 0
    assert main(["reproduce", "table1", "--size", "smoke", "-o", str(tmp_path),
                 "--no-progress", "--workers", "1"]) == 0
    report = (tmp_path / "REPORT.md").read_text()
    assert report.index("## Table I") < report.index("## Figure 8")


@pytest.mark.parametrize("argv, message", [
    (["reproduce", "table2"], "invalid choice"),
    (["reproduce", "all", "--executor", "spark"], "invalid choice"),
])
def test_bad_arguments_exit_2(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("extra, message", [
    (["--ray-address", "127.0.0.1:6379"],
     "--ray-address: only applies to the Ray executor (--executor ray)"),
    (["--workers", "0"], "--workers: must be at least 1, got 0"),
    (["--seed", "-3"], "--seed: must be a whole number >= 0, got -3"),
])
def test_bad_executor_options_are_one_line_errors(tmp_path, capsys, extra, message):
    code = main(["reproduce", "table1", "--size", "smoke", "-o", str(tmp_path), *extra])
    assert code == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "REPORT.md").exists()


def test_ray_executor_without_ray_says_how_to_install_it(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    code = main(["reproduce", "table1", "--size", "smoke", "-o", str(tmp_path),
                 "--executor", "ray"])
    assert code == 2
    assert "pip install 'roadmap_stealth[ray]'" in capsys.readouterr().err


def test_ctrl_c_stops_the_workers_and_leaves_no_partial_files(tmp_path):
    """The signal is sent once the first experiment's trials are under way (its progress bar
    is on stderr), whatever the machine's load, not after a guessed sleep."""
    import os

    cli = [sys.executable, "-m", "roadmap_stealth", "reproduce", "mcts-horizon", "--quick",
           "-o", str(tmp_path), "--workers", "2"]
    proc = subprocess.Popen(cli, stderr=subprocess.PIPE,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        seen = b""
        while b"%|" not in seen:  # tqdm draws "mcts-horizon: exact:   0%|" as the trials start
            chunk = os.read(proc.stderr.fileno(), 4096)
            assert chunk, seen.decode(errors="replace")  # ended before any progress
            seen += chunk
        time.sleep(1.0)  # the first trials run (the experiment takes many seconds)
        proc.send_signal(signal.SIGINT)
        _, rest = proc.communicate(timeout=120)
    finally:
        proc.kill()
    err = (seen + rest).decode(errors="replace")
    assert proc.returncode == 130, err
    assert "interrupted" in err
    # what was done is written, marked incomplete: here, interrupted during the first
    # experiment, that is the report alone; no partial table, figure or temporary file
    assert [p.name for p in tmp_path.rglob("*") if p.is_file()] == ["REPORT.md"]
    assert "INCOMPLETE" in (tmp_path / "REPORT.md").read_text()
