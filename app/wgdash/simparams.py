"""The fixed parameters of the app's simulations, shared by the live panel and the
"Measure this state" panel: polydispersity [d] and Andersen rate [kicks per disc and
time unit] (as in the validation studies)."""
from __future__ import annotations

SIM_DELTA = 0.06
SIM_RATE = 1.0
