"""LTI models of the thesis and linearization of the MuJoCo plant."""

from ddarm.analysis.fourth_order import FIRST_ESTIMATE_2_7_4, MODIFIED_2_7_5, FourthOrderParams
from ddarm.analysis.linearize import ContactLinearization, linearize_in_contact

__all__ = [
    "FIRST_ESTIMATE_2_7_4",
    "MODIFIED_2_7_5",
    "ContactLinearization",
    "FourthOrderParams",
    "linearize_in_contact",
]
