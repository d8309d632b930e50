"""The quasistatic crawl planner: next lift-off leg, foothold, body pose and swing.

A crawl moves one leg at a time. Before a foot lifts off, the body shifts (all four feet down) so
that the whole-body CoM is inside the feasible region of the three feet that stay down, shrunk
by the margin; the body then holds still while the leg swings (the CoM moves with the leg and is
checked at every swing sample); the foot lands and the next leg is chosen.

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
    state = planner.initial_state(start, goal)
    step = planner.next_step(state)      # a Step, None at the goal; raises PlanningFailure
    plan = planner.plan(start, goal)     # Plan (planner.plan.Plan), partial with a reason
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

from planner.crawl.body_pose import ComSample, PoseResult, halfplanes, solve_body_pose
from planner.crawl.footholds import Foothold, search_footholds
from planner.crawl.kinematics import CrawlKinematics
from planner.crawl.leg_choice import make_leg_choice
from planner.crawl.motion import shift_configs, swing_configs
from planner.crawl.options import CRAWL_ORDER, REGION_METHODS, CrawlOptions
from planner.crawl.regions import PlanningRegion, RegionCache, upward_part
from planner.crawl.state import CrawlState, PlanningFailure
from planner.crawl.swing import SwingTrajectory, swing_trajectory
from planner.crawl.timing import shift_timing
from planner.plan import Frame, FrameContact, Plan, Step
from planner.terrain import MAX_COORDINATE, Terrain
from robots import LEGS, Robot
from stability import Contact
from stability.errors import InputError
from stability.geometry import convex_hull, edge_normals, largest_inscribed_circle, signed_distance
from stability.io import real_array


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
        q0 = self.kin.q_standing
        feet0 = self.robot.contact_points(q0)
        base0 = q0[:3]
        self.nominal_offsets = {leg: feet0[leg][:2] - base0[:2] for leg in LEGS}
        self.body_height = (
            float(o.body_height)
            if o.body_height is not None
            else float(base0[2] - np.mean([feet0[leg][2] for leg in LEGS]))
        )
        self.regions = RegionCache(
            o.region_method,
            self.margin,
            o.polyhedral_edges,
            o.region_tolerance,
            o.foothold.cone_margin,
        )
        self.leg_choice = make_leg_choice(o.leg_choice, self.stride, tuple(o.crawl_order))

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

    # --- state ----------------------------------------------------------------------------------
    def _heading_rotation(self, heading: np.ndarray, contacts: dict[str, Contact]) -> np.ndarray:
        """Nominal base rotation: yaw along ``heading``, roll and pitch of the feet plane."""
        pts = np.array([contacts[leg].position for leg in LEGS])
        a = np.column_stack((pts[:, 0], pts[:, 1], np.ones(4)))
        coef, *_ = np.linalg.lstsq(a, pts[:, 2], rcond=None)
        n = np.array([-coef[0], -coef[1], 1.0])
        n /= np.linalg.norm(n)
        yaw = math.atan2(heading[1], heading[0])
        x = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        x = x - (x @ n) * n
        x /= np.linalg.norm(x)
        y = np.cross(n, x)
        return np.column_stack((x, y, n))

    def _nominal_base(self, contacts: dict[str, Contact], rot: np.ndarray) -> np.ndarray:
        """Base position: ``body_height`` along the feet plane's normal above the feet centroid."""
        pts = np.array([contacts[leg].position for leg in LEGS])
        return pts.mean(axis=0) + self.body_height * rot[:, 2]

    def _contact(self, xy: np.ndarray, leg: str) -> Contact:
        return self.terrain.contact(float(xy[0]), float(xy[1]), name=leg)

    def initial_state(
        self, start: Sequence[float] | np.ndarray, goal: Sequence[float] | np.ndarray
    ) -> CrawlState:
        """The robot standing at ``start`` (xy, m) facing ``goal``, feet on the terrain.

        Raises ``PlanningFailure`` when the robot cannot stand there, ``InputError`` for a
        start or goal that is not two finite numbers within ``MAX_COORDINATE``."""
        s = _xy(start, "start")
        g = _xy(goal, "goal")
        d = g - s
        dist = float(np.linalg.norm(d))
        heading = d / dist if dist > 1e-9 else np.array([1.0, 0.0])
        yaw = math.atan2(heading[1], heading[0])
        r2 = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
        contacts = {}
        for leg in LEGS:
            xy = s + r2 @ self.nominal_offsets[leg]
            c = self._contact(xy, leg)
            if upward_part(c, self.options.foothold.cone_margin) is None:
                raise PlanningFailure(
                    f"start: the {leg} foot at ({xy[0]:.3f}, {xy[1]:.3f}) stands on a surface "
                    f"too steep for any friction (normal {np.round(c.normal, 3).tolist()})"
                )
            if float(self.terrain.edge_distance(xy[0], xy[1])) < 1.5 * self.kin.radius[leg]:
                raise PlanningFailure(
                    f"start: the {leg} foot at ({xy[0]:.3f}, {xy[1]:.3f}) stands on an edge of "
                    "the terrain (a step or a stone rim); start elsewhere"
                )
            contacts[leg] = c
        rot = self._heading_rotation(heading, contacts)
        p_nom = self._nominal_base(contacts, rot)
        q = self.kin.with_base(self.kin.q_standing, p_nom, rot)
        safe = self._four_foot_safe_set(contacts)
        if len(safe) < 3:
            raise PlanningFailure(
                "start: no CoM position holds the standing stance with margin "
                f"{self.margin:.3f} m (every 3-foot region is too small)"
            )
        sample = ComSample(self._centres(contacts), *_planes(safe), name="start stance")
        centre, _ = largest_inscribed_circle(safe)
        res = solve_body_pose(
            self.kin, q, [sample], p_nom, rot, self.options.pose, com_target=centre
        )
        if not res.success:
            raise PlanningFailure(f"start: no standing body pose: {res.message}")
        return CrawlState(res.q, contacts, safe, 0, s, g, heading)

    def _four_foot_safe_set(self, contacts: dict[str, Contact]) -> np.ndarray:
        """Hull of the four 3-foot regions, each shrunk by the margin (inside the 4-foot region)."""
        pts = []
        for leg in LEGS:
            r = self.stance_region(contacts, leg)
            if r.radius > self.margin:
                pts.append(r.shrunk(self.margin))
        if not pts:
            return np.zeros((0, 2))
        return convex_hull(np.vstack(pts))

    def _centres(self, contacts: dict[str, Contact]) -> dict[str, np.ndarray]:
        return {leg: c.position + self.kin.radius[leg] * c.normal for leg, c in contacts.items()}

    # --- one step -------------------------------------------------------------------------------
    def _targets(self, state: CrawlState) -> dict[str, np.ndarray]:
        """Nominal touchdown xy of each leg at this step (progress along the heading)."""
        s, h = self.stride, state.heading
        dist = float(np.linalg.norm(state.goal - state.start))
        ref = -0.25 * s + 0.25 * s * state.step_index + 0.5 * s
        ref = min(ref, dist)
        yaw = math.atan2(h[1], h[0])
        r2 = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
        out = {}
        for leg in LEGS:
            foot = state.contacts[leg].position[:2]
            nominal = state.start + ref * h + r2 @ self.nominal_offsets[leg]
            delta = nominal - foot
            along = float(delta @ h)
            if along > s:  # never step farther than one stride
                nominal = foot + delta - (along - s) * h
            out[leg] = nominal
        return out

    def remaining_legs(self, state: CrawlState) -> dict[str, float]:
        """Legs that still have progress to make (leg -> metres along the heading)."""
        t = self._targets(state)
        out = {}
        for leg in LEGS:
            delta = t[leg] - state.contacts[leg].position[:2]
            lag = float(delta @ state.heading)
            side = abs(float(delta @ np.array([-state.heading[1], state.heading[0]])))
            settled = state.settled.get(leg)
            if settled is not None and np.allclose(settled, t[leg], atol=1e-9):
                continue  # no foothold nearer this target than where the foot already is
            if lag > 0.01 or side > 0.03:
                out[leg] = lag
        return out

    def _region_reason(self, leg: str, reg: PlanningRegion) -> str:
        depth = (
            "is empty"
            if not math.isfinite(reg.radius)
            else f"has no point deeper than {reg.radius:.3f} m <= margin {self.margin:.3f} m"
        )
        return f"{leg}: the region of {'/'.join(x for x in LEGS if x != leg)} {depth}"

    def next_step(self, state: CrawlState) -> Step | None:
        """Plan the next step from ``state`` (all feet down): the ``Step``, or ``None`` when
        every leg is at its final foothold (the walk is done). Raises ``PlanningFailure`` with
        the reason when no leg, foothold or body pose works. The lift-off leg is the first,
        in the order of the leg-choice rule (``options.leg_choice``), for which a foothold and
        a body pose work."""
        t0 = time.perf_counter()
        while True:
            lags = self.remaining_legs(state)
            if not lags:
                return None
            targets = self._targets(state)
            reasons: list[str] = []
            settled_now: list[str] = []
            for leg in self.leg_choice.order(
                lags, lambda x: self.stance_region(state.contacts, x).radius
            ):
                reg = self.stance_region(state.contacts, leg)
                if reg.radius <= self.margin:
                    reasons.append(self._region_reason(leg, reg))
                    continue
                try:
                    step = self._plan_leg(state, leg, reg, targets[leg])
                except PlanningFailure as exc:
                    reasons.append(f"{leg}: {exc.reason}")
                    continue
                if step is None:  # the foot already stands on its best foothold
                    state.settled[leg] = (float(targets[leg][0]), float(targets[leg][1]))
                    settled_now.append(leg)
                    continue
                step.seconds = time.perf_counter() - t0
                return step
            if settled_now and (not reasons or not self.remaining_legs(state)):
                return None
            if not settled_now:
                raise PlanningFailure(self._no_leg_reason(state, reasons))
            # Some legs settled: the others may now be chosen; choose again.

    def _no_leg_reason(self, state: CrawlState, reasons: list[str]) -> str:
        where = state.contacts
        return (
            f"step {state.step_index + 1} (feet at "
            + ", ".join(
                f"{leg} ({where[leg].position[0]:.2f}, {where[leg].position[1]:.2f})"
                for leg in LEGS
            )
            + "): no leg can be lifted: "
            + "; ".join(reasons)
        )

    def _plan_leg(
        self, state: CrawlState, leg: str, reg: PlanningRegion, target_xy: np.ndarray
    ) -> Step | None:
        """The step lifting ``leg`` towards ``target_xy``; ``None`` when the best foothold is
        where the foot already stands; ``PlanningFailure`` when none works."""
        kin, opt = self.kin, self.options
        rest_legs = [x for x in LEGS if x != leg]
        rot_nom = self._heading_rotation(state.heading, state.contacts)
        p_nom = self._nominal_base(state.contacts, rot_nom)
        # Expected body pose after the step (for the reach test of the stepping leg).
        p_after = p_nom.copy()
        p_after[:2] += 0.25 * self.stride * state.heading
        radius = kin.radius[leg]

        def reachable(p: np.ndarray, n: np.ndarray) -> bool:
            hip = p_after + rot_nom @ kin.hip[leg]
            dist = float(np.linalg.norm(p + radius * n - hip))
            lo, hi = kin.reach[leg]
            return lo * 1.15 <= dist <= hi * 0.88

        search = search_footholds(
            self.terrain, target_xy, state.heading, radius, kin.leg_length, reachable, opt.foothold
        )
        if not search.candidates:
            raise PlanningFailure(
                f"no foothold near ({target_xy[0]:.3f}, {target_xy[1]:.3f}): "
                f"{search.considered} spots, {search.describe_rejections()}"
            )
        ranked = self._rerank(state, leg, search.candidates)
        here = state.contacts[leg].position
        if np.linalg.norm(ranked[0].position[:2] - here[:2]) < 0.015:
            return None
        shrunk_planes = halfplanes(reg.region.vertices, self.margin)
        failures = []
        for fh in ranked[: max(3, opt.foothold.rerank)]:
            touchdown = Contact(fh.position, fh.normal, fh.mu, name=leg)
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
                )
            except PlanningFailure as exc:
                failures.append(
                    f"foothold ({fh.position[0]:.3f}, {fh.position[1]:.3f}): {exc.reason}"
                )
                continue
            try:
                step = self._solve_step(
                    state, leg, rest_legs, reg, shrunk_planes, touchdown, swing, p_nom, rot_nom
                )
            except PlanningFailure as exc:
                failures.append(
                    f"foothold ({fh.position[0]:.3f}, {fh.position[1]:.3f}): {exc.reason}"
                )
                continue
            step.candidates = search.considered
            step.rejected = dict(search.rejected)
            return step
        raise PlanningFailure(_clip("; ".join(failures[:2]), 400))

    def future_radius(self, state: CrawlState, leg: str, foothold: Contact) -> float:
        """The look-ahead of a foothold: the radius (m) of the region the next step will rely
        on once ``leg`` lands on ``foothold``, the next leg being the one the leg-choice rule
        picks then (the first whose region has the margin). ``inf`` when no leg is left to
        lift (the walk is done), ``-inf`` when none could be lifted."""
        contacts = dict(state.contacts)
        contacts[leg] = foothold
        after = CrawlState(
            state.q,
            contacts,
            state.safe_set,
            state.step_index + 1,
            state.start,
            state.goal,
            state.heading,
            state.settled,
        )
        lags = self.remaining_legs(after)
        if not lags:
            return math.inf
        for nxt in self.leg_choice.order(lags, lambda x: self.stance_region(contacts, x).radius):
            r = self.stance_region(contacts, nxt).radius
            if r > self.margin:
                return r
        return -math.inf

    def _rerank(self, state: CrawlState, leg: str, cands: list[Foothold]) -> list[Foothold]:
        """Re-rank the best few footholds by the margin of the 3-foot region of the step after
        (the leg the leg-choice rule predicts lifts next)."""
        k = self.options.foothold.rerank
        head, tail = cands[:k], cands[k:]
        scored = []
        for fh in head:
            touchdown = Contact(fh.position, fh.normal, fh.mu, name=leg)
            future_radius = self.future_radius(state, leg, touchdown)
            future = min(future_radius, 3 * self.margin) if future_radius > -math.inf else -1.0
            fh.terms["future_radius"] = float(future_radius)
            score = fh.cost - self.options.foothold.w_margin * future / max(self.margin, 1e-9)
            if future <= self.margin:
                score += 100.0
            scored.append((score, fh))
        scored.sort(key=lambda t: t[0])
        return [fh for _, fh in scored] + tail

    def _solve_step(
        self,
        state: CrawlState,
        leg: str,
        rest_legs: list[str],
        reg: PlanningRegion,
        planes: tuple[np.ndarray, np.ndarray],
        touchdown: Contact,
        swing: SwingTrajectory,
        p_nom: np.ndarray,
        rot_nom: np.ndarray,
    ) -> Step:
        kin, opt = self.kin, self.options
        centres = self._centres(state.contacts)
        held = {x: centres[x] for x in rest_legs}
        eps = 2e-4  # m of extra margin in the QP so that the exact checks pass
        nrm, off = planes[0], planes[1] - eps
        samples = [ComSample(dict(centres), nrm, off, "lift-off")]
        idx_mid = len(swing.s) // 2
        for i, name in ((idx_mid, "mid-swing"), (len(swing.s) - 1, "touchdown")):
            feet = dict(held)
            feet[leg] = swing.centers[i]
            samples.append(ComSample(feet, nrm, off, name))
        swing_idx = [idx_mid, len(swing.s) - 1]
        target = reg.centre
        res: PoseResult | None = None
        swing_q: list[np.ndarray] = []
        swing_com = swing_margins = None
        for _round in range(4):
            res = solve_body_pose(
                kin, state.q, samples, p_nom, rot_nom, opt.pose, com_target=target
            )
            if not res.success:
                raise PlanningFailure(f"body pose QP: {res.message}")
            # Check the CoM at every swing sample (the CoM moves with the leg).
            swing_q, swing_com, why = swing_configs(kin, res.q, leg, swing)
            if why is not None:
                raise PlanningFailure(f"swing: {why}")
            swing_margins = reg.region.margin(swing_com[:, :2])
            bad = np.flatnonzero(swing_margins < self.margin)
            if bad.size == 0:
                break
            # Adjust: hold the offending sample in the QP too, and ask for more margin.
            i = int(bad[np.argmin(swing_margins[bad])])
            if i in swing_idx:
                off = off - (self.margin - float(swing_margins[i])) - 1e-3
                for smp in samples:
                    smp.offsets = off
            else:
                feet = dict(held)
                feet[leg] = swing.centers[i]
                samples.append(ComSample(feet, nrm, off, f"swing s={swing.s[i]:.2f}"))
                swing_idx.append(i)
        else:
            assert swing_margins is not None
            i = int(np.argmin(swing_margins))
            raise PlanningFailure(
                f"swing: the CoM leaves the region shrunk by the margin at s={swing.s[i]:.2f} "
                f"(margin {swing_margins[i]:.4f} m < {self.margin:.4f} m) after 4 adjustments"
            )
        assert res is not None and swing_com is not None and swing_margins is not None
        # The body shift from the current pose to the lift-off pose (all feet down).
        safe_after = reg.shrunk(self.margin)
        hull = convex_hull(np.vstack((state.safe_set, safe_after)))
        shift_q, shift_com, shift_margin = self._shift(state, res.q, centres, hull)
        return Step(
            leg=leg,
            foothold=touchdown.position.copy(),
            normal=touchdown.normal.copy(),
            mu=touchdown.mu,
            lift_off_margin=float(reg.region.margin(res.coms[0][:2])),
            min_swing_margin=float(np.min(swing_margins)),
            region=reg.region,
            shift_region=hull,
            q_lift_off=res.q,
            shift_q=shift_q,
            swing_q=swing_q,
            swing_feet=swing.lowest[swing.frame_index],
            shift_coms=shift_com,
            swing_coms=swing_com[swing.frame_index],
            shift_margins=shift_margin,
            swing_margins=swing_margins[swing.frame_index],
        )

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
        stands at the goal facing along the heading."""
        h = state.heading
        yaw = math.atan2(h[1], h[0])
        r2 = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
        mean_offset = np.mean([self.nominal_offsets[leg] for leg in LEGS], axis=0)
        centre = np.mean([state.contacts[leg].position[:2] for leg in LEGS], axis=0)
        return float(np.linalg.norm(centre - (state.goal + r2 @ mean_offset)))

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
        return CrawlState(
            q,
            contacts,
            safe,
            state.step_index + 1,
            state.start,
            state.goal,
            state.heading,
            dict(state.settled),
        )

    # --- whole walk ----------------------------------------------------------------------------
    def plan(self, start: Sequence[float] | np.ndarray, goal: Sequence[float] | np.ndarray) -> Plan:
        """A whole crawl from ``start`` to ``goal`` (xy, m). Never raises for a terrain that
        cannot be crossed: returns the partial plan with ``status="failed"`` and the reason."""
        opt = self.options
        s, g = _xy(start, "start"), _xy(goal, "goal")
        plan = Plan(self.robot.source, self.terrain.spec, self.margin, opt.dt, s, g, "failed", None)
        plan.extra["planner"] = {
            "region_method": opt.region_method,
            "stride": self.stride,
            "clearance": self.clearance,
        }
        t_start = time.perf_counter()
        try:
            state = self.initial_state(s, g)
        except PlanningFailure as exc:
            plan.reason = exc.reason
            return plan
        self._emit_stand(plan, state)
        dist = float(np.linalg.norm(g - s))
        done = 0.0
        step_times = []
        while True:
            if len(plan.steps) >= opt.max_steps:
                plan.reason = f"gave up after {opt.max_steps} steps (options.max_steps)"
                break
            try:
                step = self.next_step(state)
            except PlanningFailure as exc:
                plan.reason = exc.reason
                break
            if step is None:
                break
            step_times.append(step.seconds)
            self._emit_step(plan, state, step)
            state = self.apply(state, step)
            plan.steps.append(step)
            if opt.progress is not None:
                left = self.distance_to_goal(state)
                done = max(done, 1.0 - left / dist if dist > 0 else 1.0)  # never backwards
                opt.progress(len(plan.steps), max(0.0, min(1.0, done)))
        if plan.reason is None:
            try:
                state = self._final_stand(plan, state)
            except PlanningFailure as exc:
                plan.reason = f"final stand: {exc.reason}"
        base_err = self.distance_to_goal(state)
        if plan.reason is None:
            if base_err <= self.goal_tolerance:
                plan.status = "reached"
            else:
                plan.reason = (
                    f"stopped with the feet centred {base_err:.3f} m from their place at the "
                    f"goal (tolerance {self.goal_tolerance:.3f} m)"
                )
        plan.extra["stats"] = {
            "seconds": time.perf_counter() - t_start,
            "step_seconds_median": float(np.median(step_times)) if step_times else None,
            "regions": self.region_count,
            "region_seconds": self.region_seconds,
            "min_margin": min((f.margin for f in plan.frames), default=None),
            "distance_to_goal": base_err,
        }
        return plan

    def _final_stand(self, plan: Plan, state: CrawlState) -> CrawlState:
        safe = self._four_foot_safe_set(state.contacts)
        if len(safe) < 3:
            self._emit_stand(plan, state)
            return state
        rot = self._heading_rotation(state.heading, state.contacts)
        p_nom = self._nominal_base(state.contacts, rot)
        c, _ = largest_inscribed_circle(safe)
        sample = ComSample(self._centres(state.contacts), *_planes(safe), name="final stance")
        res = solve_body_pose(
            self.kin, state.q, [sample], p_nom, rot, self.options.pose, com_target=c
        )
        if not res.success:
            raise PlanningFailure(f"no standing body pose: {res.message}")
        hull = convex_hull(np.vstack((state.safe_set, safe)))
        qs, coms, margins = self._shift(state, res.q, self._centres(state.contacts), hull)
        for q, com, m in zip(qs, coms, margins, strict=True):
            self._add_frame(plan, q, "shift", state.contacts, com, m)
        new = CrawlState(
            res.q, state.contacts, safe, state.step_index, state.start, state.goal, state.heading
        )
        self._emit_stand(plan, new)
        return new

    # --- frames ---------------------------------------------------------------------------------
    def _add_frame(
        self,
        plan: Plan,
        q: np.ndarray,
        phase: str,
        contacts: dict[str, Contact],
        com: np.ndarray,
        margin: float,
        swing_foot: np.ndarray | None = None,
    ) -> None:
        legs = [leg for leg in LEGS if leg in contacts]
        plan.frames.append(
            Frame(
                t=len(plan.frames) * plan.dt,
                q=np.array(q, dtype=float),
                phase=phase,
                stance=legs,
                contacts=[
                    FrameContact(
                        leg, contacts[leg].position, contacts[leg].normal, contacts[leg].mu
                    )
                    for leg in legs
                ],
                com=np.array(com, dtype=float),
                margin=float(margin),
                swing_foot=None if swing_foot is None else np.array(swing_foot, dtype=float),
            )
        )

    def _emit_stand(self, plan: Plan, state: CrawlState) -> None:
        n = max(1, round(self.options.stand_time / plan.dt))
        com = self.kin.com(state.q)
        m = float(_polygon_margin(state.safe_set, com[None, :2])[0]) + self.margin
        for _ in range(n):
            self._add_frame(plan, state.q, "stand", state.contacts, com, m)

    def _emit_step(self, plan: Plan, state: CrawlState, step: Step) -> None:
        assert step.shift_coms is not None and step.shift_margins is not None
        for q, com, m in zip(step.shift_q, step.shift_coms, step.shift_margins, strict=True):
            self._add_frame(plan, q, "shift", state.contacts, com, m)
        rest = {x: state.contacts[x] for x in LEGS if x != step.leg}
        assert step.swing_coms is not None and step.swing_margins is not None
        assert step.swing_feet is not None
        for i, (q, com, m) in enumerate(
            zip(step.swing_q, step.swing_coms, step.swing_margins, strict=True)
        ):
            if i == 0:
                continue  # s = 0 is the lift-off pose, already the last shift frame
            self._add_frame(plan, q, "swing", rest, com, m, step.swing_feet[i])


def _clip(text: str, n: int) -> str:
    return text if len(text) <= n else text[: n - 3] + "..."


def _xy(v: Sequence[float] | np.ndarray, what: str) -> np.ndarray:
    try:
        a = real_array(v, what).reshape(-1)
    except InputError as exc:
        raise InputError(f"{exc}; expected two finite numbers x, y (m)") from None
    if a.shape != (2,):
        raise InputError(f"{what}: expected two finite numbers x, y (m), got {a.size}")
    if np.any(np.abs(a) > MAX_COORDINATE):
        raise InputError(
            f"{what}: {a.tolist()} is outside the coordinate range +-{MAX_COORDINATE:g} m"
        )
    return a


def _planes(poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n, c = edge_normals(poly)
    return n, c - 2e-4


def _polygon_margin(poly: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Signed distance of points to a convex polygon (positive inside)."""
    return signed_distance(poly, pts)


__all__ = [
    "CRAWL_ORDER",
    "REGION_METHODS",
    "CrawlOptions",
    "CrawlPlanner",
    "CrawlState",
    "PlanningFailure",
]
