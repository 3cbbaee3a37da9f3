"""What the package asks of a model: the :class:`Model` protocol.

A model is a set of physical parameters that reduces to the one engine input, a
:class:`~vibroimpact.LinearSystem`. :class:`~vibroimpact.OneDOF` and :class:`~vibroimpact.TwoDOF`
are models; so is any class with the three methods below, without inheriting from anything.
Functions that only integrate (:func:`vibroimpact.simulate`) take a model or a bare
``LinearSystem``; those that change parameters (sweeps, continuation, loop design) need a model.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

if TYPE_CHECKING:
    from typing import Self

    from .system import LinearSystem

__all__ = ["Model"]


@runtime_checkable
class Model(Protocol):
    """A model: named physical parameters that give a :class:`~vibroimpact.LinearSystem`.

    ``isinstance(obj, Model)`` checks that the three methods exist (not their signatures).

    Examples
    --------
    >>> import vibroimpact as vi
    >>> from vibroimpact.models import Model
    >>> model = vi.preset("paper-1dof")
    >>> isinstance(model, Model), isinstance(model.system(), Model)
    (True, False)
    >>> model.replace(q=-0.01).parameters()["q"]
    -0.01
    """

    def system(self) -> LinearSystem:
        """Return the model as the engines' input, in force units."""
        ...

    def replace(self, **overrides: Any) -> Self:
        """Return a copy with the named parameters changed (unknown names: ParameterError)."""
        ...

    def parameters(self) -> dict[str, Any]:
        """Return the physical parameters by name, as keyword arguments that rebuild the model."""
        ...
