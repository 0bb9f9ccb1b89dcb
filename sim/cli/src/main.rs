//! `twin`: plan, simulate and image robotic UWB radar scans.

mod adaptive;
mod bench;
mod compare;
mod progress;
mod rigs;
mod robot_cmd;
mod run;
mod serve;

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use rigs::RigArg;
use run::RunOptions;
use sim_core::{RcsError, RunError, Scene, SceneError};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

/// Digital twin of a robotic UWB radar scanner (ST Robotics R17 + chirped UWB radar).
#[derive(Parser)]
#[command(
    name = "twin",
    version,
    about = "Digital twin of a robotic UWB radar scanner: plan, simulate and image SAR scans"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plan a scene's acquisition and print the paper's figures.
    Plan {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Plan every profile and line orientation, check each on the arm, and print them
        /// side by side (observation time, resolution, peak joint speed and acceleration).
        #[arg(long)]
        compare: bool,
    },
    /// Plan, acquire through a rig, form the image, and write every output.
    Run {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Output folder (default: out/NAME, NAME from the scene).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Seed for every random generator (default: the scene's `seed`).
        #[arg(long)]
        seed: Option<u64>,
        /// Which rig executes the plan: auto (the physics twin when the scene has a
        /// [robot], else the ideal rig), twin, ideal, replay:PATH (re-image a run
        /// folder or a CPHD file with this scene's imaging settings, no re-scan), or
        /// r17:PORT (the arm over RoboForth: a serial device such as /dev/ttyUSB0, or
        /// tcp://HOST:PORT, e.g. a `twin serve-r17`).
        #[arg(long, value_parser = rigs::parse_run_rig, default_value = "auto", value_name = "RIG")]
        rig: rigs::RunRig,
        /// The R17 adapter's settings (counts, coupling, soft limits, timeouts, watchdog,
        /// devices); README "Driving a real R17".
        #[arg(long, value_name = "FILE.toml")]
        r17_config: Option<PathBuf>,
        /// The controller's clock runs K times faster than the wall (a `twin serve-r17
        /// --time-scale K`): the adapter's timeouts and polls shrink with it.
        #[arg(long, value_name = "K", default_value_t = 1.0)]
        r17_time_scale: f64,
        /// Calibrate and home the R17 at start-up (CALIBRATE, HOME).
        #[arg(long)]
        home: bool,
        /// No progress bars.
        #[arg(long)]
        quiet: bool,
        /// Do not write the Rerun recording `run.rrd` into the output folder.
        #[arg(long)]
        no_rrd: bool,
        /// Spawn a Rerun viewer (`rerun` on PATH) and stream the visual log to it.
        #[arg(long)]
        spawn: bool,
        /// Stream the visual log to a running Rerun viewer, e.g.
        /// rerun+http://127.0.0.1:9876/proxy.
        #[arg(long, value_name = "URL")]
        connect: Option<String>,
        /// Log the running image (backprojection of the pulses so far) to the visual log
        /// every N pulses while the scan runs.
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
        live_image_every: Option<u64>,
        /// The cognitive loop: a coarse survey of the target area, then a local scan of
        /// each patch of detections, until every one is looked at or the budget ends
        /// (decisions.json; each scan a run folder).
        #[arg(long)]
        adaptive: bool,
        /// Time budget of an adaptive run: scans and the moves between them (s).
        #[arg(long, value_name = "T", requires = "adaptive")]
        budget_s: Option<f64>,
        /// Cross-range resolution goal per detection (m); finer than the stripmap's beam
        /// limit asks for a spotlight.
        #[arg(long, value_name = "R", requires = "adaptive")]
        goal_resolution_m: Option<f64>,
        /// How an adaptive run samples local scans behind a wall it found: "air" (the
        /// horns' beam rule, unchanged by the wall) or "medium" (the paper's
        /// λ_min / sqrt(ε) rule).
        #[arg(
            long,
            value_enum,
            value_name = "RULE",
            requires = "adaptive",
            default_value_t
        )]
        wall_sampling: adaptive::WallSamplingArg,
        /// Fly each local scan of an adaptive run again in the other co-polar channel (HH
        /// for VV) for the HH/VV cue of its detections: elongated metal or compact.
        #[arg(long, requires = "adaptive")]
        polarimetric: bool,
        /// Signal-to-background goal per detection of an adaptive run (dB): a patch below
        /// it is flown again (its passes' pulses add up) until it meets it, a pass gains
        /// under 1 dB (clutter-limited), four repeats or the budget.
        #[arg(long, value_name = "DB", requires = "adaptive")]
        goal_snr_db: Option<f64>,
    },
    /// Monte-Carlo study: many runs of a scene with sensor and model settings varied; one
    /// row a run in DIR/results.csv and results.parquet, then summary.json and plots.
    #[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
    Mc {
        /// Scene file (TOML).
        #[arg(required = true)]
        scene: Option<PathBuf>,
        /// Runs in the whole study (default: the size of the --vary grid).
        #[arg(long)]
        runs: Option<usize>,
        /// KEY=V1,V2,.. (grid) or KEY=LO..HI (uniform draw per run); KEY is the setting's
        /// dotted path in the scene file (see --list-keys). Repeatable.
        #[arg(long, allow_hyphen_values = true)]
        vary: Vec<String>,
        /// Study seed S: run i's generators derive from (S, i) (default: the scene's seed).
        #[arg(long)]
        seed: Option<u64>,
        /// Output folder (default: out/mc-NAME).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Which rig executes each run.
        #[arg(long, value_enum, default_value = "auto")]
        rig: RigArg,
        /// Run only shard I of N (the runs with index mod N = I), e.g. 3/8.
        #[arg(long)]
        shard: Option<String>,
        /// Continue the study in --out, skipping runs that have a row.
        #[arg(long)]
        resume: bool,
        /// Print every setting a study can vary (`KEY DEFAULT UNIT`) and stop.
        #[arg(long)]
        list_keys: bool,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        #[command(subcommand)]
        merge: Option<McCommand>,
    },
    /// The virtual R17: the physics twin behind a controller speaking the R17 adapter's
    /// RoboForth subset, its radar on PORT+1 and head IMU on PORT+2 (README "Driving a
    /// real R17").
    ServeR17 {
        /// Scene file (TOML) with a [robot]: the arm, its stand and the radar.
        scene: PathBuf,
        /// Listen on HOST:PORT (PORT 0: pick free ports; the address is printed).
        #[arg(
            long,
            value_name = "HOST:PORT",
            required_unless_present = "pty",
            conflicts_with = "pty"
        )]
        tcp: Option<String>,
        /// Speak over a pseudo-terminal (its path is printed: pass it as --rig r17:PATH);
        /// the radar and IMU listen on --devices.
        #[arg(long, requires = "devices")]
        pty: bool,
        /// With --pty: the radar on HOST:PORT, the IMU on PORT+1.
        #[arg(long, value_name = "HOST:PORT")]
        devices: Option<String>,
        /// Run the scan's clock K times faster than the wall.
        #[arg(long, value_name = "K", default_value_t = 1.0)]
        time_scale: f64,
        /// Inject a fault at a scan time: KIND@SECONDS, KIND one of no-reply, garbage,
        /// error, disconnect, slow, missed-steps, stall. Repeatable.
        #[arg(long, value_name = "KIND@SECONDS")]
        fault: Vec<sim_physics::Fault>,
        /// Counts, coupling and encoders as the adapter has them (the same file).
        #[arg(long, value_name = "FILE.toml")]
        r17_config: Option<PathBuf>,
        /// Seed of the twin (default: the scene's).
        #[arg(long)]
        seed: Option<u64>,
        /// Serve one session, then exit.
        #[arg(long)]
        once: bool,
        /// The controller's serial line (bit/s, 8N1): commands and replies take as long
        /// as their bytes do over the R17's RS-232 (0: as fast as the host's pipes).
        #[arg(long, value_name = "BAUD", default_value_t = 19200.0)]
        baud: f64,
    },
    /// Export a recorded run in another format.
    Export {
        #[command(subcommand)]
        what: ExportCommand,
    },
    /// Sensor models on their own.
    Sensors {
        #[command(subcommand)]
        what: SensorsCommand,
    },
    /// Measure speed on this machine.
    Bench {
        #[command(subcommand)]
        what: BenchCommand,
    },
    /// Figures of the radar model on its own.
    Radar {
        #[command(subcommand)]
        what: RadarCommand,
    },
    /// Inspect the robot model.
    Robot {
        #[command(subcommand)]
        what: RobotCommand,
    },
}

#[derive(Subcommand)]
enum McCommand {
    /// Join the shards of a study (folders written with --shard) into one folder.
    Merge {
        /// Shard folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The merged study's folder (must not hold a study).
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum ExportCommand {
    /// A run folder's acquisition as NGA CPHD 1.0.1: FX domain, one vector per pulse,
    /// signal compensated to the target centre (README "Replay and CPHD").
    Cphd {
        /// Run folder written by `twin run`.
        run_dir: PathBuf,
        /// The CPHD file to write (replaced if it exists).
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum RadarCommand {
    /// The model's monostatic RCS of a metal sphere, a metal link (E in and across the plane
    /// of the rod and the line of sight) or a metal box or plate (V: E in the plane of
    /// incidence, H: across it), far away, at broadside or an aspect angle, over frequency,
    /// computed by the same scattering code that scenes use.
    #[command(group(clap::ArgGroup::new("object").required(true)))]
    Rcs {
        /// Sphere radius a (m).
        #[arg(long, allow_negative_numbers = true, group = "object")]
        sphere_radius_m: Option<f64>,
        /// Link (metal rod) radius a (m); needs --link-length-m.
        #[arg(
            long,
            allow_negative_numbers = true,
            group = "object",
            requires = "link_length_m"
        )]
        link_radius_m: Option<f64>,
        /// Link length L (m), with --link-radius-m.
        #[arg(long, allow_negative_numbers = true, requires = "link_radius_m")]
        link_length_m: Option<f64>,
        /// Metal box edges DX DY DZ (m, a plate when one is thin), seen on its −x face.
        #[arg(long, allow_negative_numbers = true, group = "object", num_args = 3,
              value_names = ["DX", "DY", "DZ"])]
        box_m: Option<Vec<f64>>,
        /// Aspect angle θ (deg, |θ| < 90) of a link or box: the line of sight turned about
        /// the world y axis, off the link's broadside (the link along z) or off the box
        /// face's normal, in the x–z plane.
        #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
        aspect_deg: f64,
        /// First frequency F1 (Hz).
        #[arg(long, allow_negative_numbers = true)]
        f_start_hz: f64,
        /// Last frequency F2 (Hz), above F1.
        #[arg(long, allow_negative_numbers = true)]
        f_stop_hz: f64,
        /// Number of frequencies N (≥ 2), evenly spaced from F1 to F2.
        #[arg(long)]
        points: usize,
        /// Print JSON instead of a table: `{"frequency_hz": [..], "rcs_m2": [..]}` for a
        /// sphere; `{"frequency_hz", "rcs_tm_m2", "rcs_te_m2", "phase_te_minus_tm_rad"}` for
        /// a link; `{"frequency_hz", "rcs_v_m2", "rcs_h_m2", "phase_h_minus_v_rad"}` for a
        /// box.
        #[arg(long)]
        json: bool,
    },
    /// Reflection and transmission of a dielectric slab in air (the model's walls and shell
    /// walls) at an incidence angle over frequency, TE and TM, with loss.
    Slab(SlabArgs),
}

#[derive(Args)]
struct SlabArgs {
    /// Relative permittivity ε_r (≥ 1).
    #[arg(long, allow_negative_numbers = true)]
    permittivity: f64,
    /// Loss tangent tan δ (≥ 0).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    loss_tangent: f64,
    /// Thickness d (m).
    #[arg(long, allow_negative_numbers = true)]
    thickness_m: f64,
    /// Incidence angle from the normal θ (deg, 0 ≤ θ < 90).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    incidence_deg: f64,
    /// First frequency F1 (Hz).
    #[arg(long, allow_negative_numbers = true)]
    f_start_hz: f64,
    /// Last frequency F2 (Hz), above F1.
    #[arg(long, allow_negative_numbers = true)]
    f_stop_hz: f64,
    /// Number of frequencies N (≥ 2), evenly spaced from F1 to F2.
    #[arg(long)]
    points: usize,
    /// Print JSON `{"frequency_hz", "r_te", "r_tm", "t_te", "t_tm"}` (complex values as
    /// `[re, im]`) instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Subcommand)]
enum SensorsCommand {
    /// Record a stationary, level IMU as CSV (t_s, ax, ay, az, gx, gy, gz in m/s² and
    /// rad/s) and print the noise settings used, so its Allan deviation can be checked.
    Imu {
        /// Length of the record (s).
        #[arg(long)]
        duration_s: f64,
        /// Output rate (Hz); default: the settings' rate.
        #[arg(long)]
        rate_hz: Option<f64>,
        /// Seed of the IMU's generator.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// CSV file to write.
        #[arg(long)]
        out: PathBuf,
        /// Take the noise settings from this scene's [sensors.imu] (default: ADIS16448 class).
        #[arg(long)]
        scene: Option<PathBuf>,
    },
}

#[derive(Subcommand)]
enum RobotCommand {
    /// Forward kinematics: every link frame relative to the URDF's root link.
    Fk {
        /// URDF file.
        #[arg(long, default_value = "robots/r17/r17.urdf")]
        urdf: PathBuf,
        /// Actuated joint values q1,...,qn (rad or m), in tree order from the base.
        #[arg(long, allow_hyphen_values = true, value_parser = robot_cmd::parse_joints)]
        joints: std::vec::Vec<f64>,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// The twin's arm physics from a state: the URDF's arm under gravity −z and constant
    /// joint torques, stepped by the twin's own multibody, as JSON
    /// `{"t_s": [...], "q_rad": [[...]], "qd_radps": [[...]]}` (one row a step, the initial
    /// state first; columns the actuated joints in URDF order).
    Simulate {
        /// URDF file.
        #[arg(long, default_value = "robots/r17/r17.urdf")]
        urdf: PathBuf,
        /// Initial joint angles q1,...,qn (rad).
        #[arg(long, allow_hyphen_values = true, value_parser = robot_cmd::parse_joints)]
        q0: std::vec::Vec<f64>,
        /// Initial joint speeds (rad/s); default all 0.
        #[arg(long, allow_hyphen_values = true, value_parser = robot_cmd::parse_joints)]
        qd0: Option<std::vec::Vec<f64>>,
        /// Constant joint torques (N·m); default none.
        #[arg(long, allow_hyphen_values = true, value_parser = robot_cmd::parse_joints)]
        torque_nm: Option<std::vec::Vec<f64>>,
        /// "on": the R17 steppers energised, holding q0, with their rotor inertia, damping
        /// and friction; "off": drive trains detached, the joints passive.
        #[arg(long, value_enum, default_value_t = Drives::On)]
        drives: Drives,
        /// Simulated time (s).
        #[arg(long)]
        duration_s: f64,
        /// Physics rate (Hz).
        #[arg(long, default_value_t = 1000.0)]
        rate_hz: f64,
        /// The multibody solver (the twin's `[twin] solver`; default the twin's, reduced).
        #[arg(long, value_enum, default_value_t = Solver::Reduced)]
        solver: Solver,
        /// Print JSON (the only output form; accepted for symmetry with `fk`).
        #[arg(long)]
        json: bool,
    },
}

/// `--solver`: the arm's multibody solver.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Solver {
    /// rapier's multibody, the drives as its joint motors.
    Rapier,
    /// twin's reduced-coordinate solver (trapezoidal steps).
    Reduced,
}

impl From<Solver> for sim_core::ArmSolver {
    fn from(s: Solver) -> Self {
        match s {
            Solver::Rapier => Self::Rapier,
            Solver::Reduced => Self::Reduced,
        }
    }
}

/// `twin robot simulate --drives`.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Drives {
    /// Drive trains attached.
    On,
    /// Drive trains detached.
    Off,
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Real-time factor of the physics twin on a scene's scan, then its convergence table:
    /// head jitter, pose and tracking error, and the path's change, at each physics rate.
    Twin {
        /// Scene file (TOML) with a [robot].
        scene: PathBuf,
        /// Physics rates of the convergence table (Hz, comma-separated; the finest is the
        /// reference).
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "500,1000,2000,4000,8000,16000"
        )]
        convergence_hz: Vec<f64>,
        /// Time the scan only, without the convergence table.
        #[arg(long)]
        no_convergence: bool,
        /// The multibody solver, in place of the scene's `[twin] solver`.
        #[arg(long, value_enum)]
        solver: Option<Solver>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// The R17's physics step alone, as MuJoCo is timed (position servos, no contacts,
    /// 1 kHz): µs a step, median of 5 rounds.
    Arm {
        /// The multibody solver (default the twin's, reduced).
        #[arg(long, value_enum, default_value_t = Solver::Reduced)]
        solver: Solver,
        /// Steps per round.
        #[arg(long, default_value_t = 100_000)]
        steps: usize,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Cost of the visual log: a run of the scene, then its files and its `run.rrd`, timed.
    Visual {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Imaging throughput on synthetic data: backprojection (voxel-pulse updates per
    /// second) or range migration (`--algorithm rma`: output voxels per second on an
    /// NY x NZ aperture lattice given by --aperture).
    Imaging {
        /// "backprojection" or "rma".
        #[arg(long, default_value = "backprojection")]
        algorithm: String,
        /// Aperture lattice NY,NZ for rma.
        #[arg(long, default_value = "60,60")]
        aperture: String,
        /// Grid size NX,NY,NZ.
        #[arg(long, default_value = "100,100,60", value_parser = parse_voxels)]
        voxels: [usize; 3],
        /// Pulses.
        #[arg(long, default_value_t = 2000)]
        pulses: usize,
        /// Raw samples per pulse.
        #[arg(long, default_value_t = 1024)]
        bins: usize,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

/// A run's error for the exit-code logic: a scene error stays a [`sim_core::SceneError`]
/// (exit code 2, it names the file, line and key), the rest as they are.
fn run_error(e: RunError) -> anyhow::Error {
    match e {
        RunError::Scene(e) => e.into(),
        e => e.into(),
    }
}

fn parse_voxels(s: &str) -> Result<[usize; 3], String> {
    let v: Vec<usize> = s
        .split(',')
        .map(|t| t.trim().parse::<usize>().map_err(|e| format!("{t:?}: {e}")))
        .collect::<Result<_, _>>()?;
    match v.as_slice() {
        [a, b, c] if *a > 0 && *b > 0 && *c > 0 => Ok([*a, *b, *c]),
        _ => Err(format!(
            "expected three positive integers NX,NY,NZ, got {s:?}"
        )),
    }
}

/// Write a line to stdout. A closed pipe (`twin plan ... | head`) ends the output quietly
/// instead of panicking the way `println!` does.
macro_rules! outln {
    ($($arg:tt)*) => {
        write_stdout(&format!($($arg)*))?
    };
}

fn write_stdout(line: &str) -> anyhow::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{line}").and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(ClosedPipe.into()),
        r => Ok(r?),
    }
}

/// stdout was closed by the reader: stop quietly with success.
#[derive(Debug, thiserror::Error)]
#[error("stdout closed")]
struct ClosedPipe;

/// A bad command-line value that clap's parser cannot catch (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub(crate) struct BadArgs(pub(crate) String);

/// True if `e` is a scene error (bad input: it names the file, line and key).
fn is_scene_error(e: &anyhow::Error) -> bool {
    e.downcast_ref::<SceneError>().is_some()
        || matches!(e.downcast_ref::<RunError>(), Some(RunError::Scene(_)))
}

/// What `twin run --adaptive` prints: each decision in one line, then the totals.
fn print_adaptive(s: &adaptive::AdaptiveSummary) -> anyhow::Result<()> {
    let d = &s.run.decisions;
    for x in &d.decisions {
        let cost = x.cost.as_ref().map_or(String::new(), |c| {
            format!(
                " [{:.1} s move, {:.1} s scan, {} pulses]",
                c.transit_s, c.observation_s, c.pulses
            )
        });
        outln!(
            "{:>7.1} s  {:<10} {:<8} {}{cost}",
            x.t_s,
            format!("{:?}", x.action),
            x.scan.as_deref().unwrap_or("-"),
            x.reason
        );
    }
    outln!(
        "wrote {} ({} detections, {:.1} s observation in all)",
        s.out_dir.display(),
        d.detections.len(),
        d.observation_time_s
    );
    Ok(())
}

/// Bad input: exit code 2 (as clap uses for bad arguments).
const EXIT_BAD_INPUT: u8 = 2;
/// A hardware fault (the arm controller, the radar, the IMU, the watchdog): exit code 3.
const EXIT_HARDWARE: u8 = 3;

/// True if `e` is a hardware fault.
fn is_hardware_fault(e: &anyhow::Error) -> bool {
    e.downcast_ref::<run::HardwareFault>().is_some()
        || matches!(
            e.downcast_ref::<RunError>(),
            Some(RunError::Rig(sim_core::RigError::Hardware { .. }))
        )
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.downcast_ref::<ClosedPipe>().is_some() => ExitCode::SUCCESS,
        Err(e) => {
            let bad_input = e.downcast_ref::<SceneError>().is_some()
                || e.downcast_ref::<BadArgs>().is_some()
                || matches!(e.downcast_ref::<RunError>(), Some(RunError::Scene(_)))
                || e.downcast_ref::<RcsError>()
                    .is_some_and(RcsError::is_bad_input)
                || e.downcast_ref::<robot_cmd::RobotCmdError>().is_some()
                || e.downcast_ref::<sim_core::RecordingError>().is_some()
                || e.downcast_ref::<sim_core::ReplayError>().is_some()
                || e.downcast_ref::<sim_core::cphd::CphdError>()
                    .is_some_and(sim_core::cphd::CphdError::is_bad_input)
                || e.downcast_ref::<sim_mc::McError>()
                    .is_some_and(sim_mc::McError::is_bad_input)
                || e.downcast_ref::<sim_hw::ConfigError>().is_some();
            eprintln!("error: {e:#}");
            ExitCode::from(match (bad_input, is_hardware_fault(&e)) {
                (true, _) => EXIT_BAD_INPUT,
                (false, true) => EXIT_HARDWARE,
                (false, false) => 1,
            })
        }
    }
}

fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Plan {
            scene,
            json,
            compare: true,
        } => {
            let scene = Scene::load(&scene)?;
            let rows = compare::compare(&scene);
            if json {
                outln!("{}", sim_core::pretty(&rows));
            } else {
                for line in compare::table(&rows) {
                    outln!("{line}");
                }
            }
            Ok(())
        }
        Command::Plan {
            scene,
            json,
            compare: false,
        } => {
            let scene = Scene::load(&scene)?;
            if scene.channels().len() > 1 {
                return print_polarimetric_plan(&scene, json);
            }
            let (plan, robot) = sim_core::plan_scene_with_robot(&scene)?;
            if json {
                let mut v = serde_json::to_value(&plan)?;
                if let (Some(r), Some(o)) = (&robot, v.as_object_mut()) {
                    o.insert("robot".into(), robot_check_json(r));
                }
                outln!("{}", sim_core::pretty(&v));
            } else {
                print_plan(&scene, &plan)?;
                print_robot_check(robot.as_ref())?;
            }
            Ok(())
        }
        Command::Run {
            scene,
            out,
            seed,
            rig,
            r17_config,
            r17_time_scale,
            home,
            quiet,
            no_rrd,
            spawn,
            connect,
            live_image_every,
            adaptive,
            budget_s,
            goal_resolution_m,
            wall_sampling,
            polarimetric,
            goal_snr_db,
        } => {
            if let Some(v) = goal_snr_db
                && !v.is_finite()
            {
                return Err(BadArgs(format!("--goal-snr-db {v}: must be finite")).into());
            }
            for (name, v) in [
                ("--budget-s", budget_s),
                ("--goal-resolution-m", goal_resolution_m),
            ] {
                if let Some(v) = v
                    && !(v.is_finite() && v > 0.0)
                {
                    return Err(BadArgs(format!("{name} {v}: must be finite and > 0")).into());
                }
            }
            if !(r17_time_scale.is_finite() && r17_time_scale > 0.0) {
                return Err(BadArgs(format!(
                    "--r17-time-scale {r17_time_scale}: must be finite and > 0"
                ))
                .into());
            }
            let scene = Scene::load(&scene)?;
            if live_image_every.is_some() && no_rrd && !spawn && connect.is_none() {
                return Err(BadArgs(
                    "--live-image-every logs to the visual log: drop --no-rrd or add --spawn or --connect"
                        .into(),
                )
                .into());
            }
            let opts = RunOptions {
                out_dir: out,
                seed,
                rig,
                live_image_every: live_image_every.map(|n| n as usize),
                r17: rigs::R17Options {
                    config: r17_config,
                    time_scale: r17_time_scale,
                    home,
                },
                progress: !quiet && std::io::stderr().is_terminal(),
                visual: sim_viz::visual::VisualSinks {
                    file: !no_rrd,
                    spawn,
                    connect,
                },
            };
            if adaptive {
                let args = adaptive::AdaptiveArgs {
                    budget_s,
                    goal_resolution_m,
                    wall_sampling,
                    polarimetric,
                    goal_snr_db,
                };
                let summary = match adaptive::run(&scene, &opts, args) {
                    Ok(s) => s,
                    Err(e) if is_scene_error(&e) => return Err(e),
                    Err(e) if e.downcast_ref::<run::HardwareFault>().is_some() => return Err(e),
                    Err(e) if e.downcast_ref::<BadArgs>().is_some() => return Err(e),
                    Err(e) => {
                        return Err(
                            e.context(format!("twin run --adaptive {}", scene.file.display()))
                        );
                    }
                };
                return print_adaptive(&summary);
            }
            let summary = match run::run(&scene, &opts) {
                Ok(s) => s,
                // Scene errors already name the file, line and key.
                Err(e) if is_scene_error(&e) => return Err(e),
                Err(e) if e.downcast_ref::<run::HardwareFault>().is_some() => return Err(e),
                Err(e) => return Err(e.context(format!("twin run {}", scene.file.display()))),
            };
            for pass in &summary.passes {
                print_pass(pass, opts.visual.file)?;
            }
            if let Some(pol) = &summary.polarimetry {
                outln!(
                    "wrote {} ({} passes, {:.1} s with {:.1} s of moves between them{})",
                    summary.out_dir.display(),
                    pol.passes.len(),
                    pol.observation_time_s,
                    pol.transition_s.iter().sum::<f64>(),
                    if pol.pauli { "; image_pauli.png" } else { "" }
                );
                for o in &pol.objects {
                    outln!(
                        "  {:<12} HH/VV {:>7} dB",
                        o.name,
                        o.hh_over_vv_db.map_or("-".into(), |d| format!("{d:+.1}"))
                    );
                }
            }
            Ok(())
        }
        Command::ServeR17 {
            scene,
            tcp,
            pty: _,
            devices,
            time_scale,
            fault,
            r17_config,
            seed,
            once,
            baud,
        } => serve::serve_r17(&serve::ServeOptions {
            scene: Scene::load(&scene)?,
            tcp,
            devices,
            time_scale,
            faults: fault,
            r17_config,
            seed,
            once,
            baud,
        }),
        Command::Mc {
            scene,
            runs,
            vary,
            seed,
            out,
            rig,
            shard,
            resume,
            list_keys,
            quiet,
            merge,
        } => {
            if let Some(McCommand::Merge { dirs, out }) = merge {
                let r = sim_mc::merge(&dirs, &out)?;
                outln!(
                    "merged {} folders into {}: {} rows ({} failed), {} runs missing",
                    dirs.len(),
                    r.out.display(),
                    r.rows,
                    r.failed,
                    r.missing
                );
                return Ok(());
            }
            let Some(scene) = scene else {
                return Err(BadArgs("twin mc needs a scene file".into()).into());
            };
            if list_keys {
                Scene::load(&scene)?;
                for k in sim_mc::keys::vary_keys() {
                    outln!("{} {:?} {}", k.key, k.default, k.unit);
                }
                return Ok(());
            }
            let shard = shard.as_deref().map(sim_mc::parse_shard).transpose()?;
            let out = match out {
                Some(o) => o,
                None => PathBuf::from("out").join(format!("mc-{}", Scene::load(&scene)?.spec.name)),
            };
            let bars = progress::Bars::new(!quiet && std::io::stderr().is_terminal());
            let r = sim_mc::run_study(&sim_mc::StudyOptions {
                scene,
                runs,
                vary,
                seed,
                rig: rig.kind(),
                shard,
                out,
                resume,
                progress: &bars,
            })?;
            outln!(
                "wrote {}: {} rows ({} run now, {} failed), {} runs of this shard missing",
                r.out.display(),
                r.rows,
                r.ran,
                r.failed,
                r.missing
            );
            if r.shared_arms > 0 {
                outln!(
                    "  arms simulated once and shared between runs: {}",
                    r.shared_arms
                );
            }
            Ok(())
        }
        Command::Sensors {
            what:
                SensorsCommand::Imu {
                    duration_s,
                    rate_hz,
                    seed,
                    out,
                    scene,
                },
        } => {
            let mut spec = match scene {
                Some(p) => Scene::load(&p)?.imu_spec()?,
                None => sim_core::sensors::imu::ImuSpec::adis16448(),
            };
            if let Some(r) = rate_hz {
                if !(r.is_finite() && r > 0.0) {
                    return Err(BadArgs(format!("--rate-hz must be > 0 (got {r})")).into());
                }
                spec.rate_hz = r;
            }
            if !(duration_s.is_finite() && duration_s > 0.0 && duration_s * spec.rate_hz <= 1e8) {
                return Err(BadArgs(format!(
                    "--duration-s must be > 0 and give at most 1e8 samples (got {duration_s} s at {} Hz)",
                    spec.rate_hz
                ))
                .into());
            }
            // Written beside the destination and renamed when whole: no partial CSV.
            let part = out.with_extension("csv.part");
            let write = || -> std::io::Result<()> {
                let mut w = std::io::BufWriter::new(std::fs::File::create(&part)?);
                sim_core::sensors::imu::write_stationary_csv(&spec, duration_s, seed, &mut w)?;
                std::fs::rename(&part, &out)
            };
            write().with_context(|| format!("writing {}", out.display()))?;
            outln!("{}", sim_core::pretty(&imu_settings(&spec)?));
            Ok(())
        }
        Command::Radar {
            what:
                RadarCommand::Rcs {
                    sphere_radius_m,
                    link_radius_m,
                    link_length_m,
                    box_m,
                    aspect_deg,
                    f_start_hz,
                    f_stop_hz,
                    points,
                    json,
                },
        } => {
            let (f1, f2, n) = (f_start_hz, f_stop_hz, points);
            match (sphere_radius_m, link_radius_m.zip(link_length_m), box_m) {
                (Some(a), ..) => {
                    if aspect_deg != 0.0 {
                        return Err(BadArgs(
                            "--aspect-deg: a sphere has no aspect (give it for a link or a box)"
                                .into(),
                        )
                        .into());
                    }
                    let r = sim_core::sphere_rcs(a, f1, f2, n)?;
                    if json {
                        outln!("{}", sim_core::pretty(&r));
                    } else {
                        print_sphere_rcs(a, &r)?;
                    }
                }
                (None, Some((a, l)), _) => {
                    let r = sim_core::link_rcs(a, l, aspect_deg, f1, f2, n)?;
                    if json {
                        outln!("{}", sim_core::pretty(&r));
                    } else {
                        print_link_rcs(a, l, aspect_deg, &r)?;
                    }
                }
                (None, None, Some(size)) => {
                    // clap's `num_args = 3` gives three values.
                    let size: [f64; 3] = size
                        .try_into()
                        .map_err(|_| BadArgs("--box-m takes three edges DX DY DZ (m)".into()))?;
                    let r = sim_core::box_rcs(size, aspect_deg, f1, f2, n)?;
                    if json {
                        outln!("{}", sim_core::pretty(&r));
                    } else {
                        print_box_rcs(size, aspect_deg, &r)?;
                    }
                }
                // clap's group and `requires` make one of the three present.
                (None, None, None) => {
                    anyhow::bail!("give --sphere-radius-m, --link-radius-m or --box-m")
                }
            }
            Ok(())
        }
        Command::Radar {
            what: RadarCommand::Slab(a),
        } => {
            let req = sim_core::SlabRequest {
                permittivity: a.permittivity,
                loss_tangent: a.loss_tangent,
                thickness_m: a.thickness_m,
                incidence_deg: a.incidence_deg,
            };
            let r = sim_core::slab_coefficients(&req, a.f_start_hz, a.f_stop_hz, a.points)?;
            if a.json {
                outln!("{}", sim_core::pretty(&r));
            } else {
                print_slab(&req, &r)?;
            }
            Ok(())
        }
        Command::Bench {
            what:
                BenchCommand::Twin {
                    scene,
                    convergence_hz,
                    no_convergence,
                    solver,
                    json,
                },
        } => {
            let mut scene = Scene::load(&scene)?;
            if let Some(s) = solver {
                scene.spec.twin.get_or_insert_with(Default::default).solver = Some(s.into());
            }
            if let Some(hz) = convergence_hz
                .iter()
                .find(|h| !(h.is_finite() && **h > 0.0))
            {
                return Err(BadArgs(format!(
                    "--convergence-hz: {hz} is not a physics rate (a positive number of Hz)"
                ))
                .into());
            }
            let rates = if no_convergence {
                &[][..]
            } else {
                &convergence_hz
            };
            let b = bench::twin(&scene, rates).map_err(run_error)?;
            if json {
                outln!("{}", sim_core::pretty(&b));
            } else {
                outln!(
                    "physics twin: {:.1}x real time ({:.1} s simulated in {:.2} s, {} pulses, physics {} Hz, {} threads)",
                    b.real_time_factor,
                    b.simulated_s,
                    b.wall_s,
                    b.pulses,
                    b.physics_hz,
                    b.threads
                );
                outln!(
                    "  of it the plan {:.2} s; the acquisition {:.2} s (the arm on its own thread, the sensors, estimator and echoes beside it)",
                    b.plan_s,
                    b.wall_s - b.plan_s
                );
                outln!(
                    "  its phases one after the other: arm ({} solver, drives) {:.2} s; sensors, estimator and echoes over its recording {:.2} s",
                    b.solver.name(),
                    b.arm_s,
                    b.replay_s
                );
                if let Some(c) = &b.convergence {
                    print_convergence(c)?;
                }
            }
            Ok(())
        }
        Command::Bench {
            what:
                BenchCommand::Arm {
                    solver,
                    steps,
                    json,
                },
        } => {
            let b = bench::arm(solver.into(), steps)?;
            if json {
                outln!("{}", sim_core::pretty(&b));
            } else {
                outln!(
                    "arm step ({} solver, R17, position servos, {} Hz): {:.2} µs a step (median of 5 rounds of {} steps: {:.2?})",
                    b.solver.name(),
                    b.physics_hz,
                    b.us_per_step,
                    b.steps,
                    b.rounds_us
                );
            }
            Ok(())
        }
        Command::Bench {
            what: BenchCommand::Visual { scene, json },
        } => {
            let scene = Scene::load(&scene)?;
            let b = bench::visual(&scene)?;
            if json {
                outln!("{}", sim_core::pretty(&b));
            } else {
                outln!(
                    "visual log: {:.2} s on a run of {:.2} s + {:.2} s files ({:.1} %), run.rrd {:.1} MB ({} pulses, {} rig)",
                    b.visual_s,
                    b.execute_s,
                    b.outputs_s,
                    100.0 * b.overhead,
                    b.rrd_bytes as f64 / 1e6,
                    b.pulses,
                    b.rig
                );
            }
            Ok(())
        }
        Command::Bench {
            what:
                BenchCommand::Imaging {
                    algorithm,
                    aperture,
                    voxels,
                    pulses,
                    bins,
                    json,
                },
        } => {
            if algorithm == "rma" {
                let ap: Vec<usize> = aperture
                    .split(',')
                    .map(|t| t.trim().parse::<usize>())
                    .collect::<Result<_, _>>()
                    .map_err(|e| BadArgs(format!("--aperture {aperture:?}: {e}")))?;
                let [ny, nz] = ap[..] else {
                    return Err(BadArgs(format!("--aperture takes NY,NZ, got {aperture:?}")).into());
                };
                if ny < 2 || nz < 2 || bins < 2 {
                    return Err(
                        BadArgs("--aperture needs at least 2 x 2 and --bins >= 2".into()).into(),
                    );
                }
                let b = bench::imaging_rma([ny, nz], bins)?;
                if json {
                    outln!("{}", sim_core::pretty(&b));
                } else {
                    outln!(
                        "range migration: {:.3} M voxel/s on {} threads ({} x {} aperture, {} samples, output {:?}, {:.2} s)",
                        b.voxels_per_s / 1e6,
                        b.threads,
                        ny,
                        nz,
                        bins,
                        b.shape,
                        b.seconds
                    );
                }
                return Ok(());
            }
            if algorithm != "backprojection" {
                return Err(BadArgs(format!(
                    "--algorithm must be backprojection or rma, got {algorithm:?}"
                ))
                .into());
            }
            anyhow::ensure!(
                pulses > 0 && bins >= 2,
                "--pulses must be > 0 and --bins >= 2"
            );
            let b = bench::imaging(voxels, pulses, bins)?;
            if json {
                outln!("{}", sim_core::pretty(&b));
            } else {
                outln!(
                    "backprojection: {:.3} G voxel-pulse/s on {} threads ({} x {} x {} voxels, {} pulses, {} samples, {:.2} s)",
                    b.pixel_pulse_per_s / 1e9,
                    b.threads,
                    voxels[0],
                    voxels[1],
                    voxels[2],
                    pulses,
                    bins,
                    b.seconds
                );
            }
            Ok(())
        }
        Command::Robot { what } => robot(what),
        Command::Export {
            what: ExportCommand::Cphd { run_dir, out },
        } => {
            let rec = sim_core::Recording::read_run_dir(&run_dir)?;
            sim_core::write_cphd(&rec, &out)?;
            outln!(
                "wrote {} (CPHD 1.0.1: {} vectors x {} samples, {} to {} Hz)",
                out.display(),
                rec.pulses.len(),
                rec.waveform.samples,
                rec.waveform.start_frequency_hz,
                rec.waveform.start_frequency_hz + rec.waveform.bandwidth_hz
            );
            Ok(())
        }
    }
}

fn robot(what: RobotCommand) -> anyhow::Result<()> {
    match what {
        RobotCommand::Fk { urdf, joints, json } => {
            let r = robot_cmd::fk(&urdf, &joints)?;
            if json {
                println!("{}", sim_core::pretty(&r.json()));
            } else {
                print!("{}", r.table());
            }
            Ok(())
        }
        RobotCommand::Simulate {
            urdf,
            q0,
            qd0,
            torque_nm,
            drives,
            duration_s,
            rate_hz,
            solver,
            json: _,
        } => {
            let opts = sim_physics::free_motion::FreeMotionOptions {
                qd0_radps: qd0.unwrap_or_else(|| vec![0.0; q0.len()]),
                q0_rad: q0,
                torque_nm: torque_nm.unwrap_or_default(),
                drives: drives == Drives::On,
                duration_s,
                rate_hz,
                solver: solver.into(),
            };
            let m = robot_cmd::simulate(&urdf, &opts)?;
            println!("{}", serde_json::to_string(&m)?);
            Ok(())
        }
    }
}

fn print_sphere_rcs(radius_m: f64, r: &sim_core::SphereRcs) -> anyhow::Result<()> {
    let pa2 = std::f64::consts::PI * radius_m * radius_m;
    outln!(
        "monostatic RCS of a metal sphere, a = {:.2} mm (πa² = {pa2:.4e} m²), twin's scattering model",
        radius_m * 1e3
    );
    outln!(
        "  {:>10}  {:>8}  {:>12}  {:>10}",
        "f (GHz)",
        "ka",
        "σ (m²)",
        "σ/πa² (dB)"
    );
    for (f, s) in r.frequency_hz.iter().zip(&r.rcs_m2) {
        let ka = std::f64::consts::TAU * f * radius_m / radar_model::SPEED_OF_LIGHT_MPS;
        outln!(
            "  {:>10.4}  {:>8.3}  {:>12.4e}  {:>10.3}",
            f / 1e9,
            ka,
            s,
            10.0 * (s / pa2).log10()
        );
    }
    Ok(())
}

/// The convergence table of `twin bench twin`, in µm.
fn print_convergence(c: &bench::TwinConvergence) -> anyhow::Result<()> {
    outln!(
        "convergence in the physics rate (µm; path change against {} Hz):",
        c.reference_hz
    );
    outln!(
        "  {:>8}  {:>26}  {:>10}  {:>10}  {:>11}  {:>7}",
        "rate Hz",
        "pulse-to-pulse jitter x y z",
        "pose RMS",
        "track RMS",
        "path change",
        "arm s"
    );
    for r in &c.rows {
        let [x, y, z] = r.jitter_rms_m.map(|v| v * 1e6);
        outln!(
            "  {:>8}  {:>8.2} {:>8.2} {:>8.2}  {:>10.2}  {:>10.2}  {:>11.2}  {:>7.2}",
            r.physics_hz,
            x,
            y,
            z,
            r.pose_error_rms_m * 1e6,
            r.tracking_error_rms_m * 1e6,
            r.path_change_rms_m * 1e6,
            r.arm_s
        );
    }
    Ok(())
}

fn print_slab(req: &sim_core::SlabRequest, r: &sim_core::SlabCoefficients) -> anyhow::Result<()> {
    outln!(
        "dielectric slab in air: ε_r = {}, tan δ = {}, d = {:.2} mm, θ = {}°",
        req.permittivity,
        req.loss_tangent,
        req.thickness_m * 1e3,
        req.incidence_deg
    );
    outln!(
        "  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}",
        "f (GHz)",
        "|R_TE| dB",
        "|R_TM| dB",
        "|T_TE| dB",
        "|T_TM| dB"
    );
    let db = |z: [f64; 2]| 20.0 * z[0].hypot(z[1]).log10();
    for (i, f) in r.frequency_hz.iter().enumerate() {
        outln!(
            "  {:>10.4}  {:>10.3}  {:>10.3}  {:>10.3}  {:>10.3}",
            f / 1e9,
            db(r.r_te[i]),
            db(r.r_tm[i]),
            db(r.t_te[i]),
            db(r.t_tm[i])
        );
    }
    Ok(())
}

fn print_link_rcs(
    radius_m: f64,
    length_m: f64,
    aspect_deg: f64,
    r: &sim_core::LinkRcs,
) -> anyhow::Result<()> {
    let seen = if aspect_deg == 0.0 {
        "broadside".to_string()
    } else {
        format!("{aspect_deg}° off broadside,")
    };
    outln!(
        "{seen} monostatic RCS of a metal link, a = {:.2} mm, L = {:.1} mm, twin's scattering model",
        radius_m * 1e3,
        length_m * 1e3
    );
    outln!(
        "  {:>10}  {:>8}  {:>12}  {:>12}  {:>10}  {:>12}",
        "f (GHz)",
        "ka",
        "σ_TM (m²)",
        "σ_TE (m²)",
        "TE/TM (dB)",
        "TE−TM (deg)"
    );
    for (i, f) in r.frequency_hz.iter().enumerate() {
        let ka = std::f64::consts::TAU * f * radius_m / radar_model::SPEED_OF_LIGHT_MPS;
        let (tm, te) = (r.rcs_tm_m2[i], r.rcs_te_m2[i]);
        outln!(
            "  {:>10.4}  {:>8.3}  {:>12.4e}  {:>12.4e}  {:>10.3}  {:>12.1}",
            f / 1e9,
            ka,
            tm,
            te,
            10.0 * (te / tm).log10(),
            r.phase_te_minus_tm_rad[i].to_degrees()
        );
    }
    Ok(())
}

fn print_box_rcs(size_m: [f64; 3], aspect_deg: f64, r: &sim_core::BoxRcs) -> anyhow::Result<()> {
    outln!(
        "monostatic RCS of a metal box {:.1} x {:.1} x {:.1} mm seen on its -x face {aspect_deg}° off its normal, twin's scattering model",
        size_m[0] * 1e3,
        size_m[1] * 1e3,
        size_m[2] * 1e3
    );
    outln!(
        "  {:>10}  {:>12}  {:>12}  {:>10}  {:>12}",
        "f (GHz)",
        "σ_V (m²)",
        "σ_H (m²)",
        "H/V (dB)",
        "H−V (deg)"
    );
    for (i, f) in r.frequency_hz.iter().enumerate() {
        let (v, h) = (r.rcs_v_m2[i], r.rcs_h_m2[i]);
        outln!(
            "  {:>10.4}  {:>12.4e}  {:>12.4e}  {:>10.3}  {:>12.1}",
            f / 1e9,
            v,
            h,
            10.0 * (h / v).log10(),
            r.phase_h_minus_v_rad[i].to_degrees()
        );
    }
    Ok(())
}

/// The arm's check of a plan, as `twin plan --json` gives it under `"robot"`: peak joint
/// speed, acceleration and drive torque as fractions of their limits (the torque's limit
/// is the fraction of the pull-out a plan may ask for), the closest approach (m) and its
/// pair.
fn robot_check_json(r: &sim_core::RobotPlan) -> serde_json::Value {
    let t = &r.trajectory;
    serde_json::json!({
        "peak_velocity_fraction": t.peak_velocity_fraction,
        "peak_acceleration_fraction": t.peak_acceleration_fraction,
        "peak_torque_fraction": t.peak_torque_fraction,
        "torque_fraction_limit": r.config.torque_fraction_limit,
        "min_clearance_m": t.min_clearance.as_ref().map(|c| c.0),
        "closest_pair": t.min_clearance.as_ref().map(|c| [c.1.clone(), c.2.clone()]),
    })
}

/// The arm's check of a plan, as `twin plan` prints it.
fn print_robot_check(robot: Option<&sim_core::RobotPlan>) -> anyhow::Result<()> {
    match robot {
        Some(r) => {
            let t = &r.trajectory;
            outln!(
                "  robot                    feasible: peak joint speed {:.0} % and acceleration {:.0} % of the limits",
                100.0 * t.peak_velocity_fraction,
                100.0 * t.peak_acceleration_fraction
            );
            if let Some(f) = t.peak_torque_fraction {
                outln!(
                    "  drive torque             peak {:.0} % of the pull-out at speed (limit {:.0} %)",
                    100.0 * f,
                    100.0 * r.config.torque_fraction_limit
                );
            }
            if let Some((d, a, b)) = &t.min_clearance {
                outln!("  closest approach         {:.1} mm, {a} to {b}", d * 1e3);
            }
        }
        None => outln!("  robot                    none in the scene: not checked against an arm"),
    }
    Ok(())
}

/// `twin plan` of a scene of several polarisations: every pass, then the totals.
fn print_polarimetric_plan(scene: &Scene, json: bool) -> anyhow::Result<()> {
    let pp = sim_core::polarimetry::plan_passes(scene, scene.seed())?;
    if json {
        outln!("{}", sim_core::pretty(&pp.json()));
        return Ok(());
    }
    for pass in &pp.passes {
        match pass.second {
            Some(b) => outln!(
                "channels {} and {}, interleaved pulse by pulse",
                pass.channel.name(),
                b.name()
            ),
            None => outln!("channel {}", pass.channel.name()),
        }
        print_plan(&pass.scene, &pass.plan)?;
        print_robot_check(pass.robot.as_ref())?;
    }
    let i = &pp.interleave;
    outln!(
        "polarimetric: {} passes, {:.1} s observed with {:.1} s of moves between them; interleaving {}",
        pp.passes.len(),
        pp.observation_time_s(),
        pp.transition_s.iter().sum::<f64>(),
        match i.roll_flip_s {
            Some(t) if i.possible => format!(
                "possible (a π/2 roll takes {t:.3} s, pulses {:.3} s apart)",
                i.pulse_interval_s
            ),
            Some(t) => format!(
                "not possible (a π/2 roll takes {t:.2} s, pulses {:.3} s apart)",
                i.pulse_interval_s
            ),
            None => "not possible without an arm model".to_string(),
        }
    );
    for c in &i.pairs {
        let [a, b] = c.channels;
        match (c.interleaved_s, &c.refused) {
            (Some(t), _) => outln!(
                "  {a} + {b}: interleaved {t:.1} s against {:.1} s in two passes: {}",
                c.passes_s,
                if c.flown { "interleaved" } else { "two passes" }
            ),
            (None, Some(why)) => outln!("  {a} + {b}: two passes ({why})"),
            (None, None) => {}
        }
    }
    Ok(())
}

/// The lines `twin run` prints for one pass.
fn print_pass(pass: &run::PassReport, rrd: bool) -> anyhow::Result<()> {
    let m = &pass.metrics;
    outln!(
        "wrote {} ({} pulses, {} rig{})",
        pass.out_dir.display(),
        pass.plan.pulses,
        pass.rig,
        pass.channel
            .map_or(String::new(), |c| format!(", channel {c}"))
    );
    if rrd {
        outln!(
            "  visual log {} (open with `rerun`)",
            pass.out_dir.join(sim_viz::visual::RRD_FILE).display()
        );
    }
    for o in &m.objects {
        outln!(
            "  {:<12} peak error {:>7} mm  {}",
            o.name,
            o.position_error_m
                .map_or("-".into(), |e| format!("{:.1}", e * 1e3)),
            if o.within_quarter_cell { "ok" } else { "OFF" }
        );
    }
    for p in &m.pairs {
        outln!(
            "  {:<12} ~ {:<12} {:>5.1} cm apart, dip {:>6} dB  {}",
            p.a,
            p.b,
            p.separation_m * 100.0,
            p.dip_db.map_or("-".into(), |d| format!("{d:.1}")),
            if p.resolved {
                "resolved"
            } else {
                "NOT resolved"
            }
        );
    }
    outln!("  entropy {:.3}", m.entropy);
    if let Some(p) = &pass.pose.pose_error {
        outln!(
            "  pose error (estimate - truth) RMS {:.3} mm, max per axis {:.3?} mm",
            p.rms_3d_m * 1e3,
            p.max_m.map(|v| v * 1e3)
        );
    }
    if let Some(p) = &pass.pose.tracking_error {
        outln!(
            "  tracking error (truth - plan) RMS {:.3} mm, max per axis {:.3?} mm",
            p.rms_3d_m * 1e3,
            p.max_m.map(|v| v * 1e3)
        );
    }
    Ok(())
}

fn print_plan(scene: &Scene, p: &planner::Plan) -> anyhow::Result<()> {
    let cm = |v: f64| v * 100.0;
    let mm = |v: f64| v * 1000.0;
    outln!(
        "{} plan for scene \"{}\" ({})",
        p.mode,
        scene.spec.name,
        scene.file.display()
    );
    outln!("  pairs are [horizontal (world y), vertical (world z)]");
    outln!(
        "  range resolution         {:8.2} cm         c/2B",
        cm(p.range_resolution_m)
    );
    let deg = |v: f64| v.to_degrees();
    match p.steering {
        planner::Steering::Arc | planner::Steering::Cylinder => outln!(
            "  cross-range resolution   {:8.2} x {:.2} cm  {} λc/(4 sin(Δφ/2)), arcs of span Δφ = {:.1}° about the target's axis; vertically {}",
            cm(p.cross_range_resolution_m[0]),
            cm(p.cross_range_resolution_m[1]),
            p.mode,
            deg(p.angular_aperture_rad[0]),
            if p.slices > 1 {
                "the stripmap rule"
            } else {
                "the beam's footprint 2R tan(Θ/2) (one arc)"
            }
        ),
        planner::Steering::Stripmap => outln!(
            "  cross-range resolution   {:8.2} x {:.2} cm  coarser of beam λc/2Θ ({:.2} x {:.2}) and aperture Rλc/2l ({:.2} x {:.2})",
            cm(p.cross_range_resolution_m[0]),
            cm(p.cross_range_resolution_m[1]),
            cm(p.cross_range_resolution_beam_m[0]),
            cm(p.cross_range_resolution_beam_m[1]),
            cm(p.cross_range_resolution_aperture_m[0]),
            cm(p.cross_range_resolution_aperture_m[1]),
        ),
        planner::Steering::Spotlight => outln!(
            "  cross-range resolution   {:8.2} x {:.2} cm  spotlight λc/(4 sin(Δθ/2)), Δθ = 2 atan(L/2R) = {:.1} x {:.1}°",
            cm(p.cross_range_resolution_m[0]),
            cm(p.cross_range_resolution_m[1]),
            deg(p.angular_aperture_rad[0]),
            deg(p.angular_aperture_rad[1]),
        ),
        planner::Steering::Sliding { pivot_range_m } => outln!(
            "  cross-range resolution   {:8.2} x {:.2} cm  sliding λc/(4 sin(Δθ/2)), Δθ = min(Θρ/(ρ-R), 2 atan(L/2R)) = {:.1} x {:.1}°, pivot ρ = {:.3} m",
            cm(p.cross_range_resolution_m[0]),
            cm(p.cross_range_resolution_m[1]),
            deg(p.angular_aperture_rad[0]),
            deg(p.angular_aperture_rad[1]),
            pivot_range_m,
        ),
    }
    if (0..2).any(|k| p.target_size_m[k] > p.imaged_area_m[k] * (1.0 + 1e-9)) {
        outln!(
            "  warning: the target ({:.1} x {:.1} cm) is larger than the area the beam sweeps over whole ({:.1} x {:.1} cm): its outer parts are seen over less than the mode's angle",
            cm(p.target_size_m[0]),
            cm(p.target_size_m[1]),
            cm(p.imaged_area_m[0]),
            cm(p.imaged_area_m[1])
        );
    }
    outln!(
        "  scan extension per side  {:8.2} x {:.2} cm  R tan(Θ/2)",
        cm(p.scan_extension_m[0]),
        cm(p.scan_extension_m[1])
    );
    outln!(
        "  Nyquist sample spacing   {:8.2} x {:.2} mm  λmin = {:.2} mm",
        mm(p.sample_spacing_m[0]),
        mm(p.sample_spacing_m[1]),
        mm(p.wavelength_min_m)
    );
    outln!(
        "  planned spacing          {:8.2} x {:.2} mm  v/PRF x slice pitch",
        mm(p.pulse_spacing_m[0]),
        mm(p.pulse_spacing_m[1])
    );
    outln!(
        "  v_max                    {:8.4} m/s        Δx · PRF",
        p.v_max_mps
    );
    outln!(
        "  speed                    {:8.4} m/s        ramps {:.2} s at {:.4} m/s²",
        p.speed_mps,
        p.accel_time_s,
        p.accel_mps2
    );
    outln!(
        "  aperture                 {:8.3} x {:.3} m   at constant speed",
        p.aperture_m[0],
        p.aperture_m[1]
    );
    outln!("  standoff R               {:8.3} m", p.standoff_m);
    outln!(
        "  slices x pulses          {:8} x {} = {} pulses at {} Hz",
        p.slices,
        p.segments.first().map_or(0, |s| s.pulses),
        p.pulses,
        p.prf_hz
    );
    outln!(
        "  scan time                {:8.1} s = {:.1} min  ({:.1} s per slice)",
        p.scan_time_s,
        p.scan_time_s / 60.0,
        p.segment_time_s
    );
    outln!(
        "  observation time         {:8.1} s = {:.1} min  with moves between slices; lower bound {:.1} s",
        p.observation_time_s,
        p.observation_time_s / 60.0,
        p.observation_time_lower_bound_s
    );
    outln!(
        "  profile                  {:>8}          {} lines; {:.1} s off the lines (turns or climbs)",
        p.profile,
        p.lines,
        p.turn_time_s
    );
    outln!(
        "  coverage lower bound     {:8.1} s        Nyquist lines x line length / v_max; ratio {:.3}",
        p.coverage_lower_bound_s,
        p.observation_time_ratio
    );
    Ok(())
}

/// The IMU settings as `twin sensors imu` prints them: the settings, and under
/// `allan_deviation` what theory says of each triad's Allan deviation (U): its minimum, its
/// value at τ = 1 s, and the bias bank's deviation q that makes the minimum.
fn imu_settings(spec: &sim_core::sensors::imu::ImuSpec) -> anyhow::Result<serde_json::Value> {
    let mut v = serde_json::to_value(spec)?;
    let theory = |t: &sim_core::sensors::imu::TriadNoise| {
        serde_json::json!({
            "minimum": t.allan_minimum(),
            "at_1_s": t.allan_deviation(1.0),
            "bank_sigma": t.bank_sigma(),
        })
    };
    if let Some(m) = v.as_object_mut() {
        m.insert(
            "allan_deviation".into(),
            serde_json::json!({ "accel": theory(&spec.accel), "gyro": theory(&spec.gyro) }),
        );
    }
    Ok(v)
}
