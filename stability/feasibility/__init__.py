"""Direct CoM feasibility tests and force witnesses (no region).

Modules, each importing only those below it: ``query`` (``is_feasible``) and ``witness``
(``force_witness``) -> ``inputs`` (validation) and ``conic`` (cached per-stance problems) ->
``certificates`` (verified answers without a solve), ``max_margin`` (the one construction of the
max-margin problem), ``margins`` -> ``solver`` (clarabel plumbing).
"""

from stability.feasibility.query import is_feasible
from stability.feasibility.witness import ForceWitness, force_witness

__all__ = ["ForceWitness", "force_witness", "is_feasible"]
