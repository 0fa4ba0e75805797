"""Names shared by the study modules."""

from __future__ import annotations

from fem.constants import RAD_TO_DEG

SOLID_METHODS = ("hex20", "hex8i", "hex8")
FE_METHODS = ("beam", *SOLID_METHODS)
METHODS = (*FE_METHODS, "formulas")
CRITERION = (3.0, 5.0)
"""Paper Sec. 2.3: f1 should lie 3-5 times above the top of the measured band."""

DEG = RAD_TO_DEG
