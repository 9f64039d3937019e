//! A system of theodolites (docs/DESIGN.md §5): each station measures the horizontal
//! angle and the zenith angle to the target with Gaussian noise; the point is
//! the least-squares intersection of the rays of the stations that see it,
//! computed with the *surveyed* station poses (the true ones differ by the
//! set-up error). A point counts as measured only if at least two stations
//! see it.

use crate::measure::{Capsule, blocked};
use nalgebra::{Matrix3, Point3, Vector3};
use rand::Rng;
use rand_distr::{Distribution, Normal};

/// One theodolite station.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Station {
    /// True position in the measuring frame (m).
    pub position: Point3<f64>,
    /// True orientation: columns are the station's axes in the measuring frame
    /// (z up along the standing axis, x the zero of the horizontal circle).
    pub rotation: Matrix3<f64>,
    /// Surveyed position (what the system computes with).
    pub surveyed_position: Point3<f64>,
    /// Surveyed orientation.
    pub surveyed_rotation: Matrix3<f64>,
}

/// The theodolite system.
#[derive(Debug, Clone, PartialEq)]
pub struct TheodoliteSystem {
    /// Stations.
    pub stations: Vec<Station>,
    /// Standard deviation of each measured angle (rad).
    pub sigma_angle: f64,
}

/// Horizontal and zenith angle of `x` seen from a station (pose `p`, `r`).
pub fn angles(p: &Point3<f64>, r: &Matrix3<f64>, x: &Point3<f64>) -> (f64, f64) {
    let d = r.transpose() * (x - p);
    (d.y.atan2(d.x), (d.x * d.x + d.y * d.y).sqrt().atan2(d.z))
}

/// Least-squares intersection of rays `(origin, unit direction)`:
/// `Σ (I − u uᵀ) X = Σ (I − u uᵀ) p`; `None` if the rays are (near) parallel.
pub fn intersect(rays: &[(Point3<f64>, Vector3<f64>)]) -> Option<Point3<f64>> {
    let mut a = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for (p, u) in rays {
        let m = Matrix3::identity() - u * u.transpose();
        a += m;
        b += m * p.coords;
    }
    let svd = a.svd(false, false);
    if svd.singular_values.min() < 1e-9 * svd.singular_values.max() {
        return None;
    }
    a.lu().solve(&b).map(Point3::from)
}

impl TheodoliteSystem {
    /// The measured point from angle readings `(station, hz, zenith)`.
    pub fn triangulate(&self, readings: &[(usize, f64, f64)]) -> Option<Point3<f64>> {
        let rays: Vec<(Point3<f64>, Vector3<f64>)> = readings
            .iter()
            .map(|&(s, hz, v)| {
                let st = &self.stations[s];
                let local = Vector3::new(v.sin() * hz.cos(), v.sin() * hz.sin(), v.cos());
                (st.surveyed_position, st.surveyed_rotation * local)
            })
            .collect();
        intersect(&rays)
    }

    /// Measures the true point `x`: noisy angles from every station whose line
    /// of sight is free of `obstacles`; `None` unless at least two see it.
    pub fn measure(
        &self,
        x: &Point3<f64>,
        obstacles: &[Capsule],
        rng: &mut impl Rng,
    ) -> Option<Point3<f64>> {
        let noise = Normal::new(0.0, self.sigma_angle.max(0.0)).ok()?;
        let mut readings = Vec::new();
        for (i, st) in self.stations.iter().enumerate() {
            if blocked(&st.position, x, obstacles) {
                continue;
            }
            let (hz, v) = angles(&st.position, &st.rotation, x);
            readings.push((i, hz + noise.sample(rng), v + noise.sample(rng)));
        }
        if readings.len() < 2 {
            return None;
        }
        self.triangulate(&readings)
    }

    /// Predicted covariance of a measured point (no set-up error, all
    /// stations seeing it): `J Σ Jᵀ` with `J` the derivative of the
    /// intersection with respect to the angles (central differences).
    pub fn predicted_covariance(&self, x: &Point3<f64>) -> Matrix3<f64> {
        let base: Vec<(usize, f64, f64)> = self
            .stations
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let (h, v) = angles(&s.surveyed_position, &s.surveyed_rotation, x);
                (i, h, v)
            })
            .collect();
        let mut cov = Matrix3::zeros();
        let h = 1e-7;
        for k in 0..2 * base.len() {
            let mut plus = base.clone();
            let mut minus = base.clone();
            let (s, c) = (k / 2, k % 2);
            if c == 0 {
                plus[s].1 += h;
                minus[s].1 -= h;
            } else {
                plus[s].2 += h;
                minus[s].2 -= h;
            }
            if let (Some(a), Some(b)) = (self.triangulate(&plus), self.triangulate(&minus)) {
                let col = (a - b) / (2.0 * h);
                cov += col * col.transpose() * self.sigma_angle.powi(2);
            }
        }
        cov
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn rot_z(a: f64) -> Matrix3<f64> {
        *nalgebra::Rotation3::from_euler_angles(0.0, 0.0, a).matrix()
    }

    fn system() -> TheodoliteSystem {
        let st = |x: f64, y: f64, a: f64| Station {
            position: Point3::new(x, y, 1.5),
            rotation: rot_z(a),
            surveyed_position: Point3::new(x, y, 1.5),
            surveyed_rotation: rot_z(a),
        };
        TheodoliteSystem {
            stations: vec![st(0.0, -3.0, 0.0), st(0.0, 3.0, 0.5), st(-3.0, 0.0, -0.3)],
            sigma_angle: 1f64.to_radians() / 3600.0, // 1″
        }
    }

    /// 10 000 noisy measurements of one point: the empirical spread matches
    /// the predicted σ (error propagation) within 10 %.
    #[test]
    fn triangulation_spread_matches_the_prediction() {
        let sys = system();
        let x = Point3::new(2.0, 0.5, 1.2);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let pts: Vec<Point3<f64>> = (0..10_000)
            .map(|_| sys.measure(&x, &[], &mut rng).unwrap())
            .collect();
        let mean = pts.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / pts.len() as f64;
        let mut cov = Matrix3::zeros();
        for p in &pts {
            let d = p.coords - mean;
            cov += d * d.transpose();
        }
        cov /= (pts.len() - 1) as f64;
        let pred = sys.predicted_covariance(&x);
        for a in 0..3 {
            let (e, p) = (cov[(a, a)].sqrt(), pred[(a, a)].sqrt());
            assert!(
                (e - p).abs() < 0.1 * p,
                "axis {a}: empirical σ {e:e} m, predicted {p:e} m"
            );
        }
        assert!(
            (mean - x.coords).norm() < 5.0 * pred.trace().sqrt() / 100.0,
            "unbiased"
        );
    }

    /// A target hidden behind a link from all but one station is unmeasured.
    #[test]
    fn hidden_target_is_not_measured() {
        let sys = system();
        let x = Point3::new(2.0, 0.5, 1.2);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        // A link right in front of the target, seen from the two y stations.
        let wall = [
            Capsule {
                a: Point3::new(1.0, 0.3, 0.0),
                b: Point3::new(3.0, 0.3, 3.0),
                radius: 0.15,
            },
            Capsule {
                a: Point3::new(1.0, 0.8, 0.0),
                b: Point3::new(3.0, 0.8, 3.0),
                radius: 0.15,
            },
        ];
        assert!(sys.measure(&x, &wall, &mut rng).is_none());
        assert!(
            sys.measure(&x, &wall[..1], &mut rng).is_some(),
            "two stations still see it"
        );
    }
}
