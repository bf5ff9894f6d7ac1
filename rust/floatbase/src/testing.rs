//! Test fixtures: a seeded generator and random kinematic trees with every joint kind.

use crate::model::{Axis, Frame, FrameKind, JointKind, JointLimits, Model};
use crate::spatial::{Inertia, Mat3, Vec3, SE3};

pub use crate::rng::Rng;

/// Test helpers on top of the generator.
pub trait RngExt {
    fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64>;
    fn vec3(&mut self, s: f64) -> Vec3;
}

impl RngExt for Rng {
    fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.range(lo, hi)).collect()
    }
    fn vec3(&mut self, s: f64) -> Vec3 {
        Vec3::new(self.range(-s, s), self.range(-s, s), self.range(-s, s))
    }
}

fn random_inertia(rng: &mut Rng) -> Inertia {
    let m = rng.range(0.2, 2.0);
    let a = Mat3::from_fn(|_, _| rng.range(-0.1, 0.1));
    let rot = a * a.transpose() + Mat3::identity() * 0.01;
    Inertia::from_com(m, rng.vec3(0.1), rot)
}

/// A random tree of `n` movable joints (a free-flyer root if `floating`), mixing revolute joints about
/// x/y/z and skew axes, continuous and prismatic joints, with a frame on every body.
pub fn random_tree(seed: u64, n: usize, floating: bool) -> Model {
    let mut rng = Rng::new(seed);
    let mut model = Model::new("random");
    let mut chain = vec![0usize];
    // With a floating base every other joint hangs below it.
    let min_chain = if floating { 2 } else { 1 };
    if floating {
        let id = model.add_joint(0, JointKind::FreeFlyer, "root_joint", SE3::identity(), JointLimits::default()).unwrap();
        model.inertias[id] = random_inertia(&mut rng);
        chain.push(id);
    }
    for k in 0..n {
        // Parent: the last joint or one of its ancestors, so the order stays depth-first.
        let back = (rng.next_u64() % 3) as usize;
        let keep = chain.len().saturating_sub(back).max(min_chain);
        chain.truncate(keep);
        let parent = *chain.last().unwrap();
        let axis = match k % 5 {
            0 => Axis::X,
            1 => Axis::Y,
            2 => Axis::Z,
            _ => Axis::from_direction(rng.vec3(1.0)).unwrap(),
        };
        let kind = match k % 7 {
            3 => JointKind::Prismatic(axis),
            5 => JointKind::RevoluteUnbounded(axis),
            _ => JointKind::Revolute(axis),
        };
        let placement = SE3::from_rpy_xyz([rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)], [rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), rng.range(-0.3, 0.3)]);
        let limits = JointLimits { lower: -2.0, upper: 2.0, velocity: 5.0, effort: 10.0 };
        let id = model.add_joint(parent, kind, &format!("j{k}"), placement, limits).unwrap();
        model.inertias[id] = random_inertia(&mut rng);
        let fp = SE3::from_rpy_xyz([0.1, 0.2, 0.3], [rng.range(-0.2, 0.2), 0.05, rng.range(-0.2, 0.2)]);
        model.add_frame(Frame { name: format!("f{k}"), kind: FrameKind::Operational, parent_joint: id, placement: fp });
        chain.push(id);
    }
    model
}

/// A random configuration and velocity of `model`.
pub fn random_state(model: &Model, rng: &mut Rng) -> (Vec<f64>, Vec<f64>) {
    let mut q = vec![0.0; model.nq];
    crate::algorithms::random_configuration(model, || rng.uniform(), &mut q);
    let v = rng.vec(model.nv, -2.0, 2.0);
    (q, v)
}

pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}
