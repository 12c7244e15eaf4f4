"""The example of the README's "From Python" section runs as printed."""

EXAMPLE = """
import mwfoam
foam = mwfoam.generate(n=200, polydispersity=0.2, phi=0.18, seed=1)
result = foam.relax(phi=0.15)             # Ctrl-C stops it cleanly
print(result.converged, result.energy_per_bubble, result.z)
forces = result.contacts["force"]         # numpy arrays: i, j, shift_x, shift_y, force, x_ij, x_ji
foam.write("relaxed.json")                # the state `mwfoam relax -o` writes
table = mwfoam.sweep("relaxed.json", "sweep", phi_from=0.15, phi_to=0.13, step=0.005)
"""


def test_the_readme_example_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    scope = {}
    exec(EXAMPLE, scope)
    assert capsys.readouterr().out.startswith("True ")
    assert scope["forces"].size == scope["result"].n_contacts > 0
    assert scope["table"]["converged"].all() and len(scope["table"]["phi"]) == 5
    assert (tmp_path / "sweep" / "state_0.1300.json").is_file()
