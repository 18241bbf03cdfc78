"""Method options, declared once.

Every synthesis method has one frozen options class (a subclass of :class:`Options`):
each field is declared with :func:`option` — its default, description, type, allowed
values and bounds — and validated once, when the object is built.  From that single
declaration come

* the registry's option list (:meth:`Options.declared`, shown by ``qcontrol methods``
  and used by scenario validation),
* scenario and keyword validation (:meth:`Options.resolve`: unknown names refused,
  values checked by the shared rules of :mod:`qcontrol.validate`, NumPy scalars accepted
  the same way everywhere),
* the real keyword-only signature of the user function (:func:`takes_options`), so
  ``inspect.signature(qc.saccade)`` and ``help()`` list every option with its default.

An options object is also a read-only mapping (``options["objective"]``), which is how
scenario results store it.

Examples
--------
>>> from dataclasses import dataclass
>>> from qcontrol.synth.options import Options, option
>>> @dataclass(frozen=True)
... class ToyOptions(Options):
...     gain: float = option(1.0, "a gain", kind=float, minimum=0.0)
...     mode: str = option("fast", "how", kind=str, choices=("fast", "slow"))
>>> ToyOptions(gain=2).gain, ToyOptions.resolve({"mode": "slow"}, where="toy").mode
(2.0, 'slow')
>>> ToyOptions.resolve({"colour": "red"}, where="methods[0]")
Traceback (most recent call last):
...
ValueError: methods[0]: unknown option(s) colour; allowed: gain, mode
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

from qcontrol.validate import is_integer, is_real

__all__ = ["Option", "Options", "option", "takes_options"]

_SPEC = "qcontrol.option"


@dataclass(frozen=True)
class Option:
    """One option of a method: name, accepted type(s), default, allowed values.

    Examples
    --------
    >>> from qcontrol.synth.options import Option
    >>> Option("objective", str, "min_switches", choices=("min_switches", "min_time")).check(
    ...     "min_time", where="methods[0]")
    'min_time'
    """

    name: str
    kind: type | tuple[type, ...]
    default: Any
    description: str = ""
    choices: tuple[Any, ...] = ()
    minimum: float | None = None
    maximum: float | None = None
    optional: bool = False  # None allowed

    def check(self, value: Any, *, where: str) -> Any:
        """Return ``value`` validated, or raise ``ValueError`` naming ``where.name``.

        Integers (Python or NumPy) are accepted for ``float`` options and NumPy scalars
        become Python numbers; a ``bool`` is only accepted by a ``bool`` option.

        Examples
        --------
        >>> import numpy as np
        >>> from qcontrol.synth.options import Option
        >>> tick = Option("tick_s", float, None, minimum=0.0, optional=True)
        >>> tick.check(1, where="methods[0]"), tick.check(None, where="methods[0]")   # int -> float
        (1.0, None)
        >>> Option("max_switches", int, None).check(np.int64(6), where="m")
        6
        >>> tick.check(-1e-5, where="methods[0]")
        Traceback (most recent call last):
        ...
        ValueError: methods[0].tick_s: -1e-05 must be >= 0.0
        """
        if value is None and self.optional:
            return None
        kinds = self.kind if isinstance(self.kind, tuple) else (self.kind,)
        if bool in kinds and isinstance(value, bool):
            ok = True
        elif int in kinds and is_integer(value):
            value, ok = int(value), True
        elif float in kinds and is_real(value):
            value, ok = float(value), True
        else:
            ok = not isinstance(value, bool) and isinstance(value, tuple(k for k in kinds
                                                                         if k not in (int, float, bool)))
        if not ok:
            names = " or ".join(k.__name__ for k in kinds) + (" or None" if self.optional else "")
            raise ValueError(f"{where}.{self.name}: {value!r} must be {names}")
        if self.choices and value not in self.choices:
            allowed = ", ".join(repr(c) for c in self.choices)
            raise ValueError(f"{where}.{self.name}: {value!r} is not allowed; choose one of {allowed}")
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"{where}.{self.name}: {value!r} must be finite")
            if self.minimum is not None and value < self.minimum:
                raise ValueError(f"{where}.{self.name}: {value!r} must be >= {self.minimum}")
            if self.maximum is not None and value > self.maximum:
                raise ValueError(f"{where}.{self.name}: {value!r} must be <= {self.maximum}")
        return value


def option(default: Any, description: str, *, kind: type | tuple[type, ...],
           choices: tuple[Any, ...] = (), minimum: float | None = None,
           maximum: float | None = None) -> Any:
    """Declare one field of an :class:`Options` class (``None`` as default: optional).

    Examples
    --------
    >>> from dataclasses import dataclass, fields
    >>> from qcontrol.synth.options import Options, option
    >>> @dataclass(frozen=True)
    ... class Toy(Options):
    ...     pulses: int | None = option(None, "pulse count", kind=int, minimum=1)
    >>> Toy.declared()[0].optional, Toy().pulses
    (True, None)
    """
    spec = dict(kind=kind, description=description, choices=tuple(choices), minimum=minimum,
                maximum=maximum, optional=default is None)
    return dataclasses.field(default=default, metadata={_SPEC: spec})


class Options(Mapping[str, Any]):
    """Base of the frozen options classes: validated once, read-only, a mapping too.

    Subclasses are ``@dataclass(frozen=True)`` with every field declared by
    :func:`option`.

    Examples
    --------
    >>> from qcontrol.synth.saccade.options import SaccadeOptions
    >>> options = SaccadeOptions(objective="min_time")
    >>> options.objective, options["levels"], len(options) == len(SaccadeOptions.declared())
    ('min_time', 'bounded', True)
    >>> options.replace(levels="actuator").levels
    'actuator'
    """

    def __post_init__(self) -> None:
        where = type(self).__name__
        for spec in self.declared():
            object.__setattr__(self, spec.name, spec.check(getattr(self, spec.name), where=where))

    @classmethod
    def declared(cls) -> tuple[Option, ...]:
        """The options as the registry lists them (name, type, default, description).

        Examples
        --------
        >>> from qcontrol.synth.pwm.options import OpenLoopOptions
        >>> [(o.name, o.default) for o in OpenLoopOptions.declared()]
        [('pulses', None), ('lag_compensation', False), ('settle_level', 'nearest')]
        """
        return tuple(Option(f.name, default=f.default, **f.metadata[_SPEC])
                     for f in dataclasses.fields(cls) if _SPEC in f.metadata)

    @classmethod
    def resolve(cls: type[_O], given: Mapping[str, Any], *, where: str) -> _O:
        """An options object from ``given`` (unknown names refused, values checked and
        named as ``where.name``, the rest defaulted).

        Examples
        --------
        >>> from qcontrol.synth.pwm.options import LqrOptions
        >>> LqrOptions.resolve({"sample_rate_hz": 2000}, where="methods[1]").sample_rate_hz
        2000.0
        >>> LqrOptions.resolve({"sample_rate_hz": 10.0}, where="methods[1]")
        Traceback (most recent call last):
        ...
        ValueError: methods[1].sample_rate_hz: 10.0 must be >= 50.0
        """
        known = {spec.name: spec for spec in cls.declared()}
        unknown = sorted(set(given) - set(known))
        if unknown:
            raise ValueError(f"{where}: unknown option(s) {', '.join(map(str, unknown))}; "
                             f"allowed: {', '.join(sorted(known)) or 'none'}")
        return cls(**{name: known[name].check(value, where=where) for name, value in given.items()})

    def replace(self: _O, **changes: Any) -> _O:
        """A copy with some options changed (validated again).

        Examples
        --------
        >>> from qcontrol.synth.pursuit.options import PursuitOptions
        >>> PursuitOptions().replace(tail=False).tail
        False
        """
        return dataclasses.replace(self, **changes)

    # read-only mapping view (how scenario results and reports store the options)
    def __getitem__(self, name: str) -> Any:
        if name not in self._names():
            raise KeyError(name)
        return getattr(self, name)

    def __iter__(self) -> Iterator[str]:
        return iter(self._names())

    def __len__(self) -> int:
        return len(self._names())

    @classmethod
    def _names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))


_O = TypeVar("_O", bound=Options)


def takes_options(options_type: type[Options]) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Give ``function(..., options=...)`` the options of ``options_type`` as keyword-only
    parameters: the wrapper builds (and so validates) the options object from the keywords,
    and its ``__signature__`` lists each option with its default.  A caller holding an
    options object may pass it as ``options=`` (keywords then override it).

    An unknown keyword is a ``TypeError``, as for any Python function; a bad value is a
    ``ValueError`` naming the option.

    Examples
    --------
    >>> import inspect
    >>> import qcontrol as qc
    >>> inspect.signature(qc.saccade).parameters["objective"]
    <Parameter "objective: 'str' = 'min_switches'">
    >>> qc.saccade(qc.Plant.thesis(), 0, 4, objectve="min_time")
    Traceback (most recent call last):
    ...
    TypeError: saccade() got an unexpected keyword argument 'objectve'
    """
    specs = {f.name: f for f in dataclasses.fields(options_type) if _SPEC in f.metadata}

    def decorate(function: Callable[..., Any]) -> Callable[..., Any]:
        own = inspect.signature(function)
        kept = [p for p in own.parameters.values() if p.name != "options"]
        extra = [inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=f.default,
                                   annotation=f.type) for name, f in specs.items()]
        clash = {p.name for p in kept} & set(specs)
        if clash:
            raise TypeError(f"{function.__name__} declares {sorted(clash)} itself and as options")

        @functools.wraps(function)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            given = {name: kwargs.pop(name) for name in list(kwargs) if name in specs}
            base = kwargs.pop("options", None)
            if base is None:
                options = options_type.resolve(given, where=function.__name__)
            elif isinstance(base, options_type):
                options = base.replace(**given) if given else base
            else:
                raise TypeError(f"{function.__name__}(): options={base!r} must be {options_type.__name__}")
            return function(*args, options=options, **kwargs)  # other keywords: Python's own TypeError

        wrapper.__signature__ = own.replace(parameters=[*kept, *extra])  # type: ignore[attr-defined]
        return wrapper

    return decorate
