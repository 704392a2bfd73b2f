"""The "Validation" tab: the theory against direct simulation, from the result tables that
`validation/` ships in `validation/results/` (found by :func:`wgdash.paths.results_dir`, which
honours ``$WGDASH_RESULTS``; no simulation is rerun here; see docs/validation.md).  The
comparisons of K(T), the isotherms, P/P_dry and the phase diagram are live figures
(:mod:`wgdash.valfigs`); the other studies show their image from docs/img."""
from __future__ import annotations

import csv
import html
import math
import re

import panel as pn

from .paths import DOCS, results_dir

IMG = DOCS / "img"
DOC = DOCS / "validation.md"

#: the columns of the rate-5 isotherm tables (s5_hot, s5_branch)
_S5_RATE5 = [("T_target", "T target", None), ("phi", "φ", None), ("T_sim", "T MD [E_cb]", "T_sim_err"),
             ("P_sim", "P MD [E_cb/d²]", "P_sim_err"), ("R_sim", "P/P_dry MD", "R_sim_err"), ("P_literal", "P literal", None),
             ("K_sim", "K MD", "K_sim_err"), ("K_literal", "K literal", None), ("runs", "seeds", None)]

#: (title, csv file, figure or None, [(column, header, error column or None)]) of each study.
STUDIES = [
    ("0a. Run-length chart: K, T_x, P and |Ψ6| against the age of a run (constant force, n_steps = 16, N = 512, "
     "thermostat rate 1, and rate 5 where the rate column says so; start auto = lattice-born, random = amorphous; "
     "'ageing' = no steady value at the age reached)", "s0_age.csv", "val-age.png",
     [("phi", "φ", None), ("T_target", "T target", None), ("thermostat_rate", "rate", None),
      ("init", "start", None), ("seed", "seed", None),
      ("age", "age reached", None), ("verdict", "verdict", None), ("K_15_45", "K, ages 15–45", None),
      ("K_last", "K, last 10 %", None), ("dK_dlnt", "dK/d ln t", "dK_dlnt_err"), ("P_last", "P, last 10 %", None),
      ("psi6_last", "|Ψ6| at the end", None)]),
    ("0r. Thermostat rate 1 against rate 5 at about the same T_x (constant force, n_steps = 16, N = 512, lattice-born "
     "starts): window means over the ages shown, seed means; dK moved to the rate-1 T_x along the rate-5 slope",
     "s0_rate.csv", "val-rate.png",
     [("phi", "φ", None), ("T_target_rate1", "T target rate 1", None), ("T_target_rate5", "T target rate 5", None),
      ("window_start", "ages from", None), ("window_end", "to", None), ("T_x_rate1", "T_x rate 1", "T_x_rate1_err"),
      ("T_x_rate5", "T_x rate 5", "T_x_rate5_err"), ("K_rate1", "K rate 1", "K_rate1_err"),
      ("K_rate5", "K rate 5", "K_rate5_err"), ("dK_at_Tx", "dK at the rate-1 T_x", None),
      ("dK_at_Tx_sigma", "in errors", None), ("agree", "T_x fixes K", None)]),
    ("0. Which staircase is the paper's constant-force bridge (K, P, T against n_steps)", "s0_staircase.csv",
     "md-staircase-dense.png",
     [("phi", "φ", None), ("T_target", "T target", None), ("n_steps", "n_steps", None), ("T_sim", "T_x MD", "T_sim_err"),
      ("K_sim", "K MD", "K_sim_err"), ("P_sim", "P MD", "P_sim_err")]),
    ("1. Dry equation of state: P/(nT) and the contact value g_c", "s1_dry_eos.csv", "val-dry-eos.png",
     [("phi", "φ", None), ("Z_sim", "P/(nT) MD", "Z_sim_err"), ("Z_theory", "P/(nT) theory", None),
      ("dev_pct", "g_c theory/MD − 1 [%]", "dev_pct_err")]),
    ("2. Near-contact slope Z = −g'(0)/(φ g(0)²)", "s2_contact_slope.csv", "val-contact-slope.png",
     [("phi", "φ", None), ("Z_sim", "Z (g(0) from P)", "Z_sim_err"), ("Z_free", "Z (free fit)", "Z_free_err"),
      ("Z_AO", "Z_AO", None), ("Z_corr", "Z_corr", None)]),
    ("3. Sticky limit: frozen bridge coordination K against s_crit (constant force, n_steps = 16)", "s3_sticky.csv", "val-sticky.png",
     [("phi", "φ", None), ("s_crit", "s_crit [d]", None), ("K_sim", "K MD", "K_sim_err"),
      ("K_sites_theory", "K_sites(φ_o, s_crit)", None)]),
    ("4. Bridge coordination K(T) at φ = 0.75, s_crit = 0.07 (constant force, n_steps = 16)", "s4_k_vs_t.csv", "val-k-vs-t.png",
     [("T_sim", "T MD = m⟨v_x²⟩ [E_cb]", "T_sim_err"), ("K_sim", "K MD", "K_sim_err"),
      ("K_literal", "K theory", None), ("K_sites", "K_sites", None)]),
    ("5. Driven isotherms P(φ) at s_crit = 0.07 (constant force, n_steps = 16, N = 512, thermostat rate 1)", "s5_isotherms.csv", "val-isotherms.png",
     [("T_sim", "T MD [E_cb]", "T_sim_err"), ("phi", "φ", None), ("P_sim", "P MD [E_cb/d²]", "P_sim_err"),
      ("P_literal", "P literal", None), ("P_perdof", "P per-dof", None), ("K_sim", "K MD", "K_sim_err")]),
    ("5h. Hotter isotherms at s_crit = 0.07 (constant force, n_steps = 16, N = 512, thermostat rate 5, one or two "
     "seeds)", "s5_hot.csv", "val-isotherms-hot.png", _S5_RATE5),
    ("5b. The falling branch at N = 1024 (constant force, n_steps = 16, thermostat rate 5, two seeds)", "s5_branch.csv",
     None, _S5_RATE5),
    ("5s. The falling branch at N = 2048 and 8192 (constant force, n_steps = 16, thermostat rate 5, two seeds)",
     "s5_size.csv", None, [("n", "N", None)] + _S5_RATE5),
    ("6. Coexistence by slab runs at s_crit = 0.07 (constant force, n_steps = 16, N = 1024, rate 1)",
     "coexistence.csv", "val-phase-diagram.png",
     [("T_target", "T target", None), ("T_x", "gas T_x", "T_x_err"), ("T_dense", "dense T_x", "T_dense_err"),
      ("phi_gas", "φ gas", "phi_gas_err"), ("phi_dense", "φ dense", "phi_dense_err"),
      ("psi6_dense", "|ψ6| dense", None), ("separated", "separated", None)]),
]


def _num(x):
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _fmt(v, err=None):
    if v is None:
        return "–"
    digits = 4
    if err is not None and err > 0:
        digits = max(2, min(6, 2 - int(math.floor(math.log10(err)))))
        return f"{v:.{digits}f} ± {err:.{digits}f}"
    return f"{v:.{digits}g}"


def table_html(path, columns):
    """HTML table of the chosen columns (value ± error) of one result CSV."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    head = "".join(f"<th>{html.escape(h)}</th>" for _, h, _ in columns)
    body = []
    for r in rows:
        cells = "".join(f"<td>{html.escape(_fmt(_num(r.get(c)), _num(r.get(e)) if e else None) if _num(r.get(c)) is not None or not r.get(c) else str(r.get(c)))}</td>"
                        for c, _, e in columns)
        body.append(f"<tr>{cells}</tr>")
    return (f'<div style="overflow-x:auto"><table class="wg-val-table" style="border-collapse:collapse;font-size:0.85em"><thead><tr>{head}'
            f'</tr></thead><tbody>{"".join(body)}</tbody></table></div>'), len(rows)


def summary_markdown():
    """The "Summary" section of docs/validation.md (one source of truth for the verdicts)."""
    try:
        text = DOC.read_text()
    except OSError:
        return "docs/validation.md not found."
    start = text.find("## Summary")
    if start < 0:
        return "No summary in docs/validation.md."
    end = text.find("\n## ", start + 5)
    part = text[start:end if end > 0 else None].replace("## Summary", "### Summary", 1)
    # the doc's links to its own sections lead nowhere in the tab: their text stays, the link goes
    return re.sub(r"\[([^\]]+)\]\(#[^)]*\)", r"\1", part)


def table_path(fname):
    """(path, label) of a study's table in :func:`wgdash.paths.results_dir`: the current one,
    else the old square-well table (``*_square_well.csv``, labelled as such), else (None, "")."""
    results = results_dir()
    if (results / fname).exists():
        return results / fname, ""
    old = results / fname.replace(".csv", "_square_well.csv")
    if old.exists():
        return old, ("From the old square-well bridge model (the constant-force runs are being redone): "
                     f"{old.name}.")
    return None, ""


def validation_tab():
    """A Column that is filled on first display (cheap to create per session)."""
    col = pn.Column(pn.pane.Markdown("loading the validation tables …"), sizing_mode="stretch_width",
                    css_classes=["wg-validation"])

    def fill():
        if len(col) > 1:
            return
        items = [pn.pane.Markdown(
            "Direct event-driven simulation of the same discs (`wetgran.md`) against the theory, run as "
            "parameter sweeps on dask (`python -m wetgran sweep`, `make validate`). Error bars: one standard "
            "error (block averages and seeds). Details and all tables: `docs/validation.md`.",
            sizing_mode="stretch_width"),
            pn.pane.Markdown(summary_markdown(), sizing_mode="stretch_width")]
        from . import valfigs        # HoloViews is imported when the tab is first shown
        items.append(pn.pane.Markdown(valfigs.KEY, sizing_mode="stretch_width"))
        for title, fname, fig, cols in STUDIES:
            items.append(pn.pane.Markdown(f"### {title}"))
            image = ([pn.pane.PNG(str(IMG / fig), width=820 if fname.startswith("s5") else 560)]
                     if fig and (IMG / fig).exists() else [])
            items.append(valfigs.study_column(fname, image))
            path, label = table_path(fname)
            if path is not None:
                tbl, n = table_html(path, cols)
                if label:
                    items.append(pn.pane.Markdown(f"*{label}*"))
                items.append(pn.pane.HTML(tbl, sizing_mode="stretch_width", css_classes=[f"wg-val-{fname[:2]}"]))
            else:
                items.append(pn.pane.Markdown(f"*{fname} has not been produced (run `make validate`).*"))
        col.objects = items

    col.fill = fill
    return col
