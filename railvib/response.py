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
The contact forces are found implicitly (an explicit update, forces from the previous
step, is unstable: a one-step lag makes the amplitude grow ~9 % per step at omega h ~
0.6).

Vehicle and contact in sub-steps (the modal convolution stays on the step)
--------------------------------------------------------------------------
A wheel on its Hertz spring oscillates far faster than the track-ground modes: on a
rigid rail ``omega = sqrt(k_lin / m_w)`` with ``k_lin = 1.5 k_H^(2/3) W^(1/3)`` gives
``omega h`` = 0.62 for the Thalys and 1.79 for the T2000 tram's 160 kg trailer
wheelset at h = 0.5 ms (:func:`contact_omega_rad_s`), and ``omega`` grows as
``F^(1/6)`` with the force. Solved once per step, the contact is not resolved: the tram
lost contact in 83 % of its wheel samples with 205 MN peaks, a 2 mm dip at 300 km/h
gives forces off by 1.3 x the static load (``tests/test_contact_dynamics.py``). So each
step is split into ``m`` sub-steps ``h_s = h / m`` (:func:`contact_substeps`: ``omega
h_s <= 0.25`` by default, 3 for the Thalys, 8 for the tram), and at every sub-point:

* the contact forces are piecewise linear on the sub-grid, and the modal states are
  advanced over the whole step exactly for that history,
  ``eta(t_{n+1}) = e^{lambda h} eta(t_n) + sum_k w_k g(s_k)`` (the sum of the ``m``
  first-order-hold sub-steps, :func:`substep_weights`): the convolution stays on the
  0.5 ms grid, one update per mode and step;
* the rail under a wheel at sub-point ``s_j`` is the free decay of the modal states
  from ``t_n`` plus the response to the forces of the sub-points before (the lagged
  flexibilities ``2 Re U diag(w_l) W^T`` of the rail nodes, formed once per passage)
  plus its instantaneous flexibility within the sub-step: the modal part's
  ``2 Re U diag(c1) W^T`` and the static residual of the modes above the band
  (``rail_residual``), which is what the wheel sees of the rail's stiffness above the
  retained band;
* each axle's chain is advanced by its exact discretisation at ``h_s`` (matrix
  exponential), with Fox-Goodwin weights for the wheel's own response to the change
  of its contact force (``-h_s^2 / (12 m_w)`` on the wheel displacement): exact
  first-order hold alone is Newmark's linear-acceleration rule for the contact
  resonance (period error ``(omega h)^2 / 24``), Fox-Goodwin's is fourth order
  (measured: the tram's trailer wheel ringing after a landing on the rigid rail, error
  20 % of its peak force at 8 sub-steps without, 1.9 % with);
* the contact forces solve ``F = k_H max(c - H F, 0)^1.5`` by projected Newton (loss
  of contact included), ``H`` the wheels' and the rail's flexibility within the
  sub-step.

With ``m = 1`` this is the one-step scheme of before apart from the Fox-Goodwin term.
:func:`check_health` gates a passage on its step resolution, contact loss and peak
forces (config ``response_health``).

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
import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from railvib import contact
from railvib.progress import eta as progress_eta
from railvib._checks import positive
from railvib.system import ModalIRF

log = logging.getLogger(__name__)

MAX_SUBSTEPS = 64
"""Most sub-steps per time step :func:`simulate` takes."""
DEFAULT_SUBSTEP_OMEGA_H = 0.25
"""Default resolution ``omega h_sub`` of the stiffest wheel's contact resonance (rigid rail)."""

__all__ = ["Response", "simulate", "contact_substeps", "contact_omega_rad_s", "HEALTH_LIMIT_KEYS", "health_excess",
           "check_health", "foh_coefficients", "vehicle_foh", "modal_convolve", "direct_convolution",
           "substep_weights"]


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
        """Samples per second of ``time_s``, Hz."""
        return 1.0 / float(self.time_s[1] - self.time_s[0])

    def save(self, path) -> None:
        """Write to HDF5 atomically (kind ``"Response"``)."""
        from railvib import h5io

        with h5io.atomic_h5(path) as h5:
            h5io.write_header(h5, "Response", provenance=self.attrs.get("provenance"),
                              health=self.attrs.get("health"), units=self.UNITS)
            for name in self.FIELDS:
                h5.create_dataset(name, data=getattr(self, name), compression="gzip", compression_opts=1)

    @classmethod
    def load(cls, path) -> "Response":
        """Read a Response written by :meth:`save` (StageFileError for a bad file)."""
        from railvib import h5io

        with h5io.open_stage(path, "Response") as h5:
            h5io.require(h5, cls.FIELDS)
            data = {k: h5[k][()] for k in cls.FIELDS}
            attrs = {"provenance": h5io.read_json_attr(h5, "provenance"), "health": h5io.read_json_attr(h5, "health")}
        return cls(**data, attrs=attrs)


def contact_omega_rad_s(wheel_load_n, wheel_mass_kg, k_h: float):
    """Angular frequency of a wheel on its linearised Hertz spring over a rigid rail, rad/s.

    ``sqrt(k_lin / m_w)`` with ``k_lin = 1.5 k_H^(2/3) W^(1/3)`` the tangent contact
    stiffness at the load ``W`` (:func:`railvib.contact.linearised_stiffness`). An upper
    bound of the wheel-rail contact resonance: a flexible rail in series lowers it.

    Parameters
    ----------
    wheel_load_n : float or (n_axles,) array, N
        Contact force at which the spring is linearised (the static wheel load, or the
        largest force reached).
    wheel_mass_kg : float or (n_axles,) array, kg
        The wheel's mass (half wheelset in the half model).
    k_h : float
        Hertz constant, N/m^1.5.

    Returns
    -------
    float or (n_axles,) array, rad/s
    """
    load = np.asarray(wheel_load_n, float)
    k_lin = 1.5 * positive(k_h, "k_h", "N/m^1.5") ** (2.0 / 3.0) * np.cbrt(np.maximum(load, 0.0))
    out = np.sqrt(k_lin / np.asarray(wheel_mass_kg, float))
    return float(out) if out.ndim == 0 else out


def contact_substeps(train, k_h: float, step_s: float, substep_omega_h: float = DEFAULT_SUBSTEP_OMEGA_H) -> int:
    """Sub-steps per time step that resolve the stiffest wheel's contact resonance.

    ``ceil(omega h / substep_omega_h)`` with ``omega`` of :func:`contact_omega_rad_s` at
    the static wheel load (rigid rail, the upper bound), at least 1 and at most
    :data:`MAX_SUBSTEPS`. Examples at h = 0.5 ms, ``k_H`` = 1.153e11 N/m^1.5 and the
    default 0.25: Thalys (omega h = 0.62) 3, the T2000 tram's 160 kg trailer wheelset
    (omega h = 1.79) 8.

    Parameters
    ----------
    train : railvib.vehicle.Train
    k_h : float, N/m^1.5
    step_s : float, s
    substep_omega_h : float
        Largest ``omega h_sub`` wanted (> 0).
    """
    positive(substep_omega_h, "substep_omega_h")
    m_w = np.array([a.wheel_mass_kg for a in train.axles])
    omega_h = float(np.max(contact_omega_rad_s(train.wheel_loads_n, m_w, k_h)) * positive(step_s, "step_s", "s"))
    return int(min(MAX_SUBSTEPS, max(1, math.ceil(omega_h / substep_omega_h - 1e-9))))


def substep_weights(eigenvalues, step_s: float, substeps: int):
    """First-order-hold weights of the sub-grid ``s_k = t_n + k h / m`` (k = 0..m).

    For a modal load ``g`` linear between the sub-points,

        eta(s_j) = e^{lambda j h_s} eta(t_n) + sum_{k=0..j} w_{jk} g(s_k),
        w_{j0} = A_j,  w_{jk} = A_{j-k} + B_{j-k} (0 < k < j),  w_{jj} = B_0,
        A_l = c0 e^{lambda (l-1) h_s},  B_l = c1 e^{lambda l h_s},

    with ``(c0, c1)`` of :func:`foh_coefficients` at ``h_s = h / m``: the sum of the
    exact sub-step updates.

    Parameters
    ----------
    eigenvalues : (n_modes,) complex array
        The modal eigenvalues ``lambda``, rad/s.
    step_s : float
        The time step ``h``, s.
    substeps : int
        The number ``m >= 1`` of sub-steps per time step.

    Returns
    -------
    decay : (m + 1, n_modes) complex array
        ``e^{lambda k h_s}``, dimensionless.
    lag_a : (m, n_modes) complex array
        ``A_l`` for l = 1..m (row l - 1), s.
    lag_b : (m, n_modes) complex array
        ``B_l`` for l = 0..m-1 (row l), s.
    end : (m + 1, n_modes) complex array
        ``w_{mk}``: the weights of the whole step, s.
    """
    lam = np.asarray(eigenvalues, complex)
    m = int(substeps)
    hs = step_s / m
    _, c0, c1 = foh_coefficients(lam, hs)
    decay = np.exp(np.multiply.outer(np.arange(m + 1) * hs, lam))
    lag_a = c0 * decay[:m]
    lag_b = c1 * decay[:m]
    end = np.empty((m + 1, lam.size), complex)
    end[0] = lag_a[m - 1]
    for k in range(1, m):
        end[k] = lag_a[m - k - 1] + lag_b[m - k]
    end[m] = lag_b[0]
    return decay, lag_a, lag_b, end


def _lag_flexibilities(rail_u, rail_w, lag):
    """``2 Re U diag(lag_l) W^T`` for every row of ``lag``: (n_lags, n_rail, n_rail), m/N.

    In real arithmetic (numpy's complex products of transposed operands are slow)."""
    ur, ui = np.ascontiguousarray(rail_u.real), np.ascontiguousarray(rail_u.imag)
    wr_t, wi_t = np.ascontiguousarray(rail_w.real.T), np.ascontiguousarray(rail_w.imag.T)
    return np.stack([2.0 * ((ur * w.real - ui * w.imag) @ wr_t - (ur * w.imag + ui * w.real) @ wi_t) for w in lag])


def _interpolation(y_nodes, y, nearest: bool):
    """Rows of the rail-node interpolation at the wheel positions ``y`` (any shape, m).

    Returns the left node ``j``, the weight ``t`` of node ``j + 1`` and the on-model mask."""
    j, t, on = _weights(y_nodes, y)
    if nearest:
        t = np.round(t)
    return j, t, on


def _newton_contact(F0, c, h_diag, active, h_off, k_h: float, tol_n: float, t_s: float):
    """Solve ``F = k_H max(c - H F, 0)^1.5`` for the compressive forces ``F >= 0`` (N).

    ``H`` (m/N) is the flexibility seen at the contacts within a sub-step: its diagonal
    ``h_diag`` (n_ax,) (the wheel's own plus the rail's) and, between the wheels
    ``active`` on the model, the rail's off-diagonal coupling ``h_off`` (n_act, n_act,
    zero diagonal; None for fewer than two wheels on the model). The other wheels (rigid
    rail) are independent scalar problems. Projected Newton from ``F0``.

    Returns ``(F, iterations)``.
    """
    F = F0.copy()
    coupled = h_off is not None
    if coupled:
        H_act = h_off + np.diag(h_diag[active])
        pair = active.size == 2
    for it in range(60):
        d = c - h_diag * F
        if coupled:
            d[active] -= h_off @ F[active]
        dp = np.maximum(d, 0.0)
        root = np.sqrt(dp)
        res = F - k_h * dp * root
        slope = 1.5 * k_h * root
        step = res / (1.0 + slope * h_diag)
        if coupled:
            J = slope[active, None] * H_act
            J.flat[::active.size + 1] += 1.0
            ra = res[active]
            if pair:                       # 2 x 2 by hand (the common case: a bogie on the model)
                det = J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]
                step[active] = ((J[1, 1] * ra[0] - J[0, 1] * ra[1]) / det, (J[0, 0] * ra[1] - J[1, 0] * ra[0]) / det)
            else:
                step[active] = np.linalg.solve(J, ra)
        F = np.maximum(F - step, 0.0)
        if np.abs(step).max() <= tol_n:
            return F, it + 1
    raise RuntimeError(f"contact Newton iteration did not converge at t = {t_s:.5f} s "
                       f"(last correction {np.abs(step).max():.3g} N)")


def simulate(irf: ModalIRF, train, *, speed_m_s: float, step_s: float, duration_s: float, k_h: float,
             unevenness=None, run_in_m: float = 10.0, rail_residual=None, newton_tol_n: float = 1e-6,
             wheel_on_rail: str = "linear", substeps=None, substep_omega_h: float = DEFAULT_SUBSTEP_OMEGA_H,
             progress=None) -> Response:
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
        Time step of the output and of the modal update, and duration, in s (thesis:
        0.5 ms, 9 s).
    k_h : float
        Hertz constant, N/m^1.5.
    unevenness : callable(y_m) -> r_m, optional
        Rail unevenness (m, positive down) at positions y (m); None: smooth rail.
    run_in_m : float
        The first axle starts ``run_in_m`` before the model (y = 0); the unevenness
        fades in over the first half of the run-in.
    rail_residual : (n_rail, n_rail) array, optional
        Quasi-static residual flexibility of the rail nodes (m/N) added to the modal
        rail displacement (static correction for the modes above the cut-off): the
        rail's instantaneous flexibility under the wheel.
    newton_tol_n : float
        Contact-force tolerance of the implicit sub-step, N.
    wheel_on_rail : "linear" (default) or "nearest"
        How a wheel between two rail nodes loads the rail: shared by the two nodes with
        linear weights, or (the thesis' rule, for comparison) wholly at the nearest node.
    substeps : int, optional
        Sub-steps per time step of the vehicle and contact (>= 1). None: chosen by
        :func:`contact_substeps` so that ``omega h_sub <= substep_omega_h`` for the
        stiffest wheel on a rigid rail.
    substep_omega_h : float
        Target resolution of the contact resonance when ``substeps`` is None.
    progress : callable(str), optional
        Receives a line every 10 % of the steps.

    Returns
    -------
    Response
        Samples at ``k * step_s``; ``attrs["health"]`` holds the step resolution
        (``substeps``, ``contact_omega_h`` of the sub-step at the static load,
        ``contact_omega_h_peak`` at the largest force, ``contact_omega_h_step`` of the
        whole step), the contact loss (samples, fraction, on the model, episodes) and the
        force range (``peak_to_static``); :func:`check_health` gates them.
    """
    for name, val, unit in (("speed_m_s", speed_m_s, "m/s"), ("step_s", step_s, "s"), ("duration_s", duration_s, "s"),
                            ("k_h", k_h, "N/m^1.5"), ("run_in_m", run_in_m, "m")):
        positive(val, name, unit)
    if wheel_on_rail not in ("linear", "nearest"):
        raise ValueError(f"wheel_on_rail must be 'linear' or 'nearest'; got {wheel_on_rail!r}")
    if substeps is None:
        m = contact_substeps(train, k_h, step_s, substep_omega_h)
    else:
        m = int(substeps)
        if m != substeps or not 1 <= m <= MAX_SUBSTEPS:
            raise ValueError(f"substeps must be an integer in [1, {MAX_SUBSTEPS}]; got {substeps!r}")
    say = progress or (lambda s: None)
    nearest = wheel_on_rail == "nearest"
    t0 = time.perf_counter()
    n_t = int(round(duration_s / step_s)) + 1
    t = np.arange(n_t) * step_s
    hs = step_s / m
    lam = irf.eigenvalues
    U, W = irf.rail_u, irf.rail_w
    # real and imaginary parts, contiguous: the per-step products run as real BLAS calls
    Ur, Ui = np.ascontiguousarray(U.real), np.ascontiguousarray(U.imag)
    Wr, Wi = np.ascontiguousarray(W.real), np.ascontiguousarray(W.imag)
    y_nodes = irf.rail_y_m
    n_ax = train.n_axles
    y_start = -run_in_m - np.asarray(train.axle_positions_m, float)
    Wst = np.asarray(train.wheel_loads_n, float)
    dst = contact.static_deflection(Wst, k_h)
    if unevenness is None:
        r_fun = lambda y: np.zeros_like(y)  # noqa: E731
    else:
        r_fun = lambda y: np.asarray(unevenness(y), float) * _fade(y, -run_in_m, -0.5 * run_in_m)  # noqa: E731
    # exact first-order-hold discretisation of every distinct axle model at the sub-step
    foh, Phi, G1, G2 = {}, [], [], []
    for a in train.axles:
        if a not in foh:
            foh[a] = vehicle_foh(*a.matrices(), hs, dof=2)
        Phi.append(foh[a][0])
        G1.append(foh[a][1])
        G2.append(foh[a][2])
    Phi, G1, G2 = np.array(Phi), np.array(G1), np.array(G2)
    m_w = np.array([a.wheel_mass_kg for a in train.axles])
    G2[:, 2] -= hs * hs / (12.0 * m_w)   # Fox-Goodwin weights for the wheel's contact resonance (module docstring)
    gam = G2[:, 2]                      # wheel displacement per unit force change over a sub-step
    omega = contact_omega_rad_s(Wst, m_w, k_h)
    # modal weights of the sub-grid and the rail's flexibility between the sub-points
    decay, lag_a, lag_b, w_end = substep_weights(lam, step_s, m)
    E = decay[m]
    QA = _lag_flexibilities(U, W, lag_a)           # (m, n_rail, n_rail): left ends, lags 1..m
    QB = _lag_flexibilities(U, W, lag_b)           # right ends, lags 0..m-1
    QC = QA[:m - 1] + QB[1:]                       # interior sub-points, lags 1..m-1
    R = np.zeros((y_nodes.size,) * 2) if rail_residual is None else np.asarray(rail_residual, float)
    Q0 = QB[0] + R                                 # instantaneous flexibility of a sub-step
    del QB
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

    eta = np.zeros(lam.size, complex)
    store(0, eta)
    x = np.zeros((n_ax, 6))
    out_F = np.empty((n_ax, n_t))
    out_uw = np.zeros((n_ax, n_t))
    out_ur = np.zeros((n_ax, n_t))
    out_y = y_start[:, None] + speed_m_s * t[None, :]
    out_r = r_fun(out_y)
    sub_y = speed_m_s * hs * np.arange(m + 1)                  # wheel travel to the sub-points of a step
    F = np.asarray(contact.contact_force(0.0, 0.0, out_r[:, 0], Wst, k_h), float)
    out_F[:, 0] = F
    iters_max, iters_total, lost, lost_sub, episodes, lost_on, on_total = 0, 0, 0, 0, 0, 0, 0
    in_flight = F == 0.0
    f_loc = np.zeros((m + 1, 0))
    marks = set(np.linspace(0, n_t - 1, 11).astype(int)[1:])
    for n in range(n_t - 1):
        ys = out_y[:, n, None] + sub_y                            # (n_ax, m + 1) positions at the sub-points
        r_s = r_fun(ys)
        j, tt, on = _interpolation(y_nodes, ys, nearest)
        nodes = np.unique(np.concatenate([j[on], j[on] + 1]))
        nn = nodes.size
        if nn:
            loc = np.searchsorted(nodes, j)                      # local index of the left node (where on)
            N = np.zeros((m + 1, n_ax, nn))                      # interpolation rows per sub-point
            kk, aa = np.nonzero(on.T)
            N[kk, aa, loc.T[kk, aa]] = 1.0 - tt.T[kk, aa]
            N[kk, aa, loc.T[kk, aa] + 1] += tt.T[kk, aa]
            ix = np.ix_(nodes, nodes)
            free = decay[1:] * eta                               # (m, n_modes): free decay to the sub-points
            d_free = 2.0 * (free.real @ Ur[nodes].T - free.imag @ Ui[nodes].T)   # (m, nn) rail at the nodes
            qa, qc, q0 = QA[:, ix[0], ix[1]], QC[:, ix[0], ix[1]], Q0[ix]
            f_loc = np.zeros((m + 1, nn))
            f_loc[0] = N[0].T @ F
        rail_last = None
        F_old = F
        for s in range(1, m + 1):
            xw_pred = np.einsum("aij,aj->ai", Phi, x) + (G1 - G2) * (Wst - F)[:, None] + G2 * Wst[:, None]
            c = dst + xw_pred[:, 2] - r_s[:, s]
            h_diag = gam
            act = np.flatnonzero(on[:, s]) if nn else ()
            h_off = None
            if len(act):
                Na = N[s][act]                                   # (n_act, nn)
                d = d_free[s - 1] + qa[s - 1] @ f_loc[0]
                if s > 1:
                    d = d + np.einsum("kab,kb->a", qc[s - 2::-1], f_loc[1:s])
                a_r = Na @ d                                     # rail under the wheels if F_s = 0
                G_r = Na @ q0 @ Na.T                             # the rail's flexibility within the sub-step
                c[act] -= a_r
                h_diag = gam.copy()
                h_diag[act] += np.diag(G_r)
                if act.size > 1:
                    h_off = G_r - np.diag(np.diag(G_r))
                if s == m:
                    rail_last = (act, a_r, G_r)
            guess = np.maximum(2.0 * F - F_old, 0.0) if s > 1 else F   # linear extrapolation
            F_old = F
            F, it = _newton_contact(guess, c, h_diag, np.asarray(act, int), h_off, k_h, newton_tol_n, t[n] + s * hs)
            iters_max = max(iters_max, it)
            iters_total += it
            x = xw_pred - G2 * F[:, None]
            if nn:
                f_loc[s] = N[s].T @ F
            flight = F == 0.0
            lost_sub += int(np.count_nonzero(flight))
            episodes += int(np.count_nonzero(flight & ~in_flight))
            in_flight = flight
        # the modal states at t_{n+1}: exact for the sub-step force history
        if nn:
            g = f_loc @ Wr[nodes] + 1j * (f_loc @ Wi[nodes])     # (m + 1, n_modes) modal loads at the sub-points
            eta = E * eta + np.sum(w_end * g, axis=0)
            if rail_last is not None:
                act, a_r, G_r = rail_last
                out_ur[act, n + 1] = a_r + G_r @ F[act]
        else:
            eta = E * eta
        lost += int(np.count_nonzero(F == 0.0))
        lost_on += int(np.count_nonzero((F == 0.0) & on[:, m]))
        on_total += int(np.count_nonzero(on[:, m]))
        out_uw[:, n + 1] = x[:, 2]
        out_F[:, n + 1] = F
        store(n + 1, eta)
        if n + 1 in marks:
            say(f"step {n + 1}/{n_t - 1} (t = {t[n + 1]:.2f} s): {int(np.count_nonzero(on[:, m]))} wheels on the "
                f"model, max contact force {F.max() / 1e3:.1f} kN, {progress_eta(t0, (n + 1) / (n_t - 1))}")
    F_peak = out_F.max(axis=1)
    y_on = (out_y > y_nodes[0]) & (out_y < y_nodes[-1])
    F_on = np.where(y_on, out_F, 0.0).max(axis=1)
    health = {"steps": int(n_t - 1), "substeps": int(m), "substep_s": float(hs),
              "contact_omega_h": float(np.max(omega) * hs),
              "contact_omega_h_peak": float(np.max(contact_omega_rad_s(F_peak, m_w, k_h)) * hs),
              "contact_omega_h_step": float(np.max(omega) * step_s),
              "newton_iterations_max": int(iters_max),
              "newton_iterations_mean": float(iters_total / max((n_t - 1) * m, 1)),
              "contact_loss_samples": int(lost), "wheel_samples": int(n_ax * n_t),
              "contact_loss_fraction": float(lost / (n_ax * n_t)),
              "contact_loss_samples_on_model": int(lost_on), "on_model_samples": int(on_total),
              "contact_loss_fraction_on_model": float(lost_on / max(on_total, 1)),
              "contact_loss_substeps": int(lost_sub), "contact_loss_episodes": int(episodes),
              "seconds": float(time.perf_counter() - t0),
              "last_axle_left_model": bool(out_y[-1, -1] > y_nodes[-1]),
              "max_contact_force_n": float(out_F.max()), "min_contact_force_n": float(out_F.min()),
              "peak_to_static": float(np.max(F_peak / Wst)),
              "peak_to_static_on_model": float(np.max(F_on / Wst)),
              "peak_axle": int(np.argmax(F_peak / Wst)),
              "receiver_ppv_z_mean_m_s": float(np.abs(vel[:, 2]).max(axis=-1).mean()) if vel.shape[0] else 0.0}
    if not health["last_axle_left_model"]:
        log.warning("the last axle is still on the model at t = %.2f s; extend duration_s", t[-1])
    attrs = {"health": health}
    return Response(time_s=t, contact_force_n=out_F, wheel_displacement_m=out_uw, rail_displacement_m=out_ur,
                    unevenness_m=out_r, axle_y_m=out_y, receiver_velocity_m_s=vel,
                    receiver_xy_m=np.asarray(irf.receiver_xy_m, float), attrs=attrs)


# ------------------------------------------------------------------ health gates
HEALTH_LIMIT_KEYS = ("substep_omega_h", "max_contact_omega_h", "max_contact_loss_fraction", "max_peak_to_static",
                     "max_confirm_change")
"""Keys of the ``limits`` of :func:`check_health` (the config's ``response_health`` section)."""


def _limits(limits) -> dict:
    missing = [k for k in HEALTH_LIMIT_KEYS if k not in limits]
    if missing:
        raise ValueError(f"response_health lacks {missing}; needs {list(HEALTH_LIMIT_KEYS)}")
    out = {k: float(limits[k]) for k in HEALTH_LIMIT_KEYS}
    for k, v in out.items():
        if not np.isfinite(v) or v <= 0.0:
            raise ValueError(f"response_health.{k} must be a positive number; got {limits[k]!r}")
    if out["max_contact_omega_h"] <= out["substep_omega_h"]:
        raise ValueError(f"response_health.max_contact_omega_h = {out['max_contact_omega_h']} must exceed "
                         f"substep_omega_h = {out['substep_omega_h']} (the resolution the sub-steps are chosen for)")
    return out


def health_excess(health: dict, limits) -> dict:
    """The health figures of a passage beyond their limits.

    Parameters
    ----------
    health : dict
        ``Response.attrs["health"]`` of :func:`simulate`.
    limits : mapping
        The config's ``response_health`` section (:data:`HEALTH_LIMIT_KEYS`).

    Returns
    -------
    dict
        ``{figure: (value, limit key, limit)}`` for ``contact_omega_h_peak``
        (``max_contact_omega_h``), ``contact_loss_fraction``
        (``max_contact_loss_fraction``) and ``peak_to_static`` (``max_peak_to_static``)
        where the value exceeds the limit; empty if the passage is healthy.
    """
    lim = _limits(limits)
    out = {}
    for fig, key in (("contact_omega_h_peak", "max_contact_omega_h"),
                     ("contact_loss_fraction", "max_contact_loss_fraction"),
                     ("peak_to_static", "max_peak_to_static")):
        if float(health[fig]) > lim[key]:
            out[fig] = (float(health[fig]), key, lim[key])
    return out


def _relative_change(a: float, b: float, floor: float) -> float:
    return abs(b - a) / max(abs(a), abs(b), floor)


def check_health(health: dict, limits, *, case: str, repeat_health: dict | None = None) -> dict:
    """Gate a passage on its health figures; the flags for its health, or an error.

    * Step resolution: ``omega h`` of the sub-step at the largest contact force reached
      (``contact_omega_h_peak``) above ``max_contact_omega_h``: the sub-steps do not
      resolve the wheel on its Hertz spring -- RuntimeError.
    * Contact loss (``contact_loss_fraction`` above ``max_contact_loss_fraction``) or
      impact forces (``peak_to_static`` above ``max_peak_to_static``): a wheel leaving
      the rail is physics where the unevenness is large for the speed and the vehicle,
      and a sign of an unresolved integration otherwise. The passage counts as
      resolved if its repeat at twice the sub-steps (``repeat_health``) gives the same
      contact-loss fraction on the model and the same mean vertical PPV at the receivers
      within ``max_confirm_change`` (relative); it is then flagged
      (``contact_loss_flag``) and logged as a warning. Without a repeat, or if the repeat
      differs, RuntimeError. (Off the model the rail is rigid and the hops of a wheel
      there are chaotic in detail: their count converges more slowly and does not reach
      the ground, so it is gated but not compared.)

    Parameters
    ----------
    health : dict
        ``Response.attrs["health"]`` of :func:`simulate`.
    limits : mapping
        The config's ``response_health`` section (:data:`HEALTH_LIMIT_KEYS`).
    case : str
        Names the passage in the messages (run key, study cases, train, speed, class).
    repeat_health : dict, optional
        Health of the same passage at twice the sub-steps.

    Returns
    -------
    dict
        Keys to add to the health: ``contact_loss_flag`` (bool), ``health_flags`` (list
        of str: the figures beyond their limits), and with a repeat
        ``confirm_substeps``, ``confirm_change_contact_loss``, ``confirm_change_ppv``.

    Raises
    ------
    RuntimeError
        Naming the case, the figure, its limit and what to change.
    """
    lim = _limits(limits)
    excess = health_excess(health, lim)
    what = ("lower response_health.substep_omega_h (now {s}: more sub-steps per step) or time.step_s"
            .format(s=lim["substep_omega_h"]))
    if "contact_omega_h_peak" in excess:
        v, key, limit = excess["contact_omega_h_peak"]
        raise RuntimeError(
            f"response {case}: the time step does not resolve the wheel-rail contact: omega h = {v:.3g} at the "
            f"largest contact force ({health['max_contact_force_n'] / 1e3:.4g} kN, {health['peak_to_static']:.3g} x "
            f"the static wheel load) with {health['substeps']} sub-steps of {health['substep_s'] * 1e6:.4g} us, above "
            f"response_health.{key} = {limit:g}; {what}")
    flags = []
    if "contact_loss_fraction" in excess:
        v, key, limit = excess["contact_loss_fraction"]
        flags.append(f"contact lost in {100 * v:.3g} % of the wheel samples ({health['contact_loss_samples']} of "
                     f"{health['wheel_samples']}; limit response_health.{key} = {100 * limit:g} %)")
    if "peak_to_static" in excess:
        v, key, limit = excess["peak_to_static"]
        flags.append(f"peak contact force {v:.3g} x the static wheel load ({health['max_contact_force_n'] / 1e3:.4g} "
                     f"kN; limit response_health.{key} = {limit:g})")
    if not flags:
        return {"contact_loss_flag": False, "health_flags": []}
    told = "; ".join(flags)
    if repeat_health is None:
        raise RuntimeError(f"response {case}: {told}; not confirmed as resolved physics (no repeat at twice the "
                           f"sub-steps); {what}")
    if int(repeat_health["substeps"]) <= int(health["substeps"]):
        raise ValueError(f"repeat_health must come from more sub-steps than {health['substeps']}; "
                         f"got {repeat_health['substeps']}")
    d_loss = _relative_change(health["contact_loss_fraction_on_model"], repeat_health["contact_loss_fraction_on_model"],
                              lim["max_contact_loss_fraction"])
    d_ppv = _relative_change(health["receiver_ppv_z_mean_m_s"], repeat_health["receiver_ppv_z_mean_m_s"], 1e-30)
    confirm = {"confirm_substeps": int(repeat_health["substeps"]), "confirm_change_contact_loss": float(d_loss),
               "confirm_change_ppv": float(d_ppv)}
    if max(d_loss, d_ppv) > lim["max_confirm_change"]:
        raise RuntimeError(
            f"response {case}: {told}; and the passage does not converge: at {repeat_health['substeps']} instead of "
            f"{health['substeps']} sub-steps the contact-loss fraction on the model changes by {100 * d_loss:.3g} % "
            f"and the receivers' mean vertical PPV by {100 * d_ppv:.3g} % (limit response_health.max_confirm_change = "
            f"{100 * lim['max_confirm_change']:g} %); {what}")
    log.warning("response %s: %s. Resolved contact loss: the same at %d sub-steps (contact-loss fraction on the "
                "model %.2g %%, "
                "mean vertical PPV %.2g %% apart), so this is the physics of the case (unevenness, speed and "
                "vehicle), not the integration; flagged in the response health (contact_loss_flag)",
                case, told, repeat_health["substeps"], 100 * d_loss, 100 * d_ppv)
    return {"contact_loss_flag": True, "health_flags": flags, **confirm}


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
        out[:, n] = (np.einsum("ijk,jk->i", kernel[:, :, n::-1], force[:, :n + 1]) if n
                     else kernel[:, :, 0] @ force[:, 0])
    return out
