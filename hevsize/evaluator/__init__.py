"""Backward (quasi-static) cycle evaluation with energy management.

``evaluate(vehicle, cycle, strategy=...)`` returns a frozen `CycleResult`;
``evaluate_batch(vehicles, cycle, ...)`` evaluates many designs of one architecture.
See docs/evaluator.md.
"""

from hevsize.evaluator.audit import EnergyAudit
from hevsize.evaluator.batch import evaluate_batch
from hevsize.evaluator.candidates import CandidateGrid
from hevsize.evaluator.ecms import EcmsParams
from hevsize.evaluator.points import EngineOnReason, Mode
from hevsize.evaluator.results import STEP_FIELDS, CycleResult, UnmetDemand, UnmetDemandError
from hevsize.evaluator.rule_based import RuleBasedParams
from hevsize.evaluator.run import evaluate
from hevsize.evaluator.strategies import STRATEGIES

__all__ = [
    "STEP_FIELDS",
    "STRATEGIES",
    "CandidateGrid",
    "CycleResult",
    "EcmsParams",
    "EnergyAudit",
    "EngineOnReason",
    "Mode",
    "RuleBasedParams",
    "UnmetDemand",
    "UnmetDemandError",
    "evaluate",
    "evaluate_batch",
]
