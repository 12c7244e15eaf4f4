"""mwfoam: equilibrium structure of wet 2D foams and emulsions by the Morse–Witten theory.

A thin layer over the mwfoam Rust engine (Dunne, Winkelmann, Weaire, Hutzler, Phil. Mag.
2019): every computation is the crate's; arrays come in and go out as numpy arrays. Units:
line tension γ = 1, lengths in the mean radius R0, forces in γ; liquid fraction
φ = 1 − Σ π R_i² / (Lx Ly).

    import mwfoam
    foam = mwfoam.generate(n=100, polydispersity=0.2, phi=0.18, seed=1)
    result = foam.relax(phi=0.15)
    print(result.converged, result.energy_per_bubble, result.z)
    foam.write("relaxed.json")   # or .xyz (ASE, OVITO), .gsd (HOOMD, OVITO: contacts as bonds)

`sweep`, `ensemble` and `hexagonal` run the command line's studies (same files, same resume) and
return their tables as dicts of numpy arrays (`pandas.DataFrame(table)`). Every long call
releases the GIL; Ctrl-C (or a set `Stop`) ends it cleanly at its next iteration. Errors are exceptions carrying the library's message: `ValueError` for bad
input, `OSError` and its subclasses for files.
"""

from ._mwfoam import (
    Foam,
    Result,
    Stop,
    __version__,
    ensemble,
    generate,
    hexagonal,
    read,
    sweep,
)

__all__ = [
    "Foam",
    "Result",
    "Stop",
    "ensemble",
    "generate",
    "hexagonal",
    "read",
    "sweep",
    "__version__",
]
