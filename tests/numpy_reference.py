"""A NumPy reference of the compiled loops: the constraint rows and the goal's tick terms.

The package evaluates, linearises and checks its nonlinear rows (and the goal's per-tick terms)
in compiled loops only (``vhwalkgen.mpc.kernels``). This module computes the same quantities
with plain NumPy array operations, written from the equations (docs/method.md; the ZMP rows'
bilinear form in ``vhwalkgen.mpc.constraints``), so that ``tests/test_kernels.py`` can check the
kernels to rounding, and a whole generator can run on it side by side with the package's.

:class:`NumpyConstraints` and :class:`NumpyGoal` subclass the package's classes and replace
every per-iteration method; :func:`use_numpy_reference` puts them into a generator (the QP
assembly, the foot elimination and the SQP around them stay the package's).
"""

from __future__ import annotations

import numpy as np

from vhwalkgen import WalkingGenerator
from vhwalkgen.model.integrator import sample_matrices
from vhwalkgen.mpc.constraints import HorizonConstraints
from vhwalkgen.mpc.goal import QuadraticGoal
from vhwalkgen.sqp.solver import SQPSolver

__all__ = ["NumpyConstraints", "NumpyGoal", "use_numpy_reference", "numpy_generator"]


class NumpyConstraints(HorizonConstraints):
    """:class:`HorizonConstraints` whose evaluation, linearisation and checks are NumPy."""

    def __init__(self, *args, **kwargs) -> None:  # type: ignore[no-untyped-def]
        super().__init__(*args, **kwargs)
        N = self.layout.steps
        S = N + self.extra_samples
        zmp = self.blocks["zmp"]
        self._ref_A_zmp = self.A[zmp.start : zmp.stop]
        # Jerk columns of the ZMP rows (A or M, axis, bound, sample, jerk axis, step): a view.
        self._ref_zmp_jerk = self._AM[:, zmp.start : zmp.stop, : 3 * N].reshape(-1, 2, 2, S, 3, N)
        assert np.shares_memory(self._ref_zmp_jerk, self.A)
        # Jerk axis e -> the samples' position and acceleration, for A (k = 0) and M (k = 1).
        pos = [np.broadcast_to(self._zp["pos_u"], (3, S, N))]
        acc = [np.broadcast_to(self._zp["acc_u"], (3, S, N))]
        if self.factor is not None:
            pos.append(self.factor.jerk_rows(self._zp["pos_u"]))
            acc.append(self.factor.jerk_rows(self._zp["acc_u"]))
        self._ref_pos_u, self._ref_acc_u = np.stack(pos), np.stack(acc)
        self._ref_terrain_rows = np.arange(*self.blocks["terrain"])

    # ---------------------------------------------------------------------------- evaluation
    def evaluate(self, chi):  # type: ignore[no-untyped-def]
        self._chi[:] = chi
        Z, N = self._zp, self.layout.steps
        jerks = chi[: 3 * N].reshape(3, N)
        self.position = self._free_position + jerks @ Z["pos_u"].T  # (3, S)
        self.acceleration = self._free_acceleration + jerks @ Z["acc_u"].T  # (3, S)
        self.centre = self._w_left * chi[self._col_left] + self._w_right * chi[self._col_right]  # (3, S)
        self._a = self.position[:2] - self.centre[:2]  # x - x_sup, (2, S)
        self._b = self.acceleration[2] + self.gravity  # z'' + g, (S,)
        self._c = self.position[2] - self.centre[2]  # z - z_sup, (S,)
        self._d = self.acceleration[:2]  # x'', (2, S)
        self.moment = self._a * self._b - self._c * self._d  # (zmp - centre)(z'' + g), (2, S)
        rho = self._rho
        self.moment_box = rho[:, 0] * self.moment[0] + rho[:, 1] * self.moment[1]
        fx, fy, fz = chi[self._foot_xyz]
        self._foot = (fx, fy, fz)
        height, hx, hy = self.terrain.height_and_gradient(fx, fy)
        self._height = np.asarray(height, dtype=float)
        self._slope = (np.asarray(hx, dtype=float), np.asarray(hy, dtype=float))

    def linearize(self) -> None:
        A, chi = self.A, self._chi
        a, b, c, d = self._a, self._b, self._c, self._d
        low, high = self._zmp.low[:, None], self._zmp.high[:, None]
        rho = self._rho  # (box axis, world axis, sample)
        a_box = rho[:, 0] * a[0] + rho[:, 1] * a[1]  # (2, S)
        d_box = rho[:, 0] * d[0] + rho[:, 1] * d[1]
        # Jerk columns of every ZMP row, in A and M: grad w = b grad a + a grad b - d grad c - c grad d.
        J, P, Q = self._ref_zmp_jerk, self._ref_pos_u, self._ref_acc_u
        bb, cc = b[:, None], c[:, None]
        for e in range(2):
            dw_de = bb * P[:, e] - cc * Q[:, e]  # (k, S, N): d w_e / d jerk_e
            J[:, :, 0, :, e] = rho[:, e, :, None] * dw_de[:, None]
        np.negative(J[:, :, 0, :, :2], out=J[:, :, 1, :, :2])
        dw_dz = -d_box[:, :, None] * P[:, None, 2]
        J[:, :, 0, :, 2] = dw_dz + (a_box - high)[:, :, None] * Q[:, None, 2]
        J[:, :, 1, :, 2] = -dw_dz - (a_box - low)[:, :, None] * Q[:, None, 2]
        # Foot columns: -b rho and d times each foot's weight in the support centre.
        S = b.shape[0]
        values = np.empty((2, 2, 6, S))
        bl, br = b * self._w_left, b * self._w_right
        values[:, 0, 0] = -rho[:, 0] * bl
        values[:, 0, 1] = -rho[:, 0] * br
        values[:, 0, 2] = -rho[:, 1] * bl
        values[:, 0, 3] = -rho[:, 1] * br
        values[:, 0, 4] = d_box * self._w_left
        values[:, 0, 5] = d_box * self._w_right
        np.negative(values[:, 0], out=values[:, 1])
        np.put(A, self._zmp_foot_flat, values)  # (flat indices of this tick's foot entries, set_tick's)
        g = np.empty((2, 2, S))
        g[:, 0] = self.moment_box - high * b
        g[:, 1] = low * b - self.moment_box
        zmp = self.blocks["zmp"]
        self.upper[zmp.start : zmp.stop] = self._ref_A_zmp @ chi - g.ravel()
        fx, fy, _ = self._foot
        hx, hy = self._slope
        rows = self._ref_terrain_rows
        A[rows, self._foot_xyz[0]] = -hx
        A[rows, self._foot_xyz[1]] = -hy
        terrain = self.blocks["terrain"].rows
        self.lower[terrain] = self.upper[terrain] = self._height - hx * fx - hy * fy
        if self.M is not None:
            assert self.factor is not None
            offset = self.layout.foot_offset
            np.multiply(A[:, offset:], self.factor.foot_inverse, out=self.M[:, offset:])

    # ---------------------------------------------------------------------------- violations
    def _linear_violation(self):  # type: ignore[no-untyped-def]
        r = self._A_lin @ self._chi
        return np.maximum(self._lower_lin - r, r - self._upper_lin)

    def violations(self) -> dict[str, float]:
        out = dict.fromkeys(self._reported_names, 0.0)
        worst = np.maximum.reduceat(self._linear_violation(), self._linear_starts).tolist()
        for name, value in zip(self._linear_present, worst, strict=True):
            if name in out and value > 0.0:
                out[name] = value
        out["terrain"] = float(np.abs(self._foot[2] - self._height).max())
        out["zmp"] = float(self.zmp_excursion().max())
        b = self._b[: self.layout.steps]
        top = np.inf if self.bounds.max_zdd_plus_g is None else self.bounds.max_zdd_plus_g
        out["contact"] = float(max(0.0, (self.bounds.min_zdd_plus_g - b).max(), (b - top).max()))
        return out

    def worst_violation(self) -> float:
        return max(self.violations().values())

    def l1_residual(self) -> float:
        total = float(np.maximum(self._linear_violation(), 0.0).sum())
        total += float(np.abs(self._foot[2] - self._height).sum())
        w, b = self.moment_box, self._b
        high, low = self._zmp.high[:, None] * b, self._zmp.low[:, None] * b
        total += float((np.maximum(w - high, 0.0) + np.maximum(low - w, 0.0)).sum())
        return total


class NumpyGoal(QuadraticGoal):
    """:class:`QuadraticGoal` whose tick terms, value and gradient are NumPy (eq. 17-18)."""

    def set_tick(self, com_state, com_reference, foot_reference) -> None:  # type: ignore[no-untyped-def]
        N, offset = self.layout.steps, self.layout.foot_offset
        free = com_state @ self._free_rows  # (3, 2 N): velocity, position with zero jerk
        free[:, N:] -= com_reference.T  # position minus reference
        jerk_part = self.linear[:offset].reshape(3, N, 1)
        np.matmul(self._velocity_terms, free[:, :N, None], out=jerk_part)
        jerk_part += self._position_terms @ free[:, N:, None]
        feet_ref = foot_reference.transpose(2, 1, 0).ravel()
        foot_linear = np.multiply(self._negative_foot_weight, feet_ref, out=self.linear[offset:])
        motion_cost = np.vdot(self._half_weights, free * free)
        self.constant = float(motion_cost) - 0.5 * float(foot_linear @ feet_ref)

    def value_and_gradient(self, chi):  # type: ignore[no-untyped-def]
        gradient = self.hessian @ chi
        value = 0.5 * float(chi @ gradient) + float(self.linear @ chi) + self.constant
        return value, gradient + self.linear


def use_numpy_reference(generator: WalkingGenerator) -> WalkingGenerator:
    """Give ``generator`` the NumPy goal and constraint rows (same structure, same factor)."""
    c, old = generator.config, generator.constraints
    samples = sample_matrices(np.array(c.zmp_sample_times), c.steps, c.dt) if c.zmp_sample_times else None
    generator.goal = NumpyGoal(generator.layout, generator.prediction, c.weights)
    generator.constraints = NumpyConstraints(
        generator.layout,
        generator.prediction,
        c.bounds,
        c.terrain,
        c.gravity,
        c.constant_height,
        samples,
        old.capture_omega,
        old.factor,
    )
    switches = generator.sqp.least_distance, generator.sqp.eliminate_feet
    generator.sqp = SQPSolver(generator.goal, generator.constraints, generator.backend)
    generator.sqp.least_distance, generator.sqp.eliminate_feet = switches
    return generator


def numpy_generator(config) -> WalkingGenerator:  # type: ignore[no-untyped-def]
    """A generator running on the NumPy reference."""
    return use_numpy_reference(WalkingGenerator(config))
