"""Temperature conventions (theory notes 7).

The paper defines T = <m v_i v_i> (summed over the D components) but writes the kinetic
pressure n T and the Boltzmann factors exp(-V/T).  A *reading* fixes how T enters:

* ``bond``:  the Boltzmann factors of bridged pairs, gamma_b = gamma_u exp(-bond E_cb s/(T s_crit))
  (BondStretch) and alpha of nfrozen (AlphaExponentBelDim), use bond/T;
* ``erf``:   the frozen fraction erf(sqrt(erf E_cb/T)) (Kfrozen);
* ``kinetic``: the kinetic and collision terms n_free (kinetic T)(1 + 2 phi g_c^wet)
  of FinalPressureExpression.

Public conventions: ``literal`` (1, 1, 1): one temperature everywhere, as printed;
``per-dof`` (D, 1, 1): Boltzmann factors use the temperature per degree of freedom T/D,
P and erf stay as printed.  Further readings are used only by the investigation in
docs/theory.md (``validation/conventions.py``).
"""
from __future__ import annotations

from dataclasses import dataclass

from .constants import D
from .domain import check_convention


@dataclass(frozen=True)
class Reading:
    name: str
    bond: float = 1.0
    erf: float = 1.0
    kinetic: float = 1.0


READINGS = {
    "literal": Reading("literal"),
    "per-dof": Reading("per-dof", bond=float(D)),
}

#: Readings examined in the investigation (not public conventions).
INVESTIGATED = {
    **READINGS,
    "per-dof+erf": Reading("per-dof+erf", bond=float(D), erf=float(D)),
    "per-dof-all": Reading("per-dof-all", bond=float(D), erf=float(D), kinetic=1.0 / D),
    "erf-only": Reading("erf-only", erf=float(D)),
}


def reading(convention) -> Reading:
    """The :class:`Reading` of a public convention name (or a Reading passed through)."""
    if isinstance(convention, Reading):
        return convention
    check_convention(convention)
    return READINGS[convention]
