"""The paper's whole crane on the OpenSees girder: trolley and swinging payload coupled step by step.

The physics is that of :mod:`cranelib.physics.model` (the paper's energies, its misprints corrected): the
trolley (mass ``m_c``) rides on the deflected girder at the prescribed ``x_c(t)``; its vertical acceleration
is the *total* one,

    w_c'' = w_tt + 2 x_c' w_xt + x_c'^2 w_xx + x_c'' w_x      (all at x = x_c),

and the girder feels, at ``x_c``, the downward contact force

    F = (m_c + m_p) (g - w_c'') + m_p l (theta'' sin(theta) + theta'^2 cos(theta)),

while the payload obeys ``l theta'' - w_c'' sin(theta) + g sin(theta) + x_c'' cos(theta) = 0``. In the
*moving-force* idealisation (``model="moving_force"``) ``F = (m_c + m_p) g`` and the pendulum hangs from a rigid
support, as in :func:`cranelib.simulate`.

Here the girder is the OpenSees model of :mod:`.girder` (OpenSees's Newmark, ``gamma = 1/2, beta = 1/4``); the
force enters as consistent Hermite nodal loads at ``x_c``, and ``w, w_x, w_xx`` at ``x_c`` are read with the
same shape functions. The payload's equation is integrated beside it with the same Newmark rule (its implicit
equation at ``t + dt`` solved by Newton's method on ``theta''`` to round-off).

**The step's iteration.** ``F`` at ``t + dt`` depends on the girder's accelerations at ``t + dt`` (the moving
masses' inertia) and on the pendulum's state there, so each step is a fixed point ``F = Phi(F)``: apply ``F``,
take OpenSees's step, read ``w_c''``, solve the payload, evaluate the contact force ``Phi(F)``. The residual
``r(F) = Phi(F) - F`` is affine in ``F`` but for the pendulum's ``sin(theta)`` (the girder is linear), so the
iteration is a secant (quasi-Newton) one on this scalar: the first iterate is the contact force extrapolated
linearly from the last two steps; each next one is ``F - r / s``, with ``s`` the secant slope of ``r`` (the first
step starts from ``s = -1``, plain substitution; later steps from the previous step's slope, which changes
little as the trolley moves). On the paper's crane a step takes three iterates (the previous step's slope brings
the residual to about 1e-7 of the weight, the step's own secant to round-off).

How an iterate is evaluated (``iteration``): ``"resolve"`` takes OpenSees's step again from the committed state
at ``t`` for each iterate (nodal displacements, velocities and accelerations set back and the analysis rebuilt,
so that the integrator reads them): three OpenSees solves per step. ``"superpose"`` (the default) takes one
OpenSees step under the first iterate and obtains the others from the girder's exact linear response: a change
``dF`` of the force changes the end-of-step displacements by ``dF A^-1 N`` (velocities by ``2/dt``,
accelerations by ``4/dt^2`` times that), with ``A = K + 4/dt^2 M`` OpenSees's own effective stiffness, read
once (:meth:`~cranelib.fe.girder.Girder.flexibility`); the converged state is then set in OpenSees and
committed. For the linear girder the two are the same computation (their curves agree to 2e-14, tested);
the second costs one OpenSees solve per step instead of three.

**Tolerance.** The step is accepted when ``|r| <= rtol (m_c + m_p) g`` (default ``rtol = 1e-9``). An error
``dF`` in the contact force changes the deflection by about ``dF / ((m_c + m_p) g)`` of the static deflection,
so ``1e-9`` keeps the iteration's error six orders of magnitude below the 0.1–0.2 % at which the FE model is
compared with Frýba's series and the modal solver, and above round-off (``F`` is formed from accelerations of
order ``g`` multiplied by masses: about 1e-13 relative). A step that has not converged in ``maxit`` solves
raises :class:`~cranelib.physics.SimulationError`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..physics import CraneParams, SimulationError
from ..physics.simulator import CraneSimulator
from ..physics.trolley import ConstantSpeed, trolley_kinematics
from .girder import Girder, check_elements

MODELS = ("moving_mass", "moving_force")
#: How a step's contact-force iterates are evaluated (see the module docstring).
ITERATIONS = ("superpose", "resolve")
#: Relative tolerance on the step's contact-force residual (see the module docstring for the choice).
RTOL = 1e-9
#: Most iterates per step before the iteration is declared failed.
MAXIT = 30


@dataclass(frozen=True)
class FEResponse:
    """Response of one crossing on the OpenSees girder.

    ``t, x, displacement, velocity, acceleration, theta, dtheta, ddtheta`` are those of
    :class:`cranelib.physics.Response` (time grid in s; deflection at ``x``, positive down, in m, m/s, m/s²; swing
    angle in rad, rad/s, rad/s²), so the two solvers' results compare directly. Also:

    Attributes
    ----------
    contact_force : ndarray (nt,)
        Downward force of trolley and payload on the girder, N.
    x_c : ndarray (nt,)
        Trolley position, m.
    solves, iterations : ndarray (nt,) of int
        OpenSees solves and contact-force iterates each step took (0 at ``t = 0``).
    params : CraneParams
    n_elements : int
    model : str
    seconds : float
        Wall time of the run, s.
    """

    t: np.ndarray
    x: float
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    ddtheta: np.ndarray
    contact_force: np.ndarray
    x_c: np.ndarray
    solves: np.ndarray
    iterations: np.ndarray
    params: CraneParams
    n_elements: int
    model: str
    seconds: float


class _Pendulum:
    """The payload's Newmark step (average acceleration) for a given trolley acceleration ``w_c''``."""

    def __init__(self, p: CraneParams, coupled: bool):
        self.l, self.g, self.dt, self.e = p.l, p.g, p.dt, 1.0 if coupled else 0.0

    def solve(self, th, dth, ddth, wdd, xdd):
        """``(theta, theta', theta'')`` at ``t + dt`` from those at ``t`` (rad, rad/s, rad/s²)."""
        l, b = self.l, 0.25 * self.dt * self.dt
        base = th + self.dt * dth + b * ddth
        load = self.g - self.e * wdd
        a = ddth
        for _ in range(50):
            x = base + b * a
            s, c = math.sin(x), math.cos(x)
            r = l * a + load * s + xdd * c
            da = -r / (l + b * (load * c - xdd * s))
            a += da
            if abs(da) <= 1e-14 * (abs(a) + self.g / l):
                return base + b * a, dth + 0.5 * self.dt * (ddth + a), a
        raise SimulationError(f"the payload's Newmark step did not converge (theta = {base + b * a!r} rad)")


def _check_model(model, x, L):
    if model not in MODELS:
        raise ValueError(f"model = {model!r} is invalid; allowed: one of {MODELS}")
    x = L / 2 if x is None else float(x)
    if not 0.0 <= x <= L:
        raise ValueError(f"x = {x!r} m is invalid; allowed range: 0 <= x <= L = {L!r} m")
    return x


def simulate_fe(params: CraneParams | None = None, *, n_elements: int = 40, model: str = "moving_mass",
                x: float | None = None, trolley=None, mass: str = "consistent", section=None,
                end_spring: float | None = None, iteration: str = "superpose", rtol: float = RTOL,
                maxit: int = MAXIT) -> FEResponse:
    """One crossing of the trolley on the OpenSees girder (see the module docstring).

    Parameters
    ----------
    params : CraneParams, optional
        The configuration (default: the paper's mean one). ``n_modes`` is not used (the mesh replaces the
        modes); ``dt`` (s) is OpenSees's time step and the payload's.
    n_elements : int
        Number of girder elements (>= 2).
    model : {"moving_mass", "moving_force"}
        The coupled crane, or a constant force ``(m_c + m_p) g`` with the pendulum on a rigid support.
    x : float, optional
        Girder position of the point outputs, m (default midspan).
    trolley : object with ``kinematics(t)``, optional
        Trolley motion (default :class:`~cranelib.physics.trolley.ConstantSpeed` at ``params.v`` from 0).
    mass : {"consistent", "lumped"}
        The girder elements' mass matrix (:class:`~cranelib.fe.girder.Girder`).
    section : callable, optional
        A girder whose section varies along the span (where the modal model cannot go): ``section(x)`` of the
        element midpoints ``x`` (m, an array) returns the factors ``(EI_factor, m_b_factor)`` (arrays or numbers,
        > 0) that multiply ``params.EI`` and ``params.m_b`` element by element. Default: uniform.
    end_spring : float, optional
        Vertical stiffness of an elastic support at ``x = L``, N/m (> 0); default the rigid roller.
    iteration : {"superpose", "resolve"}
        How the step's iterates are evaluated (module docstring): by the girder's exact linear response to a
        change of the force (one OpenSees solve per step, the default) or each by an OpenSees solve of its own.
    rtol : float
        Tolerance of the step's iteration on the contact force, relative to ``(m_c + m_p) g`` (> 0).
    maxit : int
        Most iterates per step (>= 2).

    Returns
    -------
    FEResponse

    Raises
    ------
    SimulationError
        A step whose iteration did not converge, or a non-finite state.
    """
    p = CraneParams() if params is None else params
    n_el = check_elements(n_elements)
    x = _check_model(model, x, p.L)
    if not (isinstance(rtol, (int, float)) and not isinstance(rtol, bool) and 0 < rtol < 1):
        raise ValueError(f"rtol = {rtol!r} is invalid; allowed range: 0 < rtol < 1")
    if iteration not in ITERATIONS:
        raise ValueError(f"iteration = {iteration!r} is invalid; allowed: one of {ITERATIONS}")
    if isinstance(maxit, bool) or not isinstance(maxit, int) or maxit < 2:
        raise ValueError(f"maxit = {maxit!r} is invalid; allowed: an integer >= 2")
    t0 = time.perf_counter()
    t = p.t
    xc, vc, ac = trolley_kinematics(ConstantSpeed(p.v) if trolley is None else trolley, t, p.L)
    coupled = model == "moving_mass"
    EI, m_b = p.EI, p.m_b
    if section is not None:
        if not callable(section):
            raise TypeError(f"section must be a callable x -> (EI_factor, m_b_factor), got {section!r}")
        f_EI, f_mb = section((np.arange(n_el) + 0.5) * p.L / n_el)
        EI, m_b = p.EI * np.asarray(f_EI, dtype=float), p.m_b * np.asarray(f_mb, dtype=float)
    girder = Girder(EI, m_b, p.L, n_el, p.dt, mass=mass, end_spring=end_spring)
    try:
        out = _march(girder, p, t, (xc, vc, ac), x, coupled, rtol * (p.m_c + p.m_p) * p.g, maxit, iteration)
    finally:
        girder.close()
    return FEResponse(t=t, x=x, **out, x_c=xc, params=p, n_elements=n_el, model=model,
                      seconds=time.perf_counter() - t0)


class _Step:
    """The contact-force iteration of one step (see the module docstring): ``residual(F)`` and its secant root."""

    def __init__(self, p: CraneParams, pend: _Pendulum, tol, maxit):
        self.p, self.pend, self.tol, self.maxit = p, pend, tol, maxit
        self.mcp, self.mpl = p.m_c + p.m_p, p.m_p * p.l
        self.slope = -1.0  # plain substitution at the first step, then the last step's secant slope

    def residual(self, F, nodal, tables, kin, prev):
        """``(Phi(F) - F, payload state at t + dt)`` for the element's nodal (u, v, a) after a step under ``F``."""
        (u, v, a), (N, dN, ddN), (xd, xdd) = nodal, tables, kin
        wdd = a @ N + 2.0 * xd * (v @ dN) + xd * xd * (u @ ddN) + xdd * (u @ dN)
        new = self.pend.solve(*prev, wdd, xdd)
        phi = self.mcp * (self.p.g - wdd) + self.mpl * (new[2] * math.sin(new[0]) + new[1] ** 2 * math.cos(new[0]))
        if not math.isfinite(phi):
            raise SimulationError("the FE crane's state became non-finite (contact force)")
        return phi - F, new

    def solve(self, F, evaluate, what):
        """Secant iteration from ``F`` on ``evaluate(F) -> (residual, state)``; returns ``(F, state, iterations)``."""
        F_old = r_old = None
        for it in range(1, self.maxit + 1):
            r, new = evaluate(F)
            if abs(r) <= self.tol:
                return F, new, it
            if r_old is not None and F != F_old:
                self.slope = (r - r_old) / (F - F_old)
            F_old, r_old = F, r
            F = F - r / self.slope
        raise SimulationError(f"the FE crane's step to {what} did not converge in {self.maxit} iterations "
                              f"(contact-force residual {abs(r):.3g} N > {self.tol:.3g} N)")


def _march(girder: Girder, p: CraneParams, t, kin, x, coupled, tol, maxit, iteration):
    """The time loop: returns the recorded curves (a dict of the :class:`FEResponse` arrays)."""
    xc, vc, ac = kin
    nt, dt = len(t), p.dt
    W, TH, Fc = np.zeros((3, nt)), np.zeros((3, nt)), np.zeros(nt)
    solves, iters = np.zeros(nt, dtype=int), np.zeros(nt, dtype=int)
    pend = _Pendulum(p, coupled)
    step = _Step(p, pend, tol, maxit)
    weight = (p.m_c + p.m_p) * p.g
    th, dth = p.theta0, p.dtheta0
    ddth = -(p.g * math.sin(th) + ac[0] * math.cos(th)) / p.l
    TH[:, 0] = th, dth, ddth
    Fc[0] = weight + (step.mpl * (ddth * math.sin(th) + dth * dth * math.cos(th)) if coupled else 0.0)
    G = girder.flexibility() if coupled and iteration == "superpose" else None
    for n in range(1, nt):
        e, N, dN, ddN = girder.locate(xc[n])
        prev, tables, k = (th, dth, ddth), (N, dN, ddN), (vc[n], ac[n])
        what = f"t = {t[n]:.6g} s (step {n})"
        if not coupled:
            girder.set_point_load(xc[n], weight)
            girder.step()
            F, new, solves[n], iters[n] = weight, pend.solve(th, dth, ddth, 0.0, ac[n]), 1, 1
        elif G is None:  # every iterate an OpenSees solve from the committed state at t
            saved, t_prev, count = girder.state(), girder.time, [0]

            def evaluate(F):
                if count[0]:
                    girder.restore(saved, t_prev)
                count[0] += 1
                girder.set_point_load(xc[n], F)
                girder.step()
                return step.residual(F, girder.element_state(e), tables, k, prev)

            F, new, iters[n] = step.solve(2.0 * Fc[n - 1] - Fc[n - 2] if n > 1 else Fc[0], evaluate, what)
            solves[n] = count[0]
        else:  # one OpenSees solve under the predicted force, the iterates by the girder's exact linear response
            F0 = 2.0 * Fc[n - 1] - Fc[n - 2] if n > 1 else Fc[0]
            girder.set_point_load(xc[n], F0)
            girder.step()
            u0 = girder.element_state(e)
            dofs = [3 * e + 1, 3 * e + 2, 3 * e + 4, 3 * e + 5]
            dU = G[:, dofs] @ -N  # OpenSees displacements per newton of downward force at x_c
            g = -dU[dofs] * np.array([[1.0], [2.0 / dt], [4.0 / (dt * dt)]])  # element's (u, v, a) per newton

            def evaluate(F):
                return step.residual(F, u0 + (F - F0) * g, tables, k, prev)

            F, new, iters[n] = step.solve(F0, evaluate, what)
            solves[n] = 1
            if F != F0:
                state = girder.state()
                d = (F - F0) * dU.reshape(-1, 3)[:, 1:]
                state += np.array([d, 2.0 / dt * d, 4.0 / (dt * dt) * d])
                girder.restore(state, girder.time)
        th, dth, ddth = new
        TH[:, n], Fc[n] = new, F
        W[:, n] = girder.deflection(x)
    if not np.all(np.isfinite(W)):
        raise SimulationError("the FE girder's deflection became non-finite")
    return dict(displacement=W[0], velocity=W[1], acceleration=W[2], theta=TH[0], dtheta=TH[1], ddtheta=TH[2],
                contact_force=Fc, solves=solves, iterations=iters)


class FESimulator(CraneSimulator):
    """The OpenSees crane as a :class:`~cranelib.physics.simulator.Simulator` (inputs ``EI, m_b, m_c, m_p, l`` on
    ``base``): ``n_elements`` girder elements (>= 2); ``options`` go to :func:`simulate_fe` (``model``, ``mass``,
    ``x``, ``rtol``, ``section``, ``end_spring``); ``with_base(params)`` is the same girder on another configuration
    (the design study runs each girder scale and speed so)."""

    def __init__(self, base: CraneParams | None = None, n_elements: int = 40, **options):
        super().__init__(base, **options)
        self.n_elements = check_elements(n_elements)

    def curves(self, X) -> np.ndarray:
        return np.array([simulate_fe(self.base.with_inputs(mu), n_elements=self.n_elements, **self.options).displacement
                         for mu in X])
