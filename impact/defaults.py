"""Defaults of the impact models that the paper does not state (one definition each; imported by
``impact.models`` and by the ``bcp impact`` command line without loading numba)."""

__all__ = ["DEFAULT_FRICTION"]

#: Coulomb coefficient used when none is given.  The paper does not state its value ("tangential
#: penalty" in Abaqus general contact); 0.3 is a common polymer-on-silicon/glass choice.
DEFAULT_FRICTION = 0.3
