"""Type stubs of mwfoam (the compiled core is mwfoam._mwfoam)."""

from os import PathLike
from typing import Dict, Optional, Tuple, Union, final

import numpy as np
import numpy.typing as npt

__version__: str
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

_Path = Union[str, PathLike[str]]
_Floats = npt.ArrayLike
_Table = Dict[str, np.ndarray]
"""A table: a dict of equal-length 1-D numpy arrays (``pandas.DataFrame(table)`` takes it)."""

@final
class Stop:
    """A stop token: set it (from another thread, a callback or a signal handler), or give
    it a wall time, and a running relaxation, packing, sweep or ensemble stops at its next
    iteration. Ctrl-C during such a call sets the token it was given. It stays set."""

    def __new__(cls, walltime: Optional[float] = None) -> "Stop":
        """``walltime``: seconds from now after which the token fires by itself."""
    def set(self) -> None:
        """Ask every call watching this token to stop at its next iteration."""
    def is_set(self) -> bool:
        """Whether the token fired (set, or past its wall time)."""
    @property
    def cause(self) -> Optional[str]:
        """Why it fired, as the study files record it (e.g. "stopped by SIGINT"), or None."""

@final
class Result:
    """The outcome of ``Foam.relax``: the solver's report and the observables reached."""

    converged: bool
    """All equilibrium conditions hold (eqs. 10, 11, 13 within the tolerance, F ≥ 0, eq. 17)."""
    stop: str
    """Why it stopped: converged, iteration_cap, validity_exceeded, non_finite, diverged,
    conditions_failed or interrupted."""
    reason: str
    """The library's sentence for ``stop``."""
    iterations: int
    """FIRE steps (or paper iterations)."""
    max_net_force: float
    """Largest net force |eq. 13| on a bubble, in γ."""
    energy_per_bubble: float
    """ε of eq. (18) per bubble, in units of 4π R0 γ."""
    z: float
    """Z = 2M/N."""
    z_nonrattler: float
    """Z without rattlers (bubbles with < 3 contacts, removed recursively)."""
    z_isostatic: float
    """Z_c = 4 (1 − 1/N') over the N' non-rattlers."""
    n_contacts: int
    n_rattlers: int
    contacts_added: int
    """Contacts of the final network absent from the starting one."""
    contacts_removed: int
    """Contacts of the starting network absent from the final one."""
    kept_start: bool
    """No iterate could be solved: the foam is the start, scaled to φ."""
    phi: float
    """Liquid fraction of the state."""
    scheme: str
    energies: npt.NDArray[np.float64]
    """(N,) energy ε_i of every bubble, eq. (18)."""
    net_forces: npt.NDArray[np.float64]
    """(N, 2) net force on every bubble, eq. (13)."""
    contact_numbers: npt.NDArray[np.int64]
    """(N,) contacts of every bubble."""
    rattlers: npt.NDArray[np.bool_]
    """(N,) whether each bubble is a rattler."""
    contacts: _Table
    """The contact table: i, j (i < j), shift_x, shift_y (image of j), force, x_ij, x_ji."""

@final
class Foam:
    """A foam: bubbles (centres, radii) in a periodic box, with their contact network.

    ``positions`` (N, 2), ``radii`` (N,), ``box`` (Lx, Ly), in units of R0. Checked as a file
    is (≥ 2 bubbles, finite positions, positive radii, every diameter below half the shorter
    side, no coincident centres); centres are wrapped into the box. No contacts until
    ``relax``."""

    def __new__(cls, positions: _Floats, radii: _Floats, box: Tuple[float, float]) -> "Foam": ...
    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """Bubble centres, (N, 2) (a copy)."""
    @property
    def radii(self) -> npt.NDArray[np.float64]:
        """Undeformed radii, (N,) (a copy)."""
    @property
    def box(self) -> Tuple[float, float]:
        """Box sides (Lx, Ly)."""
    @property
    def phi(self) -> float:
        """Liquid fraction φ = 1 − Σ π R_i² / (Lx Ly)."""
    @property
    def seed(self) -> Optional[int]:
        """The seed that generated the configuration, if known."""
    @property
    def contacts(self) -> _Table:
        """The contact table: i, j (i < j), shift_x, shift_y (image of j), force, x_ij, x_ji."""
    def net_forces(self) -> npt.NDArray[np.float64]:
        """Net force on every bubble, eq. (13), (N, 2)."""
    def __len__(self) -> int: ...
    def copy(self) -> "Foam":
        """An independent copy."""
    def __copy__(self) -> "Foam": ...
    def __deepcopy__(self, _memo: object) -> "Foam": ...
    def relax(
        self,
        phi: Optional[float] = None,
        scheme: Optional[str] = None,
        tolerance: Optional[float] = None,
        max_iterations: Optional[int] = None,
        threads: Optional[int] = None,
        stop: Optional[Stop] = None,
        fire_regions: Optional[int] = None,
    ) -> Result:
        """Relax in place to the Morse–Witten equilibrium, as ``mwfoam relax`` does.

        ``phi``: first rescale box and centres affinely to this liquid fraction. ``scheme``:
        "fire" (default), "newton", "lbfgs" or "paper". ``tolerance``: largest net force allowed (γ,
        default 1e-4). ``max_iterations``: default 200 000. ``fire_regions``: FIRE in regions
        of about that many bubbles, as ``--fire-regions`` (default 0: one region; the other
        functions take it too). ``threads``: default all cores.
        Not converging is a result, not an exception. The GIL is released; on Ctrl-C the
        relaxation stops at its next iteration, the foam keeps the iterate reached, and
        ``KeyboardInterrupt`` propagates with the interrupted ``Result`` as ``.result``.
        A set ``stop`` returns that ``Result`` instead. Bad arguments raise ``ValueError``."""
    def write(self, path: _Path) -> None:
        """Write the foam, chosen by the extension, atomically: ``.json`` the mwfoam state
        with the last relax's outcome (as ``mwfoam relax -o F.json``); ``.xyz``/``.extxyz``
        extended XYZ for ASE and OVITO (radius, bubble_energy, forces = net force, rattler,
        coordination; as ``mwfoam relax -o F.xyz``); ``.gsd`` HOOMD's GSD through the ``gsd``
        package (``pip install gsd``): a 2D box centred at the origin, diameters, the
        contacts as bonds with ``log/bonds/force``, ``x_ij``, ``x_ji`` and the per-bubble
        ``log/particles/bubble_energy``, ``net_force``, ``coordination``, ``rattler``, which
        OVITO reads as bond and particle properties (docs/formats.md, "GSD")."""

def read(path: _Path, box: Optional[Tuple[float, float]] = None) -> Foam:
    """Read ``.json`` (state: contacts kept), ``.xyz``/``.extxyz``, or plain ``x y r`` text
    (needs ``box``), as ``mwfoam relax`` reads its input. Reader warnings become Python
    warnings; errors name the file, line and value."""

def generate(
    n: int,
    polydispersity: float,
    phi: float,
    seed: int,
    packed: bool = False,
    aspect: float = 1.0,
    stop: Optional[Stop] = None,
    resume: Optional[Foam] = None,
) -> Foam:
    """Random foam as ``mwfoam generate``: log-normal radii of CV ``polydispersity`` (mean 1),
    liquid fraction ``phi``, box aspect Lx/Ly; deterministic for ``seed``. ``packed=True``: a
    soft-disk packing at φ (jammed start down to φ = 0.13; relax it at the same φ). A packing
    stopped by ``stop`` (``InterruptedError``) or Ctrl-C (``KeyboardInterrupt``) leaves the
    centres reached in the exception's ``foam`` (and its FIRE steps in ``soft_disk_steps``);
    ``resume=e.foam``, or ``read`` of an unfinished ``.xyz`` packing of the CLI, goes on from
    there (its radii and box must be those the other arguments draw, else ``ValueError``)."""

def sweep(
    start: Union[_Path, Foam],
    out: _Path,
    phi_from: float = 0.18,
    phi_to: float = 0.12,
    step: float = 0.001,
    scheme: Optional[str] = None,
    tolerance: Optional[float] = None,
    max_iterations: Optional[int] = None,
    threads: Optional[int] = None,
    stop: Optional[Stop] = None,
    box: Optional[Tuple[float, float]] = None,
    fire_regions: Optional[int] = None,
) -> _Table:
    """Sweep φ as ``mwfoam sweep`` does, into the directory ``out`` (sweep.json, sweep.csv,
    state_<phi>.json; resumed by the same call, also after an ``mwfoam sweep``). Returns the
    table of every finished step in the columns of sweep.csv (NaN in the measured columns of
    a step that reached no state). On ``stop`` the finished steps
    are returned; on Ctrl-C ``KeyboardInterrupt`` carries them as ``.table``."""

def ensemble(
    out: _Path,
    members: Optional[int] = None,
    n: Optional[int] = None,
    polydispersity: Optional[float] = None,
    seed: Optional[int] = None,
    phi_from: Optional[float] = None,
    phi_to: Optional[float] = None,
    step: Optional[float] = None,
    generate_at: Optional[float] = None,
    compress_step: Optional[float] = None,
    snapshot: Optional[float] = None,
    scheme: Optional[str] = None,
    tolerance: Optional[float] = None,
    max_iterations: Optional[int] = None,
    shard: Optional[Tuple[int, int]] = None,
    threads: Optional[int] = None,
    stop: Optional[Stop] = None,
    fire_regions: Optional[int] = None,
) -> _Table:
    """Run (or resume) an ensemble as ``mwfoam ensemble`` does, into ``out``; None takes the
    library's default (the paper's: 1000 × 100 bubbles, CV 0.21, seed 1, generated at 0.25,
    compressed by 0.01 to 0.18, swept to 0.12 by 0.001, snapshot 0.13). ``shard=(i, m)`` runs
    the members k ≡ i mod m. Returns the rows of every complete member of the shard:
    ``member``, ``seed``, then the columns of sweep.csv. Failed members raise RuntimeError
    (with ``.table``); on ``stop`` the complete members are returned."""

def hexagonal(
    out: Optional[_Path] = None,
    cols: int = 6,
    rows: int = 6,
    step: float = 0.001,
    to: float = 0.03,
    scheme: Optional[str] = None,
    tolerance: Optional[float] = None,
    max_iterations: Optional[int] = None,
    threads: Optional[int] = None,
    stop: Optional[Stop] = None,
    fire_regions: Optional[int] = None,
) -> _Table:
    """The hexagonal foam of Figure 6a as ``mwfoam hexagonal`` runs it: a ``cols`` × ``rows``
    lattice stepped down from the wet limit by ``step`` in Δφ up to ``to``, against the
    analytic Morse–Witten solution, Princen and eq. (20). Returns the table in the columns
    of hexagonal.csv (NaN where the CSV is blank: no equilibrium, or no analytic root past
    Δφ ≈ 0.02937); with ``out`` also writes the command line's files there. On ``stop``
    RuntimeError, on Ctrl-C KeyboardInterrupt, with nothing written."""
