//! The strength surface kinds: SPEC §4's logistic surface, Anderson et al. (2007)'s
//! body-size-normalised form, and a constant (static strength).

use crate::Real;

/// A peak-torque surface τ(q, ω) ≥ 0 of one joint direction, one side or as stated by its
/// database entry; q is the anatomical flexion angle (rad), ω the velocity in the entry's
/// convention (rad/s).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Surface {
    /// SPEC §4: τ = c1 + c2·L(q; c3, c4) + c5·L(ω; c6, c7) + c8·L(q; c3, c4)·L(ω; c6, c7), N·m
    /// for the database's reference body (c3, c4 in rad; c6, c7 in rad/s).
    Logistic {
        /// c1…c8.
        c: [f64; 8],
    },
    /// Anderson, Madigan & Nussbaum (2007): τ = C1·m·g·h·cos(C2·(q − C3))·f(ω), ω the
    /// shortening velocity; f as in `reference/strength.md` (C4, C5 in rad/s: torque falls to 75 %
    /// and 50 % of isometric; C6 the eccentric factor). Body size enters through m·g·h.
    #[serde(rename = "anderson2007")]
    Anderson2007 {
        /// C1…C6.
        c: [f64; 6],
    },
    /// Static strength: the same torque at every angle and velocity, N·m for the reference body.
    Constant {
        /// Peak torque, N·m.
        torque_nm: f64,
    },
}

/// The logistic bell of SPEC §4, L(x; a, b) = 4·e^(−(x−a)/b) / (1 + e^(−(x−a)/b))²: 1 at x = a,
/// symmetric, width b. Evaluated as a function of |x − a| so it never overflows.
#[inline]
pub fn logistic_bell<T: Real>(x: T, a: f64, b: f64) -> T {
    let u = (x - a) / b;
    let u = if u.re() < 0.0 { -u } else { u };
    let e = (-u).exp();
    let d = e + 1.0;
    e * 4.0 / (d * d)
}

/// [`logistic_bell`] in f64 with its derivative in x: (L, ∂L/∂x). Written out by hand for the
/// solve's derivative path (the same operations as the generic form on values).
#[inline]
pub fn logistic_bell_with_slope(x: f64, a: f64, b: f64) -> (f64, f64) {
    let u = (x - a) / b;
    // d|u|/dx: the generic form takes u itself at u = 0 (where ∂L/∂|u| = 0 anyway).
    let (u, du) = if u < 0.0 {
        (-u, -1.0 / b)
    } else {
        (u, 1.0 / b)
    };
    let e = (-u).exp();
    let d = e + 1.0;
    let value = e * 4.0 / (d * d);
    // ∂/∂|u| of 4e/(1+e)², e = exp(−|u|): 4e(e − 1)/(1 + e)³.
    let slope = 4.0 * e * (e - 1.0) / (d * d * d);
    (value, slope * du)
}

impl Surface {
    /// Short name of the kind as written in database files.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Surface::Logistic { .. } => "logistic",
            Surface::Anderson2007 { .. } => "anderson2007",
            Surface::Constant { .. } => "constant",
        }
    }

    /// Peak torque (N·m, ≥ 0) at angle `q` (rad) and velocity `w` (rad/s, the surface's
    /// convention). `reference_scale` multiplies logistic and constant surfaces (body-size
    /// ratio to the reference body); `m_g_h` (N·m) is the body's mass × g × stature, used by
    /// the Anderson form. Negative values of a surface are returned as 0.
    #[inline]
    pub fn peak_torque<T: Real>(&self, q: T, w: T, reference_scale: f64, m_g_h: f64) -> T {
        let value = match self {
            Surface::Logistic { c } => {
                let lq = logistic_bell(q, c[2], c[3]);
                let lv = logistic_bell(w, c[5], c[6]);
                (lq * c[1] + lv * c[4] + lq * lv * c[7] + c[0]) * reference_scale
            }
            Surface::Anderson2007 { c } => {
                let angle_term = ((q - c[2]) * c[1]).cos();
                angle_term * anderson_velocity_factor(w, c[3], c[4], c[5]) * (c[0] * m_g_h)
            }
            Surface::Constant { torque_nm } => T::from(torque_nm * reference_scale),
        };
        if value.re() > 0.0 {
            value
        } else {
            T::from(0.0)
        }
    }
}

impl Surface {
    /// [`Surface::peak_torque`] in f64 with its partial derivatives, written out by hand for the
    /// solve's derivative path: (τ, [∂τ/∂q, ∂τ/∂w]), N·m and N·m per rad or per rad/s. Where
    /// the surface is floored at 0 both derivatives are 0, as on dual numbers.
    #[inline]
    pub fn peak_torque_with_gradient(
        &self,
        q: f64,
        w: f64,
        reference_scale: f64,
        m_g_h: f64,
    ) -> (f64, [f64; 2]) {
        let (value, grad) = match self {
            Surface::Logistic { c } => {
                let (lq, dlq) = logistic_bell_with_slope(q, c[2], c[3]);
                let (lv, dlv) = logistic_bell_with_slope(w, c[5], c[6]);
                let v = (lq * c[1] + lv * c[4] + lq * lv * c[7] + c[0]) * reference_scale;
                let dq = (c[1] + lv * c[7]) * dlq * reference_scale;
                let dw = (c[4] + lq * c[7]) * dlv * reference_scale;
                (v, [dq, dw])
            }
            Surface::Anderson2007 { c } => {
                let (s, cos) = ((q - c[2]) * c[1]).sin_cos();
                let (f, df) = anderson_velocity_factor_with_slope(w, c[3], c[4], c[5]);
                let k = c[0] * m_g_h;
                (cos * f * k, [-(s * c[1]) * f * k, cos * df * k])
            }
            Surface::Constant { torque_nm } => (torque_nm * reference_scale, [0.0; 2]),
        };
        if value > 0.0 {
            (value, grad)
        } else {
            (0.0, [0.0; 2])
        }
    }
}

/// [`anderson_velocity_factor`] in f64 with its derivative in ω: (f, ∂f/∂ω).
#[inline]
pub fn anderson_velocity_factor_with_slope(w: f64, c4: f64, c5: f64, c6: f64) -> (f64, f64) {
    let a = 2.0 * c4 * c5;
    let b = c5 - 3.0 * c4;
    let c = 2.0 * c5 - 4.0 * c4;
    if w >= 0.0 {
        let den = w * c + a;
        ((w * b + a) / den, a * (b - c) / (den * den))
    } else {
        // g(ω) = (a − bω)/(a − cω); f = g·(1 − C6·ω).
        let den = -w * c + a;
        let g = (-w * b + a) / den;
        let dg = a * (c - b) / (den * den);
        let e = -w * c6 + 1.0;
        (g * e, dg * e - g * c6)
    }
}

/// Anderson et al. (2007)'s torque–velocity factor f(ω), ω the shortening velocity (rad/s):
/// concentric (ω ≥ 0) (2·C4·C5 + ω·(C5 − 3·C4)) / (2·C4·C5 + ω·(2·C5 − 4·C4)); eccentric the
/// same in −ω times (1 − C6·ω). f(0) = 1, f(C4) = 0.75, f(C5) = 0.5.
#[inline]
pub fn anderson_velocity_factor<T: Real>(w: T, c4: f64, c5: f64, c6: f64) -> T {
    let a = 2.0 * c4 * c5;
    let b = c5 - 3.0 * c4;
    let c = 2.0 * c5 - 4.0 * c4;
    if w.re() >= 0.0 {
        (w * b + a) / (w * c + a)
    } else {
        (-w * b + a) / (-w * c + a) * (-w * c6 + 1.0)
    }
}
