"""Fixtures for the robot tests: our models and, independently, example_robot_data's own loads.

``erd.load`` parses every mesh (0.1 to 4 s a robot): each robot is loaded once per session and
only by the tests that compare against it.
"""

from __future__ import annotations

import functools

import pytest

import robots


@functools.cache
def erd_robot(name: str):
    """example_robot_data's RobotWrapper (full model with collision and visual geometry)."""
    import example_robot_data as erd

    return erd.load(name)


ALL = robots.KNOWN + robots.WITH_ARMS


@pytest.fixture(params=ALL)
def robot_name(request: pytest.FixtureRequest) -> str:
    return request.param


@pytest.fixture
def robot(robot_name: str) -> robots.Robot:
    return robots.load(robot_name)
