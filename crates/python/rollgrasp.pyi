"""rollgrasp: grasping curved objects through rolling (Jia), from Python.

Shapes addressed by arc length, the localization of two fingers from their tactile readings
and rotations, scenes and their simulation, and the whole procedure, with numpy arrays in and
out. Every error is a subclass of ``RollgraspError`` carrying the library's message (the text
the command line prints) and a stable ``code``.

Samples arrays are float64 arrays of shape ``(n, 5)``, rows ``t, u, u_bar, theta,
theta_bar`` (time, tactile reading on finger 1 and finger 2, rotation of finger 1 and finger
2 since the first sample), or ``(n, 7)`` with the measured finger offset ``offset_x,
offset_y`` (finger 2's frame origin in finger 1's frame); a sample without an offset has NaN
in both offset columns.
"""

from os import PathLike
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union, final, overload

import numpy as np
import numpy.typing as npt

__version__: str

_FloatArray = npt.NDArray[np.float64]
_Positions = Union[float, _FloatArray, Sequence[float]]
_StrPath = Union[str, "PathLike[str]"]

class RollgraspError(Exception):
    """The base of every error rollgrasp raises; ``str(e)`` is the library's message."""

    code: str
    """The error's stable machine-readable code (e.g. ``invalid_shape``, ``parse``)."""

class InputError(RollgraspError, ValueError):
    """An argument is unusable: wrong shape or dtype, a value that is not finite, an unknown
    name."""

class GeometryError(RollgraspError):
    """A shape cannot be built or queried."""

class LocalizationError(RollgraspError):
    """The fingers cannot be localized from these samples."""

class SimError(RollgraspError):
    """A scene or data file cannot be read or is invalid, or its motion cannot be carried
    out."""

class ProcedureError(RollgraspError):
    """A stage of the whole procedure failed; ``code`` names the stage."""

class KinematicsError(SimError, ProcedureError):
    """A simulated motion cannot be carried out: a contact lost, a collision, a motion too
    fast to follow (the kinematics layer's KinematicsError). Also a SimError and a
    ProcedureError."""

class ControlError(ProcedureError):
    """No grasp can be planned, a control law refuses its input, or the grasp check cannot be
    evaluated (the control layer's ControlError). Also a ProcedureError."""

class Shape:
    """A closed, counter-clockwise curve addressed by arc-length position ``s`` (periodic
    with the perimeter). The base of ``Disk``, ``Ellipse`` and ``ClosedSpline``.

    The queries take one position (and return a float, or a ``(2,)`` array for ``point``) or
    an array of positions (and return an array of the same shape, with a last axis of 2 for
    ``point``). _Positions must be finite; a numpy array must have dtype float64.
    """

    @property
    def perimeter(self) -> float:
        """The perimeter ``L``."""
    @property
    def is_convex(self) -> bool:
        """Whether the curvature is nowhere negative."""
    @property
    def curvature_range(self) -> Tuple[float, float]:
        """The smallest and largest curvature along the curve."""
    def point(self, s: _Positions) -> _FloatArray:
        """The point at each position: shape ``s.shape + (2,)``."""
    @overload
    def tangent_angle(self, s: float) -> float:
        """The lifted tangent angle ``phi(s)``, with ``phi(s + L) = phi(s) + 2 pi``."""
    @overload
    def tangent_angle(self, s: Union[_FloatArray, Sequence[float]]) -> _FloatArray: ...
    @overload
    def curvature(self, s: float) -> float:
        """The signed curvature (positive where convex)."""
    @overload
    def curvature(self, s: Union[_FloatArray, Sequence[float]]) -> _FloatArray: ...
    def total_curvature(self, s0: _Positions, s1: _Positions) -> Union[float, _FloatArray]:
        """``Phi(s0, s1) = phi(s1) - phi(s0)``, laps counted; ``s0`` and ``s1`` have one shape
        or one of them is a number."""
    def antipodal_pairs(self) -> _FloatArray:
        """Every antipodal pair as a ``(k, 3)`` array of rows ``s, s_bar, width``. Raises
        ``GeometryError`` for a disk (a continuum of pairs)."""

@final
class Disk(Shape):
    """A disk of radius ``radius`` (finite, positive); raises ``GeometryError`` otherwise."""

    def __new__(cls, radius: float) -> "Disk": ...
    @property
    def radius(self) -> float: ...

@final
class Ellipse(Shape):
    """An ellipse with semi-axes ``a`` (along x) and ``b`` (along y)."""

    def __new__(cls, a: float, b: float) -> "Ellipse": ...
    @property
    def axes(self) -> Tuple[float, float]: ...

@final
class ClosedSpline(Shape):
    """A periodic cubic spline through ``points``, an ``(n, 2)`` float64 array of at least
    three distinct points in counter-clockwise order."""

    def __new__(cls, points: Union[_FloatArray, Sequence[Sequence[float]]]) -> "ClosedSpline": ...
    @property
    def points(self) -> _FloatArray: ...

@final
class Localization:
    """The result of ``localize``."""

    @property
    def s0(self) -> float:
        """Finger 1's contact on the object at the first sample, in ``[0, L)``."""
    @property
    def s0_bar(self) -> float:
        """Finger 2's contact on the object at the first sample, in ``[0, L)``."""
    @property
    def cost(self) -> float:
        """The cost ``sum r_i^2`` (equation 12; the fused cost with ``fused``)."""
    @property
    def perimeter(self) -> float: ...
    @property
    def std(self) -> Optional[Tuple[float, float]]:
        """1-sigma of ``(s0, s0_bar)``; ``None`` when the problem is singular there."""
    @property
    def covariance(self) -> Optional[List[List[float]]]:
        """The 2 x 2 covariance behind ``std``."""
    @property
    def solutions(self) -> List[Tuple[float, float, float]]:
        """Every distinct local minimum found, best first, as ``(s0, s0_bar, cost)``."""
    @property
    def equivalent(self) -> int:
        """How many of the first ``solutions`` fit the data as well as the best."""
    @property
    def equivalents(self) -> List[Tuple[float, float, float]]:
        """The first ``equivalent`` solutions: every equally good answer."""
    @property
    def warnings(self) -> List[str]:
        """The warnings, as the command line prints them."""
    @property
    def strategy(self) -> str:
        """``single``, ``multi``, ``global`` or ``fused``."""
    @property
    def grid_size(self) -> Optional[int]:
        """The global search's grid side, when a grid ran."""
    @property
    def certified(self) -> bool:
        """Whether the global search's branch and bound proved that no placement fits better
        than the answer (``global``, certificate ``optimal``); ``False`` for ``fused``,
        ``single`` and ``multi``."""
    @property
    def certificate(self) -> dict[str, Any] | None:
        """What the branch and bound proved: ``best_cost``, ``cells``, ``complete`` (the
        equally good answers are all there are), ``lower_bound`` (the least cost away from
        the answers; ``None`` when no cell was pruned), ``optimal`` (it reaches the best
        cost), ``searched``, ``threshold``; ``None`` for the strategies other than
        ``global``."""
    @property
    def residual_variance(self) -> float: ...

def localize(
    object: Shape,
    finger: Shape,
    finger_bar: Shape,
    samples: Union[_FloatArray, Sequence[Sequence[float]]],
    *,
    strategy: Optional[str] = None,
    noise_u: Optional[float] = None,
    noise_theta: Optional[float] = None,
    noise_offset: Optional[float] = None,
    starts: int = 20,
    seed: int = 0,
    guess: Optional[Tuple[float, float]] = None,
) -> Localization:
    """Where the fingers touched the object at the first sample (equations 11 and 12), from
    the samples and the shapes alone.

    ``strategy``: ``single`` (Levenberg-Marquardt from ``guess``, or a random guess from
    ``seed``), ``multi`` (the best of ``starts`` seeded random guesses), ``global`` (a grid
    search that cannot miss the answer's basin) or ``fused`` (``global`` with the finger
    offsets, which every sample must then have); ``None`` chooses as the command line does:
    ``fused`` when every sample has an offset, else ``global``. ``noise_u``,
    ``noise_theta``, ``noise_offset``: the readings' 1-sigma, for the uncertainty (``None``
    or 0: estimated from the residuals). The GIL is released during the search.

    Raises ``InputError`` for a samples array of the wrong shape or dtype or with a value
    that is not finite, or an unknown strategy; ``LocalizationError`` when the library
    refuses the samples (too few, time not increasing, a disk object, ...).
    """

@final
class OnlineUpdate:
    """What one ``OnlineLocalizer.update`` found."""

    samples: int
    s0: Optional[float]
    s0_bar: Optional[float]
    std: Optional[Tuple[float, float]]
    cost: Optional[float]
    alternatives: Optional[int]
    """Distinct grasps that fit as well (1 = unique)."""
    fused: bool
    certain: bool
    """Unique, and both 1-sigma below the tolerance."""
    global_search: bool

@final
class OnlineLocalizer:
    """Samples one at a time while the fingers roll; after each, where the fingers started
    and whether the answer is certain (unique and precise to ``tolerance``).

    ``strategy`` is ``global`` or ``fused`` (with the offsets once every sample so far has
    one).
    """

    def __new__(
        cls,
        object: Shape,
        finger: Shape,
        finger_bar: Shape,
        *,
        tolerance: float = 0.01,
        strategy: str = "fused",
        noise_u: Optional[float] = None,
        noise_theta: Optional[float] = None,
        noise_offset: Optional[float] = None,
        recheck_every: int = 10,
        min_samples: int = 5,
    ) -> "OnlineLocalizer": ...
    def update(self, sample: Union[_FloatArray, Sequence[float]]) -> OnlineUpdate:
        """Adds one sample (5 or 7 numbers, a row of a samples array). A refused sample
        (``InputError``, ``LocalizationError``) is not kept."""
    @property
    def samples(self) -> _FloatArray: ...
    @property
    def symmetry(self) -> int: ...

@final
class Scene:
    """A scene file's content: shapes, contacts at ``t = 0``, motion, sensing, grasp."""

    @staticmethod
    def from_ron(text: str, origin: str = "scene") -> "Scene":
        """Parses RON text (syntax and types only; ``check`` checks the values). ``origin``
        names the text in messages. Raises ``SimError``."""
    def to_ron(self) -> str:
        """The RON text of a scene file."""
    def check(self) -> None:
        """Checks every value; raises ``SimError`` naming the field at fault."""
    @property
    def name(self) -> str: ...
    @property
    def origin(self) -> str: ...
    @property
    def object(self) -> Shape: ...
    @property
    def finger(self) -> Shape: ...
    @property
    def finger_bar(self) -> Shape: ...
    @property
    def initial(self) -> Tuple[float, float]:
        """The true contacts ``(s, s_bar)`` at ``t = 0``."""

def load_scene(path: _StrPath) -> Scene:
    """Reads and parses a scene file; raises ``SimError`` naming the file, line and column."""

def save_scene(scene: Scene, path: _StrPath) -> None:
    """Writes a scene file (the command line reads it)."""

def load_measurements(path: _StrPath) -> _FloatArray:
    """Reads a measurements file (as the command line's ``simulate`` writes it) as a samples
    array."""

def save_measurements(path: _StrPath, samples: Union[_FloatArray, Sequence[Sequence[float]]]) -> None:
    """Writes a samples array as a measurements file (the command line reads it)."""

def simulate(scene: Scene) -> Dict[str, Any]:
    """Simulates the scene's sensing phase. Returns ``{"measurements": {"t", "u", "u_bar",
    "theta", "theta_bar"[, "offset"]}, "truth": {"perimeter", "t", "u", "u_bar", "s",
    "s_bar", "theta", "theta_bar", "theta_object"}, "samples": samples array, "warnings":
    [str]}`` with float64 arrays (``offset`` of shape ``(n, 2)``)."""

def run(
    scene: Scene,
    *,
    strategy: Optional[str] = None,
    controller: Optional[str] = None,
    compare_control: bool = False,
    stop_when_certain: Optional[float] = None,
) -> Dict[str, Any]:
    """Runs the whole procedure (sense, localize, plan, roll under control, check the grasp)
    and returns the ``localization``, ``plan`` and ``grasp`` parts of the command line's
    ``report.json`` with its keys, and its ``perimeter`` and ``scene``. ``controller`` is
    ``"feedback"`` or ``"open-loop"`` (default: the scene's, else feedback), as the command
    line's ``--controller``. Raises ``KinematicsError`` for a motion that cannot be carried
    out, ``ControlError`` for a grasp that cannot be planned or controlled, ``SimError`` for
    an invalid scene, ``ProcedureError`` for another stage (``code`` names it)."""

def _rust_localize_seconds(
    object: Shape,
    finger: Shape,
    finger_bar: Shape,
    samples: _FloatArray,
    repeats: int,
    *,
    strategy: Optional[str] = None,
) -> float:
    """For ``bench/overhead.py``: the mean seconds of ``repeats`` calls of the localization
    that ``localize(..., strategy=strategy)`` makes, timed in Rust with the inputs converted
    once."""
