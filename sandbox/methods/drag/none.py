"""No drag: the phases meet only through the volume constraint (and the pore pressure)."""

from sandbox.methods.drag import Scheme

SCHEME = Scheme("none", "none", svf=False, summary="no drag between the phases")
