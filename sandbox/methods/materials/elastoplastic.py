"""An elastoplastic solid (physics.md section 2): the elastic predictor, then the return onto
Drucker-Prager fitted in plane strain to Mohr-Coulomb (friction angle, cohesion, dilatancy
angle; friction angle 0 is J2, von Mises with shear strength c)."""

from sandbox.methods.materials import Law, Param


def check(values: dict) -> list[tuple[str, str]]:
    """The dilatancy angle at most the friction angle; some strength."""
    out = []
    friction, cohesion, dilatancy = (
        values.get("friction_angle"),
        values.get("cohesion"),
        values.get("dilatancy_angle"),
    )
    if friction is not None and dilatancy is not None and dilatancy > friction:
        out.append(
            (
                "dilatancy_angle",
                f"expected a number in [0, friction_angle = {friction:g}], found {dilatancy!r}",
            )
        )
    if friction == 0 and cohesion == 0:
        out.append(
            (
                "",
                "expected some strength (friction_angle > 0 or cohesion > 0), "
                "found friction_angle = 0 and cohesion = 0 (no strength: use model 'fluid')",
            )
        )
    return out


LAW = Law(
    "elastoplastic",
    "Drucker-Prager plasticity (the plane-strain fit to Mohr-Coulomb)",
    parameters=(
        Param("shear_modulus", "positive", doc="G, Pa"),
        Param("friction_angle", "angle", 0.0, doc="degrees"),
        Param("cohesion", "nonnegative", 0.0, doc="Pa"),
        Param("dilatancy_angle", "nonnegative", 0.0, doc="degrees, <= friction_angle"),
    ),
    stabilised=True,
    compiles=("return_mapping",),
    check=check,
    palette=((196, 160, 98), (130, 90, 50), (128, 128, 0)),
)
