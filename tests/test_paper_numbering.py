"""The app and the documents cite the paper's printed numbers ("Fig. 14", "Eq. (74)"), not its
LaTeX labels; the labels live only in the table of docs/theory.md ("The paper's numbering"), and
that table's numbers are derived here again from the paper's source where it is at hand."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
THEORY = ROOT / "docs" / "theory.md"
PAPER_NAME = "fingerle-herminghaus-2008-eos-wet-granular.tex"
SECTION = "## The paper's numbering"


def _split_theory():
    text = THEORY.read_text()
    start = text.index(SECTION)
    end = text.find("\n## ", start + len(SECTION))
    end = len(text) if end < 0 else end
    return text[:start] + text[end:], text[start:end]


def _table():
    """label -> printed number, from the table of docs/theory.md."""
    out = {}
    for line in _split_theory()[1].splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 3 or not cells[0].startswith("`"):
            continue
        labels = re.findall(r"`([^`]+)`", cells[0])
        m = re.match(r"(Figs?|Eqs?|Table)\.?\s*(.*)", cells[1])
        kind = {"Fig": "Fig", "Figs": "Fig", "Eq": "Eq", "Eqs": "Eq", "Table": "Table"}[m.group(1)]
        nums = re.findall(r"\(?([A-Z]?\d+|[IVX]+)(?:\(([ab])\))?\)?", m.group(2))
        for i, lab in enumerate(labels):
            out[lab] = (kind, nums[min(i, len(nums) - 1)][0])
    return out


def _sources():
    files = sorted((ROOT / "app").rglob("*.py")) + sorted((ROOT / "app").rglob("*.md"))
    files += sorted((ROOT / "docs").glob("*.md")) + sorted((ROOT / "docs").glob("*.py"))
    for f in files:
        yield f, (_split_theory()[0] if f == THEORY else f.read_text())


def test_the_table_lists_the_cited_labels():
    table = _table()
    assert table["chpEqStGraphicSchleife"] == ("Fig", "14")
    assert table["FinalPressureExpression"] == ("Eq", "74")
    assert len(table) >= 30


def test_no_label_citations_outside_the_table():
    labels = [lab for lab in _table() if not re.fullmatch(r"E\d+", lab)]   # E1..E10 are too short to tell
    word = re.compile(r"(?<![\w/.])(" + "|".join(map(re.escape, labels)) + r")(?![\w])")
    latex = re.compile(r"chpEq|\\label\{|\\ref\{|\bFigs?\.\s+[A-Za-z]{3,}|\bEqs?\.\s+[A-Za-z]{3,}")
    bad = []
    for f, text in _sources():
        for n, line in enumerate(text.splitlines(), 1):
            m = latex.search(line) or word.search(line)
            if m:
                bad.append(f"{f.relative_to(ROOT)}:{n}: {m.group(0)!r}")
    assert not bad, "cite the printed number (docs/theory.md, The paper's numbering):\n" + "\n".join(bad)


def test_the_scan_finds_a_label_citation():
    latex = re.compile(r"chpEq|\bFigs?\.\s+[A-Za-z]{3,}")
    assert latex.search("the isotherms (Fig. chpEqStGraphicSchleife)")
    assert not latex.search("the isotherms (Fig. 14)")


def _paper():
    for base in (ROOT / "shared" / "paper", ROOT.parent / "shared" / "paper"):
        if (base / PAPER_NAME).is_file():
            return (base / PAPER_NAME).read_text()
    return None


def _number(src):
    """label -> (kind, printed number) as a REVTeX build numbers them."""
    tok = re.compile(r"\\begin\{(equation\*?|eqnarray\*?|align\*?|figure\*?|table\*?|array|minipage)\}"
                     r"|\\end\{(equation\*?|eqnarray\*?|align\*?|figure\*?|table\*?|array|minipage)\}"
                     r"|\\label\{([^}]*)\}|\\nonumber|\\\\|\\section\{|\\appendix")
    src = "\n".join(line.split("%")[0] if "\\%" not in line else line for line in src.splitlines())
    out, cur, depth, labels, nonum = {}, None, 0, [], False
    count = {"Eq": 0, "Fig": 0, "Table": 0}
    app, sec = False, 0
    numbered = ("equation", "eqnarray", "align")

    def close_line():
        nonlocal labels, nonum
        if not nonum:
            count["Eq"] += 1
            num = f"{chr(ord('A') + sec - 1)}{count['Eq']}" if app else str(count["Eq"])
            for lab in labels:
                out[lab] = ("Eq", num)
        labels, nonum = [], False

    for m in tok.finditer(src):
        t = m.group(0)
        if t == "\\appendix":
            app, sec = True, 0
        elif t == "\\section{":
            if app:
                sec += 1
                count["Eq"] = 0
        elif m.group(1):
            if m.group(1) in ("array", "minipage"):
                depth += 1
            elif cur is None:
                cur, labels, nonum = m.group(1), [], False
                if cur.startswith("figure"):
                    count["Fig"] += 1
                elif cur.startswith("table"):
                    count["Table"] += 1
        elif m.group(2):
            if m.group(2) in ("array", "minipage"):
                depth -= 1
            elif m.group(2) == cur:
                if cur in numbered:
                    close_line()
                cur = None
        elif m.group(3) is not None:
            if cur in numbered:
                labels.append(m.group(3))
            elif cur and cur.startswith("figure"):
                out[m.group(3)] = ("Fig", str(count["Fig"]))
            elif cur and cur.startswith("table"):
                out[m.group(3)] = ("Table", "I II III IV V".split()[count["Table"] - 1])
        elif t == "\\nonumber" and cur in ("eqnarray", "align"):
            nonum = True
        elif t == "\\\\" and cur in ("eqnarray", "align") and depth == 0:
            close_line()
    return out


def test_the_table_numbers_are_the_papers():
    src = _paper()
    if src is None:
        pytest.skip("the paper's source (shared/paper) is not in this checkout")
    assert not re.search(r"\\begin\{subequations\}|\\tag\{|\\setcounter\{equation", src)
    printed = _number(src)
    table = _table()
    wrong = {lab: (table[lab], printed.get(lab)) for lab in table if printed.get(lab) != table[lab]}
    assert not wrong, wrong
