"""The fit: bounded least squares of chosen parameters over all rides together.

Residuals are ``(simulated − measured speed) / sigma`` of every point of every ride, each
ride simulated with its own ``set`` (mass, wind, temperature).  ``scipy.optimize
.least_squares`` (trust region reflective, bounded; ``loss`` linear or robust) minimises
them, with a Jacobian by forward differences whose columns run as one batch of rides (in
parallel on a pool, see :mod:`slide_sim.calibrate.evaluator`).

At the solution a central-difference Jacobian ``J`` gives the covariance
``C = s² (JᵀJ)⁻¹``, ``s² = Σ r² / (n − p)`` (with a robust loss, ``J`` and ``r`` carry the
loss's IRLS weights ``ρ'``), the 95 % intervals ``x ± t(0.975, n − p) √C_jj`` and the
correlations ``C_ij / √(C_ii C_jj)``: the linearised (Wald) intervals of docs/model.md,
"Calibration".  Each ride is weighted by its noise (``sigma:``, else the scatter of its
speeds about a smooth curve) and its points count ``n / tau``, ``tau`` the correlation time
of its residuals.  ``--bootstrap N`` replaces the intervals by a parametric bootstrap's.
A ride whose residuals are well above its noise is named as a misfit, and values outside
what is physical are flagged: "determined" is then not said.
"""

from dataclasses import dataclass, field
import math

import numpy as np

from slide_sim.calibrate.errors import CalibrationError
from slide_sim.calibrate.evaluator import Evaluator
from slide_sim.core.params import SPEC_BY_NAME

LOSSES = ('linear', 'soft_l1', 'huber', 'cauchy', 'arctan')
FORWARD_STEP = 1e-4      # of a parameter's scale, for the Jacobian during the iterations
CENTRAL_STEP = 1e-3      # of its scale, for the intervals at the solution
INSEPARABLE = 0.95       # |correlation| above which two parameters are not told apart
LEVEL = 0.95
MISFIT_RATIO = 1.5       # a ride's residual rms, and its smooth part, above this x its noise:
                         # the model misses it
MISFIT_LOCAL = 3.0       # a stretch whose running rms is above this x the noise is named
RUN_POINTS = 5           # points of the running rms
PLAUSIBLE = {'resistance.drag_area': (0.2, 1.2, 'm^2', "a rider's drag area"),
             'resistance.rolling': (0.001, 0.05, '', 'a rolling resistance coefficient')}


def noise_of(speed: np.ndarray) -> float:
    """Return the measurement noise (m/s) from the scatter about a smooth curve.

    Second differences of consecutive points remove a smooth speed (its curvature over a
    few samples is far below the noise); of white noise they have the variance 6 sigma^2.
    The median absolute value makes it robust to a few glitches and to a kink.
    """
    if len(speed) < 5:
        return math.nan
    d2 = speed[2:] - 2.0 * speed[1:-1] + speed[:-2]
    return float(1.4826 * np.median(np.abs(d2)) / math.sqrt(6.0))


def weight_sigma(ride) -> float:
    """Return the speed uncertainty a ride is weighted with: its sigma:, else its scatter."""
    if ride.sigma_given:
        return ride.sigma
    noise = noise_of(ride.speed)
    return max(noise, NOISE_FLOOR) if math.isfinite(noise) else 1.0


NOISE_FLOOR = 0.01   # m/s: below, a scatter is the record's rounding or the model's ticks


def correlation_time(e: np.ndarray) -> float:
    """Integrated autocorrelation time of a ride's residuals, >= 1 (1: independent).

    ``1 + 2 sum rho_k``, summed while the autocorrelation stays above what independent
    residuals show by chance (2 / sqrt(n); Geyer's initial positive sequence, cut at noise).
    Rows interpolated from fewer measurements, or a stretch the model misses, carry less
    information than their number: the covariance counts each ride's points as ``n / tau``.
    """
    n = len(e)
    if n < 10:
        return 1.0
    d = e - e.mean()
    var = float(d @ d)
    if var <= 0.0:
        return 1.0
    size = 1 << (2 * n - 1).bit_length()
    f = np.fft.rfft(d, size)
    acf = np.fft.irfft(f * np.conj(f), size)[:n] / var
    tau = 1.0
    noise_level = 2.0 / math.sqrt(n)   # the autocorrelation of independent residuals: +-2/sqrt(n)
    for k in range(1, n // 2):
        if acf[k] <= noise_level:
            break
        tau += 2.0 * acf[k]
    return max(1.0, tau)


class FitError(RuntimeError):
    """The fit could not be completed (a ride failed to simulate during the iterations)."""


@dataclass
class FitResult:
    """Fitted values, their 95 % intervals, correlations, residuals and what they say."""

    names: list[str]
    values: dict[str, float]
    initial: dict[str, float]
    bounds: dict[str, list[float]]
    std_errors: dict[str, float | None]
    intervals: dict[str, list[float] | None]
    correlation: list[list[float | None]]
    residuals: list[dict]           # per ride: rms, bias, max, points
    statements: list[str]
    points: int
    dof: int
    residual_sigma: float           # s: the residual standard error (in units of sigma)
    cost: float
    loss: str
    f_scale: float
    success: bool
    message: str
    nfev: int
    njev: int
    simulations: int
    parallel: bool
    predictions: list[np.ndarray] = field(default_factory=list)
    offsets: dict = field(default_factory=dict)   # fitted release offsets (s) and intervals
    method: str = ''                              # how the intervals were found, its cost
    linearised: dict = field(default_factory=dict)   # the Wald intervals (with a bootstrap)

    def as_dict(self) -> dict:
        return {'values': self.values, 'intervals': self.intervals, 'level': LEVEL,
                'std_errors': self.std_errors, 'names': self.names,
                'correlation': self.correlation, 'initial': self.initial,
                'bounds': self.bounds, 'residuals': self.residuals,
                'statements': self.statements, 'points': self.points, 'dof': self.dof,
                'residual_sigma': self.residual_sigma, 'cost': self.cost, 'loss': self.loss,
                'f_scale': self.f_scale, 'success': self.success, 'message': self.message,
                'function_evaluations': self.nfev, 'jacobian_evaluations': self.njev,
                'ride_simulations': self.simulations, 'parallel': self.parallel,
                'release_offsets': self.offsets, 'interval_method': self.method,
                'linearised_intervals': self.linearised}


def check_names(names: list[str], rides) -> list[str]:
    """Refuse a name that cannot be fitted; return them in order, once each."""
    if not names:
        raise CalibrationError('--fit: name at least one parameter, e.g. '
                               'resistance.rolling,resistance.drag_area')
    out = []
    for name in names:
        spec = SPEC_BY_NAME.get(name)
        if spec is None or spec.group != 'physics' or spec.kind is not float:
            raise CalibrationError(f'--fit {name!r}: allowed is a physics parameter with a '
                                   'number value (e.g. resistance.rolling, resistance.drag_area,'
                                   ' cable.length, cable.install_sag, arrest.peak_force)')
        if name in out:
            raise CalibrationError(f'--fit: {name!r} is named twice')
        for ride in rides:
            if name in ride.set:
                raise CalibrationError(f'--fit {name!r}: {ride.place()} sets it (set: '
                                       f'{name}: {ride.set[name]}); a fitted parameter is '
                                       'the same for every ride')
        out.append(name)
    return out


def scale_of(name: str, x0: float, low: float, high: float) -> float:
    """Return a parameter's typical size, for the steps and the trust region."""
    if x0 != 0.0:
        return abs(x0)
    if math.isfinite(low) and math.isfinite(high):
        return 1e-2 * (high - low)
    return 1.0


def default_bounds(name: str) -> tuple[float, float]:
    spec = SPEC_BY_NAME[name]
    return (-math.inf if spec.low is None else spec.low,
            math.inf if spec.high is None else spec.high)


def check_bounds(names: list[str], bounds: dict | None) -> tuple[np.ndarray, np.ndarray]:
    """Return the low and high bounds of the fitted names; refuse one outside their range."""
    lows, highs = [], []
    for name in bounds or {}:
        if name not in names:
            raise CalibrationError(f'--bound {name}: not a fitted parameter (--fit '
                                   f'{",".join(names)})')
    for name in names:
        lo, hi = default_bounds(name)
        if bounds and name in bounds:
            blo, bhi = bounds[name]
            if not (lo <= blo < bhi <= hi):
                raise CalibrationError(f'--bound {name}={blo}:{bhi}: allowed is low < high '
                                       f"within the parameter's range [{lo}, {hi}]")
            lo, hi = blo, bhi
        lows.append(lo)
        highs.append(hi)
    return np.array(lows, float), np.array(highs, float)


def loss_weights(r: np.ndarray, loss: str, f_scale: float) -> np.ndarray:
    """IRLS weights ρ'(z), z = (r / f_scale)², of scipy's robust losses."""
    z = (r / f_scale) ** 2
    if loss == 'linear':
        return np.ones_like(r)
    if loss == 'soft_l1':
        return 1.0 / np.sqrt(1.0 + z)
    if loss == 'huber':
        return np.where(z <= 1.0, 1.0, 1.0 / np.sqrt(np.maximum(z, 1.0)))
    if loss == 'cauchy':
        return 1.0 / (1.0 + z)
    return 1.0 / (1.0 + z ** 2)  # arctan


def fit(ev: Evaluator, bounds: dict[str, tuple[float, float]] | None = None,
        loss: str = 'linear', f_scale: float = 1.0, max_nfev: int = 60,
        start: np.ndarray | None = None) -> FitResult:
    """Fit ``ev.names`` to ``ev.rides``; see the module docstring."""
    if loss not in LOSSES:
        raise CalibrationError(f'--loss {loss!r}: allowed is one of {", ".join(LOSSES)}')
    if not (f_scale > 0.0 and math.isfinite(f_scale)):
        raise CalibrationError(f'--f-scale {f_scale!r}: allowed is a number > 0 (m/s)')
    line_names = ev.names
    lows, highs = check_bounds(line_names, bounds)
    x0 = np.minimum(np.maximum([float(ev.base[n]) for n in line_names], lows), highs)
    scale = np.array([scale_of(n, v, lo, hi)
                      for n, v, lo, hi in zip(line_names, x0, lows, highs, strict=True)])
    # The release offsets (s), nuisance parameters after the line's: started from a scan.
    offset_names = [f'release_time[{r.name}]' for r in ev.offset_rides]
    if start is not None:   # a refit (the bootstrap): from a known point, not the line's
        x0 = np.minimum(np.maximum(np.asarray(start[:len(line_names)], float), lows), highs)
    if offset_names:
        starts = [offset_start(ev, x0, r) for r in ev.offset_rides]
        if start is not None:
            starts = [(float(d), lo, hi) for d, (_, lo, hi)
                      in zip(start[len(line_names):], starts, strict=True)]
        x0 = np.concatenate([x0, [d for d, _, _ in starts]])
        lows = np.concatenate([lows, [lo for _, lo, _ in starts]])
        highs = np.concatenate([highs, [hi for _, _, hi in starts]])
        scale = np.concatenate([scale, np.ones(len(starts))])
    names = line_names + offset_names
    measured = np.concatenate([r.speed for r in ev.rides])
    # Weights relative to the median ride: residuals stay in m/s of a typical ride, so that
    # --f-scale (m/s) means what it says; the intervals take the scale from the residuals.
    ride_sigma = np.array([weight_sigma(r) for r in ev.rides])
    ride_sigma /= float(np.median(ride_sigma))
    sigma = np.concatenate([np.full(r.n, s) for r, s in zip(ev.rides, ride_sigma, strict=True)])
    n, p = len(measured), len(names)
    if n <= p:
        raise CalibrationError(f'{n} points for {p} parameters: a fit needs more points '
                               'than parameters')

    def residuals_of(preds) -> np.ndarray:
        return (np.concatenate(preds) - measured) / sigma

    def steps(x, rel):
        h = rel * scale
        # Step away from an upper bound (a forward step must stay inside).
        return np.where(x + h > highs, -h, h)

    last: dict = {}  # least_squares asks jac(x) at the x it just evaluated: reuse it

    def fun(x):
        r = residuals_of(_predict(ev, [x])[0])
        last['x'], last['r'] = np.array(x), r
        return r

    def jac(x):
        h = steps(x, FORWARD_STEP)
        known = 'x' in last and np.array_equal(last['x'], x)
        xs = ([] if known else [x]) + [x + h[j] * np.eye(p)[j] for j in range(p)]
        preds = _predict(ev, xs)
        r0 = last['r'] if known else residuals_of(preds.pop(0))
        return np.column_stack([(residuals_of(preds[j]) - r0) / h[j] for j in range(p)])

    # scipy.optimize and scipy.stats cost 1 s to import: only a fit loads them, not every
    # command whose parser names this module's choices.
    from scipy import optimize, stats
    result = optimize.least_squares(fun, x0, jac=jac, bounds=(lows, highs), x_scale=scale,
                                    loss=loss, f_scale=f_scale, method='trf', ftol=1e-8,
                                    xtol=1e-8, gtol=1e-8, max_nfev=max_nfev)
    x = result.x
    # Central differences at the solution, clipped inside the bounds, for the intervals.
    h = CENTRAL_STEP * scale
    up = np.minimum(x + h, highs)
    down = np.maximum(x - h, lows)
    xs = [x] + [np.where(np.arange(p) == j, up[j], x) for j in range(p)] \
        + [np.where(np.arange(p) == j, down[j], x) for j in range(p)]
    preds = _predict(ev, xs)
    r = residuals_of(preds[0])
    J = np.column_stack([(residuals_of(preds[1 + j]) - residuals_of(preds[1 + p + j]))
                         / (up[j] - down[j]) for j in range(p)])
    # Each ride's points count n / tau (correlated residuals carry less than their number).
    taus, per = [], []
    start = 0
    for ride in ev.rides:
        e = r[start:start + ride.n]
        taus.append(correlation_time(e))
        per.append(np.full(ride.n, 1.0 / taus[-1]))
        start += ride.n
    a = np.concatenate(per)
    w = np.sqrt(loss_weights(r, loss, f_scale) * a)
    Jw, rw = J * w[:, None], r * w
    n_eff = float(a.sum())
    dof = max(n_eff - p, 1.0)
    s2 = float(rw @ rw) / dof
    cov, rank = _covariance(Jw, s2)
    tq = float(stats.t.ppf(0.5 + LEVEL / 2.0, dof))
    dof = int(round(dof))
    values = {nm: float(v) for nm, v in zip(names, x, strict=True)}
    offsets = {nm: values.pop(nm) for nm in offset_names}
    se, intervals = {}, {}
    for j, nm in enumerate(names):
        var = cov[j, j]
        if math.isfinite(var) and var >= 0.0:
            se[nm] = math.sqrt(var)
            intervals[nm] = [float(x[j] - tq * se[nm]), float(x[j] + tq * se[nm])]
        else:
            se[nm], intervals[nm] = None, None
    corr = [[None] * p for _ in range(p)]
    for i in range(p):
        for j in range(p):
            d = cov[i, i] * cov[j, j]
            if math.isfinite(d) and d > 0.0:
                corr[i][j] = float(cov[i, j] / math.sqrt(d))
    per_ride = []
    for ride, pred, tau in zip(ev.rides, preds[0], taus, strict=True):
        e = pred - ride.speed
        # The scatter of the residuals about a smooth curve: what is white in them (the
        # speed's noise, and a position's noise times the speed's gradient for a ride by
        # position); a misfit is what is smooth and above it.
        noise = ride.sigma if ride.sigma_given else noise_of(e)
        noise = max(noise, NOISE_FLOOR) if math.isfinite(noise) else NOISE_FLOOR
        per_ride.append({'ride': ride.name, 'points': ride.n, 'rms_m_s': float(np.sqrt(
            np.mean(e ** 2))), 'bias_m_s': float(np.mean(e)), 'max_abs_m_s': float(
            np.max(np.abs(e))), 'noise_m_s': noise,
            'noise_from': 'sigma' if ride.sigma_given else 'scatter',
            'correlation_time': tau, 'misfit_from': misfit_from(ride, e, noise),
            'smooth_rms_m_s': smooth_rms(e)})
    statements = judge(names, x, lows, highs, scale, intervals, corr, rank, result)
    statements = said_out_loud(names, values, per_ride, ev.rides, statements)
    pl = len(line_names)
    nuisance = {nm: {'value': offsets[nm], 'interval': intervals.pop(nm),
                     'std_error': se.pop(nm), 'unit': 's'} for nm in offset_names}
    return FitResult(
        names=line_names, values=values, offsets=nuisance,
        initial={nm: float(v) for nm, v in zip(names, x0, strict=True)},
        bounds={nm: [float(lo), float(hi)]
                for nm, lo, hi in zip(names, lows, highs, strict=True)},
        std_errors=se, intervals=intervals, correlation=[row[:pl] for row in corr[:pl]],
        residuals=per_ride,
        statements=statements, points=n, dof=dof, residual_sigma=math.sqrt(s2),
        cost=float(result.cost), loss=loss, f_scale=f_scale, success=bool(result.success),
        message=str(result.message), nfev=int(result.nfev), njev=int(result.njev or 0),
        simulations=ev.evaluations, parallel=ev.parallel, predictions=preds[0],
        method=f'linearised (Wald) at the optimum: t quantile x standard error from the '
               f'central-difference Jacobian, each ride counting n / tau points '
               f'({n_eff:.0f} of {n})')


OFFSET_RANGE = (-30.0, 60.0)   # s: how far the release may lie from the file's clock start
OFFSET_STEP = 0.05             # s: the scan that starts the fit of an offset


def offset_start(ev: Evaluator, x0: np.ndarray, ride) -> tuple[float, float, float]:
    """Return a release offset's starting value and bounds: the best of a scan at ``x0``.

    One simulation of the ride at the line's values, compared at every shift on a grid: the
    least-squares fit of the offset has many local minima on a ride that decelerates.
    """
    from slide_sim.calibrate.trace import Query, simulate
    lo = max(OFFSET_RANGE[0], -float(np.max(ride.x)) / 2.0)
    hi = OFFSET_RANGE[1]
    q = Query(ride.name, ev.values(x0, ride), ride.body, ride.quantity, 'time',
              np.array([float(np.max(ride.x)) + hi]), ev.rate)
    tr = simulate(q)
    shifts = np.arange(lo, hi + OFFSET_STEP / 2, OFFSET_STEP)
    cost = [float(np.sum((np.interp(ride.x + d, tr.t, tr.speed) - ride.speed) ** 2))
            for d in shifts]
    return float(shifts[int(np.argmin(cost))]), lo, hi


def smooth_rms(e: np.ndarray) -> float:
    """Return the rms of a ride's residuals averaged over RUN_POINTS: their smooth part.

    White scatter (of any size, also a GPS position's noise where the speed changes fast)
    averages down by sqrt(RUN_POINTS); what the model misses does not.
    """
    if len(e) < RUN_POINTS:
        return float(np.sqrt(np.mean(e ** 2)))
    run = np.convolve(e, np.ones(RUN_POINTS) / RUN_POINTS, mode='valid')
    return float(np.sqrt(np.mean(run ** 2)))


def misfit_from(ride, e: np.ndarray, noise: float) -> str | None:
    """Return where a ride's running rms first exceeds MISFIT_LOCAL x its noise, or None."""
    if not (noise > 0.0) or len(e) < RUN_POINTS:
        return None
    run = np.sqrt(np.convolve(e ** 2, np.ones(RUN_POINTS) / RUN_POINTS, mode='valid'))
    over = np.flatnonzero(run > MISFIT_LOCAL * noise)
    if not over.size:
        return None
    i = int(over[0])
    unit = 's' if ride.at == 'time' else 'm'
    return f'from {ride.x[i]:.1f} {unit} ({ride.row_label} {int(ride.rows[i])})'


def said_out_loud(names, values, per_ride, rides, statements) -> list[str]:
    """Add a misfit and implausible values to the statements; drop "determined" then."""
    bad = [r for r in per_ride if math.isfinite(r['noise_m_s']) and r['noise_m_s'] > 0.0
           and r['rms_m_s'] > MISFIT_RATIO * r['noise_m_s']
           and r['smooth_rms_m_s'] > MISFIT_RATIO * r['noise_m_s']]
    out = list(statements)
    flagged = False
    if bad:
        flagged = True
        parts = []
        for r in bad:
            where = f', {r["misfit_from"]}' if r['misfit_from'] else ''
            parts.append(f'{r["ride"]!r} (rms {r["rms_m_s"]:.3g} m/s, '
                         f'{r["rms_m_s"] / r["noise_m_s"]:.1f} x its noise '
                         f'{r["noise_m_s"]:.3g} m/s from '
                         f'{"sigma:" if r["noise_from"] == "sigma" else "the scatter"}{where})')
        out.append('The model does not fit these rides: ' + '; '.join(parts) + '. The values '
                   'and intervals are not to be trusted: look at the stretches named (an '
                   'impact, a device, a clock offset, a wrong unit or body), cut them with '
                   'window: [FROM, TO], or fit what differs.')
    odd = []
    for nm in names:
        if nm in PLAUSIBLE:
            lo, hi, unit, what = PLAUSIBLE[nm]
            v = values[nm]
            if not lo <= v <= hi:
                u = f' {unit}' if unit else ''
                odd.append(f'{nm} = {v:.4g}{u} is outside what is plausible for {what} '
                           f'(about {lo:g} to {hi:g}{u})')
    if odd:
        flagged = True
        units = sorted({getattr(r, 'unit', 'm/s') for r in rides})
        out.append('; '.join(odd) + '. A value the data need only this far out usually '
                   'means the speeds are in another unit than declared (speed_unit: '
                   + ', '.join(units) + '; km/h read as m/s makes the drag area about 13 '
                   'times too large), the wrong body (rider or trolley), or the wrong line.')
    if flagged:
        out = [s for s in out if not s.startswith('Every fitted parameter is determined')]
    return out


MAX_BOOTSTRAP = 1000


def check_bootstrap(count) -> None:
    """Refuse a bootstrap count that is not a number of refits from 2 to MAX_BOOTSTRAP."""
    if isinstance(count, bool) or not isinstance(count, int) or not 2 <= count <= MAX_BOOTSTRAP:
        raise CalibrationError(f'--bootstrap {count!r}: allowed is a number of refits from 2 '
                               f'to {MAX_BOOTSTRAP}')


def bootstrap(ev: Evaluator, result: FitResult, count: int, bounds=None,
              loss: str = 'linear', f_scale: float = 1.0, seed: int = 0) -> FitResult:
    """Replace the intervals by a parametric bootstrap's percentiles; say the method, cost.

    Each replicate: the rides simulated at the fitted values plus each ride's residuals
    resampled in blocks as long as their correlation time (moving-block bootstrap: what
    correlated residuals and a misfit carry stays in the replicate), refitted from the
    fitted values.  The 2.5 and 97.5 percentiles of the refitted values are the intervals.
    """
    import time
    check_bootstrap(count)
    start_s, sims = time.perf_counter(), ev.evaluations
    x_hat = np.array([result.values[n] for n in result.names]
                     + [o['value'] for o in result.offsets.values()])
    rng = np.random.default_rng(seed)
    original = [r.speed for r in ev.rides]
    taus = {r['ride']: r['correlation_time'] for r in result.residuals}
    draws = []
    failed = 0
    try:
        for _ in range(count):
            for ride, pred, measured in zip(ev.rides, result.predictions, original,
                                            strict=True):
                e = measured - pred
                block = max(1, min(ride.n, int(math.ceil(taus[ride.name]))))
                idx = np.concatenate([np.arange(s, s + block) for s in rng.integers(
                    0, ride.n - block + 1, size=ride.n // block + 1)])[:ride.n]
                ride.speed = pred + e[idx]
            try:
                sub = fit(ev, bounds, loss, f_scale, start=x_hat)
            except FitError:
                failed += 1
                continue
            draws.append([sub.values[n] for n in result.names]
                         + [o['value'] for o in sub.offsets.values()])
    finally:
        for ride, speed in zip(ev.rides, original, strict=True):
            ride.speed = speed
    if len(draws) < 2:
        raise FitError(f'the bootstrap could not refit ({failed} of {count} refits failed)')
    d = np.array(draws)
    lo, hi = np.percentile(d, [50.0 * (1.0 - LEVEL), 50.0 * (1.0 + LEVEL)], axis=0)
    result.linearised = dict(result.intervals)
    p = len(result.names)
    for j, nm in enumerate(result.names):
        result.intervals[nm] = [float(lo[j]), float(hi[j])]
    for k, nm in enumerate(result.offsets):
        result.offsets[nm]['interval'] = [float(lo[p + k]), float(hi[p + k])]
    seconds = time.perf_counter() - start_s
    result.method = (f'parametric bootstrap: {len(draws)} refits of the rides simulated at the '
                     'fitted values plus their residuals resampled in blocks of their '
                     f'correlation time; 2.5-97.5 percentiles; {seconds:.0f} s, '
                     f'{ev.evaluations - sims} ride simulations'
                     + (f'; {failed} refits failed' if failed else ''))
    result.simulations = ev.evaluations
    return result


def _predict(ev: Evaluator, xs):
    from slide_sim.calibrate.trace import PredictionError
    try:
        return ev.predict_many(xs)
    except PredictionError as exc:
        at = dict(zip(ev.names, map(float, xs[-1][:len(ev.names)]), strict=True))
        raise FitError(f'the fit could not simulate a ride at {at}: {exc}; narrow the range '
                       'with --bound NAME=LOW:HIGH') from None


def _covariance(Jw: np.ndarray, s2: float) -> tuple[np.ndarray, int]:
    """``s² (JᵀJ)⁻¹`` by SVD; directions the data do not see get an infinite variance."""
    p = Jw.shape[1]
    norms = np.linalg.norm(Jw, axis=0)
    if not np.all(norms > 0.0):
        cov = np.full((p, p), math.inf)
        ok = norms > 0.0
        if ok.any():
            sub, _ = _covariance(Jw[:, ok], s2)
            idx = np.flatnonzero(ok)
            cov[np.ix_(idx, idx)] = sub
        return cov, int(ok.sum())
    A = Jw / norms          # column scaling: the condition number is the data's, not the units'
    _, sv, vt = np.linalg.svd(A, full_matrices=False)
    rank = int(np.sum(sv > sv[0] * 1e-8))
    if rank < p:
        return np.full((p, p), math.inf), rank
    inv = (vt.T / sv ** 2) @ vt
    return s2 * inv / np.outer(norms, norms), rank


def judge(names, x, lows, highs, scale, intervals, corr, rank, result) -> list[str]:
    """Say in words what the data can and cannot tell."""
    out = []
    p = len(names)
    if not result.success:
        out.append(f'The optimiser stopped without converging ({result.message}): the values '
                   'are the best found, not a minimum.')
    if rank < p:
        out.append('The data cannot determine every parameter: the speeds change too little '
                   'with some combination of ' + ', '.join(names) + ' (no intervals). Measure '
                   'where they act (e.g. through a braking device for its force), or fit '
                   'fewer parameters.')
    for i in range(p):
        for j in range(i + 1, p):
            c = corr[i][j]
            if c is not None and abs(c) >= INSEPARABLE:
                pair = {names[i], names[j]}
                why = ''
                if pair == {'resistance.rolling', 'resistance.drag_area'}:
                    why = (' Rolling resistance slows every rider alike (about c g), drag '
                           'the more the faster and lighter the rider (rho CdA v^2 / 2m); '
                           'riders near their terminal speed slow alike whatever their mass. '
                           'Rides at other air speeds separate them: riders of other masses in '
                           'other winds, slow riders, the accelerating start of a ride.')
                out.append(f'The data cannot separate {names[i]} and {names[j]} (correlation '
                           f'{c:+.3f}): other pairs of values along that line fit these rides '
                           f'about as well.{why}')
    for j, nm in enumerate(names):
        iv = intervals.get(nm)
        width = highs[j] - lows[j]
        tol = max(1e-6 * scale[j], 1e-4 * width if math.isfinite(width) else 0.0)
        if abs(x[j] - lows[j]) <= tol or abs(x[j] - highs[j]) <= tol:
            out.append(f'{nm} ended at its bound ({x[j]:.6g}); the interval of a value on its '
                       'bound is not meaningful: widen it with --bound if the bound is not '
                       'physical.')
        elif iv is not None and (iv[1] - iv[0]) / 2.0 > abs(x[j]):
            out.append(f'{nm} is not determined by these rides: its 95 % interval '
                       f'[{iv[0]:.4g}, {iv[1]:.4g}] is wider than the value itself.')
    if not out:
        out.append('Every fitted parameter is determined by the rides: the intervals are '
                   'narrower than the values and no two parameters are confounded (|correlation|'
                   f' < {INSEPARABLE}).')
    return out
