"""collide: colliding viscoelastic spheres and the similarity scaling of granular systems.

Built on T. Pöschel, C. Salueña and T. Schwager, "Scaling properties of granular
materials", Phys. Rev. E 64, 011308 (2001).

Importing collide switches JAX to float64 (``jax_enable_x64``): a silent float32
restitution coefficient would be wrong. This is the package's only global state.
"""

import os as _os
import sys as _sys

# jax loads with the solvers that use it (collision, calibrate, ode) and sympy with the
# derivations (symbolic), so that a DEM user imports neither (2-5 s). jax reads
# JAX_ENABLE_X64 when it is imported; one imported before collide is switched here.
if "jax" in _sys.modules:
    _sys.modules["jax"].config.update("jax_enable_x64", True)
else:
    _os.environ["JAX_ENABLE_X64"] = "1"

from .materials import MATERIALS, Material, Pair, material, pair  # noqa: E402
from .scaling import Analogue, System, find_analogue, naive_scale, scale  # noqa: E402

__version__ = "0.2.0"

# Solvers load on first use (jax tracing, numba): ``collide.restitution`` etc.
# ``collide.collision`` is the module; its function is ``collide.collision.collision``.
_LAZY = {
    "restitution": "collision", "damping_parameter": "collision",
    "restitution_for": "collision", "restitution_vs_alpha": "collision",
    "CollisionResult": "collision",
    "chute_scene": "dem", "suggest_timestep": "dem", "Scene": "dem",
}


def __getattr__(name):
    import importlib

    if name in _LAZY:
        module = importlib.import_module(f".{_LAZY[name]}", __name__)
        return getattr(module, name)
    if name in ("dem", "export", "collision", "contact", "calibrate", "symbolic"):
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'collide' has no attribute {name!r}")


__all__ = [
    # derivations
    "symbolic",
    # materials
    "Material", "Pair", "MATERIALS", "material", "pair",
    # similarity
    "System", "scale", "naive_scale", "find_analogue", "Analogue",
    # restitution (collide.collision)
    "restitution", "damping_parameter", "restitution_for", "restitution_vs_alpha",
    "CollisionResult",
    # DEM (collide.dem)
    "chute_scene", "suggest_timestep", "Scene",
]
