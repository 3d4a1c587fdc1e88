//! C for models with free joints: the configuration's length `<M>_NQ` (seven entries per free
//! joint for its six speeds), the check that each quaternion is unit (`<M>_ERR_NOT_UNIT`), and
//! `<m>_integrate` / `<m>_difference` on the configuration manifold — SE(3)'s exponential map
//! and logarithm for a free joint (Pinocchio's `integrate` and `difference` of a free flyer,
//! in double precision, as the runtime's `lie` module), `q + v dt` and `q1 − q0` for the rest.

use std::fmt::Write as _;

use super::{Prec, Unit};

/// The static helpers of `integrate` and `difference`, double precision: quaternions
/// `[x, y, z, w]`, vectors of three.
const HELPERS: &str = r#"static void se3_cross(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* a (x) b, Hamilton product. */
static void se3_product(const double a[4], const double b[4], double out[4])
{
    double c[3];
    se3_cross(a, b, c);
    out[0] = a[3] * b[0] + b[3] * a[0] + c[0];
    out[1] = a[3] * b[1] + b[3] * a[1] + c[1];
    out[2] = a[3] * b[2] + b[3] * a[2] + c[2];
    out[3] = a[3] * b[3] - (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
}

/* p turned by the unit quaternion q: p + 2 w (v x p) + 2 v x (v x p). */
static void se3_rotate(const double q[4], const double p[3], double out[3])
{
    double vp[3], vvp[3];
    int i;
    se3_cross(q, p, vp);
    se3_cross(q, vp, vvp);
    for (i = 0; i < 3; ++i) {
        out[i] = p[i] + 2.0 * q[3] * vp[i] + 2.0 * vvp[i];
    }
}

/* q exp(nu dt): q = [x, y, z, qx, qy, qz, qw], nu = [v, w] in the body's axes. */
static void se3_integrate(const double q[7], const double nu[6], double dt, double out[7])
{
    double v[3], w[3], wv[3], wwv[3], shift[3], moved[3], e[4], r[4];
    double t, theta, a, b, k;
    int i;
    for (i = 0; i < 3; ++i) {
        v[i] = nu[i] * dt;
        w[i] = nu[3 + i] * dt;
    }
    t = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    theta = sqrt(t);
    if (theta < 0.05) {
        a = 0.5 - t / 24.0 + t * t / 720.0;
        b = 1.0 / 6.0 - t / 120.0 + t * t / 5040.0;
    } else {
        const double sh = sin(0.5 * theta);
        a = 2.0 * sh * sh / t;
        b = (theta - sin(theta)) / (t * theta);
    }
    se3_cross(w, v, wv);
    se3_cross(w, wv, wwv);
    for (i = 0; i < 3; ++i) {
        shift[i] = v[i] + a * wv[i] + b * wwv[i];
    }
    se3_rotate(q + 3, shift, moved);
    k = theta < 1e-4 ? 0.5 - t / 48.0 : sin(0.5 * theta) / theta;
    e[0] = k * w[0];
    e[1] = k * w[1];
    e[2] = k * w[2];
    e[3] = cos(0.5 * theta);
    se3_product(q + 3, e, r);
    for (i = 0; i < 3; ++i) {
        out[i] = q[i] + moved[i];
    }
    for (i = 0; i < 4; ++i) {
        out[3 + i] = r[i];
    }
}

/* log(q0^-1 q1): the body-axes velocity [v, w] that se3_integrate turns q0 into q1 with in
   unit time. */
static void se3_difference(const double q0[7], const double q1[7], double out[6])
{
    double conj[4], d[4], dp[3], p[3], w[3], wp[3], wwp[3];
    double s, half, k, t, theta, c;
    int i;
    conj[0] = -q0[3];
    conj[1] = -q0[4];
    conj[2] = -q0[5];
    conj[3] = q0[6];
    se3_product(conj, q1 + 3, d);
    if (d[3] < 0.0) {
        for (i = 0; i < 4; ++i) {
            d[i] = -d[i];
        }
    }
    s = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    half = atan2(s, d[3]);
    k = s < 1e-6 ? 2.0 * (1.0 + s * s / 6.0) : 2.0 * half / s;
    for (i = 0; i < 3; ++i) {
        w[i] = k * d[i];
        dp[i] = q1[i] - q0[i];
    }
    se3_rotate(conj, dp, p);
    t = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    theta = 2.0 * half;
    c = theta < 0.05 ? 1.0 / 12.0 + t / 720.0 + t * t / 30240.0
                     : (1.0 - half * cos(half) / sin(half)) / t;
    se3_cross(w, p, wp);
    se3_cross(w, wp, wwp);
    for (i = 0; i < 3; ++i) {
        out[i] = p[i] - 0.5 * wp[i] + c * wwp[i];
        out[3 + i] = w[i];
    }
}

"#;

impl Unit<'_> {
    /// Whether the model has free joints (else none of this is printed).
    pub(super) fn free(&self) -> bool {
        !self.plan.model.free.is_empty()
    }

    /// The macros of the header: the configuration's and the velocity's lengths, and the
    /// error code of a quaternion that is not unit.
    pub(super) fn free_macros(&self) -> String {
        let up = &self.upper;
        let mut h = String::new();
        if self.free() {
            let _ = writeln!(
                h,
                "/* q has {up}_NQ entries (a free joint's x, y, z, qx, qy, qz, qw: seven for its six speeds), u and u_dot {up}_NV = {up}_DOF. */"
            );
            let _ = writeln!(h, "#define {up}_NQ {}", self.plan.nq);
            let _ = writeln!(h, "#define {up}_NV {}", self.plan.n);
        }
        h
    }

    /// The return code of a quaternion off unit norm.
    pub(super) fn free_codes(&self) -> String {
        let up = &self.upper;
        match self.free() {
            false => String::new(),
            true => format!(
                "/* A free joint's quaternion whose norm is off 1 by more than {tol:e} (the functions that return a code). */\n#define {up}_ERR_NOT_UNIT (-8)\n",
                tol = crate::plan::tolerance::UNIT_QUATERNION
            ),
        }
    }

    /// The length of `q` as a macro.
    pub(super) fn q_macro(&self) -> String {
        match self.free() {
            true => format!("{}_NQ", self.upper),
            false => format!("{}_DOF", self.upper),
        }
    }

    /// The statements that return `<M>_ERR_NOT_UNIT` unless each quaternion is unit.
    pub(super) fn unit_check(&self) -> String {
        let (up, ty) = (&self.upper, self.ty());
        let (one, abs, sqrt) = match self.prec {
            Prec::Double => ("1.0", "fabs", "sqrt"),
            Prec::Float => ("1.0f", "fabsf", "sqrtf"),
        };
        let mut c = String::new();
        for k in self.plan.quaternions() {
            let sum: Vec<String> = (k..k + 4).map(|i| format!("q[{i}] * q[{i}]")).collect();
            let _ = writeln!(
                c,
                "    {{\n        const {ty} norm = {sqrt}({});\n        if (!({abs}(norm - {one}) <= {tol:e})) {{\n            return {up}_ERR_NOT_UNIT;\n        }}\n    }}",
                sum.join(" + "),
                tol = crate::plan::tolerance::UNIT_QUATERNION
            );
        }
        c
    }

    /// The header's declarations of `integrate` and `difference`.
    pub(super) fn free_declarations(&self) -> String {
        let (p, ty, nq, up) = (self.prefix, self.ty(), self.q_macro(), &self.upper);
        match self.free() {
            false => String::new(),
            true => format!(
                "/* q moved by the speeds v for a time dt: a free joint by the exponential map of SE(3) (Pinocchio's integrate; the quaternion stays unit), the other coordinates q + v dt. q_out may be q. */\nvoid {p}_integrate(const {p}_model *m, const {ty} q[{nq}], const {ty} v[{up}_NV], {ty} dt, {ty} q_out[{nq}]);\n/* The speeds that {p}_integrate moves q0 to q1 with in unit time (Pinocchio's difference). */\nvoid {p}_difference(const {p}_model *m, const {ty} q0[{nq}], const {ty} q1[{nq}], {ty} v_out[{up}_NV]);\n"
            ),
        }
    }

    /// The source of `integrate` and `difference` (and their helpers).
    pub(super) fn free_functions(&self) -> String {
        if !self.free() {
            return String::new();
        }
        let model = self.plan.model;
        let (p, ty, nq, up) = (self.prefix, self.ty(), self.q_macro(), &self.upper);
        let mut c = String::from(HELPERS);
        let _ = writeln!(
            c,
            "void {p}_integrate(const {p}_model *m, const {ty} q[{nq}], const {ty} v[{up}_NV], {ty} dt, {ty} q_out[{nq}])\n{{\n    double x[7], nu[6], y[7];\n    {ty} out[{nq}];\n    int i;\n    (void)m;"
        );
        let mut diff = format!(
            "void {p}_difference(const {p}_model *m, const {ty} q0[{nq}], const {ty} q1[{nq}], {ty} v_out[{up}_NV])\n{{\n    double x0[7], x1[7], d[6];\n    int i;\n    (void)m;\n"
        );
        for (f, joint) in model.free.iter().enumerate() {
            let (a, b) = (model.pose_q_index(7 * f), joint.coord);
            let _ = writeln!(
                c,
                "    for (i = 0; i < 7; ++i) {{\n        x[i] = (double)q[{a} + i];\n    }}\n    for (i = 0; i < 6; ++i) {{\n        nu[i] = (double)v[{b} + i];\n    }}\n    se3_integrate(x, nu, (double)dt, y);\n    for (i = 0; i < 7; ++i) {{\n        out[{a} + i] = ({ty})y[i];\n    }}"
            );
            let _ = writeln!(
                diff,
                "    for (i = 0; i < 7; ++i) {{\n        x0[i] = (double)q0[{a} + i];\n        x1[i] = (double)q1[{a} + i];\n    }}\n    se3_difference(x0, x1, d);\n    for (i = 0; i < 6; ++i) {{\n        v_out[{b} + i] = ({ty})d[i];\n    }}"
            );
        }
        for i in (0..model.n()).filter(|&i| model.free_local(i).is_none()) {
            let Some(k) = model.q_index(i) else { continue };
            let _ = writeln!(c, "    out[{k}] = q[{k}] + v[{i}] * dt;");
            let _ = writeln!(diff, "    v_out[{i}] = q1[{k}] - q0[{k}];");
        }
        let _ = writeln!(
            c,
            "    for (i = 0; i < {nq}; ++i) {{\n        q_out[i] = out[i];\n    }}\n}}\n"
        );
        let _ = writeln!(diff, "}}\n");
        c.push_str(&diff);
        c
    }
}
