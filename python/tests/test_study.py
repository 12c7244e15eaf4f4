"""Sweeps and ensembles from Python: the command line's files, resume, seeds and shards."""

import csv
import json
import shutil

import numpy as np
import pytest

import mwfoam

SWEEP = dict(phi_from=0.2, phi_to=0.16, step=0.01)
CLI_SWEEP = ["--from", 0.2, "--to", 0.16, "--step", 0.01]
ENSEMBLE = dict(members=4, n=20, polydispersity=0.2, seed=7, phi_from=0.2, phi_to=0.18,
                step=0.01, generate_at=0.23, compress_step=0.01, snapshot=0.19)
CLI_ENSEMBLE = ["--members", 4, "--n", 20, "--polydispersity", 0.2, "--seed", 7,
                "--from", 0.2, "--to", 0.18, "--step", 0.01, "--generate-at", 0.23,
                "--compress-step", 0.01, "--snapshot", 0.19]


def rows(path, drop=("wall_s",)):
    """The rows of a CSV file without the machine-dependent columns."""
    with open(path, newline="") as f:
        table = list(csv.DictReader(f))
    return [{k: v for k, v in r.items() if k not in drop} for r in table]


def state(path):
    s = json.loads(path.read_text())
    s.pop("command")
    return s


def without_wall(table):
    return {k: v for k, v in table.items() if k != "wall_s"}


def assert_tables_equal(a, b):
    assert a.keys() == b.keys()
    for k in a:
        assert np.array_equal(a[k], b[k]), k


@pytest.fixture()
def start(tmp_path, cli):
    cli("generate", "--n", 40, "--polydispersity", 0.2, "--phi", 0.22, "--seed", 4,
        "-o", "start.json", cwd=tmp_path)
    return tmp_path / "start.json"


def test_a_sweep_writes_the_cli_s_files_and_returns_its_table(tmp_path, cli, start):
    cli("sweep", "start.json", *CLI_SWEEP, "-o", "cli", cwd=tmp_path)
    table = mwfoam.sweep(start, tmp_path / "py", **SWEEP)

    assert list(table) == list(rows(tmp_path / "cli" / "sweep.csv", drop=())[0])
    assert table["phi"].tolist() == [0.2, 0.19, 0.18, 0.17, 0.16]
    assert table["converged"].dtype == np.bool_ and table["converged"].all()
    assert table["iterations"].dtype == np.int64
    assert table["stop"].tolist() == ["converged"] * 5
    assert rows(tmp_path / "py" / "sweep.csv") == rows(tmp_path / "cli" / "sweep.csv")
    for phi in ["0.2000", "0.1800", "0.1600"]:
        name = f"state_{phi}.json"
        assert state(tmp_path / "py" / name) == state(tmp_path / "cli" / name), name
    # The table is the file's.
    written = rows(tmp_path / "py" / "sweep.csv", drop=())
    assert [float(r["energy_per_bubble"]) for r in written] == table["energy_per_bubble"].tolist()
    assert [int(r["contacts"]) for r in written] == table["contacts"].tolist()


def test_a_sweep_resumes_where_it_stopped_to_the_same_results(tmp_path, start):
    full = mwfoam.sweep(start, tmp_path / "full", **SWEEP)
    # A sweep stopped before its first step has finished nothing: the table is empty.
    stop = mwfoam.Stop()
    stop.set()
    empty = mwfoam.sweep(start, tmp_path / "part", **SWEEP, stop=stop)
    assert all(len(v) == 0 for v in empty.values())
    settings = json.loads((tmp_path / "part" / "sweep.json").read_text())
    assert settings["completed"] is False and settings["stopped"] == "stopped by SIGINT"
    # What a sweep stopped after two steps leaves: two rows and their states.
    part = tmp_path / "part"
    for f in (tmp_path / "full").iterdir():
        shutil.copy(f, part / f.name)
    lines = (part / "sweep.csv").read_text().splitlines(keepends=True)
    (part / "sweep.csv").write_text("".join(lines[:3]))
    for phi in ["0.1800", "0.1700", "0.1600"]:
        (part / f"state_{phi}.json").unlink()
    resumed = mwfoam.sweep(start, part, **SWEEP)
    assert_tables_equal(without_wall(resumed), without_wall(full))
    for phi in ["0.1800", "0.1600"]:
        name = f"state_{phi}.json"
        assert (part / name).read_bytes() == (tmp_path / "full" / name).read_bytes()
    # A finished sweep run again does nothing and returns the same table.
    assert_tables_equal(without_wall(mwfoam.sweep(start, part, **SWEEP)), without_wall(resumed))


def test_a_sweep_refuses_a_directory_of_another_sweep(tmp_path, start):
    mwfoam.sweep(start, tmp_path / "d", **SWEEP)
    with pytest.raises(ValueError, match="parameters"):
        mwfoam.sweep(start, tmp_path / "d", **SWEEP, tolerance=1e-5)
    with pytest.raises(ValueError, match="step"):
        mwfoam.sweep(start, tmp_path / "e", phi_from=0.2, phi_to=0.16, step=-0.01)


def test_a_sweep_from_a_foam_in_memory(tmp_path):
    foam = mwfoam.generate(30, 0.2, 0.22, seed=2)
    table = mwfoam.sweep(foam, tmp_path / "d", **SWEEP)
    assert table["converged"].all() and len(table["phi"]) == 5
    assert json.loads((tmp_path / "d" / "state_0.1600.json").read_text())["seed"] == 2
    assert foam.phi == pytest.approx(0.22)  # the caller's foam is not changed


def test_an_ensemble_writes_the_cli_s_members(tmp_path, cli):
    cli("ensemble", *CLI_ENSEMBLE, "-o", "cli", cwd=tmp_path)
    table = mwfoam.ensemble(tmp_path / "py", **ENSEMBLE)
    assert table["member"].tolist() == [0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3]
    assert table["phi"].tolist() == [0.2, 0.19, 0.18] * 4
    for k in range(4):
        m = f"member_{k}"
        member = json.loads((tmp_path / "cli" / m / "member.json").read_text())
        assert table["seed"][3 * k] == member["seed"]
        assert rows(tmp_path / "py" / m / "sweep.csv") == rows(tmp_path / "cli" / m / "sweep.csv")
        assert state(tmp_path / "py" / m / "final.json") == state(tmp_path / "cli" / m / "final.json")
        energies = [float(r["energy_per_bubble"]) for r in rows(tmp_path / "py" / m / "sweep.csv")]
        assert table["energy_per_bubble"][3 * k:3 * k + 3].tolist() == energies


def test_ensemble_shards_make_up_the_ensemble_and_a_rerun_skips_complete_members(tmp_path):
    whole = mwfoam.ensemble(tmp_path / "whole", **ENSEMBLE)
    a = mwfoam.ensemble(tmp_path / "a", **ENSEMBLE, shard=(0, 2))
    b = mwfoam.ensemble(tmp_path / "b", **ENSEMBLE, shard=(1, 2))
    assert sorted(set(a["member"])) == [0, 2] and sorted(set(b["member"])) == [1, 3]
    joined = {k: np.concatenate([a[k], b[k]]) for k in a}
    order = np.lexsort((-joined["phi"], joined["member"]))
    assert_tables_equal(
        without_wall({k: v[order] for k, v in joined.items()}), without_wall(whole)
    )
    again = mwfoam.ensemble(tmp_path / "whole", **ENSEMBLE)
    assert_tables_equal(again, whole)  # read back from the members' files, wall_s too
    meta = json.loads((tmp_path / "whole" / "ensemble.json").read_text())
    assert meta["members_skipped_complete"] == 4 and meta["members_run"] == 0
    with pytest.raises(ValueError, match="shard"):
        mwfoam.ensemble(tmp_path / "c", **ENSEMBLE, shard=(2, 2))


def test_a_stopped_ensemble_returns_its_complete_members_and_resumes(tmp_path):
    stop = mwfoam.Stop()
    stop.set()
    nothing = mwfoam.ensemble(tmp_path / "d", **ENSEMBLE, stop=stop)
    assert len(nothing["member"]) == 0
    meta = json.loads((tmp_path / "d" / "ensemble.json").read_text())
    assert meta["completed"] is False and meta["stopped"] == "stopped by SIGINT"
    done = mwfoam.ensemble(tmp_path / "d", **ENSEMBLE)
    assert len(done["member"]) == 12 and done["converged"].all()
