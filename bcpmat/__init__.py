"""bcpmat: two-network eight-chain + power-law viscoplastic constitutive library for block
copolymers at ultra-high strain rates (paper eqs. 1-11), with material-point drivers."""
from __future__ import annotations

from bcpmat import presets
from bcpmat.effects import Effect, EffectParameter, load_effects_file, register_effect
from bcpmat.material import Material, MaterialPointError, MaterialUpdate
from bcpmat.params import MaterialParameters, ParameterError
from bcpmat.errors import BcpError

__all__ = [
    "BcpError", "Effect", "EffectParameter", "Material", "MaterialParameters", "MaterialPointError",
    "MaterialUpdate", "ParameterError", "load_effects_file", "presets", "register_effect",
]
__version__ = "0.1.0"
