"""Static-stance checker in MuJoCo: does a rigid body on k frictional point contacts stand still?

An independent truth for the feasible CoM regions (tests only): one rigid body of the given mass,
its centre of mass at ``com``, rests on k small spheres rigidly attached to it; the lowest point of
sphere i touches a small static box whose top face passes through contact i's position with the
contact's normal. Each sphere collides only with its own patch (explicit contact pairs) with
Coulomb friction ``mu_i`` (tangential only, condim 3). Gravity is ``-z`` at 9.81 m/s^2. The body
starts at rest, in contact, with no penetration; it is simulated for a fixed horizon and it
*stood* when its CoM moved less than ``displacement_tol`` and it turned less than ``rotation_tol``.

Contact settings (why: docs/physics.md): elliptic friction cones, a 0.25 ms time step, a contact
time constant of 20 time steps, impratio 100 and noslip iterations, so that static friction holds
what Coulomb's law says it holds, and nothing more.

``mujoco`` is a test dependency: it is imported inside the functions, never at module import.
Frame: world, z up; units: SI (metres, kilograms, seconds, radians).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import ModuleType

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stability import GRAVITY, Contact, as_contacts
from stability.errors import InputError

FloatArray = NDArray[np.float64]


TIMESTEP = 2.5e-4  #: s
TIME_CONSTANT = 20 * TIMESTEP  #: s, contact solref time constant (>= 20 time steps)
IMPRATIO = 100.0  #: friction-to-normal impedance ratio (elliptic cones)
NOSLIP_ITERATIONS = 20
SPHERE_RADIUS = 0.004  #: m, foot spheres
PATCH_HALF_SIZE = 0.05  #: m, half side of each square terrain patch
PATCH_HALF_THICKNESS = 0.005  #: m
INITIAL_PENETRATION = 1e-6  #: m, about the static sink of the soft contacts

DEFAULT_DURATION = 0.6  #: s of simulated time
DEFAULT_DISPLACEMENT_TOL = 2e-3  #: m, see docs/physics.md for the justification
DEFAULT_ROTATION_TOL = 0.01  #: rad (0.57 deg)


@dataclass(frozen=True)
class PhysicsResult:
    """Outcome of one static-stance simulation.

    Attributes:
        stood: the CoM stayed within ``displacement_tol`` of its start and the body turned less
            than ``rotation_tol`` over the whole horizon.
        displacement: largest distance (m) of the CoM from its initial position over the
            simulated time.
        rotation: largest rotation angle (rad) of the body from its initial orientation.
        fall_time: first time (s) at which a tolerance was exceeded, ``None`` when it stood.
        simulated: simulated time (s); shorter than ``duration`` when the run stopped at a fall.
        sink: CoM drop (m) from start to end; for a body that stood, the change of the soft
            contacts' penetration from its initial 1 um (a fraction of a micrometre).
        max_slip: largest tangential displacement (m) of a foot's lowest point from its start,
            over the samples at which that foot was within a sphere radius of its patch plane
            (a sliding foot; a foot that tipped off or fell off its patch no longer counts).
    """

    stood: bool
    displacement: float
    rotation: float
    fall_time: float | None
    simulated: float
    sink: float
    max_slip: float


def stance_model_xml(
    contacts: Sequence[Contact],
    com: ArrayLike,
    mass: float,
    inertia: ArrayLike | None = None,
    sphere_radius: float = SPHERE_RADIUS,
    timestep: float = TIMESTEP,
    time_constant: float = TIME_CONSTANT,
    impratio: float = IMPRATIO,
    noslip_iterations: int = NOSLIP_ITERATIONS,
) -> str:
    """The MJCF text of the stance model (see the module docstring); for inspection and tests."""
    cs, c, m, inertia_v = _validate(contacts, com, mass, inertia)
    if not (sphere_radius > 0 and np.isfinite(sphere_radius)):
        raise InputError(f"sphere_radius must be > 0, got {sphere_radius!r}")
    if not (timestep > 0 and np.isfinite(timestep)):
        raise InputError(f"timestep must be > 0, got {timestep!r}")
    if not (time_constant >= 2 * timestep):
        raise InputError(
            f"time_constant must be >= 2 timesteps ({2 * timestep} s), got {time_constant!r}"
        )
    if not (impratio >= 1):
        raise InputError(f"impratio must be >= 1, got {impratio!r}")
    if noslip_iterations < 0:
        raise InputError(f"noslip_iterations must be >= 0, got {noslip_iterations!r}")

    def vec(v: ArrayLike) -> str:
        return " ".join(f"{x:.17g}" for x in np.asarray(v, dtype=float))

    patches = []
    spheres = []
    pairs = []
    for i, ct in enumerate(cs):
        s, t = ct.tangents()
        centre = ct.position - PATCH_HALF_THICKNESS * ct.normal
        patches.append(
            f'<geom name="patch{i}" type="box" pos="{vec(centre)}" xyaxes="{vec(s)} {vec(t)}" '
            f'size="{PATCH_HALF_SIZE} {PATCH_HALF_SIZE} {PATCH_HALF_THICKNESS}" '
            'contype="0" conaffinity="0"/>'
        )
        # Lowest point INITIAL_PENETRATION below the patch surface: in contact from the first
        # step (MuJoCo drops contacts at exactly zero distance) without an impact transient.
        local = ct.position + (sphere_radius - INITIAL_PENETRATION) * ct.normal - c
        spheres.append(
            f'<geom name="foot{i}" type="sphere" size="{sphere_radius}" pos="{vec(local)}" '
            'contype="0" conaffinity="0" mass="0"/>'
        )
        pairs.append(
            f'<pair geom1="foot{i}" geom2="patch{i}" condim="3" '
            f'friction="{ct.mu:.17g} {ct.mu:.17g} 0 0 0" '
            f'solref="{time_constant:.17g} 1" solimp="0.99 0.99 0.001 0.5 2" margin="0"/>'
        )
    nl = "\n      "
    return f"""<mujoco model="stance">
  <option timestep="{timestep:.17g}" gravity="0 0 {-GRAVITY}" cone="elliptic"
          impratio="{impratio:.17g}" noslip_iterations="{int(noslip_iterations)}"
          solver="Newton" iterations="100" tolerance="1e-12" integrator="Euler">
    <flag warmstart="enable"/>
  </option>
  <worldbody>
      {nl.join(patches)}
    <body name="robot" pos="{vec(c)}">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="{m:.17g}" diaginertia="{vec(inertia_v)}"/>
      {nl.join(spheres)}
    </body>
  </worldbody>
  <contact>
    {nl.join(pairs)}
  </contact>
</mujoco>
"""


def stance_stands(
    contacts: Sequence[Contact],
    com: ArrayLike,
    mass: float,
    duration: float = DEFAULT_DURATION,
    displacement_tol: float = DEFAULT_DISPLACEMENT_TOL,
    rotation_tol: float = DEFAULT_ROTATION_TOL,
    inertia: ArrayLike | None = None,
    stop_on_fall: bool = True,
    **model_options: float,
) -> PhysicsResult:
    """Simulate a rigid body resting on the contacts and report whether it stood still.

    Args:
        contacts: k >= 1 ``stability.Contact`` (positions in metres, world frame; unit normals out
            of the terrain; Coulomb ``mu``), or anything ``stability.as_contacts`` accepts.
        com: the body's centre of mass, world frame, metres, shape (3,).
        mass: kilograms, > 0.
        duration: simulated time (s) over which the body must stay still.
        displacement_tol: metres; the CoM must stay this close to its start.
        rotation_tol: radians; the body must turn less than this.
        inertia: principal moments (kg m^2) about the CoM, axes along the world axes; default:
            a solid box spanning the contacts horizontally and the CoM height above the lowest
            contact vertically (what a legged robot's body roughly looks like).
        stop_on_fall: stop the simulation as soon as a tolerance is exceeded (faster; the
            reported displacement and rotation are then those at the fall time).
        **model_options: ``sphere_radius``, ``timestep``, ``time_constant``, ``impratio``,
            ``noslip_iterations`` (see ``stance_model_xml``).

    Returns:
        A ``PhysicsResult``.
    """
    mujoco = _mujoco()
    if not (duration > 0 and np.isfinite(duration)):
        raise InputError(f"duration must be > 0 seconds, got {duration!r}")
    if not (displacement_tol > 0):
        raise InputError(f"displacement_tol must be > 0, got {displacement_tol!r}")
    if not (rotation_tol > 0):
        raise InputError(f"rotation_tol must be > 0, got {rotation_tol!r}")
    unknown = set(model_options) - {
        "sphere_radius",
        "timestep",
        "time_constant",
        "impratio",
        "noslip_iterations",
    }
    if unknown:
        raise InputError(f"unknown model option(s): {', '.join(sorted(unknown))}")
    cs = as_contacts(contacts)
    xml = stance_model_xml(cs, com, mass, inertia, **model_options)  # type: ignore[arg-type]
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    c0 = data.qpos[:3].copy()
    foot_ids = [model.geom(f"foot{i}").id for i in range(len(cs))]
    r = float(model.geom_size[foot_ids[0], 0])
    normals = np.array([ct.normal for ct in cs])
    feet0 = data.geom_xpos[foot_ids] - r * normals

    steps = int(np.ceil(duration / model.opt.timestep))
    check_every = max(1, round(2e-3 / model.opt.timestep))  # sample every 2 ms
    max_disp = 0.0
    max_rot = 0.0
    max_slip = 0.0
    fall_time: float | None = None
    quat0_inv = np.array([1.0, 0.0, 0.0, 0.0])  # body starts with the identity orientation
    rel = np.zeros(4)
    done = 0
    while done < steps:
        n = min(check_every, steps - done)
        mujoco.mj_step(model, data, nstep=n)
        done += n
        disp = float(np.linalg.norm(data.qpos[:3] - c0))
        mujoco.mju_mulQuat(rel, quat0_inv, data.qpos[3:7])
        rot = 2.0 * float(np.arctan2(np.linalg.norm(rel[1:]), abs(rel[0])))
        max_disp = max(max_disp, disp)
        max_rot = max(max_rot, rot)
        max_slip = max(max_slip, _slip(data.geom_xpos[foot_ids] - r * normals - feet0, normals, r))
        if fall_time is None and (disp > displacement_tol or rot > rotation_tol):
            fall_time = float(data.time)
            if stop_on_fall:
                break
    return PhysicsResult(
        stood=fall_time is None,
        displacement=max_disp,
        rotation=max_rot,
        fall_time=fall_time,
        simulated=float(data.time),
        sink=float(c0[2] - data.qpos[2]),
        max_slip=max_slip,
    )


def _slip(moves: FloatArray, normals: FloatArray, radius: float) -> float:
    """Largest tangential move (m) among the feet still within ``radius`` of their patch plane."""
    along = np.einsum("ij,ij->i", moves, normals)
    tangential = np.linalg.norm(moves - along[:, None] * normals, axis=1)
    on_patch = np.abs(along) < radius
    return float(tangential[on_patch].max()) if np.any(on_patch) else 0.0


def find_fall_threshold(
    stands: Callable[[float], bool],
    lo: float,
    hi: float,
    tol: float,
    max_iter: int = 40,
) -> float:
    """Bisection on a scalar parameter: ``stands(lo)`` must be True and ``stands(hi)`` False.

    Returns the parameter (to within ``tol``) at which the stance stops standing, for example
    the slope angle for a given mu, or the distance a CoM travels outwards before the body falls.
    Raises ``ValueError`` when the bracket is not one.
    """
    if not (tol > 0):
        raise InputError(f"tol must be > 0, got {tol!r}")
    if not stands(lo):
        raise InputError(f"lo={lo!r} does not stand: not a bracket")
    if stands(hi):
        raise InputError(f"hi={hi!r} stands: not a bracket")
    for _ in range(max_iter):
        if abs(hi - lo) <= tol:
            break
        mid = 0.5 * (lo + hi)
        if stands(mid):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def com_fall_distance(
    contacts: Sequence[Contact],
    com: ArrayLike,
    direction: ArrayLike,
    mass: float,
    max_distance: float,
    tol: float = 1e-3,
    **options: float,
) -> float:
    """How far (m) the CoM can move from ``com`` along the horizontal ``direction`` and still stand.

    ``com`` must stand and ``com + max_distance * direction`` must not; bisection to ``tol``.
    ``options`` go to ``stance_stands``.
    """
    c = np.asarray(com, dtype=float).reshape(3)
    d = np.array(direction, dtype=float).reshape(-1)
    if d.shape == (2,):
        d = np.array([d[0], d[1], 0.0])
    if d.shape != (3,) or abs(d[2]) > 0 or not np.linalg.norm(d) > 0:
        raise InputError(f"direction must be a nonzero horizontal vector, got {direction!r}")
    d = d / np.linalg.norm(d)
    return find_fall_threshold(
        lambda s: stance_stands(contacts, c + s * d, mass, **options).stood,  # type: ignore[arg-type]
        0.0,
        float(max_distance),
        tol,
    )


def _mujoco() -> ModuleType:
    try:
        import mujoco  # test dependency, loaded on first use
    except ImportError as exc:
        raise ModuleNotFoundError(
            "planner.sim.stance_check needs MuJoCo, a test dependency: "
            "pip install 'crawlstance[test]' "
            f"(or pip install mujoco): {exc}"
        ) from exc
    return mujoco


def _validate(
    contacts: Sequence[Contact], com: ArrayLike, mass: float, inertia: ArrayLike | None
) -> tuple[list[Contact], FloatArray, float, FloatArray]:
    cs = as_contacts(contacts)
    if not cs:
        raise InputError("contacts: need at least one contact, got none")
    try:
        c = np.array(com, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"com must be 3 numbers, got {com!r}") from None
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise InputError(f"com must be 3 finite numbers, got {com!r}")
    try:
        m = float(mass)
    except (TypeError, ValueError):
        raise InputError(f"mass must be a number of kilograms, got {mass!r}") from None
    if not (np.isfinite(m) and m > 0):
        raise InputError(f"mass must be finite and > 0 kg, got {mass!r}")
    if inertia is None:
        p = np.array([ct.position for ct in cs])
        ext = np.ptp(p[:, :2], axis=0) if len(cs) > 1 else np.zeros(2)
        lx, ly = np.maximum(ext, 0.05)
        lz = max(float(c[2] - p[:, 2].min()), 0.05)
        inertia_v = m / 12.0 * np.array([ly**2 + lz**2, lx**2 + lz**2, lx**2 + ly**2])
    else:
        try:
            inertia_v = np.array(inertia, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InputError(f"inertia must be 3 numbers (kg m^2), got {inertia!r}") from None
        if inertia_v.shape != (3,) or not np.all(np.isfinite(inertia_v)) or np.any(inertia_v <= 0):
            raise InputError(f"inertia must be 3 positive numbers (kg m^2), got {inertia!r}")
        a, b, cc = np.sort(inertia_v)
        if cc > a + b:
            raise InputError(f"inertia violates the triangle inequality: {inertia_v.tolist()}")
    return cs, c, m, inertia_v
