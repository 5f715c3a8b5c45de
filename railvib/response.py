"""Train passage over the coupled track-ground system in the time domain (thesis Sec. 5.6).

What the thesis does
--------------------
At each time step the contact forces follow from the rail and wheel displacements
(Hertz, Sec. 5.2); the rail and wheel responses are updated by adding the impulse
response of the new forces to their histories (an O(steps^2) convolution); the ground
velocities are the convolution of the rail-force histories with the rail-to-receiver
IRFs.

What we do (same model, linear in the number of steps)
------------------------------------------------------
Every IRF of the coupled system is a sum of damped exponentials
(:class:`railvib.system.ModalIRF`), so the convolution is advanced exactly per step in
modal state coordinates ``eta_r``: with the nodal rail forces ``f(t)`` linear over each
step (first-order hold),

    eta_r(t_{n+1}) = e^{lambda_r h} eta_r(t_n) + c0_r g_r(t_n) + c1_r g_r(t_{n+1}),
    g_r = sum_j W_jr f_j,     c1 = (e^{lambda h} - 1 - lambda h) / (lambda^2 h),
    c0 = (e^{lambda h} - 1) / lambda - c1,

which is the convolution of ``f`` with ``h_ij(t) = 2 Re sum_r U_ir W_jr e^{lambda_r t}``
(tested against a direct convolution with quadrature of the IRF). Rail displacement
``u = 2 Re sum_r U_r eta_r``; receiver velocity ``v = 2 Re sum_r V_r lambda_r eta_r``
(the velocity-IRF convolution). Each wheel's 3-DOF vehicle chain (Sec. 5.1, rigid mode
included) is advanced by its exact first-order-hold discretisation (matrix exponential).

Because ``u_rail(t_{n+1})`` and ``u_wheel(t_{n+1})`` depend linearly on ``F(t_{n+1})``,
the contact forces are found implicitly at every step by Newton's method on the Hertz
law (loss of contact included). An explicit update (forces from the previous step) is
unstable here: the linearised Hertz spring with a half wheelset has ``omega h ~ 0.6``
at h = 0.5 ms, and a one-step lag makes the amplitude grow ~9 % per step.

Wheel between rail nodes: the force is shared by the two neighbouring rail nodes with
linear weights and the rail displacement under the wheel is interpolated with the same
weights (consistent virtual work), not snapped to the nearest node.

Unevenness: each wheel sees ``r(y)`` of :func:`railvib.unevenness.profile`, faded in
smoothly (raised cosine) over the first half of a run-in distance before the model, so
the train starts in static equilibrium. Off the model (``y`` outside the rail nodes)
the rail is rigid.

Units: SI; z (displacements, forces on the rail) positive DOWNWARDS, as in
:mod:`railvib.contact`.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from railvib import contact
from railvib._checks import positive
from railvib.system import ModalIRF

log = logging.getLogger(__name__)

__all__ = ["Response", "simulate", "foh_coefficients", "vehicle_foh", "modal_convolve", "direct_convolution"]


def foh_coefficients(eigenvalues, h_s: float):
    """``(E, c0, c1)`` of the exact first-order-hold step for ``eta' = lambda eta + g``.

    ``eta(h) = E eta(0) + c0 g(0) + c1 g(h)`` for ``g`` linear on ``[0, h]``.
    Series for ``|lambda h| < 1e-3`` (no cancellation).
    """
    lam = np.asarray(eigenvalues, dtype=complex)
    z = lam * h_s
    E = np.exp(z)
    small = np.abs(z) < 1e-3
    zs = np.where(small, 1.0, z)
    i0 = np.where(small, h_s * (1 + z / 2 + z * z / 6 + z ** 3 / 24), np.expm1(zs) / np.where(small, 1.0, lam))
    i1 = np.where(small, h_s * (0.5 + z / 6 + z * z / 24 + z ** 3 / 120),
                  (np.expm1(zs) - zs) / (zs * zs) * h_s)
    return E, i0 - i1, i1


def vehicle_foh(M, C, K, h_s: float, dof: int = 2):
    """Exact first-order-hold discretisation of ``M u'' + C u' + K u = e_dof p(t)``.

    State ``x = [u; u']`` (6 for a 3-DOF chain). Returns ``Phi (2n, 2n)``,
    ``G1, G2 (2n,)`` with ``x(h) = Phi x(0) + G1 p(0) + G2 (p(h) - p(0))`` for ``p``
    linear on the step (Van Loan's block exponential; exact with a rigid mode).
    """
    M, C, K = (np.asarray(a, float) for a in (M, C, K))
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    B = np.concatenate([np.zeros(n), Minv[:, dof]])
    Z = np.zeros((2 * n + 2, 2 * n + 2))
    Z[:2 * n, :2 * n] = A
    Z[:2 * n, 2 * n] = B
    Z[2 * n, 2 * n + 1] = 1.0 / h_s
    X = sla.expm(Z * h_s)
    return X[:2 * n, :2 * n], X[:2 * n, 2 * n], X[:2 * n, 2 * n + 1]


def _weights(y_nodes: np.ndarray, y: np.ndarray):
    """Linear interpolation on the rail nodes: left node j, weight t of node j+1,
    and an 'on model' mask (strictly inside the first and last node)."""
    on = (y > y_nodes[0]) & (y < y_nodes[-1])
    j = np.clip(np.searchsorted(y_nodes, y) - 1, 0, y_nodes.size - 2)
    t = np.clip((y - y_nodes[j]) / (y_nodes[j + 1] - y_nodes[j]), 0.0, 1.0)
    return j, t, on


def _fade(y: np.ndarray, y0: float, y1: float) -> np.ndarray:
    s = np.clip((y - y0) / (y1 - y0), 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * s)


@dataclass(frozen=True, eq=False)
class Response:
    """Result of a train passage (Sec. 5.6).

    Attributes
    ----------
    time_s : (n_t,) s
    contact_force_n : (n_axles, n_t) N, compressive, >= 0
    wheel_displacement_m : (n_axles, n_t) m, down, from the static state
    rail_displacement_m : (n_axles, n_t) m, the rail under each wheel (0 off the model)
    unevenness_m : (n_axles, n_t) m, the (faded-in) unevenness each wheel sees
    axle_y_m : (n_axles, n_t) m, wheel positions along the track
    receiver_velocity_m_s : (n_receivers, 3, n_t) m/s, components x, y, z (z down)
    receiver_xy_m : (n_receivers, 2) m
    attrs : dict (provenance, health)
    """

    time_s: np.ndarray
    contact_force_n: np.ndarray
    wheel_displacement_m: np.ndarray
    rail_displacement_m: np.ndarray
    unevenness_m: np.ndarray
    axle_y_m: np.ndarray
    receiver_velocity_m_s: np.ndarray
    receiver_xy_m: np.ndarray
    attrs: dict = field(default_factory=dict)

    FIELDS = ("time_s", "contact_force_n", "wheel_displacement_m", "rail_displacement_m", "unevenness_m",
              "axle_y_m", "receiver_velocity_m_s", "receiver_xy_m")
    UNITS = {"time_s": "s", "contact_force_n": "N", "wheel_displacement_m": "m", "rail_displacement_m": "m",
             "unevenness_m": "m", "axle_y_m": "m", "receiver_velocity_m_s": "m/s", "receiver_xy_m": "m"}

    def replace(self, **changes):
        """A copy with fields replaced."""
        import dataclasses

        return dataclasses.replace(self, **changes)

    @property
    def sampling_rate_hz(self) -> float:
        return 1.0 / float(self.time_s[1] - self.time_s[0])

    def save(self, path) -> None:
        from railvib import h5io

        with h5io.atomic_h5(path) as h5:
            h5io.write_header(h5, "Response", provenance=self.attrs.get("provenance"),
                              health=self.attrs.get("health"), units=self.UNITS)
            for name in self.FIELDS:
                h5.create_dataset(name, data=getattr(self, name), compression="gzip", compression_opts=1)

    @classmethod
    def load(cls, path) -> "Response":
        from railvib import h5io

        with h5io.open_stage(path, "Response") as h5:
            h5io.require(h5, cls.FIELDS)
            data = {k: h5[k][()] for k in cls.FIELDS}
            attrs = {"provenance": h5io.read_json_attr(h5, "provenance"), "health": h5io.read_json_attr(h5, "health")}
        return cls(**data, attrs=attrs)


def simulate(irf: ModalIRF, train, *, speed_m_s: float, step_s: float, duration_s: float, k_h: float,
             unevenness=None, run_in_m: float = 10.0, rail_residual=None, newton_tol_n: float = 1e-6,
             wheel_on_rail: str = "linear", progress=None) -> Response:
    """A train passage at constant speed (Sec. 5.6).

    Parameters
    ----------
    irf : ModalIRF
        Coupled track-ground modes at the rail and receiver DOFs.
    train : railvib.vehicle.Train
        Axle layout, static wheel loads and the 3-DOF chain of every axle.
    speed_m_s : float
        Train speed in m/s (> 0).
    step_s, duration_s : float
        Time step and duration in s (thesis: 0.5 ms, 9 s).
    k_h : float
        Hertz constant, N/m^1.5.
    unevenness : callable(y_m) -> r_m, optional
        Rail unevenness (m, positive down) at positions y (m); None: smooth rail.
    run_in_m : float
        The first axle starts ``run_in_m`` before the model (y = 0); the unevenness
        fades in over the first half of the run-in.
    rail_residual : (n_rail, n_rail) array, optional
        Quasi-static residual flexibility of the rail nodes (m/N) added to the modal
        rail displacement (static correction for the modes above the cut-off).
    newton_tol_n : float
        Contact-force tolerance of the implicit step, N.
    wheel_on_rail : "linear" (default) or "nearest"
        How a wheel between two rail nodes loads the rail: shared by the two nodes with
        linear weights, or (the thesis' rule, for comparison) wholly at the nearest node.
    progress : callable(str), optional
        Receives a line every 10 % of the steps.
    """
    for name, val, unit in (("speed_m_s", speed_m_s, "m/s"), ("step_s", step_s, "s"), ("duration_s", duration_s, "s"),
                            ("k_h", k_h, "N/m^1.5"), ("run_in_m", run_in_m, "m")):
        positive(val, name, unit)
    if wheel_on_rail not in ("linear", "nearest"):
        raise ValueError(f"wheel_on_rail must be 'linear' or 'nearest'; got {wheel_on_rail!r}")
    say = progress or (lambda s: None)
    t0 = time.perf_counter()
    n_t = int(round(duration_s / step_s)) + 1
    t = np.arange(n_t) * step_s
    lam = irf.eigenvalues
    E, c0, c1 = foh_coefficients(lam, step_s)
    U, W = irf.rail_u, irf.rail_w
    y_nodes = irf.rail_y_m
    n_ax = train.n_axles
    y_start = -run_in_m - np.asarray(train.axle_positions_m, float)
    Wst = np.asarray(train.wheel_loads_n, float)
    dst = contact.static_deflection(Wst, k_h)
    if unevenness is None:
        r_fun = lambda y: np.zeros_like(y)  # noqa: E731
    else:
        r_fun = lambda y: np.asarray(unevenness(y), float) * _fade(y, -run_in_m, -0.5 * run_in_m)  # noqa: E731
    # vehicle discretisations (one per distinct axle model)
    cache, Phi, G1, G2 = {}, [], [], []
    for a in train.axles:
        if a not in cache:
            cache[a] = vehicle_foh(*a.matrices(), step_s, dof=2)
        P, g1, g2 = cache[a]
        Phi.append(P)
        G1.append(g1)
        G2.append(g2)
    Phi, G1, G2 = np.array(Phi), np.array(G1), np.array(G2)
    # Hertz contact resonance of a wheel on a rigid rail: the implicit step resolves it
    # only if omega h is small (measured: h = 2 ms, omega h = 2.4 chatters in and out of contact)
    k_lin = contact.linearised_stiffness(Wst, k_h)
    m_w = np.array([a.wheel_mass_kg for a in train.axles])
    omega_h = float(np.max(np.sqrt(k_lin / m_w)) * step_s)
    if omega_h > 1.0:
        log.warning("time step %.3g s is coarse for the Hertz contact resonance (omega h = %.2f > 1)",
                    step_s, omega_h)
    x = np.zeros((n_ax, 6))
    gam = G2[:, 2]                      # wheel displacement per unit force change
    eta = np.zeros(lam.size, complex)
    # receiver velocities from the modal states in blocks of steps (memory O(block x modes))
    V = irf.receiver_u * lam                                       # (n_rec, 3, n_modes)
    vel = np.empty(V.shape[:2] + (n_t,))
    block = 2048
    buf = np.empty((block, lam.size), complex)

    def store(k, state):
        buf[k % block] = state
        if k % block == block - 1 or k == n_t - 1:
            k0 = k - k % block
            vel[:, :, k0:k + 1] = 2.0 * np.real(np.einsum("rcm,tm->rct", V, buf[:k - k0 + 1]))

    store(0, eta)
    out_F = np.empty((n_ax, n_t))
    out_uw = np.zeros((n_ax, n_t))
    out_ur = np.zeros((n_ax, n_t))
    out_r = np.empty((n_ax, n_t))
    out_y = y_start[:, None] + speed_m_s * t[None, :]
    out_r[:, 0] = r_fun(out_y[:, 0])
    F = np.asarray(contact.contact_force(0.0, 0.0, out_r[:, 0], Wst, k_h), float)
    out_F[:, 0] = F
    g_prev = np.zeros(lam.size, complex)   # modal load at step n
    iters_max, iters_total, lost = 0, 0, 0
    marks = set(np.linspace(0, n_t - 1, 11).astype(int)[1:])
    for n in range(n_t - 1):
        y = out_y[:, n + 1]
        j, tt, on = _weights(y_nodes, y)
        if wheel_on_rail == "nearest":
            tt = np.round(tt)
        act = np.flatnonzero(on)
        eta_pred = E * eta + c0 * g_prev
        r = r_fun(y)
        out_r[:, n + 1] = r
        u_n = Wst - F
        xw_pred = np.einsum("aij,aj->ai", Phi, x) + (G1 - G2) * u_n[:, None] + G2 * Wst[:, None]
        b_w = xw_pred[:, 2]              # wheel displacement if F_{n+1} = 0
        a_r = np.zeros(n_ax)
        Gm = np.zeros((n_ax, n_ax))
        if act.size:
            ja, ta = j[act], tt[act]
            Nu = (1 - ta)[:, None] * U[ja] + ta[:, None] * U[ja + 1]
            Nw = (1 - ta)[:, None] * W[ja] + ta[:, None] * W[ja + 1]
            a_r[act] = 2.0 * np.real(Nu @ eta_pred)
            Gm[np.ix_(act, act)] = 2.0 * np.real((Nu * c1) @ Nw.T)
            if rail_residual is not None:
                R = rail_residual
                Rn = ((1 - ta)[:, None] * ((1 - ta)[None, :] * R[np.ix_(ja, ja)] + ta[None, :] * R[np.ix_(ja, ja + 1)])
                      + ta[:, None] * ((1 - ta)[None, :] * R[np.ix_(ja + 1, ja)] + ta[None, :] * R[np.ix_(ja + 1, ja + 1)]))
                Gm[np.ix_(act, act)] += Rn
        H = Gm + np.diag(gam)
        c = dst + b_w - a_r - r
        Fk = F.copy()
        for it in range(60):
            d = c - H @ Fk
            dp = np.maximum(d, 0.0)
            res = Fk - k_h * dp ** 1.5
            J = np.eye(n_ax) + (1.5 * k_h * np.sqrt(dp))[:, None] * H
            step = np.linalg.solve(J, res)
            Fk = np.maximum(Fk - step, 0.0)
            if np.abs(step).max() <= newton_tol_n:
                break
        else:
            raise RuntimeError(f"contact Newton iteration did not converge at t = {t[n + 1]:.4f} s "
                               f"(last correction {np.abs(step).max():.3g} N)")
        iters_max = max(iters_max, it + 1)
        iters_total += it + 1
        F = Fk
        lost += int(np.count_nonzero(F == 0.0))
        # update states with the converged forces
        if act.size:
            g_new = Nw.T @ F[act]
            eta = eta_pred + c1 * g_new
            out_ur[act, n + 1] = a_r[act] + Gm[np.ix_(act, act)] @ F[act]
        else:
            g_new = np.zeros(lam.size, complex)
            eta = eta_pred
        x = xw_pred - G2 * F[:, None]
        out_uw[:, n + 1] = x[:, 2]
        out_F[:, n + 1] = F
        g_prev = g_new
        store(n + 1, eta)
        if n + 1 in marks:
            say(f"step {n + 1}/{n_t - 1} (t = {t[n + 1]:.2f} s): {act.size} wheels on the model, "
                f"max contact force {F.max() / 1e3:.1f} kN, {time.perf_counter() - t0:.1f} s")
    health = {"steps": int(n_t - 1), "contact_omega_h": omega_h, "newton_iterations_max": int(iters_max),
              "newton_iterations_mean": float(iters_total / max(n_t - 1, 1)),
              "contact_loss_samples": int(lost), "seconds": float(time.perf_counter() - t0),
              "last_axle_left_model": bool(out_y[-1, -1] > y_nodes[-1]),
              "max_contact_force_n": float(out_F.max()), "min_contact_force_n": float(out_F.min())}
    if not health["last_axle_left_model"]:
        log.warning("the last axle is still on the model at t = %.2f s; extend duration_s", t[-1])
    attrs = {"health": health}
    return Response(time_s=t, contact_force_n=out_F, wheel_displacement_m=out_uw, rail_displacement_m=out_ur,
                    unevenness_m=out_r, axle_y_m=out_y, receiver_velocity_m_s=vel,
                    receiver_xy_m=np.asarray(irf.receiver_xy_m, float), attrs=attrs)


def modal_convolve(irf: ModalIRF, nodal_force_n: np.ndarray, step_s: float):
    """Rail displacements and receiver velocities for given rail-node force histories.

    The linear part of :func:`simulate` on its own: first-order-hold recursion in modal
    coordinates, O(n_t n_modes).

    Parameters
    ----------
    nodal_force_n : (n_rail, n_t) N, downwards, at times ``k * step_s``

    Returns
    -------
    rail_displacement_m : (n_rail, n_t) m
    receiver_velocity_m_s : (n_receivers, 3, n_t) m/s
    """
    f = np.asarray(nodal_force_n, float)
    if f.ndim != 2 or f.shape[0] != irf.rail_y_m.size:
        raise ValueError(f"nodal_force_n must have shape (n_rail = {irf.rail_y_m.size}, n_t); got {f.shape}")
    E, c0, c1 = foh_coefficients(irf.eigenvalues, step_s)
    g = irf.rail_w.T @ f                       # (n_modes, n_t)
    eta = np.zeros_like(g)
    for n in range(1, f.shape[1]):
        eta[:, n] = E * eta[:, n - 1] + c0 * g[:, n - 1] + c1 * g[:, n]
    rail = 2.0 * np.real(irf.rail_u @ eta)
    vel = 2.0 * np.real(np.einsum("rcm,mt->rct", irf.receiver_u * irf.eigenvalues, eta))
    return rail, vel


def direct_convolution(kernel: np.ndarray, force: np.ndarray) -> np.ndarray:
    """Reference discrete convolution ``u_n = sum_{m <= n} K_{n-m} f_m``.

    kernel : (n_out, n_in, n_t) samples of the discrete kernel; force : (n_in, n_t).
    O(n_t^2): for tests only.
    """
    n_out, n_in, n_t = kernel.shape
    out = np.zeros((n_out, n_t))
    for n in range(n_t):
        out[:, n] = np.einsum("ijk,jk->i", kernel[:, :, n::-1], force[:, :n + 1]) if n else kernel[:, :, 0] @ force[:, 0]
    return out
