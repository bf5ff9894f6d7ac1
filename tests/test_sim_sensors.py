"""The simulated sensors at rest against statics and the model's kinematics: FSRs carry the weight with
the centre of pressure under the COM, the accelerometer reads +g in its own frame, the gyro zero; the
noise has the requested standard deviation."""

from __future__ import annotations

import numpy as np
import pytest

import floatbase as fb

from sim_common import G, PD


@pytest.fixture(scope="module")
def nao() -> fb.Model:
    return fb.Model.nao()


@pytest.fixture(scope="module")
def standing(nao) -> fb.Sim:
    """The NAO standing under PD for 1 s (settled)."""
    sim = fb.Sim(nao)
    sim.reset()
    pd = PD(sim, sim.q)
    for _ in range(1000):
        sim.step(pd(sim))
    return sim


def test_fsr_names_and_shape(standing):
    assert standing.fsr_names == [f"{s}Fsr{c}" for s in "LR" for c in ("FL", "FR", "RL", "RR")]
    f = standing.fsr()
    assert f.shape == (8,) and f.dtype == np.float64 and np.all(f >= 0)


def test_fsrs_carry_the_weight_split_between_the_feet(nao, standing):
    f = standing.fsr()
    weight = nao.total_mass * G
    assert f.sum() == pytest.approx(weight, rel=0.01)
    assert f[:4].sum() == pytest.approx(weight / 2, rel=0.02)
    assert f[4:].sum() == pytest.approx(weight / 2, rel=0.02)
    # Every sensor of a flat foot carries some load.
    assert np.all(f > 0.05 * weight / 8), f


def test_fsr_centre_of_pressure_is_under_the_com(nao, standing):
    """At rest the ground reaction's centre of pressure lies on the vertical through the COM; the FSR
    readings, placed at their frames (the model's kinematics), must reproduce it."""
    q = standing.q
    f = standing.fsr()
    pos = np.array([nao.frame_placement(q, n + "_frame")[:3, 3] for n in standing.fsr_names])
    cop = (f[:, None] * pos).sum(0) / f.sum()
    np.testing.assert_allclose(cop[:2], nao.com(q)[:2], atol=2e-3)
    # And the contact forces of the last step give the same total as the FSRs.
    total = sum(c["force"] @ c["normal"] for c in standing.contacts())
    assert total == pytest.approx(f.sum(), rel=1e-9)


def test_imu_at_rest_reads_gravity_in_its_frame(nao, standing):
    imu = standing.imu()
    assert set(imu) == {"gyro", "accelerometer"}
    r_acc = nao.frame_placement(standing.q, "ImuTorsoAccelerometer_frame")[:3, :3]
    np.testing.assert_allclose(imu["accelerometer"], r_acc.T @ np.array([0.0, 0.0, G]), atol=0.02)
    assert np.linalg.norm(imu["accelerometer"]) == pytest.approx(G, abs=0.02)
    assert np.linalg.norm(imu["gyro"]) < 1e-3


def test_accelerometer_in_free_fall_reads_zero_and_gyro_the_rotation(nao):
    """Falling freely the accelerometer measures no specific force; a spinning body shows its rate."""
    sim = fb.Sim(nao, ground_offset=-1e3)
    q = nao.neutral()
    v = np.zeros(nao.nv)
    v[3:6] = (0.0, 0.0, 0.3)  # base angular velocity (base frame), about the torso's z
    sim.reset(q=q, v=v)
    sim.step(np.zeros(sim.nu), n=50)
    imu = sim.imu()
    assert np.linalg.norm(imu["accelerometer"]) < 0.05, imu
    r_gyro = nao.frame_placement(sim.q, "ImuTorsoGyrometer_frame")[:3, :3]
    r_base = nao.frame_placement(sim.q, "root_joint")[:3, :3]
    np.testing.assert_allclose(imu["gyro"], r_gyro.T @ r_base @ sim.v[3:6], atol=1e-9)


def test_sensor_noise_has_the_requested_standard_deviation(nao):
    clean = fb.Sim(nao)
    noisy = fb.Sim(nao, gyro_noise=0.01, accelerometer_noise=0.1, fsr_noise=0.5, seed=7)
    for s in (clean, noisy):
        s.reset()
    pd = PD(clean, clean.q)
    for _ in range(300):
        clean.step(pd(clean))
        noisy.step(pd(noisy))  # noise does not change the physics
    np.testing.assert_array_equal(clean.q, noisy.q)
    f0, i0 = clean.fsr(), clean.imu()
    f = np.array([noisy.fsr() for _ in range(2000)])
    imu = [noisy.imu() for _ in range(2000)]
    g = np.array([r["gyro"] for r in imu])
    a = np.array([r["accelerometer"] for r in imu])
    assert np.std(f - f0, axis=0) == pytest.approx(np.full(8, 0.5), rel=0.1)
    assert np.std(g - i0["gyro"], axis=0) == pytest.approx(np.full(3, 0.01), rel=0.1)
    assert np.std(a - i0["accelerometer"], axis=0) == pytest.approx(np.full(3, 0.1), rel=0.1)
    assert np.abs(np.mean(a - i0["accelerometer"], axis=0)).max() < 0.01  # unbiased
    # Re-seeding restarts the stream.
    noisy.seed(7)
    first = noisy.fsr()
    noisy.seed(7)
    np.testing.assert_array_equal(noisy.fsr(), first)


def test_a_model_without_the_nao_sensors(nao):
    box = fb.Model.from_urdf_string(
        '<robot name="b"><link name="b"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" '
        'iyy="0.01" iyz="0" izz="0.01"/></inertial><collision><geometry><sphere radius="0.1"/></geometry>'
        "</collision></link></robot>")
    sim = fb.Sim(box)
    assert sim.nu == 0 and sim.fsr_names == [] and sim.fsr().shape == (0,)
    with pytest.raises(ValueError, match="declares no IMU"):
        sim.imu()
    sim.step()
    assert np.isfinite(sim.q).all()


def test_sensors_are_declared_with_the_model_not_known_by_the_simulator(nao):
    """The simulator reads what a model declares (MuJoCo-style): the NAO loaded from its URDF has no
    sensors and stands in its neutral pose until they are declared; declared, it is the built-in NAO."""
    bare = fb.Model.from_urdf(fb.nao_urdf_path())
    assert bare.sensors == {"imu": None, "force_pads": [], "standing": None}
    sim = fb.Sim(bare)
    sim.reset()
    assert sim.fsr_names == [] and np.array_equal(sim.q[7:], bare.neutral()[7:])
    with pytest.raises(ValueError, match="IMU"):
        sim.imu()
    bare.declare_nao_sensors()
    assert bare.nu == 26 and bare.couplings == []  # the URDF has no <mimic>: two independent joints
    bare.declare_coupling("LHipYawPitch", "RHipYawPitch")  # the NAO's one hip yaw-pitch motor
    assert bare.nu == nao.nu == 25 and bare.couplings == nao.couplings
    s = bare.sensors
    assert s["imu"]["gyro_frame"] == "ImuTorsoGyrometer_frame" and [p["geometry"] for p in s["force_pads"]] == ["l_sole", "r_sole"]
    # Declared, and after a pickle round trip, the URDF NAO simulates exactly as the built-in one.
    import pickle

    for m in (bare, pickle.loads(pickle.dumps(bare))):
        a, b = fb.Sim(m), fb.Sim(nao)
        for x in (a, b):
            x.reset()
            x.step(np.full(x.nu, 0.05), n=50)
        assert a.fsr_names == b.fsr_names
        np.testing.assert_array_equal(a.q, b.q)
        np.testing.assert_array_equal(a.fsr(), b.fsr())
        np.testing.assert_array_equal(a.imu()["accelerometer"], b.imu()["accelerometer"])


def test_any_model_can_declare_force_pads_and_an_imu():
    box = fb.Model.from_urdf_string(
        '<robot name="b"><link name="b"><inertial><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" '
        'iyy="0.01" iyz="0" izz="0.01"/></inertial><collision name="base"><geometry><box size="0.2 0.1 0.05"/>'
        "</geometry></collision></link></robot>")
    frames = [f for f in box.frame_names if f != "universe"]
    with pytest.raises(ValueError, match="4 frames"):
        box.declare_force_pads("base", frames[:1])
    with pytest.raises(ValueError, match="no collision shape named 'nope'"):
        box.declare_force_pads("nope", frames[:1] * 4)
    geometry = box.geometries[0]["name"]
    box.declare_force_pads(geometry, [frames[0]] * 4, name="pad")
    box.declare_imu(frames[0], frames[0])
    sim = fb.Sim(box)
    sim.reset()
    sim.step(n=300)  # settles on the ground
    f = sim.fsr()
    assert len(sim.fsr_names) == 4
    assert f.sum() == pytest.approx(2 * G, rel=1e-3)  # the pads carry the weight
    assert sim.imu()["accelerometer"] == pytest.approx([0, 0, G], abs=1e-3)
