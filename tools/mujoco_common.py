"""What tools/mujoco_crosscheck.py and tools/mujoco_closed_loop.py share: the joint servo that
makes MuJoCo's pitch joints follow a prescribed motion, the cubic that interpolates a sampled
joint between control instants, and the wind's force on the control box."""
import numpy as np


def hermite(q, v, k, u, period):
    """Angle, rate and acceleration at fraction u of [t_k, t_k+1] of the cubic through the
    samples q with rates v (the last sample held)."""
    if k + 1 >= len(q):
        return q[-1], 0.0, 0.0
    p0, p1, m0, m1 = q[k], q[k + 1], v[k] * period, v[k + 1] * period
    h = ((2*u**3 - 3*u**2 + 1), (u**3 - 2*u**2 + u), (-2*u**3 + 3*u**2), (u**3 - u**2))
    dh = ((6*u**2 - 6*u), (3*u**2 - 4*u + 1), (-6*u**2 + 6*u), (3*u**2 - 2*u))
    ddh = ((12*u - 6), (6*u - 4), (-12*u + 6), (6*u - 2))
    f = lambda c: c[0]*p0 + c[1]*m0 + c[2]*p1 + c[3]*m1
    return f(h), f(dh) / period, f(ddh) / period**2


class JointServo:
    """Computed torque on the driven dofs: the bias forces, the mass matrix's driven columns
    times the reference accelerations (the free swing's share is left out: taking it from the
    last step closes an unstable loop) and a stiff PD on the error, written into qfrc_applied (after anything else applied there, e.g. the wind, whose
    share on the driven joints the motors hold against)."""

    def __init__(self, mujoco, m, driven, free, kp=4.0e4):
        self.mujoco, self.m = mujoco, m
        self.driven = driven  # [(qpos address, dof address)]
        self.free = free      # dof addresses that move freely (the swing)
        self.kp, self.kv = kp, 2.0 * np.sqrt(kp)
        self.M = np.zeros((m.nv, m.nv))
        self.worst = 0.0

    def apply(self, d, refs):
        """refs: [(angle, rate, acceleration)] of the driven joints, in order."""
        self.mujoco.mj_fullM(self.m, d, self.M)
        acc = np.zeros(self.m.nv)
        for (qa, va), (q, v, a) in zip(self.driven, refs):
            acc[va] = a
        for (qa, va), (q, v, a) in zip(self.driven, refs):
            err = q - d.qpos[qa]
            self.worst = max(self.worst, abs(err))
            d.qfrc_applied[va] = (d.qfrc_bias[va] + self.M[va] @ acc
                                  + self.kp * err + self.kv * (v - d.qvel[va]))


def apply_wind(mujoco, m, d, force, site, body):
    """Adds antisway's wind to d.qfrc_applied: the horizontal force (−F, 0) in antisway's plane
    (F > 0 a tailwind, towards +δ) is MuJoCo's (0, −F, 0), at the model's site `wind_point`;
    the caller holds F over the control period, as antisway holds a window's force (a smooth
    profile is sampled at 1 kHz)."""
    if force != 0.0:
        mujoco.mj_applyFT(m, d, np.array([0.0, -force, 0.0]), np.zeros(3), d.site_xpos[site],
                          body, d.qfrc_applied)
