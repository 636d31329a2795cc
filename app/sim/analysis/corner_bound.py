#!/usr/bin/python3
"""How small can square's follow error be through one 90-deg corner?

An optimal-control estimate, not firmware and not run in CI. Needs python3-numpy and
python3-scipy (Debian: apt-get install python3-scipy). It uses square.yaml's geometry: height 15 m,
eps_d one height ahead (|eps_d| = 1), target at 3 m/s on a 2 m fillet. The model is relaxed: a
double-integrator vehicle with |a_N|, |a_E| <= A, yaw free of rate limits, perfect measurements.
Before --delay seconds after the target starts its turn the vehicle must fly the straight-line
steady state (a = 0, yaw 0), so --delay is how late any causal controller learns of the turn.
The optimizer runs over accelerations and yaw at 0.1 s steps:

    minimize  int |e|^2 dt + mu int_counted (psi - chi)^2 dt

e is the follow error of kestrel-sim's summary.json: the virtual-plane offset from eps_d in the
vehicle's yaw frame. chi is the target's course. "counted" is kestrel-sim's yaw window: before
the turn, and from turn_exclusion_s (3 s) after it ends. It is a multi-start local optimum, so
an estimate of the best achievable, not a proof of a bound.

  app/sim/analysis/corner_bound.py --delay 0.6 --mu 1 10
"""
import argparse, math
import numpy as np
from scipy.optimize import minimize

ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
ap.add_argument("--accel", type=float, default=3.0, help="|a| limit per axis, m/s^2 (control.accel_max)")
ap.add_argument("--delay", type=float, default=0.6, help="s after the turn starts before the vehicle may react")
ap.add_argument("--mu", type=float, nargs="+", default=[1.0, 10.0], help="weights of the yaw error")
ap.add_argument("--trace", action="store_true", help="print the optimal yaw, |e| and |a| every 0.5 s")
args = ap.parse_args()

H = D = 15.0          # height and horizontal distance to the target (|eps_d| = 1)
V, R, dt = 3.0, 2.0, 0.1
T0, T1 = -4.0, 12.0   # the turn starts at t = 0
N = int(round((T1 - T0) / dt))
t = T0 + dt * np.arange(N + 1)
t_arc = (math.pi / 2 * R) / V


def target(tt):
    if tt < 0:
        return [V * tt, 0.0], 0.0
    if tt < t_arc:
        th = V * tt / R
        return [R * math.sin(th), R * (1 - math.cos(th))], th
    return [R, R + V * (tt - t_arc)], math.pi / 2


P = np.array([target(x)[0] for x in t])
CHI = np.array([target(x)[1] for x in t])
counted = ((t < 0) | (t > t_arc + 3.0)).astype(float)
# p_k = p0 + v0 (t_k - T0) + sum_j M[k, j] a_j (exact for piecewise-constant a)
M = np.zeros((N + 1, N))
for k in range(1, N + 1):
    j = np.arange(k)
    M[k, :k] = (k - j - 0.5) * dt * dt
Mv = np.full(N, dt)
p0, v0 = P[0] - np.array([D, 0.0]), np.array([V, 0.0])
p_free = p0[None, :] + v0[None, :] * (t - T0)[:, None]
W = 100.0  # soft terminal steady state: velocity east, yaw east
v_end, psi_end = np.array([0.0, V]), math.pi / 2


def cost(z, mu):
    a, psi = z[:2 * N].reshape(N, 2), z[2 * N:]
    p = p_free + M @ a
    v1 = v0 + Mv @ a
    c, s = np.cos(psi), np.sin(psi)
    e = (p - P + D * np.stack([c, s], 1)) / H
    ye = psi - CHI
    J = np.sum(e * e) * dt + mu * np.sum(counted * ye * ye) * dt + W * np.sum((v1 - v_end) ** 2) + W * (psi[-1] - psi_end) ** 2
    ge = 2 * e * dt / H
    ga = M.T @ ge + 2 * W * np.outer(Mv, v1 - v_end)
    gpsi = ge[:, 0] * (-D * s) + ge[:, 1] * (D * c) + 2 * mu * counted * ye * dt
    gpsi[-1] += 2 * W * (psi[-1] - psi_end)
    return J, np.concatenate([ga.ravel(), gpsi]), e, ye


fixed = t < args.delay
bounds = [((0, 0) if fixed[k] else (-args.accel, args.accel)) for k in range(N) for _ in range(2)]
bounds += [((0, 0) if fixed[k] else (-1, 3)) for k in range(N + 1)]
starts = [np.clip(CHI, 0, None), np.where(t > t_arc + 2, math.pi / 2, 0.0), np.clip(t / 6, 0, 1) * math.pi / 2,
          np.clip(t / 3, 0, 1) * math.pi / 2, np.zeros(N + 1)]
for mu in args.mu:
    best = None
    for s0 in starts:
        z0 = np.concatenate([np.zeros(2 * N), np.where(fixed, 0.0, s0)])
        r = minimize(lambda z: cost(z, mu)[:2], z0, jac=True, method="L-BFGS-B", bounds=bounds,
                     options={"maxiter": 20000, "maxfun": 10 ** 6})
        if best is None or r.fun < best.fun:
            best = r
    _, _, e, ye = cost(best.x, mu)
    c = counted > 0
    print("accel %.1f delay %.1f mu %5.1f: int |e|^2 dt %.4f, max |e| %.3f | yaw counted rms %.3f (over %.1f s)" %
          (args.accel, args.delay, mu, np.sum(e * e) * dt, np.max(np.linalg.norm(e, axis=1)),
           math.sqrt(np.mean(ye[c] ** 2)), c.sum() * dt))
    if args.trace:
        a, psi = best.x[:2 * N].reshape(N, 2), best.x[2 * N:]
        for k in range(0, N, 5):
            print("  t %5.1f  psi %5.2f  |e| %.3f  |a| %4.2f" % (t[k], psi[k], np.linalg.norm(e[k]), np.linalg.norm(a[k])))
