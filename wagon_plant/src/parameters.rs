use serde::{Deserialize, Serialize};

use crate::PlantError;

/// Masses, stiffnesses and damping of the wagon, SI units.
///
/// Defaults are Table 6.1 of the paper (an Indian Railways ICF coach). The secondary suspension acts
/// twice between coach and bogie (one spring–damper pair per side, hence the `2·k1`, `2·c1` of the
/// equations); the primary suspension acts once per wheel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WagonParameters {
    /// Coach (car body) mass m1, kg.
    pub coach_mass: f64,
    /// Bogie frame mass m2, kg.
    pub bogie_mass: f64,
    /// Mass of one wheel m3, kg.
    pub wheel_mass: f64,
    /// Secondary spring stiffness k1 (each side), N/m.
    pub secondary_stiffness: f64,
    /// Secondary damping coefficient c1 (each side), N·s/m.
    pub secondary_damping: f64,
    /// Primary spring stiffness k2 (each wheel), N/m.
    pub primary_stiffness: f64,
    /// Primary damping coefficient c2 (each wheel), N·s/m.
    pub primary_damping: f64,
    /// Wheel–rail contact stiffness k3 (each wheel), N/m.
    pub wheel_stiffness: f64,
}

impl Default for WagonParameters {
    fn default() -> Self {
        Self {
            coach_mass: 32_000.0,
            bogie_mass: 2_615.0,
            wheel_mass: 1_500.0,
            secondary_stiffness: 5.8e6,
            secondary_damping: 60e3,
            primary_stiffness: 7e6,
            primary_damping: 40e3,
            wheel_stiffness: 35e6,
        }
    }
}

impl WagonParameters {
    /// Every parameter with its name and unit, in declaration order.
    pub fn entries(&self) -> [(&'static str, &'static str, f64); 8] {
        [
            ("coach_mass", "kg", self.coach_mass),
            ("bogie_mass", "kg", self.bogie_mass),
            ("wheel_mass", "kg", self.wheel_mass),
            ("secondary_stiffness", "N/m", self.secondary_stiffness),
            ("secondary_damping", "N·s/m", self.secondary_damping),
            ("primary_stiffness", "N/m", self.primary_stiffness),
            ("primary_damping", "N·s/m", self.primary_damping),
            ("wheel_stiffness", "N/m", self.wheel_stiffness),
        ]
    }

    /// What the parameter `name` of [`WagonParameters::entries`] is, with the paper's symbol
    /// (empty for a name that is not one).
    pub fn meaning(name: &str) -> &'static str {
        match name {
            "coach_mass" => "m1, the coach (car body) mass",
            "bogie_mass" => "m2, the bogie frame mass",
            "wheel_mass" => "m3, the mass of one wheel",
            "secondary_stiffness" => "k1, the secondary spring stiffness, each side",
            "secondary_damping" => "c1, the secondary damping, each side",
            "primary_stiffness" => "k2, the primary spring stiffness, each wheel",
            "primary_damping" => "c2, the primary damping, each wheel",
            "wheel_stiffness" => "k3, the wheel–rail contact stiffness, each wheel",
            _ => "",
        }
    }

    /// Checks that every mass, stiffness and damping is positive and finite.
    ///
    /// A zero damping would be physically possible, but it is refused so that a typo cannot silently
    /// produce an undamped wagon; the error names the first offending parameter.
    pub fn validate(&self) -> Result<(), PlantError> {
        for (name, unit, value) in self.entries() {
            if !(value.is_finite() && value > 0.0) {
                return Err(PlantError::InvalidParameter { name, unit, value });
            }
        }
        Ok(())
    }

    /// Sets one parameter by name (as used by ROS 2 parameters and scenario files), validated.
    pub fn with(mut self, name: &str, value: f64) -> Option<Result<Self, PlantError>> {
        let slot = match name {
            "coach_mass" => &mut self.coach_mass,
            "bogie_mass" => &mut self.bogie_mass,
            "wheel_mass" => &mut self.wheel_mass,
            "secondary_stiffness" => &mut self.secondary_stiffness,
            "secondary_damping" => &mut self.secondary_damping,
            "primary_stiffness" => &mut self.primary_stiffness,
            "primary_damping" => &mut self.primary_damping,
            "wheel_stiffness" => &mut self.wheel_stiffness,
            _ => return None,
        };
        *slot = value;
        Some(self.validate().map(|()| self))
    }

    /// Mass of each body in state order (coach, bogie, the four wheels), kg.
    pub fn body_masses(&self) -> [f64; 6] {
        [
            self.coach_mass,
            self.bogie_mass,
            self.wheel_mass,
            self.wheel_mass,
            self.wheel_mass,
            self.wheel_mass,
        ]
    }

    /// Static deflection of the whole vehicle when every rail rises by `rail_height` (m).
    ///
    /// With all springs in series per wheel and the secondary carrying no dynamic load at rest, every
    /// body settles to the mean rail height: a unit step under one wheel lifts coach and bogie by 0.25.
    pub fn static_displacements(&self, rail_heights: [f64; 4]) -> [f64; 6] {
        let mean = rail_heights.iter().sum::<f64>() / 4.0;
        let k2 = self.primary_stiffness;
        let k3 = self.wheel_stiffness;
        let wheel = |t: f64| (k2 * mean + k3 * t) / (k2 + k3);
        [
            mean,
            mean,
            wheel(rail_heights[0]),
            wheel(rail_heights[1]),
            wheel(rail_heights[2]),
            wheel(rail_heights[3]),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_parameter_says_what_it_is() {
        for (name, _, _) in WagonParameters::default().entries() {
            assert!(!WagonParameters::meaning(name).is_empty(), "{name}");
        }
        assert_eq!(WagonParameters::meaning("speed"), "");
    }

    #[test]
    fn defaults_are_table_6_1_and_valid() {
        let p = WagonParameters::default();
        assert_eq!(p.coach_mass, 32_000.0);
        assert_eq!(p.secondary_damping, 60e3);
        assert!(p.validate().is_ok());
    }

    #[test]
    fn non_positive_or_non_finite_parameters_are_named() {
        for (name, _, _) in WagonParameters::default().entries() {
            for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
                let err = WagonParameters::default()
                    .with(name, bad)
                    .expect("known name")
                    .unwrap_err();
                assert!(
                    err.to_string().contains(&format!("`{name}`")),
                    "error does not name {name}: {err}"
                );
            }
        }
        assert!(WagonParameters::default()
            .with("coach_weight", 1.0)
            .is_none());
    }
}
