"""Surface response of the ground alone to a vertical point load (a ground-only check).

Given the absorbing ground (the damped modal set of :func:`railvib.ground.absorbing_ground`,
kept on its surface DOFs), :func:`surface_response` returns the surface velocity
impulse responses and receptances from a vertical point load at the surface to
receivers along x, and the response to a Ricker force. For a homogeneous ground,
:func:`half_space_reference` gives the closed-form half-space answer for the same
load (Lamb's problem: Pekeris 1955 for nu = 1/4, the wavenumber integral of
:mod:`railvib.lamb` for any nu), with the load's mirror image in the symmetry plane
x = 0 (the model is a half model), so anyone can check a soil model against it before
the first reflection from the model's boundaries.

Conventions: z grows downwards (the model's and :mod:`railvib.lamb`'s), velocities in
m/s, forces in N, receptances in m/N with the ``exp(i omega t)`` convention.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railvib import ground, h5io, irf, lamb
from railvib.material import Material


@dataclass(frozen=True)
class SurfaceResponse:
    """Surface response of a ground to a vertical point load.

    Attributes
    ----------
    source_xyz_m : ndarray (3,)
        The loaded surface DOF's position, m.
    receivers_xyz_m : ndarray (n_r, 3)
        Positions of the vertical receiver DOFs, m.
    distance_m : ndarray (n_r,)
        In-plane distance from the source, m.
    t_s : ndarray (n_t,)
        Times, s.
    velocity_irf : ndarray (n_r, 3, n_t)
        Velocity (x, y, z) per unit vertical impulse at the source, m/s per N s.
    ricker_force_n : ndarray (n_t,)
        The Ricker force history, N.
    ricker_velocity : ndarray (n_r, 3, n_t)
        Velocity under the Ricker force, m/s.
    freq_hz : ndarray (n_f,)
    receptance : ndarray (n_r, 3, n_f), complex
        Displacement per unit vertical force, m/N.
    """

    source_xyz_m: np.ndarray
    receivers_xyz_m: np.ndarray
    distance_m: np.ndarray
    t_s: np.ndarray
    velocity_irf: np.ndarray
    ricker_force_n: np.ndarray
    ricker_velocity: np.ndarray
    freq_hz: np.ndarray
    receptance: np.ndarray


def _check_positive(name: str, value) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be positive and finite; got {value}")
    return value


def surface_response(ms, *, source_xy_m, distances_m, t_s, ricker_hz: float, freq_hz) -> SurfaceResponse:
    """Velocity IRFs, Ricker response and receptance from a vertical surface load.

    Parameters
    ----------
    ms : DampedModalSet or ModalSet
        The ground on (at least) its surface DOFs (group ``face_z0`` at z = 0).
    source_xy_m : (2,)
        Load point (x, y) in m; the nearest surface w DOF is loaded.
    distances_m : (n_r,)
        Receiver distances along +x from the load, m.
    t_s : (n_t,)
        Uniform times from 0, s.
    ricker_hz : float
        Central frequency of the Ricker force (unit peak, delay 1.5 / f_c), Hz.
    freq_hz : (n_f,)
        Receptance frequencies, Hz (> 0).
    """
    t = np.asarray(t_s, dtype=float)
    if t.ndim != 1 or t.size < 2 or t[0] != 0 or not np.allclose(np.diff(t), t[1] - t[0]):
        raise ValueError("t_s must be a uniform time grid starting at 0 s with at least 2 samples")
    f_c = _check_positive("ricker_hz", ricker_hz)
    dist = np.atleast_1d(np.asarray(distances_m, dtype=float))
    if dist.ndim != 1 or np.any(dist <= 0):
        raise ValueError(f"distances_m must be positive distances in m; got {dist}")
    freq = np.atleast_1d(np.asarray(freq_hz, dtype=float))
    if np.any(freq <= 0):
        raise ValueError("freq_hz must be positive (Hz)")
    src, _ = ground.surface_points(ms, np.atleast_2d(source_xy_m), components=(2,))
    x0, y0 = ms.coords[src[0, 0], :2]
    pts = np.column_stack([x0 + dist, np.full(dist.size, y0)])
    recv, _ = ground.surface_points(ms, pts)                                  # (n_r, 3)
    h = irf.velocity_impulse_response(ms, recv.reshape(-1), src[:, 0], t)[:, 0, :].reshape(dist.size, 3, t.size)
    dt = t[1] - t[0]
    force = lamb.ricker(t, f_c, 1.5 / f_c)
    ricker_v = np.array([[np.convolve(h[i, c], force)[: t.size] * dt for c in range(3)] for i in range(dist.size)])
    rec = irf.receptance(ms, recv.reshape(-1), src[:, 0], freq)[:, 0, :].reshape(dist.size, 3, freq.size)
    rz = recv[:, 2]
    return SurfaceResponse(source_xyz_m=ms.coords[src[0, 0]].copy(), receivers_xyz_m=ms.coords[rz].copy(),
                           distance_m=np.hypot(ms.coords[rz, 0] - x0, ms.coords[rz, 1] - y0), t_s=t,
                           velocity_irf=h, ricker_force_n=force, ricker_velocity=ricker_v, freq_hz=freq,
                           receptance=rec)


def homogeneous(materials: list[dict]) -> dict | None:
    """The common material of ``materials`` (dicts with youngs_modulus_pa, poisson_ratio,
    density_kg_m3) if all layers have the same, else None."""
    keys = ("youngs_modulus_pa", "poisson_ratio", "density_kg_m3")
    first = {k: float(materials[0][k]) for k in keys}
    return first if all(all(float(m[k]) == first[k] for k in keys) for m in materials) else None


def half_space_reference(resp: SurfaceResponse, material: dict) -> np.ndarray:
    """Vertical surface velocity (n_r, n_t), m/s, of the homogeneous half-space under the
    same Ricker force and its mirror image in x = 0 (Pekeris for nu = 1/4, else the
    wavenumber integral of :func:`railvib.lamb.surface_vertical_velocity`)."""
    E, nu, rho = material["youngs_modulus_pa"], material["poisson_ratio"], material["density_kg_m3"]
    vs = Material(E, nu, rho).shear_wave_speed_m_s
    r = resp.distance_m
    r_img = np.hypot(resp.receivers_xyz_m[:, 0] + resp.source_xyz_m[0], resp.receivers_xyz_m[:, 1]
                     - resp.source_xyz_m[1])
    if abs(nu - 0.25) < 1e-12:
        return (lamb.pekeris_surface_velocity(r, resp.t_s, resp.ricker_force_n, vs, rho)
                + lamb.pekeris_surface_velocity(r_img, resp.t_s, resp.ricker_force_n, vs, rho))
    return (lamb.surface_vertical_velocity(r, resp.t_s, resp.ricker_force_n, vs, nu, rho)
            + lamb.surface_vertical_velocity(r_img, resp.t_s, resp.ricker_force_n, vs, nu, rho))


def _xcorr_lag(model: np.ndarray, ref: np.ndarray, dt: float) -> float:
    """Lag (s) that best aligns ``model`` with ``ref`` (``model(t) ~ ref(t - lag)``): the
    maximum of their cross-correlation, refined by a parabola through its three
    highest samples (sub-sample accuracy for smooth pulses)."""
    xc = np.correlate(model, ref, mode="full")
    i = int(np.argmax(xc))
    frac = 0.0
    if 0 < i < xc.size - 1:
        den = xc[i - 1] - 2 * xc[i] + xc[i + 1]
        frac = 0.5 * (xc[i - 1] - xc[i + 1]) / den if den < 0 else 0.0
    return (i - (ref.size - 1) + frac) * dt


def _peak_time(x: np.ndarray, t: np.ndarray, i: int) -> float:
    """Time (s) of the extremum at sample ``i`` of ``x``, refined by a parabola through
    it and its neighbours."""
    if 0 < i < x.size - 1:
        den = x[i - 1] - 2 * x[i] + x[i + 1]
        if den != 0:
            return float(t[i] + 0.5 * (x[i - 1] - x[i + 1]) / den * (t[1] - t[0]))
    return float(t[i])


def rayleigh_comparison(resp: SurfaceResponse, reference: np.ndarray, material: dict) -> list[dict]:
    """Per receiver, the model's vertical Rayleigh pulse against the reference's, in
    the window up to one Ricker period after the Rayleigh arrival (before reflections
    from boundaries further than the receiver).

    Returns, per receiver:

    - ``distance_m``;
    - ``peak_ratio``: the model's largest |v| over the reference's;
    - ``rms_ratio``: the windows' r.m.s. over each other;
    - ``delay_s`` (s): the arrival delay of the Rayleigh pulse, the time of the model's
      extremum of the sign of the reference's largest lobe minus that lobe's time, each
      refined by a parabola (sub-sample); ``arrival_error``: ``delay_s`` over the
      Rayleigh travel time ``travel_time_s = r / V_R``;
    - ``xcorr_delay_s``: the lag of the cross-correlation maximum (the whole window,
      P and S included, so sensitive to the pulse's shape);
    - ``peak_delay_s``: the time between the two largest |v| samples, which jumps by a
      lobe when the pulse's two lobes have nearly equal amplitude.
    """
    mat = Material.from_mapping(material)
    vr = mat.rayleigh_wave_speed_m_s
    t = resp.t_s
    dt = float(t[1] - t[0])
    t0 = float(t[np.argmax(resp.ricker_force_n)])
    period = t0 / 1.5                    # the Ricker force's delay is 1.5 / f_c
    rows = []
    for k, r in enumerate(resp.distance_m):
        window = t < t0 + r / vr + period
        tw = t[window]
        model, ref = resp.ricker_velocity[k, 2, window], reference[k, window]
        i_m, i_r = int(np.argmax(np.abs(model))), int(np.argmax(np.abs(ref)))
        sign = np.sign(ref[i_r]) or 1.0
        j_m = int(np.argmax(sign * model))                 # the model's lobe of the same sign
        delay = _peak_time(model, tw, j_m) - _peak_time(ref, tw, i_r)
        rows.append(dict(distance_m=float(r), peak_ratio=float(abs(model[i_m]) / abs(ref[i_r])),
                         rms_ratio=float(np.sqrt(np.mean(model ** 2) / np.mean(ref ** 2))),
                         delay_s=float(delay), xcorr_delay_s=float(_xcorr_lag(model, ref, dt)),
                         peak_delay_s=float(tw[i_m] - tw[i_r]), travel_time_s=float(r / vr),
                         arrival_error=float(delay / (r / vr))))
    return rows


def save(path, resp: SurfaceResponse, reference: np.ndarray | None, comparison: list[dict], provenance: dict) -> None:
    """Write the response (and the half-space reference and comparison, if any) to an
    HDF5 file atomically (:func:`railvib.h5io.atomic_h5`)."""
    health = dict(n_receivers=int(resp.distance_m.size), half_space_reference=reference is not None,
                  rayleigh_comparison=comparison)
    units = dict(t_s="s", velocity_irf="m/s per N s", ricker_velocity="m/s", ricker_force_n="N",
                 receptance="m/N", distance_m="m", half_space_velocity="m/s")
    with h5io.atomic_h5(path) as h5:
        h5io.write_header(h5, "surface_response", provenance=provenance, health=health, units=units)
        for name in ("source_xyz_m", "receivers_xyz_m", "distance_m", "t_s", "velocity_irf", "ricker_force_n",
                     "ricker_velocity", "freq_hz", "receptance"):
            h5.create_dataset(name, data=getattr(resp, name))
        if reference is not None:
            h5.create_dataset("half_space_velocity", data=reference)
