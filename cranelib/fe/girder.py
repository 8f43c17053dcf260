"""The paper's girder as an OpenSees model: a 2-D simply supported beam of ``elasticBeamColumn`` elements.

The model (built by :class:`Girder`): ``n_elements`` equal Euler–Bernoulli elements along ``x = 0..L``
(OpenSees's X axis, deflection along Y, three DOFs per node), bending stiffness ``EI`` (N·m²), the girder's
distributed mass ``m_b`` (kg/m) as the element's *consistent* mass matrix (``-cMass``), pinned at ``x = 0``
and on a roller at ``x = L``, no damping (as the modal model), integrated by OpenSees's own Newmark rule with
``gamma = 1/2, beta = 1/4`` (average acceleration, the rule of :mod:`cranelib.physics.newmark`), the
``Linear`` algorithm (the girder is linear: one solve per step) and a banded SPD solver.

A point force between two nodes is applied as its consistent (Hermite) nodal loads, and the girder's
deflection anywhere is read with the same cubic Hermite interpolation of the nodal displacements and
rotations (:func:`hermite`), so that load and measurement are the work-conjugate pair of the element's own
shape functions. Sign convention as in :mod:`cranelib.physics.model`: the deflection ``w`` is positive
*downward*, so ``w = -u_Y`` and ``w' = -r_Z``.

OpenSees keeps one model per process (a module-level domain): a :class:`Girder` wipes it when built, so only
one girder lives in a process at a time (the Dask workers of a sweep run one task per process thread).
"""

from __future__ import annotations

import math

import numpy as np

from .._common.validation import MissingExtraError, as_positive_int, require
from ..physics import SimulationError

#: Element section area (m²) and Young's modulus: only ``E I = EI`` matters; the axial stiffness ``E A`` is
#: set 1e4 times the bending stiffness per m² so that the (unloaded) axial DOFs stay at zero.
_AXIAL_RATIO = 1.0e4
#: The elements' mass matrices :class:`Girder` offers.
MASS_MATRICES = ("consistent", "lumped")


def opensees():
    """``openseespy.opensees``, or a one-line :class:`MissingExtraError` naming the extra (or the system libraries)."""
    try:
        return require("openseespy.opensees", "fe", "cranelib.fe")
    except RuntimeError:  # the wheel is there but its Linux library could not load its BLAS / LAPACK
        raise MissingExtraError("cranelib.fe: OpenSees's Linux library failed to load; install the system packages "
                                "libblas3 and liblapack3 (environment/system-deps.sh does it on Debian)") from None


def hermite(xi, h):
    """Cubic Hermite shape functions of a beam element of length ``h`` (m) at ``xi = (x - x_i)/h`` in [0, 1].

    Returns
    -------
    N, dN, ddN : ndarray, shape ``(4,)``
        The shape functions for ``(w_i, w'_i, w_j, w'_j)`` (dimensionless, m, dimensionless, m) and their first
        (1/m, -) and second (1/m², 1/m) x-derivatives.
    """
    x2, x3 = xi * xi, xi * xi * xi
    N = np.array([1 - 3 * x2 + 2 * x3, h * (xi - 2 * x2 + x3), 3 * x2 - 2 * x3, h * (x3 - x2)])
    dN = np.array([-6 * xi + 6 * x2, h * (1 - 4 * xi + 3 * x2), 6 * xi - 6 * x2, h * (3 * x2 - 2 * xi)]) / h
    ddN = np.array([-6 + 12 * xi, h * (6 * xi - 4), 6 - 12 * xi, h * (6 * xi - 2)]) / (h * h)
    return N, dN, ddN


class Girder:
    """The simply supported girder in OpenSees (see the module docstring), ready to be stepped.

    Parameters
    ----------
    EI : float or array (n_elements,)
        Bending stiffness, N·m² (> 0): one value, or one per element (a section varying along the span).
    m_b : float or array (n_elements,)
        Distributed mass, kg/m (> 0): one value or one per element.
    L : float
        Span, m (> 0).
    n_elements : int
        Number of equal elements (>= 2).
    dt : float
        Time step, s (> 0).
    mass : {"consistent", "lumped"}
        The elements' mass matrix: consistent (the default, ``-cMass``) or OpenSees's lumped one (half the
        element's mass on each node's translations, no rotary inertia), for the mass matrix's share of the error.
    end_spring : float, optional
        Vertical stiffness of the support at ``x = L``, N/m (> 0): an elastic support (a ``zeroLength`` spring)
        instead of the rigid roller.
    """

    def __init__(self, EI, m_b, L: float, n_elements: int, dt: float, mass: str = "consistent",
                 end_spring: float | None = None):
        if mass not in MASS_MATRICES:
            raise ValueError(f"mass = {mass!r} is invalid; allowed: one of {MASS_MATRICES}")
        self.n = n = as_positive_int("n_elements", n_elements, 2)
        EI, m_b = (_per_element(name, v, n) for name, v in (("EI", EI), ("m_b", m_b)))
        if end_spring is not None and not (isinstance(end_spring, (int, float)) and not isinstance(end_spring, bool)
                                           and math.isfinite(end_spring) and end_spring > 0):
            raise ValueError(f"end_spring = {end_spring!r} N/m is invalid; allowed: None or a finite stiffness > 0")
        self.ops = ops = opensees()
        self.L, self.dt, self.h = float(L), float(dt), float(L) / n
        ops.wipe()
        ops.model("basic", "-ndm", 2, "-ndf", 3)
        for i in range(n + 1):
            ops.node(i + 1, i * self.h, 0.0)
        ops.fix(1, 1, 1, 0)
        ops.geomTransf("Linear", 1)
        cmass = ["-cMass"] if mass == "consistent" else []
        for e in range(n):  # E = EI with Iz = 1 m^4; the axial stiffness E A set far above the bending one
            ops.element("elasticBeamColumn", e + 1, e + 1, e + 2, _AXIAL_RATIO, float(EI[e]), 1.0, 1, "-mass",
                        float(m_b[e]), *cmass)
        if end_spring is None:
            ops.fix(n + 1, 0, 1, 0)
        else:  # a fixed node at the same place, tied to the girder's end by a vertical elastic spring
            ops.node(n + 2, self.L, 0.0)
            ops.fix(n + 2, 1, 1, 1)
            ops.uniaxialMaterial("Elastic", 1, float(end_spring))
            ops.element("zeroLength", n + 1, n + 2, n + 1, "-mat", 1, "-dir", 2)
        ops.timeSeries("Constant", 1)
        self._analysis()
        self._pattern = 0
        self.time = 0.0

    def _analysis(self):
        """(Re)build the transient analysis; its Newmark integrator reads the committed nodal state when built."""
        ops = self.ops
        ops.wipeAnalysis()
        ops.constraints("Plain")
        ops.numberer("RCM")
        ops.system("BandSPD")
        ops.algorithm("Linear")
        ops.integrator("Newmark", 0.5, 0.25)
        ops.analysis("Transient")

    def flexibility(self):
        """``A^-1`` of OpenSees's Newmark step, ``A = K + 4/dt^2 M``, over the nodal DOFs ``3 i + (0, 1, 2)``.

        Read once from OpenSees itself (``printA`` of a full system, a step of the unloaded girder at rest, which
        leaves it at rest), inverted, zero on the fixed DOFs. The girder is linear, so a change ``dF`` of the
        step's nodal loads changes its end-of-step displacements by ``A^-1 dF`` (velocities by ``2/dt`` and
        accelerations by ``4/dt^2`` times that). Call it before any load or step.
        """
        ops, n = self.ops, self.n
        ops.wipeAnalysis()
        ops.constraints("Plain")
        ops.numberer("RCM")
        ops.system("FullGeneral")
        ops.algorithm("Linear")
        ops.integrator("Newmark", 0.5, 0.25)
        ops.analysis("Transient")
        ops.analyze(1, self.dt)
        m = ops.systemSize()
        A = np.array(ops.printA("-ret")).reshape(m, m)
        eq = np.array([ops.nodeDOFs(i + 1) for i in range(n + 1)]).reshape(-1)  # the equation of each nodal DOF
        ops.setTime(0.0)
        self._analysis()
        free = np.flatnonzero(eq >= 0)
        out = np.zeros((3 * (n + 1), 3 * (n + 1)))
        out[np.ix_(free, free)] = np.linalg.inv(A)[np.ix_(eq[free], eq[free])]
        return out

    # --------------------------------------------------------------------------------------- geometry
    def locate(self, x):
        """The element holding position ``x`` (m) and the Hermite tables there: ``(element, N, dN, ddN)``.

        ``element`` is 0-based (its nodes are OpenSees tags ``element + 1`` and ``element + 2``).
        """
        e = min(int(x / self.h), self.n - 1)
        xi = min(max((x - e * self.h) / self.h, 0.0), 1.0)
        return (e, *hermite(xi, self.h))

    # --------------------------------------------------------------------------------------- loads
    def set_point_load(self, x, F):
        """Replace the girder's load by one downward force ``F`` (N) at ``x`` (m), as consistent nodal loads."""
        ops = self.ops
        if self._pattern:
            ops.remove("loadPattern", self._pattern)
        self._pattern += 1
        ops.pattern("Plain", self._pattern, 1)
        e, N, _, _ = self.locate(x)
        f = -F * N  # w down = -Y, w' = -r_Z
        ops.load(e + 1, 0.0, f[0], f[1])
        ops.load(e + 2, 0.0, f[2], f[3])

    # --------------------------------------------------------------------------------------- state
    def element_state(self, e):
        """Nodal ``(w_i, w'_i, w_j, w'_j)`` of element ``e``: displacement, velocity and acceleration (3, 4)."""
        ops = self.ops
        out = np.empty((3, 4))
        for k, get in enumerate((ops.nodeDisp, ops.nodeVel, ops.nodeAccel)):
            a, b = get(e + 1), get(e + 2)
            out[k] = (-a[1], -a[2], -b[1], -b[2])
        return out

    def state(self):
        """The whole nodal state ``(3, n + 1, 2)``: (disp, vel, accel) x node x (u_Y, r_Z), OpenSees's signs."""
        ops = self.ops
        return np.array([[get(i + 1)[1:3] for i in range(self.n + 1)]
                         for get in (ops.nodeDisp, ops.nodeVel, ops.nodeAccel)])

    def restore(self, state, time):
        """Set (and commit) the nodal state saved by :meth:`state` at ``time`` (s): a step can then be redone."""
        ops = self.ops
        for put, rows in zip((ops.setNodeDisp, ops.setNodeVel, ops.setNodeAccel), np.asarray(state).tolist()):
            for i, (uy, rz) in enumerate(rows, start=1):
                put(i, 2, uy, "-commit")
                put(i, 3, rz, "-commit")
        ops.setTime(float(time))
        self.time = float(time)
        self._analysis()  # OpenSees's Newmark keeps its own copy of the state: rebuilt, it reads the one set here

    def step(self):
        """One Newmark step of ``dt`` under the current load (OpenSees ``analyze(1, dt)``)."""
        if self.ops.analyze(1, self.dt) != 0:
            raise SimulationError(f"OpenSees's Newmark step to t = {self.time + self.dt:.6g} s failed")
        self.time += self.dt

    def deflection(self, x):
        """Deflection (m, down), velocity (m/s) and acceleration (m/s²) at ``x`` (m), by Hermite interpolation."""
        e, N, _, _ = self.locate(x)
        return self.element_state(e) @ N

    def close(self):
        """Wipe the OpenSees model (frees its memory; the process's domain is empty again)."""
        self.ops.wipe()


class EndSegments:
    """A girder section that varies along the span (for ``simulate_fe(section=...)``): end segments of length
    ``length`` (m) at both supports whose bending stiffness and mass per metre are ``EI_factor`` and
    ``m_b_factor`` times the middle's (e.g. a girder stiffened by cover plates near its supports).

    Called with the element midpoints ``x`` (m) it returns the factors ``(EI_factor, m_b_factor)`` per element;
    a mesh whose element ends fall on ``x = length`` and ``L - length`` models the segments exactly.
    """

    def __init__(self, length: float = 1.0, EI_factor: float = 2.0, m_b_factor: float = 1.5, L: float = 6.0):
        for name, val in (("length", length), ("EI_factor", EI_factor), ("m_b_factor", m_b_factor), ("L", L)):
            if isinstance(val, bool) or not isinstance(val, (int, float)) or not (math.isfinite(val) and val > 0):
                raise ValueError(f"{name} = {val!r} is invalid; allowed range: {name} > 0 and finite")
        if not length < L / 2:
            raise ValueError(f"length = {length!r} m is invalid; allowed range: 0 < length < L/2 = {L / 2:g} m")
        self.length, self.EI_factor, self.m_b_factor, self.L = float(length), float(EI_factor), float(m_b_factor), float(L)

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        end = (x < self.length) | (x > self.L - self.length)
        return np.where(end, self.EI_factor, 1.0), np.where(end, self.m_b_factor, 1.0)

    def __repr__(self):
        return (f"EndSegments(length={self.length:g} m, EI x {self.EI_factor:g}, m_b x {self.m_b_factor:g}, "
                f"L={self.L:g} m)")


def _per_element(name, value, n):
    """``value`` (one number or one per element) as an array ``(n,)`` of finite positive floats, or a ValueError."""
    unit = {"EI": "N·m²", "m_b": "kg/m"}[name]
    a = np.broadcast_to(np.asarray(value, dtype=float), (n,)) if np.ndim(value) == 0 else np.asarray(value, dtype=float)
    if a.shape != (n,):
        raise ValueError(f"{name} has shape {a.shape}; allowed: one value or one per element, ({n},)")
    bad = np.flatnonzero(~np.isfinite(a) | (a <= 0))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"{name}[{i}] = {float(a[i])!r} {unit} is invalid; allowed range: {name} > 0 and finite")
    return a


def check_elements(n_elements):
    """``n_elements`` as an int >= 2, or a one-line ValueError."""
    return as_positive_int("n_elements", n_elements, 2)


def first_frequency(EI, m_b, L):
    """The girder's first circular frequency ``(pi/L)^2 sqrt(EI/m_b)``, rad/s."""
    return (math.pi / L) ** 2 * math.sqrt(EI / m_b)
