"""Plain data classes for the grader's and the worker's start-up path, without
:mod:`dataclasses`.

Importing :mod:`dataclasses` imports :mod:`inspect` (with ``ast``, ``dis``,
``tokenize``), and each class it builds costs a signature of its ``__init__``: about
20 ms of a grade's start on this machine, paid twice (the grader, then the worker,
before its first answer). :func:`record` builds the part of a data class the framework
uses: ``__init__`` (with defaults, and ``field(default_factory=...)``), ``__repr__``,
``__eq__`` (between instances of the same class), ``__match_args__``, and with
``frozen=True`` attributes that cannot be set again and a ``__hash__`` of the fields.
Fields are the class's own annotations, in order (no inheritance of fields, no
``ClassVar``, no ``InitVar``). For the type checker :func:`record` is
:func:`dataclasses.dataclass` (docs/design-notes.md, item 89).
"""

from __future__ import annotations

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing
if TYPE_CHECKING:
    from dataclasses import dataclass as record
    from dataclasses import field
else:

    class _Field:
        __slots__ = ("factory",)

        def __init__(self, factory):
            self.factory = factory

    def field(*, default_factory):
        """A field whose default is made anew for each instance by ``default_factory``."""
        return _Field(default_factory)

    class _Unset:
        """The default of a field that has a factory (not given: the factory is called)."""

        def __repr__(self):
            return "<unset>"

    _UNSET = _Unset()

    def record(cls=None, /, *, frozen=False):
        """``cls`` with ``__init__``, ``__repr__`` and ``__eq__`` made from its annotated
        fields (``@record`` or ``@record(frozen=True)``)."""

        def wrap(cls):
            return _build(cls, frozen)

        return wrap if cls is None else wrap(cls)

    def _build(cls, frozen: bool):
        names = tuple(cls.__dict__.get("__annotations__", {}))
        scope = {"_UNSET": _UNSET, "_set": object.__setattr__}
        parameters, body = [], []
        seen_default = False
        for name in names:
            default = cls.__dict__.get(name, _UNSET)
            if isinstance(default, _Field):
                scope[f"_factory_{name}"] = default.factory
                parameters.append(f"{name}=_UNSET")
                value = f"_factory_{name}() if {name} is _UNSET else {name}"
                delattr(cls, name)
                seen_default = True
            elif default is not _UNSET:
                scope[f"_default_{name}"] = default
                parameters.append(f"{name}=_default_{name}")
                value = name
                seen_default = True
            else:
                if seen_default:
                    raise TypeError(f"non-default field {name!r} follows a default one")
                parameters.append(name)
                value = name
            body.append(
                f"    _set(self, {name!r}, {value})" if frozen else f"    self.{name} = {value}"
            )
        source = f"def __init__(self, {', '.join(parameters)}):\n" + ("\n".join(body) or "    pass")
        exec(source, scope)  # the fields' names are the class's own identifiers
        init = scope["__init__"]
        init.__qualname__ = f"{cls.__qualname__}.__init__"
        cls.__init__ = init
        cls.__repr__ = _repr
        cls.__eq__ = _eq
        cls.__match_args__ = names
        cls._record_fields = names
        if frozen:
            cls.__setattr__ = _refuse
            cls.__delattr__ = _refuse
            cls.__hash__ = _hash
        else:
            cls.__hash__ = None  # as a data class that compares by value: unhashable
        return cls

    _showing: set = set()  # ids of records whose repr is being made (a cycle shows "...")

    def _repr(self):
        key = id(self)
        if key in _showing:
            return "..."
        _showing.add(key)
        try:
            shown = ", ".join(f"{name}={getattr(self, name)!r}" for name in self._record_fields)
        finally:
            _showing.discard(key)
        return f"{type(self).__qualname__}({shown})"

    def _values(self) -> tuple:
        return tuple(getattr(self, name) for name in self._record_fields)

    def _eq(self, other):
        if other.__class__ is not self.__class__:
            return NotImplemented
        return _values(self) == _values(other)

    def _hash(self):
        return hash(_values(self))

    def _refuse(self, name, *value):
        raise AttributeError(f"cannot assign to field {name!r} of a frozen record")
