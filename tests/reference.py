"""Independent references written term by term from MODEL.md's scalar equations.

Nothing here goes through fullcar's matrix code: the suspension and tyre forces are spelled
out corner by corner, as in the seed's Eqs. (1)–(7) with the errata applied.
"""

import itertools

import numpy as np
import scipy.integrate

import fullcar

G_N = 9.80665  # standard gravity, m/s²


def static_loads(v):
    """Static tyre loads (N) by the lever rule, written out: front l2/(l1+l2), rear l1/(l1+l2)
    of the sprung weight, half per side, plus the wheel's own weight."""
    front = v.ms * G_N * v.l2 / (v.l1 + v.l2) / 2 + v.mf * G_N
    rear = v.ms * G_N * v.l1 / (v.l1 + v.l2) / 2 + v.mr * G_N
    return (front, front, rear, rear)


def damper_force(c_bump, c_rebound, v):
    """A two-slope damper (MODEL.md, "Dampers: compression and rebound"): c_bump·v while the
    suspension compresses (v = ż_u − ż_s ≥ 0), c_rebound·v while it extends; c_rebound None is
    the seed's symmetric damper."""
    return (c_bump if v >= 0 or c_rebound is None else c_rebound) * v


def accelerations(v, kt, q, qd, zr, zrd=(0.0, 0.0, 0.0, 0.0), unilateral=False, arm=0.5):
    """q̈ (7,) from the scalar equations of motion for a Vehicle ``v``.

    ``unilateral``: the tyre only pushes, total load max(0, F0 + k_t(z_r − z_u) + c_t(ż_r − ż_u))
    (MODEL.md, "Tyre contact"); the equations carry that load minus F0. ``arm``: the roll
    lever arm in track widths (0.5 corrected; 1.0 the seed's eq. (3) as printed)."""
    zs, th, ph, zu1, zu2, zu3, zu4 = q
    zsd, thd, phd, zu1d, zu2d, zu3d, zu4d = qd
    l1, l2, bf, br = v.l1, v.l2, v.wf * arm, v.wr * arm
    # Body height and velocity over each corner: z_s,i = z_s + a_i θ + b_i φ.
    zs1, zs2 = zs + l1 * th + bf * ph, zs + l1 * th - bf * ph
    zs3, zs4 = zs - l2 * th + br * ph, zs - l2 * th - br * ph
    zs1d, zs2d = zsd + l1 * thd + bf * phd, zsd + l1 * thd - bf * phd
    zs3d, zs4d = zsd - l2 * thd + br * phd, zsd - l2 * thd - br * phd
    f1 = v.kf * (zu1 - zs1) + damper_force(v.cf, v.cf_rebound, zu1d - zs1d)
    f2 = v.kf * (zu2 - zs2) + damper_force(v.cf, v.cf_rebound, zu2d - zs2d)
    f3 = v.kr * (zu3 - zs3) + damper_force(v.cr, v.cr_rebound, zu3d - zs3d)
    f4 = v.kr * (zu4 - zs4) + damper_force(v.cr, v.cr_rebound, zu4d - zs4d)
    ft1 = kt[0] * (zr[0] - zu1) + v.ctf * (zrd[0] - zu1d)
    ft2 = kt[1] * (zr[1] - zu2) + v.ctf * (zrd[1] - zu2d)
    ft3 = kt[2] * (zr[2] - zu3) + v.ctr * (zrd[2] - zu3d)
    ft4 = kt[3] * (zr[3] - zu4) + v.ctr * (zrd[3] - zu4d)
    if unilateral:
        f0 = static_loads(v)
        ft1, ft2, ft3, ft4 = (max(0.0, f0[i] + f) - f0[i]
                              for i, f in enumerate((ft1, ft2, ft3, ft4)))
    return np.array([
        (f1 + f2 + f3 + f4) / v.ms,
        (l1 * f1 + l1 * f2 - l2 * f3 - l2 * f4) / v.Ip,
        (bf * f1 - bf * f2 + br * f3 - br * f4) / v.Ir,
        (-f1 + ft1) / v.mf,
        (-f2 + ft2) / v.mf,
        (-f3 + ft3) / v.mr,
        (-f4 + ft4) / v.mr,
    ])


def body_acc_fl(v, q, qdd):
    """Body vertical acceleration over the FL corner from q̈."""
    return qdd[0] + v.l1 * qdd[1] + v.wf / 2 * qdd[2]


def _bump_road(sc, lag):
    """The continuous half-sine bump's heights and rates (4,) at time tk, and its kinks (m)."""
    bump, speed = sc.road, sc.speed

    def road(tk):
        x = speed * (tk - sc.t_start) - lag
        on = (x >= 0) & (x <= bump.length)
        z = np.where(on, bump.height * np.sin(np.pi * np.clip(x, 0, bump.length) / bump.length),
                     0.0)
        zd = np.where(on, bump.height * np.pi / bump.length * speed
                      * np.cos(np.pi * np.clip(x, 0, bump.length) / bump.length), 0.0)
        return z, zd

    return road, (0.0, bump.length)


def _profile_road(sc, lag):
    """A Profile's heights (linear between its points) and rates (4,) at time tk, and its
    kinks (m): every wheel crosses it (width inf)."""
    prof, speed = sc.road, sc.speed
    assert prof.width == float("inf"), "the reference lays a profile under every wheel"
    d, h = np.asarray(prof.distance), np.asarray(prof.height)
    slopes = np.diff(h) / np.diff(d)

    def road(tk):
        x = speed * (tk - sc.t_start) - lag
        seg = np.clip(np.searchsorted(d, x, side="right") - 1, -1, d.size - 1)
        inside = (seg >= 0) & (seg < d.size - 1)
        zd = np.where(inside, slopes[np.clip(seg, 0, slopes.size - 1)] * speed, 0.0)
        return np.interp(x, d, h), zd

    return road, tuple(d)


def reference_body_acc_fl(sc, t: np.ndarray, unilateral: bool = True):
    """body_acc_FL from solve_ivp (DOP853, tight tolerances, small max_step) on the scalar
    equations with the max(0, ·) tyre, over the continuous road: the half-sine bump, or a
    Profile (its heights from its first, linear between its points, under every wheel),
    integrated piece by piece between the road's kinks under each axle."""
    v_car, speed = sc.vehicle, sc.speed
    kt = sc.tyre_stiffness
    lag = np.array([0.0, 0.0, v_car.wheelbase, v_car.wheelbase])
    if not isinstance(sc.road, (fullcar.Bump, fullcar.Profile)):
        raise TypeError(f"the reference lays a Bump or a Profile, not {type(sc.road).__name__}")
    road, kinks_m = (_bump_road if isinstance(sc.road, fullcar.Bump) else _profile_road)(sc, lag)

    def rhs(tk, s):
        z, zd = road(tk)
        return np.concatenate([s[7:], accelerations(v_car, kt, s[:7], s[7:], z, zd,
                                                    unilateral)])

    kinks = sorted({sc.t_start + (d + e) / speed for d in (0, v_car.wheelbase)
                    for e in kinks_m})
    edges = [0.0, *[k for k in kinks if 0.0 < k < t[-1]], t[-1]]
    state = np.zeros(14)
    out = np.empty_like(t)
    for lo, hi in itertools.pairwise(edges):
        sel = (t >= lo) & (t <= hi)
        sol = scipy.integrate.solve_ivp(rhs, (lo, hi), state, method="DOP853", rtol=1e-9,
                                        atol=1e-11, max_step=5e-3, dense_output=True)
        for k in np.flatnonzero(sel):
            s = sol.sol(t[k])
            z, zd = road(t[k])
            out[k] = body_acc_fl(v_car, s[:7], accelerations(v_car, kt, s[:7], s[7:], z, zd,
                                                             unilateral))
        state = sol.sol(hi)
    return out
