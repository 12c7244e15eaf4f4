"""The hexagonal study from Python: the command line's files and table, blank past the limit."""

import csv
import math

import numpy as np
import pytest

import mwfoam


def test_hexagonal_writes_the_cli_s_files_and_returns_its_table(tmp_path, cli):
    cli("hexagonal", "--to", 0.03, "-o", "cli", cwd=tmp_path)
    table = mwfoam.hexagonal(tmp_path / "py", to=0.03)

    for name in ["hexagonal.csv", "hexagonal.md", "eps_hexagonal.csv", "eps_hexagonal.svg"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    with open(tmp_path / "cli" / "hexagonal.csv", newline="") as f:
        written = list(csv.DictReader(f))
    assert list(table) == list(written[0])
    assert len(table["dphi"]) == 30 and table["converged"].dtype == np.bool_
    for column, values in table.items():
        for v, r in zip(values.tolist(), written):
            if r[column] == "":
                assert math.isnan(v), column
            elif isinstance(v, float):
                assert v == float(r[column]), column
            else:
                assert str(v).lower() == r[column].lower(), column
    # Δφ = 0.03 is past the validity limit: no equilibrium, so no force and no ε.
    assert table["stop"][-1] == "validity_exceeded" and not table["converged"][-1]
    assert math.isnan(table["force"][-1]) and math.isnan(table["energy_per_bubble"][-1])
    assert table["converged"][:-1].all()
    # Without `out` nothing is written and the table is the same.
    again = mwfoam.hexagonal(to=0.03)
    for column in table:
        assert np.array_equal(table[column], again[column], equal_nan=column != "stop"), column


def test_hexagonal_refuses_bad_settings_and_stops():
    with pytest.raises(ValueError, match="wet limit"):
        mwfoam.hexagonal(to=0.1)
    with pytest.raises(ValueError, match="even number of rows"):
        mwfoam.hexagonal(rows=5)
    stop = mwfoam.Stop()
    stop.set()
    with pytest.raises(RuntimeError, match="stopped by SIGINT"):
        mwfoam.hexagonal(stop=stop)
