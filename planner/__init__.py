"""crawlstance.planner: plans (``planner.plan``), postures (``planner.posture``) and the
sub-packages ``terrain``, ``crawl``, ``replay``, ``plots``, ``sim`` and ``cli``.

Nothing is imported here: ``import planner.crawl`` (for example) loads only what it needs.
"""

__all__: list[str] = []
