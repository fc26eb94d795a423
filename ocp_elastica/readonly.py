"""Read-only dicts and lists, nested: a validated Problem's tables (:mod:`ocp_elastica.problem`) and a Solution's
records (:mod:`ocp_elastica.solution`). Every write raises ``TypeError`` with the class's ``read_only`` message
(how to get a changed copy); ``dict(d)``, ``list(v)`` and :func:`thaw` are plain copies; pickle and copy work."""

from __future__ import annotations

from itertools import chain
from typing import Any

LEAVES = frozenset({float, int, bool, str, type(None)})  # immutable items: kept as they are, not walked


def _read_only(self, *args: Any, **kwargs: Any) -> Any:
    raise TypeError(self.read_only)


class ReadOnlyDict(dict):
    """A dict whose every write raises ``TypeError(self.read_only)``; its dicts and lists are read-only too, of the
    pair of classes ``kinds`` (:func:`pair`). Equal to the plain dict of its items."""

    __slots__ = ()
    read_only = "read-only"
    kinds: tuple[type, type]

    def __init__(self, data: dict | None = None):
        super().__init__({k: freeze(v, self.kinds) for k, v in (data or {}).items()})

    def __reduce__(self) -> tuple:
        return type(self), (dict(self),)  # pickle and copy rebuild it whole, not item by item

    __setitem__ = __delitem__ = __setattr__ = __delattr__ = __ior__ = _read_only
    clear = pop = popitem = setdefault = update = _read_only


class ReadOnlyList(list):
    """A list whose every write raises ``TypeError(self.read_only)``. Equal to the plain list of its items. Its
    constructor is list's (shallow, at C speed: a solution's samples are thousands of short rows): make one of
    nested lists with :func:`freeze`, as :class:`ReadOnlyDict` does for its items."""

    __slots__ = ()
    read_only = "read-only"
    kinds: tuple[type, type]

    def __reduce__(self) -> tuple:
        return type(self), (list(self),)

    __setitem__ = __delitem__ = __iadd__ = __imul__ = _read_only
    append = extend = insert = pop = remove = reverse = sort = clear = _read_only


def pair(dict_type: type[ReadOnlyDict], list_type: type[ReadOnlyList]) -> None:
    """Make ``dict_type`` and ``list_type`` the classes that both wrap their nested dicts and lists in."""
    dict_type.kinds = list_type.kinds = (dict_type, list_type)


def freeze(value: Any, kinds: tuple[type, type]) -> Any:
    """``value`` read-only: a dict or list wrapped in ``kinds`` (dict class, list class), nested ones too; a value
    already of ``kinds`` (read-only throughout) and anything else as it is."""
    kind = type(value)
    if kind in LEAVES or kind in kinds:
        return value
    if isinstance(value, dict):
        return kinds[0](value)
    if isinstance(value, list):
        types = set(map(type, value))
        if LEAVES.issuperset(types):  # numbers (samples): no walk item by item
            return kinds[1](value)
        if types == {list} and LEAVES.issuperset(map(type, chain.from_iterable(value))):  # rows of numbers
            return kinds[1](map(kinds[1], value))
        return kinds[1]([freeze(v, kinds) for v in value])
    return value


def thaw(value: Any) -> Any:
    """A plain, writable deep copy (dicts and lists) of a read-only table or list, Nones kept: to change and wrap
    again (re-validated, or checked by the caller)."""
    if isinstance(value, dict):
        return {k: thaw(v) for k, v in value.items()}
    if isinstance(value, list):
        return list(value) if LEAVES.issuperset(map(type, value)) else [thaw(v) for v in value]
    return value
