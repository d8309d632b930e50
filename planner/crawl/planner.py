"""The quasistatic crawl planner: next lift-off leg, foothold, body pose and swing.

A crawl moves one leg at a time. Before a foot lifts off, the body shifts (all four feet down) so
that the whole-body CoM is inside the feasible region of the three feet that stay down, shrunk
by the margin; the body then holds still while the leg swings (the CoM moves with the leg and is
checked at every swing sample); the foot lands and the next leg is chosen. The feet follow a
body route (``planner.crawl.route.Route``: straight from the start pose to the goal pose unless
the caller gives one): each step's foot targets are the nominal feet of the route pose at the
reference progress (``planner.crawl.targets``), so the body turns, walks sideways or backwards
as the route says.

Guarantees, for every frame the planner emits (world frame, metres):
    * swing frames: the CoM is inside the chosen region of the three stance contacts with at
      least ``margin`` (the exact method's polygon lies inside the true region);
    * shift and stand frames (four feet down): the CoM is inside the convex hull of
      3-contact regions of those feet, shrunk by ``margin``. That hull lies inside the
      4-contact region: forces that hold CoM x1 on contacts A and x2 on contacts B, mixed with
      weights (l, 1-l), hold l x1 + (1-l) x2 on A + B, and a ball of radius m around the mix
      is the mix of the two balls.

Interface (a plugin another locomotion stack can call step by step):
    planner = CrawlPlanner(robot, terrain, CrawlOptions(margin=0.02))
    state = planner.initial_state(start, goal)   # or planner.state_from(q, legs_down, goal)
    step = planner.next_step(state)      # a Step, None at the goal; raises PlanningFailure
    plan = planner.plan(start, goal)     # Plan (planner.plan.Plan), partial with a reason
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Collection, Mapping, Sequence

import numpy as np

from planner.crawl import ranking
from planner.crawl.actuation_region import ActuationModel
from planner.crawl.backtrack import StepKey, WorkBudget, step_key, walk_steps
from planner.crawl.body_pose import halfplanes
from planner.crawl.collisions import LegCollisions
from planner.crawl.final_stand import farthest_foot, final_stand
from planner.crawl.footholds import Foothold, search_footholds
from planner.crawl.frames import emit_stand
from planner.crawl.kinematics import CrawlKinematics
from planner.crawl.leg_choice import (
    BehindFirst,
    LegChoice,
    crawl_order_for,
    make_leg_choice,
    preferred_first,
)
from planner.crawl.motion import shift_configs
from planner.crawl.options import CRAWL_ORDER, REGION_METHODS, CrawlOptions
from planner.crawl.outcome import POSITION_TOL, YAW_TOL, GoalMiss, judge
from planner.crawl.reasons import motion_failure, swing_failure
from planner.crawl.regions import PlanningRegion, RegionCache
from planner.crawl.route import Route, checked_route, parse_pose, walk_route, wrap_angle
from planner.crawl.stance_ahead import ordered_tries
from planner.crawl.start import (
    measured_contacts,
    measured_q,
    standing_pose,
    start_contacts,
)
from planner.crawl.state import CrawlState, Failure, PlanningFailure, short_reason
from planner.crawl.step import solve_step
from planner.crawl.swing import swing_trajectory
from planner.crawl.targets import NominalStance, RouteTargets, stance_rotation
from planner.crawl.timing import shift_timing
from planner.plan import Plan, Step
from planner.terrain import Terrain
from robots import LEGS, Robot
from stability import Contact
from stability.geometry import convex_hull

STEP_DOWN = 0.3  #: leg lengths: the largest drop to a foothold the reach test sinks the body by
SAME_SPOT = 0.015  #: m: a foothold this close to where the foot stands is where it stands

PointLike = Sequence[float] | np.ndarray


#: strides a foot may be behind its nominal place before the leg choice counts it by that
#: distance, not by its lag (capped at a stride): a leg left behind (``BehindFirst``)
LEFT_BEHIND = 1.5


class CrawlPlanner:
    """Plans quasistatic crawls for ``robot`` on ``terrain`` with ``options``."""

    def __init__(self, robot: Robot, terrain: Terrain, options: CrawlOptions | None = None) -> None:
        self.robot = robot
        self.terrain = terrain
        self.options = options or CrawlOptions()
        self.options.validate()
        self.kin = CrawlKinematics(robot)
        L = self.kin.leg_length
        o = self.options
        self.margin = float(o.margin) if o.margin is not None else round(0.06 * L, 4)
        self.stride = float(o.stride) if o.stride is not None else 0.4 * L
        self.clearance = float(o.clearance) if o.clearance is not None else 0.15 * L
        self.goal_tolerance = (
            float(o.goal_tolerance) if o.goal_tolerance is not None else 0.5 * self.stride
        )
        self.nominal = NominalStance(self.kin, o.body_height, terrain, o.rim_lift)
        self.nominal_offsets = self.nominal.offsets
        self.body_height = self.nominal.body_height
        #: m per radian of turn in route lengths (the mean distance of a foot from the body)
        self.turn_radius = self.nominal.turn_radius
        self.route_targets = RouteTargets(self.nominal, terrain, self.stride, o.foothold)
        #: leg and trunk capsules against the terrain (blocks, keep-outs), every frame
        check = o.check_collisions
        if check is None:
            check = bool(getattr(terrain, "blocks", ())) or bool(getattr(terrain, "keepouts", ()))
        self.collisions = LegCollisions(robot, terrain) if check else None
        self.regions = RegionCache(
            o.region_method,
            self.margin,
            o.polyhedral_edges,
            o.region_tolerance,
            o.foothold.cone_margin,
            o.friction_reserve,
        )
        act = ActuationModel(self.kin, self.nominal_offsets, self.body_height)
        self.actuation = self.regions.actuation = act if o.region_method == "actuation" else None
        self.leg_choice = make_leg_choice(o.leg_choice, self.stride, tuple(o.crawl_order))
        self._leg_choices: dict[tuple[str, ...], LegChoice] = {}

    @property
    def region_seconds(self) -> float:
        """Seconds spent computing regions."""
        return self.regions.seconds

    @property
    def region_count(self) -> int:
        """Regions computed (cache misses)."""
        return self.regions.count

    # --- regions --------------------------------------------------------------------------------
    def region(self, contacts: Sequence[Contact]) -> PlanningRegion:
        """The region used for planning (cached per stance), its inradius and centre."""
        return self.regions.region(contacts)

    def stance_region(self, contacts: dict[str, Contact], lifted: str) -> PlanningRegion:
        """The planning region of every foot but ``lifted``."""
        return self.region([contacts[x] for x in LEGS if x != lifted])

    def four_foot_safe_set(self, contacts: dict[str, Contact]) -> np.ndarray:
        """Hull of the four 3-foot regions, each shrunk by the margin (inside the 4-foot region)."""
        pts = []
        for leg in LEGS:
            r = self.stance_region(contacts, leg)
            if r.radius > self.margin:
                pts.append(r.shrunk(self.margin))
        if not pts:
            return np.zeros((0, 2))
        return convex_hull(np.vstack(pts))

    def centres(self, contacts: dict[str, Contact]) -> dict[str, np.ndarray]:
        """World foot-sphere centres resting on ``contacts``."""
        return {leg: c.position + self.kin.radius[leg] * c.normal for leg, c in contacts.items()}

    # --- state ----------------------------------------------------------------------------------
    def initial_state(
        self, start: PointLike, goal: PointLike, route: Route | None = None
    ) -> CrawlState:
        """The robot standing at ``start``, ready to walk to ``goal``, feet on the terrain.

        ``start`` and ``goal``: ``(x, y)`` or ``(x, y, yaw)`` (m, m, rad; world frame, z up). A
        start without a yaw faces the goal (the first pose of ``route``, when given); a goal
        without a yaw is reached facing along the walk; either when the base ends within
        ``POSITION_TOL`` of it (``outcome.judge``), a goal with a yaw also within
        ``YAW_TOL``. ``route`` (optional): the body route to follow, with the start and goal
        poses added at its ends. A nominal foot on an edge, a gap, a steep
        or a slippery spot moves to the nearest valid spot within the leg's reach.

        Raises ``PlanningFailure`` when the robot cannot stand there, ``InputError`` for a
        start or goal that is not 2 or 3 finite numbers within ``MAX_COORDINATE``."""
        s, g = parse_pose(start, "start"), parse_pose(goal, "goal")
        path = walk_route(s, g, checked_route(route), self.turn_radius)
        pose = path.start
        contacts, moved = start_contacts(self, pose)
        rot = self.nominal.rotation(contacts, yaw=float(pose[2]))
        q, safe = standing_pose(self, self.kin.q_standing, contacts, rot, "start")
        state = self._state(q, contacts, safe, s, g, path)
        state.moved = moved
        return state

    def state_from(
        self,
        q: PointLike,
        contacts_down: Sequence[str] | Mapping[str, Contact],
        goal: PointLike,
        route: Route | None = None,
    ) -> CrawlState:
        """The state of a robot measured at configuration ``q`` (nq,) (Pinocchio order,
        quaternion x y z w) with the feet ``contacts_down`` on the ground: leg names (the
        robot's contact points at ``q``) or leg -> ``stability.Contact`` (their xy); each foot
        is projected on the terrain. All four feet must be down. ``goal``: ``(x, y)`` or
        ``(x, y, yaw)`` (m, rad); ``route``: as for ``initial_state``, else straight from the
        measured base pose. ``next_step`` and ``plan`` continue from the state.

        The legs are put on the projected contacts by IK at the measured base pose; when that
        cannot hold (a joint limit, the CoM outside the 4-foot safe set), the body pose is
        re-solved near the measured one. Raises ``InputError`` for bad input and
        ``PlanningFailure`` when no standing pose holds the measured stance."""
        qv = self.robot.check_q(np.asarray(q, dtype=float), "q")
        g = parse_pose(goal, "goal")
        contacts = measured_contacts(self, qv, contacts_down)
        q_fixed, safe = measured_q(self, qv, contacts)
        p, rot = self.kin.base(q_fixed)
        s = np.array([p[0], p[1], math.atan2(rot[1, 0], rot[0, 0])])
        path = walk_route(s, g, checked_route(route), self.turn_radius)
        state = self._state(q_fixed, contacts, safe, s, g, path)
        if route is not None:
            state.progress0 = path.project(s)
        return state

    def _state(
        self,
        q: np.ndarray,
        contacts: dict[str, Contact],
        safe: np.ndarray,
        start: np.ndarray,
        goal: np.ndarray,
        route: Route,
    ) -> CrawlState:
        d = goal[:2] - start[:2]
        dist = float(np.linalg.norm(d))
        heading = d / dist if dist > 1e-9 else route.heading_at(0.0)
        goal_yaw = float(goal[2]) if goal.size == 3 else None
        return CrawlState(
            q, contacts, safe, 0, start[:2].copy(), goal[:2].copy(), heading,
            route=route, goal_yaw=goal_yaw,
        )  # fmt: skip

    # --- one step -------------------------------------------------------------------------------
    def _targets(self, state: CrawlState) -> dict[str, np.ndarray]:
        """Nominal touchdown xy of each leg at this step (the route pose at the reference)."""
        return self.route_targets.targets(self._ensure_route(state))[0]

    def remaining_legs(self, state: CrawlState) -> dict[str, float]:
        """Legs that still have progress to make (leg -> metres along their local heading)."""
        return self.route_targets.lags(self._ensure_route(state))

    def _ensure_route(self, state: CrawlState) -> CrawlState:
        """``state`` with its route: a state built by hand (no route) walks straight from its
        start to its goal, facing along its heading."""
        if state.route is None:
            yaw = math.atan2(float(state.heading[1]), float(state.heading[0]))
            s = np.array([state.start[0], state.start[1], yaw])
            g = np.array([state.goal[0], state.goal[1], yaw])
            state.route = walk_route(s, g, None, self.turn_radius)
        return state

    def leg_choice_for(self, state: CrawlState) -> LegChoice:
        """The leg-choice rule with the crawl order turned to the body's direction of motion,
        the legs' lags at least how far each foot is behind its nominal place at this step's
        reference (``leg_choice.BehindFirst``)."""
        d = self.route_targets.body_direction(state)
        order = crawl_order_for(tuple(self.options.crawl_order), None if d is None else tuple(d))
        rule = self._leg_choices.get(order)
        if rule is None:
            rule = make_leg_choice(self.options.leg_choice, self.stride, order)
            self._leg_choices[order] = rule
        rt = self.route_targets
        route = self._ensure_route(state).route
        assert route is not None
        ref = rt.reference(state)
        nominal, heads = rt.feet_at(route, ref), rt.directions(route, ref)
        beyond = LEFT_BEHIND * self.stride
        behind = {leg: float((nominal[leg] - state.contacts[leg].position[:2]) @ heads[leg])
                  for leg in state.contacts}  # fmt: skip
        # only the legs left behind change the order (``BehindFirst.order``): the rule of a
        # walk with none is the same whatever its feet (the look-ahead shares it, ``rerank``)
        return BehindFirst(rule, {k: b for k, b in behind.items() if b > beyond}, beyond)

    def _region_failure(self, leg: str, reg: PlanningRegion) -> Failure:
        others = "/".join(x for x in LEGS if x != leg)
        if not math.isfinite(reg.radius):
            return Failure(leg, "region empty", f"the region of {others} is empty")
        return Failure(
            leg,
            "region too small",
            f"region of {others} {reg.radius:.3f} <= margin {self.margin:.3f} m deep",
            self.margin - reg.radius,
        )

    def next_step(
        self,
        state: CrawlState,
        avoid: Collection[StepKey] = (),
        failed: set[StepKey] | None = None,
        prefer: Sequence[str] = (),
    ) -> Step | None:
        """Plan the next step from ``state`` (all feet down): the ``Step``, or ``None`` when
        every leg is at its final foothold (the walk is done). Raises ``PlanningFailure`` with
        a short reason (the step, the leg, the attempt closest to passing) and every attempt
        in ``failures`` when no leg, foothold or body pose works. The lift-off leg is the
        first, in the order of the leg-choice rule (``options.leg_choice``, its crawl order
        turned to the direction of motion), for which a foothold and a body pose work.
        ``avoid``: steps not to take (``backtrack.step_key`` of their leg and foothold: the
        walk backtracking to this state tries the next alternative). ``failed``: when given,
        the keys of the footholds that failed from this state are added to it (a later call
        with them in ``avoid`` skips them). ``prefer``: legs tried first, before the rule's
        order (the backtracking's leg left behind)."""
        t0 = time.perf_counter()
        self._ensure_route(state)
        while True:
            lags = self.remaining_legs(state)
            if not lags:
                # Every foot is at (or settled short of) its target at this reference, the
                # route not done (a start stance moved ahead, feet on stones): look one
                # quarter stride further along the route rather than end the walk here.
                assert state.route is not None  # set by _ensure_route above
                if self.route_targets.reference(state) >= state.route.length - 1e-9:
                    return None
                state.progress0 += 0.25 * self.stride
                continue
            targets, heads = self.route_targets.targets(state)
            failures: list[Failure] = []
            settled_now: list[str] = []
            rule = self.leg_choice_for(state)
            order = rule.order(lags, lambda x: self.stance_region(state.contacts, x).radius)
            for leg in preferred_first(order, prefer, lags):
                reg = self.stance_region(state.contacts, leg)
                if reg.radius <= self.margin:
                    failures.append(self._region_failure(leg, reg))
                    continue
                try:
                    step = self._plan_leg(state, leg, reg, targets[leg], heads[leg], avoid, failed)
                except PlanningFailure as exc:
                    failures += exc.failures or [
                        Failure(leg, "failed", exc.reason, text=exc.reason)
                    ]
                    continue
                if step is None:  # the foot already stands on its best foothold
                    state.settled[leg] = (float(targets[leg][0]), float(targets[leg][1]))
                    settled_now.append(leg)
                    continue
                step.seconds = time.perf_counter() - t0
                return step
            if settled_now and (not failures or not self.remaining_legs(state)):
                continue  # every leg done at this reference: the loop's top looks further on
            if not settled_now:
                n = state.step_index + 1
                for f in failures:
                    f.step = n
                raise PlanningFailure(short_reason(n, failures), failures)
            # Some legs settled: the others may now be chosen; choose again.

    def _plan_leg(
        self,
        state: CrawlState,
        leg: str,
        reg: PlanningRegion,
        target_xy: np.ndarray,
        heading: np.ndarray,
        avoid: Collection[StepKey] = (),
        failed: set[StepKey] | None = None,
    ) -> Step | None:
        """The step lifting ``leg`` towards ``target_xy`` (``heading``: the foot's local
        direction of motion); ``None`` when the best foothold is where the foot already
        stands; ``PlanningFailure`` (with its failures) when none works."""
        kin, opt = self.kin, self.options
        rot_nom = self.body_rotation(state, state.contacts)
        p_nom = self.nominal.base(state.contacts, rot_nom)
        # Expected body pose after the step (for the reach test of the stepping leg): moved
        # and turned with the feet's centre, at the height and tilt of now (a target over a
        # gap must not lower the body towards its floor).
        after = dict(state.contacts)
        here_xy = state.contacts[leg].position
        # (only positions count for the rotation: the contact moved, its normal kept)
        after[leg] = state.contacts[leg].with_position(
            (float(target_xy[0]), float(target_xy[1]), float(here_xy[2]))
        )
        r_after = self.body_rotation(state, after)
        yaw_after = math.atan2(r_after[1, 0], r_after[0, 0])
        rot_after = stance_rotation(yaw_after, rot_nom[:, 2])
        p_after = p_nom.copy()
        p_after[:2] += 0.25 * (np.asarray(target_xy, dtype=float) - here_xy[:2])
        p_reach = p_after.copy()  # stepping down onto a lower tread, the body may sink
        drop = float(here_xy[2]) - float(self.terrain.height(target_xy[0], target_xy[1]))
        p_reach[2] -= drop if 0.0 < drop <= STEP_DOWN * kin.leg_length else 0.0
        radius = kin.radius[leg]
        # The leg's reachable set (a disc around its hip; a planar leg's plane): the foothold
        # search samples it and tests it in one call.
        reachable = kin.step_reach(leg, state.q, p_reach, rot_after)
        search = search_footholds(
            self.terrain, target_xy, heading, radius, kin.leg_length, reachable, opt.foothold
        )
        if not search.candidates:
            detail = (
                f"near ({target_xy[0]:.2f}, {target_xy[1]:.2f}): {search.considered} spots, "
                f"{search.describe_rejections()}"
            )
            raise PlanningFailure(
                f"no foothold {detail}", [Failure(leg, "no foothold", detail, text=detail)]
            )
        ranked = self._rerank(state, leg, search.candidates)
        here = state.contacts[leg].position
        if np.linalg.norm(ranked[0].position[:2] - here[:2]) < SAME_SPOT:
            return None
        shrunk_planes = halfplanes(reg.region.vertices, self.margin)
        failures: list[Failure] = []
        tries: Sequence[Foothold] = ranked[: max(3, opt.foothold.rerank)]
        if self.collisions is not None:  # a shin that will cross an edge later: tried last
            tries = ordered_tries(self, state, leg, tries, target_xy, heading, reachable,
                                  (p_after, rot_after))  # fmt: skip
            if tries and np.linalg.norm(tries[0].position[:2] - here[:2]) < SAME_SPOT:
                return None  # already on the first clear foothold
        # (lazily: the ranking and the clearances of later footholds only when one fails)
        prev: Foothold | None = None
        for fh in tries:
            if avoid and step_key(leg, fh.position) in avoid:
                continue  # backtracking to this state: the steps already tried from it
            if np.linalg.norm(fh.position[:2] - here[:2]) < SAME_SPOT:
                continue  # onto the foothold it stands on is no step (a loop)
            if failed is not None and prev is not None:  # the foothold before this one failed
                failed.add(step_key(leg, prev.position))
            prev = fh
            touchdown = ranking.touchdown_contact(fh, leg)
            where = (float(fh.position[0]), float(fh.position[1]))
            try:
                swing = swing_trajectory(
                    state.contacts[leg].position,
                    state.contacts[leg].normal,
                    touchdown.position,
                    touchdown.normal,
                    self.terrain.height,
                    radius,
                    self.clearance,
                    samples=opt.swing_samples,
                    frame_samples=max(2, round(opt.swing_time / opt.dt)),
                    plane=kin.leg_plane(state.q, leg),
                )
            except PlanningFailure as exc:
                failures.append(swing_failure(leg, where, exc.reason))
                continue
            try:
                if self.actuation is not None:  # the torque limits at lift-off
                    args = (touchdown, swing, p_nom, rot_nom)
                    step = self.actuation.solve(self, state, leg, reg, args)
                else:
                    step = solve_step(
                        self, state, leg, reg, shrunk_planes, touchdown, swing, p_nom, rot_nom
                    )
            except PlanningFailure as exc:
                failures += exc.failures or [motion_failure(leg, where, exc.reason, self.margin)]
                continue
            step.candidates = search.considered
            step.rejected = dict(search.rejected)
            return step
        if failed is not None and prev is not None:
            failed.add(step_key(leg, prev.position))
        raise PlanningFailure(short_reason(state.step_index + 1, failures), failures)

    def body_rotation(self, state: CrawlState, contacts: dict[str, Contact]) -> np.ndarray:
        """Nominal base rotation over ``contacts``: roll and pitch of the feet plane, the yaw of
        the route where the stance is (its point nearest the stance's fitted pose), so a
        straight walk keeps its yaw while one foot is ahead of the others."""
        route = self._ensure_route(state).route
        assert route is not None
        yaw = self.nominal.stance_yaw({leg: c.position for leg, c in contacts.items()})
        centre = np.mean([contacts[leg].position[:2] for leg in LEGS], axis=0)
        c, s = math.cos(yaw), math.sin(yaw)
        mo = self.nominal.mean_offset
        base = centre - np.array([c * mo[0] - s * mo[1], s * mo[0] + c * mo[1]])
        at = route.yaw_at(route.project((base[0], base[1], yaw)))
        return self.nominal.rotation(contacts, yaw=yaw + wrap_angle(at - yaw))

    def future_radius(
        self, state: CrawlState, leg: str, foothold: Contact, rule: LegChoice | None = None
    ) -> float:
        """The look-ahead of a foothold: the radius (m) of the region the next step will rely
        on once ``leg`` lands on ``foothold``, the next leg being the one the leg-choice rule
        picks then (the first whose region has the margin). ``inf`` when no leg is left to
        lift (the walk is done), ``-inf`` when none could be lifted. ``rule``: that step's
        ``leg_choice_for`` when known (it follows the route and the step index, not the
        feet: the same for every foothold of a step). See ``planner.crawl.ranking``."""
        return ranking.future_radius(self, state, leg, foothold, rule)

    def _rerank(self, state: CrawlState, leg: str, cands: list[Foothold]) -> Sequence[Foothold]:
        """Re-rank the best few footholds by the margin of the 3-foot region of the step after
        (the leg the leg-choice rule predicts lifts next; ``planner.crawl.ranking.rerank``)."""
        return ranking.rerank(self, state, leg, cands)

    def _shift(
        self, state: CrawlState, q_end: np.ndarray, centres: dict[str, np.ndarray], hull: np.ndarray
    ) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
        frames = round(self.options.shift_time / self.options.dt)
        timing = shift_timing(self.options, state.contacts)
        return shift_configs(
            self.kin, state.q, q_end, centres, hull, self.margin, frames, timing=timing
        )

    def distance_to_goal(self, state: CrawlState) -> float:
        """Horizontal distance (m) from the centre of the feet to where it is when the robot
        stands at the end of its route (the goal pose; moved where the safe set kept the base
        off it: ``RouteTargets.shift_goal_stance``)."""
        route = state.route or walk_route(state.start, state.goal, None, self.turn_radius)
        pose = self.route_targets.goal_stance_pose(route)
        feet = self.nominal.feet_for_pose(pose, self.terrain)
        want = np.mean([feet[leg] for leg in LEGS], axis=0)
        centre = np.mean([state.contacts[leg].position[:2] for leg in LEGS], axis=0)
        return float(np.linalg.norm(centre - want))

    def pose_error(self, state: CrawlState) -> tuple[float, float]:
        """How far the body (the base) is from the goal pose: metres horizontally and radians
        of yaw (absolute)."""
        route = state.route or walk_route(state.start, state.goal, None, self.turn_radius)
        p, rot = self.kin.base(state.q)
        g = route.goal
        yaw = math.atan2(rot[1, 0], rot[0, 0])
        return float(np.linalg.norm(p[:2] - g[:2])), abs(wrap_angle(yaw - float(g[2])))

    def region_of(self, step: Step) -> PlanningRegion:
        """The cached planning region a step relied on."""
        assert step.region is not None
        return self.regions.find(step.region)

    def apply(self, state: CrawlState, step: Step) -> CrawlState:
        """The state after ``step``: its foot down at the foothold, the body where it stopped."""
        contacts = dict(state.contacts)
        assert step.normal is not None and step.mu is not None
        contacts[step.leg] = Contact(step.foothold, step.normal, step.mu, name=step.leg)
        q = step.swing_q[-1] if step.swing_q else state.q
        safe = self.region_of(step).shrunk(self.margin)
        return dataclasses.replace(
            state, q=q, contacts=contacts, safe_set=safe, step_index=state.step_index + 1,
            settled=dict(state.settled),
        )  # fmt: skip

    # --- whole walk ----------------------------------------------------------------------------
    def plan(
        self,
        start: PointLike | CrawlState,
        goal: PointLike | None,
        route: Route | None = None,
        budget: WorkBudget | None = None,
    ) -> Plan:
        """A whole crawl from ``start`` to ``goal``: each ``(x, y)`` or ``(x, y, yaw)`` (m, m,
        rad; world frame), or ``start`` a ``CrawlState`` (``state_from``, ``initial_state``)
        to continue from (``goal`` then ``None`` keeps its goal). ``route``: an optional body
        route to follow (see ``initial_state``). Never raises for a terrain that cannot be
        crossed: returns the partial plan with ``status="failed"``, a short reason and every
        failed attempt of the stuck step in ``extra["failures"]``. A goal is reached when the
        base ends within ``POSITION_TOL`` of it (a goal yaw within ``YAW_TOL``). ``budget``:
        the work the walk may spend (``backtrack.WorkBudget``; default ``options``' own from
        now; a navigation shares one over its re-routes), in ``extra["budget"]``."""
        opt = self.options
        t_start = time.perf_counter()
        state: CrawlState | None = None
        failure: PlanningFailure | None = None
        s_yaw: float | None
        if isinstance(start, CrawlState):
            state = start
            if goal is not None or route is not None:
                g = parse_pose(goal, "goal") if goal is not None else _goal_of(state)
                state = self._retarget(state, g, checked_route(route))
            s2, g2 = state.start, state.goal
            s_yaw, g_yaw = self.base_yaw(state), state.goal_yaw
        else:
            s, g = parse_pose(start, "start"), parse_pose(goal, "goal")
            s2, g2 = s[:2], g[:2]
            s_yaw = float(s[2]) if s.size == 3 else None
            g_yaw = float(g[2]) if g.size == 3 else None
            try:
                state = self.initial_state(s, g, route)
            except PlanningFailure as exc:
                failure = exc
        plan = Plan(self.robot.source, self.terrain.spec, self.margin, opt.dt, s2, g2, "failed",
                    None, start_yaw=s_yaw, goal_yaw=g_yaw, payload=self.robot.payload)  # fmt: skip
        plan.extra["planner"] = {
            "region_method": opt.region_method,
            "stride": self.stride,
            "clearance": self.clearance,
            "turn_radius": self.turn_radius,
        }
        if failure is not None or state is None:
            plan.reason = failure.reason if failure is not None else "no state"
            return plan
        assert state.route is not None
        plan.start_yaw = float(state.route.start[2]) if plan.start_yaw is None else plan.start_yaw
        plan.extra["route"] = state.route.to_list()
        if state.moved:
            plan.extra["start_moved"] = dict(state.moved)
        self._walk(plan, state, t_start, budget or WorkBudget.of(opt))
        return plan

    def base_yaw(self, state: CrawlState) -> float:
        """Yaw (rad) of the base of ``state``."""
        _, rot = self.kin.base(state.q)
        return math.atan2(rot[1, 0], rot[0, 0])

    def _retarget(self, state: CrawlState, goal: np.ndarray, route: Route | None) -> CrawlState:
        p, _ = self.kin.base(state.q)
        s = np.array([p[0], p[1], self.base_yaw(state)])
        path = walk_route(s, goal, route, self.turn_radius)
        new = self._state(state.q, state.contacts, state.safe_set, s, goal, path)
        new.progress0 = path.project(s) if route is not None else 0.0
        return new

    def _walk(self, plan: Plan, state: CrawlState, t_start: float, budget: WorkBudget) -> None:
        opt = self.options
        assert state.route is not None
        emit_stand(plan, self.kin, state.q, state.contacts, state.safe_set, self.margin,
                   opt.stand_time)  # fmt: skip
        path = state.route
        length = path.length - state.progress0
        done = [0.0]

        def progress(now: CrawlState) -> None:
            if opt.progress is not None:
                p, _ = self.kin.base(now.q)
                along = path.project(p[:2]) - now.progress0
                done[0] = max(done[0], along / length if length > 0 else 1.0)  # never back
                opt.progress(len(plan.steps), max(0.0, min(1.0, done[0])))

        state, log = walk_steps(self, plan, state, progress, budget)
        limit: str | None = None
        for again in (True, False):
            if plan.reason is not None:
                break
            try:
                state, limit = final_stand(self, plan, state)
            except PlanningFailure as exc:
                plan.reason = f"final stand: {exc.reason}"
                break
            p, _ = self.kin.base(state.q)
            miss = np.asarray(path.goal[:2], dtype=float) - p[:2]
            if not again or limit is None or float(np.linalg.norm(miss)) <= POSITION_TOL:
                break
            # the safe set kept the base off the goal: the goal stance moves by the miss and
            # the feet step there once more
            self.route_targets.shift_goal_stance(path, miss)
            state, more = walk_steps(self, plan, state, progress, budget)
            log.undone += more.undone  # the walk's whole backtracking in one record
            log.jumps += more.jumps
            plan.extra["backtracks"] = log.to_dict()
        step_times = [st.seconds for st in plan.steps]
        base_err = self.distance_to_goal(state)
        pos_err, yaw_err = self.pose_error(state)
        if plan.reason is None:
            why = GoalMiss(limit, farthest_foot(self, state))
            judge(plan, state, self.goal_tolerance, base_err, pos_err, yaw_err, why)
        plan.extra["stats"] = {
            "seconds": time.perf_counter() - t_start,
            "backtracks": len(plan.extra["backtracks"]["undone"]),
            "step_seconds_median": float(np.median(step_times)) if step_times else None,
            "regions": self.region_count,
            "region_seconds": self.region_seconds,
            "min_margin": min((f.margin for f in plan.frames), default=None),
            "distance_to_goal": base_err,
            "goal_position_error": pos_err,
            "goal_yaw_error_deg": math.degrees(yaw_err),
        }


def _goal_of(state: CrawlState) -> np.ndarray:
    if state.goal_yaw is None:
        return np.asarray(state.goal, dtype=float)
    return np.array([state.goal[0], state.goal[1], state.goal_yaw])


__all__ = [
    "CRAWL_ORDER",
    "POSITION_TOL",
    "REGION_METHODS",
    "YAW_TOL",
    "CrawlOptions",
    "CrawlPlanner",
    "CrawlState",
    "PlanningFailure",
    "state_from",
]


def state_from(
    planner: CrawlPlanner,
    q: PointLike,
    contacts_down: Sequence[str] | Mapping[str, Contact],
    goal: PointLike,
    route: Route | None = None,
) -> CrawlState:
    """``planner.state_from(q, contacts_down, goal, route)``: the state of a measured robot."""
    return planner.state_from(q, contacts_down, goal, route)
