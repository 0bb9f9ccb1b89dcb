//! The settings a Monte-Carlo study may vary, and how a run's values enter a scene.
//!
//! A setting is named by its dotted path in the scene file (`sensors.imu.rate_hz`). A run's
//! scene is the study's scene text with each varied key set to the run's value: the text
//! is parsed into a TOML table, the key is set (missing tables are created), and the
//! result goes back through [`Scene::parse`], so a run's scene is validated exactly like a
//! scene file (a negative noise density is refused in the same words).

use sim_core::sensors::imu::ImuSpec;
use sim_core::{BUILTIN_R17_URDF, Scene};
use sim_physics::TwinSpec;
use std::path::Path;

/// One setting a study can vary.
#[derive(Debug, Clone, PartialEq)]
pub struct VaryKey {
    /// Dotted path in the scene file.
    pub key: &'static str,
    /// The value a scene gets when it does not set the key (in `unit`).
    pub default: f64,
    /// SI unit of the value ("1" for dimensionless).
    pub unit: &'static str,
}

/// Why a run's settings could not be applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KeyError {
    /// The key is not one a study can vary.
    #[error("{key}: not a setting a study can vary (see `twin mc SCENE --list-keys`)")]
    Unknown {
        /// The key.
        key: String,
    },
    /// The scene text is not a TOML table.
    #[error("the scene is not valid TOML: {reason}")]
    Toml {
        /// Why.
        reason: String,
    },
    /// The key's path runs through a value that is not a table.
    #[error("{key} = {value}: `{at}` in the scene is not a table")]
    NotATable {
        /// The key.
        key: String,
        /// The value.
        value: f64,
        /// The part of the path that is not a table.
        at: String,
    },
    /// The scene with the value set fails validation.
    #[error("{key} = {value}: {reason}")]
    Invalid {
        /// The key.
        key: String,
        /// The value.
        value: f64,
        /// The scene loader's reason.
        reason: String,
    },
}

/// Every setting a study can vary, with its default and unit, in a fixed order.
///
/// The defaults are read from the models themselves: the ADIS16448-class IMU
/// ([`ImuSpec::adis16448`]) and the twin's R17 defaults ([`TwinSpec::r17_defaults`] on the
/// built-in URDF).
pub fn vary_keys() -> Vec<VaryKey> {
    let imu = ImuSpec::adis16448();
    let twin = planner::Robot::from_urdf_str(BUILTIN_R17_URDF)
        .ok()
        .map(|r| TwinSpec::r17_defaults(&r, imu.clone()));
    let enc = twin.as_ref().and_then(|t| t.encoders.first().copied());
    let tw = |f: fn(&TwinSpec) -> f64| twin.as_ref().map_or(f64::NAN, f);
    let (g, a) = (&imu.gyro, &imu.accel);
    let k = |key, default, unit| VaryKey { key, default, unit };
    vec![
        k("sensors.imu.rate_hz", imu.rate_hz, "Hz"),
        k(
            "sensors.imu.gyro_noise_density_radps_rthz",
            g.noise_density,
            "rad/s/sqrt(Hz)",
        ),
        k(
            "sensors.imu.gyro_bias_random_walk_radps2_rthz",
            g.bias_random_walk,
            "rad/s^2/sqrt(Hz)",
        ),
        k(
            "sensors.imu.gyro_bias_instability_radps",
            g.bias_instability,
            "rad/s",
        ),
        k(
            "sensors.imu.gyro_bias_correlation_time_s",
            g.bias_correlation_time_s,
            "s",
        ),
        k(
            "sensors.imu.gyro_turn_on_bias_radps",
            g.turn_on_bias_sigma,
            "rad/s",
        ),
        k("sensors.imu.gyro_scale_factor", g.scale_factor, "1"),
        k(
            "sensors.imu.accel_noise_density_mps2_rthz",
            a.noise_density,
            "m/s^2/sqrt(Hz)",
        ),
        k(
            "sensors.imu.accel_bias_random_walk_mps3_rthz",
            a.bias_random_walk,
            "m/s^3/sqrt(Hz)",
        ),
        k(
            "sensors.imu.accel_bias_instability_mps2",
            a.bias_instability,
            "m/s^2",
        ),
        k(
            "sensors.imu.accel_bias_correlation_time_s",
            a.bias_correlation_time_s,
            "s",
        ),
        k(
            "sensors.imu.accel_turn_on_bias_mps2",
            a.turn_on_bias_sigma,
            "m/s^2",
        ),
        k("sensors.imu.accel_scale_factor", a.scale_factor, "1"),
        k(
            "sensors.encoders.counts_per_rev",
            enc.map_or(f64::NAN, |e| e.counts_per_rev),
            "1/rev",
        ),
        k(
            "sensors.encoders.noise_counts",
            enc.map_or(f64::NAN, |e| e.noise_counts),
            "counts",
        ),
        k(
            "sensors.encoders.latency_s",
            enc.map_or(f64::NAN, |e| e.latency_s),
            "s",
        ),
        k("sensors.encoders.rate_hz", tw(|t| t.encoder_hz), "Hz"),
        k("twin.physics_hz", tw(|t| t.physics_hz), "Hz"),
        k("twin.trigger_jitter_s", tw(|t| t.trigger_jitter_s), "s"),
        k("twin.settle_s", tw(|t| t.settle_s), "s"),
        k(
            "twin.link_length_error_sigma_m",
            tw(|t| t.link_length_error_sigma_m),
            "m",
        ),
        k("twin.payload_kg", tw(|t| t.payload_kg), "kg"),
        k(
            "twin.backlash_rad",
            sim_physics::twin::R17_BACKLASH_RAD,
            "rad",
        ),
        k("twin.transmission_stiffness_scale", 1.0, "1"),
        k("errors.phase_center_sigma_m", 0.0, "m"),
    ]
}

/// The entry of `key`, if a study can vary it.
pub fn find_key(key: &str) -> Option<VaryKey> {
    vary_keys().into_iter().find(|k| k.key == key)
}

/// The scene text with each `(key, value)` set.
pub fn override_text(text: &str, settings: &[(String, f64)]) -> Result<String, KeyError> {
    let mut doc: toml::Table = text.parse().map_err(|e: toml::de::Error| KeyError::Toml {
        reason: e.message().to_string(),
    })?;
    for (key, value) in settings {
        if find_key(key).is_none() {
            return Err(KeyError::Unknown { key: key.clone() });
        }
        let parts: Vec<&str> = key.split('.').collect();
        let Some((last, tables)) = parts.split_last() else {
            return Err(KeyError::Unknown { key: key.clone() });
        };
        let mut t = &mut doc;
        for (i, p) in tables.iter().enumerate() {
            let entry = t
                .entry((*p).to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            t = entry.as_table_mut().ok_or_else(|| KeyError::NotATable {
                key: key.clone(),
                value: *value,
                at: parts[..=i].join("."),
            })?;
        }
        t.insert((*last).to_string(), toml::Value::Float(*value));
    }
    toml::to_string(&doc).map_err(|e| KeyError::Toml {
        reason: e.to_string(),
    })
}

/// The scene of `path` (text `text`) with each `(key, value)` set, validated by the scene
/// loader. An error names the key and the value, and the loader's reason.
pub fn override_scene(
    path: &Path,
    text: &str,
    settings: &[(String, f64)],
) -> Result<Scene, KeyError> {
    let new = override_text(text, settings)?;
    Scene::parse(path, &new).map_err(|e| {
        // Name the offending setting: the loader's key when it is one of ours.
        let (key, value) = settings
            .iter()
            .find(|(k, _)| e.key.as_deref() == Some(k.as_str()))
            .or_else(|| settings.first())
            .map_or((String::new(), f64::NAN), |(k, v)| (k.clone(), *v));
        KeyError::Invalid {
            key,
            value,
            reason: match &e.key {
                Some(k) => format!("{k}: {}", e.reason),
                None => e.reason.clone(),
            },
        }
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    const SCENE: &str = include_str!("../../../scenes/suitcase.toml");

    #[test]
    fn every_key_has_a_finite_default_and_a_unit() {
        let keys = vary_keys();
        assert!(keys.len() >= 20);
        for k in &keys {
            assert!(k.default.is_finite(), "{}", k.key);
            assert!(!k.unit.is_empty(), "{}", k.key);
        }
    }

    #[test]
    fn defaults_match_the_models() {
        let r = planner::Robot::from_urdf_str(BUILTIN_R17_URDF).unwrap();
        let t = TwinSpec::r17_defaults(&r, ImuSpec::adis16448());
        let d = |k: &str| find_key(k).unwrap().default;
        assert_eq!(d("twin.trigger_jitter_s"), t.trigger_jitter_s);
        assert_eq!(d("sensors.encoders.counts_per_rev"), 40_000.0);
        assert_eq!(
            d("sensors.imu.accel_noise_density_mps2_rthz"),
            ImuSpec::adis16448().accel.noise_density
        );
    }

    #[test]
    fn an_override_reaches_the_scene_and_creates_missing_tables() {
        let p = Path::new("suitcase.toml");
        let s = override_scene(
            p,
            SCENE,
            &[
                ("sensors.imu.rate_hz".into(), 400.0),
                ("twin.payload_kg".into(), 0.5),
                ("errors.phase_center_sigma_m".into(), 1e-3),
            ],
        )
        .unwrap();
        assert_eq!(s.imu_spec().unwrap().rate_hz, 400.0);
        assert_eq!(s.spec.twin.as_ref().unwrap().payload_kg, Some(0.5));
        assert_eq!(
            s.spec.errors.as_ref().unwrap().phase_center_sigma_m,
            Some(1e-3)
        );
        // Everything else is as loaded from the file.
        let base = Scene::parse(p, SCENE).unwrap();
        assert_eq!(base.spec.radar, s.spec.radar);
        assert_eq!(base.objects, s.objects);
    }

    /// Studies plan once ([`crate::Study::prepare`]): no key may reach what the
    /// planner, the robot check or the imager read.
    #[test]
    fn no_key_changes_what_the_plan_reads() {
        let p = Path::new("suitcase.toml");
        // Two-mass drive trains, so that their keys apply too.
        let scene = format!("{SCENE}\n[twin]\nsolver = \"reduced\"\ntransmission = \"two-mass\"\n");
        let base = Scene::parse(p, &scene).unwrap();
        let all: Vec<(String, f64)> = vary_keys()
            .iter()
            .map(|k| (k.key.to_string(), k.default * 1.5 + 1e-3))
            .collect();
        let s = override_scene(p, &scene, &all).unwrap();
        let (a, b) = (&base.spec, &s.spec);
        assert_eq!(a.radar, b.radar);
        assert_eq!(a.acquisition, b.acquisition);
        assert_eq!(a.target, b.target);
        assert_eq!(a.objects, b.objects);
        assert_eq!(a.imaging, b.imaging);
        assert_eq!(a.robot, b.robot);
        assert_eq!(a.obstacles, b.obstacles);
        assert_ne!(a.twin, b.twin);
        assert_ne!(a.sensors, b.sensors);
    }

    #[test]
    fn a_bad_value_names_key_and_value() {
        let e = override_scene(
            Path::new("s.toml"),
            SCENE,
            &[("sensors.encoders.noise_counts".into(), -1.0)],
        )
        .unwrap_err();
        let m = e.to_string();
        assert!(m.contains("sensors.encoders.noise_counts = -1"), "{m}");
        assert!(m.contains(">= 0"), "{m}");
        let e = override_text(SCENE, &[("radar.snr_db".into(), 3.0)]).unwrap_err();
        assert!(matches!(e, KeyError::Unknown { .. }), "{e}");
    }
}
