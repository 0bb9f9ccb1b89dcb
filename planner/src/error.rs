//! Planning errors.

/// Why a plan cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A parameter is outside its valid range.
    #[error("{name} = {value} is out of range: {reason}")]
    OutOfRange {
        /// Parameter name, e.g. `standoff_m`.
        name: &'static str,
        /// The value given.
        value: f64,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// The requested speed breaks the Nyquist rule at this PRF.
    #[error(
        "speed_mps = {speed_mps} m/s is above v_max = {v_max_mps:.4} m/s (Nyquist spacing {spacing_m:.4} m at PRF {prf_hz} Hz)"
    )]
    SpeedAboveMax {
        /// Requested speed (m/s).
        speed_mps: f64,
        /// Largest speed that keeps the along-track spacing at Nyquist (m/s).
        v_max_mps: f64,
        /// Nyquist spacing along the track (m).
        spacing_m: f64,
        /// Pulse repetition frequency (Hz).
        prf_hz: f64,
    },
    /// The plan would be too large to hold (a sign of absurd inputs).
    #[error("the plan would need {value} {what}, more than the limit of {limit}")]
    TooLarge {
        /// What is counted ("slices", "pulses").
        what: &'static str,
        /// How many the inputs ask for.
        value: f64,
        /// The limit.
        limit: f64,
    },
    /// No time law along the path keeps the limits (the place is on the path).
    #[error("no motion along the scan path keeps the limits: {0}")]
    TimeLaw(#[from] crate::topp::ToppError),
    /// The arm cannot fly the path (a point out of reach or a singular pose).
    #[error("the arm cannot fly the scan path at {p_WH:.4?} m: {reason}")]
    Arm {
        /// Head position on the path (m, world).
        p_WH: [f64; 3],
        /// Why.
        reason: String,
    },
}

/// Why a URDF cannot be loaded as a [`Robot`](crate::Robot).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobotError {
    /// The file cannot be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// What the operating system said.
        message: String,
    },
    /// The text is not a URDF document.
    #[error("not a valid URDF document: {message}")]
    Xml {
        /// What the parser said.
        message: String,
    },
    /// A numeric attribute is missing a number, holds a token that is not a number, or
    /// holds NaN or an infinity.
    #[error("{element}: {field}=\"{value}\" is not a list of finite numbers of the right length")]
    NonFinite {
        /// Where, e.g. `joint "elbow" > limit`.
        element: String,
        /// The attribute, e.g. `upper`.
        field: String,
        /// The raw attribute text.
        value: String,
    },
    /// An actuated joint lacks its `<limit>` element or one of its attributes.
    #[error(
        "joint \"{joint}\" has no {field} limit: every actuated joint needs lower, upper, velocity and effort"
    )]
    MissingLimit {
        /// The joint.
        joint: String,
        /// `<limit>` when the element is missing, else the missing attribute.
        field: &'static str,
    },
    /// A limit is present but not usable.
    #[error("joint \"{joint}\": {field} = {value} is invalid: {reason}")]
    InvalidLimit {
        /// The joint.
        joint: String,
        /// `lower`, `upper`, `velocity` or `effort`.
        field: &'static str,
        /// The value (rad, m, rad/s, m/s, N·m or N).
        value: f64,
        /// Why.
        reason: &'static str,
    },
    /// A joint type the planner cannot bound (continuous, floating, planar, ...).
    #[error(
        "joint \"{joint}\" has type \"{kind}\": only revolute and prismatic joints with finite limits, and fixed joints, are supported"
    )]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its `type` attribute.
        kind: String,
    },
    /// A joint axis of zero length.
    #[error("joint \"{joint}\" has a zero axis")]
    InvalidAxis {
        /// The joint.
        joint: String,
    },
    /// A geometry or inertial value out of range (negative mass, non-positive size, ...).
    #[error("link \"{link}\": {reason}")]
    InvalidLink {
        /// The link.
        link: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// Two links or two joints share a name.
    #[error("two {kind}s are named \"{name}\"")]
    DuplicateName {
        /// `link` or `joint`.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// The links and joints do not form one tree.
    #[error("broken kinematic tree at link \"{link}\": {reason}")]
    BrokenTree {
        /// The link where the problem shows.
        link: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// The named head link does not exist.
    #[error("no link named \"{link}\" to use as the head frame")]
    UnknownLink {
        /// The name asked for.
        link: String,
    },
}

/// Why a kinematics query fails.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    /// The joint vector has the wrong length.
    #[error("expected {expected} joint values, got {got}")]
    WrongJointCount {
        /// Number of actuated joints.
        expected: usize,
        /// Number given.
        got: usize,
    },
    /// A joint value or target coordinate is NaN or infinite.
    #[error("{what} is not finite")]
    NonFinite {
        /// Which input.
        what: String,
    },
    /// A joint value outside its position limits.
    #[error("joint \"{joint}\" = {value:.6} is outside its limits [{lower:.6}, {upper:.6}]")]
    OutOfLimit {
        /// The joint.
        joint: String,
        /// The value (rad or m).
        value: f64,
        /// Lower limit (rad or m).
        lower: f64,
        /// Upper limit (rad or m).
        upper: f64,
    },
    /// No joint values inside the limits put the head on the target.
    #[error(
        "target unreachable: best solution misses it by {position_error_m:.3e} m and {rotation_error_rad:.3e} rad"
    )]
    Unreachable {
        /// Distance between the reached and the requested head origin (m).
        position_error_m: f64,
        /// Angle between the reached and the requested head orientation (rad).
        rotation_error_rad: f64,
    },
    /// The robot has no head link.
    #[error("the robot has no head link (see Robot::set_head_link)")]
    NoHeadLink,
    /// The boresight direction is zero.
    #[error("the boresight direction has zero length")]
    ZeroBoresight,
}
