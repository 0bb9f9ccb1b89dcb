//! The adaptive run: the three layers around the streaming rig.
//!
//! The survey flies first; while it flies the skill layer keeps its running image and the
//! rule layer looks at it every `live_every` pulses (the timeline of `decisions.json`).
//! When it ends, the rule layer's cues go to the knowledge layer, which issues local
//! scans one at a time; every plan passes the planner's and the arm's checks before a rig
//! is built for it, and each scan's own cues confirm or reject the survey's. Rigs come
//! from a factory the caller gives (the loop never names one), so the same loop runs on
//! the ideal rig, the twin and the R17.

use crate::knowledge::{LocalScan, Policy, PolicyOptions, dist_yz};
use crate::rule::polarimetric::{PolarimetricCue, PolarimetricOptions, polarimetric_cue};
use crate::rule::wall::{WallCue, WallData, WallOptions, wall_cue};
use crate::rule::{CfarOptions, Cue, cfar_peaks};
use crate::skill::{ImageMeasures, measure};
use planner::{Plan, Vec3};
use rand_core::Rng;
use serde::Serialize;
use sim_core::polarimetry::move_between_s;
use sim_core::{
    Ending, ExecuteOptions, FormedImage, LiveImage, PlanChecks, Progress, Rig, RobotPlan, RunError,
    RunProducts, Scene, SceneError, execute_planned, image_acquisition, named_rng, plan_scene_with,
};

/// Builds the rig of each scan for its scene, plan, robot check and seed.
pub type RigFactory<'a> =
    dyn FnMut(&Scene, &Plan, Option<&RobotPlan>, u64) -> Result<Box<dyn Rig>, RunError> + 'a;

/// What the loop tells the outside as it goes (the visual log, a terminal).
pub trait Observer {
    /// A scan `label` starts at `t0_s` on the run's clock.
    fn scan_started(&mut self, _label: &str, _plan: &Plan, _t0_s: f64) {}
    /// The running image of scan `label` after `pulses` pulses, at `t_s` on the run's clock.
    fn running_image(&mut self, _label: &str, _image: &FormedImage, _pulses: usize, _t_s: f64) {}
    /// A decision was taken.
    fn decision(&mut self, _d: &Decision) {}
}

/// An observer that ignores everything.
pub struct NoObserver;
impl Observer for NoObserver {}

/// Errors of the adaptive run: the survey cannot be planned or run (a local scan the
/// planner refuses is a decision, not an error).
#[derive(Debug, thiserror::Error)]
pub enum AdaptiveError {
    /// The survey's plan was refused.
    #[error("the survey: {0}")]
    Survey(SceneError),
    /// The move between two scans cannot be timed (the arm's limits are missing).
    #[error("the move between scans: {reason}")]
    Move {
        /// Why.
        reason: String,
    },
    /// A scan failed to run.
    #[error("{label}: {source}")]
    Run {
        /// The scan.
        label: String,
        /// Why.
        source: RunError,
    },
}

/// Settings of [`run_adaptive`].
pub struct AdaptiveOptions<'a> {
    /// The policy.
    pub policy: PolicyOptions,
    /// The run's seed: scan k's rig is seeded from `named_rng(seed, "adaptive-scan", k)`.
    pub seed: u64,
    /// Where progress goes (display only).
    pub progress: &'a dyn Progress,
}

/// What the policy did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Action {
    /// The coarse scan of the whole area.
    Survey,
    /// Re-image the survey through a wall the rule layer found.
    Reimage,
    /// A scan of a patch around cues.
    LocalScan,
    /// A local scan flown again in the other co-polar channel.
    PolarimetricPass,
    /// A local scan flown again for the SNR goal.
    Repeat,
    /// A scan not flown (refused by the planner or past the budget).
    Skip,
    /// The run ends.
    Stop,
}

/// A plan, as `decisions.json` summarises it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanSummary {
    /// Acquisition mode.
    pub mode: String,
    /// Target centre (m).
    pub target_center_m: [f64; 3],
    /// Target extent [y, z] (m).
    pub target_size_m: [f64; 2],
    /// Aperture [y, z] (m).
    pub aperture_m: [f64; 2],
    /// Nyquist limits of the sampling rule used [along, across] (m).
    pub sample_spacing_m: [f64; 2],
    /// Planned spacing [along, across] (m).
    pub pulse_spacing_m: [f64; 2],
    /// Beam-limited sampling floor (dB); `None`: the paper's eqs. (8)-(9).
    pub spacing_floor_db: Option<f64>,
    /// Pulses planned.
    pub pulses: usize,
    /// Observation time (s).
    pub observation_time_s: f64,
    /// Cross-range resolution [y, z] (m).
    pub cross_range_resolution_m: [f64; 2],
    /// Image voxel (m).
    pub voxel_m: f64,
}

impl PlanSummary {
    fn of(scene: &Scene, plan: &Plan) -> Self {
        Self {
            mode: plan.mode.clone(),
            target_center_m: plan.target_center_m,
            target_size_m: plan.target_size_m,
            aperture_m: plan.aperture_m,
            sample_spacing_m: plan.sample_spacing_m,
            pulse_spacing_m: plan.pulse_spacing_m,
            spacing_floor_db: scene.spec.acquisition.spacing_floor_db,
            pulses: plan.pulses,
            observation_time_s: plan.observation_time_s,
            cross_range_resolution_m: plan.cross_range_resolution_m,
            voxel_m: sim_core::voxel_m(scene, plan),
        }
    }
}

/// What a scan cost.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cost {
    /// The move from the previous scan's end to this one's start (s; an estimate at the
    /// arm's joint limits, or the head's speed and acceleration without an arm).
    pub transit_s: f64,
    /// Observation time flown (s): the plan's, or up to the last pulse when stopped.
    pub observation_s: f64,
    /// Pulses recorded.
    pub pulses: usize,
    /// How the acquisition ended: "complete" or the stop reason.
    pub ended: String,
}

/// An object the run found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Detection {
    /// The scan whose image located it.
    pub scan: String,
    /// Where (m, world frame): the local image's CFAR peak.
    pub p_W_m: [f64; 3],
    /// Signal to background in that image (dB); with an SNR goal, in the patch's combined
    /// image after its repeats.
    pub snr_db: f64,
    /// Whether the SNR meets the goal, when there is one.
    pub snr_goal_met: Option<bool>,
    /// Cross-range resolution of that image's plan [y, z] (m).
    pub resolution_m: [f64; 2],
    /// Whether the resolution meets the goal.
    pub goal_met: bool,
    /// The HH/VV cue, when the policy flies the other co-polar channel.
    pub polarimetry: Option<PolarimetricCue>,
}

/// What a scan showed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    /// Cues of this scan's image (the survey's cues, or the local image's).
    pub cues_found: usize,
    /// The wall the rule layer found in this scan's mean echo (the survey's).
    pub wall_found: Option<WallCue>,
    /// Survey cues a local scan confirmed (indices into the survey's cues).
    pub confirmed: Vec<usize>,
    /// Survey cues it found nothing at.
    pub rejected: Vec<usize>,
    /// The detections it located (a local scan's carry their polarimetric cue in the
    /// decision of the pass that measured it, and in `decisions.json`'s `detections`).
    pub detections: Vec<Detection>,
}

/// One decision of the knowledge layer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Decision {
    /// When it was taken (s, the run's clock: scans and moves so far).
    pub t_s: f64,
    /// The scan it concerns ("survey", "scan-01", ...), if any.
    pub scan: Option<String>,
    /// The cues that caused it.
    pub cues: Vec<Cue>,
    /// The wall cue the plan and its imaging were derived through, if any.
    pub wall: Option<WallCue>,
    /// What it did.
    pub action: Action,
    /// Why.
    pub reason: String,
    /// The plan issued.
    pub plan: Option<PlanSummary>,
    /// What it cost.
    pub cost: Option<Cost>,
    /// What the scan showed.
    pub outcome: Option<Outcome>,
}

/// The skill and rule layers on a running image.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimelineEntry {
    /// The scan.
    pub scan: String,
    /// Run clock (s).
    pub t_s: f64,
    /// The skill layer's measures.
    pub measures: ImageMeasures,
    /// CFAR cues on the running image.
    pub cues: usize,
}

/// `decisions.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Decisions {
    /// The whole run: scans and the moves between them (s).
    pub observation_time_s: f64,
    /// The budget (s), if any.
    pub budget_s: Option<f64>,
    /// The goal resolution (m), if any.
    pub goal_resolution_m: Option<f64>,
    /// The seed.
    pub seed: u64,
    /// CFAR false-alarm probability per independent cell.
    pub pfa: f64,
    /// Every decision, in order.
    pub decisions: Vec<Decision>,
    /// What the objects found are.
    pub detections: Vec<Detection>,
    /// The skill and rule layers on the running images.
    pub timeline: Vec<TimelineEntry>,
}

/// Most repeats of a local scan for the SNR goal.
pub const MAX_REPEATS: usize = 4;

/// One flown scan.
#[derive(Debug, Clone)]
pub struct Scan {
    /// "survey", "scan-01", ...
    pub label: String,
    /// The scene it was planned from.
    pub scene: Scene,
    /// What it produced.
    pub products: RunProducts,
    /// The rule layer's cues on its image.
    pub cues: Vec<Cue>,
    /// The patch of a local scan (`None` for the survey).
    pub patch: Option<LocalScan>,
    /// A local scan's patch imaged from the survey's pulses and this scan's together
    /// (label "scan-NN-combined"): backprojection is a sum over pulses, so this is what
    /// the run knows of the patch; the survey adds the wide angles the local aperture
    /// leaves out, the local scan the dense sampling and the signal. The detections'
    /// final images. `None` for the survey and the polarimetric passes.
    pub combined: Option<RunProducts>,
}

/// The run.
#[derive(Debug, Clone)]
pub struct AdaptiveRun {
    /// The survey (imaged through the wall the rule layer found in it, if any).
    pub survey: Scan,
    /// The survey as first imaged, as if in free space, when a wall cue re-imaged it
    /// (label "survey-free-space").
    pub survey_free_space: Option<Scan>,
    /// The local scans flown, in order.
    pub locals: Vec<Scan>,
    /// `decisions.json`.
    pub decisions: Decisions,
    /// A hardware fault that ended the run (the arm was stopped; what was recorded before
    /// it is in the scans, the last one partial).
    pub fault: Option<String>,
}

/// The loop's state between scans.
struct Loop<'a, 'b> {
    policy: Policy,
    opts: &'a AdaptiveOptions<'a>,
    rigs: &'a mut RigFactory<'b>,
    observer: &'a mut dyn Observer,
    clock_s: f64,
    scans: u64,
    timeline: Vec<TimelineEntry>,
    decisions: Vec<Decision>,
    fault: Option<String>,
}

/// Run the cognitive loop on `scene` (module docs).
pub fn run_adaptive(
    scene: &Scene,
    rigs: &mut RigFactory<'_>,
    opts: &AdaptiveOptions<'_>,
    observer: &mut dyn Observer,
) -> Result<AdaptiveRun, AdaptiveError> {
    let mut lp = Loop {
        policy: Policy::new(scene, opts.policy),
        opts,
        rigs,
        observer,
        clock_s: 0.0,
        scans: 0,
        timeline: Vec::new(),
        decisions: Vec::new(),
        fault: None,
    };
    let (survey, survey_free_space, over_budget) = lp.survey()?;
    let start = survey
        .products
        .acq
        .pulses
        .last()
        .map_or_else(|| survey.products.plan.aperture_center_W(), |r| r.p_WMid());
    let scans = match over_budget || lp.fault.is_some() {
        true => Vec::new(),
        false => lp.policy.local_scans(&survey.cues, &start),
    };
    let mut st = LocalState {
        // Where the last scan left the arm: the end of its plan.
        at: (survey.products.plan.clone(), survey.products.robot.clone()),
        locals: Vec::new(),
        detections: Vec::new(),
        count: 0,
    };
    for scan in scans {
        if lp.fault.is_some() {
            break;
        }
        lp.look_closer(&survey, scan, &mut st)?;
    }
    let reason = lp.stop_reason(survey.cues.is_empty(), over_budget);
    lp.decide(Decision {
        t_s: lp.clock_s,
        scan: None,
        cues: Vec::new(),
        wall: None,
        action: Action::Stop,
        reason,
        plan: None,
        cost: None,
        outcome: None,
    });
    let decisions = Decisions {
        observation_time_s: lp.clock_s,
        budget_s: opts.policy.budget_s,
        goal_resolution_m: opts.policy.goal_resolution_m,
        seed: opts.seed,
        pfa: opts.policy.pfa,
        decisions: lp.decisions,
        detections: st.detections,
        timeline: lp.timeline,
    };
    Ok(AdaptiveRun {
        survey,
        survey_free_space,
        locals: st.locals,
        decisions,
        fault: lp.fault,
    })
}

/// The local scans' state across patches.
struct LocalState {
    /// Where the last scan left the arm: its plan (and the robot's check of it).
    at: (Plan, Option<RobotPlan>),
    /// Every scan flown after the survey, in order.
    locals: Vec<Scan>,
    /// The detections so far.
    detections: Vec<Detection>,
    /// Local scans flown (their repeats and polarimetric passes not counted): the labels.
    count: usize,
}

impl Loop<'_, '_> {
    /// Fly the survey, look for a wall in it (and re-image it through one), take its CFAR
    /// cues: the survey with its cues, the free-space survey when re-imaged, and whether
    /// the budget stopped it.
    fn survey(&mut self) -> Result<(Scan, Option<Scan>, bool), AdaptiveError> {
        let survey_scene = self.policy.survey_scene();
        let (plan, robot) = plan_scene_with(&survey_scene, &PlanChecks::default())
            .map_err(AdaptiveError::Survey)?;
        let stop = self.opts.policy.budget_s;
        let mut survey = self.fly("survey", survey_scene, plan, robot, 0.0, stop)?;
        let wall = survey_wall(&survey).map_err(|source| AdaptiveError::Run {
            label: survey.label.clone(),
            source,
        })?;
        let survey_t = survey.products.plan.observation_time_s;
        let mut free_space = None;
        if let Some(w) = &wall {
            self.policy.set_wall(Some(w.clone()));
            free_space = Some(Scan {
                label: format!("{}-free-space", survey.label),
                ..survey.clone()
            });
            survey = self.reimage(survey)?;
        }
        let cfar = cfar_options(self.opts.policy.pfa, &survey.scene, &survey.products.plan);
        let cues = cfar_peaks(&survey.products.formed.image, &cfar);
        let cost = self.cost(&survey.products, 0.0);
        self.clock_s += cost.observation_s;
        let over_budget = !survey.products.acq.ending.is_complete();
        self.decide(Decision {
            t_s: 0.0,
            scan: Some(survey.label.clone()),
            cues: Vec::new(),
            wall: None,
            action: Action::Survey,
            reason: "survey the whole target area at the coarse sampling".into(),
            plan: Some(PlanSummary::of(&survey.scene, &survey.products.plan)),
            cost: Some(cost),
            outcome: Some(Outcome {
                cues_found: cues.len(),
                wall_found: wall.clone(),
                confirmed: Vec::new(),
                rejected: Vec::new(),
                detections: Vec::new(),
            }),
        });
        if let Some(w) = &wall {
            self.decide(Decision {
                t_s: self.clock_s.min(survey_t),
                scan: Some(survey.label.clone()),
                cues: Vec::new(),
                wall: Some(w.clone()),
                action: Action::Reimage,
                reason: format!(
                    "a wall {:.1} mm thick of permittivity {:.2} at x = {:.3} m: re-image the survey through it, image the local scans through it",
                    1e3 * w.thickness_m,
                    w.permittivity,
                    w.x_front_m
                ),
                plan: None,
                cost: None,
                outcome: None,
            });
        }
        Ok((Scan { cues, ..survey }, free_space, over_budget))
    }

    /// Plan, check and fly the local scan of `scan`'s patch (or skip it), confirm the
    /// survey's cues, image the patch combined, then its SNR repeats and polarimetric pass.
    fn look_closer(
        &mut self,
        survey: &Scan,
        scan: LocalScan,
        st: &mut LocalState,
    ) -> Result<(), AdaptiveError> {
        let cues: Vec<Cue> = scan.cues.iter().map(|&i| survey.cues[i].clone()).collect();
        let Some((local_scene, plan, robot, note)) = self.plan_local(&scan, &cues) else {
            return Ok(());
        };
        let (transit, short) = self.move_to(&st.at, &plan, robot.as_ref())?;
        if let Some(left) = short {
            self.decide(Decision {
                t_s: self.clock_s,
                scan: None,
                cues,
                wall: self.policy.wall.clone(),
                action: Action::Skip,
                reason: format!(
                    "the budget leaves {left:.1} s after the {transit:.1} s move; the scan needs {:.1} s",
                    plan.observation_time_s
                ),
                plan: Some(PlanSummary::of(&local_scene, &plan)),
                cost: None,
                outcome: None,
            });
            return Ok(());
        }
        self.clock_s += transit;
        st.count += 1;
        let label = format!("scan-{:02}", st.count);
        let flown = self.fly(&label, local_scene, plan, robot, self.clock_s, None)?;
        let cfar = cfar_options(self.opts.policy.pfa, &flown.scene, &flown.products.plan);
        let found = cfar_peaks(&flown.products.formed.image, &cfar);
        let outcome = confirm(&scan, &survey.cues, &found, &label, &flown.products, self);
        let first_new = st.detections.len();
        st.detections.extend(outcome.detections.iter().cloned());
        let cost = self.cost(&flown.products, transit);
        let t = self.clock_s - transit;
        self.clock_s += cost.observation_s;
        self.decide(Decision {
            t_s: t,
            scan: Some(label.clone()),
            cues,
            wall: self.policy.wall.clone(),
            action: Action::LocalScan,
            reason: format!(
                "look closer at {} survey cue(s) in a {:.3} x {:.3} m patch ({}){note}",
                scan.cues.len(),
                scan.size_m[0],
                scan.size_m[1],
                scan.mode
            ),
            plan: Some(PlanSummary::of(&flown.scene, &flown.products.plan)),
            cost: Some(cost),
            outcome: Some(outcome),
        });
        st.at = (flown.products.plan.clone(), flown.products.robot.clone());
        let combined = self.combine(survey, &flown, &[])?;
        let mut local = Scan {
            cues: found,
            patch: Some(scan),
            combined: Some(combined),
            ..flown
        };
        let dets = &mut st.detections[first_new..];
        let repeats = match self.opts.policy.goal_snr_db {
            Some(goal) if self.fault.is_none() => {
                self.meet_snr_goal(survey, &mut local, dets, &mut st.at, goal)?
            }
            _ => Vec::new(),
        };
        let pass = match (self.opts.policy.polarimetric, &self.fault) {
            (true, None) => self.polarimetric_pass(&local, dets, &mut st.at)?,
            _ => None,
        };
        st.locals.push(local);
        st.locals.extend(repeats);
        st.locals.extend(pass);
        Ok(())
    }

    /// Why the run ends.
    fn stop_reason(&self, no_cues: bool, over_budget: bool) -> String {
        match (no_cues, over_budget) {
            _ if self.fault.is_some() => format!(
                "{}: the arm was stopped",
                self.fault.as_deref().unwrap_or_default()
            ),
            (_, true) => "the budget ended during the survey".to_string(),
            (true, false) => format!(
                "no cue above the CFAR threshold (Pfa {:e} per independent cell) in the survey",
                self.opts.policy.pfa
            ),
            (false, false) => "every survey cue looked at (or skipped)".into(),
        }
    }

    fn decide(&mut self, d: Decision) {
        self.observer.decision(&d);
        self.decisions.push(d);
    }

    /// Plan a local scan (a spotlight falls back to stripmap when refused); a refusal is
    /// a `Skip` decision and `None`.
    fn plan_local(
        &mut self,
        scan: &LocalScan,
        cues: &[Cue],
    ) -> Option<(Scene, Plan, Option<RobotPlan>, String)> {
        let checks = PlanChecks { objects_lit: false };
        let scene = self.policy.local_scene(scan);
        let first = plan_scene_with(&scene, &checks);
        let (scene, planned, note) = match first {
            Err(e) if scan.mode == "spotlight" => {
                let fallback = self.policy.local_scene(&self.policy.as_stripmap(scan));
                let p = plan_scene_with(&fallback, &checks);
                (
                    fallback,
                    p,
                    format!(
                        "; the spotlight for the goal resolution was refused ({e}), flown as stripmap"
                    ),
                )
            }
            r => (scene, r, String::new()),
        };
        match planned {
            Ok((plan, robot)) => Some((scene, plan, robot, note)),
            Err(e) => {
                self.decide(Decision {
                    t_s: self.clock_s,
                    scan: None,
                    cues: cues.to_vec(),
                    wall: self.policy.wall.clone(),
                    action: Action::Skip,
                    reason: format!("the planner refused the local scan: {e}"),
                    plan: None,
                    cost: None,
                    outcome: None,
                });
                None
            }
        }
    }

    /// Fly `plan` of `scene` on a fresh rig from the factory, the running image watched.
    fn fly(
        &mut self,
        label: &str,
        scene: Scene,
        plan: Plan,
        robot: Option<RobotPlan>,
        t0_s: f64,
        stop_after_s: Option<f64>,
    ) -> Result<Scan, AdaptiveError> {
        let err = |source| AdaptiveError::Run {
            label: label.to_string(),
            source,
        };
        let seed = named_rng(self.opts.seed, "adaptive-scan", self.scans).next_u64();
        self.scans += 1;
        self.observer.scan_started(label, &plan, t0_s);
        let mut rig = (self.rigs)(&scene, &plan, robot.as_ref(), seed).map_err(err)?;
        let cfar = cfar_options(self.opts.policy.pfa, &scene, &plan);
        let observer = &mut *self.observer;
        let timeline = &mut self.timeline;
        let mut sink = |im: &FormedImage, pulses: usize, t_s: f64| {
            let t = t0_s + t_s;
            observer.running_image(label, im, pulses, t);
            let cues = cfar_peaks(&im.image, &cfar);
            timeline.push(TimelineEntry {
                scan: label.to_string(),
                t_s: t,
                measures: measure(&im.image, pulses, t),
                cues: cues.len(),
            });
        };
        let products = execute_planned(
            &scene,
            plan,
            robot,
            rig.as_mut(),
            ExecuteOptions {
                seed,
                progress: self.opts.progress,
                live: Some(LiveImage {
                    every: self.opts.policy.live_every.max(1),
                    sink: &mut sink,
                }),
                stop_after_s: stop_after_s.map(|b| b - t0_s),
            },
        )
        .map_err(err)?;
        // A hardware fault keeps what was recorded (execute_planned imaged it) and ends
        // the run; any other fault fails it.
        match &products.acq.ending {
            Ending::Fault(e @ sim_core::RigError::Hardware { .. }) => {
                self.fault = Some(e.to_string());
            }
            Ending::Fault(e) => return Err(err(RunError::Rig(e.clone()))),
            _ => {}
        }
        Ok(Scan {
            label: label.to_string(),
            scene,
            products,
            cues: Vec::new(),
            patch: None,
            combined: None,
        })
    }

    /// Fly `first`'s patch again in the other co-polar channel and give each of its
    /// detections `dets` the polarimetric cue; a pass the planner refuses, or past the
    /// budget, is a `Skip` decision and `None`. `at` follows the arm.
    fn polarimetric_pass(
        &mut self,
        first: &Scan,
        dets: &mut [Detection],
        at: &mut (Plan, Option<RobotPlan>),
    ) -> Result<Option<Scan>, AdaptiveError> {
        use sim_core::Polarisation::{HH, VV};
        let channel = first.scene.polarisation();
        let other = match channel {
            VV => HH,
            HH => VV,
            cross => {
                self.skip(format!(
                    "no co-polar partner for {cross:?}: no polarimetric pass"
                ));
                return Ok(None);
            }
        };
        let scene = first.scene.channel_scene(other);
        let (plan, robot) = match plan_scene_with(&scene, &PlanChecks { objects_lit: false }) {
            Ok(p) => p,
            Err(e) => {
                self.skip(format!("the planner refused the {other:?} pass: {e}"));
                return Ok(None);
            }
        };
        let (transit, short) = self.move_to(at, &plan, robot.as_ref())?;
        if let Some(left) = short {
            self.skip(format!(
                "the budget leaves {left:.1} s for the {other:?} pass; it needs {:.1} s",
                plan.observation_time_s
            ));
            return Ok(None);
        }
        self.clock_s += transit;
        let label = format!("{}-{}", first.label, format!("{other:?}").to_lowercase());
        let pass = self.fly(&label, scene, plan, robot, self.clock_s, None)?;
        let err = |source| AdaptiveError::Run {
            label: label.clone(),
            source,
        };
        for d in dets.iter_mut() {
            let p = Vec3::from(d.p_W_m);
            let (a, b) = (
                peak_rcs(first, &p).map_err(err)?,
                peak_rcs(&pass, &p).map_err(err)?,
            );
            let (hh, vv) = if other == HH { (b, a) } else { (a, b) };
            d.polarimetry = match (hh.1, vv.1) {
                (false, false) => None,
                _ => polarimetric_cue(hh.0, vv.0, &PolarimetricOptions::default()).map(|c| {
                    PolarimetricCue {
                        floor_in: match (hh.1, vv.1) {
                            (false, _) => Some("HH".into()),
                            (_, false) => Some("VV".into()),
                            _ => None,
                        },
                        ..c
                    }
                }),
            };
        }
        let cost = self.cost(&pass.products, transit);
        let t = self.clock_s - transit;
        self.clock_s += cost.observation_s;
        self.decide(Decision {
            t_s: t,
            scan: Some(label.clone()),
            cues: Vec::new(),
            wall: self.policy.wall.clone(),
            action: Action::PolarimetricPass,
            reason: format!(
                "fly {}'s patch again in {other:?} for the HH/VV cue of its {} detection(s)",
                first.label,
                dets.len()
            ),
            plan: Some(PlanSummary::of(&pass.scene, &pass.products.plan)),
            cost: Some(cost),
            outcome: Some(Outcome {
                cues_found: 0,
                wall_found: None,
                confirmed: Vec::new(),
                rejected: Vec::new(),
                detections: dets.to_vec(),
            }),
        });
        *at = (pass.products.plan.clone(), pass.products.robot.clone());
        Ok(Some(Scan {
            patch: first.patch.clone(),
            ..pass
        }))
    }

    /// `local`'s patch imaged from the survey's pulses, its own and `extra` (its repeats)
    /// ([`Scan::combined`]).
    fn combine(
        &self,
        survey: &Scan,
        local: &Scan,
        extra: &[sim_core::PulseRecord],
    ) -> Result<RunProducts, AdaptiveError> {
        let (s, l) = (&survey.products, &local.products);
        let acq = sim_core::Acquisition {
            rig: l.acq.rig.clone(),
            waveform: l.acq.waveform,
            pulses: s
                .acq
                .pulses
                .iter()
                .chain(&l.acq.pulses)
                .chain(extra)
                .cloned()
                .collect(),
            truth: None,
            telemetry: None,
            ending: l.acq.ending.clone(),
        };
        let plan = l.plan.clone();
        image_acquisition(
            &local.scene,
            plan,
            l.robot.clone(),
            acq,
            l.seed,
            self.opts.progress,
        )
        .map_err(|source| AdaptiveError::Run {
            label: format!("{}-combined", local.label),
            source,
        })
    }

    /// Fly `local`'s plan again until every detection `dets` of its patch reaches `goal`
    /// dB of signal to background in the patch's combined image (each pass adds its
    /// pulses: in noise, doubling them gains 3 dB), at most [`MAX_REPEATS`] times; a pass
    /// that gains less than 1 dB ends it (clutter, not noise, limits the patch), as does the
    /// budget. Returns the passes flown (labels "scan-NN-r2", ...).
    fn meet_snr_goal(
        &mut self,
        survey: &Scan,
        local: &mut Scan,
        dets: &mut [Detection],
        at: &mut (Plan, Option<RobotPlan>),
        goal: f64,
    ) -> Result<Vec<Scan>, AdaptiveError> {
        let mut passes: Vec<Scan> = Vec::new();
        let mut extra: Vec<sim_core::PulseRecord> = Vec::new();
        let mut worst = self.measure_snr(local, dets);
        while !dets.is_empty() && worst < goal {
            if passes.len() >= MAX_REPEATS {
                self.skip(format!("{}: {MAX_REPEATS} repeats and the SNR is {worst:.1} dB, below the {goal:.1} dB goal", local.label));
                break;
            }
            let (plan, robot) = (local.products.plan.clone(), local.products.robot.clone());
            let (transit, short) = self.move_to(at, &plan, robot.as_ref())?;
            if let Some(left) = short {
                self.skip(format!(
                    "the budget leaves {left:.1} s for another pass of {}; it needs {:.1} s",
                    local.label, plan.observation_time_s
                ));
                break;
            }
            self.clock_s += transit;
            let label = format!("{}-r{}", local.label, passes.len() + 2);
            let pass = self.fly(&label, local.scene.clone(), plan, robot, self.clock_s, None)?;
            extra.extend(pass.products.acq.pulses.iter().cloned());
            local.combined = Some(self.combine(survey, local, &extra)?);
            let now = self.measure_snr(local, dets);
            let cost = self.cost(&pass.products, transit);
            let t = self.clock_s - transit;
            self.clock_s += cost.observation_s;
            self.decide(Decision {
                t_s: t,
                scan: Some(label),
                cues: Vec::new(),
                wall: self.policy.wall.clone(),
                action: Action::Repeat,
                reason: format!("{}'s weakest detection is {worst:.1} dB above its background, the goal {goal:.1} dB: fly the patch again; now {now:.1} dB", local.label),
                plan: Some(PlanSummary::of(&pass.scene, &pass.products.plan)),
                cost: Some(cost),
                outcome: Some(Outcome { cues_found: 0, wall_found: None, confirmed: Vec::new(), rejected: Vec::new(), detections: dets.to_vec() }),
            });
            *at = (pass.products.plan.clone(), pass.products.robot.clone());
            passes.push(Scan {
                patch: local.patch.clone(),
                ..pass
            });
            if self.fault.is_some() {
                break;
            }
            if now - worst < 1.0 {
                self.skip(format!("{}: the pass raised the SNR by {:.1} dB only: clutter, not noise, limits the patch", local.label, now - worst));
                break;
            }
            worst = now;
        }
        for d in dets.iter_mut() {
            d.snr_goal_met = Some(d.snr_db >= goal);
        }
        Ok(passes)
    }

    /// Each detection's signal to background (dB) in `local`'s combined image: the CFAR
    /// cue nearest it within a resolution cell (−∞ when there is none); the weakest.
    fn measure_snr(&self, local: &Scan, dets: &mut [Detection]) -> f64 {
        let products = local.combined.as_ref().unwrap_or(&local.products);
        let cfar = cfar_options(self.opts.policy.pfa, &local.scene, &products.plan);
        let cues = cfar_peaks(&products.formed.image, &cfar);
        let mut worst = f64::INFINITY;
        for d in dets.iter_mut() {
            d.snr_db = cues
                .iter()
                .filter(|c| dist_yz(&c.p_W_m, &d.p_W_m) <= cfar.resolution_m)
                .map(|c| c.evidence.snr_db)
                .fold(f64::NEG_INFINITY, f64::max);
            worst = worst.min(d.snr_db);
        }
        worst
    }

    /// The move from where the arm is (the end of `at`'s plan) to the start of `plan`
    /// (s), and what the budget leaves after it when that is less than `plan` needs (s).
    fn move_to(
        &self,
        at: &(Plan, Option<RobotPlan>),
        plan: &Plan,
        robot: Option<&RobotPlan>,
    ) -> Result<(f64, Option<f64>), AdaptiveError> {
        let transit = move_between_s((&at.0, at.1.as_ref()), (plan, robot))
            .map_err(|reason| AdaptiveError::Move { reason })?;
        let left = self
            .opts
            .policy
            .budget_s
            .map(|b| b - self.clock_s - transit);
        Ok((transit, left.filter(|l| *l < plan.observation_time_s)))
    }

    /// A `Skip` decision now, for `reason`.
    fn skip(&mut self, reason: String) {
        self.decide(Decision {
            t_s: self.clock_s,
            scan: None,
            cues: Vec::new(),
            wall: self.policy.wall.clone(),
            action: Action::Skip,
            reason,
            plan: None,
            cost: None,
            outcome: None,
        });
    }

    /// The survey imaged again, through the media the policy now knows.
    fn reimage(&self, scan: Scan) -> Result<Scan, AdaptiveError> {
        let scene = self.policy.survey_scene();
        let p = scan.products;
        let products =
            image_acquisition(&scene, p.plan, p.robot, p.acq, p.seed, self.opts.progress).map_err(
                |source| AdaptiveError::Run {
                    label: scan.label.clone(),
                    source,
                },
            )?;
        Ok(Scan {
            scene,
            products,
            ..scan
        })
    }

    fn cost(&self, p: &RunProducts, transit_s: f64) -> Cost {
        let observation_s = match p.acq.ending {
            Ending::Complete => p.plan.observation_time_s,
            _ => p.acq.pulses.last().map_or(0.0, |r| r.t_s),
        };
        Cost {
            transit_s,
            observation_s,
            pulses: p.acq.pulses.len(),
            ended: p
                .acq
                .ending
                .stop_reason()
                .unwrap_or_else(|| "complete".into()),
        }
    }
}

/// The apparent RCS (m²) of `scan`'s image at `p_W` (m): of the metrics' interpolated peak
/// nearest it when that lies within a resolution cell of it (`true`), else of the image's
/// floor there (the metrics' floor below the image's maximum: an upper bound on what is
/// there, `false`).
fn peak_rcs(scan: &Scan, p_W: &Vec3) -> Result<(f64, bool), RunError> {
    let prods = &scan.products;
    let cfg = sim_core::metrics_config(&prods.plan);
    let obj = radar_model::metrics::MetricObject {
        name: "detection".into(),
        reference: radar_model::Reference::Point(*p_W),
    };
    let m = sim_core::image_metrics(&prods.formed, &[obj], &cfg)?;
    let res = prods.plan.cross_range_resolution_m;
    let near = |at: &[f64; 3]| (Vec3::from(*at) - p_W).norm() <= res[0].max(res[1]);
    let rcs =
        |at: &Vec3, v: f64| sim_core::apparent_rcs_m2(&scan.scene, &prods.plan, &prods.acq, at, v);
    match m
        .objects
        .first()
        .and_then(|o| Some((o.peak_m?, o.peak_value?)))
    {
        Some((at, v)) if near(&at) => Ok((rcs(&at.into(), v)?, true)),
        _ => {
            let floor = m.max_value * 10f64.powf(cfg.floor_db / 20.0);
            Ok((rcs(p_W, floor)?, false))
        }
    }
}

/// The rule layer's wall cue on a scan's mean echo, the gate ending two range cells in
/// front of the depth its image is formed at (the objects' faces).
fn survey_wall(scan: &Scan) -> Result<Option<WallCue>, RunError> {
    let (acq, plan) = (&scan.products.acq, &scan.products.plan);
    if acq.pulses.len() < 2 {
        return Ok(None);
    }
    let mean = sim_core::mean_echo(acq.pulses.iter().map(|r| r.echo.as_slice()));
    let gate_end_x_m = image_depth_m(&scan.scene) - 2.0 * plan.range_resolution_m;
    let data = WallData::of_acquisition(acq, &mean, gate_end_x_m);
    wall_cue(
        &data,
        &mut |x| sim_core::mirror_echo(&scan.scene, plan, acq, x),
        &WallOptions::default(),
    )
}

/// The nearest depth `scene` images at (m, world x): the target's x plus its most negative
/// slice offset (never past the target's x), or the near face of its volume.
fn image_depth_m(scene: &Scene) -> f64 {
    let im = &scene.spec.imaging;
    let x = scene.spec.target.center_m[0];
    match (&im.volume, &im.slice_offsets_m) {
        (Some(v), _) => v.center_m.map_or(x, |c| c[0]) - 0.5 * v.size_m[0],
        (None, Some(o)) => x + o.iter().copied().fold(0.0, f64::min),
        (None, None) => x,
    }
}

/// The rule layer's CFAR settings for the images of `plan` of `scene`: the guard and the
/// merge distance a resolution cell (at least a voxel), the training ring two.
fn cfar_options(pfa: f64, scene: &Scene, plan: &Plan) -> CfarOptions {
    let res = plan.cross_range_resolution_m;
    let r = res[0].max(res[1]).max(sim_core::voxel_m(scene, plan));
    CfarOptions {
        pfa,
        resolution_m: r,
        training_m: 2.0 * r,
    }
}

/// The survey cues a local scan confirms: those with a cue of the local image within a
/// resolution cell plus the survey's voxel; each local cue inside the patch grown by that
/// reach is a detection.
fn confirm(
    scan: &LocalScan,
    survey: &[Cue],
    found: &[Cue],
    label: &str,
    products: &RunProducts,
    lp: &Loop<'_, '_>,
) -> Outcome {
    let res = products.plan.cross_range_resolution_m;
    let goal = lp.opts.policy.goal_resolution_m;
    let reach = res[0].max(res[1]) + lp.policy.coarse_voxel_m();
    let (confirmed, rejected): (Vec<usize>, Vec<usize>) = scan.cues.iter().partition(|&&i| {
        found
            .iter()
            .any(|f| dist_yz(&f.p_W_m, &survey[i].p_W_m) <= reach)
    });
    // Within the confirming reach of the patch: the peak of an elongated object (a link)
    // may sit anywhere along it, a little outside the patch its survey cue drew.
    let detections = found
        .iter()
        .filter(|c| scan.contains_within(c.p_W_m[1], c.p_W_m[2], reach))
        .map(|c| Detection {
            scan: label.to_string(),
            p_W_m: c.p_W_m,
            snr_db: c.evidence.snr_db,
            resolution_m: res,
            goal_met: goal.is_none_or(|g| res[0].max(res[1]) <= g * (1.0 + 1e-9)),
            polarimetry: None,
            snr_goal_met: None,
        })
        .collect();
    Outcome {
        cues_found: found.len(),
        wall_found: None,
        confirmed,
        rejected,
        detections,
    }
}

/// One object of the scene (where the scene lists them: the twin's truth) in the final
/// image whose patch holds it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectResult {
    /// The object.
    pub name: String,
    /// The scan whose image holds it.
    pub scan: String,
    /// Refined peak (m).
    pub peak_m: Option<[f64; 3]>,
    /// Distance from the peak to the object's reference (m).
    pub position_error_m: Option<f64>,
    /// Peak magnitude (image units).
    pub peak_value: Option<f64>,
    /// The peak's apparent radar cross-section (m², [`sim_core::apparent_rcs_m2`]):
    /// comparable between scans sampled differently.
    pub apparent_rcs_m2: Option<f64>,
}

/// Each metric object of the scene in the first local scan whose patch holds its
/// reference, with its metrics in that scan's combined image ([`Scan::combined`]) and the
/// apparent RCS of its peak there.
pub fn final_objects(run: &AdaptiveRun) -> Result<Vec<ObjectResult>, RunError> {
    let mut out = Vec::new();
    let Some(first) = run.locals.first() else {
        return Ok(out);
    };
    for (p, name) in first.products.object_markers() {
        let holds = |s: &&Scan| s.patch.as_ref().is_some_and(|c| c.contains(p.y, p.z));
        let Some(scan) = run.locals.iter().find(holds) else {
            continue;
        };
        let products = scan.combined.as_ref().unwrap_or(&scan.products);
        let Some(m) = products.metrics.objects.iter().find(|m| m.name == name) else {
            continue;
        };
        let rcs = match (m.peak_m, m.peak_value) {
            (Some(at), Some(v)) => Some(sim_core::apparent_rcs_m2(
                &scan.scene,
                &products.plan,
                &products.acq,
                &at.into(),
                v,
            )?),
            _ => None,
        };
        out.push(ObjectResult {
            name,
            scan: scan.label.clone(),
            peak_m: m.peak_m,
            position_error_m: m.position_error_m,
            peak_value: m.peak_value,
            apparent_rcs_m2: rcs,
        });
    }
    Ok(out)
}
