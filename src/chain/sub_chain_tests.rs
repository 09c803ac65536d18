//! Sub-chains of a tree-shaped description (issue 19): locked joints against the whole
//! chain at the locked values, links off the path merged by hand, the base, the planar
//! tasks in vertical planes, rounding, xacro and mimic refusals.

use nalgebra::{SVector, Vector2, Vector3};

use super::dynamics::{crba, generalized_gravity};
use super::kinematics::{forward_kinematics, jacobian, task_position, tip_jacobian};
use super::urdf::{
    chain_from_str, chain_from_str_with, default_lock, read_description_with, ChainOptions,
    SubChain,
};
use super::{Chain, ChainData, ChainError, JointLimits, Task};
use crate::test_rng::Rng;

fn inertial(mass: f64, com: &str) -> String {
    format!(
        r#"<inertial><origin xyz="{com}"/><mass value="{mass}"/>
        <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.04"/></inertial>"#
    )
}

/// A 4R arm as ROS-Industrial descriptions ship it: a world link, a `base_link-base` fixed
/// branch, a sensor frame with mass on link 2, a tool frame and a gripper with two
/// prismatic fingers at the tip.
fn tree() -> String {
    format!(
        r#"<robot name="tree">
  <link name="world"/>
  <link name="base_link">{base}</link>
  <link name="base"/>
  <link name="l1">{l1}</link>
  <link name="l2">{l2}</link>
  <link name="l3">{l3}</link>
  <link name="l4">{l4}</link>
  <link name="tool0"/>
  <link name="sensor">{sensor}</link>
  <link name="gripper">{gripper}</link>
  <link name="finger_l">{finger}</link>
  <link name="finger_r">{finger}</link>
  <joint name="world_joint" type="fixed"><parent link="world"/><child link="base_link"/>
    <origin xyz="0 0 0.05"/></joint>
  <joint name="base_link-base" type="fixed"><parent link="base_link"/><child link="base"/>
    <origin rpy="0 0 3.14159"/></joint>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="l1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.1 0.2"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.4 0 0" rpy="0 0 0.3"/><axis xyz="0 1 0"/><limit lower="-3.07" upper="-0.07" effort="10" velocity="2"/></joint>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="tool" type="fixed"><parent link="l4"/><child link="tool0"/>
    <origin xyz="0.1 0 0"/></joint>
  <joint name="sensor_joint" type="fixed"><parent link="l2"/><child link="sensor"/>
    <origin xyz="0.1 0.05 0"/></joint>
  <joint name="grip" type="fixed"><parent link="l4"/><child link="gripper"/>
    <origin xyz="0.05 0 0"/></joint>
  <joint name="finger_l_joint" type="prismatic"><parent link="gripper"/><child link="finger_l"/>
    <origin xyz="0.02 0 0"/><axis xyz="0 1 0"/><limit lower="0.01" upper="0.04" effort="1" velocity="1"/></joint>
  <joint name="finger_r_joint" type="prismatic"><parent link="gripper"/><child link="finger_r"/>
    <origin xyz="0.02 0 0"/><axis xyz="0 -1 0"/><limit lower="0.01" upper="0.04" effort="1" velocity="1"/></joint>
</robot>"#,
        base = inertial(4.0, "0 0 0.02"),
        l1 = inertial(3.0, "0 0 0.1"),
        l2 = inertial(2.0, "0.2 0 0"),
        l3 = inertial(1.5, "0.15 0 0"),
        l4 = inertial(0.5, "0.03 0 0"),
        sensor = inertial(0.2, "0 0 0"),
        gripper = inertial(0.4, "0.01 0 0"),
        finger = inertial(0.1, "0.01 0 0"),
    )
}

fn options(
    tip: &str,
    task: Option<Task>,
    joints: Option<&[&str]>,
    lock: &[(&str, f64)],
) -> ChainOptions {
    ChainOptions {
        tip: tip.into(),
        task,
        sub: SubChain {
            base: None,
            joints: joints.map(|j| j.iter().map(|s| s.to_string()).collect()),
            lock: lock.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
            tip_offset: [0.0; 3],
        },
    }
}

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol * (1.0 + b.abs()), "{what}: {a} vs {b}");
}

/// Locking j3 at a value gives the whole chain's kinematics and dynamics with θ3 held
/// there: the tip, and M and g restricted to the controlled joints (a locked joint's rows
/// and columns drop out of the Lagrangian).
#[test]
fn a_locked_joint_is_the_whole_chain_held_at_its_value() {
    let lock = -0.7;
    let sub: Chain<3> = chain_from_str_with(
        &tree(),
        &options(
            "tool0",
            Some(Task::Xyz),
            Some(&["j1", "j2", "j4"]),
            &[("j3", lock)],
        ),
    )
    .unwrap();
    let d = read_description_with(
        &tree(),
        &options(
            "tool0",
            Some(Task::Xyz),
            Some(&["j1", "j2", "j4"]),
            &[("j3", lock)],
        ),
    )
    .unwrap();
    assert_eq!(d.locked, vec![("j3".to_string(), lock)]);
    assert_eq!(d.off_path, ["finger_l_joint", "finger_r_joint"]);
    // The whole path: four controlled joints (no task has 4 coordinates: read without the
    // n = m check).
    let full: Chain<4> = super::urdf::read_description_unchecked(&tree(), "tool0")
        .unwrap()
        .try_into()
        .unwrap();
    let mut rng = Rng(0x19_1919_1919);
    let mut ds = ChainData::<3>::default();
    let mut df = ChainData::<4>::default();
    for _ in 0..20 {
        let q = SVector::<f64, 3>::from_fn(|_, _| rng.uniform(-1.5, 1.5));
        let qf = SVector::<f64, 4>::new(q[0], q[1], lock, q[2]);
        let ts = forward_kinematics(&sub, &mut ds, &q);
        let tf = forward_kinematics(&full, &mut df, &qf);
        for r in 0..3 {
            close(ts[r], tf[r], 1e-12, "tip");
        }
        let (ms, mf) = (crba(&sub, &ds), crba(&full, &df));
        let (gs, gf) = (
            generalized_gravity(&sub, &ds),
            generalized_gravity(&full, &df),
        );
        let keep = [0, 1, 3];
        for (a, &i) in keep.iter().enumerate() {
            close(gs[a], gf[i], 1e-12, "g");
            for (b, &j) in keep.iter().enumerate() {
                close(ms[(a, b)], mf[(i, j)], 1e-12, "M");
            }
        }
    }
}

/// Links off the path are merged into the body they hang from: l4's body holds l4, the
/// gripper and both fingers at the middle of their limits (0 lies outside them), summed
/// here by hand (masses and first moments in l4's frame).
#[test]
fn links_off_the_path_are_merged_at_their_default_values() {
    let d = read_description_with(
        &tree(),
        &options("tool0", None, Some(&["j1", "j2", "j4"]), &[]),
    )
    .unwrap();
    assert_eq!(d.task, Task::Xyz);
    // j3's limits [-3.07, -0.07] exclude 0: locked at their middle.
    close(d.locked[0].1, -1.57, 1e-15, "default lock");
    let b = d.bodies[2];
    close(b.mass, 0.5 + 0.4 + 0.1 + 0.1, 1e-15, "mass");
    let mid = 0.025;
    let h: Vector3<f64> = 0.5 * Vector3::new(0.03, 0.0, 0.0)
        + 0.4 * Vector3::new(0.06, 0.0, 0.0)
        + 0.1 * Vector3::new(0.08, mid, 0.0)
        + 0.1 * Vector3::new(0.08, -mid, 0.0);
    for r in 0..3 {
        close(b.first_moment[r], h[r], 1e-14, "first moment");
    }
    // l2's body holds the sensor at (0.1, 0.05, 0) and l3 (j3 locked at -1.57: l3's frame
    // is Rz(0.3) Ry(-1.57) at (0.4, 0, 0), its centre of mass 0.15 m along its x axis);
    // the ground holds world, base_link and base.
    close(d.bodies[1].mass, 2.0 + 0.2 + 1.5, 1e-15, "l2 + sensor + l3");
    let hy = 0.2 * 0.05 + 1.5 * 0.3f64.sin() * 0.15 * 1.57f64.cos();
    close(
        d.bodies[1].first_moment[1],
        hy,
        1e-14,
        "first moment y of l2's body",
    );
    close(d.bodies[0].mass, 3.0, 1e-15, "l1");
    assert_eq!(d.root_link, "world");
    assert_eq!(d.joints[2].name, "j4");
    assert_eq!(default_lock(&JointLimits::default()), 0.0);
}

/// `--base`: the chain starts at l1's frame; its tip is the whole arm's tip seen from l1
/// at θ1 = 0 (l1 = base_link translated by (0, 0, 0.1) + world's 0.05).
#[test]
fn the_base_is_the_root_frame() {
    let mut o = options("tool0", Some(Task::Xyz), None, &[("j4", 0.0)]);
    o.sub.base = Some("l1".into());
    o.sub.joints = Some(vec!["j2".into(), "j3".into()]);
    let e = chain_from_str_with::<2>(&tree(), &o).unwrap_err();
    assert!(matches!(e, ChainError::DofMismatch { .. }), "{e}");
    o.task = None;
    let sub: Chain<2> = chain_from_str_with(&tree(), &o).unwrap();
    let mut whole = options(
        "tool0",
        Some(Task::Xyz),
        Some(&["j1", "j2", "j3"]),
        &[("j4", 0.0)],
    );
    whole.sub.lock.insert("j4".into(), 0.0);
    let full: Chain<3> = chain_from_str_with(&tree(), &whole).unwrap();
    let (mut ds, mut df) = (ChainData::<2>::default(), ChainData::<3>::default());
    let q = Vector2::new(0.3, -0.8);
    // Task xy of the sub-chain: the first two components.
    let ts = forward_kinematics(&sub, &mut ds, &q);
    let tf = forward_kinematics(&full, &mut df, &SVector::<f64, 3>::new(0.0, q[0], q[1]));
    let shift = Vector3::new(0.0, 0.0, 0.15);
    for r in 0..3 {
        close(ts[r], tf[r] - shift[r], 1e-12, "tip from l1");
    }
}

/// A 2R arm moving in a vertical plane (axes along y): task xz is (px, pz) of the tip in
/// the base frame, its Jacobian those rows, and gravity acts as in the base frame.
#[test]
fn vertical_planes_are_tasks_xz_and_yz() {
    for (axis, task, rows) in [("0 1 0", Task::Xz, [0, 2]), ("1 0 0", Task::Yz, [1, 2])] {
        let link = inertial(1.0, "0.1 0.1 0.1");
        let xml = format!(
            r#"<robot name="v"><link name="b"/><link name="a1">{link}</link><link name="a2">{link}</link><link name="t"/>
            <joint name="j1" type="revolute"><parent link="b"/><child link="a1"/><axis xyz="{axis}"/></joint>
            <joint name="j2" type="revolute"><parent link="a1"/><child link="a2"/><origin xyz="0.3 0.2 -0.4"/><axis xyz="{axis}"/></joint>
            <joint name="jt" type="fixed"><parent link="a2"/><child link="t"/><origin xyz="0.1 0.2 -0.3"/></joint></robot>"#
        );
        let planar: Chain<2> = chain_from_str(&xml, "t", task).unwrap();
        let base: Chain<2> = chain_from_str(&xml, "t", Task::Xy).unwrap();
        let (mut dp, mut db) = (ChainData::<2>::default(), ChainData::<2>::default());
        let q = Vector2::new(0.4, -1.1);
        forward_kinematics(&planar, &mut dp, &q);
        let tip = forward_kinematics(&base, &mut db, &q);
        let (x, j, jb) = (task_position(&dp), jacobian(&dp), tip_jacobian(&db));
        for (r, &row) in rows.iter().enumerate() {
            close(x[r], tip[row], 1e-14, "x");
            for c in 0..2 {
                close(j[(r, c)], jb[(row, c)], 1e-14, "J");
            }
        }
        let (gp, gb) = (
            generalized_gravity(&planar, &dp),
            generalized_gravity(&base, &db),
        );
        for i in 0..2 {
            close(gp[i], gb[i], 1e-13, "g");
        }
        assert!(gb.norm() > 0.1, "the test arm feels gravity");
    }
}

#[test]
fn rounding_below_the_tolerance_is_zero_not_a_parameter() {
    let link = inertial(1.0, "0.1 0 0");
    let xml = |y: &str| {
        format!(
            r#"<robot name="r"><link name="b"/><link name="a1">{link}</link><link name="a2">{link}</link><link name="t"/>
            <joint name="j1" type="revolute"><parent link="b"/><child link="a1"/><axis xyz="0 0 1"/></joint>
            <joint name="j2" type="revolute"><parent link="a1"/><child link="a2"/><origin xyz="0.3 {y} 0"/><axis xyz="0 0 1"/></joint>
            <joint name="jt" type="fixed"><parent link="a2"/><child link="t"/><origin xyz="0.3 0 0"/></joint></robot>"#
        )
    };
    let names = |y: &str| -> Vec<String> {
        chain_from_str::<2>(&xml(y), "t", Task::Xy)
            .unwrap()
            .kinematic_parameters
            .iter()
            .map(|p| p.name.clone())
            .collect()
    };
    // xacro's rpy 1.570796325 leaves 7.8e-10 m on a 0.1 m offset; 1e-4 m is geometry.
    assert_eq!(names("7.8e-10"), ["j2.x", "t.x"]);
    assert_eq!(names("1e-4"), ["j2.x", "j2.y", "t.x"]);
}

#[test]
fn refusals_name_the_cause() {
    let xml = tree();
    let err = |o: ChainOptions| read_description_with(&xml, &o).unwrap_err().to_string();
    let e = err(options("tool0", None, Some(&["j1", "finger_l_joint"]), &[]));
    assert!(
        e.contains("--joints names joint 'finger_l_joint'") && e.contains("'j4'"),
        "{e}"
    );
    let e = err(options("tool0", None, Some(&["j2", "j1", "j4"]), &[]));
    assert!(e.contains("from the base to the tip"), "{e}");
    let e = err(options(
        "tool0",
        None,
        Some(&["j1", "j2", "j4"]),
        &[("j3", 0.5)],
    ));
    assert!(e.contains("outside its limits [-3.07, -0.07]"), "{e}");
    let e = err(options(
        "tool0",
        None,
        Some(&["j1", "j2", "j4"]),
        &[("j1", 0.5)],
    ));
    assert!(e.contains("--lock names joint 'j1'"), "{e}");
    let mut o = options("l2", None, None, &[]);
    o.sub.base = Some("l3".into());
    let e = err(o.clone());
    assert!(e.contains("does not hang below the base link 'l3'"), "{e}");
    o.sub.base = Some("nowhere".into());
    assert!(err(o).contains("base link 'nowhere'"));
    // Mimic: a finger following a controlled joint is refused; off the path it is merged.
    let mimic = xml.replace(
        r#"<joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/>"#,
        r#"<joint name="j4" type="revolute"><mimic joint="j2" multiplier="1"/><parent link="l3"/><child link="l4"/>"#,
    );
    let e = read_description_with(
        &mimic,
        &options("tool0", None, Some(&["j1", "j2", "j4"]), &[]),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("joint 'j4' mimics joint 'j2'"), "{e}");
    // xacro: macros refused with the fix; an expansion that keeps the namespace and
    // commented-out xacro reads.
    let xacro = xml.replace(
        "<link name=\"tool0\"/>",
        "<xacro:macro name=\"m\"><link name=\"tool0\"/></xacro:macro>",
    );
    let e = read_description_with(&xacro, &options("tool0", None, None, &[])).unwrap_err();
    assert!(matches!(e, ChainError::Xacro) && e.to_string().contains("expand it first"));
    let expanded = xml
        .replace("<robot name=\"tree\">", "<robot name=\"tree\" xmlns:xacro=\"http://ros.org/wiki/xacro\"><!-- <xacro:include filename=\"${x}\"/> -->");
    read_description_with(
        &expanded,
        &options("tool0", None, Some(&["j1", "j2", "j4"]), &[]),
    )
    .unwrap();
}
