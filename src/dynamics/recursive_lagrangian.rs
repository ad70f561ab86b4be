//! The DH-based recursive Lagrangian inverse dynamics of SPEC §3 (Xiang, Arora & Abdel-Malek
//! 2009): 4×4 homogeneous transforms from the DH table, pseudo-inertia matrices, a forward
//! recursion for the global position/velocity/acceleration matrices A, B, C and a backward
//! recursion for D, E, F (G is zero: no external moments act on the model). External forces —
//! the box at the grip and the GRF on the foot — enter as forces f_k on links.
//!
//! This is the independent reference the fast planar Newton–Euler of [`super::newton_euler`] is
//! tested against; it shares no kinematics code with it (only the model's numbers). Coordinates
//! are the world frame of the DH table's base: homogeneous (X lateral, Y up, Z forward, 1).

use super::ground::{FootPart, GroundReaction, MIN_VERTICAL_GRF_N};
use super::kinematics::JointState;
use crate::model::{DhRow, Dof, Model, SegmentId, NDOF};
use crate::{Real, GRAVITY_M_S2};

/// A 4×4 matrix, row-major.
pub type Mat4<T> = [[T; 4]; 4];
/// A homogeneous 4-vector.
pub type Vec4<T> = [T; 4];

fn zero4<T: Real>() -> Mat4<T> {
    [[T::from(0.0); 4]; 4]
}

/// Matrix product a·b.
#[inline]
pub fn mat_mul<T: Real>(a: &Mat4<T>, b: &Mat4<T>) -> Mat4<T> {
    let mut c = zero4::<T>();
    for (i, row) in c.iter_mut().enumerate() {
        for (j, cij) in row.iter_mut().enumerate() {
            let mut s = a[i][0] * b[0][j];
            for k in 1..4 {
                s += a[i][k] * b[k][j];
            }
            *cij = s;
        }
    }
    c
}

/// Matrix–vector product a·v.
#[inline]
pub fn mat_vec<T: Real>(a: &Mat4<T>, v: &Vec4<T>) -> Vec4<T> {
    std::array::from_fn(|i| a[i][0] * v[0] + a[i][1] * v[1] + a[i][2] * v[2] + a[i][3] * v[3])
}

fn add<T: Real>(a: &Mat4<T>, b: &Mat4<T>) -> Mat4<T> {
    std::array::from_fn(|i| std::array::from_fn(|j| a[i][j] + b[i][j]))
}

fn scale<T: Real>(a: &Mat4<T>, s: T) -> Mat4<T> {
    std::array::from_fn(|i| std::array::from_fn(|j| a[i][j] * s))
}

/// The DH transform T = Rz(θ)·Tz(d)·Tx(a)·Rx(α) of `row` at joint value `x` (added to d for a
/// prismatic joint, to θ for a revolute one).
pub fn dh_transform<T: Real>(row: &DhRow, x: T) -> Mat4<T> {
    let zero = T::from(0.0);
    let one = T::from(1.0);
    let (theta, d) = if row.prismatic {
        (T::from(row.theta_rad), x + row.d_m)
    } else {
        (x + row.theta_rad, T::from(row.d_m))
    };
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = row.alpha_rad.sin_cos();
    let a = row.a_m;
    [
        [ct, -(st * ca), st * sa, ct * a],
        [st, ct * ca, -(ct * sa), st * a],
        [zero, T::from(sa), T::from(ca), d],
        [zero, zero, zero, one],
    ]
}

/// Q·M with Q the DH derivative operator of the joint (∂T/∂q = Q·T): for a revolute joint
/// Q = [[0,−1,0,0],[1,0,0,0],0,0] (rows of M mixed), for a prismatic joint Q has a single 1 at
/// (2,3).
fn q_times<T: Real>(prismatic: bool, m: &Mat4<T>) -> Mat4<T> {
    let zero = T::from(0.0);
    if prismatic {
        [[zero; 4], [zero; 4], m[3], [zero; 4]]
    } else {
        [
            std::array::from_fn(|j| -m[1][j]),
            m[0],
            [zero; 4],
            [zero; 4],
        ]
    }
}

/// Global transforms A_i (frame i → world) of all 10 DH frames at coordinates `q`. Frame i's
/// origin is the distal end of link i: hip (β), shoulder, elbow, grip, knee, ankle, MTP, toe.
pub fn frame_transforms<T: Real>(model: &Model, q: &[T; NDOF]) -> [Mat4<T>; NDOF] {
    let mut a = [zero4::<T>(); NDOF];
    for i in 0..NDOF {
        let row = &model.dh[i];
        let t = dh_transform(row, q[i]);
        a[i] = match row.parent {
            None => t,
            Some(p) => mat_mul(&a[p], &t),
        };
    }
    a
}

/// World position `[z, y]` (forward, up) of a homogeneous world point.
#[inline]
pub fn planar<T: Real>(p: &Vec4<T>) -> [T; 2] {
    [p[2], p[1]]
}

/// Inverse of a rigid homogeneous transform.
fn rigid_inverse<T: Real>(a: &Mat4<T>) -> Mat4<T> {
    let zero = T::from(0.0);
    let mut r = zero4::<T>();
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = a[j][i];
        }
        r[i][3] = -(a[0][i] * a[0][3] + a[1][i] * a[1][3] + a[2][i] * a[2][3]);
    }
    r[3] = [zero, zero, zero, T::from(1.0)];
    r
}

/// Result of the recursive Lagrangian at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RlInverseDynamics<T> {
    /// Generalised forces with nothing touching the ground, N / N·m.
    pub tau_free: [T; NDOF],
    /// Generalised forces with the GRF applied on the foot at the ZMP (global entries ≈ 0).
    pub tau: [T; NDOF],
    /// Ground reaction and ZMP, computed from the 3D world frame of the DH chain.
    pub grf: GroundReaction<T>,
}

/// The recursive quantities of the forward pass.
struct Forward<T> {
    t: [Mat4<T>; NDOF],
    a: [Mat4<T>; NDOF],
    c: [Mat4<T>; NDOF],
    /// ∂A_i/∂q_i = A_{i−1}·∂T_i/∂q_i.
    da: [Mat4<T>; NDOF],
}

fn forward<T: Real>(model: &Model, s: &JointState<T>) -> Forward<T> {
    let z = zero4::<T>();
    let mut f = Forward {
        t: [z; NDOF],
        a: [z; NDOF],
        c: [z; NDOF],
        da: [z; NDOF],
    };
    let mut b = [z; NDOF];
    let mut ident = z;
    for (i, r) in ident.iter_mut().enumerate() {
        r[i] = T::from(1.0);
    }
    for i in 0..NDOF {
        let row = &model.dh[i];
        let t = dh_transform(row, s.q[i]);
        let dt = q_times(row.prismatic, &t);
        let ddt = q_times(row.prismatic, &dt);
        let (ap, bp, cp) = match row.parent {
            None => (ident, z, z),
            Some(p) => (f.a[p], b[p], f.c[p]),
        };
        let (qd, qdd) = (s.qd[i], s.qdd[i]);
        let ap_dt = mat_mul(&ap, &dt);
        f.a[i] = mat_mul(&ap, &t);
        b[i] = add(&mat_mul(&bp, &t), &scale(&ap_dt, qd));
        // C_i = C_p T + 2 B_p T' q̇ + A_p T'' q̇² + A_p T' q̈.
        let c1 = mat_mul(&cp, &t);
        let c2 = scale(&mat_mul(&bp, &dt), qd * 2.0);
        let c3 = scale(&mat_mul(&ap, &ddt), qd * qd);
        let c4 = scale(&ap_dt, qdd);
        f.c[i] = add(&add(&c1, &c2), &add(&c3, &c4));
        f.da[i] = ap_dt;
        f.t[i] = t;
    }
    f
}

/// The segment carried by DH link i (links 0–2, the global DOF, are massless).
fn link_segment(i: usize) -> Option<SegmentId> {
    if i >= 3 {
        Some(SegmentId::ALL[i - 3])
    } else {
        None
    }
}

/// Subtract the generalised forces of an external force `f` (world, homogeneous direction)
/// acting at the point `r` (homogeneous, in frame k) of link k: τ_i −= fᵀ ∂A_i/∂q_i F_i for
/// every joint i on the path from the root to k, with F_k = r and F_i = T_{i+1} F_{i+1}.
fn apply_force<T: Real>(
    model: &Model,
    fw: &Forward<T>,
    tau: &mut [T; NDOF],
    k: usize,
    r: Vec4<T>,
    f: Vec4<T>,
) {
    let mut i = k;
    let mut fi = r;
    loop {
        let w = mat_vec(&fw.da[i], &fi);
        tau[i] -= f[0] * w[0] + f[1] * w[1] + f[2] * w[2] + f[3] * w[3];
        match model.dh[i].parent {
            None => break,
            Some(p) => {
                fi = mat_vec(&fw.t[i], &fi);
                i = p;
            }
        }
    }
}

/// Recursive Lagrangian inverse dynamics with a box of `box_mass_kg` (point mass at the grip,
/// force m_box·(g − a_hand) on the forearm link) and the GRF applied to the foot at the ZMP.
pub fn inverse_dynamics_rl<T: Real>(
    model: &Model,
    state: &JointState<T>,
    box_mass_kg: T,
) -> RlInverseDynamics<T> {
    let zero = T::from(0.0);
    let fw = forward(model, state);
    let g: Vec4<T> = [zero, T::from(-GRAVITY_M_S2), zero, zero];

    // Backward recursion for D and E; children before parents (every DH parent index is
    // smaller than its child's, so a reverse sweep visits children first).
    let mut d = [zero4::<T>(); NDOF];
    let mut e = [[zero; 4]; NDOF];
    for i in (0..NDOF).rev() {
        if let Some(seg) = link_segment(i) {
            let s = model.segment(seg);
            let inertia = s.pseudo_inertia();
            let ij: Mat4<T> =
                std::array::from_fn(|r| std::array::from_fn(|c| T::from(inertia[r][c])));
            let ct: Mat4<T> = std::array::from_fn(|r| std::array::from_fn(|c| fw.c[i][c][r]));
            d[i] = add(&d[i], &mat_mul(&ij, &ct));
            let com = s.com_in_dh_frame();
            for r in 0..4 {
                e[i][r] += T::from(s.mass_kg * com[r]);
            }
        }
        if let Some(p) = model.dh[i].parent {
            let td = mat_mul(&fw.t[i], &d[i]);
            d[p] = add(&d[p], &td);
            let te = mat_vec(&fw.t[i], &e[i]);
            for r in 0..4 {
                e[p][r] += te[r];
            }
        }
    }
    let mut tau_free = [zero; NDOF];
    for i in 0..NDOF {
        let m = mat_mul(&fw.da[i], &d[i]);
        let trace = m[0][0] + m[1][1] + m[2][2] + m[3][3];
        let ge = mat_vec(&fw.da[i], &e[i]);
        tau_free[i] = trace - (g[0] * ge[0] + g[1] * ge[1] + g[2] * ge[2]);
    }

    // The box: external force m_box (g − a_hand) at the grip, the origin of the forearm frame.
    let fa = Dof::Elbow.index();
    let origin: Vec4<T> = [zero, zero, zero, T::from(1.0)];
    let a_hand = mat_vec(&fw.c[fa], &origin);
    let f_box: Vec4<T> = std::array::from_fn(|r| (g[r] - a_hand[r]) * box_mass_kg);
    apply_force(model, &fw, &mut tau_free, fa, origin, f_box);

    // GRF = (τ_z, τ_y) in world (Z, Y); its point on the ground (Y = 0) from the β moment about
    // the hip: (p − hip) × F along +X equals τ_β.
    let beta = Dof::Beta.index();
    let hip = mat_vec(&fw.a[beta], &origin);
    let (fz, fy) = (tau_free[Dof::Z.index()], tau_free[Dof::Y.index()]);
    let lifts_off = fy.re() <= MIN_VERTICAL_GRF_N;
    let zmp = if lifts_off {
        hip[2]
    } else {
        hip[2] - (tau_free[beta] + hip[1] * fz) / fy
    };
    let mtp = mat_vec(&fw.a[Dof::Ankle.index()], &origin);
    let (part, link) = if zmp.re() > mtp[2].re() {
        (FootPart::ForeFoot, Dof::Mtp.index())
    } else {
        (FootPart::HindFoot, Dof::Ankle.index())
    };
    let p_world: Vec4<T> = [zero, zero, zmp, T::from(1.0)];
    let p_local = mat_vec(&rigid_inverse(&fw.a[link]), &p_world);
    let mut tau = tau_free;
    apply_force(model, &fw, &mut tau, link, p_local, [zero, fy, fz, zero]);
    RlInverseDynamics {
        tau_free,
        tau,
        grf: GroundReaction {
            force_n: [fz, fy],
            zmp_z_m: zmp,
            part,
            lifts_off,
        },
    }
}
