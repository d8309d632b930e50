"""Crawl planner options: ``CrawlOptions``, the region method names and the crawl order.

``REGION_METHODS`` is the one list of region-method names (the CLI's ``--region`` choices
import it); ``LEG_CHOICES`` (from ``leg_choice``) the names of the lift-off leg rules.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from planner.crawl.body_pose import PoseOptions
from planner.crawl.footholds import FootholdOptions
from planner.crawl.leg_choice import LEG_CHOICES
from robots import LEGS
from stability.errors import InputError
from stability.io import integer, is_real

#: The regions the CoM can be kept in (see ``CrawlOptions.region_method``).
REGION_METHODS = ("auto", "exact", "polyhedral", "support-triangle", "actuation")
#: The default ``CrawlOptions.friction_reserve``: none (docs/simulation.md "The friction
#: reserve": chosen from the measurements there).
FRICTION_RESERVE = 1.0
#: The classic forward crawl: the tie-break preference of the lift-off leg.
CRAWL_ORDER = ("LH", "LF", "RH", "RF")


@dataclass
class CrawlOptions:
    """Crawl planner options. ``None`` means the per-robot default (scaled by leg length L).

    Attributes:
        margin: required CoM distance (m) to the region boundary; default 0.06 L
            (solo12 0.019 m, a1 0.027 m, anymal 0.035 m).
        stride: body advance per gait cycle (m); default 0.4 L.
        clearance: swing-foot clearance over the terrain (m); default 0.15 L.
        body_height: base height over the feet plane (m); default the standing height.
        rim_lift: on stepped ground, the nominal base rises over the feet plane by this share
            of the highest rim (the upper edge of a height jump: a stair nosing, a block's
            rim) between the feet above that plane (``targets.rim_height``; at most 0.15 leg
            lengths), so the legs clear the nosings the plane through the treads runs under;
            0 keeps ``body_height`` everywhere. No rim (flat ground, slopes, smooth rough
            ground): no change.
        dt: frame time step (s); shift_time, swing_time, stand_time: phase durations (s).
        region_method: the region the CoM is kept in. "auto" (default): when every stance
            contact's friction cone holds the vertical force, the support triangle, which then
            lies inside the exact region (vertical forces f_i = b_i e with the barycentric
            weights b_i hold every CoM above the triangle); otherwise the inscribed-pyramid
            region. "exact": the stability module's exact region (true Coulomb cones, slower).
            "polyhedral": inscribed pyramids (conservative). All three keep the guarantee.
            "support-triangle": the support triangle regardless of the cones: NOT safe on
            steep or slippery ground; only for comparisons. "actuation": the inscribed-pyramid
            region intersected with the regions under the stance legs' torque limits at the
            stance's configurations (``planner.crawl.actuation_region``; slower; the payload
            included; docs/planner.md "Actuation-aware regions").
        polyhedral_edges: pyramid sides for "polyhedral" and "auto".
        region_tolerance: certified tolerance (m) of the exact region.
        swing_samples: CoM checks per swing (every frame sample is checked too).
        max_steps: give up after that many steps.
        max_backtracks: when no step holds, steps undone (each re-planned with the steps
            already tried from its stance excluded) before the walk gives up at that place;
            0: greedy, never undo (``planner.crawl.backtrack``).
        backtrack_depth: how many steps behind the furthest step reached the walk may go
            back.
        max_backtracks_total: steps undone in all by one plan (a navigation's re-routes
            together) before it gives up, the reason saying so.
        backtrack_lag: a leg that cannot step while it lags its target by more than this many
            strides is left behind: the walk goes back to the latest stance where it lagged
            less and steps it first there; ``None``: never.
        cpu_budget: seconds of this process's CPU one plan (a navigation's re-routes
            together) may spend before it gives up, the reason saying so; ``None`` (default):
            no limit (the steps and backtracking bounds still end every plan).
        goal_tolerance: a goal without a yaw also wants the feet's centre this close (m) to
            where it is when the robot stands at the goal (default: half a stride); the base
            must end within ``outcome.POSITION_TOL`` of any goal.
        crawl_order: the default lift-off order used to break ties.
        leg_choice: the lift-off leg rule (a name in ``planner.crawl.leg_choice.LEG_CHOICES``).
        check_collisions: check the legs' and trunk's collision capsules (from the URDF's
            collision geometry) against the terrain, its blocks and keep-out areas in every
            shift and swing frame; a swing that would hit rises over the edge, else the next
            foothold is tried. True (default): on every terrain; ``None``: only when the
            terrain has blocks or keep-out areas; False: never.
        timed_shifts: time each body shift from its CoM travel (``planner.crawl.timing``):
            ``shift_time`` is then the shortest shift and every frame holds with its own CoM
            acceleration; False: every shift takes ``shift_time`` (no dynamic check).
        max_com_acceleration: peak CoM acceleration of a timed shift (m/s^2); default the one
            whose ZMP shift ``h a / g`` is ``zmp_share`` of the margin.
        zmp_share: the share of the margin the ZMP shift of a shift frame may use, in (0, 1].
        friction_reserve: every region and gravito-inertial check of the plan uses each
            contact's friction coefficient times this factor, in (0, 1]: the forces a plan
            relies on (at rest and with its accelerations) then lie inside cones this much
            narrower than the terrain's. Default 1.0 (none; measured: the simulated suite
            needs none, and a1's plan on the slippery cross slope exists only above 0.93);
            at most 0.932 keeps every planned force inside the simulated whole-body
            controller's pyramid (``planner.sim.wbc.Gains.held_friction``; docs/simulation.md
            "The friction reserve").
    """

    margin: float | None = None
    stride: float | None = None
    clearance: float | None = None
    body_height: float | None = None
    rim_lift: float = 1.0
    dt: float = 0.04
    shift_time: float = 0.4
    swing_time: float = 0.4
    stand_time: float = 0.2
    region_method: str = "auto"
    polyhedral_edges: int = 16
    region_tolerance: float = 1e-4
    swing_samples: int = 21
    max_steps: int = 200
    max_backtracks: int = 6
    backtrack_depth: int = 2
    max_backtracks_total: int = 30
    backtrack_lag: float | None = 0.75
    cpu_budget: float | None = None
    goal_tolerance: float | None = None
    crawl_order: tuple[str, ...] = CRAWL_ORDER
    leg_choice: str = "progress"
    timed_shifts: bool = True
    max_com_acceleration: float | None = None
    zmp_share: float = 0.8
    friction_reserve: float = FRICTION_RESERVE
    foothold: FootholdOptions = field(default_factory=FootholdOptions)
    pose: PoseOptions = field(default_factory=PoseOptions)
    check_collisions: bool | None = True
    progress: Callable[[int, float], None] | None = None  #: called (steps, fraction) per step

    def validate(self) -> None:
        """Raise ``InputError`` naming the first bad option."""
        for name in ("margin", "stride", "clearance", "body_height", "goal_tolerance"):
            v = getattr(self, name)
            if v is None:
                continue
            bad = not is_real(v) or not math.isfinite(v) or v < 0 or v > 100.0
            if bad or (name == "stride" and v == 0):
                raise InputError(f"options.{name}: must be a finite number >= 0 (m), got {v!r}")
        if not (is_real(self.rim_lift) and 0.0 <= self.rim_lift <= 2.0):
            raise InputError(f"options.rim_lift: must be in [0, 2], got {self.rim_lift!r}")
        for name in ("dt", "shift_time", "swing_time", "stand_time"):
            v = getattr(self, name)
            if not (is_real(v) and math.isfinite(v) and 0 < v <= 3600.0):
                raise InputError(f"options.{name}: must be > 0 seconds, got {v!r}")
        if self.shift_time < self.dt or self.swing_time < self.dt:
            raise InputError("options.shift_time and swing_time must be at least one dt")
        if self.region_method not in REGION_METHODS:
            raise InputError(
                f"options.region_method: expected one of {', '.join(REGION_METHODS)}, "
                f"got {self.region_method!r}"
            )
        if self.leg_choice not in LEG_CHOICES:
            raise InputError(
                f"options.leg_choice: expected one of {', '.join(LEG_CHOICES)}, "
                f"got {self.leg_choice!r}"
            )
        if sorted(self.crawl_order) != sorted(LEGS):
            raise InputError(
                f"options.crawl_order: must order the legs {LEGS}, got {self.crawl_order}"
            )
        if integer(self.swing_samples, "options.swing_samples") < 5:
            raise InputError(f"options.swing_samples: must be >= 5, got {self.swing_samples}")
        if self.check_collisions is not None and not isinstance(self.check_collisions, bool):
            raise InputError(
                "options.check_collisions: must be true, false or None, "
                f"got {self.check_collisions!r}"
            )
        integer(self.max_steps, "options.max_steps", minimum=0)
        integer(self.max_backtracks, "options.max_backtracks", minimum=0)
        integer(self.backtrack_depth, "options.backtrack_depth", minimum=1)
        integer(self.max_backtracks_total, "options.max_backtracks_total", minimum=0)
        for name in ("backtrack_lag", "cpu_budget"):
            v = getattr(self, name)
            if v is not None and not (is_real(v) and math.isfinite(v) and v > 0):
                raise InputError(f"options.{name}: must be a number > 0 or None, got {v!r}")
        integer(self.polyhedral_edges, "options.polyhedral_edges", minimum=3)
        a = self.max_com_acceleration
        if a is not None and not (is_real(a) and math.isfinite(a) and 0 < a <= 1000.0):
            raise InputError(f"options.max_com_acceleration: must be > 0 m/s^2, got {a!r}")
        if not (is_real(self.zmp_share) and 0 < self.zmp_share <= 1):
            raise InputError(f"options.zmp_share: must be in (0, 1], got {self.zmp_share!r}")
        r = self.friction_reserve
        if not (is_real(r) and 0 < r <= 1):
            raise InputError(f"options.friction_reserve: must be in (0, 1], got {r!r}")
