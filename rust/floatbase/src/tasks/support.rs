//! The support polygon and the trunk's tilt (the polygon geometry is `spatial::polygon`), the one implementation the balance run, the push trials, the
//! environments and (through the bindings) the Python side use: which ground contacts bear load, the
//! convex hull of their points on the ground plane, the signed distance of a point (the COG's ground
//! projection) to its edge, and the tilt of the trunk or of a sole from the vertical.

pub use crate::spatial::polygon::{convex_hull, convex_hull_into, polygon_margin};
pub use crate::spatial::tilt;
use crate::sim::ContactForce;

/// The least normal force (N) of a contact that bears load.
pub const LOAD_THRESHOLD: f64 = 1e-3;

/// A contact's normal force if it bears load (more than [`LOAD_THRESHOLD`]), else `None`.
#[inline]
pub fn normal_load(c: &ContactForce) -> Option<f64> {
    let f = c.force.dot(&c.normal);
    (f > LOAD_THRESHOLD).then_some(f)
}

/// A support polygon in reused buffers (no allocation once they have the capacity).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SupportPolygon {
    points: Vec<[f64; 2]>,
    hull: Vec<[f64; 2]>,
}

impl SupportPolygon {
    /// The hull of the loaded contacts' points (ground plane x, y).
    pub fn from_contacts(&mut self, contacts: &[ContactForce]) -> &[[f64; 2]] {
        self.from_points(contacts.iter().filter(|c| normal_load(c).is_some()).map(|c| [c.contact.point.x, c.contact.point.y]))
    }

    /// The hull of `points`.
    pub fn from_points(&mut self, points: impl IntoIterator<Item = [f64; 2]>) -> &[[f64; 2]] {
        self.points.clear();
        self.points.extend(points);
        convex_hull_into(&mut self.points, &mut self.hull);
        &self.hull
    }

    /// The last hull, counter-clockwise.
    pub fn hull(&self) -> &[[f64; 2]] {
        &self.hull
    }

    /// [`polygon_margin`] of `x` to the last hull.
    pub fn margin(&self, x: [f64; 2]) -> f64 {
        polygon_margin(&self.hull, x)
    }
}

/// The cosine of the trunk's tilt (the angle between its z axis and the world's) from the base
/// quaternion `q[3..7] = (x, y, z, w)` of a floating-base configuration.
#[inline]
pub fn trunk_cos_tilt(q: &[f64]) -> f64 {
    let (x, y) = (q[3], q[4]);
    1.0 - 2.0 * (x * x + y * y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tilts() {
        // A rotation by 0.3 rad about x: the trunk's quaternion (sin 0.15, 0, 0, cos 0.15).
        let a: f64 = 0.3;
        let q = [0.0, 0.0, 0.3, (a / 2.0).sin(), 0.0, 0.0, (a / 2.0).cos()];
        assert!((trunk_cos_tilt(&q) - a.cos()).abs() < 1e-15);
        let r = nalgebra::Rotation3::from_axis_angle(&crate::spatial::Vec3::y_axis(), a).into_inner();
        assert!((tilt(&r) - a).abs() < 1e-12);
    }
}
