//! The parameter vector of the calibration model: a stable name, a group, a
//! nominal value and a model-based scale for every entry (docs/DESIGN.md §2.5, §3).

use crate::error::{Error, Result};
use serde::Serialize;

/// A parameter group. The bit of each group forms the paper's table codes
/// (docs/DESIGN.md §2.5): `00001` kinematic, `00010` transmission and coupling,
/// `00100` joint elasticity, `01000` link elasticity, `10000` eccentricity,
/// `100000` backlash, `1000000` approach direction (lost motion).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Group {
    /// Geometry of base, joints and tool, and the joint zero offsets (bit 0).
    Kinematic,
    /// Gear transmission ratios and coupling coefficients (bit 1).
    Transmission,
    /// Joint (gear) elasticity (bit 2).
    JointElasticity,
    /// Link (beam) elasticity (bit 3).
    LinkElasticity,
    /// First-order gear eccentricity (bit 4).
    Eccentricity,
    /// Backlash (bit 5, diagnostic).
    Backlash,
    /// Approach direction (lost motion, bit 6): a joint offset `h_j · s_j`
    /// with `s_j` the sign of the joint's last move before the pose.
    Approach,
    /// Structural constants of the model that are never identified (the `Tz(s)`
    /// offsets that place frames at the physical links, and the position of a
    /// prismatic axis, which has no kinematic effect).
    Structural,
}

impl Group {
    /// Groups that can be selected for identification, in bit order.
    pub const SELECTABLE: [Group; 7] = [
        Group::Kinematic,
        Group::Transmission,
        Group::JointElasticity,
        Group::LinkElasticity,
        Group::Eccentricity,
        Group::Backlash,
        Group::Approach,
    ];

    /// The bit of the group in a table code; `None` for structural constants.
    pub fn bit(self) -> Option<u32> {
        Group::SELECTABLE
            .iter()
            .position(|g| *g == self)
            .map(|i| i as u32)
    }

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Group::Kinematic => "kinematic",
            Group::Transmission => "transmission",
            Group::JointElasticity => "joint_elasticity",
            Group::LinkElasticity => "link_elasticity",
            Group::Eccentricity => "eccentricity",
            Group::Backlash => "backlash",
            Group::Approach => "approach",
            Group::Structural => "structural",
        }
    }

    /// Parses a group name.
    pub fn from_name(s: &str) -> Option<Group> {
        Group::SELECTABLE.iter().copied().find(|g| g.name() == s)
    }
}

/// A set of selected groups, as a bit mask.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GroupSet(pub u32);

impl GroupSet {
    /// Only the kinematic group (code `00001`).
    pub const KINEMATIC: GroupSet = GroupSet(1);

    /// Whether `g` is in the set.
    pub fn contains(self, g: Group) -> bool {
        g.bit().is_some_and(|b| self.0 & (1 << b) != 0)
    }

    /// The groups in the set, in bit order.
    pub fn groups(self) -> Vec<Group> {
        Group::SELECTABLE
            .iter()
            .copied()
            .filter(|g| self.contains(*g))
            .collect()
    }

    /// The table code, at least five digits, most significant bit first (e.g. `00101`).
    pub fn code(self) -> String {
        let width = if self.0 >= 64 {
            7
        } else if self.0 >= 32 {
            6
        } else {
            5
        };
        format!("{:0width$b}", self.0, width = width)
    }

    /// Parses a selection: a bit code (`00101`) or a comma-separated list of group
    /// names (`kinematic,joint_elasticity`).
    pub fn parse(s: &str) -> Result<GroupSet> {
        let s = s.trim();
        let bad = |m: String| Error::Option(format!("--groups '{s}': {m}"));
        if s.is_empty() {
            return Err(bad("empty selection".into()));
        }
        if s.chars().all(|c| c == '0' || c == '1') {
            if s.len() > Group::SELECTABLE.len() {
                return Err(bad(format!(
                    "a bit code has at most {} digits",
                    Group::SELECTABLE.len()
                )));
            }
            let v = u32::from_str_radix(s, 2).map_err(|e| bad(e.to_string()))?;
            return Ok(GroupSet(v));
        }
        let mut v = 0;
        for name in s.split(',') {
            let name = name.trim();
            let g = Group::from_name(name).ok_or_else(|| {
                bad(format!(
                    "unknown group '{name}' (known: {})",
                    Group::SELECTABLE.map(|g| g.name()).join(", ")
                ))
            })?;
            v |= 1 << g.bit().unwrap_or(0);
        }
        Ok(GroupSet(v))
    }
}

/// What a parameter is, physically; decides its model-based scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// A length in metres.
    Length,
    /// An angle in radians.
    Angle,
}

/// One entry of the parameter vector.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Param {
    /// Stable name, e.g. `j2.alpha`, `base.x`, `tool2.z`.
    pub name: String,
    /// Group of the parameter.
    pub group: Group,
    /// Physical quantity.
    pub quantity: Quantity,
    /// Nominal value (SI).
    pub nominal: f64,
    /// Model-based scale: the change of the parameter that moves the TCP by
    /// about [`TCP_SCALE`] metres (docs/DESIGN.md §3, step 2).
    pub scale: f64,
    /// Registration parameters (base frame, tool points) are fitted under every
    /// code, since without them no error can be computed (docs/DESIGN.md §2.5).
    pub registration: bool,
}

/// The TCP displacement that a parameter change of one scale unit produces: 1 µm.
pub const TCP_SCALE: f64 = 1e-6;

/// The parameter vector's description; values live in a separate `Vec<f64>`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ParamSet {
    /// The parameters, in a stable order.
    pub params: Vec<Param>,
}

impl ParamSet {
    /// The names of the parameters at `indices`, in their order.
    pub fn names_of(&self, indices: &[usize]) -> Vec<String> {
        indices
            .iter()
            .map(|&i| self.params[i].name.clone())
            .collect()
    }
    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.params.len()
    }
    /// Whether there are no parameters.
    pub fn is_empty(&self) -> bool {
        self.params.is_empty()
    }
    /// Adds a parameter and returns its index.
    pub fn push(&mut self, p: Param) -> usize {
        self.params.push(p);
        self.params.len() - 1
    }
    /// Index of the parameter named `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.params.iter().position(|p| p.name == name)
    }
    /// The nominal values.
    pub fn nominal(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.nominal).collect()
    }
    /// The scales.
    pub fn scales(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.scale).collect()
    }
    /// Indices of the parameters fitted under `groups`: the registration
    /// parameters plus every parameter of a selected group.
    pub fn selected(&self, groups: GroupSet) -> Vec<usize> {
        self.params
            .iter()
            .enumerate()
            .filter(|(_, p)| p.registration || groups.contains(p.group))
            .map(|(i, _)| i)
            .collect()
    }
    /// Indices of the registration parameters only (code `00000`).
    pub fn registration(&self) -> Vec<usize> {
        self.selected(GroupSet(0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_map_as_in_design() {
        assert_eq!(Group::Kinematic.bit(), Some(0));
        assert_eq!(Group::Transmission.bit(), Some(1));
        assert_eq!(Group::JointElasticity.bit(), Some(2));
        assert_eq!(Group::LinkElasticity.bit(), Some(3));
        assert_eq!(Group::Eccentricity.bit(), Some(4));
        assert_eq!(Group::Backlash.bit(), Some(5));
        assert_eq!(Group::Approach.bit(), Some(6));
        assert_eq!(Group::Structural.bit(), None);
        assert_eq!(GroupSet(0b1000001).code(), "1000001");
        assert_eq!(
            GroupSet::parse("kinematic,approach").unwrap(),
            GroupSet(0b1000001)
        );
        assert_eq!(
            GroupSet::parse("00101").unwrap().groups(),
            vec![Group::Kinematic, Group::JointElasticity]
        );
        assert_eq!(
            GroupSet::parse("kinematic,joint_elasticity").unwrap(),
            GroupSet::parse("00101").unwrap()
        );
        assert_eq!(GroupSet(0b10011).code(), "10011");
        assert_eq!(GroupSet(0b100000).code(), "100000");
        assert_eq!(GroupSet(0).code(), "00000");
    }

    #[test]
    fn bad_selections_are_errors() {
        assert!(GroupSet::parse("").is_err());
        assert!(GroupSet::parse("kinematik").is_err());
        assert!(GroupSet::parse("00000001").is_err());
        let e = GroupSet::parse("geometry").unwrap_err().to_string();
        assert!(e.contains("unknown group 'geometry'"), "{e}");
    }
}
