"""Export collide scenes to LAMMPS and read LAMMPS runs back (issue 6).

``lammps(scene, folder)`` writes a deck for Debian's LAMMPS ("29 Sep 2021"),
``run_lammps(folder)`` runs it (``lmp``, or ``mpirun -np N lmp``),
``read_lammps_dump(folder)`` reads the dump back into the arrays our observables take,
``write_results(folder)`` stores it as a collide results folder (frames/, series.npz) and
``lammps_frames(folder)`` gives :class:`collide.dem.observe.Frames`, so the density profile
of a LAMMPS run comes out of :mod:`collide.dem.observe`, as ours does.
``two_sphere_restitution`` measures e(g) in LAMMPS for the end="force" comparison.
"""

from .classes import SizeClasses, damping_table, size_classes
from .collisions import two_sphere_deck, two_sphere_restitution, read_two_sphere
from .dump import LammpsDump, read_lammps_dump
from .results import density_profile_of, lammps_frames, profile_noise, write_results
from .run import LAMMPS_PACKAGE, LammpsRun, find_lmp, loop_time, run_lammps
from .scene_deck import LammpsExport, lammps, timestep_for

__all__ = [
    # scene export
    "lammps", "LammpsExport", "timestep_for",
    # size classes for eta_n0
    "size_classes", "SizeClasses", "damping_table",
    # running LAMMPS
    "run_lammps", "LammpsRun", "loop_time", "find_lmp", "LAMMPS_PACKAGE",
    # reading back
    "read_lammps_dump", "LammpsDump", "lammps_frames", "write_results", "density_profile_of",
    "profile_noise",
    # two-sphere collisions
    "two_sphere_deck", "two_sphere_restitution", "read_two_sphere",
]
