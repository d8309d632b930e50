"""The quasistatic crawl planner.

``options`` (CrawlOptions, region method names), ``state`` (CrawlState, PlanningFailure),
``regions`` (the planning regions), ``leg_choice`` (the lift-off leg rule), ``planner``
(CrawlPlanner), ``footholds``, ``body_pose``, ``swing``, ``kinematics``.
"""

from planner.crawl.leg_choice import LEG_CHOICES, LegChoice, ProgressFirst
from planner.crawl.options import CRAWL_ORDER, REGION_METHODS, CrawlOptions
from planner.crawl.planner import CrawlPlanner
from planner.crawl.regions import PlanningRegion
from planner.crawl.state import CrawlState, PlanningFailure

__all__ = [
    "CRAWL_ORDER",
    "LEG_CHOICES",
    "REGION_METHODS",
    "CrawlOptions",
    "CrawlPlanner",
    "CrawlState",
    "LegChoice",
    "PlanningFailure",
    "PlanningRegion",
    "ProgressFirst",
]
