"""Run the constant-force validation in the order that gives answers first (resumable).

    python -m validation.driver          # stages 1-5 below; each is a resumable sweep

Stage 1: coexistence, N = 1024, seed 0; 2: studies 4, 5, 5i; 3: studies 7 (Binder), 5c;
4: studies 3, 5h, 5b; 5: coexistence N = 2048, seed 1,
the Binder runs (study 7), s_crit = 0.03 and the extra seeds of study 2h.  Same result files as
``python -m validation.run_all`` (the points are the studies' own, so keys match).
"""
from __future__ import annotations

import sys

from . import common, s6_coexistence
from .cost import write_cost
from .studies import STUDIES


class _Subset:
    def __init__(self, study, keep):
        self.NAME, self.TASK, self.analyze = study.NAME, study.TASK, study.analyze
        self._keep = keep
        self._study = study

    def points(self, size="full"):
        return [p for p in self._study.points(size) if self._keep(p)]


def stages():
    s6 = s6_coexistence
    main0 = _Subset(s6, lambda p: p["n"] == s6.N_MAIN and p["s_crit"] == 0.07 and p["seed"] == 0)
    large = _Subset(s6, lambda p: p["n"] == s6.N_LARGE)
    scrit2 = _Subset(s6, lambda p: p["s_crit"] != 0.07)
    main1 = _Subset(s6, lambda p: p["n"] == s6.N_MAIN and p["s_crit"] == 0.07 and p["seed"] == 1)
    return [[main0], [STUDIES["s4"], STUDIES["s5"], STUDIES["s5i"]], [STUDIES["s7"], STUDIES["s5c"]],
            [STUDIES["s3"], STUDIES["s5h"], STUDIES["s5b"]], [large, main1, STUDIES["s7"], scrit2, STUDIES["s2h"]]]


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    only = {int(a) for a in argv} if argv else None
    for k, stage in enumerate(stages(), 1):
        if only and k not in only:
            continue
        for st in stage:
            res, _ = common.run(st, "full", n_workers=2, progress=False)
            print(f"stage {k} {st.NAME}: {res.ok} ran, {res.skipped} skipped, {res.failed} failed", flush=True)
            for e in res.errors[:3]:
                print("  ", e, flush=True)
    write_cost("full")
    return 0


if __name__ == "__main__":
    sys.exit(main())
