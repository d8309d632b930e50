"""Direct CoM feasibility tests and force witnesses (no region)."""
