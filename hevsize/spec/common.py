"""Shared machinery of the specification files: strict models, YAML reading, error lines.

Every model forbids unknown keys, so a misspelt field is an error rather than a silently
ignored default. Errors come out as `hevsize.errors.InputError` with one line per problem,
each naming the file, the dotted field path and the problem::

    car.yaml: glider.mass_kg: must be at least 100
"""

from __future__ import annotations

import difflib
import re
import types
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TypeVar, Union, get_args, get_origin

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError

from hevsize.errors import InputError, located

#: Heaviest vehicle any spec file may describe, as test, curb or gross mass [kg]. The road
#: vehicles the models cover end at heavy trucks: the heaviest EU combination in
#: international traffic is 44 t (Council Directive 96/53/EC, Annex I, as amended by
#: Directive (EU) 2015/719), the US Interstate limit 80,000 lb = 36.3 t (23 U.S.C. 127(a));
#: 60 t leaves room for the European Modular System combinations of 60 t that some member
#: states allow nationally (96/53/EC, Art. 4(4)).
MAX_VEHICLE_MASS_KG = 60_000.0
#: Lightest test mass an input file may give [kg]: a plausibility bound, below every road
#: vehicle with a powertrain this tool sizes (a light quadricycle, category L6e, may weigh
#: up to 425 kg unladen: Regulation (EU) No 168/2013, Annex I). A mass of 1e-6 kg was
#: sized and reported as met (review).
MIN_VEHICLE_MASS_KG = 100.0
#: Smallest tyre rolling radius an input file may give [m]: a plausibility bound. The
#: smallest passenger-car tyres (145/70 R10: 127 mm rim radius + 101.5 mm sidewall, ETRTO
#: designation) roll at about 0.23 m (truck tyres, 315/80 R22.5, at about 0.53 m; the
#: glider's field allows up to 1 m). A radius of 1e-6 m was sized with overall ratios of
#: 1e-5 (review).
MIN_TYRE_RADIUS_M = 0.15


class StrictModel(BaseModel):
    """Base model: unknown keys, infinities and NaN are errors; instances are immutable.

    Validation is strict, so YAML's scalar types are kept apart: a number field takes an
    int or a float but not ``true`` (Python's bool is an int), a bool field only ``true``
    or ``false`` (not ``"yes"`` or ``1``), a text field no number. YAML has no tuples and
    gives enums by value, so those fields opt out with ``Field(strict=False)`` (their items
    stay strict).
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)


ModelT = TypeVar("ModelT", bound=BaseModel)


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2 exponent floats, refusing a key given twice in
    one mapping (`_no_duplicate_keys`, on the composed document before construction).

    PyYAML follows YAML 1.1, whose floats need a dot and a signed exponent, so ``1e9`` and
    ``1.5e9`` would be read as text; validation is strict, so they would be rejected.
    """

    def get_single_data(self) -> Any:
        node = self.get_single_node()
        if node is None:
            return None
        _no_duplicate_keys(node)
        return self.construct_document(node)


def _no_duplicate_keys(node: yaml.Node) -> None:
    """Raise on a key given twice in one mapping of the composed document (PyYAML keeps
    the last one silently: a glider with ``mass_kg: 1450`` and then ``mass_kg: 2000`` ran
    at 2000 kg, and a second ``targets:`` block dropped the first's targets).

    Checked on the node graph before construction: constructing a merge key (``<<``)
    rewrites the merged mapping in place, so a mapping merged into one built before it
    would hold its own keys and the merged ones at once. Keys brought in by a merge may be
    overridden, as YAML's merge key allows; scalar keys compare by tag and text (``1`` and
    ``"1"`` differ), other keys are left to the constructor. Each node is visited once
    (aliases share nodes)."""
    seen_nodes: set[int] = set()
    stack = [node]
    while stack:
        current = stack.pop()
        if id(current) in seen_nodes:
            continue
        seen_nodes.add(id(current))
        if isinstance(current, yaml.MappingNode):
            first: dict[tuple[str, str], int] = {}
            for key_node, value_node in current.value:
                stack.extend((key_node, value_node))
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                if not isinstance(key_node, yaml.ScalarNode):
                    continue
                key = (key_node.tag, key_node.value)
                if key in first:
                    raise yaml.constructor.ConstructorError(
                        None,
                        None,
                        f"duplicate key {key_node.value!r} (first given on line {first[key] + 1})",
                        key_node.start_mark,
                    )
                first[key] = key_node.start_mark.line
        elif isinstance(current, yaml.SequenceNode):
            stack.extend(current.value)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)

# ----------------------------------------------------------------------------------------
# Reading files and reporting errors
# ----------------------------------------------------------------------------------------


def read_yaml(path: Path) -> Any:
    """Read a YAML file, turning I/O and syntax errors into one-line `InputError`."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(located(str(path), None, "file not found")) from None
    except UnicodeDecodeError:
        raise InputError(located(str(path), None, "not UTF-8 text")) from None
    except OSError as error:
        raise InputError(located(str(path), None, f"cannot read: {error.strerror}")) from None
    try:
        # A SafeLoader: no arbitrary objects.
        return yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else None
        problem = getattr(error, "problem", None) or "invalid YAML"
        if not problem.startswith("duplicate key"):
            problem = f"YAML syntax error: {problem}"
        raise InputError(located(str(path), where, problem)) from None
    except RecursionError:
        raise InputError(located(str(path), None, "nested too deeply to read")) from None


def validate(model: type[ModelT], data: Any, source: str) -> ModelT:
    """Validate `data` against `model`; problems become one `InputError` line each."""
    if not isinstance(data, dict):
        raise InputError(located(source, None, "expected a mapping of fields at the top level"))
    try:
        return model.model_validate(data)
    except ValidationError as error:
        lines = [_describe(model, item, source) for item in error.errors()]
        raise InputError(*lines) from None


@contextmanager
def building(source: str, section: str | None = None) -> Iterator[None]:
    """Re-raise a core constructor's complaint as an `InputError` naming file and section.

    Validation catches what the schema can; a core dataclass checks the physics of the
    values it is built from (gear ratios that do not decrease, a pack too small to reach
    its voltage...). Those complaints name only the core field, so they are prefixed here.
    """
    try:
        yield
    except InputError as error:
        raise InputError(*(located(source, section, p) for p in error.problems)) from None
    except ValueError as error:
        raise InputError(located(source, section, str(error))) from None


def load_file(
    model: type[ModelT], path: str | Path, mistaken: tuple[type[BaseModel], str] | None = None
) -> ModelT:
    """Read the YAML file at `path` and validate it against `model`.

    Parameters
    ----------
    mistaken
        Another kind of file this one may be confused with, and the one-line problem to
        report (``"this is a targets file; use ..."``) when the file has a top-level key
        only that kind has and none only `model` has, instead of a list of unknown fields.
    """
    path = Path(path)
    data = read_yaml(path)
    if mistaken is not None and _is_other_kind(data, model, mistaken[0]):
        raise InputError(located(str(path), None, mistaken[1]))
    return validate(model, data, str(path))


def _is_other_kind(data: Any, model: type[BaseModel], other: type[BaseModel]) -> bool:
    """Whether the top-level keys of `data` are those of `other`'s files, not `model`'s."""
    if not isinstance(data, dict):
        return False
    own, theirs = set(model.model_fields), set(other.model_fields)
    return bool(data.keys() & (theirs - own)) and not data.keys() & (own - theirs)


def did_you_mean(name: str, choices: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the choice closest to a misspelt `name`, else ``""``."""
    close = difflib.get_close_matches(name, list(choices), n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _describe(model: type[BaseModel], item: Any, source: str) -> str:
    """Render one pydantic error as ``file: dotted.field: problem``."""
    loc = [str(part) for part in item["loc"]]
    where = ".".join(loc) or None
    kind = item["type"]
    ctx = item.get("ctx", {})
    if kind == "extra_forbidden":
        problem = "unknown field" + _suggestion(model, loc)
    elif kind == "missing":
        problem = "required field is missing"
    elif kind in _BOUND_WORDS:
        bound_key, words = _BOUND_WORDS[kind]
        problem = f"must be {words} {_number(ctx[bound_key])}"
    elif kind in {"float_parsing", "float_type"}:
        problem = f"must be a number (got {_yaml(item.get('input'))})"
    elif kind in {"int_parsing", "int_type", "int_from_float"}:
        problem = f"must be a whole number (got {_yaml(item.get('input'))})"
    elif kind in {"bool_parsing", "bool_type"}:
        problem = f"must be true or false (got {_yaml(item.get('input'))})"
    elif kind == "model_type":
        problem = f"must be a mapping of {loc[-1] if loc else 'top-level'} fields"
    elif kind == "dict_type":
        problem = "must be a mapping"
    elif kind == "value_error":
        problem = str(ctx.get("error", item["msg"]))
    else:
        problem = item["msg"][:1].lower() + item["msg"][1:]
    return located(source, where, problem)


def _yaml(value: Any) -> str:
    """A scalar as the YAML file spells it: ``true``, ``null``, ``'text'``, ``1.5``."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return "null" if value is None else repr(value)


def _number(value: Any) -> str:
    """Render a bound without a spurious decimal point (0.0 -> '0', 0.5 -> '0.5')."""
    return f"{value:g}" if isinstance(value, int | float) else str(value)


_BOUND_WORDS = {
    "greater_than": ("gt", "greater than"),
    "greater_than_equal": ("ge", "at least"),
    "less_than": ("lt", "less than"),
    "less_than_equal": ("le", "at most"),
}


def _suggestion(model: type[BaseModel], loc: list[str]) -> str:
    """Suggest the closest valid field name for a misspelt key, if one is close."""
    target: type[BaseModel] | None = model
    for part in loc[:-1]:
        field = target.model_fields.get(part) if target else None
        target = _model_in(field.annotation) if field else None
    if target is None or not loc:
        return ""
    return did_you_mean(loc[-1], target.model_fields)


def _model_in(annotation: Any) -> type[BaseModel] | None:
    """The model class of a field annotated ``Model`` or ``Model | None``, else None."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    if get_origin(annotation) in {Union, types.UnionType}:
        models = [m for m in map(_model_in, get_args(annotation)) if m is not None]
        return models[0] if len(models) == 1 else None
    return None
