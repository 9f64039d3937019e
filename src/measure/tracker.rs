//! A laser tracker: one station measuring the distance and two angles to the
//! reflector, each with Gaussian noise; the point follows directly.

use crate::measure::theodolite::angles;
use crate::measure::{Capsule, blocked};
use nalgebra::{Matrix3, Point3, Vector3};
use rand::Rng;
use rand_distr::{Distribution, Normal};

/// A laser tracker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaserTracker {
    /// Position in the measuring frame (m).
    pub position: Point3<f64>,
    /// Orientation (columns: the tracker's axes in the measuring frame).
    pub rotation: Matrix3<f64>,
    /// Distance noise (m).
    pub sigma_distance: f64,
    /// Angle noise (rad).
    pub sigma_angle: f64,
}

impl LaserTracker {
    /// Measures `x` if the beam is not blocked by `obstacles`.
    pub fn measure(
        &self,
        x: &Point3<f64>,
        obstacles: &[Capsule],
        rng: &mut impl Rng,
    ) -> Option<Point3<f64>> {
        if blocked(&self.position, x, obstacles) {
            return None;
        }
        let na = Normal::new(0.0, self.sigma_angle.max(0.0)).ok()?;
        let nd = Normal::new(0.0, self.sigma_distance.max(0.0)).ok()?;
        let (hz, v) = angles(&self.position, &self.rotation, x);
        let (hz, v) = (hz + na.sample(rng), v + na.sample(rng));
        let d = (x - self.position).norm() + nd.sample(rng);
        let local = Vector3::new(v.sin() * hz.cos(), v.sin() * hz.sin(), v.cos()) * d;
        Some(self.position + self.rotation * local)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Radial spread = distance noise, tangential = distance × angle noise.
    #[test]
    fn tracker_spread() {
        let t = LaserTracker {
            position: Point3::origin(),
            rotation: Matrix3::identity(),
            sigma_distance: 10e-6,
            sigma_angle: 2e-6,
        };
        let x = Point3::new(3.0, 0.0, 0.0);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let n = 10_000;
        let pts: Vec<Point3<f64>> = (0..n)
            .map(|_| t.measure(&x, &[], &mut rng).unwrap())
            .collect();
        let sd = |f: &dyn Fn(&Point3<f64>) -> f64| {
            let m = pts.iter().map(f).sum::<f64>() / n as f64;
            (pts.iter().map(|p| (f(p) - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        };
        let (sx, sy) = (sd(&|p| p.x), sd(&|p| p.y));
        assert!((sx - 10e-6).abs() < 1e-6, "radial {sx:e}");
        assert!((sy - 6e-6).abs() < 0.6e-6, "tangential {sy:e}");
    }
}
