//! Spatial-vector helpers (Featherstone, *Rigid Body Dynamics Algorithms*, ch. 2), motion
//! vectors [ω; v], force vectors [n; f].

use nalgebra::{Matrix3, Vector3, Vector6};

/// Angular part of a spatial vector.
#[inline]
pub fn ang(v: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// Linear part of a spatial vector.
#[inline]
pub fn lin(v: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(v[3], v[4], v[5])
}

/// [a; b].
#[inline]
pub fn join(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// Motion cross product u × w = [ωu × ωw; ωu × vw + vu × ωw].
#[inline]
pub fn cross_motion(u: &Vector6<f64>, w: &Vector6<f64>) -> Vector6<f64> {
    let (wu, vu) = (ang(u), lin(u));
    let (ww, vw) = (ang(w), lin(w));
    join(&wu.cross(&ww), &(wu.cross(&vw) + vu.cross(&ww)))
}

/// Force cross product u ×* f = [ωu × n + vu × f; ωu × f].
#[inline]
pub fn cross_force(u: &Vector6<f64>, f: &Vector6<f64>) -> Vector6<f64> {
    let (wu, vu) = (ang(u), lin(u));
    let (n, fl) = (ang(f), lin(f));
    join(&(wu.cross(&n) + vu.cross(&fl)), &wu.cross(&fl))
}

/// The inverse of [`motion_to_parent`]: [Rᵀ ω; Rᵀ (v - p × ω)].
#[inline]
pub fn motion_to_child(r: &Matrix3<f64>, p: &Vector3<f64>, m: &Vector6<f64>) -> Vector6<f64> {
    let w = ang(m);
    join(
        &(r.transpose() * w),
        &(r.transpose() * (lin(m) - p.cross(&w))),
    )
}

/// A force vector given in the child frame (rotation `r`, origin `p` in the parent),
/// expressed in the parent frame: [R n + p × R f; R f].
#[inline]
pub fn force_to_parent(r: &Matrix3<f64>, p: &Vector3<f64>, f: &Vector6<f64>) -> Vector6<f64> {
    let fl = r * lin(f);
    join(&(r * ang(f) + p.cross(&fl)), &fl)
}

/// Rotation by `angle` about the unit `axis` (Rodrigues):
/// R = cos 1 + sin [a]× + (1 - cos) a aᵀ, written out entry by entry (no matrix product).
#[inline]
pub fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = crate::math::sin_cos(angle);
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    let (tx, ty, tz) = (t * x, t * y, t * z);
    let (sx, sy, sz) = (s * x, s * y, s * z);
    Matrix3::new(
        tx * x + c,
        tx * y - sz,
        tx * z + sy,
        tx * y + sz,
        ty * y + c,
        ty * z - sx,
        tx * z - sy,
        ty * z + sx,
        tz * z + c,
    )
}
