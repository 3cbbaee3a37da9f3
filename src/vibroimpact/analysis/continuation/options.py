"""The step options shared by every continuation: :class:`ContinuationOptions`."""

from __future__ import annotations

from dataclasses import dataclass

from ...errors import ParameterError, check_int, check_real

__all__ = ["ContinuationOptions"]


def _positive_or_none(name: str, value: float | None) -> float | None:
    return None if value is None else check_real(name, value, gt=0.0)


@dataclass(frozen=True)
class ContinuationOptions:
    """Arclength steps and the step limit of a continuation, validated on construction.

    Parameters
    ----------
    ds : float, optional
        First arclength step, in units of the continued parameter (default: the span
        |to - start| / 50).
    ds_min : float, optional
        Smallest step before the continuation gives up (default: span * 1e-6, at most ``ds``).
    ds_max : float, optional
        Largest step (default: span / 20, at least ``ds``).
    max_steps : int, optional
        Most accepted steps (default: 400 for :func:`continue_orbit` and
        :func:`continue_period_doubled`, 200 for :func:`continue_special_point`).

    Raises
    ------
    ParameterError
        If a step is not a positive finite number, ``max_steps`` is not an integer >= 1, or
        the given steps violate ds_min <= ds <= ds_max.

    Examples
    --------
    >>> ContinuationOptions(ds=0.01, max_steps=50).max_steps
    50
    >>> ContinuationOptions(ds=0.1, ds_max=0.01)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    vibroimpact.errors.ParameterError: parameter 'ds' = (None, 0.1, 0.01) is invalid: ...
    """

    ds: float | None = None
    ds_min: float | None = None
    ds_max: float | None = None
    max_steps: int | None = None

    def __post_init__(self) -> None:
        for name in ("ds", "ds_min", "ds_max"):
            object.__setattr__(self, name, _positive_or_none(name, getattr(self, name)))
        if self.max_steps is not None:
            object.__setattr__(self, "max_steps", check_int("max_steps", self.max_steps, ge=1))
        given = [v for v in (self.ds_min, self.ds, self.ds_max) if v is not None]
        if given != sorted(given):
            raise ParameterError(
                "ds", (self.ds_min, self.ds, self.ds_max), "must satisfy ds_min <= ds <= ds_max"
            )

    def steps_limit(self, default: int) -> int:
        """Return ``max_steps``, or ``default`` when it was not given."""
        return default if self.max_steps is None else int(self.max_steps)

    def steps(self, start: float, to: float, scale: float) -> tuple[float, float, float]:
        """Return (ds, ds_min, ds_max) for a continuation from ``start`` to ``to``, scaled.

        The steps are divided by ``scale`` (the parameter's unit in the scaled unknowns).

        Parameters
        ----------
        start, to : float
            The parameter's start and end values (their distance sets the defaults).
        scale : float
            The parameter's scale in the scaled unknowns.

        Returns
        -------
        tuple of float
            The first, smallest and largest step in scaled units.

        Raises
        ------
        ParameterError
            If the defaults and the given steps together violate ds_min <= ds <= ds_max.
        """
        span = abs(to - start)
        ds = span / 50 if self.ds is None else self.ds
        ds_max = max(span / 20, ds) if self.ds_max is None else self.ds_max
        ds_min = min(1e-6 * span, ds) if self.ds_min is None else self.ds_min
        if not ds_min <= ds <= ds_max:
            raise ParameterError("ds", (ds_min, ds, ds_max), "must satisfy ds_min <= ds <= ds_max")
        return ds / scale, ds_min / scale, ds_max / scale
