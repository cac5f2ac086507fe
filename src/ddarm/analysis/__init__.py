"""The thesis' mathematics, no loop: the fourth-order plant, the laws' transfer functions, the
sampled-data loop, impact and the impedance/force-control correspondence."""

from ddarm.analysis.fourth_order import FIRST_ESTIMATE_2_7_4, MODIFIED_2_7_5, FourthOrderParams
from ddarm.core.moved import moved_names

__all__ = [
    "FIRST_ESTIMATE_2_7_4",
    "MODIFIED_2_7_5",
    "FourthOrderParams",
]

# the MuJoCo plant's linearization runs the loop: a study, in the layer above
__getattr__ = moved_names(
    "ddarm.analysis",
    {
        "ContactLinearization": "ddarm.studies.linearize",
        "linearize_in_contact": "ddarm.studies.linearize",
    },
)
