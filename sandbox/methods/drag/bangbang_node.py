"""Bang-bang at the nodes (docs/theory/fractions-and-drag.md#the-six-schemes): the pair's drag
wherever both phases have mass, over the node's whole volume, whatever share of it each phase
fills."""

from sandbox.methods.drag import Scheme


def factor(phi_a, phi_b, m_a, m_b, mu, vol):
    return mu * vol


SCHEME = Scheme(
    "bangbang_node",
    "node",
    svf=False,
    factor=factor,
    summary="bang-bang at the nodes: mu times the node's volume where both meet",
)
