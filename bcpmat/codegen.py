"""Generation of compiled kernels with the hooks of a material's effects inlined.

The kernel template (``bcpmat/_kernel_template.py``) is copied into a cache folder with its
``HOOKS`` block replaced, then imported; numba compiles it once and caches the machine code beside
the generated file (``cache=True``).  The file name carries a hash of the template, of the effect
list and of the source of every hook file, so editing a user effect makes a new kernel and a stale
cache is never used.

The block (SIMD) kernel ``bcpmat/_kernel_block.py`` is copied the same way (``block_module``), under
the hash of its own source and of the helpers it inlines, and the generated kernels import it
from there.

The cache folder is ``$BCPMAT_CACHE_DIR`` or ``~/.cache/bcpmat/kernels``.
"""
from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
from pathlib import Path

from bcpmat.effects import KINDS, Effect

__all__ = ["kernel_module", "block_module", "cache_dir"]

_TEMPLATE = Path(__file__).with_name("_kernel_template.py")
_BLOCK = Path(__file__).with_name("_kernel_block.py")
_BLOCK_IMPORT = "from bcpmat._kernel_block import update_blocks"
_BEGIN = "# >>> HOOKS (replaced by bcpmat.codegen)"
_END = "# <<< HOOKS"
_LOADED: dict[str, object] = {}
_MEMO: dict[tuple, object] = {}  # in-process: effect list -> module, skips re-hashing
_DEPENDENCIES = ("langevin.py", "tensor3.py", "vmath.py", "_kernel_layout.py", "_kernel_common.py",
                 "_kernel_block.py", "effects_builtin.py", "effects_viscous.py")
_BLOCK_DEPENDENCIES = ("langevin.py", "tensor3.py", "vmath.py", "_kernel_layout.py", "_kernel_common.py")
_HOOK_ARGS = "theta, eps_p, pressure, gdot, d_eff, theta_init"


def cache_dir() -> Path:
    d = Path(os.environ.get("BCPMAT_CACHE_DIR", Path.home() / ".cache" / "bcpmat" / "kernels"))
    d.mkdir(parents=True, exist_ok=True)
    return d


def _hooks_source(effects: list[Effect], offsets: list[int]) -> str:
    lines = ["import bcpmat.effects as _bx"]
    calls: dict[str, list[str]] = {k: [] for k in KINDS}
    for i, (eff, off) in enumerate(zip(effects, offsets)):
        mod, fn, path = eff.hook_import()
        if mod.startswith("bcpmat."):
            lines.append(f"from {mod} import {fn} as _h{i}")
        else:
            lines.append(f"_h{i} = _bx.import_file({str(path)!r}).{fn}")
        k = len(eff.parameters)
        calls[eff.kind].append(f"_h{i}(p[{off}:{off + k}], {_HOOK_ARGS})")
    needs_rate = any(e.needs_rate or e.kind == "viscous_stress" for e in effects)
    lines += [
        f"HAS_ANY_HOOKS = {bool(effects)}",
        f"HAS_FLOW_HOOKS = {bool(calls['flow_factor'])}",
        f"HAS_OFFSET_HOOKS = {bool(calls['flow_offset'])}",
        f"HAS_HEAT_HOOKS = {bool(calls['heat'])}",
        f"HAS_VISCOUS_HOOKS = {bool(calls['viscous_stress'])}",
        f"NEEDS_D_EFF = {needs_rate}",
        "",
    ]
    for fname, kind, neutral, op in (
        ("flow_hooks", "flow_factor", "1.0", " * "),
        ("offset_hooks", "flow_offset", "0.0", " + "),
        ("modulus_I_hooks", "modulus_I", "1.0", " * "),
        ("modulus_N_hooks", "modulus_N", "1.0", " * "),
        ("heat_hooks", "heat", "0.0", " + "),
        ("viscous_hooks", "viscous_stress", "0.0", " + "),
    ):
        body = op.join(calls[kind]) if calls[kind] else neutral
        lines += [
            "@nb.njit(cache=True, inline='always', error_model='numpy')",
            f"def {fname}(p, {_HOOK_ARGS}):",
            f"    return {body}",
            "",
        ]
    return "\n".join(lines)


def _import_generated(modname: str, src: str):
    """Write ``src`` to ``cache_dir()/modname.py`` (atomically, once) and import it."""
    if modname in _LOADED:
        return _LOADED[modname]
    path = cache_dir() / f"{modname}.py"
    if not path.exists():
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(src)
        os.replace(tmp, path)  # atomic: concurrent processes never see a half file
    spec = importlib.util.spec_from_file_location(modname, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[modname] = mod
    spec.loader.exec_module(mod)
    _LOADED[modname] = mod
    return mod


def block_module():
    """Import (generating if needed) the block (SIMD) kernel of the base model.

    ``bcpmat/_kernel_block.py`` is copied to the cache folder under a name carrying the hash of its
    source and of the helpers it inlines (``langevin``, ``tensor3``, ``vmath``, ``_kernel_layout``,
    ``_kernel_common``).  numba keys
    its cache on the file of each function only, so a cached block kernel compiled against older
    helpers would otherwise be reused; the hashed copy makes that impossible.
    """
    src = _BLOCK.read_text()
    h = hashlib.sha256(src.encode())
    for dep in _BLOCK_DEPENDENCIES:
        h.update(Path(__file__).with_name(dep).read_bytes())
    return _import_generated(f"bcpmat_block_{h.hexdigest()[:16]}", src)


def kernel_module(effects: list[Effect], offsets: list[int]):
    """Import (generating if needed) the kernel module for this list of effects."""
    memo_key = tuple((e.name, e.hook_import(), off) for e, off in zip(effects, offsets))
    if memo_key in _MEMO:
        return _MEMO[memo_key]
    template = _TEMPLATE.read_text()
    hooks = _hooks_source(effects, offsets)
    h = hashlib.sha256(template.encode() + hooks.encode())
    h.update(Path(__file__).read_bytes())  # the rewriting rules of this file shape the source too
    for dep in _DEPENDENCIES:  # compiled helpers inlined into the kernel
        h.update(Path(__file__).with_name(dep).read_bytes())
    for eff in effects:
        _, _, path = eff.hook_import()
        if path and Path(path).is_file():
            h.update(Path(path).read_bytes())
    key = h.hexdigest()[:16]
    i0 = template.index(_BEGIN)
    i1 = template.index(_END) + len(_END)
    src = template[:i0] + "# generated by bcpmat.codegen: do not edit\n" + hooks + template[i1:]
    if _BLOCK_IMPORT not in src:
        raise RuntimeError(f"{_TEMPLATE} must contain the line {_BLOCK_IMPORT!r} (codegen rewrites it)")
    src = src.replace(_BLOCK_IMPORT, f"from {block_module().__name__} import update_blocks")
    mod = _import_generated(f"bcpmat_kernel_{key}", src)
    _MEMO[memo_key] = mod
    return mod
