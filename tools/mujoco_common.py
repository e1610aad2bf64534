"""What tools/mujoco_crosscheck.py and tools/mujoco_closed_loop.py share: the joint servo that
makes MuJoCo's pitch joints follow a prescribed motion, the cubic that interpolates a sampled
joint between control instants, and the wind's force on the control box."""
import numpy as np


def hermite_basis(substeps):
    """The cubic Hermite basis (value, first and second derivative in u) at u = s / substeps,
    s = 0 … substeps − 1: the same for every period, so computed once."""
    out = []
    for s in range(substeps):
        u = s / substeps
        out.append((((2*u**3 - 3*u**2 + 1), (u**3 - 2*u**2 + u), (-2*u**3 + 3*u**2), (u**3 - u**2)),
                    ((6*u**2 - 6*u), (3*u**2 - 4*u + 1), (-6*u**2 + 6*u), (3*u**2 - 2*u)),
                    ((12*u - 6), (6*u - 4), (-12*u + 6), (6*u - 2))))
    return out


def hermite(q, v, substeps, period):
    """Angle, rate and acceleration at u = s / substeps of [t_k, t_k+1], for every period k
    and substep s, of the cubic through the samples q with rates v: a list over k of lists over
    s of (angle, rate, acceleration). Each value is the one the per-substep scalar formula gives
    (numpy's element-wise operations in the same order), computed for all periods at once: the
    scripts' substep loop is Python, and this was most of its time."""
    p0, p1, m0, m1 = q[:-1], q[1:], v[:-1] * period, v[1:] * period
    f = lambda c: c[0]*p0 + c[1]*m0 + c[2]*p1 + c[3]*m1
    per_substep = [np.stack([f(h), f(dh) / period, f(ddh) / period**2], axis=-1)
                   for h, dh, ddh in hermite_basis(substeps)]
    return np.stack(per_substep, axis=1).tolist()


class JointServo:
    """Computed torque on the driven dofs: the bias forces, the mass matrix's driven columns
    times the reference accelerations (the free swing's share is left out: taking it from the
    last step closes an unstable loop) and a stiff PD on the error, written into qfrc_applied (after anything else applied there, e.g. the wind, whose
    share on the driven joints the motors hold against)."""

    def __init__(self, mujoco, m, d, driven, kp=4.0e4):
        self.mujoco, self.m, self.d = mujoco, m, d
        self.driven = driven  # [(qpos address, dof address)]
        self.kp, self.kv = kp, 2.0 * np.sqrt(kp)
        self.M = np.zeros((m.nv, m.nv))
        self.acc = np.zeros(m.nv)
        # Views into d's and M's memory, taken once (each attribute read makes a new view).
        self.rows = [self.M[va] for _, va in driven]
        self.qpos, self.qvel = d.qpos, d.qvel
        self.bias, self.applied = d.qfrc_bias, d.qfrc_applied
        self.worst = 0.0

    def apply(self, refs):
        """refs: [(angle, rate, acceleration)] of the driven joints, in order."""
        self.mujoco.mj_fullM(self.m, self.d, self.M)
        acc = self.acc
        for (qa, va), (q, v, a) in zip(self.driven, refs):
            acc[va] = a
        for (qa, va), row, (q, v, a) in zip(self.driven, self.rows, refs):
            err = q - self.qpos[qa]
            self.worst = max(self.worst, abs(err))
            self.applied[va] = (self.bias[va] + row @ acc
                                + self.kp * err + self.kv * (v - self.qvel[va]))


def apply_wind(mujoco, m, d, force, site, body):
    """Adds antisway's wind to d.qfrc_applied: the horizontal force (−F, 0) in antisway's plane
    (F > 0 a tailwind, towards +δ) is MuJoCo's (0, −F, 0), at the model's site `wind_point`;
    the caller holds F over the control period, as antisway holds a window's force (a smooth
    profile is sampled at 1 kHz)."""
    if force != 0.0:
        mujoco.mj_applyFT(m, d, np.array([0.0, -force, 0.0]), np.zeros(3), d.site_xpos[site],
                          body, d.qfrc_applied)
