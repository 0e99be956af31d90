"""SVF at the nodes (docs/theory/fractions-and-drag.md#the-six-schemes): the drag scaled by the two
phases' nodal volume fractions, so it fades where one of them thins out."""

from sandbox.methods.drag import Scheme


def factor(phi_a, phi_b, m_a, m_b, mu, vol):
    return mu * vol * (phi_a * phi_b)


SCHEME = Scheme(
    "svf_node", "node", svf=True, factor=factor, summary="SVF at the nodes: mu V phi_a phi_b"
)
