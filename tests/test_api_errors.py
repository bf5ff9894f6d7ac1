"""Bad inputs get a ValueError that names the argument, and the model stays usable afterwards."""

from __future__ import annotations

import os
import pickle
import re
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import floatbase as fb


@pytest.fixture(scope="module")
def m() -> fb.Model:
    return fb.Model.nao()


@pytest.fixture(scope="module")
def good(m):
    rng = np.random.default_rng(0)
    q = m.random_configuration(seed=3)
    return q, rng.uniform(-1, 1, m.nv), rng.uniform(-1, 1, m.nv)


def still_works(m, good):
    q, v, a = good
    tau = m.rnea(q, v, a)
    np.testing.assert_allclose(m.aba(q, v, tau), a, atol=1e-9)


def calls(m, q, v, a):
    """Every method taking arrays, as (name, callable(q, v, a))."""
    return {
        "rnea": lambda q, v, a: m.rnea(q, v, a),
        "nle": lambda q, v, a: m.nle(q, v),
        "crba": lambda q, v, a: m.crba(q),
        "aba": lambda q, v, a: m.aba(q, v, a),
        "com": lambda q, v, a: m.com(q),
        "com_jacobian": lambda q, v, a: m.com_jacobian(q),
        "frame_placement": lambda q, v, a: m.frame_placement(q, "l_sole"),
        "frame_placements": lambda q, v, a: m.frame_placements(q),
        "frame_jacobian": lambda q, v, a: m.frame_jacobian(q, "l_sole"),
        "frame_jacobian_drift": lambda q, v, a: m.frame_jacobian_drift(q, v, "l_sole"),
        "integrate": lambda q, v, a: m.integrate(q, v, 0.1),
        "difference": lambda q, v, a: m.difference(q, q),
    }


def test_good_inputs_of_any_kind(m, good):
    q, v, a = good
    ref = m.rnea(q, v, a)
    np.testing.assert_array_equal(m.rnea(list(q), tuple(v), a.tolist()), ref)
    q32 = q.astype(np.float32)
    np.testing.assert_array_equal(m.rnea(q32, v, a), m.rnea(q32.astype(np.float64), v, a))
    big = np.zeros(2 * m.nq)
    big[::2] = q
    np.testing.assert_array_equal(m.rnea(big[::2], v, a), ref)  # strided view
    np.testing.assert_array_equal(m.rnea(q.astype(">f8"), v, a), ref)  # byte-swapped
    buf = np.zeros(m.nq * 8 + 1, dtype=np.uint8)
    unaligned = np.frombuffer(buf.data, dtype=np.float64, count=m.nq, offset=1)
    assert not unaligned.flags.aligned
    with pytest.raises(ValueError, match=r"q: the base quaternion q\[3:7\] must have unit norm, got 0"):
        m.rnea(unaligned, v, a)  # zeros: read through a copy, and checked
    unaligned[:] = q
    np.testing.assert_array_equal(m.rnea(unaligned, v, a), ref)
    qi = m.neutral().astype(np.int64)
    np.testing.assert_array_equal(m.com(qi), m.com(m.neutral()))
    still_works(m, good)


@pytest.mark.parametrize("which", ["q", "v", "a"])
def test_wrong_shape(m, good, which):
    q, v, a = good
    args = {"q": q, "v": v, "a": a}
    n = m.nq if which == "q" else m.nv
    for bad, shape in [(np.zeros(n - 1), f"({n - 1},)"), (np.zeros(n + 1), f"({n + 1},)"),
                       (np.zeros((n, 1)), f"({n}, 1)"), (np.zeros((1, n)), f"(1, {n})"),
                       (np.float64(1.0), "()"), ([], "(0,)")]:
        kw = dict(args, **{which: bad})
        with pytest.raises(ValueError, match=re.escape(f"{which} must have shape ({n},), got {shape}")):
            m.rnea(kw["q"], kw["v"], kw["a"])
    still_works(m, good)


def test_wrong_shape_every_method(m, good):
    q, v, a = good
    for name, f in calls(m, q, v, a).items():
        with pytest.raises(ValueError, match=rf"^q0? must have shape \({m.nq},\), got \({m.nq - 1},\)"):
            f(q[:-1], v, a)
    for name in ["rnea", "nle", "aba", "frame_jacobian_drift", "integrate"]:
        with pytest.raises(ValueError, match=rf"^v must have shape \({m.nv},\)"):
            calls(m, q, v, a)[name](q, v[:-1], a)
    with pytest.raises(ValueError, match=r"^tau must have shape"):
        m.aba(q, v, a[:3])
    with pytest.raises(ValueError, match=r"^q1 must have shape"):
        m.difference(q, q[:5])
    still_works(m, good)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("which", ["q", "v", "a"])
def test_not_finite(m, good, which, bad):
    q, v, a = good
    args = {"q": q.copy(), "v": v.copy(), "a": a.copy()}
    args[which][-1] = bad
    with pytest.raises(ValueError, match=f"^{which} contains NaN or inf$"):
        m.rnea(args["q"], args["v"], args["a"])
    still_works(m, good)


def test_not_finite_every_method(m, good):
    q, v, a = good
    qn = q.copy()
    qn[0] = np.nan
    for name, f in calls(m, q, v, a).items():
        with pytest.raises(ValueError, match="^q0? contains NaN or inf$"):
            f(qn, v, a)
    q0n = q.copy()
    q0n[10] = np.inf
    with pytest.raises(ValueError, match="^q1 contains NaN or inf$"):
        m.difference(q, q0n)
    with pytest.raises(ValueError, match="^dt must be finite, got inf$"):
        m.integrate(q, v, float("inf"))
    with pytest.raises(ValueError, match="^dt must be finite, got NaN$"):
        m.integrate(q, v, float("nan"))
    still_works(m, good)


def test_unnormalised_quaternion(m, good):
    q, v, a = good
    bad = q.copy()
    bad[3:7] = np.array([0.0, 0.0, 0.0, 1.3])
    with pytest.raises(ValueError, match=r"^q: the base quaternion q\[3:7\] must have unit norm, got 1\.3$"):
        m.rnea(bad, v, a)
    for name, f in calls(m, q, v, a).items():
        with pytest.raises(ValueError, match="unit norm"):
            f(bad, v, a)
    with pytest.raises(ValueError, match=r"^q0: the base quaternion"):
        m.difference(bad, q)
    ok = q.copy()
    ok[3:7] *= 1 + 5e-7  # within the 1e-6 tolerance
    m.rnea(ok, v, a)
    zero = q.copy()
    zero[3:7] = 0
    with pytest.raises(ValueError, match="got 0$"):
        m.crba(zero)
    still_works(m, good)


def test_unknown_frame_and_reference(m, good):
    q, v, a = good
    for f in (lambda: m.frame_placement(q, "foo"), lambda: m.frame_jacobian(q, "foo"),
              lambda: m.frame_jacobian_drift(q, v, "foo"), lambda: m.frame_id("foo")):
        with pytest.raises(ValueError, match="^unknown frame 'foo'$"):
            f()
    with pytest.raises(ValueError, match="unknown frame 100000"):
        m.frame_placement(q, 100000)
    with pytest.raises(ValueError, match="unknown frame -1"):
        m.frame_placement(q, -1)
    with pytest.raises(ValueError, match="^frame must be a frame name"):
        m.frame_placement(q, 1.5)
    for f in (lambda: m.frame_jacobian(q, "l_sole", reference="bogus"),
              lambda: m.frame_jacobian_drift(q, v, "l_sole", reference="bogus")):
        with pytest.raises(ValueError, match="^reference must be 'world', 'local' or 'local_world_aligned', got 'bogus'$"):
            f()
    # Frames by index give the same as by name; reference names are case-insensitive.
    i = m.frame_id("l_sole")
    np.testing.assert_array_equal(m.frame_placement(q, i), m.frame_placement(q, "l_sole"))
    np.testing.assert_array_equal(m.frame_jacobian(q, "l_sole", "WORLD"), m.frame_jacobian(q, "l_sole", "world"))
    still_works(m, good)


def test_not_numbers(m, good):
    q, v, a = good
    for bad in ["abc", {"a": 1}, object(), [1, [2, 3]], [None] * m.nq, ["x"] * m.nq]:
        with pytest.raises(ValueError, match="^q "):
            m.rnea(bad, v, a)
    still_works(m, good)


def test_outputs(m, good):
    q, v, a = good
    shapes = {"rnea": (m.nv,), "nle": (m.nv,), "crba": (m.nv, m.nv), "aba": (m.nv,), "com": (3,),
              "com_jacobian": (3, m.nv), "frame_placement": (4, 4),
              "frame_placements": (len(m.frame_names), 4, 4), "frame_jacobian": (6, m.nv),
              "frame_jacobian_drift": (6,), "integrate": (m.nq,), "difference": (m.nv,)}
    for name, f in calls(m, q, v, a).items():
        out = f(q, v, a)
        assert isinstance(out, np.ndarray) and out.dtype == np.float64, name
        assert out.shape == shapes[name], name
        assert out.flags.c_contiguous and out.flags.writeable and out.flags.owndata, name
    # Results are fresh arrays: the next call does not overwrite them.
    t1 = m.rnea(q, v, a)
    t1c = t1.copy()
    m.rnea(q, 2 * v, a)
    np.testing.assert_array_equal(t1, t1c)


def test_properties(m):
    assert (m.nq, m.nv) == (33, 32)
    assert len(m.joint_names) == 27 and m.joint_names[0] == "root_joint"
    assert abs(m.total_mass - 5.305) < 1e-3
    assert m.has_floating_base
    for lim, n in ((m.lower_limits, m.nq), (m.upper_limits, m.nq), (m.velocity_limits, m.nv),
                   (m.effort_limits, m.nv)):
        assert lim.shape == (n,) and lim.dtype == np.float64
    assert np.all(m.lower_limits <= m.upper_limits)
    assert "l_sole" in m.frame_names and "r_sole" in m.frame_names
    assert isinstance(m.name, str) and "nq=33" in repr(m)
    q0 = m.neutral()
    assert q0.shape == (33,) and q0[6] == 1.0
    assert m.random_configuration(seed=5).tolist() == m.random_configuration(seed=5).tolist()
    assert m.random_configuration(seed=5).tolist() != m.random_configuration(seed=6).tolist()
    for bad, says in ((-1, r"seed must be an integer in \[0, 2\*\*64\), got -1"), (2**64, "got 18446744073709551616"),
                      (True, "seed must be an integer, got a bool"), (1.5, "seed must be an integer, got float")):
        with pytest.raises(ValueError, match=says):  # not OverflowError
            m.random_configuration(seed=bad)


def test_pickle_and_independence(m, good):
    q, v, a = good
    m2 = pickle.loads(pickle.dumps(m))
    np.testing.assert_array_equal(m2.rnea(q, v, a), m.rnea(q, v, a))
    m3 = fb.Model.from_urdf_string(fb.nao_urdf())
    m4 = pickle.loads(pickle.dumps(m3))
    np.testing.assert_array_equal(m4.crba(q), m.crba(q))


def test_nao_urdf_text_and_path():
    text = fb.nao_urdf()
    assert text.lstrip().startswith("<") and "<robot" in text
    with open(fb.nao_urdf_path()) as f:
        assert f.read() == text


# --- URDF errors ------------------------------------------------------------------------------------------

def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text).lstrip())
    return p


GOOD_URDF = """
<robot name="two">
  <link name="a"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


def test_urdf_good_fixed_and_floating(tmp_path):
    p = write(tmp_path, "good.urdf", GOOD_URDF)
    mf = fb.Model.from_urdf(p)  # os.PathLike
    assert (mf.nq, mf.nv) == (8, 7) and mf.has_floating_base
    m0 = fb.Model.from_urdf(str(p), floating_base=False)
    assert (m0.nq, m0.nv) == (1, 1) and not m0.has_floating_base
    # A fixed base has no quaternion to check, and its arrays are validated all the same.
    assert m0.rnea([0.3], [0.1], [0.2]).shape == (1,)
    with pytest.raises(ValueError, match=r"^q must have shape \(1,\), got \(2,\)"):
        m0.rnea([0.3, 0.1], [0.1], [0.2])


def test_urdf_missing_file(tmp_path):
    p = tmp_path / "nope.urdf"
    with pytest.raises((FileNotFoundError, ValueError), match="nope.urdf"):
        fb.Model.from_urdf(p)


@pytest.mark.parametrize(
    "name, text, pattern",
    [
        ("not_xml", "this is not < xml at all\n", r"line \d+"),
        ("unclosed", "<robot name='x'>\n  <link name='a'>\n</robot>\n", r"line \d+"),
        ("unknown_parent", GOOD_URDF.replace('<parent link="a"/>', '<parent link="zzz"/>'), r"line \d+.*zzz|zzz.*line \d+"),
        ("bad_number", GOOD_URDF.replace('<mass value="1"/>', '<mass value="1.2.3"/>', 1), r"line \d+"),
        ("bad_axis", GOOD_URDF.replace('xyz="0 0 1"', 'xyz="0 0"'), r"line \d+"),
        ("unknown_type", GOOD_URDF.replace('type="revolute"', 'type="weird"'), r"line \d+.*weird|weird.*line \d+"),
        ("no_robot", "<notarobot/>\n", r"robot"),
        ("negative_effort", GOOD_URDF.replace('effort="1"', 'effort="-1"'), r"line \d+.*negative effort limit -1"),
        ("negative_velocity", GOOD_URDF.replace('velocity="1"', 'velocity="-2"'), r"line \d+.*negative velocity limit -2"),
        ("negative_inertia", GOOD_URDF.replace('ixx="1"', 'ixx="-5"', 1), r"line \d+.*link 'a': the inertia is not positive semi-definite"),
    ],
)
def test_urdf_malformed(tmp_path, name, text, pattern):
    p = write(tmp_path, f"{name}.urdf", text)
    with pytest.raises(ValueError) as e:
        fb.Model.from_urdf(p)
    msg = str(e.value)
    assert str(p) in msg, msg
    assert re.search(pattern, msg, re.S), msg
    with pytest.raises(ValueError, match=pattern):
        fb.Model.from_urdf_string(textwrap.dedent(text).lstrip())


# --- fuzz -------------------------------------------------------------------------------------------------

FUZZ = r"""
import sys, numpy as np, floatbase as fb
m = fb.Model.nao()
rng = np.random.default_rng(int(sys.argv[1]))
q0 = m.random_configuration(seed=1); v0 = np.zeros(m.nv)
methods = ["rnea", "nle", "crba", "aba", "com", "com_jacobian", "frame_placement", "frame_placements",
           "frame_jacobian", "frame_jacobian_drift", "integrate", "difference"]
def junk(n):
    k = rng.integers(14)
    if k == 0: return rng.normal(size=rng.integers(0, 2 * n + 2))
    if k == 1: return rng.normal(size=(n, rng.integers(1, 3)))
    if k == 2: return rng.integers(-5, 5, size=n)
    if k == 3: return rng.normal(size=n).astype(np.float32)
    if k == 4: return (rng.normal(size=n) + 1j).astype(np.complex128)
    if k == 5: return np.array(["a"] * n)
    if k == 6: return None
    if k == 7: return rng.choice([np.nan, np.inf, 1e308, -0.0, 5e-324], size=n)
    if k == 8: return [1.0] * n
    if k == 9: return object()
    if k == 10: return np.zeros(n, dtype=bool)
    if k == 11: return rng.normal(size=2 * n)[::2]
    if k == 12: return float(rng.normal())
    return rng.normal(size=n) * 10.0 ** rng.integers(-300, 300)
count = {"ok": 0, "err": 0}
for it in range(int(sys.argv[2])):
    name = methods[rng.integers(len(methods))]
    q = junk(m.nq) if rng.random() < 0.7 else q0
    v = junk(m.nv) if rng.random() < 0.7 else v0
    frame = ["l_sole", "nope", 3, -7, None, 1e9][rng.integers(6)]
    ref = ["world", "local", "local_world_aligned", "x", None][rng.integers(5)]
    try:
        f = getattr(m, name)
        if name in ("rnea", "aba"): f(q, v, v)
        elif name == "nle": f(q, v)
        elif name in ("frame_placement",): f(q, frame)
        elif name == "frame_jacobian": f(q, frame, ref)
        elif name == "frame_jacobian_drift": f(q, v, frame, ref)
        elif name == "integrate": f(q, v, float(rng.normal()) * 10.0 ** rng.integers(-3, 300))
        elif name == "difference": f(q, q0)
        else: f(q)
        count["ok"] += 1
    except (ValueError, TypeError):
        count["err"] += 1
    except RuntimeError as e:
        print("RuntimeError (a caught panic):", e); sys.exit(3)
# Still usable.
a = np.linspace(-1, 1, m.nv)
tau = m.rnea(q0, a, a)
assert np.allclose(m.aba(q0, a, tau), a, atol=1e-8)
print(count)
"""


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_fuzz_never_crashes(seed):
    """Random wrong dtypes, shapes and values: only ValueError/TypeError, never a crash or a panic."""
    r = subprocess.run([sys.executable, "-c", FUZZ, str(seed), "3000"], capture_output=True, text=True,
                       timeout=300, env=dict(os.environ, RUST_BACKTRACE="0"))
    assert r.returncode == 0, f"exit {r.returncode}\nstdout:\n{r.stdout}\nstderr:\n{r.stderr[-3000:]}"
    assert "panicked" not in r.stderr, r.stderr[-3000:]


def test_the_type_stub_names_what_the_extension_has():
    """env/floatbase/_floatbase.pyi (shipped with py.typed, so type checkers trust it) declares every public
    class, function and constant of the compiled module, and every public member of each class, and
    nothing the module lacks."""
    import ast
    from pathlib import Path

    import floatbase._floatbase as core

    stub = ast.parse((Path(fb.__file__).parent / "_floatbase.pyi").read_text())
    top: set[str] = set()
    for node in stub.body:
        if isinstance(node, ast.ClassDef):
            top.add(node.name)
            members = {n.name for n in node.body if isinstance(n, ast.FunctionDef) and not n.name.startswith("_")}
            members |= {n.target.id for n in node.body if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)}
            cls = getattr(core, node.name)
            inherited = set(dir(BaseException)) if issubclass(cls, BaseException) else set()
            public = {n for n in dir(cls) if not n.startswith("_")} - inherited
            assert members == public, (node.name, sorted(public - members), sorted(members - public))
        elif isinstance(node, ast.FunctionDef):
            top.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            top.add(node.target.id)
    assert {n for n in top if not n.startswith("_")} == {n for n in dir(core) if not n.startswith("_")}


@pytest.mark.parametrize("call, name", [
    (lambda bad: fb.Model.nao(shared_hip_yaw_pitch=bad), "shared_hip_yaw_pitch"),
    (lambda bad: fb.Model.from_urdf(fb.nao_urdf_path(), floating_base=bad), "floating_base"),
    (lambda bad: fb.Model.from_urdf_string(fb.nao_urdf(), floating_base=bad), "floating_base"),
    (lambda bad: fb.push_survives("double", (1, 0, 0), stepping=bad), "stepping"),
    (lambda bad: fb.largest_survived_impulse("double", 0.0, stepping=bad), "stepping"),
    (lambda bad: fb.run_balance_task(fb.Sim(fb.Model.nao()), reset=bad), "reset"),
])
@pytest.mark.parametrize("bad", [1, 0, "yes", None, 1.0])
def test_a_flag_takes_a_bool_only_and_names_itself_otherwise(call, name, bad):
    """A flag given an int, a string, None or a float is a ValueError naming it, worded as the envs' and
    `Sim`'s flags are (PyO3's own extraction raised a TypeError for these, and the envs a ValueError)."""
    with pytest.raises(ValueError, match=f"^{name} must be True or False, got "):
        call(bad)


def test_a_bool_is_no_index_count_time_or_factor(m, good):
    """Python's bools are ints (and floats to PyO3): taken silently, `True` would be frame 1, one step,
    sub-env 1, t = 1 s or a multiplier of 1. Each such argument refuses them with a ValueError naming it,
    and still takes the ints (numpy's too) and floats it is for."""
    import gymnasium as gym

    q, v, a = good
    with pytest.raises(ValueError, match="^a frame is a name or an index, got a bool$"):
        m.frame_placement(q, True)
    np.testing.assert_array_equal(m.frame_placement(q, np.int64(1)), m.frame_placement(q, 1))
    sim = fb.Sim(m)
    sim.reset()
    with pytest.raises(ValueError, match="^n must be an integer, got a bool$"):
        sim.step(n=True)
    assert sim.steps == 0
    sim.step(n=np.int64(2))
    assert sim.steps == 2
    task = fb.BalanceTask(m, sim.q)
    with pytest.raises(ValueError, match="^t must be a number, got a bool$"):
        task.phase_at(True)
    with pytest.raises(ValueError, match="^t must be a number, got a bool$"):
        task.targets(False, sim.q)
    assert task.phase_at(1)[0] == task.phase_at(1.0)[0]
    bare = fb.Model.from_urdf(fb.nao_urdf_path())
    for kw in ({"multiplier": True}, {"offset": False}):
        with pytest.raises(ValueError, match=f"^{next(iter(kw))} must be a number, got a bool$"):
            bare.declare_coupling("LHipYawPitch", "RHipYawPitch", **kw)
    assert bare.couplings == []
    bare.declare_coupling("LHipYawPitch", "RHipYawPitch", multiplier=1, offset=0)
    assert bare.couplings == [("LHipYawPitch", "RHipYawPitch", 1.0, 0.0)]
    venv = gym.make_vec("floatbase/NaoBalance-v3", 2, vectorization_mode="vector_entry_point", num_threads=1)
    core = venv.core
    core.reset_one(1, seed=3)
    for call in (lambda: core.reset_one(True), lambda: core.save(False), lambda: core.render_state(True),
                 lambda: core.restore(0, True)):
        with pytest.raises(ValueError, match="^i must be an integer, got a bool$"):
            call()
    handle = core.save(np.int64(1))
    with pytest.raises(ValueError, match="^handle must be an integer, got a bool$"):
        core.restore(True, 0)
    core.restore(handle, 0)
    assert core.observations()[0].tobytes() == core.observations()[1].tobytes()
    act = np.zeros((1,) + venv.single_action_space.shape, np.float32)
    for ids in ([True], np.array([True])):
        with pytest.raises(ValueError, match="^env_ids must be a sequence of environment indices"):
            core.step(act, env_ids=ids)
    core.step(act, env_ids=np.array([1]))
    venv.close()
