//! The full model's forward kinematics (docs/DESIGN.md §2): motor values `h` →
//! joint values through the gear (`q = C h` plus eccentricity and the joint
//! compliance under the static loads of the nominal model) → the chain with
//! its beam deflections → the measured points in the measuring frame. The
//! identification residuals and the controller's inverse kinematics use this
//! one definition.

use crate::model::KinematicModel;
use crate::model::statics::PoseLoads;
use nalgebra::Point3;

impl KinematicModel {
    /// Whether beam deflections must be applied at `p` (some beam compliance
    /// non-zero, or one of them in `cols`, the parameters differentiated);
    /// skipping them otherwise is exact.
    pub fn beams_active(&self, p: &[f64], cols: &[usize]) -> bool {
        self.beam_params.iter().any(|&(a, b)| {
            p[a] != 0.0
                || b.is_some_and(|b| p[b] != 0.0)
                || cols.contains(&a)
                || b.is_some_and(|b| cols.contains(&b))
        })
    }

    /// Beam sub-element values at `p` for the loads of one pose: bending
    /// compliance × bending load plus torsion compliance × torsion load.
    pub fn beam_values(&self, p: &[f64], loads: &PoseLoads, out: &mut Vec<[f64; 6]>) {
        out.clear();
        for (&(kxy, kz), (bend, tors)) in self.beam_params.iter().zip(&loads.beams) {
            let (a, b) = (p[kxy], kz.map_or(0.0, |k| p[k]));
            let mut v = [0.0; 6];
            for c in 0..6 {
                v[c] = a * bend[c] + b * tors[c];
            }
            out.push(v);
        }
    }

    /// Every measured point at motor values `h` under parameters `p`, in the
    /// measuring frame (m); the loads are those of the nominal model, as in
    /// the identification.
    pub fn points(&self, p: &[f64], h: &[f64]) -> Vec<Point3<f64>> {
        self.points_approached(p, h, &[])
    }

    /// [`KinematicModel::points`] with the approach directions `d` of the
    /// pose (per joint the sign of its last move, −1, 0 or +1; empty: all
    /// unknown), which the approach-direction terms `h_j · d_j` act on.
    pub fn points_approached(&self, p: &[f64], h: &[f64], d: &[f64]) -> Vec<Point3<f64>> {
        let loads = self.loads_at(&self.params.nominal(), h);
        let beams_on = self.beams_active(p, &[]);
        let prep = self.chain.prepare(p, beams_on);
        let mut q = vec![0.0; self.chain.dof()];
        self.gear
            .joint_values(p, h, &loads.joint, &loads.sign, d, &mut q, None);
        let mut bv = Vec::new();
        if beams_on {
            self.beam_values(p, &loads, &mut bv);
        }
        let f = prep.flange(&q, &bv);
        self.chain
            .tools
            .iter()
            .map(|t| {
                f.transform_point(&Point3::new(p[t.params[0]], p[t.params[1]], p[t.params[2]]))
            })
            .collect()
    }

    /// Point `k` of [`KinematicModel::points`].
    pub fn point(&self, p: &[f64], h: &[f64], k: usize) -> Point3<f64> {
        self.points(p, h)[k]
    }
}
