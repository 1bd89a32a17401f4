"""The one exception type for bad input: it names the parameter and what is allowed."""

from __future__ import annotations


class ParameterError(ValueError):
    """A parameter outside its allowed range.

    Parameters
    ----------
    name : str
        The parameter, as the user spells it (``alpha``, ``--device``...).
    allowed : str
        What is allowed, in words (``"> 2"``, ``"in (0, 1]"``).
    value : object, optional
        The offending value.
    """

    def __init__(self, name: str, allowed: str, value: object = None) -> None:
        self.name = name
        self.allowed = allowed
        self.value = value
        shown = "" if value is None else f"={value!r}"
        super().__init__(f"invalid {name}{shown}: must be {allowed}")
