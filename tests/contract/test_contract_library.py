"""The library's contract at its public boundary (issue 9): wrong types and out-of-range values
are an InputError (a ValueError) naming the parameter, never a TypeError, AttributeError or a
NaN further down; hypothesis fuzzes the numbers (NaN, inf, subnormals): either a finite valid
result or an InputError."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from collide import material
from collide.dem import chute_scene, density_profile, run, steady_state
from collide.dem.observe import bin_edges
from collide.dem.folder import ResultsFolder
from collide.errors import ExternalToolError, InputError
from collide.export import lammps, read_lammps_dump, run_lammps
from collide.export.run import lammps_command
from collide.materials import Material
from collide.scaling import System, alpha_range, find_analogue, naive_scale, scale

CHUTE = material("chute")
SCENE = chute_scene(n_particles=10, length=1.0, seed=2, duration=0.01, output_interval=0.005,
                    checkpoint_interval=0.005)

BAD_NUMBERS = [None, "2", [1, 2], np.array([1.0, 2.0]), 1j, True, math.nan, math.inf, -math.inf]
BAD_POSITIVE = BAD_NUMBERS + [0, -1, -1e-320]


def _cases():
    cases = []

    def add(fn, kwargs, name, id):
        cases.append(pytest.param(fn, kwargs, name, id=id))

    for v in BAD_POSITIVE + [1e308, 1e-320]:
        add(scale, dict(system=CHUTE, alpha=v), "alpha", f"scale(material, {v!r})")
        add(naive_scale, dict(system=SCENE, alpha=v), "alpha", f"naive_scale(scene, {v!r})")
    for v in [None, 3.0, "chute", Material]:
        add(scale, dict(system=v, alpha=2.0), "system", f"scale({v!r}, 2)")
        add(find_analogue, dict(material=v, alpha=2.0), "material", f"find_analogue({v!r})")
    for v in [0, -1, math.nan, "2", True]:
        add(find_analogue, dict(material=CHUTE, alpha=v), "alpha", f"find_analogue(alpha={v!r})")
    chute_bad = {
        "n_particles": [True, 1.5, "10", -1, 0, 10**8, None, np.float64(10)],
        "seed": ["x", -1, 1.5, True],
        "material": [None, 3, "unobtainium", CHUTE.__dict__],
        "gravity": [math.inf, math.nan, -1, "x", [1.0]],
        "length": [0, -1, math.inf, math.nan, [1, 2], 1e300, 1j],
        "mean_diameter": [0, math.nan, math.inf, -0.1, "0.1"],
        "polydispersity": [-0.1, 1, math.nan, None],
        "mu": [-1, math.nan, math.inf, "x"],
        "slope_deg": [-1, 90, math.nan, [15]],
        "duration": [-1, math.nan, "x"],
        "output_interval": [0, -1, math.nan, math.inf],
        "checkpoint_interval": [-1, math.nan],
        "dt": [0, -1, math.nan, "x"],
        "skin": [-1, math.nan],
        "gamma_t": [-1, math.inf],
        "impact_speed": [0, math.nan],
        "friction": ["yes", 1, None],
    }
    for key, values in chute_bad.items():
        for v in values:
            add(chute_scene, {"n_particles": 10, "length": 1.0, key: v}, key,
                f"chute_scene({key}={v!r})")
    for key, values in {"duration": [-1, math.nan, "x", [1.0], True],
                        "dt": [0, -1, math.nan, "x", 1j],
                        "steady_window": [-1, 0, math.nan, "x"],
                        "out": [3, True, "", b"x"],
                        "force": ["yes", None], "progress": [2], "resume": ["no"]}.items():
        for v in values:
            add(run, {"scene": SCENE, key: v}, key, f"run({key}={v!r})")
    for v in [None, "scene", 3]:
        add(run, {"scene": v}, "scene", f"run(scene={v!r})")
    for v in [-1, 0, math.nan, "x"]:
        add(steady_state, dict(times=np.linspace(0, 1, 10), values=np.ones(10), window=v),
            "window", f"steady_state(window={v!r})")
    for v in [0, -1, 1.5, True, "2", 10**6]:
        add(lammps_command, dict(np=v), "np", f"lammps_command(np={v!r})")
    add(lammps_command, dict(lmp=""), "lmp", "lammps_command(lmp='')")
    profile = dict(positions=[[0.1, 0.3], [0.5, 0.45]], radii=[0.05, 0.04], length=1.0,
                   base_level=0.0, bin_width=0.01, height=1.0)
    for key, values in {"positions": [[[0.1, math.nan], [0.5, 0.4]], [[math.inf, 0.3], [0, 0]],
                                      "x", None, [], [[0.1, 0.3, 0.0], [0.5, 0.4, 0.0]],
                                      [0.1, 0.3]],
                        "radii": [[0.05, 0.0], [-1, 0.04], [math.nan, 0.04], [1e300, 0.04],
                                  [0.05], "x", None],
                        "length": [0, -1, math.nan, math.inf, 1e-320, "x"],
                        "base_level": [math.nan, math.inf, "x", None],
                        "bin_width": [0, -1, math.nan, 1e-300, "x"],
                        "height": [0, -1, math.nan, math.inf]}.items():
        for v in values:
            add(density_profile, {**profile, key: v}, key, f"density_profile({key}={v!r})")
    for key, v in [("bin_width", 1e-300), ("bin_width", 0), ("bin_width", math.nan),
                   ("height", math.inf), ("height", -1)]:
        add(bin_edges, {"bin_width": 0.01, "height": 1.0, key: v}, key, f"bin_edges({key}={v!r})")
    for v in [0, 1, math.nan, "x", -1]:
        add(lammps, dict(scene=SCENE, folder="UNUSED", tolerance=v), "tolerance",
            f"lammps(tolerance={v!r})")
    for v in [None, 3, ""]:
        add(lammps, dict(scene=SCENE, folder=v), "folder", f"lammps(folder={v!r})")
    add(lammps, dict(scene=None, folder="UNUSED"), "scene", "lammps(scene=None)")
    add(lammps, dict(scene=SCENE.replace(output_interval=1.0), folder="UNUSED"),
        "output_interval", "lammps(output_interval > duration)")
    for v in [None, 3, ""]:
        add(ResultsFolder, dict(path=v), "out", f"ResultsFolder({v!r})")
    return cases


@pytest.mark.parametrize("fn, kwargs, name", _cases())
def test_bad_argument_is_an_input_error_naming_it(fn, kwargs, name, tmp_path):
    kwargs = {k: (str(tmp_path / "x") if isinstance(v, str) and v == "UNUSED" else v)
              for k, v in kwargs.items()}
    if fn is run:
        kwargs.setdefault("progress", False)
    with pytest.raises(InputError) as info:
        fn(**kwargs)
    msg = str(info.value)
    assert name in msg, msg
    assert "\n" not in msg.strip()


# --- LAMMPS dumps: every reader error names the file ------------------------------------
FRAME = """ITEM: TIMESTEP
{step}
ITEM: TIME
{time}
ITEM: NUMBER OF ATOMS
2
ITEM: BOX BOUNDS pp ff pp
0 1
0 1
-0.1 0.1
ITEM: ATOMS id type radius mass x y vx vy omegaz
1 1 0.05 1.0 0.2 {y} 0 0 0
2 1 0.05 1.0 0.6 0.3 0 0 0
"""


def _dump(*frames):
    return "".join(FRAME.format(step=s, time=t, y=y) for s, t, y in frames)


@pytest.mark.parametrize("text, what", [
    (_dump((0, 0.0, 0.2), (10, 0.1, 0.2), (10, 0.1, 0.2)), "duplicated"),
    (_dump((0, 0.0, 0.2), (10, 0.1, "nan")), "non-finite"),
    (_dump((0, 0.0, 0.2), (10, 0.1, "inf")), "non-finite"),
    (_dump((10, 0.0, 0.2), (0, 0.1, 0.2)), "out-of-order"),
    (_dump((0, 0.0, 0.2))[:-40], "malformed"),
    ("", "no frame"),
    ("ITEM: TIMESTEP\nx\n", "malformed"),
    ("\x00\xff" * 50, "frame"),
])
def test_dump_reader_errors_name_the_file(text, what, tmp_path):
    path = tmp_path / "traj.lammpstrj"
    path.write_text(text, errors="surrogateescape") if isinstance(text, str) else None
    with pytest.raises(InputError, match=what) as info:
        read_lammps_dump(path)
    assert str(path) in str(info.value)


def test_a_good_dump_reads(tmp_path):
    path = tmp_path / "traj.lammpstrj"
    path.write_text(_dump((0, 0.0, 0.2), (10, 0.1, 0.25)))
    d = read_lammps_dump(path)
    assert d.positions.shape == (2, 2, 2) and d.times[-1] == 0.1


def test_missing_lmp_is_an_external_tool_error(monkeypatch, tmp_path):
    monkeypatch.setenv("COLLIDE_LMP", "no-such-lammps-binary")
    with pytest.raises(ExternalToolError, match="no-such-lammps-binary"):
        lammps_command()
    (tmp_path / "in.lammps").write_text("units si\n")
    with pytest.raises(ExternalToolError):
        run_lammps(tmp_path)
    with pytest.raises(InputError, match="deck"):
        run_lammps(tmp_path / "nowhere")


# --- hypothesis: a finite valid result or an InputError ----------------------------------
ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True)
ANY_NUMBER = ANY_FLOAT | st.integers(min_value=-10**400, max_value=10**400) | st.booleans() \
    | st.none() | st.text(max_size=3) | st.lists(st.floats(), max_size=2) | st.complex_numbers()


def _finite_fields(obj):
    for v in vars(obj).values():
        if isinstance(v, Material):
            _finite_fields(v)
        elif isinstance(v, (float, int)) and not isinstance(v, bool):
            assert math.isfinite(v), obj
        elif isinstance(v, np.ndarray) and v.dtype.kind == "f":
            assert np.isfinite(v).all(), obj


@given(alpha=ANY_NUMBER)
def test_scale_material_fuzz(alpha):
    try:
        out = scale(CHUTE, alpha)
    except InputError as exc:
        assert "alpha" in str(exc)
        return
    _finite_fields(out)
    assert out.Y > 0 and out.A > 0 and math.isfinite(out.elastic_constant)


@given(alpha=ANY_FLOAT)
def test_naive_scale_scene_fuzz(alpha):
    try:
        out = naive_scale(SCENE, alpha)
    except InputError as exc:
        assert "alpha" in str(exc)
        return
    _finite_fields(out)
    assert np.all(out.masses > 0) and np.isfinite(out.masses).all()


@given(alpha=ANY_FLOAT)
def test_find_analogue_fuzz(alpha):
    try:
        found = find_analogue(CHUTE, alpha)
    except InputError as exc:
        assert "alpha" in str(exc)
        return
    for a in found:
        assert math.isfinite(a.relative_mismatch) and math.isfinite(a.b_relative_change)


@given(Y=ANY_FLOAT, nu=ANY_FLOAT, rho=ANY_FLOAT, A=ANY_FLOAT | st.none())
def test_material_fuzz(Y, nu, rho, A):
    try:
        m = Material(name="m", Y=Y, nu=nu, rho=rho, A=A, source="fuzz")
    except InputError:
        return
    assert math.isfinite(m.reduced_modulus) and math.isfinite(m.elastic_constant)


@given(d=ANY_FLOAT, g=ANY_FLOAT, poly=st.floats(0, 1, exclude_max=True))
def test_chute_scene_fuzz(d, g, poly):
    try:
        s = chute_scene(n_particles=5, length=1.0, mean_diameter=d, gravity=g,
                        polydispersity=poly)
    except InputError as exc:
        assert any(n in str(exc) for n in ("mean_diameter", "gravity", "length"))
        return
    _finite_fields(s)
    assert np.all(s.masses > 0) and math.isfinite(s.gamma_t)


@given(radius=ANY_FLOAT, length=ANY_FLOAT, alpha=ANY_FLOAT)
def test_system_scale_fuzz(radius, length, alpha):
    try:
        out = scale(System(material=CHUTE, radius=radius, length=length), alpha)
    except InputError:
        return
    _finite_fields(out)
    lo, hi = alpha_range(System(material=CHUTE, radius=radius, length=length))
    assert lo <= alpha <= hi


@given(window=ANY_FLOAT)
def test_steady_state_fuzz(window):
    t = np.linspace(0.0, 1.0, 20)
    try:
        res = steady_state(t, 1.0 + 0.1 * np.sin(20 * t), window)
    except InputError as exc:
        assert "window" in str(exc)
        return
    assert math.isfinite(res.slope) and math.isfinite(res.noise)


@given(y=ANY_FLOAT, radius=ANY_FLOAT, base=ANY_FLOAT, width=ANY_FLOAT)
def test_density_profile_fuzz(y, radius, base, width):
    """Either an InputError naming a parameter, or a finite, non-negative profile holding at
    most the disc's area (to rounding)."""
    try:
        z, phi = density_profile([[0.2, y]], [radius], 2.0, base, bin_width=width, height=1.0)
    except InputError as exc:
        assert any(n in str(exc) for n in ("positions", "radii", "base_level", "bin_width"))
        return
    assert np.isfinite(phi).all() and (phi >= 0).all()
    assert phi.sum() * 2.0 * width <= math.pi * radius**2 * (1 + 1e-12)
