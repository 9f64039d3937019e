//! Elementary transforms `Rx Ry Rz Tx Ty Tz` (docs/DESIGN.md §2.1) and rigid frames.
//!
//! A frame is stored as a rotation matrix and an origin, both expressed in the
//! measuring system's frame. Applying an elementary transform of value `v`
//! right-multiplies the frame: `F ← F · E(v)`.
//!
//! Derivative of a point `P` that is carried by all transforms after `E` with
//! respect to `v` (exact, not linearised): for a rotation about local axis `u`
//! at a frame with rotation `R` and origin `o`, `∂P/∂v = (R u) × (P − o)`; for
//! a translation along `u`, `∂P/∂v = R u`.

use nalgebra::{Matrix3, Point3, Rotation3, Vector3};

/// A coordinate axis of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// x axis.
    X,
    /// y axis.
    Y,
    /// z axis.
    Z,
}

impl Axis {
    /// Index 0, 1, 2 of the axis.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
    /// The unit vector of the axis.
    pub fn unit(self) -> Vector3<f64> {
        let mut v = Vector3::zeros();
        v[self.index()] = 1.0;
        v
    }
}

/// Signed angle from `a` to `b` about the unit `axis`,
/// `atan2((a × b)·axis, a·b)`: the rotation about `axis` that turns `a` into
/// `b` when both are ⟂ `axis` (project them first with [`perpendicular`]).
pub fn signed_angle(a: &Vector3<f64>, b: &Vector3<f64>, axis: &Vector3<f64>) -> f64 {
    a.cross(b).dot(axis).atan2(a.dot(b))
}

/// The component of `a` perpendicular to the unit `axis`.
pub fn perpendicular(a: &Vector3<f64>, axis: &Vector3<f64>) -> Vector3<f64> {
    a - axis * a.dot(axis)
}

/// An elementary transform: a rotation about, or a translation along, a frame axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Elementary {
    /// `R_u(v)`: rotation by `v` radians about axis `u`.
    Rot(Axis),
    /// `T_u(v)`: translation by `v` metres along axis `u`.
    Trans(Axis),
}

/// A rigid frame: rotation `rot` (columns = frame axes) and `origin`, in the measuring frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Rotation matrix whose columns are the frame's x, y, z axes.
    pub rot: Matrix3<f64>,
    /// Origin of the frame.
    pub origin: Point3<f64>,
}

impl Default for Frame {
    fn default() -> Self {
        Frame::identity()
    }
}

impl Frame {
    /// The identity frame.
    pub fn identity() -> Self {
        Frame {
            rot: Matrix3::identity(),
            origin: Point3::origin(),
        }
    }

    /// Frame from origin and rotation.
    pub fn new(rot: Matrix3<f64>, origin: Point3<f64>) -> Self {
        Frame { rot, origin }
    }

    /// Frame from a URDF-style pose: translation `xyz` and fixed-axis roll-pitch-yaw,
    /// `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let r = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
        Frame {
            rot: *r.matrix(),
            origin: Point3::new(xyz[0], xyz[1], xyz[2]),
        }
    }

    /// Roll-pitch-yaw of the rotation (inverse of [`Frame::from_xyz_rpy`]).
    pub fn rpy(&self) -> [f64; 3] {
        let r = Rotation3::from_matrix_unchecked(self.rot);
        let (a, b, c) = r.euler_angles();
        [a, b, c]
    }

    /// Frame axis `a` as a vector in the outer frame.
    pub fn axis(&self, a: Axis) -> Vector3<f64> {
        self.rot.column(a.index()).into_owned()
    }

    /// `self · other`.
    pub fn compose(&self, other: &Frame) -> Frame {
        Frame {
            rot: self.rot * other.rot,
            origin: self.origin + self.rot * other.origin.coords,
        }
    }

    /// The inverse frame.
    pub fn inverse(&self) -> Frame {
        let rt = self.rot.transpose();
        Frame {
            rot: rt,
            origin: Point3::from(-(rt * self.origin.coords)),
        }
    }

    /// Maps a point given in this frame to the outer frame.
    pub fn transform_point(&self, p: &Point3<f64>) -> Point3<f64> {
        self.origin + self.rot * p.coords
    }

    /// Right-multiplies the frame by the elementary transform `e` of value `v`.
    pub fn apply(&mut self, e: Elementary, v: f64) {
        match e {
            Elementary::Trans(a) => {
                self.origin += self.rot.column(a.index()) * v;
            }
            Elementary::Rot(a) => {
                // Rotating about local axis a mixes the two other columns.
                let (i, j) = match a {
                    Axis::X => (1, 2),
                    Axis::Y => (2, 0),
                    Axis::Z => (0, 1),
                };
                let (s, c) = v.sin_cos();
                let ci = self.rot.column(i).into_owned();
                let cj = self.rot.column(j).into_owned();
                self.rot.set_column(i, &(ci * c + cj * s));
                self.rot.set_column(j, &(cj * c - ci * s));
            }
        }
    }

    /// Returns `self · E(v)`.
    pub fn then(mut self, e: Elementary, v: f64) -> Frame {
        self.apply(e, v);
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matrix_of(e: Elementary, v: f64) -> Frame {
        let (s, c) = v.sin_cos();
        match e {
            Elementary::Trans(a) => Frame::new(Matrix3::identity(), Point3::from(a.unit() * v)),
            Elementary::Rot(Axis::X) => Frame::new(
                Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
                Point3::origin(),
            ),
            Elementary::Rot(Axis::Y) => Frame::new(
                Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
                Point3::origin(),
            ),
            Elementary::Rot(Axis::Z) => Frame::new(
                Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
                Point3::origin(),
            ),
        }
    }

    #[test]
    fn apply_matches_matrix_product() {
        let base = Frame::from_xyz_rpy([0.3, -0.2, 1.1], [0.4, -0.7, 2.0]);
        for e in [
            Elementary::Rot(Axis::X),
            Elementary::Rot(Axis::Y),
            Elementary::Rot(Axis::Z),
            Elementary::Trans(Axis::X),
            Elementary::Trans(Axis::Y),
            Elementary::Trans(Axis::Z),
        ] {
            let a = base.then(e, 0.37);
            let b = base.compose(&matrix_of(e, 0.37));
            assert!((a.rot - b.rot).norm() < 1e-14, "{e:?}");
            assert!((a.origin - b.origin).norm() < 1e-14, "{e:?}");
        }
    }

    #[test]
    fn rpy_round_trip_and_inverse() {
        let f = Frame::from_xyz_rpy([1.0, 2.0, 3.0], [0.1, 0.2, -0.3]);
        let g = Frame::from_xyz_rpy([1.0, 2.0, 3.0], f.rpy());
        assert!((f.rot - g.rot).norm() < 1e-14);
        let i = f.compose(&f.inverse());
        assert!((i.rot - Matrix3::identity()).norm() < 1e-14);
        assert!(i.origin.coords.norm() < 1e-14);
    }
}
