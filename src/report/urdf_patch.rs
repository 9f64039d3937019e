//! The user's own URDF with the identified geometry folded into the
//! `<origin>` elements of the measured chain's movable joints, a fixed joint
//! for the registered base and one per measured point — every other byte of
//! the file kept as it was.
//!
//! Each movable joint `i` of the chain has, at `q = 0`, the URDF child-link
//! frame `U_i` (root frame; the joint rotates about / slides along its `axis`
//! through `U_i`'s origin) and the model's joint frame `N_i`
//! ([`KinematicModel::joint_frames_at_zero`]: z along the axis, origin on it).
//! At the nominal parameters `C_i = N_i⁻¹ U_i` is a constant rigid transform
//! whose translation lies on `N_i`'s z axis and which maps `axis` to z, so
//! `N_i Rz(q) C_i = U_i Rot(axis, q)` for every `q`. The calibrated link frame
//! is `U_i' = N_i' C_i` (`N_i'` at the identified parameters): the forward
//! kinematics of the patched file is the calibrated model's, every link frame
//! moves only by the frame change `N_i' N_i⁻¹` its corrections make (no
//! re-parameterisation: the joint's `axis` element is unchanged), and the new
//! origin of joint `i` is `P_i'⁻¹ U_i'` with `P_i'` its parent link's
//! calibrated frame (the previous calibrated link through the file's own fixed
//! joints). Joints off the chain keep their origins and follow their parent.

use crate::error::{Error, Result};
use crate::model::KinematicModel;
use crate::model::transform::Frame;
use crate::model::urdf::{chain_path, urdf_origin, xml_escape};
use nalgebra::Point3;
use std::fmt::Write;

/// Roll, pitch, yaw of `rot` closest to `start` (the file's own angles):
/// of the two exact decompositions, `(r, p, y)` and `(r + π, π − p, y + π)`,
/// each angle shifted by whole turns toward `start`, the nearer one. (Near
/// pitch = ±90° only roll ± yaw is well defined, and a small correction can
/// move the split a lot: the rotation is the same to 1e-15.)
fn rpy_near(rot: &nalgebra::Matrix3<f64>, start: [f64; 3]) -> [f64; 3] {
    use std::f64::consts::PI;
    let (r, p, y) = nalgebra::Rotation3::from_matrix_unchecked(*rot).euler_angles();
    let toward = |v: f64, s: f64| v + (2.0 * PI) * ((s - v) / (2.0 * PI)).round();
    let best = [[r, p, y], [r + PI, PI - p, y + PI]].map(|c| {
        [
            toward(c[0], start[0]),
            toward(c[1], start[1]),
            toward(c[2], start[2]),
        ]
    });
    let dist = |c: &[f64; 3]| (0..3).map(|i| (c[i] - start[i]).powi(2)).sum::<f64>();
    if dist(&best[1]) < dist(&best[0]) {
        best[1]
    } else {
        best[0]
    }
}

/// `<origin/>` of a frame (its own roll, pitch, yaw).
fn origin(f: &Frame) -> String {
    urdf_origin(f, f.rpy())
}

/// One `<origin>` of the file the calibration changed: the joint, and the
/// xyz (m) and rpy (rad) before and after.
#[derive(Debug, Clone, PartialEq)]
pub struct OriginChange {
    /// The joint whose origin changed.
    pub joint: String,
    /// xyz as written, and as calibrated (m).
    pub xyz: ([f64; 3], [f64; 3]),
    /// rpy as written, and as calibrated (rad; the branch nearest the
    /// file's own angles).
    pub rpy: ([f64; 3], [f64; 3]),
}

/// `new` with every component within 1e-12 (relative, at least absolute)
/// of `old` set to `old` exactly: a value the calibration did not move is
/// written back as the file had it, without float noise.
fn snap(new: [f64; 3], old: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| {
        if (new[i] - old[i]).abs() <= 1e-12 * old[i].abs().max(1.0) {
            old[i]
        } else {
            new[i]
        }
    })
}

/// `<origin xyz=".." rpy=".."/>` of the values (shortest round-trip form).
fn origin_text(xyz: [f64; 3], rpy: [f64; 3]) -> String {
    let n = crate::model::urdf::urdf_number;
    format!(
        "<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>",
        n(xyz[0]),
        n(xyz[1]),
        n(xyz[2]),
        n(rpy[0]),
        n(rpy[1]),
        n(rpy[2])
    )
}

/// Byte ranges of the XML comments of `text`.
fn comments(text: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut at = 0;
    while let Some(s) = text[at..].find("<!--") {
        let s = at + s;
        let e = text[s..].find("-->").map_or(text.len(), |e| s + e + 3);
        out.push((s, e));
        at = e;
    }
    out
}

/// The value of attribute `name` in a start tag.
fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let mut at = 0;
    while let Some(i) = tag[at..].find(name) {
        let i = at + i;
        let before_ok = i > 0 && tag.as_bytes()[i - 1].is_ascii_whitespace();
        let rest = tag[i + name.len()..].trim_start();
        if before_ok && let Some(rest) = rest.strip_prefix('=') {
            let rest = rest.trim_start();
            let q = rest.chars().next()?;
            if q == '"' || q == '\'' {
                let end = rest[1..].find(q)?;
                return Some(&rest[1..1 + end]);
            }
        }
        at = i + name.len();
    }
    None
}

/// `(start, end of start tag, end of element)` of the `<joint name="…">`
/// element, outside comments.
fn find_joint(text: &str, name: &str, skip: &[(usize, usize)]) -> Option<(usize, usize, usize)> {
    let mut at = 0;
    while let Some(i) = text[at..].find("<joint") {
        let s = at + i;
        at = s + 6;
        if skip.iter().any(|&(a, b)| s >= a && s < b) {
            continue;
        }
        let next = text[at..].chars().next()?;
        if !next.is_ascii_whitespace() {
            continue;
        }
        let tag_end = s + text[s..].find('>')? + 1;
        // A kinematic joint has a type (a <transmission>'s <joint> has none).
        let tag = &text[s..tag_end];
        if attribute(tag, "name") != Some(name) || attribute(tag, "type").is_none() {
            continue;
        }
        if text[..tag_end].ends_with("/>") {
            return Some((s, tag_end, tag_end));
        }
        let end = tag_end + text[tag_end..].find("</joint>")? + "</joint>".len();
        return Some((s, tag_end, end));
    }
    None
}

/// Replaces (or inserts) the `<origin/>` of joint `name` by `new`.
fn set_origin(text: &mut String, name: &str, new: &str, file: &str) -> Result<()> {
    let skip = comments(text);
    let Some((_, tag_end, end)) = find_joint(text, name, &skip) else {
        return Err(Error::description(
            file,
            format!("cannot find the element of joint '{name}' to patch"),
        ));
    };
    let body = &text[tag_end..end];
    if let Some(o) = body.find("<origin") {
        let s = tag_end + o;
        let close = text[s..].find('>').map(|e| s + e + 1);
        let Some(mut e) = close else {
            return Err(Error::description(
                file,
                format!("joint '{name}': unterminated <origin>"),
            ));
        };
        if !text[s..e].ends_with("/>")
            && let Some(c) = text[e..].find("</origin>")
        {
            e += c + "</origin>".len();
        }
        text.replace_range(s..e, new);
    } else {
        text.insert_str(tag_end, new);
    }
    Ok(())
}

/// The calibrated URDF: `text` (the file the model was built from, chain
/// `root` → `tip`) with the identified geometry of `model` at `p` folded into
/// its joint origins, plus `measuring_frame` → root (the registered base)
/// and `<tip>` → `<point>` fixed joints for the measured points.
pub fn patch_urdf(
    text: &str,
    file: &str,
    root: Option<&str>,
    tip: Option<&str>,
    model: &KinematicModel,
    p: &[f64],
    measuring_root: bool,
) -> Result<(String, Vec<OriginChange>)> {
    let robot = urdf_rs::read_from_string(text)
        .map_err(|e| Error::description(file, format!("invalid URDF: {e}")))?;
    let (root, tip, path) = chain_path(&robot, file, root, tip)?;
    let movable: Vec<&urdf_rs::Joint> = path
        .iter()
        .copied()
        .filter(|j| j.joint_type != urdf_rs::JointType::Fixed)
        .collect();
    if movable.len() != model.chain.dof() {
        return Err(Error::description(
            file,
            format!(
                "the chain {root} → {tip} has {} movable joints, the calibrated model {}",
                movable.len(),
                model.chain.dof()
            ),
        ));
    }
    let nominal = model.params.nominal();
    // Robot-frame joint frames; the base elements cancel in the robot frame.
    let n_nom = model.joint_frames_at_zero(&nominal);
    let n_cal = model.joint_frames_at_zero(p);
    let mut out = text.to_string();
    let mut parent_cal = Frame::identity(); // calibrated frame of the current link
    let mut parent_nom = Frame::identity();
    let mut k = 0;
    let mut changes = Vec::new();
    for j in &path {
        let o = Frame::from_xyz_rpy(j.origin.xyz.0, j.origin.rpy.0);
        let u_nom = parent_nom.compose(&o);
        if j.joint_type == urdf_rs::JointType::Fixed {
            parent_nom = u_nom;
            parent_cal = parent_cal.compose(&o);
            continue;
        }
        let c = n_nom[k].inverse().compose(&u_nom);
        let u_cal = n_cal[k].compose(&c);
        let rel = parent_cal.inverse().compose(&u_cal);
        // An origin the calibration does not move is left as written.
        let moved = (rel.origin - o.origin).norm() > 1e-12 || (rel.rot - o.rot).norm() > 1e-12;
        if moved {
            let (old_xyz, old_rpy) = (j.origin.xyz.0, j.origin.rpy.0);
            let xyz = snap([rel.origin.x, rel.origin.y, rel.origin.z], old_xyz);
            let rpy = snap(rpy_near(&rel.rot, old_rpy), old_rpy);
            set_origin(&mut out, &j.name, &origin_text(xyz, rpy), file)?;
            changes.push(OriginChange {
                joint: j.name.clone(),
                xyz: (old_xyz, xyz),
                rpy: (old_rpy, rpy),
            });
        }
        parent_nom = u_nom;
        parent_cal = u_cal;
        k += 1;
    }
    // parent_cal is now the calibrated tip-link frame (robot frame, q = 0).
    let poly = model.to_polygon(p);
    let robot_frame = model.robot_frame(p);
    let mut add = String::new();
    let _ = writeln!(
        add,
        "  <!-- calbench {}: {} -->",
        env!("CARGO_PKG_VERSION"),
        if measuring_root {
            "measured points, and the registered base: measuring_frame above the robot's root (urdf-root measuring)"
        } else {
            "measured points (the registered base, the robot in the measuring frame, is in calibration.yaml; urdf-root measuring puts it here)"
        }
    );
    let existing: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    let tip_inv = parent_cal.inverse();
    for t in &poly.tools {
        let local = tip_inv.transform_point(&t.point);
        let mut name = format!("{}_measured", t.name);
        while existing.contains(&name.as_str()) {
            name.push('_');
        }
        let f = Frame::new(nalgebra::Matrix3::identity(), Point3::from(local.coords));
        let (name, tip) = (xml_escape(&name), xml_escape(&tip));
        let _ = writeln!(add, "  <link name=\"{name}\"/>");
        let _ = writeln!(
            add,
            "  <joint name=\"{name}_joint\" type=\"fixed\"><parent link=\"{tip}\"/><child link=\"{name}\"/>{}</joint>",
            origin(&f)
        );
    }
    if measuring_root {
        let mut mf = "measuring_frame".to_string();
        while existing.contains(&mf.as_str()) {
            mf.push('_');
        }
        let root = xml_escape(&root);
        let _ = writeln!(add, "  <link name=\"{mf}\"/>");
        let _ = writeln!(
            add,
            "  <joint name=\"{mf}_joint\" type=\"fixed\"><parent link=\"{mf}\"/><child link=\"{root}\"/>{}</joint>",
            origin(&robot_frame)
        );
    }
    let skip = comments(&out);
    let end = out
        .rmatch_indices("</robot>")
        .map(|(i, _)| i)
        .find(|&i| !skip.iter().any(|&(a, b)| i >= a && i < b))
        .ok_or_else(|| Error::description(file, "no </robot> end tag"))?;
    out.insert_str(end, &add);
    Ok((out, changes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn origins_are_replaced_or_inserted_and_comments_skipped() {
        let mut t = String::from(
            "<robot name=\"r\">\n<transmission><joint name=\"a\"><hardwareInterface/></joint></transmission>\n<!-- <joint name=\"a\"><origin xyz=\"9 9 9\"/></joint> -->\n<joint name='a' type=\"revolute\">\n  <origin rpy=\"0 0 0\" xyz=\"1 2 3\"></origin>\n  <axis xyz=\"0 0 1\"/>\n</joint>\n<joint name=\"b\" type=\"fixed\"><parent link=\"x\"/></joint>\n</robot>\n",
        );
        set_origin(&mut t, "a", "<origin xyz=\"4 5 6\" rpy=\"0 0 0\"/>", "f").unwrap();
        set_origin(&mut t, "b", "<origin xyz=\"7 8 9\" rpy=\"0 0 0\"/>", "f").unwrap();
        assert!(t.contains("<!-- <joint name=\"a\"><origin xyz=\"9 9 9\"/></joint> -->"));
        assert!(t.contains("<transmission><joint name=\"a\"><hardwareInterface/></joint>"));
        assert!(t.contains(
            "<joint name='a' type=\"revolute\">\n  <origin xyz=\"4 5 6\" rpy=\"0 0 0\"/>\n  <axis"
        ));
        assert!(t.contains(
            "<joint name=\"b\" type=\"fixed\"><origin xyz=\"7 8 9\" rpy=\"0 0 0\"/><parent"
        ));
        assert!(set_origin(&mut t, "c", "", "f").is_err());
    }
}
