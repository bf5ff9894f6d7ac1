//! Contacts between a robot's collision shapes and the ground plane, and the solver of their impulses.
//!
//! Each shape touches the plane at a few points (box corners, sphere and capsule-end bottoms, cylinder
//! rims). A point within `margin` of the plane becomes a contact with a frame `[n, t₁, t₂]`; points
//! above the plane are kept too ("speculative" contacts) so that the solver stops an approach within the
//! step instead of letting it penetrate first.

pub mod solver;

use crate::model::{Data, Model, Shape};
use crate::spatial::{Mat3, Vec3, SE3};

/// The ground: the plane `n · x = offset` with unit normal `n` pointing out of the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ground {
    pub normal: Vec3,
    pub offset: f64,
}

impl Default for Ground {
    fn default() -> Self {
        Ground { normal: Vec3::z(), offset: 0.0 }
    }
}

impl Ground {
    /// A plane through the origin tilted by `angle` about the world x axis (`angle > 0` rises towards −y).
    pub fn tilted_about_x(angle: f64) -> Ground {
        Ground { normal: Vec3::new(0.0, -angle.sin(), angle.cos()), offset: 0.0 }
    }
    #[inline]
    pub fn distance(&self, p: &Vec3) -> f64 {
        self.normal.dot(p) - self.offset
    }
    /// Orthonormal contact frame: columns `[t₁, t₂, n]`, `t₁` along world x projected on the plane.
    pub fn frame(&self) -> Mat3 {
        let n = self.normal;
        let seed = if n.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
        let t1 = (seed - n * n.dot(&seed)).normalize();
        let t2 = n.cross(&t1);
        Mat3::from_columns(&[t1, t2, n])
    }
}

/// One contact point between shape `geometry` and the ground.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Contact {
    pub geometry: usize,
    /// Which point of the shape (corner, end), so warm starts follow the same point from step to step.
    pub feature: u8,
    /// The joint whose body carries the shape.
    pub joint: usize,
    /// The point on the body, in the world frame.
    pub point: Vec3,
    /// Signed distance to the plane (negative: penetration).
    pub distance: f64,
}

/// The lowest points of each shape of `model` (placed by the last kinematics pass in `data`) that lie
/// within `margin` of the ground, appended to `out`.
pub fn detect(model: &Model, data: &Data, ground: &Ground, margin: f64, out: &mut Vec<Contact>) {
    out.clear();
    let n = ground.normal;
    for (g, geom) in model.geometries.iter().enumerate() {
        let pose: SE3 = data.o_m_i[geom.parent_joint].compose(&geom.placement);
        let mut push = |feature: u8, point: Vec3| {
            let distance = ground.distance(&point);
            if distance < margin {
                out.push(Contact { geometry: g, feature, joint: geom.parent_joint, point, distance });
            }
        };
        match geom.shape {
            Shape::Box { half_extents: e } => {
                for c in 0..8u8 {
                    let s = Vec3::new(
                        if c & 1 == 0 { -e.x } else { e.x },
                        if c & 2 == 0 { -e.y } else { e.y },
                        if c & 4 == 0 { -e.z } else { e.z },
                    );
                    push(c, pose.act_point(&s));
                }
            }
            Shape::Sphere { radius } => push(0, pose.trans - n * radius),
            Shape::Capsule { radius, half_length } => {
                let axis: Vec3 = pose.rot.column(2).into();
                push(0, pose.trans + axis * half_length - n * radius);
                push(1, pose.trans - axis * half_length - n * radius);
            }
            Shape::Cylinder { radius, half_length } => {
                // The lowest rim point of each end disc.
                let axis: Vec3 = pose.rot.column(2).into();
                let radial = n - axis * axis.dot(&n);
                let r = if radial.norm() > 1e-9 { radial.normalize() * radius } else { Vec3::zeros() };
                push(0, pose.trans + axis * half_length - r);
                push(1, pose.trans - axis * half_length - r);
            }
        }
    }
}
