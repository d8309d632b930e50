"""The quasistatic crawl planner.

``options`` (CrawlOptions, region method names), ``state`` (CrawlState, PlanningFailure,
Failure), ``route`` (Route: the body route), ``targets`` (nominal foot targets along a route),
``start`` (the start stance), ``regions`` (the planning regions), ``leg_choice`` (the lift-off
leg rule), ``frames`` (frame emission), ``reasons`` (failure records), ``planner``
(CrawlPlanner, state_from), ``footholds``, ``body_pose``, ``swing``, ``kinematics``.
"""

from planner.crawl.leg_choice import LEG_CHOICES, LegChoice, ProgressFirst, crawl_order_for
from planner.crawl.options import CRAWL_ORDER, REGION_METHODS, CrawlOptions
from planner.crawl.planner import POSITION_TOL, YAW_TOL, CrawlPlanner, state_from
from planner.crawl.regions import PlanningRegion
from planner.crawl.route import Route
from planner.crawl.state import CrawlState, Failure, PlanningFailure

__all__ = [
    "CRAWL_ORDER",
    "LEG_CHOICES",
    "POSITION_TOL",
    "REGION_METHODS",
    "YAW_TOL",
    "CrawlOptions",
    "CrawlPlanner",
    "CrawlState",
    "Failure",
    "LegChoice",
    "PlanningFailure",
    "PlanningRegion",
    "ProgressFirst",
    "Route",
    "crawl_order_for",
    "state_from",
]
