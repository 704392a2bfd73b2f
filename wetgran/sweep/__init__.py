"""Parameter sweeps of the MD engine on dask.distributed.

>>> from wetgran.sweep import expand_grid, run_sweep
>>> pts = expand_grid({"phi": [0.2, 0.4], "seed": [0, 1]}, {"n": 256, "temperature": 0.5})  # doctest: +SKIP
>>> run_sweep(pts, "sweep.csv")                                                              # doctest: +SKIP

CLI: ``python -m wetgran sweep --phi 0.2,0.4 --temperature 0.5 --seeds 0-1 --out sweep.csv``.
"""
from .engine import GridError, ResultWriter, SweepResult, expand_grid, load_results, point_key, run_point, run_sweep
from .tasks import TASKS, md_free_cooling, md_run, register_task

__all__ = ["GridError", "ResultWriter", "SweepResult", "TASKS", "expand_grid", "load_results",
           "md_free_cooling", "md_run", "point_key", "register_task", "run_point", "run_sweep"]
