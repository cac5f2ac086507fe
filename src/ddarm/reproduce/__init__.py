"""Reproductions of the thesis' claims on the simulated arm: one module per chapter.

Each claim runs the scenarios it needs (runs are cached per process), compares the simulated
value with the thesis' statement, and returns a :class:`Claim`. The tests in
``tests/reproductions/`` assert each claim; ``ddarm reproduce`` prints them as a table and
writes the figures.
"""

from ddarm.reproduce.claims import CLAIMS, Claim, run_cached, run_claims

__all__ = ["CLAIMS", "Claim", "run_cached", "run_claims"]
