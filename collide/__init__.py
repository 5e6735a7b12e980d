"""collide: colliding viscoelastic spheres and the similarity scaling of granular systems.

Built on T. Pöschel, C. Salueña and T. Schwager, "Scaling properties of granular
materials", Phys. Rev. E 64, 011308 (2001).

Importing collide switches JAX to float64 (``jax_enable_x64``): a silent float32
restitution coefficient would be wrong. This is the package's only global state.
"""

import jax as _jax

_jax.config.update("jax_enable_x64", True)

from . import symbolic  # noqa: E402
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
    if name in ("dem", "export", "collision", "contact", "calibrate"):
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
