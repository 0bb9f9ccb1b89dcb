//! Stepper-motor joint drives: step pulses in, rotor angle out, through the torque law.
//!
//! # Model (two-phase hybrid stepper, current-controlled microstepping driver)
//! The driver turns the step count `n` into the commanded electrical rotor angle
//! `θ_cmd = n · 2π / (S m)` (rad at the rotor), `S` full steps per revolution, `m`
//! microsteps per full step. The rotor (angle `θ`, rad) feels
//!
//! ```text
//! T = −T_po(ω) sin(N_r (θ − θ_cmd)) − T_d sin(4 N_r θ) − b ω + τ_load / G      (N·m)
//! J_r θ̈ = T − (J_load / G²) θ̈     ⇒   (J_r + J_load/G²) θ̈ = T
//! ```
//!
//! with `N_r = S / 4` rotor teeth (50 for a 1.8° motor), `T_po(ω) = T_h / (1 + |ω|/ω_c)`
//! the pull-out torque falling from the holding torque `T_h` above the corner speed `ω_c`,
//! detent torque `T_d`, viscous damping `b`, and the joint-side load torque and inertia
//! reflected through the gear ratio `G` (rotor turns per joint turn). Nothing else is
//! assumed: lag under load (`sin(N_r Δθ) = τ/(G T_po)`), overshoot and ringing at the
//! natural frequency `sqrt(N_r T_h / J)`, and *missed steps* — when the load exceeds the
//! pull-out torque the rotor slips to the next stable equilibrium, 4 full steps away —
//! come out of integrating this law (semi-implicit Euler with sub-steps of at most 20 µs,
//! well below the natural period).

use std::f64::consts::TAU;

pub use sim_core::drives::StepperSpec;

/// One drive in operation.
#[derive(Debug, Clone)]
pub struct Stepper {
    spec: StepperSpec,
    /// Steps commanded so far (microsteps).
    steps: i64,
    /// Rotor angle θ (rad) and speed ω (rad/s).
    theta: f64,
    omega: f64,
}

impl Stepper {
    /// A drive at rest with the joint at `q0_rad`; the step counter starts at the nearest
    /// step.
    pub fn new(spec: StepperSpec, q0_rad: f64) -> Self {
        let steps = (q0_rad / spec.step_angle_joint_rad()).round() as i64;
        let theta = steps as f64 * TAU / f64::from(spec.full_steps_per_rev * spec.microsteps);
        Self {
            spec,
            steps,
            theta,
            omega: 0.0,
        }
    }

    /// The settings.
    pub fn spec(&self) -> &StepperSpec {
        &self.spec
    }

    /// Steps commanded so far.
    pub fn steps(&self) -> i64 {
        self.steps
    }

    /// Issue step pulses: `+1` or `−1` per pulse, any number at once.
    pub fn pulse(&mut self, n: i64) {
        self.steps += n;
    }

    /// Pulse toward the joint angle `q_cmd_rad`, at most `max_steps` pulses.
    pub fn pulse_toward(&mut self, q_cmd_rad: f64, max_steps: i64) -> i64 {
        let target = (q_cmd_rad / self.spec.step_angle_joint_rad()).round() as i64;
        let n = (target - self.steps).clamp(-max_steps, max_steps);
        self.steps += n;
        n
    }

    /// Joint angle q = θ / G (rad).
    pub fn joint_angle_rad(&self) -> f64 {
        self.theta / self.spec.gear_ratio
    }

    /// Joint speed (rad/s).
    pub fn joint_speed_radps(&self) -> f64 {
        self.omega / self.spec.gear_ratio
    }

    /// Joint angle the step count asks for (rad).
    pub fn commanded_joint_angle_rad(&self) -> f64 {
        self.steps as f64 * self.spec.step_angle_joint_rad()
    }

    /// Motor torque at the present state (N·m, at the rotor), without the load.
    pub fn motor_torque_nm(&self) -> f64 {
        self.motor_torque_at(self.theta, self.omega)
    }

    /// Motor torque (N·m, at the rotor) for rotor angle θ (rad) and speed ω (rad/s) with the
    /// present step count.
    fn motor_torque_at(&self, theta: f64, omega: f64) -> f64 {
        let s = &self.spec;
        let nr = s.rotor_teeth();
        let cmd = self.steps as f64 * TAU / f64::from(s.full_steps_per_rev * s.microsteps);
        -s.pull_out_torque_nm(omega) * (nr * (theta - cmd)).sin()
            - s.detent_torque_nm * (4.0 * nr * theta).sin()
            - s.damping_nms * omega
    }

    /// The torque the drive applies to its joint (N·m) when the joint, simulated elsewhere
    /// (the rapier arm), is at `q_rad` moving at `qdot_radps`: `G · T(G q, G q̇)`. The
    /// drive's own rotor state follows the joint. The rotor inertia belongs on the joint as
    /// armature `J_r G²` ([`StepperSpec::armature_kgm2`]).
    pub fn joint_torque_nm(&mut self, q_rad: f64, qdot_radps: f64) -> f64 {
        let g = self.spec.gear_ratio;
        self.theta = g * q_rad;
        self.omega = g * qdot_radps;
        g * self.motor_torque_at(self.theta, self.omega)
    }

    /// The drive for a joint simulated elsewhere (the rapier arm) at `q_rad`, `qdot_radps`:
    /// the torque law `G · T(G q, G q̇)` split for a stable step. Inside the stable half of
    /// the electrical cycle (|e| < π/2, e = N_r (G q − θ_cmd) wrapped to ±π) the sin law is
    /// handed to rapier as an implicit spring linearised at the present angle: stiffness
    /// `k = G² N_r T_po cos e`, target `q_t = q − tan(e)/(N_r G)`, so `k (q_t − q)` is the
    /// true torque now; beyond it (the rotor is slipping) the torque is explicit. Viscous
    /// damping `b G²` is implicit, detent explicit. The rotor inertia belongs on the joint as
    /// armature `J_r G²` ([`StepperSpec::armature_kgm2`]).
    pub fn drive(&mut self, q_rad: f64, qdot_radps: f64) -> crate::arm::JointDrive {
        let s = self.spec;
        let g = s.gear_ratio;
        let nr = s.rotor_teeth();
        self.theta = g * q_rad;
        self.omega = g * qdot_radps;
        let cmd = self.steps as f64 * TAU / f64::from(s.full_steps_per_rev * s.microsteps);
        let e =
            (nr * (self.theta - cmd) + std::f64::consts::PI).rem_euclid(TAU) - std::f64::consts::PI;
        let t_po = s.pull_out_torque_nm(self.omega);
        let detent = -g * s.detent_torque_nm * (4.0 * nr * self.theta).sin();
        let damping = s.damping_nms * g * g;
        let (sin_e, cos_e) = e.sin_cos();
        if e.abs() < 0.5 * std::f64::consts::PI {
            crate::arm::JointDrive {
                stiffness_nm_per_rad: g * g * nr * t_po * cos_e,
                target_q_rad: q_rad - sin_e / cos_e / (nr * g),
                damping_nms: damping,
                target_qdot_radps: 0.0,
                torque_nm: detent,
            }
        } else {
            crate::arm::JointDrive {
                stiffness_nm_per_rad: 0.0,
                target_q_rad: q_rad,
                damping_nms: damping,
                target_qdot_radps: 0.0,
                torque_nm: detent - g * t_po * sin_e,
            }
        }
    }

    /// Advance `dt_s` (s) with a joint-side load torque `tau_load_nm` (N·m, positive
    /// along +q) and load inertia `j_load_kgm2` (kg·m², about the joint axis). Returns the
    /// torque the drive applies to the joint (N·m), averaged over the interval.
    pub fn advance(&mut self, dt_s: f64, tau_load_nm: f64, j_load_kgm2: f64) -> f64 {
        let g = self.spec.gear_ratio;
        let j = self.spec.rotor_inertia_kgm2 + j_load_kgm2 / (g * g);
        let n = (dt_s / 20e-6).ceil().max(1.0) as usize;
        let h = dt_s / n as f64;
        let mut applied = 0.0;
        for _ in 0..n {
            let tm = self.motor_torque_nm();
            applied += tm * g;
            self.omega += h * (tm + tau_load_nm / g) / j;
            self.theta += h * self.omega;
        }
        applied / n as f64
    }

    /// True if the state is finite.
    pub fn is_finite(&self) -> bool {
        self.theta.is_finite() && self.omega.is_finite()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn nema17() -> StepperSpec {
        StepperSpec {
            full_steps_per_rev: 200,
            microsteps: 8,
            gear_ratio: 30.0,
            holding_torque_nm: 0.5,
            corner_speed_radps: 60.0,
            detent_torque_nm: 0.02,
            rotor_inertia_kgm2: 8e-6,
            damping_nms: 2e-4,
        }
    }

    #[test]
    fn static_lag_follows_the_torque_law() {
        // Holding a joint load τ: sin(N_r Δθ) = τ / (G T_h) at the rotor (detent aside).
        let mut spec = nema17();
        spec.detent_torque_nm = 0.0;
        let mut m = Stepper::new(spec, 0.0);
        let tau = -0.5 * spec.gear_ratio * spec.holding_torque_nm; // half the pull-out
        // Damping ratio b / (2 J ω_n) ≈ 0.003: ringing decays as exp(-ζ ω_n t); 12 s is
        // about 20 time constants.
        for _ in 0..12_000 {
            m.advance(1e-3, tau, 0.05);
        }
        let lag_rotor = m.joint_angle_rad() * spec.gear_ratio;
        let want = -(0.5f64).asin() / spec.rotor_teeth();
        assert!(
            (lag_rotor / want - 1.0).abs() < 1e-3,
            "{lag_rotor} vs {want}"
        );
    }
}
