//! The soil table: soils by name with their Bekker–Wong and Janosi–Hanamoto parameters and
//! each value's provenance (`soils/soils.toml`, embedded; any file of the same form). Read by
//! the one reader of description files ([`Document`]), so a bad value is located by file,
//! line and key with the rule it breaks.

use crate::source::builtin_name;
use crate::{Document, Problem, Resolver, SpecError};
use serde::Deserialize;
use std::collections::BTreeMap;
use tankdyn_core::Provenance;
use tankdyn_terrain::{Soil, SoilSpec};

/// The shipped soil table (`soils/soils.toml`).
pub const BUILTIN_SOILS: &str = include_str!("../../../soils/soils.toml");

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SoilFile {
    soil: BTreeMap<String, SoilSpec>,
}

/// A soil table read from its file.
#[derive(Debug, Clone)]
pub struct SoilTable {
    /// Display name of the file.
    pub file: String,
    pub soils: BTreeMap<String, SoilSpec>,
    /// Provenance of every value, by key path (`soil.dry_sand.n`).
    pub provenance: BTreeMap<String, Provenance>,
}

impl SoilTable {
    /// The soil named `name`, ready for contact computations.
    pub fn soil(&self, name: &str) -> Option<Soil> {
        self.soils.get(name).map(SoilSpec::soil)
    }

    /// The names, for messages.
    pub fn names(&self) -> Vec<&str> {
        self.soils.keys().map(String::as_str).collect()
    }
}

/// Reads and validates a soil table (`[soil.NAME]` tables of [`SoilSpec`] keys).
pub fn load_soils(file: &str, text: &str, resolver: &dyn Resolver) -> Result<SoilTable, SpecError> {
    let doc = Document::load(file, text, resolver)?;
    let parsed: SoilFile = doc.parse()?;
    let mut problems: Vec<Problem> = Vec::new();
    if parsed.soil.is_empty() {
        problems.push(doc.problem("soil", "must name at least one soil ([soil.NAME])"));
    }
    for (name, spec) in &parsed.soil {
        for v in spec.validate() {
            problems.push(doc.problem(&format!("soil.{name}.{}", v.path), v.rule));
        }
    }
    if !problems.is_empty() {
        return Err(SpecError { problems });
    }
    Ok(SoilTable {
        file: doc.file.clone(),
        soils: parsed.soil,
        provenance: doc.provenance.clone(),
    })
}

/// The shipped soil table.
pub fn builtin_soils() -> SoilTable {
    load_soils(
        &builtin_name("soils"),
        BUILTIN_SOILS,
        &crate::builtin::BuiltinResolver,
    )
    .expect("the shipped soil table is valid (tested)")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_table_has_wongs_soils_with_provenance() {
        let t = builtin_soils();
        for name in [
            "dry_sand",
            "lete_sand",
            "sandy_loam_15",
            "clayey_soil_38",
            "snow_us",
        ] {
            assert!(
                t.soils.contains_key(name),
                "{name} missing: {:?}",
                t.names()
            );
        }
        // DATA.md §6: dry sand n 1.1, k_c 0.99e3, k_phi 1528.43e3, c 1.04 kPa, phi 28°
        let d = &t.soils["dry_sand"];
        assert_eq!(
            (d.n, d.k_c, d.k_phi, d.cohesion),
            (1.1, 990.0, 1528.43e3, 1040.0)
        );
        assert!((d.friction_angle - 28f64.to_radians()).abs() < 1e-6);
        // every value has a provenance; K marked EST where it is a table default
        for (name, s) in &t.soils {
            for key in [
                "n",
                "k_c",
                "k_phi",
                "cohesion",
                "friction_angle",
                "shear_modulus",
                "elastic_stiffness",
                "damping",
            ] {
                let p = t
                    .provenance
                    .get(&format!("soil.{name}.{key}"))
                    .unwrap_or_else(|| panic!("soil.{name}.{key} has no provenance"));
                if key == "shear_modulus" && p.source.contains("default") {
                    assert_eq!(p.status, tankdyn_core::Status::Est, "{name}");
                }
            }
            let _ = s;
        }
    }

    #[test]
    fn a_bad_soil_is_located_by_file_line_and_key() {
        let text = "[soil.mud]\nn = 0.8\nk_c = 1e3\nk_phi = 1e5\ncohesion = 2e3\nfriction_angle = 25.0\nshear_modulus = 0.02\nelastic_stiffness = 2e8\n";
        let e = load_soils("mud.toml", text, &crate::builtin::BuiltinResolver).unwrap_err();
        let p = &e.problems[0];
        assert_eq!(p.origin, "mud.toml:6");
        assert_eq!(p.key, "soil.mud.friction_angle");
        assert!(p.rule.contains("radians"), "{}", p.rule);
        // unknown key
        let e = load_soils(
            "mud.toml",
            &text.replace("n = 0.8", "n = 0.8\nkphi = 3"),
            &crate::builtin::BuiltinResolver,
        )
        .unwrap_err();
        assert_eq!(e.problems[0].key, "soil.mud.kphi", "{e}");
        assert_eq!(e.problems[0].origin, "mud.toml:3");
    }

    #[test]
    fn scenario_soil_regions_name_soils_of_the_table() {
        let scenario = |body: &str| {
            format!(
                "name = \"soil\"\nvehicle = \"t72\"\nmodel = \"multibody\"\nduration = 1.0\nspeed = 1.0\n[course]\nlength = 60.0\n{body}"
            )
        };
        let ok = scenario("[[course.soil]]\nname = \"dry_sand\"\nfrom = 10.0\nto = 40.0\n");
        let sc = crate::load_scenario("s.toml", &ok, &crate::builtin::BuiltinResolver, &[])
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(sc.spec.course.soils.len(), 1);
        // an unknown name: located, the known names listed
        let bad = ok.replace("dry_sand", "moon_dust");
        let e = crate::load_scenario("s.toml", &bad, &crate::builtin::BuiltinResolver, &[])
            .unwrap_err();
        let p = &e.problems[0];
        assert_eq!(
            (p.origin.as_str(), p.key.as_str()),
            ("s.toml:9", "course.soil[0].name")
        );
        assert!(p.rule.contains("lete_sand"), "{}", p.rule);
        // overlapping regions and an empty one
        let two = scenario(
            "[[course.soil]]\nname = \"dry_sand\"\nfrom = 10.0\nto = 40.0\n[[course.soil]]\nname = \"snow_us\"\nfrom = 30.0\nto = 30.0\n",
        );
        let e = crate::load_scenario("s.toml", &two, &crate::builtin::BuiltinResolver, &[])
            .unwrap_err();
        let keys: Vec<&str> = e.problems.iter().map(|p| p.key.as_str()).collect();
        assert!(keys.contains(&"course.soil[1].to"), "{e}");
        assert!(keys.contains(&"course.soil[1].from"), "{e}");
        // the ride model has no soft soil
        let ride = ok.replace("model = \"multibody\"", "model = \"ride3\"");
        let e = crate::load_scenario("s.toml", &ride, &crate::builtin::BuiltinResolver, &[])
            .unwrap_err();
        assert_eq!(e.problems[0].key, "course.soil", "{e}");
    }
}
