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

A reading also fixes which simulated temperature its T is (``dof``, docs/validation.md,
"Temperature mapping"): the MD measures T_x = m<v_x^2> (k_B T per degree of freedom) and
T_sum = <m v.v> = D T_x.  ``literal`` reads T as T_x (its bond factors exp(-V/T) are then the
MD's exp(-V/T_x)); ``per-dof`` reads T as the paper's summed T = T_sum, so that its bond factors
exp(-D V/T) are again exp(-V/T_x).  :meth:`Reading.md_temperature` and
:meth:`Reading.theory_temperature` convert between the two scales.
"""
from __future__ import annotations

from dataclasses import dataclass

from .constants import D
from .domain import check_convention


@dataclass(frozen=True)
class Reading:
    """How T enters the theory (``bond``, ``erf``, ``kinetic``: the divisors of T in each
    place) and which measured temperature it is: T = ``dof`` x T_x, with T_x = m<v_x^2> the
    simulation's temperature per degree of freedom (``dof`` = 1: T is T_x; ``dof`` = D: T is
    the paper's summed T = <m v_i v_i> = T_sum)."""
    name: str
    bond: float = 1.0
    erf: float = 1.0
    kinetic: float = 1.0
    dof: float = 1.0

    def md_temperature(self, T_theory):
        """The MD temperature T_x = m<v_x^2> [E_cb] at which a simulation meets the theory's
        ``T_theory`` [E_cb] (scalar or array): T_theory under ``literal``, T_theory / D under
        ``per-dof``, whose T is the paper's sum over the D velocity components,
        T = <m v.v> = D m<v_x^2>; its Boltzmann factors exp(-D V/T) are then exp(-V/T_x), the
        bonds' factors in the MD (docs/validation.md, "Temperature mapping")."""
        return T_theory / self.dof

    def theory_temperature(self, T_x, T_sum=None):
        """The theory's T [E_cb] of a simulation measured at T_x = m<v_x^2> [E_cb] (the inverse
        of :meth:`md_temperature`: T_x under ``literal``, D T_x under ``per-dof``).  A measured
        ``T_sum`` = <m v.v> [E_cb], where given (not None), is used as it is by a reading whose T
        is the summed one (``dof`` = D), instead of D T_x.  The same rule converts a standard
        error of T_x (and of T_sum) into that of the theory's T.  None in, None out."""
        if self.dof == float(D) and T_sum is not None:
            return T_sum
        return None if T_x is None else T_x * self.dof


READINGS = {
    "literal": Reading("literal"),
    "per-dof": Reading("per-dof", bond=float(D), dof=float(D)),
}

#: Readings examined in the investigation (not public conventions).
INVESTIGATED = {
    **READINGS,
    "per-dof+erf": Reading("per-dof+erf", bond=float(D), erf=float(D), dof=float(D)),
    "per-dof-all": Reading("per-dof-all", bond=float(D), erf=float(D), kinetic=1.0 / D, dof=float(D)),
    "erf-only": Reading("erf-only", erf=float(D)),
}


def reading(convention) -> Reading:
    """The :class:`Reading` of a public convention name (or a Reading passed through)."""
    if isinstance(convention, Reading):
        return convention
    check_convention(convention)
    return READINGS[convention]
