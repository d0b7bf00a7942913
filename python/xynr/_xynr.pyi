"""Type stubs of the extension module xynr._xynr (the classes xynr re-exports)."""

from os import PathLike
from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]
Impl = Literal["auto", "generated", "generic"]

SHIPPED: List[int]
SWEEP_OUTPUTS: List[str]

class XynrError(Exception):
    """Base class of every error xynr raises; the message names the field and a fix."""

class InputError(XynrError):
    """Bad input: a scenario's shape or a field's value, robot data, an array's shape or finiteness."""

class SingularityError(XynrError):
    """A vanishing LRAP acceleration, orthogonal links, or an unreachable or singular base."""

class LimitError(XynrError):
    """The nominal plan breaks a [plan.limits] bound, or the plan optimiser finds no plan that meets them."""

class SimulationError(XynrError):
    """A run stopped early or failed its self-check (Run.raise_for_status), or an integrator failed."""

class NumericalError(XynrError):
    """Overflow, or a matrix that should be positive definite was not."""

class FileError(XynrError):
    """A file could not be read or written."""

class InternalError(XynrError):
    """A bug in xynr (a Rust panic caught before it reached Python, or a lock an earlier panic poisoned)."""

class Robot:
    """A validated XYnR passive chain with its flat maps (generated module where shipped)."""

    def __init__(self, links: Sequence[Dict[str, float]], gravity: float = 0.0, impl: Impl = "auto") -> None: ...
    @staticmethod
    def paper(gravity: float = 0.0, impl: Impl = "auto") -> Robot: ...
    @property
    def n(self) -> int: ...
    @property
    def gravity(self) -> float: ...
    @property
    def impl(self) -> Literal["generated", "generic"]: ...
    @property
    def l(self) -> Array: ...
    @property
    def lam(self) -> Array: ...
    @property
    def links(self) -> List[Dict[str, float]]: ...
    def flat_map(self, jet: ArrayLike, sigma: Optional[Sequence[float]] = None) -> Dict[str, Array]:
        """CP_n jets (..., 2, 2n+3) -> dict: state, q, qd, a, base_acc, frame_acc, thdd, zeta, xi, lrap."""
    def state_to_flat(self, state: ArrayLike) -> Array:
        """Extended states (..., 4n+4) -> CP_n jets (..., 2, 2n+2)."""
    def controller(self, state: ArrayLike, u: ArrayLike) -> Dict[str, Array]:
        """States (..., 4n+4) and inputs (..., 2) -> dict: a, frame_acc, zeta_dot."""

class Check:
    """The plan's feasibility, margins and rounding floor (what `xynr check` prints)."""

    feasible: bool
    reason: Optional[str]
    duration: Optional[float]
    degree: Optional[int]
    min_lrap: List[Tuple[float, float]]
    min_cos: List[Tuple[float, float]]
    samples: int
    limits: List[Dict[str, Any]]
    shortest: Optional[Dict[str, Any]]
    rounding_floor: Optional[Dict[str, Any]]
    rounding_floor_error: Optional[str]
    poles: Optional[List[float]]
    cp_tol: Optional[float]
    auto: List[str]

class Plan:
    """A feasible rest-to-rest plan of CP_n."""

    @property
    def duration(self) -> float: ...
    @property
    def n(self) -> int: ...
    @property
    def degree(self) -> int: ...
    @property
    def sigma(self) -> List[float]: ...
    def sample(self, t: ArrayLike) -> Dict[str, Array]:
        """Times -> dict: t, cp, q, qd, a, zeta, lrap, force, tau."""

class WholeRobot:
    """A scenario's whole robot (arm with its inertia and passive chain), coordinates
    (q1, q2, theta_1..theta_n)."""

    def __init__(self, scenario: Scenario) -> None: ...
    @property
    def n(self) -> int: ...
    @property
    def kind(self) -> str: ...
    @property
    def has_arm_masses(self) -> bool: ...
    def mass_matrix(self, q: ArrayLike, theta: ArrayLike) -> Array: ...
    def bias(self, q: ArrayLike, qd: ArrayLike, theta: ArrayLike, theta_dot: ArrayLike) -> Array: ...
    def torques(
        self, q: ArrayLike, qd: ArrayLike, theta: ArrayLike, theta_dot: ArrayLike, a: ArrayLike
    ) -> Tuple[float, float]: ...
    def mjcf(self, hinge_offset: float = 0.0) -> str: ...
    def urdf(self, hinge_offset: float = 0.0) -> str: ...

class Tracker:
    """The on-board tracker of a scenario with the arm's masses, stepped every `period` s from
    the measured joints (q1, q2, theta_1..theta_n); each step returns the joint torques."""

    def __init__(self, scenario: Scenario, period: float = 0.001) -> None: ...
    @property
    def n(self) -> int: ...
    @property
    def period(self) -> float: ...
    @property
    def duration(self) -> float: ...
    def step(self, t: float, q: ArrayLike, qd: ArrayLike) -> List[float]: ...
    @property
    def command(self) -> List[float]: ...
    @property
    def cp_error(self) -> List[float]: ...
    @property
    def force(self) -> List[float]: ...
    @property
    def faults(self) -> int: ...
    @property
    def last_fault(self) -> Optional[str]: ...
    def start(self) -> Tuple[List[float], List[float]]: ...
    def sampled_run(
        self, hinge_offset: float = 0.0, hold: Literal["acceleration", "torque"] = "acceleration"
    ) -> Dict[str, Array]:
        """xynr's own sampled run at this period, holding the command a ("acceleration") or the
        tracker's joint torques on the whole robot ("torque"): t, cp_error (|CP_ref - CP|)."""

class Run:
    """A closed-loop run on the independent plant."""

    csv: str
    @property
    def status(self) -> Literal["ok", "inaccurate", "stopped"]: ...
    @property
    def name(self) -> str: ...
    @property
    def residual(self) -> float: ...
    @property
    def deviation(self) -> Optional[Dict[str, float]]: ...
    @property
    def max_error(self) -> float: ...
    @property
    def final_error(self) -> float: ...
    @property
    def initial_error(self) -> float: ...
    @property
    def peak_a(self) -> float: ...
    @property
    def min_lrap(self) -> List[float]: ...
    @property
    def stopped(self) -> Optional[Tuple[float, str]]: ...
    @property
    def hint(self) -> Optional[str]: ...
    @property
    def names(self) -> List[str]: ...
    @property
    def columns(self) -> Dict[str, Array]: ...
    def __getitem__(self, name: str) -> Array: ...
    def raise_for_status(self) -> None:
        """Raise SimulationError unless the status is "ok"."""
    def __len__(self) -> int: ...

class Robust:
    """The robustness sweep's trial table and scores."""

    csv: str
    @property
    def trials(self) -> Dict[str, np.ndarray]: ...
    @property
    def scores(self) -> List[Dict[str, Any]]: ...
    @property
    def overall(self) -> float: ...
    def __len__(self) -> int: ...

class Scenario:
    """A validated scenario file."""

    @staticmethod
    def from_file(path: Union[str, PathLike]) -> Scenario: ...
    @staticmethod
    def from_toml(text: str, name: str = "<string>") -> Scenario: ...
    def replace(self, overrides: Optional[Dict[str, Any]] = None, **kwargs: Any) -> Scenario: ...
    def to_toml(self) -> str: ...
    @property
    def name(self) -> str: ...
    @property
    def n(self) -> int: ...
    @property
    def duration(self) -> Optional[float]: ...
    @property
    def poles(self) -> Optional[List[float]]: ...
    @property
    def dt(self) -> float: ...
    @property
    def on_path(self) -> bool: ...
    @property
    def robot(self) -> Robot: ...
    def check(self) -> Check: ...
    def plan(self) -> Plan: ...
    def run(self, impl: Impl = "auto") -> Run: ...
    def robust(self, quick: bool = True, seed: int = 1, threads: int = 0) -> Robust: ...

def sweep_points(
    scenario: Scenario,
    vary: Dict[str, Any],
    robust: bool = False,
    quick: bool = True,
    seed: int = 1,
    max_points: int = 10000,
) -> Tuple[str, str, str, List[str], List[Tuple[int, List[Any], str]]]: ...
def sweep_run(
    file: str, text: str, robust: bool = False, quick: bool = True, seed: int = 1
) -> Tuple[str, List[float], str]: ...
def sweep_csv(title: str, header: str, rows: List[Tuple[int, List[Any], str, List[float], str]]) -> str: ...
