"""The quasistatic crawl planner."""

from planner.crawl.planner import *  # noqa: F403
from planner.crawl.planner import CrawlOptions, CrawlPlanner, CrawlState, PlanningFailure

__all__ = ["CrawlOptions", "CrawlPlanner", "CrawlState", "PlanningFailure"]
