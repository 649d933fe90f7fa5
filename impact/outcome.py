"""When is an impact's outcome settled?  A stop criterion for :meth:`Simulation.run`.

An impact has two answers (paper section 5.2): the particle *rebounds* (it separates and flies
away with a constant velocity, giving e = v_r / v_i, eq. 22) or it *bonds* (the cohesive zone holds
it and its motion dies out).  :class:`OutcomeMonitor` watches the history rows the solver records
and ends the run once either is certain:

* **rebound**: no slave node of the pair touches (no compressive contact force) and none is held by
  a bond (bonded, undamaged to D < 1, with a positive G_c), the centre of mass moves away from the
  substrate (v_z > 0), and this has lasted ``separated_for_s`` (default 3 ns: an elastic particle
  of 16 µm rings with a period of ~20 ns, but once nothing touches, no force can act on it again,
  so its centre-of-mass velocity is final; the wait only guards against a node that is about to
  touch again);
* **bonded**, either (a) the bond has pulled the rebounding particle back ``pullbacks`` times
  (default 2: its centre-of-mass velocity turned from up to down while nodes held) without losing a
  node since: the soft cohesive springs make a bonded particle bob on the interface (period
  ~2 pi sqrt(m / (K A)), ~80 ns for the Table 3 law on a 16 µm particle) and every later pull has
  less energy than the one the bond already survived, so it will not fail; or (b) for
  ``quiet_for_s`` (default 10 ns) without a break, some nodes hold, the particle's kinetic energy
  stays below ``ke_fraction`` (default 0.5 %) of the impact energy and its centre of mass is slow
  (|v_z| < ``v_fraction`` (2 %) of v_i) (at the maximum compression the particle is slow only for
  an instant before it rebounds).

A particle that left the substrate but is pulled back by a stretched bond, or flies back towards
it, is neither: the run goes on.  ``--time-ns`` (``t_end``) stays a cap: if neither is reached
the summary's ``outcome`` is ``undecided`` with the state at the cap.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["OutcomeMonitor"]


@dataclass
class OutcomeMonitor:
    """Callable ``stop_when(sim)`` (see the module docstring); ``outcome`` and ``settled_at_s``
    are set when it fires."""

    body: str = "particle"
    contact: int = 0
    separated_for_s: float = 3e-9
    ke_fraction: float = 5e-3
    quiet_for_s: float = 10e-9
    v_fraction: float = 0.02
    pullbacks: int = 2
    outcome: str | None = None
    settled_at_s: float | None = None
    _apart_since: float | None = field(default=None, repr=False)
    _quiet_since: float | None = field(default=None, repr=False)
    _failed: float = field(default=0.0, repr=False)
    _touched: bool = field(default=False, repr=False)
    _pulls: int = field(default=0, repr=False)
    _vz_prev: float | None = field(default=None, repr=False)
    _failed_calm: float = field(default=0.0, repr=False)

    def __call__(self, sim) -> bool:
        h = sim.history
        return self.update({k: v[-1] for k, v in h.items()}, sim.E0, abs(h[f"{self.body}_vcm_z_m_per_s"][0]))

    def replay(self, history: dict, E0: float) -> None:
        """Feed a recorded history row by row (a resumed run continues the same decision)."""
        v_i = abs(history[f"{self.body}_vcm_z_m_per_s"][0])
        for i in range(len(history["time_s"])):
            if self.update({k: v[i] for k, v in history.items()}, E0, v_i):
                return

    def update(self, row: dict, E0: float, v_i: float) -> bool:
        """One history row: True once the outcome is settled."""
        t = row["time_s"]
        fn = row[f"contact{self.contact}_normal_force_N"]
        holding = row.get(f"contact{self.contact}_holding_nodes", 0.0)
        failed = row.get(f"contact{self.contact}_failed_nodes", 0.0)
        vz = row[f"{self.body}_vcm_z_m_per_s"]
        ke = row[f"{self.body}_KE_J"]
        if fn > 0 or holding > 0:
            self._touched = True
        if not self._touched:
            return False
        # rebound: nothing touches or holds, moving away
        if fn <= 0 and holding == 0 and vz > 0:
            if self._apart_since is None:
                self._apart_since = t
            if t - self._apart_since >= self.separated_for_s:
                return self._settle("rebound", t)
        else:
            self._apart_since = None
        # bonded (a): pulled back `pullbacks` times by the bond without losing a node
        if failed != self._failed:
            self._failed = failed
            self._pulls = 0
        if holding > 0 and self._vz_prev is not None and self._vz_prev > 0 >= vz:
            self._pulls += 1
        self._vz_prev = vz
        if holding > 0 and self._pulls >= self.pullbacks:
            return self._settle("bonded", t)
        # bonded (b): held, slow and quiet for quiet_for_s without a break (at the maximum
        # compression the particle is slow only for an instant before it rebounds)
        calm = holding > 0 and ke < self.ke_fraction * E0 and abs(vz) < self.v_fraction * v_i
        if not calm or self._pulls == 0 and failed != self._failed_calm:
            self._quiet_since = None
            self._failed_calm = failed
        elif self._quiet_since is None:
            self._quiet_since = t
        if self._quiet_since is not None and t - self._quiet_since >= self.quiet_for_s:
            return self._settle("bonded", t)
        return False

    def _settle(self, outcome: str, t: float) -> bool:
        self.outcome = outcome
        self.settled_at_s = float(t)
        return True

    def criterion(self) -> dict:
        """The criterion's settings (for the summary)."""
        return {"separated_for_s": self.separated_for_s, "ke_fraction": self.ke_fraction,
                "quiet_for_s": self.quiet_for_s, "v_fraction": self.v_fraction, "pullbacks": self.pullbacks}

    @staticmethod
    def holding_nodes(extra_state) -> np.ndarray:
        """Mask of the slave nodes a bond holds (bonded, D < 1, G_c > 0)."""
        from .cohesive import B_BONDED, C_BOND, C_D, C_GC  # noqa: PLC0415
        cz = extra_state
        return (cz[:, C_BOND] == B_BONDED) & (cz[:, C_D] < 1.0) & (cz[:, C_GC] > 0.0)
