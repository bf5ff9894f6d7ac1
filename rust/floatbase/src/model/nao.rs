//! The built-in NAO H25 V5: 26 joints (head 2, legs 2 × 6, arms 2 × 6) on a free-flyer root, from
//! floatbase's own model file `models/nao_h25v50.urdf` (the published NAO V5 figures, with floatbase's
//! collision shapes). Its joints, frames and inertias are those Pinocchio builds from the same file.
//! As on the robot, `LHipYawPitch` and `RHipYawPitch` are one motor (a declared coupling, 25 actuators);
//! [`nao_with`]`(false)` keeps them independent (26 actuators), as the URDF alone describes them.

use super::urdf::parse_urdf;
use super::Model;

/// The URDF text of the built-in NAO.
pub const NAO_URDF: &str = include_str!("../../models/nao_h25v50.urdf");

/// The NAO H25 V5 with a floating base: `nq = 33`, `nv = 32`, 5.305402 kg, with its sensors declared
/// (`declare_nao_sensors`) and one hip yaw-pitch motor (`declare_nao_hip_yaw_pitch`): 25 actuators.
pub fn nao() -> Model {
    nao_with(true)
}

/// The built-in NAO with (`true`, the robot) or without (`false`: 26 independent joints, 26 actuators)
/// the shared hip yaw-pitch motor.
pub fn nao_with(shared_hip_yaw_pitch: bool) -> Model {
    let mut m = parse_urdf(NAO_URDF, true).expect("the built-in NAO model is a valid URDF");
    declare_nao_sensors(&mut m).expect("the built-in NAO has its sensor frames");
    if shared_hip_yaw_pitch {
        declare_nao_hip_yaw_pitch(&mut m).expect("the built-in NAO has both hip yaw-pitch joints");
    }
    m
}

/// Declares the NAO's one hip yaw-pitch motor: `RHipYawPitch = LHipYawPitch` (`LHipYawPitch` primary).
pub fn declare_nao_hip_yaw_pitch(m: &mut Model) -> Result<(), super::ModelError> {
    m.declare_coupling("LHipYawPitch", "RHipYawPitch", 1.0, 0.0)
}

/// Declares the NAO's sensors and standing posture on a model of the NAO (the built-in one, or one loaded
/// from a NAO URDF with the same frame and shape names): the torso IMU (`ImuTorsoGyrometer_frame`,
/// `ImuTorsoAccelerometer_frame`), the four force-sensitive resistors under each sole (shapes `l_sole`,
/// `r_sole`, frames `{L,R}Fsr{FL,FR,RL,RR}_frame`, left foot first) and [`standing_configuration`].
pub fn declare_nao_sensors(m: &mut Model) -> Result<(), super::ModelError> {
    m.declare_imu("torso", "ImuTorsoGyrometer_frame", "ImuTorsoAccelerometer_frame")?;
    for (sole, side) in [("l_sole", "L"), ("r_sole", "R")] {
        let frames = ["FL", "FR", "RL", "RR"].map(|c| format!("{side}Fsr{c}_frame"));
        m.declare_force_pads(&format!("{side}Fsr"), sole, [&frames[0], &frames[1], &frames[2], &frames[3]])?;
    }
    let q = standing_configuration(m);
    m.declare_standing(&q)
}

/// NAO's standing posture, by joint name (others at zero): knees bent with hip + knee + ankle pitch = 0
/// so the soles stay parallel to the trunk, arms hanging slightly forward and out, hands half open (off
/// their stops).
pub const STANDING_POSTURE: [(&str, f64); 16] = [
    ("LHipPitch", -0.25),
    ("LKneePitch", 0.5),
    ("LAnklePitch", -0.25),
    ("RHipPitch", -0.25),
    ("RKneePitch", 0.5),
    ("RAnklePitch", -0.25),
    ("LShoulderPitch", 1.45),
    ("LShoulderRoll", 0.15),
    ("LElbowYaw", -1.2),
    ("LElbowRoll", -0.5),
    ("RShoulderPitch", 1.45),
    ("RShoulderRoll", -0.15),
    ("RElbowYaw", 1.2),
    ("RElbowRoll", 0.5),
    ("LHand", 0.3),
    ("RHand", 0.3),
];

/// The neutral configuration of `model` with the joints of [`STANDING_POSTURE`] it has set to their angles.
pub fn standing_configuration(model: &Model) -> Vec<f64> {
    let mut q = model.neutral();
    for (name, angle) in STANDING_POSTURE {
        if let Ok(j) = model.joint_id(name) {
            q[model.joints[j].idx_q] = angle;
        }
    }
    q
}

impl Model {
    /// The built-in NAO H25 V5; see [`nao()`].
    pub fn nao() -> Model {
        nao()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{FrameKind, JointKind, Shape};
    use crate::spatial::Vec3;

    /// Pinocchio's joint order for this file (children of a link in name order).
    const JOINTS: [&str; 26] = [
        "HeadYaw",
        "HeadPitch",
        "LHipYawPitch",
        "LHipRoll",
        "LHipPitch",
        "LKneePitch",
        "LAnklePitch",
        "LAnkleRoll",
        "LShoulderPitch",
        "LShoulderRoll",
        "LElbowYaw",
        "LElbowRoll",
        "LWristYaw",
        "LHand",
        "RHipYawPitch",
        "RHipRoll",
        "RHipPitch",
        "RKneePitch",
        "RAnklePitch",
        "RAnkleRoll",
        "RShoulderPitch",
        "RShoulderRoll",
        "RElbowYaw",
        "RElbowRoll",
        "RWristYaw",
        "RHand",
    ];

    #[test]
    fn dimensions_mass_and_joint_order() {
        let m = Model::nao();
        assert_eq!((m.nq, m.nv, m.njoints()), (33, 32, 28));
        assert!((m.total_mass() - 5.305402).abs() < 1e-9, "{}", m.total_mass());
        assert_eq!(m.joints[1].name, "root_joint");
        assert_eq!(m.joints[1].kind, JointKind::FreeFlyer);
        let names: Vec<&str> = m.joints[2..].iter().map(|j| j.name.as_str()).collect();
        assert_eq!(names, JOINTS);
        assert!(m.joints[2..].iter().all(|j| matches!(j.kind, JointKind::Revolute(_))));
    }

    #[test]
    fn leg_joints_have_the_leg_motor_limits() {
        let m = nao();
        let legs: Vec<_> = m.joints.iter().filter(|j| ["Hip", "Knee", "Ankle"].iter().any(|p| j.name.contains(p))).collect();
        assert_eq!(legs.len(), 12);
        for j in legs {
            let effort = m.effort_limit[j.idx_v];
            assert!((3.0226..=3.348).contains(&effort), "{}: {effort}", j.name);
            assert!(m.lower_limit[j.idx_q] < 0.0 && m.upper_limit[j.idx_q] > 0.0, "{}", j.name);
        }
    }

    #[test]
    fn sensor_frames_exist() {
        let m = nao();
        for name in [
            "torso",
            "l_sole",
            "r_sole",
            "LFsrFL_frame",
            "LFsrFR_frame",
            "LFsrRL_frame",
            "LFsrRR_frame",
            "RFsrFL_frame",
            "RFsrFR_frame",
            "RFsrRL_frame",
            "RFsrRR_frame",
            "ImuTorsoAccelerometer_frame",
            "ImuTorsoGyrometer_frame",
            "gaze",
            "l_gripper",
            "r_gripper",
            "CameraTop_frame",
            "CameraBottom_frame",
            "CameraTop_optical_frame",
        ] {
            let f = &m.frames[m.frame_id(name).unwrap()];
            assert_eq!(f.kind, FrameKind::Body, "{name}");
        }
        let sole = &m.frames[m.frame_id("l_sole").unwrap()];
        assert_eq!(m.joints[sole.parent_joint].name, "LAnkleRoll");
        assert_eq!(sole.placement.trans, Vec3::new(0.0, 0.0, -0.04511));
    }

    #[test]
    fn collision_shapes_cover_the_body_and_the_soles() {
        let m = nao();
        assert!(m.geometries.len() > 10, "{}", m.geometries.len());
        for side in ["l", "r"] {
            let sole = &m.frames[m.frame_id(&format!("{side}_sole")).unwrap()];
            let g = m.geometries.iter().find(|g| g.name == format!("{side}_sole")).expect("a sole box");
            let Shape::Box { half_extents: h } = g.shape else { panic!("{:?}", g.shape) };
            assert!((h - Vec3::new(0.08, 0.045, 0.0075)).norm() < 1e-15);
            assert_eq!(g.parent_joint, sole.parent_joint);
            // In the sole frame: bottom face in z = 0, every FSR inside the footprint.
            let in_sole = sole.placement.inverse().compose(&g.placement);
            assert!((in_sole.trans.z - h.z).abs() < 1e-15);
            for corner in ["FL", "FR", "RL", "RR"] {
                let fsr = &m.frames[m.frame_id(&format!("{}Fsr{corner}_frame", side.to_uppercase())).unwrap()];
                let p = g.placement.act_inv_point(&fsr.placement.trans);
                assert!(p.x.abs() < h.x && p.y.abs() < h.y && (p.z + h.z).abs() < 1e-15, "{side} {corner}: {p:?}");
            }
        }
        let capsules = m.geometries.iter().filter(|g| matches!(g.shape, Shape::Capsule { .. })).count();
        assert_eq!(capsules, 10);
    }
}
