//! Pins the reflection of dielectric box faces: at oblique incidence each polarisation of the
//! plane of incidence reflects by its own lossy Fresnel coefficient (Born & Wolf §1.5.2,
//! written out here), TM vanishes at Brewster's angle, and metal faces reflect both
//! polarisations alike (the image dipole), against which the dielectric's echo is measured;
//! and a metal plate's echo follows its physical optics: a small plate in the far field
//! returns `σ = 4πA²/λ²` across the band (by the default edge waves and by the smooth law,
//! within its stated shortfall), and by the edge waves a plate at any size and angle
//! follows its physical-optics integral (quadrature written out here) over the band.
#![allow(clippy::unwrap_used, clippy::expect_used, non_snake_case)]

mod common;

use common::fresnel;

use nalgebra::UnitQuaternion;
use radar_model::{
    Antenna, BoxMaterial, Complex64, EchoModel, HornPattern, RadarScene, Scatterer, Vec3, Waveform,
};
use rand_chacha::ChaCha20Rng;
use rand_core::SeedableRng;

/// The echo of a block whose front face (normal −x) is at x = 1 m, seen by a Tx at
/// (0, −tan θ, 0) and an Rx at (0, +tan θ, 0), both aimed at the specular point (1, 0, 0),
/// with E along `e_A` in each antenna's frame (z: TE, across the plane of incidence;
/// y: TM, in it).
fn echo(material: BoxMaterial, theta: f64, e_A: Vec3) -> Vec<Complex64> {
    let p = HornPattern::gaussian(20f64.to_radians(), 20f64.to_radians());
    let m = EchoModel {
        waveform: Waveform::new(8e9, 4e9, 32).unwrap(),
        tx_pattern: p,
        rx_pattern: p,
        scene: RadarScene {
            objects: vec![Scatterer::Box {
                name: "block".into(),
                center_W: Vec3::new(2.0, 0.0, 0.0),
                size_m: Vec3::new(2.0, 10.0, 10.0),
                material,
            }],
            ..Default::default()
        },
        noise: None,
        receiver: Default::default(),
    };
    let spec = Vec3::new(1.0, 0.0, 0.0);
    let antenna = |y: f64| {
        let p_WA = Vec3::new(0.0, y, 0.0);
        Antenna {
            p_WA,
            R_WA: UnitQuaternion::rotation_between(&Vec3::x(), &(spec - p_WA)).unwrap(),
            e_A,
        }
    };
    let mut rng = ChaCha20Rng::seed_from_u64(0);
    m.echo(&antenna(-theta.tan()), &antenna(theta.tan()), &mut rng)
        .unwrap()
        .iter()
        .map(|z| Complex64::new(f64::from(z.re), f64::from(z.im)))
        .collect()
}

#[test]
fn oblique_faces_reflect_each_polarisation_by_its_fresnel_coefficient() {
    let (eps, tan_d) = (4.0, 0.02);
    let n = Complex64::new(eps, -eps * tan_d).sqrt();
    let dielectric = BoxMaterial::Dielectric {
        permittivity: eps,
        loss_tangent: tan_d,
        wall_thickness_m: None,
    };
    let brewster = 2f64.atan();
    for theta in [
        10f64.to_radians(),
        40f64.to_radians(),
        brewster,
        75f64.to_radians(),
    ] {
        // Metal: the image dipole's field is the same for E across and in the plane of
        // incidence (e_r·e_t − 2(n·e_t)(n·e_r) = 1 for both; e_r·e_t alone would give
        // cos 2θ for TM), and the horns' patterns are round, so the two echoes are equal.
        let (m_te, m_tm) = (
            echo(BoxMaterial::Metal, theta, Vec3::z()),
            echo(BoxMaterial::Metal, theta, Vec3::y()),
        );
        let peak = m_te.iter().fold(0.0f64, |a, z| a.max(z.norm()));
        for (a, b) in m_te.iter().zip(&m_tm) {
            assert!((a - b).norm() < 1e-6 * peak, "metal TE {a} vs TM {b}");
        }
        let (r_te, r_tm) = fresnel(n, theta);
        for (e_A, want) in [(Vec3::z(), -r_te), (Vec3::y(), r_tm)] {
            // The metal face's echo is −1 times the image dipole's in both polarisations, so
            // the ratio is the dielectric's coefficient in the radar's frame: −r_TE for TE,
            // +r_TM for TM (Born & Wolf's TM sign is that of the in-plane vectors, which the
            // reflection turns round).
            let d = echo(dielectric, theta, e_A);
            let m = echo(BoxMaterial::Metal, theta, e_A);
            let peak = m.iter().fold(0.0f64, |a, z| a.max(z.norm()));
            for (a, b) in d.iter().zip(&m) {
                assert!(
                    (a - b * want).norm() < 1e-5 * peak,
                    "θ {:.1}° e {e_A:?}: {} vs {}",
                    theta.to_degrees(),
                    a / b,
                    want
                );
            }
        }
    }
    // At Brewster's angle the lossless face returns no TM at all (TE: −r_TE = 0.6).
    let lossless = BoxMaterial::Dielectric {
        permittivity: eps,
        loss_tangent: 0.0,
        wall_thickness_m: None,
    };
    let tm = echo(lossless, brewster, Vec3::y());
    let te = echo(lossless, brewster, Vec3::z());
    let peak = te.iter().fold(0.0f64, |a, z| a.max(z.norm()));
    assert!(tm.iter().all(|z| z.norm() < 1e-6 * peak), "{tm:?}");
}

// A 3 cm square metal plate at R = 1.5 m facing the radar: its far field starts at
// 2D²/λ = 0.09 m, and its Fresnel radius √(λR/2) = 0.168 m at 8 GHz is 5.6 times its side,
// so physical optics gives σ = 4πA²/λ² (Knott et al. 1993, Table 6.1; 7.25e-3 m² at 8 GHz;
// the exact paraxial factor, `face_factor`, is within 1e-4 of A/F² here). Against a point
// scatterer of that σ at the plate's face, the echo ratio at each frequency is then
// √(σ(f)/σ(f_c)) = f/f_c. The model's smooth law falls short of A/F² by its (a/F)² term,
// π(a/F)²/12 per axis: 1.05 % at 10 GHz, 0.63 % at 6 GHz (2.1 %, 1.3 % in amplitude). The
// law before (the nearer edge's half plane, (1 + erf(e/F))/2 per axis) put this plate 19.5 dB
// high.
#[test]
fn a_small_plate_returns_its_physical_optics_rcs_across_the_band() {
    let (side, range) = (0.03, 1.5);
    let plate = Scatterer::Box {
        name: "plate".into(),
        center_W: Vec3::new(range + 0.001, 0.0, 0.0),
        size_m: Vec3::new(0.002, side, side),
        material: BoxMaterial::Metal,
    };
    let lambda_c = radar_model::SPEED_OF_LIGHT_MPS / 8e9;
    let sigma_c = 4.0 * std::f64::consts::PI * (side * side).powi(2) / (lambda_c * lambda_c);
    assert!((sigma_c - 7.248e-3).abs() < 1e-6, "{sigma_c}");
    let point = Scatterer::Point {
        name: "point".into(),
        p_W: Vec3::new(range, 0.0, 0.0),
        rcs_m2: sigma_c,
    };
    let (w, e_point) = common::monostatic(vec![point], vec![], 32);
    // The default face law, its waves (the exact paraxial plate, each wave at its delay).
    let (_, e_waves) = common::monostatic(vec![plate.clone()], vec![], 32);
    let waves_off = e_waves
        .iter()
        .zip(&e_point)
        .enumerate()
        .map(|(k, (a, b))| {
            (a.norm() / b.norm() / (w.frequency_hz(k) / w.center_frequency_hz()) - 1.0).abs()
        })
        .fold(0.0f64, f64::max);
    eprintln!(
        "small plate's waves against σ = 4πA²/λ²: {:.3} % at worst",
        waves_off * 100.0
    );
    // Measured 0.005 %: the exact paraxial plate is within 1e-4 of A/F² here (above).
    assert!(waves_off < 6e-5, "{waves_off}");
    let smooth = RadarScene {
        objects: vec![plate],
        faces: radar_model::FaceOptics::Smooth,
        ..Default::default()
    };
    let (_, e_plate) = common::monostatic_in(smooth, common::pattern(), 32);
    let (mut worst, mut off_po): (f64, f64) = (0.0, 0.0);
    for (k, (a, b)) in e_plate.iter().zip(&e_point).enumerate() {
        let f = w.frequency_hz(k);
        let ratio = a.norm() / b.norm() / (f / w.center_frequency_hz());
        let fresnel = (radar_model::SPEED_OF_LIGHT_MPS / f * range / 2.0).sqrt();
        let shortfall = std::f64::consts::PI * (side / fresnel).powi(2) / 12.0;
        let want = (1.0 - shortfall).powi(2);
        worst = worst.max((ratio / want - 1.0).abs());
        off_po = off_po.max((ratio - 1.0).abs());
    }
    // Against physical optics itself: the law's shortfall, 2.1 % at 10 GHz at most.
    eprintln!(
        "small plate against σ = 4πA²/λ²: {:.2} % at worst",
        off_po * 100.0
    );
    assert!(off_po < 0.025, "{off_po}");
    // The face's law is a power law in f about f_c, the shortfall's curvature over ±25 % of
    // the band left out: 0.069 % at worst (measured; 0.006 dB).
    eprintln!(
        "small plate against the law's own shortfall: {:.3} % at worst",
        worst * 100.0
    );
    assert!(worst < 0.000_85, "{worst}");
}

/// A horn whose beam (120°) hardly changes over the plates below (2 % at 11° off
/// boresight), so that what is compared is the plates' physical optics, not the beam's.
fn wide() -> radar_model::HornPattern {
    radar_model::HornPattern::gaussian(120f64.to_radians(), 120f64.to_radians())
}

/// The echo of a metal `plate` (a thin box whose front face, normal −x, is at x = `range`)
/// for the monostatic antenna of [`common::monostatic`] with the face law `faces`, over the
/// echo of the infinite plane there (a 3 m plate: its edges lie where the beam has no
/// gain), per frequency: the plate's factor on the image source.
fn plate_factor(
    center: Vec3,
    size: [f64; 2],
    faces: radar_model::FaceOptics,
    pattern: radar_model::HornPattern,
) -> Vec<Complex64> {
    let plate = |c: Vec3, s: [f64; 2]| Scatterer::Box {
        name: "plate".into(),
        center_W: c + Vec3::new(1e-5, 0.0, 0.0),
        size_m: Vec3::new(2e-5, s[0], s[1]),
        material: BoxMaterial::Metal,
    };
    let echo = |o: Scatterer, faces: radar_model::FaceOptics| {
        common::monostatic_in(
            RadarScene {
                objects: vec![o],
                faces,
                ..Default::default()
            },
            pattern,
            32,
        )
        .1
    };
    // The infinite plane: a 3 m plate's one specular return by the smooth law (1 to
    // rounding), none of its edges' waves.
    let image = echo(
        plate(Vec3::new(center.x, 0.0, 0.0), [3.0, 3.0]),
        radar_model::FaceOptics::Smooth,
    );
    echo(plate(center, size), faces)
        .iter()
        .zip(&image)
        .map(|(a, b)| a / b)
        .collect()
}

/// The physical-optics integral of the same plate, per frequency of `w`, over the infinite
/// plane's: `∫ G(r̂) (n̂·r̂) e^{−2jkr} / r² dA` over the face (midpoints of a 0.25 mm grid;
/// `G` the two-way gain, the horn's power pattern for one antenna as Tx and Rx), over the
/// plane's stationary-phase value at range `R` on boresight, `π e^{−2jkR} / (jkR)`
/// (Knott, Shaeffer & Tuley §6.2; its next term is 1/(2kR) ≈ 3e-3 of it at 0.5 m, 8 GHz).
fn plate_po(
    center: Vec3,
    size: [f64; 2],
    w: &Waveform,
    pattern: radar_model::HornPattern,
) -> Vec<Complex64> {
    let h = 0.000_25;
    let (ny, nz) = (
        (size[0] / h).round() as usize,
        (size[1] / h).round() as usize,
    );
    let x = center.x;
    let mut points = Vec::with_capacity(ny * nz);
    for i in 0..ny {
        for j in 0..nz {
            let y = center.y - 0.5 * size[0] + (i as f64 + 0.5) * h;
            let z = center.z - 0.5 * size[1] + (j as f64 + 0.5) * h;
            let r = Vec3::new(x, y, z);
            let rn = r.norm();
            // Two-way gain, obliquity n̂·r̂, the two legs' 1/r.
            let gain = pattern.gain(&(r / rn)) / pattern.gain(&Vec3::x());
            let weight = gain * (x / rn) / (rn * rn) * h * h;
            points.push((rn, weight));
        }
    }
    (0..w.samples)
        .map(|n| {
            let k = std::f64::consts::TAU * w.frequency_hz(n) / radar_model::SPEED_OF_LIGHT_MPS;
            let sum: Complex64 = points
                .iter()
                .map(|(r, g)| Complex64::from_polar(*g, -2.0 * k * r))
                .sum();
            let plane = Complex64::from_polar(std::f64::consts::PI / (k * x), -2.0 * k * x)
                / Complex64::new(0.0, 1.0);
            sum / plane
        })
        .collect()
}

// A metal plate's echo against its physical-optics integral over the band, as factors on
// the image source's, in four geometries: a 3 cm plate at 1.5 m on boresight (far zone, σ =
// 4πA²/λ²), a 20 x 10 cm plate at 0.5 m (about 2 x 1 Fresnel radii: the edges' waves beat
// with the specular one), the 20 cm plate with its specular point 1 cm inside an edge, and
// the 3 cm plate 7.6° off its specular direction (its specular point 20 cm off the plate:
// physical optics' sidelobe, the edges' waves alone). The model's waves (geometric
// reflection, edges' and corners' waves, each at its own delay) follow the integral to the
// paraxial approximation's accuracy; the smooth law (one return at the specular point)
// misses the beat and the sidelobe.
#[test]
fn a_plates_echo_follows_its_physical_optics_integral() {
    use radar_model::FaceOptics::{EdgeWaves, Smooth};
    let w = Waveform::new(8e9, 4e9, 32).unwrap();
    let narrow = common::pattern();
    // Bounds: the measured departures (of the band's largest |T|) plus 20 %. Under the wide
    // beam 0.02 %, 2.29 %, 1.58 %, 0.67 % (the paraxial coefficients and the end points'
    // amplitudes, blended). Under the suitcase's 20° beam the small plate holds (0.17 %,
    // 7.8 % off specular: the beam changes across the plate), but a plate at 0.5 m, where
    // the beam (8.8 cm to half power) is narrower than the Fresnel zone (9.7 cm), is 17-28 %
    // off: the integral there weighs each zone by the beam, which no gain taken at the
    // waves' points gives (a known limit; the smooth law is 63-65 % off there).
    let cases = [
        (
            "3 cm at 1.5 m",
            Vec3::new(1.5, 0.0, 0.0),
            [0.03, 0.03],
            wide(),
            0.000_3,
        ),
        (
            "20 x 10 cm at 0.5 m",
            Vec3::new(0.5, 0.0, 0.0),
            [0.2, 0.1],
            wide(),
            0.028,
        ),
        (
            "1 cm inside an edge",
            Vec3::new(0.5, 0.09, 0.0),
            [0.2, 0.1],
            wide(),
            0.019,
        ),
        (
            "7.6° off specular",
            Vec3::new(1.5, 0.2, 0.0),
            [0.03, 0.03],
            wide(),
            0.008,
        ),
        (
            "3 cm, 20° beam",
            Vec3::new(1.5, 0.0, 0.0),
            [0.03, 0.03],
            narrow,
            0.002,
        ),
        (
            "7.6° off, 20° beam",
            Vec3::new(1.5, 0.2, 0.0),
            [0.03, 0.03],
            narrow,
            0.094,
        ),
        (
            "20 x 10 cm, 20° beam",
            Vec3::new(0.5, 0.0, 0.0),
            [0.2, 0.1],
            narrow,
            0.34,
        ),
        (
            "inside an edge, 20° beam",
            Vec3::new(0.5, 0.09, 0.0),
            [0.2, 0.1],
            narrow,
            0.21,
        ),
    ];
    for (name, c, size, pattern, bound) in cases {
        let po = plate_po(c, size, &w, pattern);
        let peak = po.iter().fold(0.0f64, |m, z| m.max(z.norm()));
        let err = |model: &[Complex64]| {
            model
                .iter()
                .zip(&po)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).norm()))
                / peak
        };
        let (waves, smooth) = (
            err(&plate_factor(c, size, EdgeWaves, pattern)),
            err(&plate_factor(c, size, Smooth, pattern)),
        );
        eprintln!(
            "{name}: peak |T| {peak:.4}; waves off by {waves:.4}, smooth law by {smooth:.4} of it"
        );
        assert!(waves < bound, "{name}: waves off by {waves}");
        // The smooth law misses the small plate's phase (j: a small plate scatters a
        // quarter cycle ahead of the mirror), the edges' beat and the sidelobe: 57-139 %.
        assert!(smooth > 0.5, "{name}: smooth law off by {smooth}");
    }
}
