"""The bridge model of the MD engine: a named choice, resolved in one place.

* ``"constant-force"`` -- the paper's Minimal Capillary Model (notes, Eq. BondStretch of the
  paper: bond factor exp(-(E_cb/T) s/s_crit)): a bridge pulls with the constant force
  E_cb/s_crit between contact and rupture, potential E_cb s/s_crit.  The event-driven engine
  writes the linear potential as a staircase of ``n_steps`` equal steps (>= 2); the default
  :data:`wetgran.tolerances.MD_N_STEPS` is the converged staircase of the dense-regime chart.
* ``"square-well"`` -- the hysteretic square well (``n_steps = 1``): a *different model*
  with a flat bond factor inside the range, used only when asked for, and labelled.

Dry runs (no bridges) report ``bridge = "none"``.
"""
from __future__ import annotations

from ..tolerances import MD_N_STEPS

CONSTANT_FORCE = "constant-force"
SQUARE_WELL = "square-well"
NONE = "none"
#: the bridge models a caller may ask for
BRIDGE_MODELS = (CONSTANT_FORCE, SQUARE_WELL)
DEFAULT_BRIDGE = CONSTANT_FORCE


def resolve_bridge(bridge: str | None = None, n_steps: int | None = None) -> tuple[str, int]:
    """Return ``(bridge, n_steps)`` with the defaults filled in, or raise ``ValueError``.

    Parameters
    ----------
    bridge : str or None
        ``"constant-force"`` or ``"square-well"``; None: constant force, unless
        ``n_steps == 1`` (a single step *is* the square well).
    n_steps : int or None
        Staircase steps [-]: >= 2 for the constant force (default
        :data:`~wetgran.tolerances.MD_N_STEPS`); 1 (or None) for the square well.
    """
    if n_steps is not None:
        if isinstance(n_steps, bool) or not float(n_steps).is_integer():
            raise ValueError(f"n_steps must be an integer, got {n_steps!r}")
        n_steps = int(n_steps)
    if bridge is None:
        bridge = SQUARE_WELL if n_steps == 1 else DEFAULT_BRIDGE
    if bridge not in BRIDGE_MODELS:
        raise ValueError(f"bridge must be one of {', '.join(repr(b) for b in BRIDGE_MODELS)}, got {bridge!r}")
    if bridge == SQUARE_WELL:
        if n_steps not in (None, 1):
            raise ValueError(f"n_steps must be 1 for bridge='square-well' (a single step), got {n_steps}; "
                             "use bridge='constant-force' for a staircase")
        return SQUARE_WELL, 1
    if n_steps is None:
        return CONSTANT_FORCE, MD_N_STEPS
    if n_steps < 2:
        raise ValueError(f"n_steps must be an integer >= 2 for bridge='constant-force', got {n_steps} "
                         "(n_steps = 1 is the square well: bridge='square-well')")
    return CONSTANT_FORCE, n_steps


def bridge_of(n_steps: int, dry: bool) -> str:
    """The model name of an engine state with ``n_steps`` steps."""
    if dry:
        return NONE
    return SQUARE_WELL if int(n_steps) == 1 else CONSTANT_FORCE
