"""A compact 2D granular dynamics engine on the verified force laws.

Spheres whose centres move in a plane (the paper's 2D molecular dynamics):
mass (4/3) pi rho R^3, moment of inertia (2/5) m R^2, the 3D Hertz law (2)
with viscoelastic damping (3), clipped at zero so that it is never attractive,
and the paper's regularised Coulomb friction, all from :mod:`collide.contact`
(generated from :mod:`collide.symbolic`). Periodic in the flow direction, a
rough base of fixed spheres, gravity tilted by the slope.

Modules: :mod:`.scene` (the immutable :class:`Scene` and :func:`chute_scene`),
:mod:`.space` (periodic geometry), :mod:`.neighbours` (cell and Verlet lists),
:mod:`.kernel` (the compiled step, serial or threaded), :mod:`.simulate` (state,
stepping, time step), :mod:`.runner` (runs, checkpoints), :mod:`.folder` (the results
folder: lock, atomic checksummed files, two checkpoints), :mod:`.observe`
(profiles, temperature, steady state).
"""

from .observe import (Frames, Profiles, SteadyState, density_profile, folder_profiles,
                      granular_temperature, load_frames, load_scene, load_series, steady_state,
                      time_averaged_profiles, velocity_profile)
from .runner import RunResult, code_version, load_checkpoint, run, summary
from .scene import GRAVITY, Scene, chute_scene, default_gamma_t, scene_from_dict, scene_to_dict
from .simulate import (TARGET_E_ERROR, SimulationError, State, advance, collision_time,
                       contact_forces, initial_state, kinetic_energy, resolve_timestep,
                       steps_for_error, suggest_timestep, total_energy)

__all__ = [
    # scenes
    "Scene", "chute_scene", "default_gamma_t", "scene_to_dict", "scene_from_dict", "GRAVITY",
    # stepping
    "State", "initial_state", "advance", "suggest_timestep", "collision_time",
    "resolve_timestep", "SimulationError", "kinetic_energy", "total_energy",
    "steps_for_error", "TARGET_E_ERROR", "contact_forces",
    # runs
    "run", "RunResult", "summary", "code_version", "load_checkpoint",
    # observables
    "Frames", "Profiles", "SteadyState", "density_profile", "velocity_profile",
    "granular_temperature", "time_averaged_profiles", "folder_profiles", "steady_state",
    "load_frames",
    "load_series", "load_scene",
]
