//! URDF loader. It rebuilds the model Pinocchio's `buildModelFromUrdf` builds (checked against
//! Pinocchio 4.1 on urdfdom 6), joint for joint and frame for frame, so results compare one-to-one:
//!
//! - The root link is the one link that is no joint's child. With a floating base a free flyer named
//!   `root_joint` carries it; otherwise it is fixed to the universe (joint 0).
//! - Joints are numbered depth first from the root link, a link's child joints taken in byte order of
//!   their names (urdfdom keeps the joints in a `std::map`, whatever their order in the file).
//! - A movable joint leaves its `Joint` frame, then a `Body` frame (identity) for its child link.
//! - A fixed joint is merged away: its child link's inertia joins the body of the nearest movable
//!   ancestor, and it leaves a `FixedJoint` frame named after it, then a `Body` frame for its child link,
//!   both at the placement accumulated from that ancestor.
//! - `rpy` becomes a rotation through urdfdom's quaternion, as in Pinocchio, so placements agree to the
//!   last bit. Axes are normalised. `<mimic>` is ignored: the joint stays independent (Pinocchio's
//!   default).
//! - Revolute and prismatic joints need a `<limit>` with `effort` and `velocity` (`lower`, `upper`
//!   default to 0); a continuous joint takes only `effort` and `velocity` from it.
//!
//! Collision `box`, `sphere` and `cylinder` elements, and the non-standard `capsule radius length`
//! (length of the cylindrical part, as in SDFormat), become [`Geometry`] entries of the merged body;
//! meshes are skipped. Standard URDF has no capsule and urdfdom drops a collision it cannot read, so a
//! file meant for other tools too can write a capsule as a cylinder marked `floatbase:capsule="true"`
//! (namespace [`FLOATBASE_NS`]): other parsers see the capsule's cylindrical part. A geometry is named
//! after its link, with `_k` appended when the link has several.
//!
//! floatbase is stricter than urdfdom, which accepts these: a negative mass, an inertia that is not
//! positive semi-definite, a negative effort or velocity limit, a zero axis, `lower > upper` and an
//! unknown collision geometry are errors. Every error names the element and its line.
//!
//! The frame list equals Pinocchio's but for frame 0, which [`Model::new`] makes a `Joint` frame
//! (Pinocchio: `FIXED_JOINT`).

use super::{Axis, Frame, FrameKind, Geometry, JointKind, JointLimits, Model, ModelError, Shape};
use crate::spatial::{Inertia, Mat3, Vec3, SE3};
use roxmltree::{Document, Node};
use std::collections::HashMap;
use std::path::Path;

/// XML namespace of floatbase's URDF extensions (`xmlns:floatbase="urn:floatbase"`).
pub const FLOATBASE_NS: &str = "urn:floatbase";

/// Builds a model from URDF text; `floating_base` puts a free flyer `root_joint` under the root link.
pub fn parse_urdf(xml: &str, floating_base: bool) -> Result<Model, ModelError> {
    let doc =
        Document::parse(xml).map_err(|e| ModelError::Urdf { line: Some(e.pos().row), message: format!("not well-formed XML: {e}") })?;
    let robot = doc.root_element();
    if !robot.has_tag_name("robot") {
        return Err(error_at(robot, format!("the root element is <{}>, not <robot>", robot.tag_name().name())));
    }
    let name = required(robot, "name", "")?;

    let mut links: Vec<Link> = Vec::new();
    let mut link_ids: HashMap<&str, usize> = HashMap::new();
    for node in robot.children().filter(|n| n.has_tag_name("link")) {
        let link = parse_link(node)?;
        if link_ids.insert(link.name, links.len()).is_some() {
            return Err(error_at(node, format!("link '{}' is defined twice", link.name)));
        }
        links.push(link);
    }
    if links.is_empty() {
        return Err(error_at(robot, format!("robot '{name}' has no <link>")));
    }

    let mut joints: Vec<UrdfJoint> = Vec::new();
    for node in robot.children().filter(|n| n.has_tag_name("joint")) {
        let joint = parse_joint(node, &link_ids)?;
        if joints.iter().any(|j| j.name == joint.name) {
            return Err(error_at(node, format!("joint '{}' is defined twice", joint.name)));
        }
        let child = &mut links[joint.child];
        if let Some(other) = child.parent_joint.replace(joints.len()) {
            let msg = format!("link '{}' is the child of both joint '{}' and joint '{}'", child.name, joints[other].name, joint.name);
            return Err(error_at(node, msg));
        }
        links[joint.parent].child_joints.push(joints.len());
        joints.push(joint);
    }
    for link in &mut links {
        link.child_joints.sort_by(|&a, &b| joints[a].name.cmp(joints[b].name));
    }

    let roots: Vec<usize> = (0..links.len()).filter(|&l| links[l].parent_joint.is_none()).collect();
    let root = match roots[..] {
        [root] => root,
        [] => return Err(cycle_error(&links, &joints, 0)),
        [first, second, ..] => {
            let msg = format!(
                "links '{}' and '{}' are both roots (no joint's child); a URDF tree has one",
                links[first].name, links[second].name
            );
            return Err(error_at(links[second].node, msg));
        }
    };

    let mut model = Model::new(name);
    let root_joint = if floating_base {
        model
            .add_joint(0, JointKind::FreeFlyer, "root_joint", SE3::identity(), JointLimits::default())
            .map_err(|e| error_at(robot, e.to_string()))?
    } else {
        0
    };
    // Where each link's body frame is: its joint and the pose in that joint's frame.
    let mut body: Vec<Option<(usize, SE3)>> = vec![None; links.len()];
    attach_link(&mut model, &links[root], root_joint, SE3::identity());
    body[root] = Some((root_joint, SE3::identity()));
    // Depth first, children in name order: a stack holding each link's child joints reversed.
    let mut stack: Vec<usize> = links[root].child_joints.iter().rev().copied().collect();
    while let Some(j) = stack.pop() {
        let joint = &joints[j];
        let (parent, parent_pose) = body[joint.parent].expect("a parent link is visited before its child joints");
        let pose = parent_pose.compose(&joint.origin);
        let (id, link_pose) = match joint.kind {
            Some(kind) => {
                let id = model.add_joint(parent, kind, joint.name, pose, joint.limits).map_err(|e| error_at(joint.node, e.to_string()))?;
                (id, SE3::identity())
            }
            None => {
                model.add_frame(Frame { name: joint.name.into(), kind: FrameKind::FixedJoint, parent_joint: parent, placement: pose });
                (parent, pose)
            }
        };
        let link = &links[joint.child];
        attach_link(&mut model, link, id, link_pose);
        body[joint.child] = Some((id, link_pose));
        stack.extend(link.child_joints.iter().rev());
    }
    if let Some(unreached) = body.iter().position(Option::is_none) {
        return Err(cycle_error(&links, &joints, unreached));
    }
    Ok(model)
}

/// Reads and parses a URDF file; see [`parse_urdf`].
pub fn load_urdf(path: &Path, floating_base: bool) -> Result<Model, ModelError> {
    let xml = std::fs::read_to_string(path)
        .map_err(|e| ModelError::Urdf { line: None, message: format!("cannot read '{}': {e}", path.display()) })?;
    parse_urdf(&xml, floating_base).map_err(|e| match e {
        ModelError::Urdf { line, message } => ModelError::Urdf { line, message: format!("{}: {message}", path.display()) },
        other => other,
    })
}

impl Model {
    /// A model from URDF text; see [`parse_urdf`].
    pub fn from_urdf_str(xml: &str, floating_base: bool) -> Result<Model, ModelError> {
        parse_urdf(xml, floating_base)
    }

    /// A model from a URDF file; see [`parse_urdf`].
    pub fn from_urdf_file(path: impl AsRef<Path>, floating_base: bool) -> Result<Model, ModelError> {
        load_urdf(path.as_ref(), floating_base)
    }
}

struct Link<'a, 'i> {
    name: &'a str,
    node: Node<'a, 'i>,
    /// Inertia in the link frame.
    inertia: Inertia,
    /// Collision shapes and their poses in the link frame.
    shapes: Vec<(SE3, Shape)>,
    parent_joint: Option<usize>,
    child_joints: Vec<usize>,
}

struct UrdfJoint<'a, 'i> {
    name: &'a str,
    node: Node<'a, 'i>,
    /// `None` for a fixed joint.
    kind: Option<JointKind>,
    parent: usize,
    child: usize,
    /// Pose of the joint frame in the parent link frame.
    origin: SE3,
    limits: JointLimits,
}

/// Adds a link's body frame, inertia and collision shapes to joint `joint`, the link frame being at
/// `pose` in the joint frame.
fn attach_link(model: &mut Model, link: &Link, joint: usize, pose: SE3) {
    model.add_frame(Frame { name: link.name.into(), kind: FrameKind::Body, parent_joint: joint, placement: pose });
    model.append_body(joint, &link.inertia, &pose);
    for (k, (shape_pose, shape)) in link.shapes.iter().enumerate() {
        let name = if link.shapes.len() == 1 { link.name.to_string() } else { format!("{}_{k}", link.name) };
        model.add_geometry(Geometry { name, parent_joint: joint, placement: pose.compose(shape_pose), shape: *shape });
    }
}

fn parse_link<'a, 'i>(node: Node<'a, 'i>) -> Result<Link<'a, 'i>, ModelError> {
    let name = required(node, "name", "")?;
    let owner = format!("link '{name}'");
    let inertia = match child_elem(node, "inertial") {
        Some(inertial) => parse_inertial(inertial, &owner)?,
        None => Inertia::zero(),
    };
    let mut shapes = Vec::new();
    for collision in node.children().filter(|n| n.has_tag_name("collision")) {
        if let Some(shape) = parse_collision(collision, &owner)? {
            shapes.push(shape);
        }
    }
    Ok(Link { name, node, inertia, shapes, parent_joint: None, child_joints: Vec::new() })
}

/// `<inertial>`: mass and inertia about the centre of mass in the frame `<origin>` gives (rotated back
/// into the link frame).
fn parse_inertial(node: Node, owner: &str) -> Result<Inertia, ModelError> {
    let frame = parse_origin(node, owner)?;
    let mass_node = required_child(node, "mass", owner)?;
    let mass = required_number(mass_node, "value", owner)?;
    if mass < 0.0 {
        return Err(error_at(mass_node, format!("{owner}: negative mass {mass}")));
    }
    let inertia = required_child(node, "inertia", owner)?;
    let mut i = [0.0; 6];
    for (value, attr) in i.iter_mut().zip(["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]) {
        *value = required_number(inertia, attr, owner)?;
    }
    let [ixx, ixy, ixz, iyy, iyz, izz] = i;
    let rot_com = Mat3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
    // A rotational inertia is positive semi-definite; a negative principal moment is no body's (and
    // would turn the dynamics' results into NaN further on).
    let moments = rot_com.symmetric_eigenvalues();
    let scale = moments.iter().fold(1e-12f64, |m, x| m.max(x.abs()));
    if moments.iter().any(|&x| x < -1e-9 * scale) {
        return Err(error_at(inertia, format!("{owner}: the inertia is not positive semi-definite (principal moments {:.3e}, {:.3e}, {:.3e})", moments[0], moments[1], moments[2])));
    }
    Ok(Inertia::from_com(mass, frame.trans, frame.rot * rot_com * frame.rot.transpose()))
}

/// One `<collision>`: its pose in the link frame and shape, or `None` for a mesh.
fn parse_collision(node: Node, owner: &str) -> Result<Option<(SE3, Shape)>, ModelError> {
    let pose = parse_origin(node, owner)?;
    let geometry = required_child(node, "geometry", owner)?;
    let Some(g) = geometry.children().find(Node::is_element) else {
        return Err(error_at(geometry, format!("{owner}: empty <geometry>")));
    };
    let shape = match g.tag_name().name() {
        "box" => Shape::Box { half_extents: Vec3::from(positive::<3>(g, "size", owner)?) / 2.0 },
        "sphere" => Shape::Sphere { radius: positive::<1>(g, "radius", owner)?[0] },
        "cylinder" | "capsule" => {
            let radius = positive::<1>(g, "radius", owner)?[0];
            let half_length = positive::<1>(g, "length", owner)?[0] / 2.0;
            let capsule = match (g.tag_name().name(), g.attribute((FLOATBASE_NS, "capsule"))) {
                ("capsule", _) | (_, Some("true")) => true,
                (_, None | Some("false")) => false,
                (_, Some(v)) => return Err(error_at(g, format!("{owner}: floatbase:capsule=\"{v}\" is neither \"true\" nor \"false\""))),
            };
            if capsule {
                Shape::Capsule { radius, half_length }
            } else {
                Shape::Cylinder { radius, half_length }
            }
        }
        "mesh" => return Ok(None),
        other => return Err(error_at(g, format!("{owner}: unsupported collision geometry <{other}>"))),
    };
    Ok(Some((pose, shape)))
}

fn parse_joint<'a, 'i>(node: Node<'a, 'i>, link_ids: &HashMap<&str, usize>) -> Result<UrdfJoint<'a, 'i>, ModelError> {
    let name = required(node, "name", "")?;
    let owner = format!("joint '{name}'");
    let link = |tag: &str| -> Result<usize, ModelError> {
        let n = required_child(node, tag, &owner)?;
        let link = required(n, "link", &owner)?;
        link_ids.get(link).copied().ok_or_else(|| error_at(n, format!("{owner}: unknown {tag} link '{link}'")))
    };
    let (parent, child) = (link("parent")?, link("child")?);
    let origin = parse_origin(node, &owner)?;
    let axis = || -> Result<Axis, ModelError> {
        let Some(a) = child_elem(node, "axis") else { return Ok(Axis::X) };
        let xyz = numbers::<3>(a, "xyz", &owner)?.ok_or_else(|| missing(a, "xyz", &owner))?;
        Axis::from_direction(Vec3::from(xyz)).ok_or_else(|| error_at(a, format!("{owner}: zero axis")))
    };
    let ty = required(node, "type", &owner)?;
    let kind = match ty {
        "revolute" => Some(JointKind::Revolute(axis()?)),
        "continuous" => Some(JointKind::RevoluteUnbounded(axis()?)),
        "prismatic" => Some(JointKind::Prismatic(axis()?)),
        "fixed" => None,
        "floating" | "planar" => {
            return Err(error_at(
                node,
                format!("{owner}: unsupported joint type '{ty}' (floatbase reads revolute, continuous, prismatic and fixed)"),
            ))
        }
        _ => return Err(error_at(node, format!("{owner}: unknown joint type '{ty}'"))),
    };
    let limits = match kind {
        Some(kind) => parse_limits(node, kind, &owner)?,
        None => JointLimits::default(),
    };
    Ok(UrdfJoint { name, node, kind, parent, child, origin, limits })
}

/// `<limit>`: required for revolute and prismatic joints, optional for continuous ones (whose position
/// is unbounded).
fn parse_limits(node: Node, kind: JointKind, owner: &str) -> Result<JointLimits, ModelError> {
    let mut limits = JointLimits::default();
    let bounded = !matches!(kind, JointKind::RevoluteUnbounded(_));
    let Some(l) = child_elem(node, "limit") else {
        if bounded {
            return Err(error_at(node, format!("{owner}: a {} joint needs a <limit>", kind.short_name())));
        }
        return Ok(limits);
    };
    limits.effort = required_number(l, "effort", owner)?;
    limits.velocity = required_number(l, "velocity", owner)?;
    for (name, x) in [("effort", limits.effort), ("velocity", limits.velocity)] {
        if x < 0.0 {
            return Err(error_at(l, format!("{owner}: negative {name} limit {x}")));
        }
    }
    if bounded {
        limits.lower = numbers::<1>(l, "lower", owner)?.map_or(0.0, |[x]| x);
        limits.upper = numbers::<1>(l, "upper", owner)?.map_or(0.0, |[x]| x);
        if limits.lower > limits.upper {
            return Err(error_at(l, format!("{owner}: lower limit {} above upper limit {}", limits.lower, limits.upper)));
        }
    }
    Ok(limits)
}

/// The optional `<origin xyz rpy>` child of `node`; identity when absent.
fn parse_origin(node: Node, owner: &str) -> Result<SE3, ModelError> {
    let Some(o) = child_elem(node, "origin") else { return Ok(SE3::identity()) };
    let xyz = numbers::<3>(o, "xyz", owner)?.unwrap_or([0.0; 3]);
    let rpy = numbers::<3>(o, "rpy", owner)?.unwrap_or([0.0; 3]);
    Ok(SE3::new(rpy_rotation(rpy), Vec3::from(xyz)))
}

/// URDF `rpy` (`Rz(yaw) Ry(pitch) Rx(roll)`) computed as urdfdom and Pinocchio do: urdfdom's unit
/// quaternion, then Eigen's quaternion-to-matrix formula. Equal to `SE3::from_rpy_xyz` up to rounding.
fn rpy_rotation([roll, pitch, yaw]: [f64; 3]) -> Mat3 {
    let (sr, cr) = (roll / 2.0).sin_cos();
    let (sp, cp) = (pitch / 2.0).sin_cos();
    let (sy, cy) = (yaw / 2.0).sin_cos();
    let x = sr * cp * cy - cr * sp * sy;
    let y = cr * sp * cy + sr * cp * sy;
    let z = cr * cp * sy - sr * sp * cy;
    let w = cr * cp * cy + sr * sp * sy;
    let s = (x * x + y * y + z * z + w * w).sqrt();
    let (x, y, z, w) = (x / s, y / s, z / s, w / s);
    let (tx, ty, tz) = (2.0 * x, 2.0 * y, 2.0 * z);
    let (twx, twy, twz) = (tx * w, ty * w, tz * w);
    let (txx, txy, txz) = (tx * x, ty * x, tz * x);
    let (tyy, tyz, tzz) = (ty * y, tz * y, tz * z);
    Mat3::new(1.0 - (tyy + tzz), txy - twz, txz + twy, txy + twz, 1.0 - (txx + tzz), tyz - twx, txz - twy, tyz + twx, 1.0 - (txx + tyy))
}

/// The error found in `node`, at the line where it starts.
fn error_at(node: Node, message: String) -> ModelError {
    ModelError::Urdf { line: Some(node.document().text_pos_at(node.range().start).row), message }
}

/// `owner` names the element the error is about (empty while its name is unknown).
fn missing(node: Node, attr: &str, owner: &str) -> ModelError {
    let prefix = if owner.is_empty() { String::new() } else { format!("{owner}: ") };
    error_at(node, format!("{prefix}<{}> has no '{attr}' attribute", node.tag_name().name()))
}

fn required<'a>(node: Node<'a, '_>, attr: &str, owner: &str) -> Result<&'a str, ModelError> {
    node.attribute(attr).ok_or_else(|| missing(node, attr, owner))
}

/// The first child element of `node` named `tag`, as urdfdom reads it.
fn child_elem<'a, 'i>(node: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
    node.children().find(|n| n.has_tag_name(tag))
}

fn required_child<'a, 'i>(node: Node<'a, 'i>, tag: &str, owner: &str) -> Result<Node<'a, 'i>, ModelError> {
    child_elem(node, tag).ok_or_else(|| error_at(node, format!("{owner}: <{}> has no <{tag}>", node.tag_name().name())))
}

/// Attribute `attr` of `node` as exactly `N` whitespace-separated finite numbers; `None` when absent.
/// Errors point at the attribute's line.
fn numbers<const N: usize>(node: Node, attr: &str, owner: &str) -> Result<Option<[f64; N]>, ModelError> {
    let Some(a) = node.attribute_node(attr) else { return Ok(None) };
    let bad = |what: String| ModelError::Urdf {
        line: Some(node.document().text_pos_at(a.range().start).row),
        message: format!("{owner}: <{} {attr}=\"{}\">: {what}", node.tag_name().name(), a.value()),
    };
    let mut out = [0.0; N];
    let mut count = 0;
    for token in a.value().split_whitespace() {
        let x: f64 = token.parse().ok().filter(|x: &f64| x.is_finite()).ok_or_else(|| bad(format!("'{token}' is not a finite number")))?;
        if count < N {
            out[count] = x;
        }
        count += 1;
    }
    if count != N {
        return Err(bad(format!("expected {N} number{}, found {count}", if N == 1 { "" } else { "s" })));
    }
    Ok(Some(out))
}

fn required_number(node: Node, attr: &str, owner: &str) -> Result<f64, ModelError> {
    Ok(numbers::<1>(node, attr, owner)?.ok_or_else(|| missing(node, attr, owner))?[0])
}

/// A required attribute of `N` positive numbers (shape dimensions).
fn positive<const N: usize>(node: Node, attr: &str, owner: &str) -> Result<[f64; N], ModelError> {
    let x = numbers::<N>(node, attr, owner)?.ok_or_else(|| missing(node, attr, owner))?;
    if x.iter().any(|&v| v <= 0.0) {
        return Err(error_at(node, format!("{owner}: <{} {attr}> must be positive", node.tag_name().name())));
    }
    Ok(x)
}

/// The error for links no root reaches: following parent joints from link `start` must loop.
fn cycle_error(links: &[Link], joints: &[UrdfJoint], start: usize) -> ModelError {
    let parent_link = |l: usize| links[l].parent_joint.map(|j| joints[j].parent);
    let mut seen = vec![false; links.len()];
    let mut l = start;
    while !seen[l] {
        seen[l] = true;
        l = parent_link(l).expect("a link no root reaches has a parent");
    }
    let mut cycle = vec![links[l].name];
    let mut k = parent_link(l).expect("on the cycle");
    while k != l {
        cycle.push(links[k].name);
        k = parent_link(k).expect("on the cycle");
    }
    cycle.push(links[l].name);
    let closing = &joints[links[l].parent_joint.expect("on the cycle")];
    error_at(closing.node, format!("the joints form a cycle (child to parent: {})", cycle.join(" -> ")))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit-ish inertial block: `mass` at `com` with the diagonal inertia `diag`.
    fn inertial(mass: f64, com: &str, rpy: &str, diag: [f64; 3]) -> String {
        format!(
            r#"<inertial><origin xyz="{com}" rpy="{rpy}"/><mass value="{mass}"/><inertia ixx="{}" ixy="0" ixz="0" iyy="{}" iyz="0" izz="{}"/></inertial>"#,
            diag[0], diag[1], diag[2]
        )
    }

    fn urdf_error(xml: &str) -> (Option<u32>, String) {
        match parse_urdf(xml, true) {
            Err(ModelError::Urdf { line, message }) => (line, message),
            other => panic!("expected a URDF error, got {other:?}"),
        }
    }

    fn close(a: &Mat3, b: &Mat3) -> bool {
        (a - b).norm() < 1e-14
    }

    const KINDS: &str = r#"<robot name="kinds">
  <link name="base"/>
  <link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  <joint name="j_rev" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="2" effort="3" velocity="4"/></joint>
  <joint name="j_cont" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 2 0"/>
    <limit effort="5" velocity="6"/></joint>
  <joint name="j_pri" type="prismatic"><parent link="b"/><child link="c"/><origin xyz="0.1 0.2 0.3"/>
    <limit lower="-0.1" upper="0.2" effort="7" velocity="8"/></joint>
  <joint name="j_fix" type="fixed"><parent link="c"/><child link="d"/><axis xyz="0 0 0"/></joint>
</robot>"#;

    #[test]
    fn joint_kinds_and_limits() {
        let m = parse_urdf(KINDS, false).unwrap();
        assert_eq!(m.name, "kinds");
        assert_eq!(m.joint_names(), ["j_rev", "j_cont", "j_pri"]);
        let kinds: Vec<JointKind> = m.joints.iter().map(|j| j.kind).collect();
        // Axes are normalised ("0 2 0" is y); a missing axis is x.
        assert_eq!(
            kinds,
            [JointKind::Universe, JointKind::Revolute(Axis::Z), JointKind::RevoluteUnbounded(Axis::Y), JointKind::Prismatic(Axis::X)]
        );
        assert_eq!((m.nq, m.nv), (4, 3));
        assert_eq!(m.lower_limit, [-1.0, -1.01, -1.01, -0.1]);
        assert_eq!(m.upper_limit, [2.0, 1.01, 1.01, 0.2]);
        assert_eq!(m.effort_limit, [3.0, 5.0, 7.0]);
        assert_eq!(m.velocity_limit, [4.0, 6.0, 8.0]);
        assert_eq!(m.joints[3].placement.trans, Vec3::new(0.1, 0.2, 0.3));

        let m = parse_urdf(KINDS, true).unwrap();
        assert_eq!(m.joint_names(), ["root_joint", "j_rev", "j_cont", "j_pri"]);
        assert_eq!(m.joints[1].kind, JointKind::FreeFlyer);
        assert_eq!((m.nq, m.nv), (11, 9));
    }

    #[test]
    fn limits_default_and_continuous_without_limit() {
        let xml = r#"<robot name="r"><link name="base"/><link name="a"/><link name="b"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><limit effort="1" velocity="2"/></joint>
  <joint name="j2" type="continuous"><parent link="a"/><child link="b"/></joint>
</robot>"#;
        let m = parse_urdf(xml, false).unwrap();
        // urdfdom's defaults: lower = upper = 0; no effort or velocity bound without <limit>.
        assert_eq!((m.lower_limit[0], m.upper_limit[0]), (0.0, 0.0));
        assert_eq!(m.effort_limit, [1.0, f64::INFINITY]);
        assert_eq!(m.velocity_limit, [2.0, f64::INFINITY]);
    }

    #[test]
    fn unaligned_axis_is_normalised() {
        let xml = r#"<robot name="r"><link name="base"/><link name="a"/>
  <joint name="hip" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0.707106 -0.707106"/>
    <limit effort="1" velocity="1" lower="-1" upper="1"/></joint></robot>"#;
        let m = parse_urdf(xml, true).unwrap();
        let JointKind::Revolute(Axis::Unit(u)) = m.joints[2].kind else { panic!("{:?}", m.joints[2].kind) };
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((u - Vec3::new(0.0, h, -h)).norm() < 1e-15);
    }

    /// base --shoulder (revolute)--> arm --wrist_fixed (fixed, rotated)--> tool --tip (fixed)--> tip
    fn merge_xml() -> String {
        format!(
            r#"<robot name="merge">
  <link name="base">{}</link>
  <link name="arm">{}</link>
  <link name="tool">{}</link>
  <link name="tip"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 1"/><axis xyz="0 1 0"/><limit effort="1" velocity="1" lower="-1" upper="1"/></joint>
  <joint name="wrist_fixed" type="fixed"><parent link="arm"/><child link="tool"/>
    <origin xyz="0 0 0.5" rpy="0 0 1.5707963267948966"/></joint>
  <joint name="tip_fixed" type="fixed"><parent link="tool"/><child link="tip"/><origin xyz="0.1 0 0"/></joint>
</robot>"#,
            inertial(2.0, "0 0 0.1", "0 0 0", [0.1, 0.1, 0.1]),
            inertial(1.0, "0 0 0.5", "0 0 0", [0.01, 0.02, 0.03]),
            inertial(3.0, "0.2 0 0", "0 0 0", [0.1, 0.2, 0.3]),
        )
    }

    #[test]
    fn fixed_joints_merge_into_the_parent_body() {
        let m = parse_urdf(&merge_xml(), true).unwrap();
        assert_eq!(m.joint_names(), ["root_joint", "shoulder"]);
        assert!((m.total_mass() - 6.0).abs() < 1e-15);
        let arm = &m.inertias[2];
        assert!((arm.mass - 4.0).abs() < 1e-15);
        // The tool's centre of mass (0.2, 0, 0) turned by 90° about z and lifted 0.5: (0, 0.2, 0.5).
        assert!((arm.com() - Vec3::new(0.0, 0.15, 0.5)).norm() < 1e-15);
        let rz = rpy_rotation([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let expected = Inertia::from_com(1.0, Vec3::new(0.0, 0.0, 0.5), Mat3::from_diagonal(&Vec3::new(0.01, 0.02, 0.03)))
            + Inertia::from_com(3.0, Vec3::new(0.0, 0.2, 0.5), rz * Mat3::from_diagonal(&Vec3::new(0.1, 0.2, 0.3)) * rz.transpose());
        assert!(close(&arm.rot_o, &expected.rot_o));
        assert!((m.inertias[1].com() - Vec3::new(0.0, 0.0, 0.1)).norm() < 1e-15);
    }

    #[test]
    fn frames_follow_pinocchio() {
        let m = parse_urdf(&merge_xml(), true).unwrap();
        let list: Vec<(&str, FrameKind, usize)> = m.frames.iter().map(|f| (f.name.as_str(), f.kind, f.parent_joint)).collect();
        use FrameKind::*;
        assert_eq!(
            list,
            [
                ("universe", Joint, 0),
                ("root_joint", Joint, 1),
                ("base", Body, 1),
                ("shoulder", Joint, 2),
                ("arm", Body, 2),
                ("wrist_fixed", FixedJoint, 2),
                ("tool", Body, 2),
                ("tip_fixed", FixedJoint, 2),
                ("tip", Body, 2),
            ]
        );
        for f in &m.frames[..5] {
            assert_eq!(f.placement, SE3::identity(), "{}", f.name);
        }
        // Fixed joints and their links sit at the placement accumulated from the joint frame.
        let wrist = &m.frames[m.frame_id("wrist_fixed").unwrap()];
        assert_eq!(wrist.placement.trans, Vec3::new(0.0, 0.0, 0.5));
        assert!(close(&wrist.placement.rot, &SE3::from_rpy_xyz([0.0, 0.0, std::f64::consts::FRAC_PI_2], [0.0; 3]).rot));
        let tip = &m.frames[m.frame_id("tip").unwrap()];
        assert!((tip.placement.trans - Vec3::new(0.0, 0.1, 0.5)).norm() < 1e-15);
        assert_eq!(m.joints[2].placement.trans, Vec3::new(0.0, 0.0, 1.0));

        // Fixed to the world, the root link's body frame and inertia go to joint 0.
        let m = parse_urdf(&merge_xml(), false).unwrap();
        assert_eq!((m.frames[1].name.as_str(), m.frames[1].kind, m.frames[1].parent_joint), ("base", Body, 0));
        assert!((m.inertias[0].mass - 2.0).abs() < 1e-15);
    }

    #[test]
    fn joints_are_numbered_depth_first_in_name_order() {
        // Joints are listed out of order; children of a link go in byte order of their names.
        let xml = r#"<robot name="order">
  <joint name="b_j" type="continuous"><parent link="base"/><child link="lb"/></joint>
  <joint name="z_j" type="continuous"><parent link="la"/><child link="lz"/></joint>
  <joint name="a_j" type="continuous"><parent link="base"/><child link="la"/></joint>
  <joint name="C_j" type="continuous"><parent link="base"/><child link="lc"/></joint>
  <joint name="a_fixed" type="fixed"><parent link="la"/><child link="lf"/></joint>
  <link name="lz"/><link name="lb"/><link name="la"/><link name="lc"/><link name="base"/><link name="lf"/>
</robot>"#;
        let m = parse_urdf(xml, true).unwrap();
        assert_eq!(m.joint_names(), ["root_joint", "C_j", "a_j", "z_j", "b_j"]);
        let parents: Vec<usize> = m.joints.iter().map(|j| j.parent).collect();
        assert_eq!(parents, [0, 0, 1, 1, 3, 1]);
        assert_eq!(m.subtree_end, [6, 6, 3, 5, 5, 6]);
        assert_eq!(
            m.frame_names(),
            ["universe", "root_joint", "base", "C_j", "lc", "a_j", "la", "a_fixed", "lf", "z_j", "lz", "b_j", "lb"]
        );
    }

    #[test]
    fn inertial_origin_rotates_the_inertia() {
        let xml = format!(
            r#"<robot name="r"><link name="base">{}</link></robot>"#,
            inertial(2.0, "0.1 0 0", "0 0 1.5707963267948966", [1.0, 2.0, 3.0])
        );
        let m = parse_urdf(&xml, true).unwrap();
        let i = &m.inertias[1];
        assert!((i.com() - Vec3::new(0.1, 0.0, 0.0)).norm() < 1e-15);
        assert!((i.rot_com() - Mat3::from_diagonal(&Vec3::new(2.0, 1.0, 3.0))).norm() < 1e-14);
    }

    #[test]
    fn rpy_matches_the_urdf_convention() {
        for rpy in [[0.3, -0.7, 1.1], [-2.0, 1.2, 3.0], [0.0, std::f64::consts::FRAC_PI_2, 0.0]] {
            let r = rpy_rotation(rpy);
            assert!(close(&r, &SE3::from_rpy_xyz(rpy, [0.0; 3]).rot), "{rpy:?}");
        }
        assert_eq!(rpy_rotation([0.0; 3]), Mat3::identity());
    }

    #[test]
    fn collision_primitives_become_geometries() {
        let xml = r#"<robot name="r" xmlns:floatbase="urn:floatbase">
  <link name="base">
    <collision><origin xyz="0 0 0.1"/><geometry><box size="0.2 0.4 0.6"/></geometry></collision>
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><geometry><mesh filename="package://x/base.stl"/></geometry></collision>
    <collision><geometry><cylinder radius="0.02" length="0.3"/></geometry></collision>
    <collision><geometry><capsule radius="0.03" length="0.2"/></geometry></collision>
    <collision><geometry><cylinder radius="0.04" length="0.1" floatbase:capsule="true"/></geometry></collision>
  </link>
  <link name="foot"><collision><geometry><box size="0.1 0.1 0.02"/></geometry></collision></link>
  <joint name="ankle" type="fixed"><parent link="base"/><child link="foot"/><origin xyz="0 0 -0.5"/></joint>
</robot>"#;
        let m = parse_urdf(xml, true).unwrap();
        let names: Vec<&str> = m.geometries.iter().map(|g| g.name.as_str()).collect();
        assert_eq!(names, ["base_0", "base_1", "base_2", "base_3", "base_4", "foot"]);
        let shapes: Vec<Shape> = m.geometries.iter().map(|g| g.shape).collect();
        assert_eq!(
            shapes,
            [
                Shape::Box { half_extents: Vec3::new(0.1, 0.2, 0.3) },
                Shape::Sphere { radius: 0.05 },
                Shape::Cylinder { radius: 0.02, half_length: 0.15 },
                Shape::Capsule { radius: 0.03, half_length: 0.1 },
                Shape::Capsule { radius: 0.04, half_length: 0.05 },
                Shape::Box { half_extents: Vec3::new(0.05, 0.05, 0.01) },
            ]
        );
        assert!(m.geometries.iter().all(|g| g.parent_joint == 1));
        assert_eq!(m.geometries[0].placement.trans, Vec3::new(0.0, 0.0, 0.1));
        assert_eq!(m.geometries[5].placement.trans, Vec3::new(0.0, 0.0, -0.5));
    }

    #[test]
    fn load_urdf_reads_a_file_and_reports_missing_ones() {
        let path = std::env::temp_dir().join(format!("floatbase_urdf_test_{}.urdf", std::process::id()));
        std::fs::write(&path, KINDS).unwrap();
        let m = Model::from_urdf_file(&path, true).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(m.njoints(), 5);
        let Err(ModelError::Urdf { line: None, message }) = load_urdf(&path, true) else { panic!("a missing file must fail") };
        assert!(message.contains("cannot read"), "{message}");
    }

    #[test]
    fn error_not_xml() {
        let (line, msg) = urdf_error("<robot name=\"r\">\n<link name=\"a\">\n</robot>");
        assert_eq!(line, Some(3));
        assert!(msg.contains("not well-formed XML"), "{msg}");
    }

    #[test]
    fn error_no_robot_element() {
        let (line, msg) = urdf_error("<?xml version=\"1.0\"?>\n<model name=\"r\"/>");
        assert_eq!(line, Some(2));
        assert!(msg.contains("<model>") && msg.contains("<robot>"), "{msg}");
    }

    #[test]
    fn error_unknown_parent_link() {
        let xml = "<robot name=\"r\">\n<link name=\"a\"/>\n<joint name=\"j\" type=\"fixed\">\n<parent link=\"nowhere\"/><child link=\"a\"/></joint>\n</robot>";
        let (line, msg) = urdf_error(xml);
        assert_eq!(line, Some(4));
        assert_eq!(msg, "joint 'j': unknown parent link 'nowhere'");
    }

    #[test]
    fn error_two_roots() {
        let (line, msg) = urdf_error("<robot name=\"r\">\n<link name=\"a\"/>\n<link name=\"b\"/>\n</robot>");
        assert_eq!(line, Some(3));
        assert!(msg.contains("'a' and 'b' are both roots"), "{msg}");
    }

    #[test]
    fn error_cycle() {
        let joint = |name: &str, p: &str, c: &str| {
            format!("<joint name=\"{name}\" type=\"fixed\"><parent link=\"{p}\"/><child link=\"{c}\"/></joint>\n")
        };
        // A cycle beside a proper root, and a cycle with no root at all.
        let xml = format!(
            "<robot name=\"r\">\n<link name=\"root\"/><link name=\"a\"/><link name=\"b\"/>\n{}{}</robot>",
            joint("ab", "a", "b"),
            joint("ba", "b", "a")
        );
        let (line, msg) = urdf_error(&xml);
        assert!(msg.contains("cycle") && msg.contains("a -> b -> a"), "{msg}");
        assert_eq!(line, Some(4));
        let xml =
            format!("<robot name=\"r\">\n<link name=\"a\"/><link name=\"b\"/>\n{}{}</robot>", joint("ab", "a", "b"), joint("ba", "b", "a"));
        assert!(urdf_error(&xml).1.contains("cycle"));
    }

    #[test]
    fn error_link_with_two_parents() {
        let xml = r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
<joint name="j1" type="fixed"><parent link="a"/><child link="c"/></joint>
<joint name="j2" type="fixed"><parent link="b"/><child link="c"/></joint></robot>"#;
        let (line, msg) = urdf_error(xml);
        assert_eq!(line, Some(3));
        assert_eq!(msg, "link 'c' is the child of both joint 'j1' and joint 'j2'");
    }

    #[test]
    fn error_duplicate_joint() {
        let xml = "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/><link name=\"c\"/>\n\
                   <joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>\n\
                   <joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"c\"/></joint></robot>";
        let (line, msg) = urdf_error(xml);
        assert_eq!(line, Some(3));
        assert_eq!(msg, "joint 'j' is defined twice");
    }

    #[test]
    fn error_bad_number_names_its_line() {
        let xml = "<robot name=\"r\">\n<link name=\"torso\">\n<inertial>\n<mass value=\"abc\"/>\n</inertial>\n</link>\n</robot>";
        let err = parse_urdf(xml, true).unwrap_err();
        let ModelError::Urdf { line, message } = &err else { panic!("{err:?}") };
        assert_eq!(*line, Some(4));
        assert!(message.contains("link 'torso'") && message.contains("'abc' is not a finite number"), "{message}");
        assert!(err.to_string().starts_with("URDF, line 4: "), "{err}");
        // The line is the attribute's, and a vector needs exactly three numbers.
        let xml = "<robot name=\"r\"><link name=\"a\"><collision><origin\n xyz=\"1 2\"/><geometry><sphere radius=\"1\"/></geometry></collision></link></robot>";
        let (line, msg) = urdf_error(xml);
        assert_eq!(line, Some(2));
        assert!(msg.contains("expected 3 numbers, found 2"), "{msg}");
    }

    #[test]
    fn error_unsupported_joint_type() {
        let xml = "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/>\n<joint name=\"float\" type=\"floating\"><parent link=\"a\"/><child link=\"b\"/></joint></robot>";
        let (line, msg) = urdf_error(xml);
        assert_eq!(line, Some(2));
        assert!(msg.starts_with("joint 'float': unsupported joint type 'floating'"), "{msg}");
    }

    #[test]
    fn error_zero_axis() {
        let xml = "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/>\n<joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/>\n<axis xyz=\"0 0 0\"/><limit effort=\"1\" velocity=\"1\"/></joint></robot>";
        let (line, msg) = urdf_error(xml);
        assert_eq!(line, Some(3));
        assert_eq!(msg, "joint 'j': zero axis");
    }

    #[test]
    fn error_negative_mass() {
        let xml = format!("<robot name=\"r\">\n<link name=\"a\">\n{}</link></robot>", inertial(-1.0, "0 0 0", "0 0 0", [1.0; 3]));
        let (line, msg) = urdf_error(&xml);
        assert_eq!(line, Some(3));
        assert_eq!(msg, "link 'a': negative mass -1");
    }

    #[test]
    fn error_missing_attributes_and_limits() {
        let (_, msg) = urdf_error("<robot><link name=\"a\"/></robot>");
        assert_eq!(msg, "<robot> has no 'name' attribute");
        let (_, msg) = urdf_error("<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\"><parent link=\"a\"/><child link=\"b\"/></joint></robot>");
        assert_eq!(msg, "joint 'j': <joint> has no 'type' attribute");
        let (_, msg) = urdf_error("<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"prismatic\"><parent link=\"a\"/><child link=\"b\"/></joint></robot>");
        assert_eq!(msg, "joint 'j': a prismatic joint needs a <limit>");
        let (_, msg) = urdf_error(
            "<robot name=\"r\"><link name=\"a\"><collision><geometry><cone radius=\"1\"/></geometry></collision></link></robot>",
        );
        assert_eq!(msg, "link 'a': unsupported collision geometry <cone>");
    }
}
