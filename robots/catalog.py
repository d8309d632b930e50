"""Per-robot data that the URDF does not say (or says wrongly): the canonical leg names, the
foot contact geometry and documented joint limits, each with its source.

Units: metres and radians. Offsets are in the foot frame of the URDF.

Foot geometry (checked against the URDF collision elements by ``tests/robots/test_catalog.py``):
    The foot is a sphere of ``foot_radius`` whose centre sits at ``foot_offset`` in the foot
    frame. The contact point on a surface of unit normal ``n`` is ``centre - radius * n``.
    solo's foot collision is a mesh (``solo_foot.stl``, a ball of radius 0.016 m centred on the
    frame: its vertices lie within 0.01612 m of it). go2's is a convex mesh (``foot_convex.stl``,
    not a ball: its lowest vertex 0.0229 m below the frame, its heel 0.0263 m from it), so its
    sphere is the mesh's smallest enclosing ball (radius 0.02369 m, centre (-2.77, 0.04, -0.92)
    mm in the foot frame), rounded out: whatever the shin's pitch, no vertex of the mesh reaches
    below the sphere's contact point, and the planner and MuJoCo (which both use the sphere)
    agree on where the foot rests. ``tests/robots/test_robot_catalog.py`` checks every robot's
    sphere against its foot collision geometry.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from robots.legs import LEGS

__all__ = ["KNOWN", "LEGS", "SOLO_EFFORT", "SPECS", "WITH_ARMS", "RobotSpec"]

# Sources of joint limits quoted below.
_ODRI_SOLO12 = (
    "ODRI odri_control_interface configuration (Solo 12 example: lower/upper_joint_limits "
    "HAA +-0.9, HFE +-1.45, KFE +-2.8 rad, the safety limits of the real robot's low-level "
    "controller); the URDF ships +-10 rad placeholders"
)
_ODRI_SOLO8 = (
    "ODRI Solo 12 limits applied to Solo 8's HFE (+-1.45 rad) and KFE (+-2.8 rad) joints, "
    "which use the same leg and actuator modules (odri_control_interface configuration); the "
    "URDF ships +-10 rad placeholders"
)
_ANYMAL_B = (
    "HAA from the ANYmal C URDF of example-robot-data (LF/LH -0.72..0.49, RF/RH -0.49..0.72 "
    "rad); HFE and KFE are continuously rotating ANYdrive joints (Hutter et al., 'ANYmal - a "
    "highly mobile and dynamic quadrupedal robot', IROS 2016), limited here to one turn "
    "(-pi..pi) so that no two configurations 2*pi apart are both valid; the ANYmal B URDF "
    "ships +-9.42 rad placeholders"
)
_ANYMAL_C = (
    "HAA from the ANYmal C URDF (LF/LH -0.72..0.49, RF/RH -0.49..0.72 rad); HFE and KFE are "
    "continuously rotating ANYdrive joints (URDF +-9.42 rad = 3 turns), limited here to one "
    "turn (-pi..pi)"
)
_URDF = "the robot's URDF (example-robot-data 5.0.0), which holds the manufacturer's ranges"

_URDF_EFFORT = "the URDF's effort limits (example-robot-data 5.0.0)"
#: Solo's motors (Open Dynamic Robot Initiative, Grimminger et al., "An Open Torque-Controlled
#: Modular Robot Architecture for Legged Locomotion Research", RA-L 2020): 0.025 N m/A x 9:1
#: gearing x 12 A = 2.7 N m at the joint; the URDF ships 1000 N m placeholders.
_ODRI_EFFORT = (
    "ODRI actuator module (Grimminger et al., RA-L 2020): 0.025 N m/A x 9 x 12 A = 2.7 N m "
    "per joint; the URDF ships 1000 N m placeholders"
)
SOLO_EFFORT = 2.7  #: N m, every Solo joint

_PI = 3.141592653589793


@dataclass(frozen=True)
class RobotSpec:
    """What ``robots.load`` needs beyond the URDF and SRDF.

    Attributes:
        name: the example-robot-data name (or a described robot's ``name``).
        loader: the class name of its loader in ``example_robot_data.robots_loader`` (only its
            path attributes are read; its ``load`` is never called); "" for a described robot.
        foot_frames: canonical leg -> the URDF's foot frame name.
        foot_radius: foot sphere radius (m).
        foot_offset: sphere centre in the foot frame (m).
        limits: joint name -> (lower, upper) (rad) replacing the URDF's values.
        limits_source: where the joint limits come from.
        foot_source: where the foot geometry comes from.
        efforts: joint name -> torque limit (N m) replacing the URDF's (placeholder) value.
        efforts_source: where the torque limits come from.
    """

    name: str
    loader: str
    foot_frames: dict[str, str]
    foot_radius: float
    foot_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    limits: dict[str, tuple[float, float]] = field(default_factory=dict)
    limits_source: str = _URDF
    foot_source: str = "URDF collision sphere of the foot link"
    efforts: dict[str, float] = field(default_factory=dict)
    efforts_source: str = _URDF_EFFORT


def _per_leg(
    prefixes: dict[str, str], limits: dict[str, tuple[float, float]]
) -> dict[str, tuple[float, float]]:
    """Expand ``{"HAA": (lo, hi)}`` to every leg: ``{"FL_HAA": (lo, hi), ...}``."""
    out: dict[str, tuple[float, float]] = {}
    for prefix in prefixes.values():
        for joint, lim in limits.items():
            out[f"{prefix}_{joint}"] = lim
    return out


def _every_joint(
    prefixes: dict[str, str], joints: tuple[str, ...], value: float
) -> dict[str, float]:
    """``value`` for every leg's ``joints``: ``{"FL_HAA": value, ...}``."""
    return {f"{prefix}_{joint}": value for prefix in prefixes.values() for joint in joints}


_SOLO_FEET = {"LF": "FL_FOOT", "RF": "FR_FOOT", "LH": "HL_FOOT", "RH": "HR_FOOT"}
_SOLO_PREFIX = {"LF": "FL", "RF": "FR", "LH": "HL", "RH": "HR"}
_ANYMAL_FEET = {leg: f"{leg}_FOOT" for leg in LEGS}
_UNITREE_FEET = {"LF": "FL_foot", "RF": "FR_foot", "LH": "RL_foot", "RH": "RR_foot"}
_ANYMAL_HAA = {
    "LF_HAA": (-0.72, 0.49),
    "LH_HAA": (-0.72, 0.49),
    "RF_HAA": (-0.49, 0.72),
    "RH_HAA": (-0.49, 0.72),
}
_ONE_TURN = {f"{leg}_{j}": (-_PI, _PI) for leg in LEGS for j in ("HFE", "KFE")}

SPECS: dict[str, RobotSpec] = {
    "solo12": RobotSpec(
        "solo12",
        "Solo12Loader",
        _SOLO_FEET,
        0.016,
        limits=_per_leg(
            _SOLO_PREFIX, {"HAA": (-0.9, 0.9), "HFE": (-1.45, 1.45), "KFE": (-2.8, 2.8)}
        ),
        limits_source=_ODRI_SOLO12,
        efforts=_every_joint(_SOLO_PREFIX, ("HAA", "HFE", "KFE"), SOLO_EFFORT),
        efforts_source=_ODRI_EFFORT,
        foot_source="URDF collision mesh solo_foot.stl: a ball of radius 0.016 m on the frame",
    ),
    "solo8": RobotSpec(
        "solo8",
        "Solo8Loader",
        _SOLO_FEET,
        0.016,
        limits=_per_leg(_SOLO_PREFIX, {"HFE": (-1.45, 1.45), "KFE": (-2.8, 2.8)}),
        limits_source=_ODRI_SOLO8,
        efforts=_every_joint(_SOLO_PREFIX, ("HFE", "KFE"), SOLO_EFFORT),
        efforts_source=_ODRI_EFFORT,
        foot_source="URDF collision mesh solo_foot.obj: a ball of radius 0.016 m on the frame",
    ),
    "anymal": RobotSpec(
        "anymal",
        "ANYmalLoader",
        _ANYMAL_FEET,
        0.031,
        (0.0, 0.0, 0.02325),
        limits={**_ANYMAL_HAA, **_ONE_TURN},
        limits_source=_ANYMAL_B,
    ),
    "anymal_c": RobotSpec(
        "anymal_c",
        "ANYmalCLoader",
        _ANYMAL_FEET,
        0.03,
        (0.0, 0.0, 0.0225),
        limits=dict(_ONE_TURN),
        limits_source=_ANYMAL_C,
    ),
    "hyq": RobotSpec(
        "hyq",
        "HyQLoader",
        {"LF": "lf_foot", "RF": "rf_foot", "LH": "lh_foot", "RH": "rh_foot"},
        0.02175,
    ),
    "a1": RobotSpec("a1", "A1Loader", _UNITREE_FEET, 0.02),
    "go1": RobotSpec("go1", "Go1Loader", _UNITREE_FEET, 0.02),
    "go2": RobotSpec(
        "go2",
        "Go2Loader",
        _UNITREE_FEET,
        0.0238,
        (-0.0028, 0.0, -0.0009),
        foot_source=(
            "URDF convex collision mesh foot_convex.stl (lowest vertex 0.0229 m below the "
            "frame, heel 0.0263 m from it), modelled as its smallest enclosing ball (radius "
            "0.02369 m, centre (-2.77, 0.04, -0.92) mm), rounded out to 0.0238 m at "
            "(-2.8, 0, -0.9) mm"
        ),
    ),
    "b1": RobotSpec("b1", "B1Loader", _UNITREE_FEET, 0.04),
}

SPECS["b1_z1"] = RobotSpec(
    "b1_z1",
    "B1Z1Loader",
    _UNITREE_FEET,
    0.04,
    limits_source=_URDF + " (legs and the Z1 arm)",
)
SPECS["anymal_kinova"] = RobotSpec(
    "anymal_kinova",
    "ANYmalKinovaLoader",
    _ANYMAL_FEET,
    0.031,
    (0.0, 0.0, 0.02325),
    limits={**_ANYMAL_HAA, **_ONE_TURN},
    limits_source=_ANYMAL_B + "; the Kinova JACO2 arm's joints: its URDF",
)

#: Quadrupeds that load and stand (legs only).
KNOWN: tuple[str, ...] = ("solo12", "solo8", "anymal", "anymal_c", "hyq", "a1", "go1", "go2", "b1")
#: The same quadrupeds carrying an arm (the arm stays in its SRDF posture; legs as above).
WITH_ARMS: tuple[str, ...] = ("b1_z1", "anymal_kinova")
