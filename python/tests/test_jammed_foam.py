"""scripts/jammed-foam: a jammed foam made over several budget-limited runs is the foam one
uninterrupted `generate --packed` and `relax` make."""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "jammed-foam"


def jammed_foam(cli, cwd, *args):
    env = dict(os.environ, MWFOAM_CLI=cli.exe)
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True)


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_a_foam_made_over_several_runs_is_the_uninterrupted_one(tmp_path, cli):
    foam = ["--n", 300, "--phi", 0.14, "--seed", 3, "d"]
    spent = jammed_foam(cli, tmp_path, *foam, "--walltime", 0)
    assert spent.returncode == 124, spent.stderr
    assert "run the same jammed-foam command again" in spent.stderr
    assert not (tmp_path / "d" / "state.json").exists()
    [row] = rows(tmp_path / "d" / "runs.csv")
    assert (row["stage"], row["exit_code"], row["steps_so_far"], row["done"]) == \
        ("generate", "124", "0", "false")

    done = jammed_foam(cli, tmp_path, *foam, "--walltime", "10m")
    assert done.returncode == 0, done.stderr
    assert [(r["stage"], r["done"]) for r in rows(tmp_path / "d" / "runs.csv")] == \
        [("generate", "false"), ("generate", "true"), ("relax", "true")]
    cli("generate", "--n", 300, "--polydispersity", 0.2, "--phi", 0.14, "--packed", "--seed", 3,
        "-o", "p.xyz", cwd=tmp_path)
    cli("relax", "p.xyz", "--phi", 0.14, "-o", "r.json", cwd=tmp_path)
    direct = json.loads((tmp_path / "r.json").read_text())
    made = json.loads((tmp_path / "d" / "state.json").read_text())
    direct.pop("command"), made.pop("command")
    assert made == direct and made["converged"]
    assert rows(tmp_path / "d" / "runs.csv")[-1]["steps_so_far"] == str(made["iterations"])

    again = jammed_foam(cli, tmp_path, *foam, "--walltime", "10m")
    assert again.returncode == 0 and "is converged" in again.stderr
    assert len(rows(tmp_path / "d" / "runs.csv")) == 3

    other = jammed_foam(cli, tmp_path, "--n", 301, "--walltime", "10m", "d")
    assert other.returncode == 1 and "holds a foam with n = 300, not 301" in other.stderr
    bad = jammed_foam(cli, tmp_path, *foam, "--walltime", "10 minutes")
    assert bad.returncode == 2 and "is not a duration" in bad.stderr
