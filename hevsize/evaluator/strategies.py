"""Registry of the named energy-management strategies and their parameter dataclasses."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from types import MappingProxyType
from typing import Any

from hevsize.errors import InputError, located
from hevsize.evaluator.ecms import EcmsParams
from hevsize.evaluator.rule_based import RuleBasedParams

StrategyParams = EcmsParams | RuleBasedParams

#: Strategy name -> its parameter class (defaults are the documented ones).
STRATEGIES: Mapping[str, type[EcmsParams] | type[RuleBasedParams]] = MappingProxyType(
    {"ecms": EcmsParams, "rule_based": RuleBasedParams}
)


def strategy_params(strategy: str | StrategyParams) -> tuple[str, StrategyParams]:
    """Name and parameters of a strategy given by name (defaults) or by its parameters.

    Raises
    ------
    InputError
        Unknown name; the message lists the valid ones.
    """
    if isinstance(strategy, EcmsParams):
        return "ecms", strategy
    if isinstance(strategy, RuleBasedParams):
        return "rule_based", strategy
    try:
        return strategy, STRATEGIES[strategy]()
    except KeyError:
        valid = ", ".join(STRATEGIES)
        raise InputError(
            located(None, "strategy", f"unknown strategy {strategy!r}; valid: {valid}")
        ) from None


def configured(
    name: str,
    min_engine_on_s: float | None = None,
    min_engine_off_s: float | None = None,
    min_gear_s: float | None = None,
) -> str | StrategyParams:
    """A strategy by name with the minimum engine on- and off-times and the minimum time
    in gear given (None keeps the strategy's own default); the bare name when none is.

    Raises
    ------
    InputError
        Unknown name (`strategy_params`); a minimum time in gear for the rule-based
        strategy (its gear is each option's best at the step; ECMS only).
    """
    _, params = strategy_params(name)
    hold = {
        "min_engine_on_s": min_engine_on_s,
        "min_engine_off_s": min_engine_off_s,
        "min_gear_s": min_gear_s,
    }
    given: dict[str, Any] = {k: v for k, v in hold.items() if v is not None}
    if isinstance(params, RuleBasedParams) and given.pop("min_gear_s", 0.0):
        raise InputError(located(None, "min_gear_s", "a minimum time in gear applies to ECMS only"))
    return replace(params, **given) if given else name
