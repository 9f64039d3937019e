//! The robot-class rule of `bench init` (docs/DESIGN.md §4.2): what a user
//! has before any calibration of their robot — its size sets the link radii,
//! the masses a description lacks, the joint stiffness and the tolerances of
//! the true robots. Fixed from published sources other than the two real
//! robots the predictions are checked against (the IRB 120 and TIAGo).

use crate::model::polygon::{JointKind, Polygon};

/// The robot's reach (m): the length of its chain at the zero position,
/// the distances between consecutive joints' axis points and from the last
/// to the first measured point (an upper bound of the distance the tool
/// reaches from the first joint).
pub fn reach(p: &Polygon) -> f64 {
    let mut pts: Vec<nalgebra::Point3<f64>> = p.joints.iter().map(|j| j.point).collect();
    if let Some(t) = p.tools.first() {
        pts.push(t.point);
    }
    pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

/// The links' lengths at the zero position: joint `i`'s axis point to the
/// next one's (the last to the first measured point).
pub fn link_lengths(p: &Polygon) -> Vec<f64> {
    let n = p.joints.len();
    (0..n)
        .map(|i| {
            let end = if i + 1 < n {
                Some(p.joints[i + 1].point)
            } else {
                p.tools.first().map(|t| t.point)
            };
            end.map_or(0.0, |e| (e - p.joints[i].point).norm())
        })
        .collect()
}

/// Capsule radius of a link whose description gives no collision
/// geometry: 5 % of the reach, within 10–150 mm, to the millimetre. Robot
/// arms' link housings are about a tenth of the reach across (the KR 150
/// class: 0.26 m housings at 2.7 m; cobots of 0.85 m: 0.09 m tubes).
pub fn default_link_radius(reach: f64) -> f64 {
    ((0.05 * reach).clamp(0.01, 0.15) * 1000.0).round() / 1000.0
}

/// The total mass (kg) of an industrial arm of reach `reach` (m), for a
/// description without inertials: `M = 100 kg · (reach / 1 m)^2.5`, a fit
/// to manufacturers' specifications (ABB IRB 1200 0.7 m 52 kg, IRB 1600
/// 1.2 m 250 kg, IRB 2600 1.65 m 272 kg, IRB 4600 2.05 m 425 kg; KUKA KR 6
/// R900 0.9 m 52 kg, KR 16 1.61 m 235 kg, KR 150 R2700 2.7 m 1068 kg:
/// within a factor 1.6 of every one). Collaborative arms are lighter (a
/// 0.85 m cobot weighs ~20 kg); their descriptions carry inertials.
pub fn arm_mass(reach: f64) -> f64 {
    100.0 * reach.powf(2.5)
}

/// Share of the robot's mass that moves (the fixed base frame carries the
/// rest: ~25 %, as the KR 150's 250 of 1070 kg).
pub const MOVING_SHARE: f64 = 0.75;

/// Link masses estimated from the reach: the moving mass spread over the
/// links in proportion to `length + 0.1 · reach` (a zero-length wrist link
/// still carries a motor), each at its link's middle.
pub fn estimated_masses(p: &Polygon) -> Vec<(f64, nalgebra::Point3<f64>)> {
    let r = reach(p);
    let len = link_lengths(p);
    let w: Vec<f64> = len.iter().map(|l| l + 0.1 * r).collect();
    let total: f64 = w.iter().sum();
    let m = MOVING_SHARE * arm_mass(r);
    let n = p.joints.len();
    (0..n)
        .map(|i| {
            let a = p.joints[i].point;
            let b = if i + 1 < n {
                p.joints[i + 1].point
            } else {
                p.tools.first().map_or(a, |t| t.point)
            };
            (m * w[i] / total, nalgebra::center(&a, &b))
        })
        .collect()
}

/// Joint stiffness per unit of the joint's typical gravity load (rad⁻¹):
/// reducer data sheets put the output stiffness at about 1000 × the rated
/// torque per radian (RV reducers and strain-wave gears alike: 1 mrad of
/// wind-up at rated torque), and drives are rated at about twice the static
/// gravity load of their joint at full payload (the rest is acceleration):
/// `k_i = 2000 rad⁻¹ · τ_typ,i`. The paper's class (the bundled KR 150-like
/// robot, whose stiffness comes from the KR 240 identifications of Abele et
/// al. 2007 and Dumas et al. 2011) lies within a factor 3 of it.
pub const STIFFNESS_PER_LOAD: f64 = 2000.0;

/// Lowest stiffness the rule gives (N·m/rad, N/m): below it a joint's
/// gravity load is too small to set one.
pub const MIN_STIFFNESS: f64 = 100.0;

/// The ISO 2768-m permissible deviation (mm) of a length `l` (mm) —
/// the general tolerance of machined parts that carry no tighter one.
pub fn iso2768_m(l_mm: f64) -> f64 {
    match l_mm {
        l if l <= 30.0 => 0.2,
        l if l <= 120.0 => 0.3,
        l if l <= 400.0 => 0.5,
        l if l <= 1000.0 => 0.8,
        l if l <= 2000.0 => 1.2,
        _ => 2.0,
    }
}

/// Mastering repeatability of a joint zero (°, σ): resolver marks, dial
/// gauges and electronic mastering tools repeat within a few hundredths of
/// a degree.
pub const MASTERING_DEG: f64 = 0.03;

/// The truth's tolerances by size, each with where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct SizeTolerances {
    /// Axis positions and points (mm, σ).
    pub length_mm: f64,
    /// Axis directions (°, σ).
    pub angle_deg: f64,
    /// Joint zero offsets (°, σ).
    pub offset_deg: f64,
    /// The typical link length the rule used (m).
    pub link_m: f64,
}

/// The tolerances of a robot of these links: positions σ = the ISO 2768-m
/// deviation of the median link length / 3 (±3σ); directions σ = that over
/// the link length (a bearing seat's position error across its link);
/// zero offsets σ = √(direction² + mastering²).
pub fn size_tolerances(p: &Polygon) -> SizeTolerances {
    let mut l: Vec<f64> = link_lengths(p).into_iter().filter(|l| *l > 1e-3).collect();
    l.sort_by(f64::total_cmp);
    let link = if l.is_empty() { 0.3 } else { l[l.len() / 2] };
    let length_mm = iso2768_m(link * 1e3) / 3.0;
    let angle_deg = (length_mm * 1e-3 / link).to_degrees();
    let offset_deg = (angle_deg.powi(2) + MASTERING_DEG.powi(2)).sqrt();
    SizeTolerances {
        length_mm: round_sig(length_mm, 2),
        angle_deg: round_sig(angle_deg, 2),
        offset_deg: round_sig(offset_deg, 2),
        link_m: link,
    }
}

/// `v` to `digits` significant digits.
pub fn round_sig(v: f64, digits: i32) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    // Through the decimal text: `(v / f).round() * f` leaves a binary
    // residue (0.41 as 0.41000000000000003) that the written files show.
    let d = (digits - 1).max(0) as usize;
    format!("{v:.d$e}").parse().unwrap_or(v)
}

/// Whether every joint is revolute (the rule's stiffness is per radian).
pub fn all_revolute(p: &Polygon) -> bool {
    p.joints.iter().all(|j| j.kind == JointKind::Revolute)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mass fit stays within a factor 1.6 of every specification it
    /// lists; the tolerances follow ISO 2768-m.
    #[test]
    fn the_class_rule_reproduces_its_sources() {
        for (reach, kg) in [
            (0.7, 52.0),
            (1.2, 250.0),
            (1.65, 272.0),
            (2.05, 425.0),
            (0.9, 52.0),
            (1.61, 235.0),
            (2.7, 1068.0),
        ] {
            let r = arm_mass(reach) / kg;
            assert!((1.0 / 1.6..=1.6).contains(&r), "{reach} m: {r}");
        }
        assert_eq!(iso2768_m(300.0), 0.5);
        assert_eq!(iso2768_m(1150.0), 1.2);
        assert_eq!(default_link_radius(0.65), 0.033);
        assert_eq!(default_link_radius(5.0), 0.15);
        assert_eq!(round_sig(0.016666, 2), 0.017);
    }
}
