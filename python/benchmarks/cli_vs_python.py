"""The same relaxation from the CLI and from Python, alternately: does the Python layer add
cost? A state or XYZ file (e.g. a 10⁴-bubble `mwfoam generate --n 10000 --polydispersity
0.2 --phi 0.14 --packed --seed 1 -o pk.xyz`) is relaxed at φ = 0.14 for K FIRE steps on one
thread, read and written included on both sides, R times each.

    python python/benchmarks/cli_vs_python.py target/release/mwfoam pk.xyz [K] [R]

Run it on an otherwise idle machine: the ratio is only as good as the run-to-run spread,
which the script prints.
"""

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mwfoam


def main() -> None:
    cli, start = sys.argv[1], sys.argv[2]
    steps = int(sys.argv[3]) if len(sys.argv) > 3 else 400
    repeats = int(sys.argv[4]) if len(sys.argv) > 4 else 5
    out = Path(tempfile.mkdtemp())
    cli_s, py_s = [], []
    for rep in range(repeats):
        t = time.perf_counter()
        subprocess.run(
            [cli, "relax", start, "--phi", "0.14", "--max-iterations", str(steps),
             "--threads", "1", "-o", str(out / "cli.json")],
            check=True, capture_output=True)
        cli_s.append(time.perf_counter() - t)
        t = time.perf_counter()
        foam = mwfoam.read(start)
        foam.relax(phi=0.14, max_iterations=steps, threads=1)
        foam.write(out / "python.json")
        py_s.append(time.perf_counter() - t)
        print(f"run {rep}: cli {cli_s[-1]:.2f} s, python {py_s[-1]:.2f} s", flush=True)
    print(f"cli {min(cli_s):.2f}–{max(cli_s):.2f} s, python {min(py_s):.2f}–{max(py_s):.2f} s; "
          f"python / cli, best of {repeats}: {min(py_s) / min(cli_s):.4f}")


if __name__ == "__main__":
    main()
