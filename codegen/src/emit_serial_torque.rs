//! The C twin of the hand-written Rust `generated/src/serial_torque.rs`: the joint torques of a
//! serial base by Newton–Euler along the chain (`xynr_serial_torques`, with the bodies' masses in
//! `xynr_serial_masses`), a part of `xynr_serial.{h,c}` that `emit_serial.rs` places. The same
//! operations in the same order as the Rust, so that the two give the same bits
//! (`tests/tests/serial_torque_on_board.rs`). Pure: strings out. A template: nothing in it
//! depends on n.

/// The header's declarations, placed before its closing `extern "C"` guard.
pub const TORQUE_HEADER: &str = r#"
/* ---- Joint torques (Newton-Euler along the chain) ----
 * Body k is what joint k moves: an R joint's link has mass[k], its centre of mass com[k] along
 * the link from its joint and inertia[k] about that centre; a P joint's carriage is a point mass
 * mass[k] at the slide's end (com and inertia not read). Entries past m are not read. */
#define XYNR_SERIAL_MASSES 214      /* xynr_serial_masses_valid is 0 */

typedef struct {
    double mass[XYNR_SERIAL_MAX];     /* kg, > 0 */
    double com[XYNR_SERIAL_MAX];      /* R: 0 .. link[k] (any >= 0 for a zero-length link) (m) */
    double inertia[XYNR_SERIAL_MAX];  /* R: about the centre of mass (kg m^2), >= 0 */
} xynr_serial_masses;

/* 1 when w fits the valid base s: every mass finite and > 0, an R body's com finite on its link
 * and its inertia finite and >= 0. */
int xynr_serial_masses_valid(const xynr_serial *s, const xynr_serial_masses *w);

/* The joint torques tau (N m for R joints, N for P joints) that move the arm along (q, qd, qdd)
 * under gravity g0 along -y while its end exerts f on the chain (the tracker's force output);
 * w = NULL for a massless arm (tau = J' f). qdd is what xynr_serial_joint_acceleration gives for
 * the tracker's base acceleration. Entries of tau past m are 0. */
int xynr_serial_torques(const xynr_serial *s, const xynr_serial_masses *w, double g0, const double q[XYNR_SERIAL_MAX], const double qd[XYNR_SERIAL_MAX], const double qdd[XYNR_SERIAL_MAX], const double f[2], double tau[XYNR_SERIAL_MAX]);
"#;

/// The source's functions, after the joint-rate resolution.
pub const TORQUE_SOURCE: &str = r#"
/* One joint after the forward pass: its pivot and the point after it as {x, x', x''} rows, the
 * link direction's angle, rate and acceleration, and the unit axis (P: the slide's; R: the link's). */
typedef struct {
    double pivot[2][3], end[2][3], angle[3], axis[2];
} frame_t;

int xynr_serial_masses_valid(const xynr_serial *s, const xynr_serial_masses *w)
{
    int k;
    if (!xynr_serial_valid(s)) return 0;
    for (k = 0; k < s->m; k++) {
        const int mass = isfinite(w->mass[k]) && w->mass[k] > 0.0;
        const double c = w->com[k], len = s->link[k], i = w->inertia[k];
        if (s->kind[k] == XYNR_SERIAL_P) {
            if (!mass) return 0;
        } else if (!(mass && isfinite(c) && c >= 0.0 && (len == 0.0 || c <= len) && isfinite(i) && i >= 0.0)) {
            return 0;
        }
    }
    return 1;
}

/* The forward pass along (q, qd, qdd): for a frame turning at w, al carrying a point at r from the
 * pivot that slides at sd, sdd along u, v = v_pivot + sd u + w z x r and
 * a = a_pivot + sdd u + 2 w sd z x u + al z x r - w^2 r. */
static void frames(const xynr_serial *s, const double q[XYNR_SERIAL_MAX], const double qd[XYNR_SERIAL_MAX], const double qdd[XYNR_SERIAL_MAX], frame_t out[XYNR_SERIAL_MAX])
{
    int k, i;
    double point[2][3], angle[3] = {0.0, 0.0, 0.0};
    point[0][0] = s->origin[0];
    point[1][0] = s->origin[1];
    for (i = 0; i < 2; i++) {
        point[i][1] = 0.0;
        point[i][2] = 0.0;
    }
    for (k = 0; k < s->m; k++) {
        frame_t *f = &out[k];
        double sn, cs, u[2], r[2], slide[2], pu[2], pr[2], w, al;
        for (i = 0; i < 2; i++) {
            f->pivot[i][0] = point[i][0];
            f->pivot[i][1] = point[i][1];
            f->pivot[i][2] = point[i][2];
        }
        if (s->kind[k] == XYNR_SERIAL_P) {
            const double d = q[k] + s->link[k];
            sn = sin(angle[0] + s->axis[k]);
            cs = cos(angle[0] + s->axis[k]);
            r[0] = cs * d;
            r[1] = sn * d;
            slide[0] = qd[k];
            slide[1] = qdd[k];
        } else {
            angle[0] = angle[0] + q[k];
            angle[1] = angle[1] + qd[k];
            angle[2] = angle[2] + qdd[k];
            sn = sin(angle[0]);
            cs = cos(angle[0]);
            r[0] = cs * s->link[k];
            r[1] = sn * s->link[k];
            slide[0] = 0.0;
            slide[1] = 0.0;
        }
        u[0] = cs;
        u[1] = sn;
        w = angle[1];
        al = angle[2];
        pu[0] = -u[1];
        pu[1] = u[0];
        pr[0] = -r[1];
        pr[1] = r[0];
        for (i = 0; i < 2; i++) {
            point[i][0] = f->pivot[i][0] + r[i];
            point[i][1] = f->pivot[i][1] + slide[0] * u[i] + w * pr[i];
            point[i][2] = f->pivot[i][2] + slide[1] * u[i] + 2.0 * w * slide[0] * pu[i] + al * pr[i] - w * w * r[i];
            f->end[i][0] = point[i][0];
            f->end[i][1] = point[i][1];
            f->end[i][2] = point[i][2];
            f->axis[i] = u[i];
        }
        f->angle[0] = angle[0];
        f->angle[1] = angle[1];
        f->angle[2] = angle[2];
    }
}

static double cross(const double r[2], const double f[2]) { return r[0] * f[1] - r[1] * f[0]; }

int xynr_serial_torques(const xynr_serial *s, const xynr_serial_masses *w, double g0, const double q[XYNR_SERIAL_MAX], const double qd[XYNR_SERIAL_MAX], const double qdd[XYNR_SERIAL_MAX], const double f[2], double tau[XYNR_SERIAL_MAX])
{
    int k;
    frame_t fr[XYNR_SERIAL_MAX];
    double force[2], moment, last[2], out[XYNR_SERIAL_MAX], rest[3];
    rest[0] = g0;
    rest[1] = f[0];
    rest[2] = f[1];
    if (!xynr_serial_valid(s)) return XYNR_SERIAL_INVALID;
    if (w && !xynr_serial_masses_valid(s, w)) return XYNR_SERIAL_MASSES;
    if (!(all_finite(q, s->m) && all_finite(qd, s->m) && all_finite(qdd, s->m) && all_finite(rest, 3))) return XYNR_SERIAL_NONFINITE;
    frames(s, q, qd, qdd, fr);
    /* the subtree's force and its moment about the world origin, from the tip inward */
    last[0] = fr[s->m - 1].end[0][0];
    last[1] = fr[s->m - 1].end[1][0];
    force[0] = f[0];
    force[1] = f[1];
    moment = cross(last, f);
    for (k = 0; k < XYNR_SERIAL_MAX; k++) out[k] = 0.0;
    for (k = s->m - 1; k >= 0; k--) {
        const frame_t *b = &fr[k];
        double pivot[2];
        if (w) {
            double r[2], acc[2], spin, load[2];
            if (s->kind[k] == XYNR_SERIAL_P) {
                r[0] = b->end[0][0];
                r[1] = b->end[1][0];
                acc[0] = b->end[0][2];
                acc[1] = b->end[1][2];
                spin = 0.0;
            } else {
                const double com = w->com[k], wr = b->angle[1], al = b->angle[2];
                r[0] = b->pivot[0][0] + com * b->axis[0];
                r[1] = b->pivot[1][0] + com * b->axis[1];
                acc[0] = b->pivot[0][2] - al * com * b->axis[1] - wr * wr * com * b->axis[0];
                acc[1] = b->pivot[1][2] + al * com * b->axis[0] - wr * wr * com * b->axis[1];
                spin = w->inertia[k] * al;
            }
            load[0] = w->mass[k] * acc[0];
            load[1] = w->mass[k] * (acc[1] + g0);
            force[0] = force[0] + load[0];
            force[1] = force[1] + load[1];
            moment += cross(r, load) + spin;
        }
        pivot[0] = b->pivot[0][0];
        pivot[1] = b->pivot[1][0];
        if (s->kind[k] == XYNR_SERIAL_P) out[k] = force[0] * b->axis[0] + force[1] * b->axis[1];
        else out[k] = moment - cross(pivot, force);
    }
    if (!all_finite(out, XYNR_SERIAL_MAX)) return XYNR_SERIAL_NONFINITE;
    for (k = 0; k < XYNR_SERIAL_MAX; k++) tau[k] = out[k];
    return 0;
}
"#;
