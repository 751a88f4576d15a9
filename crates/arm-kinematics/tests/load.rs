//! Typed load errors: each names the joint or link and, where the parser gives it, the line.

mod common;

use arm_kinematics::{Chain, ChainSpec, LoadError};
use common::*;
use nalgebra::{Matrix3, Vector3};

fn load(text: &str, base: &str, tip: &str) -> Result<Chain, LoadError> {
    Chain::from_urdf(text, &ChainSpec::new(base, tip))
}

fn one_joint(joint: &str) -> String {
    format!(
        r#"<robot name="r">
<link name="a"/>
<link name="b"/>
{joint}
</robot>"#
    )
}

#[test]
fn malformed_xml_gives_the_line() {
    let e = load("<robot>\n<link name=\"a\">\n</robot>", "a", "a").unwrap_err();
    assert!(matches!(e, LoadError::Xml { line: 3, .. }), "{e:?}");
    let e = load("<model/>", "a", "a").unwrap_err();
    assert!(matches!(e, LoadError::NotARobot { .. }));
}

#[test]
fn joint_errors_name_the_joint_and_line() {
    let e = load(
        &one_joint(
            r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint>"#,
        ),
        "a",
        "b",
    )
    .unwrap_err();
    assert_eq!(
        e,
        LoadError::Missing {
            element: "joint",
            name: "j".into(),
            missing: "limit velocity",
            line: 4
        }
    );
    assert_eq!(
        e.to_string(),
        "URDF: joint \"j\" at line 4 has no limit velocity"
    );
    let e = load(
        &one_joint(
            r#"<joint name="j" type="floating"><parent link="a"/><child link="b"/></joint>"#,
        ),
        "a",
        "b",
    )
    .unwrap_err();
    assert!(matches!(e, LoadError::UnsupportedJoint { ref joint, line: 4, .. } if joint == "j"));
    let e = load(
        &one_joint(
            r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/>
<origin xyz="0 0 nan"/><limit lower="0" upper="1" velocity="1"/></joint>"#,
        ),
        "a",
        "b",
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            LoadError::BadNumber {
                attribute: "origin xyz",
                line: 5,
                ..
            }
        ),
        "{e:?}"
    );
    let e = load(
        &one_joint(
            r#"<joint name="j" type="prismatic"><parent link="a"/><child link="b"/>
<axis xyz="0 0 0"/><limit lower="0" upper="1" velocity="1"/></joint>"#,
        ),
        "a",
        "b",
    )
    .unwrap_err();
    assert!(matches!(
        e,
        LoadError::BadJoint {
            what: "axis is zero",
            ..
        }
    ));
    let e = load(
        &one_joint(
            r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/>
<limit lower="1" upper="0" velocity="1"/></joint>"#,
        ),
        "a",
        "b",
    )
    .unwrap_err();
    assert!(matches!(
        e,
        LoadError::BadJoint {
            what: "lower limit above upper limit",
            ..
        }
    ));
    let e = load(
        &one_joint(
            r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/>
<limit lower="0" upper="1" velocity="1"/><mimic joint="k"/></joint>"#,
        ),
        "a",
        "b",
    )
    .unwrap_err();
    assert!(matches!(e, LoadError::UnsupportedJoint { ref kind, .. } if kind == "mimic"));
}

#[test]
fn chain_errors_name_the_links() {
    assert_eq!(
        load(PLANAR3, "base", "nowhere").unwrap_err(),
        LoadError::NoSuchLink {
            link: "nowhere".into()
        }
    );
    // The sensor branch is not on the way from the tip to the base.
    assert!(matches!(
        load(PLANAR3, "sensor", "tip").unwrap_err(),
        LoadError::NotAChain { .. }
    ));
    let dup = PLANAR3.replace(r#"<link name="sensor"/>"#, r#"<link name="l1"/>"#);
    assert!(matches!(
        load(&dup, "base", "tip").unwrap_err(),
        LoadError::Duplicate { .. }
    ));
    // 13 moving joints.
    let mut s = String::from("<robot name=\"long\">\n<link name=\"l0\"/>\n");
    for i in 1..=13 {
        s += &format!(
            "<link name=\"l{i}\"/><joint name=\"j{i}\" type=\"continuous\"><parent link=\"l{}\"/><child link=\"l{i}\"/><limit velocity=\"1\"/></joint>\n",
            i - 1
        );
    }
    s += "</robot>";
    assert_eq!(
        load(&s, "l0", "l13").unwrap_err(),
        LoadError::TooManyJoints { count: 13, max: 12 }
    );
    assert_eq!(load(&s, "l1", "l13").unwrap().dof(), 12);
    let long = "x".repeat(64);
    let text = one_joint(&format!(
        r#"<joint name="{long}" type="continuous"><parent link="a"/><child link="b"/><limit velocity="1"/></joint>"#
    ));
    assert!(matches!(
        load(&text, "a", "b").unwrap_err(),
        LoadError::NameTooLong { .. }
    ));
}

#[test]
fn bad_specs_are_rejected() {
    let mut s = ChainSpec::new("base", "tip");
    s.base_orientation = Matrix3::new(1.0, 0.1, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    assert!(matches!(
        Chain::from_urdf(PLANAR3, &s).unwrap_err(),
        LoadError::BadSpec {
            field: "base_pose.orientation",
            ..
        }
    ));
    let mut s = ChainSpec::new("base", "tip");
    s.base_orientation = -Matrix3::identity();
    assert!(Chain::from_urdf(PLANAR3, &s).is_err());
    let mut s = ChainSpec::new("base", "tip");
    s.paddle_normal = Vector3::zeros();
    assert!(matches!(
        Chain::from_urdf(PLANAR3, &s).unwrap_err(),
        LoadError::BadSpec {
            field: "paddle_mount.normal",
            ..
        }
    ));
    let mut s = ChainSpec::new("base", "tip");
    s.paddle_centre.x = f64::INFINITY;
    assert!(Chain::from_urdf(PLANAR3, &s).is_err());
}

#[test]
fn unsupported_joints_off_the_chain_do_not_matter() {
    // A gripper whose second finger mimics the first, and a floating joint to another
    // body: neither lies between `a` and `c`, so the chain loads; asked for a chain through
    // them, the loader refuses with the joint's name and type.
    let urdf = r#"<robot name="r">
<link name="a"/><link name="b"/><link name="c"/>
<link name="f1"/><link name="f2"/><link name="other"/>
<joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
<axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="2"/></joint>
<joint name="j2" type="prismatic"><parent link="b"/><child link="c"/>
<axis xyz="1 0 0"/><limit lower="0" upper="0.5" velocity="1"/></joint>
<joint name="finger1" type="prismatic"><parent link="c"/><child link="f1"/>
<limit lower="0" upper="0.04" velocity="0.2"/></joint>
<joint name="finger2" type="prismatic"><parent link="c"/><child link="f2"/>
<limit lower="0" upper="0.04" velocity="0.2"/><mimic joint="finger1"/></joint>
<joint name="loose" type="floating"><parent link="a"/><child link="other"/></joint>
</robot>"#;
    let c = load(urdf, "a", "c").unwrap();
    assert_eq!(c.dof(), 2);
    let e = load(urdf, "a", "f2").unwrap_err();
    assert!(
        matches!(e, LoadError::UnsupportedJoint { ref joint, ref kind, .. }
            if joint == "finger2" && kind == "mimic"),
        "{e:?}"
    );
    let e = load(urdf, "a", "other").unwrap_err();
    assert!(
        matches!(e, LoadError::UnsupportedJoint { ref joint, ref kind, .. }
            if joint == "loose" && kind == "floating"),
        "{e:?}"
    );
}
