"""Exception types shared by every layer.

`InputError` is the one error class the command line turns into a one-line message and
exit code 2. Its text must already name the file, the field (or row) and the problem, e.g.
``spec.yaml: vehicle.mass_kg: must be greater than 0``.
"""

from __future__ import annotations


class HevsizeError(Exception):
    """Base class of every error raised on purpose by hevsize."""


class InputError(HevsizeError, ValueError):
    """Bad user input (file, field, row): reported as one line per problem, exit code 2.

    Parameters
    ----------
    problems
        One message per problem, each already naming its file and field.
    """

    def __init__(self, *problems: str) -> None:
        if not problems:
            raise ValueError("InputError needs at least one problem message")
        self.problems: tuple[str, ...] = problems
        super().__init__("\n".join(problems))

    def renamed(self, name: str, as_given: str) -> InputError:
        """The same problems with the field ``name: `` (a library's argument) named
        ``as_given: `` (the option or file field the user wrote), where one names it."""
        return InputError(*(p.replace(f"{name}: ", f"{as_given}: ", 1) for p in self.problems))


def located(source: str | None, where: str | None, problem: str) -> str:
    """Format one problem as ``source: where: problem``, leaving out missing parts.

    >>> located("a.yaml", "vehicle.mass_kg", "must be greater than 0")
    'a.yaml: vehicle.mass_kg: must be greater than 0'
    >>> located(None, "row 3", "time must increase")
    'row 3: time must increase'
    """
    # One line: a library's message may carry newlines (pandas' CSV tokenizer ends its own
    # with one, and the error printed as two lines).
    problem = " ".join(problem.split())
    return ": ".join(part for part in (source, where, problem) if part)
