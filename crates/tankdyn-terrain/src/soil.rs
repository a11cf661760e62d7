//! Soft soil: the Bekker–Wong pressure–sinkage law with elastic unloading and reloading, the
//! Mohr–Coulomb / Janosi–Hanamoto shear law, Wong's closed forms for a rigid track, and soils
//! assigned to course regions ([`SoilMap`]).
//!
//! Frames, signs and units (SI): the sinkage z [m] is measured **vertically down** from the
//! undisturbed ground surface at a ground point (z > 0 in the soil); the normal pressure p [Pa]
//! is the vertical stress on the horizontal projection of a contact area, p ≥ 0 (soil pushes,
//! never pulls); the shear displacement j [m] is the distance the contacting surface has moved
//! over the ground point since it came into contact there, j ≥ 0; the shear stress τ [Pa]
//! opposes that displacement.
//!
//! * Pressure–sinkage (Bekker, as written by Wong): p = (k_c/b + k_φ)·zⁿ on first loading
//!   (z ≥ z_max, the largest sinkage the ground point has had: plastic compaction), with b the
//!   smaller dimension of the contact patch (for a track: its width).
//! * Unloading and reloading above z_max (as Project Chrono's SCM does): elastic,
//!   p = p(z_max) − k_e·(z_max − z), cut at 0 — the ground springs back by p(z_max)/k_e and
//!   keeps the rest of z_max as permanent (plastic) sinkage; a later load that goes deeper
//!   than z_max compacts further along the first-loading curve.
//! * Shear (Janosi–Hanamoto with Mohr–Coulomb strength): τ = (c + σ·tan φ)(1 − e^(−j/K)),
//!   σ the normal pressure.
//! * [`wong`]: the closed forms of a rigid track of width b and contact length l under
//!   uniform pressure (sinkage, compaction resistance, thrust and drawbar pull against slip),
//!   the reference that the simulated drawbar-pull rig is checked against.
//!
//! Left out (as in Wong's closed forms and in SCM): bulldozing at the track's front,
//! grouser (spud) shear below the shoe face, slip sinkage (sinkage growing with slip), the
//! soil's rate dependence and lateral flow; the pressure acts on each contact point's area
//! independently of its neighbours (no soil continuum, no load spreading with depth).

use serde::{Deserialize, Serialize};
use tankdyn_core::{Checker, Violation};

/// Parameters of one soil, SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SoilSpec {
    /// What the soil is (e.g. "dry sand (Land Locomotion Lab)").
    #[serde(default)]
    pub description: String,
    /// n, exponent of sinkage [-].
    pub n: f64,
    /// k_c, cohesive modulus of deformation [N/m^(n+1)].
    pub k_c: f64,
    /// k_φ, frictional modulus of deformation [N/m^(n+2)].
    pub k_phi: f64,
    /// c, cohesion [Pa].
    pub cohesion: f64,
    /// φ, angle of internal shearing resistance [rad].
    pub friction_angle: f64,
    /// K, shear deformation modulus (Janosi–Hanamoto) [m].
    pub shear_modulus: f64,
    /// k_e, stiffness of elastic unloading and reloading [Pa/m].
    pub elastic_stiffness: f64,
    /// Viscous damping of the normal pressure while in contact [Pa·s/m] (a numerical
    /// damping of the contact's vibration, as SCM's; 0 = none).
    #[serde(default)]
    pub damping: f64,
}

impl SoilSpec {
    /// Every problem with the parameters (paths relative to the soil).
    pub fn validate(&self) -> Vec<Violation> {
        let mut c = Checker::new();
        // Wong's tables span n 0.11…1.6; beyond 0.05…3 no soil is known.
        if c.finite("n", self.n) && !(0.05..=3.0).contains(&self.n) {
            c.push("n", format!("must be within 0.05 … 3 (got {})", self.n));
        }
        // Magnitudes far beyond any soil (Wong's tables: k_c ≤ 1.6e4, k_φ ≤ 5.3e6, c ≤ 7e4 Pa,
        // K 6…30 mm; SCM's k_e 4e7…2e8 Pa/m) are refused before their products overflow.
        let within = |c: &mut Checker, path: &str, v: f64, lo: f64, hi: f64, unit: &str| {
            if c.finite(path, v) && !(v >= lo && v <= hi) {
                c.push(
                    path,
                    format!("must be within {lo:e} … {hi:e} {unit} (got {v})"),
                );
            }
        };
        within(&mut c, "k_c", self.k_c, 0.0, 1e10, "N/m^(n+1)");
        within(&mut c, "k_phi", self.k_phi, 0.0, 1e12, "N/m^(n+2)");
        if self.k_c == 0.0 && self.k_phi == 0.0 {
            c.push(
                "k_phi",
                "k_c and k_phi cannot both be 0 (the soil would carry nothing)",
            );
        }
        within(&mut c, "cohesion", self.cohesion, 0.0, 1e8, "Pa");
        if c.finite("friction_angle", self.friction_angle)
            && !(0.0..std::f64::consts::FRAC_PI_2).contains(&self.friction_angle)
        {
            c.push(
                "friction_angle",
                format!(
                    "must be within 0 … π/2 rad (got {}; angles are in radians)",
                    self.friction_angle
                ),
            );
        }
        within(&mut c, "shear_modulus", self.shear_modulus, 1e-5, 10.0, "m");
        within(
            &mut c,
            "elastic_stiffness",
            self.elastic_stiffness,
            1e3,
            1e13,
            "Pa/m",
        );
        within(&mut c, "damping", self.damping, 0.0, 1e10, "Pa*s/m");
        match c.into_result() {
            Ok(()) => Vec::new(),
            Err(v) => v,
        }
    }

    /// The soil for contact computations (after [`SoilSpec::validate`]).
    pub fn soil(&self) -> Soil {
        Soil {
            n: self.n,
            k_c: self.k_c,
            k_phi: self.k_phi,
            cohesion: self.cohesion,
            tan_phi: self.friction_angle.tan(),
            shear_modulus: self.shear_modulus,
            elastic_stiffness: self.elastic_stiffness,
            damping: self.damping,
        }
    }
}

/// A soil ready for contact computations (SI; see the module's frames and signs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Soil {
    /// n [-].
    pub n: f64,
    /// k_c [N/m^(n+1)].
    pub k_c: f64,
    /// k_φ [N/m^(n+2)].
    pub k_phi: f64,
    /// c [Pa].
    pub cohesion: f64,
    /// tan φ [-].
    pub tan_phi: f64,
    /// K [m].
    pub shear_modulus: f64,
    /// k_e [Pa/m].
    pub elastic_stiffness: f64,
    /// Normal damping [Pa·s/m].
    pub damping: f64,
}

/// Normal pressure at a sinkage and its derivative.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pressure {
    /// p [Pa], ≥ 0.
    pub p: f64,
    /// dp/dz [Pa/m] (exact; on the first-loading curve it grows without bound as z → 0 for
    /// n < 1).
    pub dp_dz: f64,
    /// On the first-loading curve (compacting: z ≥ z_max), else elastic or unloaded.
    pub plastic: bool,
}

impl Soil {
    /// k_c/b + k_φ, the modulus of a contact patch whose smaller dimension is b [m]
    /// [N/m^(n+2)].
    #[inline]
    pub fn modulus(&self, b: f64) -> f64 {
        self.k_c / b + self.k_phi
    }

    /// Pressure at sinkage z [m] on ground whose largest sinkage so far is z_max [m], under
    /// a patch of smaller dimension b [m].
    #[inline]
    pub fn pressure(&self, b: f64, z: f64, z_max: f64) -> Pressure {
        let k = self.modulus(b);
        if z <= 0.0 {
            return Pressure {
                p: 0.0,
                dp_dz: 0.0,
                plastic: false,
            };
        }
        if z >= z_max {
            let zn = z.powf(self.n);
            Pressure {
                p: k * zn,
                dp_dz: k * self.n * zn / z,
                plastic: true,
            }
        } else {
            let p = k * z_max.powf(self.n) - self.elastic_stiffness * (z_max - z);
            if p > 0.0 {
                Pressure {
                    p,
                    dp_dz: self.elastic_stiffness,
                    plastic: false,
                }
            } else {
                Pressure {
                    p: 0.0,
                    dp_dz: 0.0,
                    plastic: false,
                }
            }
        }
    }

    /// The sinkage below which ground compacted to z_max carries nothing (its elastic
    /// rebound): z_max − p(z_max)/k_e, ≥ 0 [m].
    pub fn rebound_depth(&self, b: f64, z_max: f64) -> f64 {
        if z_max <= 0.0 {
            return 0.0;
        }
        (z_max - self.modulus(b) * z_max.powf(self.n) / self.elastic_stiffness).max(0.0)
    }

    /// Mohr–Coulomb shear strength c + σ·tan φ at normal pressure σ [Pa] [Pa].
    #[inline]
    pub fn shear_strength(&self, sigma: f64) -> f64 {
        self.cohesion + sigma.max(0.0) * self.tan_phi
    }

    /// Janosi–Hanamoto shear stress τ [Pa] at normal pressure σ [Pa] and shear displacement
    /// j ≥ 0 [m], with dτ/dj [Pa/m].
    #[inline]
    pub fn shear(&self, sigma: f64, j: f64) -> (f64, f64) {
        let tau_max = self.shear_strength(sigma);
        let e = (-j.max(0.0) / self.shear_modulus).exp();
        (tau_max * (1.0 - e), tau_max * e / self.shear_modulus)
    }
}

/// Wong's closed forms for a rigid track under uniform pressure (J. Y. Wong, *Theory of
/// Ground Vehicles*; DATA.md §6). No bulldozing, no grousers; j = i·x along the contact.
pub mod wong {
    use super::Soil;

    /// Sinkage z0 = (p/(k_c/b + k_φ))^(1/n) of a track of width b [m] at pressure p [Pa] [m].
    pub fn sinkage(soil: &Soil, b: f64, p: f64) -> f64 {
        (p / soil.modulus(b)).powf(1.0 / soil.n)
    }

    /// Compaction resistance of one track of width b [m] sunk by z0 [m]:
    /// R_c = b·(k_c/b + k_φ)·z0^(n+1)/(n+1) [N] (the work of compacting a strip of unit
    /// length to z0).
    pub fn compaction_resistance(soil: &Soil, b: f64, z0: f64) -> f64 {
        b * soil.modulus(b) * z0.powf(soil.n + 1.0) / (soil.n + 1.0)
    }

    /// Thrust F = (A·c + W·tan φ)·[1 − K/(i·l)·(1 − e^(−i·l/K))] of a track of contact area
    /// A [m²] and length l [m] carrying W [N] at slip i (0 < i ≤ 1) [N].
    pub fn thrust(soil: &Soil, area: f64, weight: f64, slip: f64, l: f64) -> f64 {
        let x = slip * l / soil.shear_modulus;
        let factor = if x < 1e-6 {
            x / 2.0 // 1 − (1 − e^(−x))/x → x/2 for small x
        } else {
            1.0 - (1.0 - (-x).exp()) / x
        };
        (area * soil.cohesion + weight * soil.tan_phi) * factor
    }

    /// Drawbar pull DP = F − R_c of one track of width b [m] and contact length l [m]
    /// carrying W [N] at slip i [N].
    pub fn drawbar_pull(soil: &Soil, b: f64, l: f64, weight: f64, slip: f64) -> f64 {
        let z0 = sinkage(soil, b, weight / (b * l));
        thrust(soil, b * l, weight, slip, l) - compaction_resistance(soil, b, z0)
    }
}

/// Soils along the course: each region [from, to) of course distance [m] (both tracks) has
/// one soil; outside every region the ground is rigid. Regions do not overlap (checked by
/// [`SoilMap::new`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SoilMap {
    regions: Vec<SoilRegion>,
}

/// One region of a [`SoilMap`].
#[derive(Debug, Clone, PartialEq)]
pub struct SoilRegion {
    /// Course distance where the region starts and ends [m].
    pub from: f64,
    pub to: f64,
    /// Name of the soil in its table.
    pub name: String,
    pub soil: Soil,
}

impl SoilMap {
    /// A map from regions (any order); overlapping or empty regions are refused.
    pub fn new(mut regions: Vec<SoilRegion>) -> Result<Self, String> {
        regions.sort_by(|a, b| a.from.total_cmp(&b.from));
        for r in &regions {
            if !(r.from.is_finite() && r.to.is_finite() && r.to > r.from) {
                return Err(format!(
                    "soil region `{}` must have finite from < to (got {} … {})",
                    r.name, r.from, r.to
                ));
            }
        }
        for w in regions.windows(2) {
            if w[1].from < w[0].to {
                return Err(format!(
                    "soil regions `{}` ({} … {} m) and `{}` ({} … {} m) overlap",
                    w[0].name, w[0].from, w[0].to, w[1].name, w[1].from, w[1].to
                ));
            }
        }
        Ok(Self { regions })
    }

    /// One soil everywhere.
    pub fn uniform(name: &str, soil: Soil) -> Self {
        Self {
            regions: vec![SoilRegion {
                from: f64::NEG_INFINITY,
                to: f64::INFINITY,
                name: name.to_string(),
                soil,
            }],
        }
    }

    /// No soil: rigid ground everywhere.
    pub fn is_empty(&self) -> bool {
        self.regions.is_empty()
    }

    pub fn regions(&self) -> &[SoilRegion] {
        &self.regions
    }

    /// The soil at course distance s [m], `None` on rigid ground.
    #[inline]
    pub fn at(&self, s: f64) -> Option<&Soil> {
        // few regions: a linear scan is as fast as a search
        self.regions
            .iter()
            .find(|r| s >= r.from && s < r.to)
            .map(|r| &r.soil)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dry sand of DATA.md §6 (Wong via SCM tables).
    fn dry_sand() -> Soil {
        SoilSpec {
            description: String::new(),
            n: 1.1,
            k_c: 0.99e3,
            k_phi: 1528.43e3,
            cohesion: 1.04e3,
            friction_angle: 28f64.to_radians(),
            shear_modulus: 0.02,
            elastic_stiffness: 2e8,
            damping: 0.0,
        }
        .soil()
    }

    fn clay() -> Soil {
        Soil {
            n: 0.5,
            k_c: 13.19e3,
            k_phi: 692.15e3,
            cohesion: 4.14e3,
            tan_phi: 13f64.to_radians().tan(),
            shear_modulus: 0.02,
            elastic_stiffness: 2e8,
            damping: 0.0,
        }
    }

    #[test]
    fn first_loading_follows_bekker_and_unloading_is_elastic() {
        let s = dry_sand();
        let b = 0.58;
        let k = 0.99e3 / 0.58 + 1528.43e3;
        let z = 0.05;
        let p = s.pressure(b, z, 0.0);
        assert!(p.plastic);
        assert!((p.p - k * 0.05f64.powf(1.1)).abs() < 1e-9 * p.p);
        // derivative against a central difference
        let e = 1e-7;
        let fd = (s.pressure(b, z + e, 0.0).p - s.pressure(b, z - e, 0.0).p) / (2.0 * e);
        assert!((p.dp_dz - fd).abs() < 1e-6 * fd, "{} vs {fd}", p.dp_dz);
        // unloading from z_max = 0.05: elastic, continuous at z_max, zero at the rebound depth
        let q = s.pressure(b, z - 1e-4, z);
        assert!(!q.plastic);
        assert!((q.p - (p.p - 2e8 * 1e-4)).abs() < 1e-6);
        let zr = s.rebound_depth(b, z);
        assert!((z - zr - p.p / 2e8).abs() < 1e-15);
        assert_eq!(s.pressure(b, zr - 1e-6, z).p, 0.0);
        assert!((s.pressure(b, z, z).p - p.p).abs() < 1e-9 * p.p);
        // reloading beyond z_max compacts further on the first-loading curve
        let r = s.pressure(b, 0.06, 0.05);
        assert!(r.plastic && (r.p - k * 0.06f64.powf(1.1)).abs() < 1e-9 * r.p);
        // out of the soil
        assert_eq!(s.pressure(b, -0.01, 0.05).p, 0.0);
    }

    #[test]
    fn shear_rises_to_the_mohr_coulomb_strength() {
        let s = clay();
        let sigma = 50e3;
        let tmax = 4.14e3 + sigma * 13f64.to_radians().tan();
        assert!((s.shear_strength(sigma) - tmax).abs() < 1e-9);
        let (t0, d0) = s.shear(sigma, 0.0);
        assert_eq!(t0, 0.0);
        assert!((d0 - tmax / 0.02).abs() < 1e-9);
        // at j = K: 1 − 1/e of the strength
        let (t1, _) = s.shear(sigma, 0.02);
        assert!((t1 - tmax * (1.0 - (-1f64).exp())).abs() < 1e-9);
        assert!((s.shear(sigma, 1.0).0 - tmax).abs() < 1e-9 * tmax);
        let e = 1e-8;
        let fd = (s.shear(sigma, 0.01 + e).0 - s.shear(sigma, 0.01 - e).0) / (2.0 * e);
        assert!((s.shear(sigma, 0.01).1 - fd).abs() < 1e-6 * fd);
    }

    /// The closed forms against their definitions: the sinkage carries the pressure, the
    /// compaction resistance is the work ∫ b·p dz per unit length, the thrust is ∫ b·τ(i·x) dx
    /// over the contact — both integrals by the trapezoidal rule here.
    #[test]
    fn wongs_closed_forms_are_the_integrals_they_stand_for() {
        for s in [dry_sand(), clay()] {
            let (b, l, w) = (0.58, 4.28, 218e3);
            let p = w / (b * l);
            let z0 = wong::sinkage(&s, b, p);
            assert!((s.pressure(b, z0, 0.0).p - p).abs() < 1e-9 * p);
            let n = 200_000;
            let dz = z0 / n as f64;
            let rc: f64 = (0..n)
                .map(|k| b * s.pressure(b, (k as f64 + 0.5) * dz, 0.0).p * dz)
                .sum();
            let rc_cf = wong::compaction_resistance(&s, b, z0);
            assert!((rc - rc_cf).abs() < 1e-6 * rc_cf, "{rc} vs {rc_cf}");
            for i in [0.02, 0.1, 0.5, 1.0] {
                let dx = l / n as f64;
                let f: f64 = (0..n)
                    .map(|k| b * s.shear(p, i * (k as f64 + 0.5) * dx).0 * dx)
                    .sum();
                let f_cf = wong::thrust(&s, b * l, w, i, l);
                assert!((f - f_cf).abs() < 1e-6 * f_cf, "i {i}: {f} vs {f_cf}");
                let dp = wong::drawbar_pull(&s, b, l, w, i);
                assert!((dp - (f_cf - rc_cf)).abs() < 1e-9 * f_cf);
            }
        }
    }

    #[test]
    fn soil_map_finds_regions_and_refuses_overlaps() {
        let r = |from, to, name: &str| SoilRegion {
            from,
            to,
            name: name.into(),
            soil: dry_sand(),
        };
        let m = SoilMap::new(vec![r(50.0, 80.0, "b"), r(10.0, 50.0, "a")]).unwrap();
        assert!(m.at(5.0).is_none());
        assert!(m.at(10.0).is_some() && m.at(79.9).is_some());
        assert!(m.at(80.0).is_none());
        let e = SoilMap::new(vec![r(10.0, 60.0, "a"), r(50.0, 80.0, "b")]).unwrap_err();
        assert!(e.contains("overlap"), "{e}");
        assert!(SoilMap::new(vec![r(10.0, 10.0, "a")]).is_err());
    }

    #[test]
    fn bad_parameters_are_named() {
        let mut s = SoilSpec {
            description: String::new(),
            n: 4.0,
            k_c: 0.0,
            k_phi: 0.0,
            cohesion: -1.0,
            friction_angle: 28.0,
            shear_modulus: 0.0,
            elastic_stiffness: 2e8,
            damping: 0.0,
        };
        let v = s.validate();
        let paths: Vec<&str> = v.iter().map(|v| v.path.as_str()).collect();
        for p in ["n", "k_phi", "cohesion", "friction_angle", "shear_modulus"] {
            assert!(paths.contains(&p), "{p} not in {paths:?}");
        }
        s.n = 1.0;
        s.k_phi = 1e6;
        s.cohesion = 0.0;
        s.friction_angle = 0.5;
        s.shear_modulus = 0.01;
        assert!(s.validate().is_empty());
    }
}
