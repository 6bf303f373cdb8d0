"""Plain NumPy baseline of the continuum solver (the scheme of
crates/strata-core/src/continuum/, model of docs/model.md section 2).

The paper's Fig. 6a on 400 cells to t = 800, deposit recorded: the case of
benches/continuum-fig6a.toml. The field updates are vectorized over all cells
(no skipping of idle cells beyond the rolling front). A cell in thin flow
(R1 <= epsilon) whose rates do not lay down its surface composition, and the
last cell (with the wall's capture), take the rates at the surface solved for
within the step, the map phi1 <- laid(Gamma(phi1)) iterated to its limit as
Rust's ContinuumParams::surface_exchange does it, and that limit as their phi1
after the step. The deposit is recorded in one of two ways:

- `--record layers` (default): the record of the Rust solver, a list of layers
  per cell, merged within DEPOSIT_TOLERANCE, kept by a per-cell Python loop over
  the cells whose height changed (the same layers as Rust's, bit for bit);
- `--record raster`: the raster of rows of DEPOSIT_DZ that `deposit.npy` holds,
  updated every step with array operations over all cells (thickness and small
  grains per row; a deposit fills the rows from the record's top, an erosion
  takes the mean composition of the rows it empties). What a NumPy user who
  wants the picture would write: no Python loop over cells.

    python3 benches/plain_numpy/continuum.py [--record layers|raster]
        [--compare PROFILE.csv] [--compare-deposit DEPOSIT.npy]
"""

import argparse
import time

import numpy as np

# Fig. 6a, thick flow, wall boundary (benches/continuum-fig6a.toml).
L = 50.0
N = 400
THICK = True
R1_0 = 1.0
R2_0 = 1.0
EPSILON = 0.25
V = 1.0
THETA11, THETA12, THETA21, THETA22 = 0.5, 0.9, 0.2, 0.6
G11, G22, G12, G21 = 1.0, 1.0, 0.1, 0.1
WALL = True
COURANT = 0.45
T_END = 800.0
DEPOSIT_TOLERANCE = 0.01
DEPOSIT_DZ = L / N  # the default deposit_dz of a run file


def exchange(theta, phi1, r1, r2):
    """Exchange rates Gamma1, Gamma2, collision rate and slope coupling per cell."""
    # Thin flow matrix (eq. 22, canonical1).
    phi2 = 1.0 - phi1
    d1 = theta - (THETA11 * phi1 + THETA12 * phi2)
    d2 = theta - (THETA21 * phi1 + THETA22 * phi2)
    neg1 = d1 < 0.0
    neg2 = d2 < 0.0
    pos1 = d1 > 0.0
    pos2 = d2 > 0.0
    m11 = np.where(neg1, G11 * d1, G11 * d1 * phi1)
    c11 = np.where(neg1, G11, G11 * phi1)
    m22 = np.where(neg2, G22 * d2, G22 * d2 * phi2)
    c22 = np.where(neg2, G22, G22 * phi2)
    m12 = np.where(pos2, G12 * d2 * phi1, 0.0)
    c12 = np.where(pos2, G12 * phi1, 0.0)
    m21 = np.where(pos1, G21 * d1 * phi2, 0.0)
    c21 = np.where(pos1, G21 * phi2, 0.0)
    gamma1 = m11 * r1 + m12 * r2
    gamma2 = m21 * r1 + m22 * r2
    rate = np.abs(m11) + np.abs(m12) + np.abs(m21) + np.abs(m22)
    coupling = (c11 + c21) * r1 + (c12 + c22) * r2
    if THICK:
        # Thick flow with percolation where R1 > epsilon.
        thick = r1 > EPSILON
        m = G11 * (theta - THETA11)
        rsum = r1 + r2
        gamma1 = np.where(thick, m * rsum, gamma1)
        gamma2 = np.where(thick, 0.0, gamma2)
        rate = np.where(thick, 2.0 * np.abs(m), rate)
        coupling = np.where(thick, G11 * rsum, coupling)
    return gamma1, gamma2, rate, coupling


def laid_composition(c1, c2, phi1):
    """The composition laid down by captures c1, c2 (eq. 16, phi): the captured fractions where
    both species are captured, pure where one is, phi1 where neither is. (Call it under
    np.errstate(invalid="ignore", divide="ignore"): the mixture is computed everywhere.)"""
    return np.where(c1 > 0.0, np.where(c2 > 0.0, c1 / (c1 + c2), 1.0),
                    np.where(c2 > 0.0, 0.0, phi1))


def matrix_exchange(theta, phi1, r1, r2, rates=True):
    """The thin-flow part of exchange(), the operations of Rust's matrix_exchange in its
    order (the factors f_ab multiplied in, zero included): Gamma1, Gamma2, and with `rates`
    the collision rate and slope coupling."""
    phi2 = 1.0 - phi1
    d1 = theta - (THETA11 * phi1 + THETA12 * phi2)
    d2 = theta - (THETA21 * phi1 + THETA22 * phi2)
    f11 = np.where(d1 < 0.0, 1.0, phi1)
    f22 = np.where(d2 < 0.0, 1.0, phi2)
    f12 = np.where(d2 > 0.0, phi1, 0.0)
    f21 = np.where(d1 > 0.0, phi2, 0.0)
    m11, m22 = G11 * d1 * f11, G22 * d2 * f22
    m12, m21 = G12 * d2 * f12, G21 * d1 * f21
    gamma1, gamma2 = m11 * r1 + m12 * r2, m21 * r1 + m22 * r2
    if not rates:
        return gamma1, gamma2
    c11, c22, c12, c21 = G11 * f11, G22 * f22, G12 * f12, G21 * f21
    return (gamma1, gamma2, np.abs(m11) + np.abs(m12) + np.abs(m21) + np.abs(m22),
            (c11 + c21) * r1 + (c12 + c22) * r2)


def scalar_gamma(theta, phi1, r1, r2):
    """Gamma1, Gamma2 of matrix_exchange() for one cell, in Python floats."""
    phi2 = 1.0 - phi1
    d1 = theta - (THETA11 * phi1 + THETA12 * phi2)
    d2 = theta - (THETA21 * phi1 + THETA22 * phi2)
    f11 = 1.0 if d1 < 0.0 else phi1
    f22 = 1.0 if d2 < 0.0 else phi2
    f12 = phi1 if d2 > 0.0 else 0.0
    f21 = phi2 if d1 > 0.0 else 0.0
    m11, m22 = G11 * d1 * f11, G22 * d2 * f22
    m12, m21 = G12 * d2 * f12, G21 * d1 * f21
    return m11 * r1 + m12 * r2, m21 * r1 + m22 * r2


def scalar_laid(c1, c2, phi1):
    """laid_composition() of one cell, in Python floats."""
    if c1 > 0.0:
        return c1 / (c1 + c2) if c2 > 0.0 else 1.0
    return 0.0 if c2 > 0.0 else phi1


SURFACE_TOLERANCE = 1e-12
SURFACE_ITERATIONS = 100


def lays_itself(c1, c2, phi1):
    """Rust's lays_itself, over arrays or of one cell: whether the captures c1, c2 lay down
    phi1 within SURFACE_TOLERANCE, laid_composition() = N / D tested as
    |N - phi1 D| <= SURFACE_TOLERANCE D, without the division."""
    small, large = c1 > 0.0, c2 > 0.0
    n = np.where(small, np.where(large, c1, 1.0), np.where(large, 0.0, phi1))
    d = np.where(small & large, c1 + c2, 1.0)
    return np.abs(n - phi1 * d) <= SURFACE_TOLERANCE * d


def captured_surface(theta, r1, r2, wall1, wall2):
    """Rust's captured_surface over arrays: the fixed point of the surface map on the
    branch where both species are captured (d1 < 0, d2 < 0), where the captures are linear
    in phi1 and phi1 = C1 / (C1 + C2) is a root of a quadratic; of two roots in [0, 1] on
    the branch, the stable one (where the quadratic rises). Returns the root, whether it is
    a fixed point (both captured there, laying down itself: lays_itself), and the rates
    there."""
    a1, b1 = theta - THETA12, THETA11 - THETA12
    a2, b2 = theta - THETA22, THETA21 - THETA22
    k1, k2 = G11 * r1, G22 * r2
    p1, q1 = wall1 - k1 * a1, k1 * b1
    p2, q2 = wall2 - k2 * a2, k2 * b2
    a, b, c = q1 + q2, p1 + p2 - q1, -p1
    t = -0.5 * (b + np.copysign(np.sqrt(b * b - 4.0 * a * c), b))
    roots = (t / a, c / t)
    first, second = [(x >= 0.0) & (x <= 1.0) & (a1 - b1 * x < 0.0) & (a2 - b2 * x < 0.0)
                      for x in roots]
    stable = 2.0 * a * roots[0] + b > 0.0
    root = np.where(first & (~second | stable), roots[0], roots[1])
    rates = matrix_exchange(theta, root, r1, r2)
    capture1, capture2 = wall1 - rates[0], wall2 - rates[1]
    both = (capture1 > 0.0) & (capture2 > 0.0)
    d1 = theta - (THETA11 * root + THETA12 * (1.0 - root))
    d2 = theta - (THETA21 * root + THETA22 * (1.0 - root))
    fixed = (first | second) & (d1 < 0.0) & (d2 < 0.0) & both
    return root, fixed & lays_itself(capture1, capture2, root), rates


def solve_surface(theta, phi_old, r1, r2, wall1, wall2, g1, g2, rate, coupling):
    """The surface within a step of the cells given (in thin flow), as Rust's
    surface_limit gives it per cell: the map phi <- laid(wall - Gamma(phi), phi) iterated
    from phi_old until phi lays down itself (lays_itself; SURFACE_ITERATIONS at most), where an iterate on the branch where both species are captured goes at once to
    that branch's fixed point (captured_surface) if it has one. The rates (g1, g2, rate,
    coupling, at phi_old on entry) are replaced in place by those at the limit; returns
    the limit.

    Most cells are on that branch from the start and take its fixed point in the array
    pass; the rest iterate one by one in Python floats."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return _solve_surface(theta, phi_old, r1, r2, wall1, wall2, g1, g2, rate, coupling)


def _solve_surface(theta, phi_old, r1, r2, wall1, wall2, g1, g2, rate, coupling):
    phi = phi_old.copy()
    capture1, capture2 = wall1 - g1, wall2 - g2
    nxt = laid_composition(capture1, capture2, phi)
    both = (capture1 > 0.0) & (capture2 > 0.0)
    moving = ~lays_itself(capture1, capture2, phi)
    root, solved, at_root = captured_surface(theta, r1, r2, wall1, wall2)
    take = moving & both & solved
    phi[take] = root[take]
    g1[take], g2[take], rate[take], coupling[take] = (x[take] for x in at_root)
    rest = np.flatnonzero(moving & ~take)
    for i in rest.tolist():
        th, ra, rb, wa, wb = (float(x[i]) for x in (theta, r1, r2, wall1, wall2))
        fixed, x_root = bool(solved[i]), float(root[i])
        b, n = bool(both[i]), float(nxt[i])
        for _ in range(SURFACE_ITERATIONS):
            if b and fixed:
                x = x_root
                break
            x = n
            e1, e2 = scalar_gamma(th, x, ra, rb)
            c1, c2 = wa - e1, wb - e2
            n, b = scalar_laid(c1, c2, x), (c1 > 0.0) and (c2 > 0.0)
            if lays_itself(c1, c2, x):
                break
        phi[i] = x
    # The rates at the limit, where the map iterated.
    if rest.size:
        g1[rest], g2[rest], rate[rest], coupling[rest] = matrix_exchange(
            theta[rest], phi[rest], r1[rest], r2[rest])
    return phi


def lay(column, dz, phi):
    if column and abs(column[-1][1] - phi) <= DEPOSIT_TOLERANCE:
        thick, top_phi = column[-1]
        total = thick + dz
        column[-1] = [total, top_phi + (phi - top_phi) * (dz / total)]
    else:
        column.append([dz, phi])


def erode(column, dz):
    while column:
        top = column[-1]
        if top[0] > dz:
            top[0] -= dz
            return
        dz -= top[0]
        column.pop()


class Raster:
    """The deposit as rows of DEPOSIT_DZ: per row and cell, the thickness of deposit and
    the thickness of small grains in it; `top` is the record's height per cell. Updated
    for all cells at once; a step changes the height by less than a row (checked), so
    it touches at most two rows of a cell."""

    def __init__(self):
        self.rows = 64
        self.thick = np.zeros((self.rows, N))
        self.small = np.zeros((self.rows, N))
        self.top = np.zeros(N)
        self.cells = np.arange(N)

    def _grow(self, rows):
        while self.rows < rows:
            self.thick = np.vstack([self.thick, np.zeros_like(self.thick)])
            self.small = np.vstack([self.small, np.zeros_like(self.small)])
            self.rows *= 2

    def record(self, dh, phi):
        assert np.abs(dh).max() < DEPOSIT_DZ, "a step changed the height by a row or more"
        top = self.top
        # Flat views: entry row * N + cell.
        thick, small = self.thick.reshape(-1), self.small.reshape(-1)
        # Deposit: fill the row of the top, the rest into the row above.
        laid = np.maximum(dh, 0.0)
        row = (top * (1.0 / DEPOSIT_DZ)).astype(np.intp)
        if row.max() + 2 > self.rows:
            self._grow(row.max() + 2)
            thick, small = self.thick.reshape(-1), self.small.reshape(-1)
        at = row * N + self.cells
        first = np.minimum(laid, (row + 1) * DEPOSIT_DZ - top)
        thick[at] += first
        small[at] += first * phi
        second = laid - first
        if second.any():
            thick[at + N] += second
            small[at + N] += second * phi
        # Erosion: empty the top row, then the row below, keeping their mean composition.
        taken = np.maximum(-dh, 0.0)
        if taken.any():
            at = np.maximum(np.ceil(top * (1.0 / DEPOSIT_DZ)).astype(np.intp) - 1, 0) * N
            at += self.cells
            for _ in range(2):
                held = thick[at]
                part = np.minimum(taken, held)
                with np.errstate(invalid="ignore", divide="ignore"):
                    small[at] *= np.where(held > 0.0, 1.0 - part / held, 0.0)
                thick[at] = held - part
                taken = taken - part
                if not taken.any():
                    break
                at = np.where(at >= N, at - N, at)
        self.top = np.maximum(top + dh, 0.0)

    def phi1(self):
        """phi1 per row as deposit.npy has it: NaN where less than half a row is deposit."""
        rows = int(np.ceil(self.top.max() / DEPOSIT_DZ))
        thick, small = self.thick[:rows], self.small[:rows]
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(thick >= 0.5 * DEPOSIT_DZ, small / thick, np.nan)


def run(record="layers"):
    dx = L / N
    inv_dx = 1.0 / dx
    advection = V * inv_dx
    r1 = np.zeros(N)
    r2 = np.zeros(N)
    h = np.zeros(N)
    phi1 = np.zeros(N)
    theta = np.empty(N)
    deposit = [[] for _ in range(N)]  # per cell: layers [thickness, phi1], bottom first
    raster = Raster()
    t = 0.0
    steps = 0

    start = time.perf_counter()
    while t < T_END:
        # 1. Local angles.
        theta[:-1] = (h[:-1] - h[1:]) * inv_dx
        theta[-1] = theta[-2]
        # 2. Exchange rates.
        g1, g2, rate, coupling = exchange(theta, phi1, r1, r2)
        # 2b. In thin flow the rates depend on the surface, which becomes at once what the
        # rates lay down: the cells whose rates do not lay down their surface (and the
        # last, with the wall's capture) take the rates at the surface solved for.
        thin = ~(r1 > EPSILON) if THICK else np.ones(N, dtype=bool)
        with np.errstate(invalid="ignore", divide="ignore"):
            solve = thin & (laid_composition(-g1, -g2, phi1) != phi1)
        solve[-1] = thin[-1]
        cells = np.flatnonzero(solve)
        if cells.size:
            wall1 = np.zeros(cells.size)
            wall2 = np.zeros(cells.size)
            if WALL and cells[-1] == N - 1:
                wall1[-1] = V * r1[-1] * inv_dx
                wall2[-1] = V * r2[-1] * inv_dx
            sg1, sg2, srate, scoupling = g1[cells], g2[cells], rate[cells], coupling[cells]
            sphi = solve_surface(theta[cells], phi1[cells], r1[cells], r2[cells],
                                 wall1, wall2, sg1, sg2, srate, scoupling)
            g1[cells], g2[cells], rate[cells], coupling[cells] = sg1, sg2, srate, scoupling
            # Where the limit is the old surface, the cell takes what its rates lay down.
            moved = sphi != phi1[cells]
            surface_cells, surface = cells[moved], sphi[moved]
        # 3. Time step (the solved cells at their rates at the solved surface).
        stable = COURANT / max(advection, (advection + rate).max(), (coupling * inv_dx).max())
        if t + stable >= T_END:
            dt, landing = T_END - t, True
        else:
            dt, landing = stable, False
        # 4. Wall and floor.
        out1 = V * r1
        out2 = V * r2
        flux1 = out1.copy()
        flux2 = out2.copy()
        if WALL:
            g1[-1] = g1[-1] - out1[-1] * inv_dx
            g2[-1] = g2[-1] - out2[-1] * inv_dx
            flux1[-1] = 0.0
            flux2[-1] = 0.0
        erosion = np.maximum(g1, 0.0) + np.maximum(g2, 0.0)
        growth = np.maximum(-g1, 0.0) + np.maximum(-g2, 0.0)
        limit = (erosion > 0.0) & (h + dt * (growth - erosion) < 0.0)
        if limit.any():
            k = np.ones(N)
            k[limit] = (h[limit] / dt + growth[limit]) / erosion[limit]
            g1 = np.where(g1 > 0.0, g1 * k, g1)
            g2 = np.where(g2 > 0.0, g2 * k, g2)
        # 5. Update with the old R.
        in1 = np.empty(N)
        in2 = np.empty(N)
        in1[0] = V * R1_0
        in2[0] = V * R2_0
        in1[1:] = out1[:-1]
        in2[1:] = out2[:-1]
        r1 = r1 + dt * ((in1 - flux1) * inv_dx + g1)
        r2 = r2 + dt * ((in2 - flux2) * inv_dx + g2)
        dh = -dt * (g1 + g2)
        cap1 = g1 < 0.0
        cap2 = g2 < 0.0
        with np.errstate(invalid="ignore", divide="ignore"):
            both = g1 / (g1 + g2)
        phi1 = np.where(cap1 & cap2, both,
                        np.where(cap1, 1.0, np.where(cap2, 0.0, phi1)))
        if cells.size:
            phi1[surface_cells] = surface
        h = np.maximum(h + dh, 0.0)
        # 6. Deposit record.
        if record == "raster":
            raster.record(dh, phi1)
        else:
            for i in np.flatnonzero(dh != 0.0):
                d = dh[i]
                if d > 0.0:
                    lay(deposit[i], d, phi1[i])
                else:
                    erode(deposit[i], -d)
        t = T_END if landing else t + dt
        steps += 1
    wall = time.perf_counter() - start
    return dict(steps=steps, wall=wall, dx=dx, h=h, r1=r1, r2=r2, phi1=phi1,
                layers=sum(len(c) for c in deposit),
                raster=raster.phi1() if record == "raster" else None)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--record", choices=["layers", "raster"], default="layers",
                        help="how the deposit is recorded (see above)")
    parser.add_argument("--compare", metavar="PROFILE.csv",
                        help="profile.csv of the Rust run to compare h with")
    parser.add_argument("--compare-deposit", metavar="DEPOSIT.npy",
                        help="with --record raster: deposit.npy of the Rust run")
    args = parser.parse_args()
    res = run(args.record)
    h = res["h"]
    print(f"steps: {res['steps']}")
    print(f"wall time: {res['wall']:.3f} s")
    print(f"sum(h)*dx: {float(h.sum() * res['dx'])!r}")
    if args.record == "layers":
        print(f"deposit layers: {res['layers']}")
    else:
        print(f"deposit rows: {res['raster'].shape[0]}")
    if args.compare_deposit and res["raster"] is not None:
        rust = np.load(args.compare_deposit)
        ours = res["raster"]
        rows = min(rust.shape[0], ours.shape[0])
        a, b = rust[:rows], ours[:rows]
        both = ~np.isnan(a) & ~np.isnan(b)
        print(f"deposit.npy: {rust.shape[0]} rows, this raster {ours.shape[0]}; "
              f"{int((np.isnan(a) != np.isnan(b)).sum())} entries deposit in one only; "
              f"mean |phi1 - phi1_rust| {np.abs(a[both] - b[both]).mean():.2e}, "
              f"largest {np.abs(a[both] - b[both]).max():.2e}")
    if args.compare:
        prof = np.genfromtxt(args.compare, delimiter=",", names=True)
        diff = np.abs(h - prof["h"])
        print(f"sum(h)*dx of {args.compare}: {float(prof['h'].sum() * res['dx'])!r}")
        print(f"max |h - h_rust|: {diff.max():.3e} (at x = {prof['x'][diff.argmax()]})")
        for name in ("R1", "R2", "phi1"):
            d = np.abs(res[name.lower()] - prof[name]).max()
            print(f"max |{name} - {name}_rust|: {d:.3e}")


if __name__ == "__main__":
    main()
