"""Desired object motion for a carry task: hold, lift, carry along a planar path, set down.

The team moves as a rigid formation: a formation frame F on the ground (x, y, yaw) runs along the path and
the object rides on it at the formation offset, raised by the lift profile.  The path is straight segments
and turns whose curvature ramps linearly (clothoid transitions, so the steering angle of a car-like base
changes at a finite rate); for robots abreast with their rear axles on F's lateral line, the formation's
instantaneous rotation center lies on every rear-axle line, so each base can follow its share of the
motion without side slip (Tanner 2001 §2 no-skid).  Along the path the speed follows a smooth trapezoid:
quintic ramps of duration ``ramp`` up to ``speed`` [m/s] and back to rest.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from mm_dynamics.dynamics import FrameMotion



def quintic(u: float) -> tuple[float, float, float]:
    """s(u), s'(u), s''(u) of the quintic 0 → 1 on u ∈ [0, 1] (zero end slopes and curvatures)."""
    u = min(max(u, 0.0), 1.0)
    return (u ** 3 * (10 - 15 * u + 6 * u * u), 30 * u * u * (1 - u) ** 2, 60 * u * (1 - u) * (1 - 2 * u))


@dataclass(frozen=True)
class PathSpec:
    """A planar path: ``segments`` of ("straight", length [m]) or ("turn", angle [rad, + left], radius [m]),
    every turn entered and left through clothoids of length ``transition`` [m]."""

    segments: tuple
    transition: float = 0.5


class PlanarPath:
    """Arc-length parametrized path from the origin along +x: pose(s) = (x, y, yaw), curvature κ(s)."""

    def __init__(self, spec: PathSpec, ds: float = 1e-3) -> None:
        knots = [0.0]   # curvature is piecewise linear between knots (s, κ)
        kappas = [0.0]
        for seg in spec.segments:
            if seg[0] == "straight":
                knots.append(knots[-1] + float(seg[1]))
                kappas.append(0.0)
            else:
                angle, radius = float(seg[1]), float(seg[2])
                k = math.copysign(1.0 / radius, angle)
                lt = spec.transition
                arc = abs(angle) * radius - lt  # the clothoids each turn half their length's worth
                if arc < 0.0:
                    raise ValueError(f"turn of {math.degrees(angle):.0f} deg at radius {radius} m is too short "
                                     f"for transitions of {lt} m")
                knots += [knots[-1] + lt, knots[-1] + lt + arc, knots[-1] + 2 * lt + arc]
                kappas += [k, k, 0.0]
        self.knots, self.kappas = np.array(knots), np.array(kappas)
        self.length = float(knots[-1])
        n = max(2, int(math.ceil(self.length / ds)) + 1)
        self.s = np.linspace(0.0, self.length, n)
        k = np.interp(self.s, self.knots, self.kappas)
        h = np.diff(self.s)
        yaw = np.concatenate([[0.0], np.cumsum(0.5 * h * (k[1:] + k[:-1]))])
        # positions by Simpson-accurate integration of the heading (midpoint yaw from the exact quadratic)
        ymid = yaw[:-1] + h * (3.0 * k[:-1] + k[1:]) / 8.0  # exact: κ is linear on each interval
        cx = h / 6.0 * (np.cos(yaw[:-1]) + 4.0 * np.cos(ymid) + np.cos(yaw[1:]))
        cy = h / 6.0 * (np.sin(yaw[:-1]) + 4.0 * np.sin(ymid) + np.sin(yaw[1:]))
        self.x = np.concatenate([[0.0], np.cumsum(cx)])
        self.y = np.concatenate([[0.0], np.cumsum(cy)])
        self.yaw = yaw
        # plain lists for the per-step lookups (bisect on floats: numpy's per-call cost would dominate)
        self._s, self._xyz = self.s.tolist(), list(zip(self.x.tolist(), self.y.tolist(), self.yaw.tolist()))
        self._knots, self._kappas = self.knots.tolist(), self.kappas.tolist()

    def curvature(self, s: float) -> tuple[float, float]:
        """(κ(s) [1/m], dκ/ds [1/m²])."""
        s = min(max(s, 0.0), self.length)
        knots, kappas = self._knots, self._kappas
        i = min(max(bisect.bisect_right(knots, s) - 1, 0), len(knots) - 2)
        ds = knots[i + 1] - knots[i]
        slope = 0.0 if ds <= 0 else (kappas[i + 1] - kappas[i]) / ds
        return kappas[i] + slope * (s - knots[i]), slope

    def pose(self, s: float) -> tuple[float, float, float]:
        """(x, y, yaw) at arc length s [m, m, rad], linear between the integration grid's points."""
        s = min(max(s, 0.0), self.length)
        grid = self._s
        i = min(bisect.bisect_right(grid, s) - 1, len(grid) - 2)
        (x0, y0, a0), (x1, y1, a1) = self._xyz[i], self._xyz[i + 1]
        f = (s - grid[i]) / (grid[i + 1] - grid[i])
        return x0 + f * (x1 - x0), y0 + f * (y1 - y0), a0 + f * (a1 - a0)


def _rz(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class CarryTask:
    """hold → lift → carry along ``path`` → set down, for an object starting at (p_o0, R_o0) and a formation
    frame starting at ``formation0`` = (x, y, yaw) on the ground.

    Times [s]: ``hold`` at rest, ``lift_time`` to raise by ``lift`` [m], the carry (duration from the path
    length, ``speed`` and ``ramp``), ``lift_time`` to set down.  ``speed`` bounds the object's own speed: in a
    turn the object, ahead of the formation point, moves faster than F, so F runs at
    speed / max_s ‖t̂ + κ(s) ẑ × r_FO‖.
    """

    def __init__(self, path: PlanarPath, p_o0: np.ndarray, R_o0: np.ndarray, formation0: tuple[float, float, float],
                 hold: float = 2.0, lift: float = 0.2, lift_time: float = 2.0, speed: float = 0.3,
                 ramp: float = 2.0) -> None:
        if path.length < speed * ramp:
            raise ValueError(f"path of {path.length:.2f} m is shorter than the speed ramps need "
                             f"({speed * ramp:.2f} m at {speed} m/s and {ramp} s ramps)")
        self.path, self.p_o0, self.R_o0 = path, np.asarray(p_o0, float), np.asarray(R_o0, float)
        self.F0 = formation0
        self.hold, self.lift, self.lift_time, self.speed, self.ramp = hold, lift, lift_time, speed, ramp
        RF0 = _rz(formation0[2])
        self.r_FO = RF0.T @ (self.p_o0 - np.array([formation0[0], formation0[1], 0.0]))  # object in F, at rest
        rx, ry = self.r_FO[0], self.r_FO[1]
        k = np.interp(path.s, path.knots, path.kappas)
        factor = float(np.sqrt((1.0 - k * ry) ** 2 + (k * rx) ** 2).max())
        self.object_speed, self.speed = speed, speed / factor
        self.carry_time = path.length / self.speed + ramp
        self.t_carry = hold + lift_time
        self.t_down = self.t_carry + self.carry_time
        self.end_time = self.t_down + lift_time
        self._R_obj = _rz(formation0[2]).T @ self.R_o0     # the object's orientation in F

    def phase(self, t: float) -> str:
        """Where the task stands at t [s]: ``hold``, ``lift``, ``drive, s of L m along the path``,
        ``set-down`` or ``done`` (as the desired motion has it)."""
        if t < self.hold:
            return f"hold ({t:.2f} of {self.hold:g} s)"
        if t < self.t_carry:
            return f"lift ({t - self.hold:.2f} of {self.lift_time:g} s)"
        if t < self.t_down:
            return f"drive ({self.arc_length(t)[0]:.2f} of {self.path.length:.2f} m along the path)"
        if t < self.end_time:
            return f"set-down ({t - self.t_down:.2f} of {self.lift_time:g} s)"
        return "done"

    def arc_length(self, t: float) -> tuple[float, float, float]:
        """(s, ṡ, s̈) along the path at time t."""
        tau = t - self.t_carry
        v, Ta, T = self.speed, self.ramp, self.carry_time
        if tau <= 0.0:
            return 0.0, 0.0, 0.0
        if tau >= T:
            return self.path.length, 0.0, 0.0
        if tau < Ta:
            u = tau / Ta
            s = v * Ta * (u ** 4 * (2.5 - 3 * u + u * u))  # ∫ quintic: Ta ∫0^u (10x³ − 15x⁴ + 6x⁵) dx
            q, dq, _ = quintic(u)
            return s, v * q, v * dq / Ta
        if tau > T - Ta:
            s_end, sd, sdd = self.arc_length(self.t_carry + T - tau)
            return self.path.length - s_end, sd, -sdd
        return v * Ta / 2.0 + v * (tau - Ta), v, 0.0

    def height(self, t: float) -> tuple[float, float, float]:
        """(z, ż, z̈) of the lift profile."""
        if t < self.t_down:
            q, dq, ddq = quintic((t - self.hold) / self.lift_time)
            return self.lift * q, self.lift * dq / self.lift_time, self.lift * ddq / self.lift_time ** 2
        q, dq, ddq = quintic((t - self.t_down) / self.lift_time)
        return self.lift * (1 - q), -self.lift * dq / self.lift_time, -self.lift * ddq / self.lift_time ** 2

    def formation(self, t: float) -> tuple[FrameMotion, float, float]:
        """Motion of the formation frame F (on the ground), its path speed ṡ [m/s] and curvature κ [1/m]."""
        s, sd, sdd = self.arc_length(t)
        x, y, yaw = self.path.pose(s)
        k, dk = self.path.curvature(s)
        x0, y0, yaw0 = self.F0
        c0, s0 = math.cos(yaw0), math.sin(yaw0)
        ct, st = math.cos(yaw0 + yaw), math.sin(yaw0 + yaw)      # t̂ = (ct, st, 0), n̂ = (−st, ct, 0)
        ac = sd * sd * k                                         # centripetal acceleration
        return FrameMotion(np.array([x0 + c0 * x - s0 * y, y0 + s0 * x + c0 * y, 0.0]),
                           np.array([[ct, -st, 0.0], [st, ct, 0.0], [0.0, 0.0, 1.0]]),
                           np.array([sd * ct, sd * st, 0.0]), np.array([0.0, 0.0, sd * k]),
                           np.array([sdd * ct - ac * st, sdd * st + ac * ct, 0.0]),
                           np.array([0.0, 0.0, sdd * k + sd * sd * dk])), sd, k

    def object_motion(self, t: float, F: FrameMotion | None = None) -> FrameMotion:
        """Desired motion of the object frame: rigid on F, raised by the lift profile (``F``: the formation's
        motion at t when the caller has it)."""
        F = self.formation(t)[0] if F is None else F
        z, zd, zdd = self.height(t)
        ct, st = float(F.R[0, 0]), float(F.R[1, 0])              # F turns about the vertical only
        rx, ry, rz = self.r_FO.tolist()
        r0, r1 = ct * rx - st * ry, st * rx + ct * ry            # r = R_F r_FO
        wz, alz = float(F.w[2]), float(F.al[2])
        p, v, a = F.p.tolist(), F.v.tolist(), F.a.tolist()
        return FrameMotion(np.array([p[0] + r0, p[1] + r1, p[2] + rz + z]), F.R @ self._R_obj,
                           np.array([v[0] - wz * r1, v[1] + wz * r0, v[2] + zd]), F.w,
                           np.array([a[0] - alz * r1 - wz * wz * r0, a[1] + alz * r0 - wz * wz * r1, a[2] + zdd]),
                           F.al)


class ResumedCarry(CarryTask):
    """A carry task resumed at ``t_r`` from rest at arc length ``s_r`` (after a safe stop): the rest of the
    path on a new smooth trapezoid (quintic ramps of the task's ``ramp``, its speed or less if the rest is
    short), then the set-down; lift and path as in ``task``.  Valid for a stop during the carry phase."""

    def __init__(self, task: CarryTask, t_r: float, s_r: float, p_now: np.ndarray | None = None,
                 R_now: np.ndarray | None = None) -> None:
        self.__dict__.update(task.__dict__)
        rest = max(self.path.length - s_r, 0.0)
        self.t_r, self.s_r = float(t_r), float(s_r)
        self.v_r = min(self.speed, rest / self.ramp) if rest > 0.0 else 0.0
        self.T_r = rest / self.v_r + self.ramp if self.v_r > 0.0 else 0.0
        self.t_down = self.t_r + self.T_r
        self.end_time = self.t_down + self.lift_time
        # where the object actually stands (p_now, R_now: the braked team is off the path's pose by a few mm
        # and a fraction of a degree): that offset is blended out over the first ramp, so the desired motion
        # starts at the actual pose (a step would make the stiff grasp ties fight)
        self.dp, self.dth = np.zeros(3), np.zeros(3)
        if p_now is not None:
            m = CarryTask.object_motion(self, self.t_r)
            self.dp = np.asarray(p_now, float) - m.p
            self.dth = pin.log3(np.asarray(R_now, float) @ m.R.T)

    def object_motion(self, t: float, F: FrameMotion | None = None) -> FrameMotion:
        """The task's motion plus the start offset, blended out with a quintic over ``ramp`` (small-angle for the
        rotation's rates)."""
        m = CarryTask.object_motion(self, t, F)
        q, dq, ddq = quintic((t - self.t_r) / self.ramp)
        b, bd, bdd = 1.0 - q, -dq / self.ramp, -ddq / self.ramp ** 2
        return FrameMotion(m.p + b * self.dp, pin.exp3(b * self.dth) @ m.R, m.v + bd * self.dp,
                           m.w + bd * self.dth, m.a + bdd * self.dp, m.al + bdd * self.dth)

    def arc_length(self, t: float) -> tuple[float, float, float]:
        tau = t - self.t_r
        v, Ta, T = self.v_r, self.ramp, self.T_r
        if tau <= 0.0 or v == 0.0:
            return self.s_r, 0.0, 0.0
        if tau >= T:
            return self.path.length, 0.0, 0.0
        if tau < Ta:
            u = tau / Ta
            q, dq, _ = quintic(u)
            return self.s_r + v * Ta * (u ** 4 * (2.5 - 3 * u + u * u)), v * q, v * dq / Ta
        if tau > T - Ta:
            s_end, sd, sdd = self.arc_length(self.t_r + T - tau)
            return self.path.length - (s_end - self.s_r), sd, -sdd
        return self.s_r + v * Ta / 2.0 + v * (tau - Ta), v, 0.0

    @staticmethod
    def arc_length_at(task: CarryTask, point: np.ndarray) -> float:
        """The path's arc length [m] nearest to a ground point (x, y) in world coordinates (where the
        formation frame stands)."""
        x0, y0, yaw0 = task.F0
        local = _rz(yaw0).T @ np.array([point[0] - x0, point[1] - y0, 0.0])
        path = task.path
        d = (path.x - local[0]) ** 2 + (path.y - local[1]) ** 2
        return float(path.s[int(np.argmin(d))])
