"""bcpmat: two-network eight-chain + power-law viscoplastic constitutive library for block
copolymers at ultra-high strain rates (paper eqs. 1-11), with material-point drivers.

The public names below are imported on first use (PEP 562), so ``import bcpmat.errors`` or the
``bcp --help`` of the command line does not load numpy, numba or the kernels.
"""
from __future__ import annotations

import importlib

__all__ = [
    "BcpError", "Effect", "EffectParameter", "Material", "MaterialParameters", "MaterialPointError",
    "MaterialUpdate", "ParameterError", "load_effects_file", "presets", "register_effect",
]
__version__ = "0.1.0"

_WHERE = {
    "BcpError": "bcpmat.errors",
    "Effect": "bcpmat.effects", "EffectParameter": "bcpmat.effects", "load_effects_file": "bcpmat.effects",
    "register_effect": "bcpmat.effects",
    "Material": "bcpmat.material", "MaterialPointError": "bcpmat.material", "MaterialUpdate": "bcpmat.material",
    "MaterialParameters": "bcpmat.params", "ParameterError": "bcpmat.params",
}


def __getattr__(name: str):
    if name == "presets":
        return importlib.import_module("bcpmat.presets")
    if name in _WHERE:
        return getattr(importlib.import_module(_WHERE[name]), name)
    raise AttributeError(f"module 'bcpmat' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
