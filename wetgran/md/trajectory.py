"""HOOMD-blue GSD trajectories of the MD engine (read by OVITO, freud, HOOMD-blue).

Each frame holds the standard HOOMD schema fields:

* ``configuration/box`` = (Lx, Ly, 0, 0, 0, 0) [d], ``configuration/dimensions`` = 2 (a 2D box
  has Lz = 0, HOOMD-blue >= 3), ``configuration/step`` = events processed since creation;
* ``particles/position`` (N,3) float32 in HOOMD's centred box, x in [-Lx/2, Lx/2) [d], z = 0;
  ``particles/velocity`` (N,3) [d/time], ``particles/diameter`` [d], ``particles/mass`` [m],
  ``particles/types`` = ["disc"] (``typeid`` all 0: one type, polydisperse diameters);
* ``bonds/group`` (M,2) the capillary bridges, ``bonds/types`` = ["bridge"].

and, under ``log/wetgran/``, what is needed to continue the run:

* always: ``time`` [time] (float64), ``position`` and ``velocity`` (N,2) float64 (the float32
  schema fields round at 1e-7 L: contacts would overlap), ``bond_steps`` (M,) the staircase
  interval k of each bridge, ``params`` (see :data:`PARAMS`), ``has_state`` (1 or 0);
* with ``state=True`` (default; always in frame 0): ``state/<key>`` for every array of
  :meth:`Simulation.state` -- event queue, cell lists, local times, in-kernel RNG state,
  accumulators -- so that :func:`from_gsd` continues the trajectory **bitwise** (as
  :meth:`Simulation.from_state` does).  Without it a restart rebuilds the event queue from
  the same physical state with a new RNG stream (seeded from ``params``): the same system,
  statistically equivalent continuation, not the same trajectory.

A frame without the engine state costs about 60 bytes per particle, with it about 400.
gsd fills a log key missing from a frame from frame 0, so frame 0 always carries the state
and later light frames are told apart by ``has_state`` = 0.
"""
from __future__ import annotations

import collections
import os

import numpy as np

from . import _kernels as K

#: order of the floats in ``log/wetgran/params``
PARAMS = ("s_crit", "n_steps", "dry", "temperature", "thermostat_rate", "free_cooling", "seed")

_STATE = "wetgran/state/"


def _gsd():
    try:
        import gsd.hoomd
    except ImportError as exc:  # pragma: no cover - gsd is a dependency
        raise RuntimeError("writing GSD needs the gsd package (pip install gsd)") from exc
    return gsd.hoomd


def _centred(pos64: np.ndarray, L: np.ndarray) -> np.ndarray:
    """float32 positions in [-L/2, L/2) (HOOMD's box convention) from engine positions."""
    p = np.mod(pos64, L) - 0.5 * L
    p32 = p.astype(np.float32)
    half = (0.5 * L).astype(np.float32)
    for k in range(2):        # rounding to float32 may reach +L/2
        p32[p32[:, k] >= half[k], k] = -half[k]
        p32[p32[:, k] < -half[k], k] = -half[k]
    return p32


def _params(sim) -> np.ndarray:
    meta = sim._st.meta
    return np.array([sim.s_crit, sim.n_steps, float(sim.dry), sim.temperature_target, sim.thermostat_rate, meta[5], meta[8]])


def _frame(step, L, pos, vel, diam, mass, bonds, bond_steps, time, params, state=None):
    """A gsd.hoomd.Frame from engine arrays (positions at one common time, in [0, L) or unwrapped)."""
    hoomd = _gsd()
    n = len(pos)
    L = np.asarray(L, dtype=np.float64)
    fr = hoomd.Frame()
    fr.configuration.step = int(step)
    fr.configuration.dimensions = 2
    fr.configuration.box = [float(L[0]), float(L[1]), 0.0, 0.0, 0.0, 0.0]
    fr.particles.N = n
    fr.particles.types = ["disc"]
    fr.particles.typeid = np.zeros(n, dtype=np.uint32)
    p3 = np.zeros((n, 3), dtype=np.float32)
    p3[:, :2] = _centred(pos, L)
    fr.particles.position = p3
    v3 = np.zeros((n, 3), dtype=np.float32)
    v3[:, :2] = vel
    fr.particles.velocity = v3
    fr.particles.diameter = np.asarray(diam).astype(np.float32)
    fr.particles.mass = np.asarray(mass).astype(np.float32)
    fr.bonds.N = len(bonds)
    fr.bonds.types = ["bridge"]
    fr.bonds.typeid = np.zeros(len(bonds), dtype=np.uint32)
    fr.bonds.group = np.asarray(bonds).astype(np.uint32).reshape(-1, 2)
    log = {"wetgran/time": np.array([time]), "wetgran/position": np.mod(pos, L),
           "wetgran/velocity": np.array(vel, dtype=np.float64), "wetgran/bond_steps": np.asarray(bond_steps, np.int64),
           "wetgran/params": params, "wetgran/has_state": np.array([1 if state is not None else 0], dtype=np.uint8)}
    if state is not None:
        for k, v in state.items():
            log[_STATE + k] = np.ascontiguousarray(v)
    fr.log = log
    return fr


def make_frame(sim, state: bool = True):
    """A :class:`gsd.hoomd.Frame` of the simulation's current (synchronised) state."""
    st = sim.state()
    # positions are stored at the particles' local times (all equal after run/advance)
    pos = st["pos"] + st["vel"] * (-st["tloc"])[:, None]
    return _frame(st["cnt"][K.C_TOTAL], sim.box, pos, st["vel"], st["diam"], st["mass"], sim.bond_pairs(),
                  sim.bond_steps(), sim.time, _params(sim), st if state else None)


class TrajectoryRecorder:
    """The last ``max_frames`` frames of a running simulation, kept light in memory (positions,
    velocities, bridges; no engine state) and written as GSD on demand (the live panel's
    "download trajectory").  Record after ``advance``/``run`` (positions synchronised).

    Memory: about 40 bytes per particle and frame (N = 2000, 100 frames: 8 MB).  A file of
    light frames opens in OVITO, freud and HOOMD-blue; :func:`from_gsd` continues from any of
    its frames statistically (new RNG stream), not bitwise.
    """

    def __init__(self, max_frames: int = 100):
        if int(max_frames) < 1:
            raise ValueError(f"max_frames must be >= 1, got {max_frames}")
        self.max_frames = int(max_frames)
        self._frames = collections.deque(maxlen=self.max_frames)
        self._sim = None

    def __len__(self):
        return len(self._frames)

    def clear(self):
        self._frames.clear()
        self._sim = None

    def record(self, sim) -> int:
        """Keep the current state of ``sim`` (a different simulation than before clears the buffer)."""
        if self._sim is not sim:
            self.clear()
            self._sim = sim
            st = sim._st
            self._static = (np.array(sim.box, float), st.diam.copy(), st.mass.copy(), _params(sim))
        st = sim._st
        pos = st.pos - st.vel * st.tloc[:, None]    # at the common time (tloc = 0 after advance)
        self._frames.append((int(st.cnt[K.C_TOTAL]), float(sim.time), pos, st.vel.copy(),
                             sim.bond_pairs(), sim.bond_steps()))
        return len(self._frames)

    @property
    def time_span(self) -> float:
        """Simulated time [d sqrt(m/E_cb)] from the first to the last frame held."""
        return self._frames[-1][1] - self._frames[0][1] if len(self._frames) > 1 else 0.0

    def write(self, path) -> int:
        """Write the frames held to ``path`` (overwritten); returns the number of frames."""
        if not self._frames:
            raise ValueError("no frames recorded yet")
        L, diam, mass, params = self._static
        with _gsd().open(path, "w") as f:
            for step, t, pos, vel, bonds, steps in self._frames:
                f.append(_frame(step, L, pos, vel, diam, mass, bonds, steps, t, params))
        return len(self._frames)

    def to_bytes(self) -> bytes:
        """The GSD file of the frames held, as bytes (for a download button)."""
        import tempfile
        with tempfile.TemporaryDirectory() as d:
            p = os.path.join(d, "trajectory.gsd")
            self.write(p)
            with open(p, "rb") as fh:
                return fh.read()


class TrajectoryWriter:
    """An open GSD file that frames are appended to: ``with TrajectoryWriter(p) as w: w.append(sim)``.

    ``mode``: "a" appends (creating the file if needed), "w" starts it afresh.
    """

    def __init__(self, path, mode: str = "a"):
        if mode not in ("a", "w"):
            raise ValueError(f"mode must be 'a' (append) or 'w' (overwrite), got {mode!r}")
        d = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(d):
            raise ValueError(f"path: directory does not exist: {d}")
        self.path = path
        self._f = _gsd().open(path, mode)

    def append(self, sim, state: bool = True) -> int:
        """Append the current state as a frame; returns its frame index.

        The first frame of a file always carries the engine state: gsd readers fill a log
        key missing from a frame from frame 0, so every key must be there.
        """
        f = self._f
        if len(f) == 0:
            state = True
        elif state and not f.file.chunk_exists(frame=0, name="log/" + _STATE + "pos"):
            raise ValueError(f"state: frame 0 of {self.path} has no engine state, so later frames cannot carry "
                             "it (gsd fills missing log keys from frame 0); use state=False or a new file")
        f.append(make_frame(sim, state))
        self._f.flush()
        return len(self._f) - 1

    def close(self):
        self._f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def write_gsd(sim, path, mode: str = "a", state: bool = True) -> int:
    """Append one frame of ``sim`` to the GSD file ``path`` (see the module docstring)."""
    with TrajectoryWriter(path, mode) as w:
        return w.append(sim, state)


def read_frame(path, frame: int = -1):
    """Frame ``frame`` (negative: from the end) of a GSD file, as a gsd.hoomd.Frame."""
    if not os.path.exists(path):
        raise ValueError(f"path: no such GSD file: {path}")
    with _gsd().open(path, "r") as f:
        n = len(f)
        if n == 0:
            raise ValueError(f"path: {path} has no frames")
        if not -n <= frame < n:
            raise ValueError(f"frame must be in [{-n}, {n - 1}] for {path} ({n} frames), got {frame}")
        return f[frame]


def frame_arrays(fr) -> dict:
    """Engine-convention arrays of a frame: positions in [0, L) (float64 when wetgran wrote
    the frame), velocities (N,2), diameters, masses, box (Lx, Ly), bonds (M,2), bond_steps, time.
    """
    box = np.asarray(fr.configuration.box, dtype=np.float64)
    L = box[:2]
    log = fr.log
    if "wetgran/position" in log:
        pos = np.array(log["wetgran/position"], dtype=np.float64)
        vel = np.array(log["wetgran/velocity"], dtype=np.float64)
    else:
        pos = np.mod(np.asarray(fr.particles.position, dtype=np.float64)[:, :2] + 0.5 * L, L)
        vel = np.asarray(fr.particles.velocity, dtype=np.float64)[:, :2].copy()
    n = pos.shape[0]
    bonds = np.asarray(fr.bonds.group, dtype=np.int64).reshape(-1, 2)[: int(fr.bonds.N)]
    steps = np.asarray(log.get("wetgran/bond_steps", np.zeros(len(bonds))), dtype=np.int64)
    t = float(log["wetgran/time"][0]) if "wetgran/time" in log else float("nan")
    return {"positions": pos, "velocities": vel, "box": (float(L[0]), float(L[1])),
            "diameters": np.asarray(fr.particles.diameter, dtype=np.float64).reshape(n).copy(),
            "masses": np.asarray(fr.particles.mass, dtype=np.float64).reshape(n).copy(),
            "bonds": bonds, "bond_steps": steps, "time": t}


def from_gsd(cls, path, frame: int = -1, **overrides):
    """A ``cls`` (:class:`~wetgran.md.Simulation`) continuing from frame ``frame`` of ``path``.

    A frame with the engine state (``log/wetgran/has_state`` = 1) is restored bitwise and
    ``overrides`` are refused.  Otherwise (a light wetgran frame, or a GSD file from another
    program) the physical state is rebuilt with ``cls.from_arrays``; the model parameters come
    from ``log/wetgran/params`` and ``overrides`` (s_crit, n_steps, dry, temperature,
    thermostat_rate, free_cooling, seed, bridge), which a foreign file needs.
    """
    fr = read_frame(path, frame)
    log = fr.log
    if int(np.asarray(log.get("wetgran/has_state", [0]))[0]) == 1:
        if overrides:
            raise ValueError(f"overrides ({', '.join(sorted(overrides))}) cannot be applied to a bitwise restart; "
                             "write the frame with state=False or set them after loading")
        state = {k[len(_STATE):]: np.array(v) for k, v in log.items() if k.startswith(_STATE)}
        sim = cls.from_state(state)
        sim.init_method = "restored from GSD (bitwise)"
        return sim
    a = frame_arrays(fr)
    kw = {}
    if "wetgran/params" in log:
        p = dict(zip(PARAMS, np.asarray(log["wetgran/params"], dtype=float)))
        kw = dict(s_crit=p["s_crit"], n_steps=int(p["n_steps"]), dry=bool(p["dry"]), temperature=p["temperature"],
                  thermostat_rate=p["thermostat_rate"], free_cooling=bool(p["free_cooling"]), seed=int(p["seed"]))
    kw.update(overrides)
    if kw.get("dry"):
        a["bonds"], a["bond_steps"] = None, None
        kw.pop("n_steps", None)
    sim = cls.from_arrays(a["positions"], a["velocities"], a["diameters"], a["box"], masses=a["masses"],
                          bonds=a["bonds"], bond_steps=a["bond_steps"], **kw)
    if np.isfinite(a["time"]):   # the clock and the event count go on from the frame's
        sim._st.acc[K.A_TTOT] = a["time"]
    sim._st.cnt[K.C_TOTAL] = int(fr.configuration.step)
    sim.init_method = "rebuilt from GSD"
    return sim
