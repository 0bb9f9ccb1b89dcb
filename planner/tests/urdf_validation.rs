//! Pins what a URDF must satisfy to load as a `Robot`: every actuated joint bounded
//! (position, velocity, effort), no NaN or malformed number anywhere, exactly one tree.
//! Each case is the shipped R17 URDF with one defect, so nothing else can be the cause.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use planner::{Robot, RobotError};

/// The R17 URDF of this checkout. The runtime `CARGO_MANIFEST_DIR`: a test binary reused
/// from a shared target directory keeps the build path of the checkout that built it.
fn r17_path() -> std::path::PathBuf {
    std::env::var_os("CARGO_MANIFEST_DIR")
        .map_or_else(
            || env!("CARGO_MANIFEST_DIR").into(),
            std::path::PathBuf::from,
        )
        .join("../robots/r17/r17.urdf")
}

fn r17_text() -> String {
    std::fs::read_to_string(r17_path()).unwrap()
}

/// The R17 text with `from` (which must occur exactly once) replaced by `to`.
fn with(from: &str, to: &str) -> String {
    let t = r17_text();
    assert_eq!(t.matches(from).count(), 1, "{from:?} must occur once");
    t.replace(from, to)
}

const ELBOW_LIMIT: &str = r#"<limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="1.0" effort="30.0"/>"#;

#[test]
fn the_shipped_urdf_loads() {
    let r = Robot::from_urdf_str(&r17_text()).unwrap();
    assert_eq!(r.dof(), 6);
    assert_eq!(r.links.len(), 10);
    for j in r.actuated_joints() {
        let l = j.limits.unwrap();
        assert!(
            l.lower < l.upper && l.velocity > 0.0 && l.effort > 0.0,
            "{}",
            j.name
        );
    }
}

#[test]
fn a_joint_without_limit_is_refused() {
    let e = Robot::from_urdf_str(&with(ELBOW_LIMIT, "")).unwrap_err();
    assert_eq!(
        e,
        RobotError::MissingLimit {
            joint: "elbow".into(),
            field: "<limit>"
        }
    );
    assert!(e.to_string().contains("elbow"), "{e}");
    // urdf-rs alone would have accepted it with limits 0/0.
    assert!(urdf_rs::read_from_string(&with(ELBOW_LIMIT, "")).is_ok());
    for field in ["lower", "upper", "velocity", "effort"] {
        let limit = ELBOW_LIMIT.replace(&format!("{field}=\""), "x_unused=\"");
        let e = Robot::from_urdf_str(&with(ELBOW_LIMIT, &limit)).unwrap_err();
        assert_eq!(
            e,
            RobotError::MissingLimit {
                joint: "elbow".into(),
                field
            }
        );
    }
}

#[test]
fn unusable_limits_are_refused() {
    let cases = [
        (r#"lower="-2.0943951023931953" upper="-3.0""#, "lower"),
        (r#"lower="1.0" upper="1.0""#, "lower"),
    ];
    for (bounds, field) in cases {
        let limit = ELBOW_LIMIT.replace(
            r#"lower="-2.0943951023931953" upper="2.0943951023931953""#,
            bounds,
        );
        let e = Robot::from_urdf_str(&with(ELBOW_LIMIT, &limit)).unwrap_err();
        assert!(
            matches!(e, RobotError::InvalidLimit { ref joint, field: f, .. } if joint == "elbow" && f == field),
            "{e:?}"
        );
    }
    for (attr, field) in [
        (r#"velocity="1.0""#, "velocity"),
        (r#"effort="30.0""#, "effort"),
    ] {
        for bad in ["0", "-1"] {
            let limit = ELBOW_LIMIT.replace(attr, &format!("{field}=\"{bad}\""));
            let e = Robot::from_urdf_str(&with(ELBOW_LIMIT, &limit)).unwrap_err();
            assert!(
                matches!(e, RobotError::InvalidLimit { field: f, .. } if f == field),
                "{e:?}"
            );
        }
    }
}

#[test]
fn nan_and_malformed_numbers_are_refused() {
    // A NaN limit, an infinite mass, a NaN origin, a vector with a non-number (urdf-rs
    // would drop the token and read three numbers), a short vector.
    let cases = [
        (
            ELBOW_LIMIT.to_string(),
            ELBOW_LIMIT.replace(r#"upper="2.0943951023931953""#, r#"upper="NaN""#),
            "upper",
            "joint \"elbow\" > limit",
        ),
        (
            r#"<mass value="1.5"/>"#.into(),
            r#"<mass value="inf"/>"#.into(),
            "value",
            "link \"forearm\" > inertial > mass",
        ),
        (
            r#"<origin xyz="0 0 0.375" rpy="0 0 0"/>
    <parent link="upper_arm"/>"#
                .into(),
            r#"<origin xyz="0 nan 0.375" rpy="0 0 0"/>
    <parent link="upper_arm"/>"#
                .into(),
            "xyz",
            "joint \"elbow\" > origin",
        ),
        (
            r#"<origin xyz="0 0.024 0.042" rpy="0 0 0"/>"#.into(),
            r#"<origin xyz="0 0.024 x 0.042" rpy="0 0 0"/>"#.into(),
            "xyz",
            "joint \"wrist\" > origin",
        ),
        (
            r#"<origin xyz="0 0 0.355" rpy="0 0 0"/>"#.into(),
            r#"<origin xyz="0 0.355" rpy="0 0 0"/>"#.into(),
            "xyz",
            "joint \"shoulder\" > origin",
        ),
    ];
    for (from, to, field, element) in cases {
        let e = Robot::from_urdf_str(&with(&from, &to)).unwrap_err();
        match &e {
            RobotError::NonFinite {
                element: el,
                field: f,
                ..
            } => {
                assert_eq!(f, field, "{e}");
                assert_eq!(el, element, "{e}");
            }
            other => panic!("{to}: {other:?}"),
        }
    }
    // The token-dropping case is what urdf-rs alone accepts.
    assert!(
        urdf_rs::read_from_string(&with(
            r#"<origin xyz="0 0.024 0.042" rpy="0 0 0"/>"#,
            r#"<origin xyz="0 0.024 x 0.042" rpy="0 0 0"/>"#
        ))
        .is_ok()
    );
}

#[test]
fn broken_trees_are_refused() {
    // A joint naming a link that does not exist.
    let e = Robot::from_urdf_str(&with(
        r#"<child link="forearm"/>"#,
        r#"<child link="fore_arm"/>"#,
    ))
    .unwrap_err();
    assert!(
        matches!(e, RobotError::BrokenTree { ref link, .. } if link == "fore_arm"),
        "{e:?}"
    );
    // An orphan link: a second root.
    let e = Robot::from_urdf_str(&with("</robot>", r#"<link name="stray"/></robot>"#)).unwrap_err();
    assert!(
        matches!(e, RobotError::BrokenTree { ref link, .. } if link == "stray"),
        "{e:?}"
    );
    // A link with two parents.
    let e = Robot::from_urdf_str(&with(
        "</robot>",
        r#"<joint name="extra" type="fixed"><parent link="base_link"/><child link="forearm"/></joint></robot>"#,
    ))
    .unwrap_err();
    assert!(
        matches!(e, RobotError::BrokenTree { ref link, .. } if link == "forearm"),
        "{e:?}"
    );
    // A cycle detached from the root: two links that are each other's parent.
    let e = Robot::from_urdf_str(&with(
        "</robot>",
        r#"<link name="a"/><link name="b"/>
           <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
           <joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"#,
    ))
    .unwrap_err();
    assert!(
        matches!(e, RobotError::BrokenTree { ref link, .. } if link == "a"),
        "{e:?}"
    );
    // Duplicate names.
    let e =
        Robot::from_urdf_str(&with("</robot>", r#"<link name="forearm"/></robot>"#)).unwrap_err();
    assert!(
        matches!(e, RobotError::DuplicateName { kind: "link", .. }),
        "{e:?}"
    );
}

#[test]
fn other_defects_are_refused() {
    let e = Robot::from_urdf_str(&with(
        r#"<joint name="wrist" type="revolute">"#,
        r#"<joint name="wrist" type="continuous">"#,
    ))
    .unwrap_err();
    assert!(
        matches!(e, RobotError::UnsupportedJoint { ref joint, ref kind } if joint == "wrist" && kind == "continuous"),
        "{e:?}"
    );
    let e = Robot::from_urdf_str(&with(r#"<axis xyz="1 0 0"/>"#, r#"<axis xyz="0 0 0"/>"#))
        .unwrap_err();
    assert!(
        matches!(e, RobotError::InvalidAxis { ref joint } if joint == "head_roll"),
        "{e:?}"
    );
    let e = Robot::from_urdf_str(&with(r#"<mass value="0.6"/>"#, r#"<mass value="-0.6"/>"#))
        .unwrap_err();
    assert!(
        matches!(e, RobotError::InvalidLink { ref link, .. } if link == "wrist_link"),
        "{e:?}"
    );
    assert!(matches!(
        Robot::from_urdf_str("<robot name=\"x\">"),
        Err(RobotError::Xml { .. })
    ));
    assert!(matches!(
        Robot::from_urdf_str("<notarobot/>"),
        Err(RobotError::Xml { .. })
    ));
    let e = Robot::from_urdf_file("/nonexistent/r17.urdf").unwrap_err();
    assert!(e.to_string().contains("/nonexistent/r17.urdf"), "{e}");
}
