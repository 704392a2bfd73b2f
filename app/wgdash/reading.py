"""Which reading of the theory the dashboard starts on, and what the simulation says about
each reading, in one line.  The one place to change either (the header, the convention
selector's default and the URL clamping read them from here)."""
from __future__ import annotations

import wetgran as wg

#: the reading a session starts on (a URL ``convention=`` overrides it)
DEFAULT_CONVENTION = "literal"   # the reading the constant-force validation supports (docs/validation.md)
assert DEFAULT_CONVENTION in wg.CONVENTIONS

#: one line per reading: what direct simulation (docs/validation.md, constant-force bridges) says about it.
SIMULATION_VERDICT = {
    "literal": ("simulation (constant-force bridges): supports this reading's T = m⟨v_x²⟩ and wet P below dry P, "
                "but its P is too high where the MD's turns negative, and it has no loop at s_crit = 0.07 "
                "where the MD coexists up to T_x ≈ 0.25-0.26 (docs/validation.md)."),
    "per-dof": ("simulation (constant-force bridges): excluded: P 2-54 × the dry pressure where the MD's is at most "
                "0.37 of it; the MD's coexistence lies at twice this reading's T_c (docs/validation.md)."),
}


def convention_or_default(value):
    """``value`` if it names a reading, else the default (for URL parameters)."""
    return value if value in wg.CONVENTIONS else DEFAULT_CONVENTION


def header_html(convention):
    """The header line: the reading shown and, in one line, the simulation's verdict on it."""
    import html

    other = next(c for c in wg.CONVENTIONS if c != convention)
    default = " (default)" if convention == DEFAULT_CONVENTION else ""
    return (f'<div class="wg-reading" data-convention="{html.escape(convention)}" style="font-size:0.9em">'
            f'<b>Reading shown: {html.escape(convention)}</b>{default}, the other ({html.escape(other)}) is one '
            f'click away in the sidebar. <span class="wg-verdict" style="color:#555">'
            f'{html.escape(SIMULATION_VERDICT.get(convention, ""))}</span></div>')
