#!/usr/bin/python3
"""Kestrel's follow law through the same idealized corner as corner_bound.py.

Not firmware and not run in CI; needs python3-numpy. It shows how much of square's corner error
the law itself makes, with perfect measurements. It is a plain re-statement of
algo/control/follow_controller.cpp. Position law: eq. 15 in cascade form with the closing-speed
limit, the rotating-eps_d feedforward f (control.eps_d_rotation_ff) with its centripetal term,
and |a| <= 3 m/s^2. Heading law: course of the low-passed target velocity (heading vel_tau 0.3 s),
k_yaw and yaw_rate_max. The vehicle follows the acceleration with a 0.15 s lag and the yaw rate
with 0.15 s. The finite-difference observer (control.fd_omega_rps) is modelled as a critically
damped second-order filter of the target's true velocity. Output: int |e|^2 dt over the corner
window (-4 s to 12 s about the turn) and the counted yaw RMS.

  app/sim/analysis/corner_law.py --ff 0.5 --omega 2      # kestrel_sim.yaml today
"""
import argparse, math
import numpy as np

ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
ap.add_argument("--ff", type=float, default=0.5, help="control.eps_d_rotation_ff")
ap.add_argument("--k-yaw", type=float, default=0.8)
ap.add_argument("--yaw-rate-max", type=float, default=0.3)
ap.add_argument("--omega", type=float, default=2.0, help="control.fd_omega_rps")
ap.add_argument("--vel-tau", type=float, default=0.3, help="heading law's velocity low-pass, s")
args = ap.parse_args()

H = D = 15.0
V, R, dt, A = 3.0, 2.0, 1 / 30, 3.0
k1 = k2 = 1.5
kv, kp = k1 + k2, k1 * k2 / (k1 + k2)
closing_max = 3.0
tau_a = tau_psi = 0.15
t_arc = (math.pi / 2 * R) / V


def target(tt):
    if tt < 0:
        return np.array([V * tt, 0.0]), np.array([V, 0.0]), 0.0
    if tt < t_arc:
        th = V * tt / R
        return np.array([R * math.sin(th), R * (1 - math.cos(th))]), V * np.array([math.cos(th), math.sin(th)]), th
    return np.array([R, R + V * (tt - t_arc)]), np.array([0.0, V]), math.pi / 2


def rot(a):
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


ed = np.array([1.0, 0.0])      # eps_d: one height ahead along the heading
jed = np.array([-ed[1], ed[0]])  # e3 x eps_d
pt, vt, _ = target(-4.0)
p, v, a, psi, r = pt - D * ed, np.array([V, 0.0]), np.zeros(2), 0.0, 0.0
v_obs, v_obs_d, v_lp, w = vt.copy(), np.zeros(2), vt.copy(), 0.0
E2 = Y2 = Yn = emax = 0.0
for k in range(int(16 / dt)):
    t = -4.0 + k * dt
    pt, vt, chi = target(t)
    v_obs_d += (args.omega ** 2 * (vt - v_obs) - 2 * args.omega * v_obs_d) * dt
    v_obs += v_obs_d * dt
    v_lp += dt / (args.vel_tau + dt) * (vt - v_lp)
    Rt = rot(psi).T
    e = Rt @ (pt - p) / H - ed
    rate_err = Rt @ (v_obs - v) / H - args.ff * w * jed
    r_d = -kp * e
    n = np.linalg.norm(r_d)
    if n > closing_max / H:
        r_d *= closing_max / H / n
    a_v = kv * H * (rate_err - r_d) + H * w * w * ed
    a_c = rot(psi) @ a_v
    n = np.linalg.norm(a_c)
    if n > A:
        a_c *= A / n
    w = max(-args.yaw_rate_max, min(args.yaw_rate_max, args.k_yaw * wrap(math.atan2(v_lp[1], v_lp[0]) - psi)))
    a += dt / (tau_a + dt) * (a_c - a)
    v = v + a * dt
    p = p + v * dt
    r += dt / (tau_psi + dt) * (w - r)
    psi += r * dt
    E2 += float(e @ e) * dt
    emax = max(emax, float(np.linalg.norm(e)))
    if t < 0 or t > t_arc + 3:
        Y2 += wrap(psi - chi) ** 2 * dt
        Yn += dt
print("ff %.2f omega %.1f k_yaw %.2f yaw_rate_max %.2f: int |e|^2 dt %.4f, max |e| %.3f | yaw counted rms %.3f" %
      (args.ff, args.omega, args.k_yaw, args.yaw_rate_max, E2, emax, math.sqrt(Y2 / Yn)))
